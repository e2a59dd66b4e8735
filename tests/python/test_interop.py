"""Arrays from nibabel, pynrrd and tifffile render exactly as the same data read by lipvol's
own readers."""

import numpy as np
import pytest

import lipvol
from conftest import LOBSTER, LOBSTER_ISO

W, H = 128, 96


def render(volume, **kw):
    return lipvol.Renderer(volume).render(LOBSTER_ISO, width=W, height=H, **kw)


@pytest.fixture(scope="module")
def reference(lobster_volume):
    """The lobster through lipvol's own NRRD reader."""
    return render(lobster_volume)


def assert_same(a, b):
    np.testing.assert_array_equal(a.image, b.image)
    np.testing.assert_array_equal(a.depth, b.depth)


# --- pynrrd --------------------------------------------------------------------------------


def test_pynrrd_c_order(reference):
    nrrd = pytest.importorskip("nrrd")
    data, header = nrrd.read(str(LOBSTER), index_order="C")  # [z, y, x]
    vol = lipvol.Volume.from_numpy(data, spacing=tuple(header["spacings"]))
    assert vol.zero_copy and vol.dtype == np.uint8
    assert_same(render(vol), reference)


def test_pynrrd_fortran_order(reference):
    nrrd = pytest.importorskip("nrrd")
    data, header = nrrd.read(str(LOBSTER))  # default index_order="F": data[x, y, z]
    assert data.shape == (301, 324, 56)
    vol = lipvol.Volume.from_numpy(data.T, spacing=tuple(header["spacings"]))
    assert vol.zero_copy  # the transpose of a Fortran array is C-contiguous
    assert_same(render(vol), reference)


@pytest.mark.parametrize("dtype", [np.int8, np.uint16, np.int16, np.uint32, np.int32, np.float32, np.float64])
@pytest.mark.parametrize("encoding", ["raw", "gzip"])
def test_pynrrd_written_files(tmp_path, lobster_volume, dtype, encoding):
    nrrd = pytest.importorskip("nrrd")
    a = lobster_volume.to_numpy()[10:40, 100:200, 80:220]
    a = (a.astype(np.int32) - (128 if dtype == np.int8 else 0)).astype(dtype)
    p = tmp_path / f"v_{encoding}.nrrd"
    big = np.dtype(dtype).itemsize > 1 and encoding == "raw"
    data = a.astype(np.dtype(dtype).newbyteorder(">")) if big else a
    nrrd.write(
        str(p), data, {"spacings": [0.5, 0.7, 1.9], "encoding": encoding}, index_order="C",
        compression_level=1,
    )
    mine = lipvol.open(p)
    assert mine.dtype == np.dtype(dtype) and mine.spacing == (0.5, 0.7, 1.9)
    theirs, header = nrrd.read(str(p), index_order="C")
    vol = lipvol.Volume.from_numpy(theirs, spacing=tuple(header["spacings"]))
    iso = 40.0 - (128 if dtype == np.int8 else 0)
    a1 = lipvol.Renderer(mine).render(iso, width=64, height=48)
    a2 = lipvol.Renderer(vol).render(iso, width=64, height=48)
    assert np.isfinite(a1.depth).any()
    assert_same(a1, a2)


# --- nibabel -------------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", [np.uint8, np.int16, np.float32])
def test_nibabel_nifti(tmp_path, lobster_volume, dtype):
    nib = pytest.importorskip("nibabel")
    a = lobster_volume.to_numpy().astype(dtype)  # [z, y, x]
    sx, sy, sz = lobster_volume.spacing
    img = nib.Nifti1Image(a.T, affine=np.diag([sx, sy, sz, 1.0]))  # NIfTI is [x, y, z]
    p = tmp_path / "lobster.nii.gz"
    nib.save(img, str(p))

    loaded = nib.load(str(p))
    data = np.asanyarray(loaded.dataobj)  # on-disk dtype, [x, y, z], Fortran order
    assert data.dtype == np.dtype(dtype) and data.shape == (301, 324, 56)
    vol = lipvol.Volume.from_numpy(data.T, spacing=tuple(float(z) for z in loaded.header.get_zooms()))
    assert vol.spacing == pytest.approx((sx, sy, sz))
    # The same data through lipvol's own reader (.npy).
    npy = tmp_path / "lobster.npy"
    np.save(npy, a)
    mine = lipvol.open(npy, spacing=vol.spacing)
    assert_same(render(vol), render(mine))
    if dtype == np.uint8:
        # NIfTI stores zooms as float32 (1.4 becomes 1.39999998): with the exact spacing the
        # nibabel array renders as the NRRD file does.
        exact = lipvol.Volume.from_numpy(data.T, spacing=lobster_volume.spacing)
        assert exact.zero_copy
        assert_same(render(exact), render(lobster_volume))


def test_nibabel_get_fdata_is_float64(tmp_path, lobster_volume):
    nib = pytest.importorskip("nibabel")
    a = lobster_volume.to_numpy()
    p = tmp_path / "l.nii"
    nib.save(nib.Nifti1Image(a.T, affine=np.diag([1.0, 1.0, 1.4, 1.0])), str(p))
    f = nib.load(str(p)).get_fdata()  # nibabel scales to float64 itself
    vol = lipvol.Volume.from_numpy(f.T, spacing=(1, 1, 1.4))
    assert vol.dtype == np.float64  # kept as given
    assert_same(render(vol), render(lobster_volume))


# --- tifffile ------------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32])
def test_tifffile_stack(tmp_path, lobster_volume, dtype):
    tifffile = pytest.importorskip("tifffile")
    a = lobster_volume.to_numpy().astype(dtype)  # pages are z, each page [y, x]
    p = tmp_path / "lobster.tif"
    tifffile.imwrite(str(p), a, compression="zlib" if dtype == np.uint16 else None)
    stack = tifffile.imread(str(p))
    assert stack.shape == a.shape and stack.dtype == np.dtype(dtype)
    vol = lipvol.Volume.from_numpy(stack, spacing=lobster_volume.spacing)
    raw = tmp_path / "lobster.raw"
    a.tofile(raw)
    nz, ny, nx = a.shape
    mine = lipvol.open(raw, dims=(nx, ny, nz), dtype=np.dtype(dtype).name, spacing=lobster_volume.spacing)
    assert_same(render(vol), render(mine))
    assert_same(render(vol), render(lobster_volume))


def test_tifffile_memmap_is_zero_copy(tmp_path, lobster_volume):
    tifffile = pytest.importorskip("tifffile")
    a = lobster_volume.to_numpy()
    p = tmp_path / "l.tif"
    tifffile.imwrite(str(p), a)  # uncompressed, contiguous: memory-mappable
    mm = tifffile.memmap(str(p))
    vol = lipvol.Volume.from_numpy(mm, spacing=lobster_volume.spacing)
    assert vol.zero_copy
    assert_same(render(vol), render(lobster_volume))
