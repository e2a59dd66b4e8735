"""lipvol.open_zarr and lipvol.dask.render of a Zarr path, on stores written by zarr-python
(Zarr v2 and v3, several dtypes, byte orders and chunkings) and OME-Zarr images written by
ome-zarr-py (NGFF 0.4 in Zarr v2, 0.5 in Zarr v3, three levels). What is read must equal
``Volume.from_numpy`` of the same samples with the metadata's spacing and origin: the same
samples, grid and render depth bit for bit. Hand-written NGFF metadata checks what
ome-zarr-py does not write (multiscale-wide transformations, mixed units, refusals)."""

import json
import pathlib

import numpy as np
import pytest

import lipvol

zarr = pytest.importorskip("zarr")
ome_writer = pytest.importorskip("ome_zarr.writer")
ome_format = pytest.importorskip("ome_zarr.format")

CAM = lipvol.Camera.orbit(azimuth=-40, elevation=25, distance=80.0)


def blobs(shape, seed=3):
    """A few Gaussian blobs scaled to 0..1 (float64): surfaces at thresholds in (0, 1)."""
    rng = np.random.default_rng(seed)
    z, y, x = np.meshgrid(*[np.arange(n, dtype=np.float64) for n in shape], indexing="ij")
    f = np.zeros(shape)
    for _ in range(5):
        c = rng.uniform(0.2, 0.8, 3) * np.array(shape)
        r = rng.uniform(0.2, 0.3) * min(shape)
        f += np.exp(-((z - c[0]) ** 2 + (y - c[1]) ** 2 + (x - c[2]) ** 2) / (2 * r * r))
    return f / f.max()


def as_dtype(f, dtype):
    dtype = np.dtype(dtype)
    if dtype.kind == "f":
        return f.astype(dtype)
    hi = min(np.iinfo(dtype).max, 60000)
    return np.round(f * hi).astype(dtype)


def depth_bits(vol, iso, camera=None, w=64, h=56):
    # The default camera frames the surface at iso, whatever the grid.
    res = lipvol.Renderer(vol).render(iso, camera=camera, width=w, height=h)
    return res, res.depth.view(np.uint32)


def assert_same_volume(got, want_array, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), iso_frac=0.5):
    """``got`` (from open_zarr) equals Volume.from_numpy(want_array, spacing, origin)."""
    want = lipvol.Volume.from_numpy(want_array, spacing=spacing, origin=origin)
    assert got.shape == want.shape and got.dtype == want.dtype
    assert got.spacing == pytest.approx(want.spacing, rel=0, abs=0)
    assert got.origin == pytest.approx(want.origin, rel=0, abs=0)
    assert np.array_equal(got.to_numpy(), want.to_numpy())
    lo, hi = want.value_range
    iso = lo + iso_frac * (hi - lo)
    a, da_ = depth_bits(got, iso)
    b, db = depth_bits(want, iso)
    assert np.isfinite(b.depth).sum() > b.depth.size // 20, "too few hits: the test would test nothing"
    assert np.array_equal(da_, db), f"{(da_ != db).sum()} depths differ"
    assert np.array_equal(a.image, b.image)


# --- plain Zarr arrays --------------------------------------------------------------


@pytest.mark.parametrize("zarr_format", [2, 3])
@pytest.mark.parametrize(
    "dtype, chunks",
    [
        ("uint8", (8, 8, 8)),
        ("int16", (5, 18, 7)),
        (">u2", (20, 3, 22)),  # big-endian on disk: read into native order
        ("float32", (20, 18, 22)),  # one chunk
        ("float64", (3, 4, 5)),
        ("uint32", (7, 6, 11)),
        ("int8", (16, 16, 16)),
        ("bool", (9, 9, 9)),
    ],
)
def test_plain_arrays_equal_from_numpy(tmp_path, zarr_format, dtype, chunks):
    f = blobs((20, 18, 22))
    arr = f > 0.5 if dtype == "bool" else as_dtype(f, dtype)
    path = tmp_path / "a.zarr"
    z = zarr.create_array(str(path), shape=arr.shape, chunks=chunks, dtype=arr.dtype, zarr_format=zarr_format)
    z[:] = arr
    vol = lipvol.open_zarr(path)
    assert vol.info["format"] == "zarr" and vol.info["source"] == str(path)
    assert any(f"Zarr v{zarr_format} array" in n for n in vol.info["notes"]), vol.info["notes"]
    # from_numpy reads a bool array as uint8 0/1 and a big-endian one in native order, as
    # open_zarr must.
    assert_same_volume(vol, arr)
    # Spacing and origin given by the caller replace the (absent) metadata.
    vol = lipvol.open_zarr(str(path), spacing=(0.5, 2.0, 1.25), origin=(-3.0, 1.0, 7.5))
    assert vol.spacing == (0.5, 2.0, 1.25) and vol.origin == (-3.0, 1.0, 7.5)


def test_arrays_in_groups_open_zarr_objects_and_squeezed_axes(tmp_path):
    arr = as_dtype(blobs((14, 16, 12), seed=4), "uint16")
    g = zarr.open_group(str(tmp_path / "g.zarr"), mode="w", zarr_format=3)
    g.create_array("vol", shape=arr.shape, chunks=(7, 8, 6), dtype=arr.dtype)[:] = arr
    # Leading length-1 axes (t, c in NumPy's order) are squeezed.
    g.create_array("tc", shape=(1, 1) + arr.shape, chunks=(1, 1, 7, 8, 6), dtype=arr.dtype)[:] = arr[None, None]
    g.create_array("flat", shape=(4, 5), dtype="u1")
    assert_same_volume(lipvol.open_zarr(tmp_path / "g.zarr", component="vol"), arr)
    assert_same_volume(lipvol.open_zarr(tmp_path / "g.zarr", component="tc"), arr)
    assert_same_volume(lipvol.open_zarr(g["vol"]), arr)  # an open zarr.Array
    assert_same_volume(lipvol.open_zarr(g, component="vol"), arr)  # an open zarr.Group
    assert_same_volume(lipvol.open_zarr(str(tmp_path / "g.zarr" / "vol")), arr)  # the array's own path
    # A store object (here in memory; fsspec URLs and stores go the same way).
    mem = zarr.storage.MemoryStore()
    zarr.create_array(mem, shape=arr.shape, chunks=(5, 5, 5), dtype=arr.dtype, zarr_format=2)[:] = arr
    vol = lipvol.open_zarr(mem)
    assert_same_volume(vol, arr)
    assert vol.info["source"] is None and vol.info["format"] == "zarr"
    # v3 dimension_names in another order: transposed to [z, y, x].
    t = zarr.create_array(
        str(tmp_path / "xyz.zarr"), shape=arr.T.shape, chunks=(6, 8, 7), dtype=arr.dtype, dimension_names=["x", "y", "z"]
    )
    t[:] = arr.T
    assert_same_volume(lipvol.open_zarr(tmp_path / "xyz.zarr"), arr)


def test_nan_fill_and_replace_nan(tmp_path):
    # Chunks never written read as the fill value: NaN here, refused as from_numpy refuses
    # it unless replace_nan says what to put there.
    arr = blobs((12, 12, 12)).astype(np.float32)
    z = zarr.create_array(str(tmp_path / "n.zarr"), shape=(12, 12, 24), chunks=(12, 12, 12), dtype="f4", fill_value=np.nan)
    z[:, :, :12] = arr
    with pytest.raises(ValueError, match="NaN"):
        lipvol.open_zarr(tmp_path / "n.zarr")
    vol = lipvol.open_zarr(tmp_path / "n.zarr", replace_nan=0.0)
    want = np.zeros((12, 12, 24), np.float32)
    want[:, :, :12] = arr
    assert np.array_equal(vol.to_numpy(), want)


# --- OME-Zarr written by ome-zarr-py ----------------------------------------------------

SCALE = {"z": 2.0, "y": 0.5, "x": 0.75}


def write_ome(path, arr, fmt, axes="zyx", chunks=(8, 8, 8), dims=None):
    g = zarr.open_group(str(path), mode="w", zarr_format=fmt.zarr_format)
    ome_writer.write_image(
        arr,
        g,
        scale_factors=(2, 4),  # three levels
        axes=axes,
        fmt=fmt,
        scale={a: SCALE.get(a, 1.0) for a in axes},
        axes_units={a: "micrometer" for a in "zyx" if a in axes},
        storage_options={"chunks": chunks},
    )
    return g


def ngff(path):
    """The multiscale metadata as stored, read as JSON by hand (not by lipvol)."""
    p = pathlib.Path(path)
    if (p / "zarr.json").is_file():
        return json.loads((p / "zarr.json").read_text())["attributes"]["ome"]["multiscales"][0]
    return json.loads((p / ".zattrs").read_text())["multiscales"][0]


FORMATS = [pytest.param(ome_format.FormatV04(), id="ngff0.4-zarr2"), pytest.param(ome_format.FormatV05(), id="ngff0.5-zarr3")]


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("dtype", ["uint8", "uint16", "float32"])
def test_ome_zarr_levels_equal_from_numpy(tmp_path, fmt, dtype):
    arr = as_dtype(blobs((24, 40, 36), seed=7), dtype)
    path = tmp_path / "img.ome.zarr"
    write_ome(path, arr, fmt)
    meta = ngff(path)
    assert len(meta["datasets"]) == 3
    # Level 0: the scale asked for, origin 0.
    vol = lipvol.open_zarr(path)
    assert vol.info["format"] == "ome-zarr"
    assert vol.spacing == (SCALE["x"], SCALE["y"], SCALE["z"]) and vol.origin == (0.0, 0.0, 0.0)
    assert any("micrometer" in n for n in vol.info["notes"]), vol.info["notes"]
    assert_same_volume(vol, arr, (0.75, 0.5, 2.0))
    # Every level: the samples ome-zarr-py wrote, where its metadata (scale, translation;
    # [z, y, x]) puts them.
    for i, d in enumerate(meta["datasets"]):
        samples = zarr.open_group(str(path), mode="r")[d["path"]][...]
        (s,) = [t["scale"] for t in d["coordinateTransformations"] if t["type"] == "scale"]
        tr = [t["translation"] for t in d["coordinateTransformations"] if t["type"] == "translation"]
        tr = tr[0] if tr else [0.0, 0.0, 0.0]
        vol = lipvol.open_zarr(path, level=i)
        assert vol.shape == samples.shape
        assert_same_volume(vol, samples, s[::-1], tr[::-1])
        assert f"level {i}" in vol.info["notes"][0]


@pytest.mark.parametrize("fmt", FORMATS)
def test_level_chosen_by_max_memory(tmp_path, fmt):
    arr = as_dtype(blobs((24, 40, 36), seed=8), "uint16")
    path = tmp_path / "img.ome.zarr"
    write_ome(path, arr, fmt)
    g = zarr.open_group(str(path), mode="r")
    names = [d["path"] for d in ngff(path)["datasets"]]
    sizes = [g[n].nbytes for n in names]
    assert sizes[0] > sizes[1] > sizes[2]
    for budget, want in (
        (sizes[0], 0),  # exactly fits: the full level
        (sizes[0] - 1, 1),
        (sizes[1], 1),
        (sizes[1] - 1, 2),
        (sizes[2], 2),
        (10**12, 0),
    ):
        vol = lipvol.open_zarr(path, max_memory=budget)
        assert vol.shape == g[names[want]].shape, (budget, want)
        assert f"level {want}" in vol.info["notes"][0] and "max_memory" in vol.info["notes"][0]
    with pytest.raises(MemoryError, match=r"no level of .* fits max_memory=\d+.*levels' samples take 0: "):
        lipvol.open_zarr(path, max_memory=sizes[2] - 1)
    # An explicit level that does not fit is refused, not swapped for another.
    with pytest.raises(MemoryError, match=r"level 0 of .* needs .* more than max_memory"):
        lipvol.open_zarr(path, level=0, max_memory=sizes[1])
    assert lipvol.open_zarr(path, level=2, max_memory=sizes[2]).shape == g[names[2]].shape


@pytest.mark.parametrize("fmt", FORMATS)
def test_ome_zarr_time_and_channel_axes(tmp_path, fmt):
    arr = as_dtype(blobs((16, 20, 18), seed=2), "uint8")
    write_ome(tmp_path / "tc1.zarr", arr[None, None], fmt, axes="tczyx", chunks=(1, 1, 8, 8, 8))
    vol = lipvol.open_zarr(tmp_path / "tc1.zarr")
    assert_same_volume(vol, arr, (0.75, 0.5, 2.0))
    two = np.stack([arr, arr[::-1]])
    write_ome(tmp_path / "c2.zarr", two, fmt, axes="czyx", chunks=(1, 8, 8, 8))
    with pytest.raises(lipvol.FileFormatError, match=r"axis 'c' \(channel\) of level .* has 2 samples: lipvol renders one scalar volume"):
        lipvol.open_zarr(tmp_path / "c2.zarr")


# --- hand-written NGFF metadata ---------------------------------------------------------


def hand_ome(path, levels, axes, ms_transforms=None, zarr_format=2, version="0.4"):
    """An OME-Zarr group written with zarr-python alone: ``levels`` = [(array, transforms)]."""
    g = zarr.open_group(str(path), mode="w", zarr_format=zarr_format)
    datasets = []
    for i, (a, tf) in enumerate(levels):
        g.create_array(str(i), shape=a.shape, chunks=tuple(max(1, n // 2) for n in a.shape), dtype=a.dtype)[:] = a
        datasets.append({"path": str(i), "coordinateTransformations": tf})
    ms = {"version": version, "axes": axes, "datasets": datasets}
    if ms_transforms is not None:
        ms["coordinateTransformations"] = ms_transforms
    if zarr_format == 3:
        del ms["version"]
        g.attrs["ome"] = {"version": version, "multiscales": [ms]}
    else:
        g.attrs["multiscales"] = [ms]
    return g


ZYX_UM = [{"name": n, "type": "space", "unit": "micrometer"} for n in "zyx"]


@pytest.mark.parametrize("zarr_format, version", [(2, "0.4"), (3, "0.5")])
def test_multiscale_wide_transformations_compose(tmp_path, zarr_format, version):
    arr = as_dtype(blobs((12, 14, 16), seed=11), "uint8")
    t0 = [{"type": "scale", "scale": [3.0, 2.0, 0.5]}, {"type": "translation", "translation": [1.0, -2.0, 4.0]}]
    wide = [{"type": "scale", "scale": [2.0, 1.0, 4.0]}, {"type": "translation", "translation": [10.0, 20.0, 30.0]}]
    hand_ome(tmp_path / "w.zarr", [(arr, t0)], ZYX_UM, wide, zarr_format, version)
    vol = lipvol.open_zarr(tmp_path / "w.zarr")
    # world = wide_scale * (scale * i + translation) + wide_translation, per axis (z, y, x):
    #   z: 2*(3 i + 1) + 10 = 6 i + 12;  y: 1*(2 i - 2) + 20 = 2 i + 18;  x: 4*(0.5 i + 4) + 30 = 2 i + 46
    assert vol.spacing == (2.0, 2.0, 6.0) and vol.origin == (46.0, 18.0, 12.0)
    assert_same_volume(vol, arr, (2.0, 2.0, 6.0), (46.0, 18.0, 12.0))


def test_mixed_units_are_converted_to_the_smallest(tmp_path):
    arr = as_dtype(blobs((10, 12, 14), seed=12), "uint8")
    axes = [
        {"name": "z", "type": "space", "unit": "millimeter"},
        {"name": "y", "type": "space", "unit": "micrometer"},
        {"name": "x", "type": "space", "unit": "micrometer"},
    ]
    tf = [{"type": "scale", "scale": [0.002, 1.5, 1.0]}, {"type": "translation", "translation": [0.5, 0.0, 0.0]}]
    hand_ome(tmp_path / "u.zarr", [(arr, tf)], axes)
    vol = lipvol.open_zarr(tmp_path / "u.zarr")
    assert vol.spacing == pytest.approx((1.0, 1.5, 2.0)) and vol.origin == pytest.approx((0.0, 0.0, 500.0))
    assert any("converted to micrometer" in n for n in vol.info["notes"])
    axes[2]["unit"] = "second"
    hand_ome(tmp_path / "bad.zarr", [(arr, tf)], axes)
    with pytest.raises(lipvol.FileFormatError, match="different units .* give spacing= and origin="):
        lipvol.open_zarr(tmp_path / "bad.zarr")
    # Given spacing and origin, the units do not matter.
    assert lipvol.open_zarr(tmp_path / "bad.zarr", spacing=1, origin=(0, 0, 0)).spacing == (1.0, 1.0, 1.0)


def test_old_ngff_without_axes_implies_tczyx(tmp_path):
    arr = as_dtype(blobs((10, 11, 12), seed=13), "uint8")
    g = zarr.open_group(str(tmp_path / "v01.zarr"), mode="w", zarr_format=2)
    g.create_array("0", shape=(1, 1) + arr.shape, dtype="u1")[:] = arr[None, None]
    g.attrs["multiscales"] = [{"version": "0.1", "datasets": [{"path": "0"}]}]
    assert_same_volume(lipvol.open_zarr(tmp_path / "v01.zarr"), arr)


# --- refusals -------------------------------------------------------------------------------


def test_refusals_name_the_store_and_the_problem(tmp_path):
    arr = as_dtype(blobs((8, 8, 8)), "uint8")
    with pytest.raises(FileNotFoundError, match="no such file"):
        lipvol.open_zarr(tmp_path / "missing.zarr")
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "a.txt").write_text("x")
    with pytest.raises(lipvol.FileFormatError, match=r"plain: is not a Zarr array or group: it holds no zarr.json"):
        lipvol.open_zarr(tmp_path / "plain")
    with pytest.raises(lipvol.FileFormatError, match=r"a.txt: is a file, not a Zarr store"):
        lipvol.open_zarr(tmp_path / "plain" / "a.txt")
    # Unsupported dtypes: named, with how to convert.
    for dt in ("int64", "float16", "complex64"):
        z = zarr.create_array(str(tmp_path / f"{dt}.zarr"), shape=(4, 4, 4), dtype=dt)
        with pytest.raises(lipvol.FileFormatError, match=rf"holds {dt} samples; lipvol reads uint8.*astype\(numpy.float32\)"):
            lipvol.open_zarr(tmp_path / f"{dt}.zarr")
        del z
    # Too few or too many axes of a plain array.
    zarr.create_array(str(tmp_path / "2d.zarr"), shape=(4, 5), dtype="u1")
    with pytest.raises(lipvol.FileFormatError, match=r"2 dimension\(s\) with shape \(4, 5\)"):
        lipvol.open_zarr(tmp_path / "2d.zarr")
    zarr.create_array(str(tmp_path / "4d.zarr"), shape=(3, 4, 5, 6), dtype="u1")
    with pytest.raises(lipvol.FileFormatError, match=r"axis 'dim_0' .* has 3 samples"):
        lipvol.open_zarr(tmp_path / "4d.zarr")
    # A group without multiscales: lists what it holds.
    g = zarr.open_group(str(tmp_path / "g.zarr"), mode="w")
    g.create_array("vol", shape=(4, 4, 4), dtype="u1")
    g.create_group("sub")
    with pytest.raises(lipvol.FileFormatError, match=r"without OME-Zarr multiscales .* component= \(arrays: vol; groups: sub\)"):
        lipvol.open_zarr(tmp_path / "g.zarr")
    with pytest.raises(lipvol.FileFormatError, match=r"has no array or group 'nope' \(arrays: vol"):
        lipvol.open_zarr(tmp_path / "g.zarr", component="nope")
    # Levels: out of range, not an integer; max_memory not a number of bytes.
    hand_ome(tmp_path / "o.zarr", [(arr, [{"type": "scale", "scale": [1.0, 1.0, 1.0]}])], ZYX_UM)
    with pytest.raises(ValueError, match=r"has 1 level\(s\) \(0 to 0\); no level 3"):
        lipvol.open_zarr(tmp_path / "o.zarr", level=3)
    with pytest.raises(TypeError, match="level must be an integer"):
        lipvol.open_zarr(tmp_path / "o.zarr", level="0")
    with pytest.raises(TypeError, match=r"max_memory must be a number of bytes or a size"):
        lipvol.open_zarr(tmp_path / "o.zarr", max_memory=[2])
    with pytest.raises(ValueError, match=r"max_memory: '2Q' is not a memory size"):
        lipvol.open_zarr(tmp_path / "o.zarr", max_memory="2Q")
    with pytest.raises(ValueError, match="max_memory 0 is invalid: give at least 1 byte"):
        lipvol.open_zarr(tmp_path / "o.zarr", max_memory=0)
    # A size as a string, as --max-memory takes it.
    assert lipvol.open_zarr(tmp_path / "o.zarr", max_memory="2G").shape == arr.shape
    # NGFF metadata lipvol cannot use.
    cases = [
        ([{"name": "y", "type": "space"}, {"name": "x", "type": "space"}, {"name": "c", "type": "channel"}],
         [{"type": "scale", "scale": [1.0, 1.0, 1.0]}], r"3 spatial axes \(z, y, x\); the image's axes are y \(space\), x \(space\), c \(channel\)"),
        (ZYX_UM, [{"type": "scale", "path": "s.bin"}], r"the scale is given by \['path'\] .* inline only"),
        (ZYX_UM, [{"type": "affine", "affine": []}], r"'affine'.* not supported \(lipvol reads scale and translation\)"),
        (ZYX_UM, [{"type": "scale", "scale": [1.0, 1.0]}], r"must list 3 numbers"),
        (ZYX_UM, [{"type": "scale", "scale": [1.0, -1.0, 1.0]}], r"scale .* is not positive"),
        (ZYX_UM[:2], [{"type": "scale", "scale": [1.0, 1.0, 1.0]}], r"names 2 axes but the array has 3"),
    ]
    for i, (axes, tf, msg) in enumerate(cases):
        p = tmp_path / f"bad{i}.zarr"
        hand_ome(p, [(arr, tf)], axes)
        with pytest.raises(lipvol.FileFormatError, match=msg):
            lipvol.open_zarr(p)
        with pytest.raises(lipvol.FileFormatError, match=str(p).replace("\\", "\\\\")):
            lipvol.open_zarr(p)
    g = hand_ome(tmp_path / "gone.zarr", [(arr, [{"type": "scale", "scale": [1.0, 1.0, 1.0]}])], ZYX_UM)
    ms = dict(g.attrs)["multiscales"]
    ms[0]["datasets"][0]["path"] = "missing"
    g.attrs["multiscales"] = ms
    with pytest.raises(lipvol.FileFormatError, match=r"level 0 names array 'missing', which the group does not hold"):
        lipvol.open_zarr(tmp_path / "gone.zarr")


def test_the_cli_readers_refuse_zarr_naming_open_zarr(tmp_path):
    # lipvol.open (the Rust readers, as the CLI) refuses a store and says where to open it.
    z = zarr.create_array(str(tmp_path / "a.zarr"), shape=(4, 4, 4), dtype="u1", zarr_format=2)
    del z
    zarr.create_array(str(tmp_path / "v3"), shape=(4, 4, 4), dtype="u1", zarr_format=3)
    for p in (tmp_path / "a.zarr", tmp_path / "v3", tmp_path / "v3" / "zarr.json"):
        with pytest.raises(lipvol.FileFormatError, match=r"is a Zarr store .* lipvol.open_zarr\(path\)"):
            lipvol.open(p)


# --- lipvol.dask.render of a path -------------------------------------------------------


@pytest.mark.parametrize("where", ["in-process", "cluster"])  # in-process first: before the cluster exists
def test_dask_render_of_a_path_equals_the_in_memory_level(tmp_path, request, where):
    # On a LocalCluster the workers read the Zarr chunks from the store themselves.
    da = pytest.importorskip("dask.array")
    import lipvol.dask as ldask

    c = request.getfixturevalue("dask_client") if where == "cluster" else None
    if c is None:
        distributed = pytest.importorskip("distributed")
        try:
            distributed.get_client()
            pytest.skip("a distributed client is current in this process: the in-process case would use it")
        except ValueError:
            pass

    arr = as_dtype(blobs((24, 40, 36), seed=7), "uint16")
    for fmt in (ome_format.FormatV04(), ome_format.FormatV05()):
        path = tmp_path / f"img{fmt.version}.zarr"
        write_ome(path, arr, fmt, chunks=(8, 16, 12))
        for kw in ({}, {"level": 1}, {"max_memory": zarr.open_group(str(path), mode="r")["s1"].nbytes}):
            want_vol = lipvol.open_zarr(path, **kw)
            lo, hi = want_vol.value_range
            iso = lo + 0.45 * (hi - lo)
            want = lipvol.Renderer(want_vol).render(iso, camera=CAM, width=60, height=48)
            got = ldask.render(path, iso, camera=CAM, width=60, height=48, client=c, **kw)
            assert np.isfinite(want.depth).sum() > 100
            assert np.array_equal(got.depth.view(np.uint32), want.depth.view(np.uint32)), kw
            assert np.array_equal(got.image, want.image)
            # One block per Zarr chunk of the level (a one-sample last chunk owns no cell).
            shape = want_vol.shape
            per_axis = [-(-(n - 1) // c) for n, c in zip(shape, (8, 16, 12))]
            assert got.stats["blocks"] == np.prod(per_axis), (got.stats["blocks"], per_axis)
        # Blocks of another size than the store's chunks.
        got = ldask.render(path, iso, camera=CAM, width=60, height=48, client=c, chunks=(12, 20, 18), **kw)
        assert np.array_equal(got.depth.view(np.uint32), want.depth.view(np.uint32))
        assert got.stats["blocks"] == np.prod([-(-(n - 1) // c) for n, c in zip(shape, (12, 20, 18))])
        # Given spacing/origin replace the metadata's.
        got = ldask.render(
            str(path), 3000.0, camera=CAM, width=40, height=40, client=c, spacing=(1, 1, 1), origin=(0, 0, 0)
        )
        if c is not None:
            assert got.stats["workers"] == 2
        want = lipvol.Renderer(lipvol.Volume.from_numpy(arr)).render(3000.0, camera=CAM, width=40, height=40)
        assert np.array_equal(got.depth.view(np.uint32), want.depth.view(np.uint32))
    # Refusals: the level options on a dask.array; open_zarr's refusals through render.
    with pytest.raises(TypeError, match=r"chunks, level: these pick the level, image or blocks of a Zarr store"):
        ldask.render(da.from_array(arr, chunks=12), 100.0, level=1, chunks=6, client=c)
    with pytest.raises(MemoryError, match="no level of"):
        ldask.render(path, 100.0, max_memory=10, client=c)
    with pytest.raises(FileNotFoundError):
        ldask.render(tmp_path / "missing.zarr", 100.0, client=c)


def test_readme_zarr_example_runs(tmp_path):
    # The README's Zarr lines, as written, in a fresh interpreter (no cluster: dask.render
    # runs in that process) in a scratch directory; then what their comments say.
    import subprocess
    import sys
    import textwrap

    readme = (pathlib.Path(__file__).resolve().parents[2] / "README.md").read_text()
    start = readme.index("# Zarr v2/v3 and OME-Zarr")
    example = readme[start : readme.index("\n\n", start)]
    code = textwrap.dedent(
        """
        import numpy as np, lipvol, lipvol.dask
        z, y, x = np.mgrid[-1:1:96j, -1:1:96j, -1:1:96j]
        blob = (np.sin(4 * x) + np.sin(5 * y) + np.sin(6 * z) + 3 * (x*x + y*y + z*z)).astype(np.float32)
        """
    ) + example + textwrap.dedent(
        """
        assert lipvol.open_zarr("blob.zarr").shape == (96, 96, 96)
        assert np.array_equal(lipvol.open_zarr("blob.zarr").to_numpy(), blob)
        assert preview.shape == (96, 48, 48) and preview.spacing == (2.0, 2.0, 1.0), (preview.shape, preview.spacing)
        want = lipvol.Renderer(lipvol.Volume.from_numpy(blob)).render(2.0, width=256, height=256)
        assert np.array_equal(res.depth.view(np.uint32), want.depth.view(np.uint32))
        assert np.isfinite(want.depth).mean() > 0.2
        print("ok")
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_level_opened_by_its_own_path_keeps_its_placement(tmp_path, fmt):
    # dask.array.from_zarr(path, component="0") users open a level directly: its spacing
    # and origin still come from the image's metadata, not a silent 1 and 0.
    arr = as_dtype(blobs((24, 40, 36), seed=9), "uint8")
    path = tmp_path / "img.ome.zarr"
    write_ome(path, arr, fmt)
    for i in range(3):
        name = ngff(path)["datasets"][i]["path"]
        want = lipvol.open_zarr(path, level=i)
        for got in (
            lipvol.open_zarr(path / name),
            lipvol.open_zarr(path, component=name),
            lipvol.open_zarr(zarr.open_group(str(path), mode="r")[name]),
        ):
            assert got.spacing == want.spacing and got.origin == want.origin and got.shape == want.shape
            assert np.array_equal(got.to_numpy(), want.to_numpy())
            assert any("placed by its image's multiscales" in n for n in got.info["notes"])
    assert lipvol.open_zarr(path / name, level=2).shape == want.shape
    with pytest.raises(ValueError, match=r"is level 2 of its OME-Zarr image; level=0 asks for another"):
        lipvol.open_zarr(path / name, level=0)
    # A store's metadata file names its directory.
    meta_file = "zarr.json" if fmt.zarr_format == 3 else ".zattrs"
    assert lipvol.open_zarr(path / meta_file).shape == arr.shape
