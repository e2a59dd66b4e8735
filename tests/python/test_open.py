"""lipvol.open: the formats the Rust readers support, and their errors as Python exceptions."""

import gzip
import os
import pathlib

import numpy as np
import pytest

import lipvol
from conftest import LOBSTER

DTYPES = [np.uint8, np.int8, np.uint16, np.int16, np.uint32, np.int32, np.float32, np.float64]


def field(dtype, shape=(6, 7, 8)):
    z, y, x = np.mgrid[0 : shape[0], 0 : shape[1], 0 : shape[2]]
    return ((x * 3 + y * 5 + z * 7) % 100).astype(dtype)


def test_lobster():
    v = lipvol.open(LOBSTER)
    assert v.shape == (56, 324, 301) and v.dims == (301, 324, 56)
    assert v.dtype == np.uint8
    assert v.spacing == (1.0, 1.0, 1.4)
    assert v.value_range == (0.0, 255.0)
    assert v.info["format"] == "nrrd"
    assert v.info["source"] == str(LOBSTER)
    assert any("Lobster" in c for c in v.info["comments"])
    assert not v.zero_copy
    a = v.to_numpy()
    assert a.shape == (56, 324, 301) and a.dtype == np.uint8 and not a.flags.writeable
    with pytest.raises(ValueError):
        a[0, 0, 0] = 1
    # str, pathlib.Path and os.PathLike all work.
    assert lipvol.open(str(LOBSTER)).shape == v.shape
    assert lipvol.open(pathlib.PurePath(LOBSTER)).shape == v.shape


def test_overrides():
    v = lipvol.open(LOBSTER, spacing=(2, 2, 2), origin=(-1, -2, -3))
    assert v.spacing == (2.0, 2.0, 2.0) and v.origin == (-1.0, -2.0, -3.0)
    assert lipvol.open(LOBSTER, spacing=0.5).spacing == (0.5, 0.5, 0.5)


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: np.dtype(d).name)
def test_npy_every_dtype(tmp_path, dtype):
    a = field(dtype)
    p = tmp_path / "a.npy"
    np.save(p, a)
    v = lipvol.open(p)
    assert v.dtype == np.dtype(dtype) and v.info["format"] == "npy"
    np.testing.assert_array_equal(v.to_numpy(), a)
    # Fortran-ordered files are the same logical volume.
    np.save(p, np.asfortranarray(a))
    np.testing.assert_array_equal(lipvol.open(p).to_numpy(), a)


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: np.dtype(d).name)
@pytest.mark.parametrize("endian", ["little", "big"])
def test_raw_every_dtype(tmp_path, dtype, endian):
    a = field(dtype)
    p = tmp_path / "a.raw"
    header = b"HEADER!!"
    data = a.astype(a.dtype.newbyteorder("<" if endian == "little" else ">")).tobytes()
    p.write_bytes(header + data)
    nz, ny, nx = a.shape
    v = lipvol.open(p, dims=(nx, ny, nz), dtype=np.dtype(dtype).name, endian=endian, header_skip=len(header))
    np.testing.assert_array_equal(v.to_numpy(), a)
    assert v.info["format"] == "raw"
    # dtype may also be given as a NumPy type.
    v = lipvol.open(p, dims=[nx, ny, nz], dtype=dtype, endian=endian, header_skip=len(header))
    assert v.dtype == np.dtype(dtype)


def test_render_of_opened_equals_render_of_array():
    v = lipvol.open(LOBSTER)
    a = v.to_numpy()
    w = lipvol.Volume.from_numpy(a, spacing=v.spacing)
    r1 = lipvol.Renderer(v).render(40, width=96, height=80)
    r2 = lipvol.Renderer(w).render(40, width=96, height=80)
    np.testing.assert_array_equal(r1.image, r2.image)


def test_nan_policy(tmp_path):
    a = field(np.float32)
    a[2, 3, 4] = np.nan
    p = tmp_path / "nan.npy"
    np.save(p, a)
    with pytest.raises(ValueError, match=r"nan.npy: 1 sample\(s\) are NaN or infinite.*replace_nan"):
        lipvol.open(p)
    v = lipvol.open(p, replace_nan=-5)
    assert v.to_numpy()[2, 3, 4] == -5
    assert any("replaced 1" in n for n in v.info["notes"])


# --- errors --------------------------------------------------------------------------------


def test_missing_file(tmp_path):
    p = tmp_path / "nope.nrrd"
    with pytest.raises(FileNotFoundError, match="nope.nrrd") as e:
        lipvol.open(p)
    assert e.value.errno == 2
    assert str(e.value).startswith(str(p))


def test_missing_detached_data_file(tmp_path):
    p = tmp_path / "d.nhdr"
    p.write_text(
        "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: missing.raw\n"
    )
    with pytest.raises(FileNotFoundError, match="missing.raw"):
        lipvol.open(p)


def test_directory(tmp_path):
    d = tmp_path / "dir.nrrd"
    d.mkdir()
    with pytest.raises(OSError, match="dir.nrrd"):
        lipvol.open(d)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="needs a non-root POSIX user")
def test_permission_denied(tmp_path):
    p = tmp_path / "secret.npy"
    np.save(p, field(np.uint8))
    p.chmod(0)
    with pytest.raises(PermissionError, match="secret.npy"):
        lipvol.open(p)


@pytest.mark.parametrize(
    "name, content, match",
    [
        ("garbage.nrrd", b"hello world\n", "garbage.nrrd"),
        ("trunc.nrrd", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n" + b"\0" * 10, "trunc.nrrd.*64.*10"),
        ("dims.nrrd", b"NRRD0004\ntype: uint8\ndimension: 2\nsizes: 4 4\nencoding: raw\n\n" + b"\0" * 16, "dims.nrrd"),
        ("type.nrrd", b"NRRD0004\ntype: int64\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n" + b"\0" * 64, "type.nrrd"),
        ("badgz.nrrd", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n\nnot gzip", "badgz.nrrd"),
        ("small.nrrd", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1 2 2\nencoding: raw\n\n" + b"\0" * 4, "small.nrrd.*too small"),
        ("bad.npy", b"\x93NUMPY garbage", "bad.npy"),
        ("a.xyz", b"1234", "a.xyz.*extension"),
        ("a.raw", b"1234", "a.raw.*sizes and sample type"),
    ],
)
def test_bad_files(tmp_path, name, content, match):
    p = tmp_path / name
    p.write_bytes(content)
    with pytest.raises(lipvol.FileFormatError, match=match) as e:
        lipvol.open(p)
    # FileFormatError is both an OSError and a ValueError.
    assert isinstance(e.value, OSError) and isinstance(e.value, ValueError)


def test_npy_with_unsupported_dtype(tmp_path):
    for dt in (np.int64, np.complex64, np.float16, np.uint64):
        p = tmp_path / "x.npy"
        np.save(p, np.zeros((2, 2, 2), dt))
        with pytest.raises(lipvol.FileFormatError, match="x.npy: NumPy dtype .* is not supported"):
            lipvol.open(p)
    # The .npy reader reads bool files as uint8 and says so (Volume.from_numpy refuses bool
    # arrays instead: there the caller can convert explicitly).
    np.save(p, np.ones((2, 2, 2), bool))
    v = lipvol.open(p)
    assert v.dtype == np.uint8 and "boolean array read as uint8" in v.info["notes"][0]


def test_npy_wrong_ndim(tmp_path):
    p = tmp_path / "flat.npy"
    np.save(p, np.zeros((4, 4), np.float32))
    with pytest.raises(lipvol.FileFormatError, match="flat.npy: the data has 2 dimension"):
        lipvol.open(p)


def test_raw_size_mismatch(tmp_path):
    p = tmp_path / "a.raw"
    p.write_bytes(b"\0" * 10)
    with pytest.raises(lipvol.FileFormatError, match="a.raw: raw options say 2x2x2 uint16"):
        lipvol.open(p, dims=(2, 2, 2), dtype="uint16")


def test_too_large(tmp_path):
    p = tmp_path / "a.npy"
    np.save(p, field(np.float64))
    with pytest.raises(MemoryError, match="a.npy.*max_bytes"):
        lipvol.open(p, max_bytes=100)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(dims=(2, 2, 2)), ValueError, "raw data needs both dims"),
        (dict(dtype="uint8"), ValueError, "raw data needs both dims"),
        (dict(dims=(2, 2), dtype="uint8"), ValueError, "dims must be three whole numbers"),
        (dict(dims=(2, 2, -2), dtype="uint8"), ValueError, "dims must be three whole numbers"),
        (dict(dims=(2, 2, 2.5), dtype="uint8"), ValueError, "dims must be three whole numbers"),
        (dict(dims=(2, 2, 2), dtype="int64"), ValueError, "unknown sample type 'int64'"),
        (dict(dims=(2, 2, 2), dtype="complex"), ValueError, "unknown sample type"),
        (dict(dims=(2, 2, 2), dtype=object()), TypeError, "is not a sample type"),
        (dict(dims=(2, 2, 2), dtype="uint8", endian="middle"), ValueError, "endian must be"),
        (dict(dims=(2, 2, 2), dtype="uint8", header_skip=-1), ValueError, "header_skip"),
        (dict(spacing=(1, 1)), ValueError, "spacing must be three numbers"),
        (dict(spacing=(1, 1, 0)), lipvol.FileFormatError, "spacing along z is 0"),
        (dict(origin=(0, 0, float("nan"))), lipvol.FileFormatError, "origin along z is NaN"),
        (dict(replace_nan="zero"), TypeError, "replace_nan must be a number"),
        (dict(max_bytes=-1), ValueError, "max_bytes"),
        (dict(colour="red"), TypeError, "colour"),
    ],
)
def test_bad_open_arguments(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        lipvol.open(LOBSTER, **kwargs)


@pytest.mark.parametrize("path", [None, 3, b"\0"])
def test_bad_path_types(path):
    with pytest.raises((TypeError, ValueError)):
        lipvol.open(path)


def test_gzip_nrrd_roundtrip(tmp_path):
    a = field(np.int16)
    nz, ny, nx = a.shape
    header = (
        f"NRRD0004\ntype: int16\ndimension: 3\nsizes: {nx} {ny} {nz}\nspacings: 1 2 3\n"
        "endian: big\nencoding: gzip\n\n"
    ).encode()
    p = tmp_path / "g.nrrd"
    p.write_bytes(header + gzip.compress(a.astype(">i2").tobytes()))
    v = lipvol.open(p)
    assert v.spacing == (1.0, 2.0, 3.0)
    np.testing.assert_array_equal(v.to_numpy(), a)
