"""Volume.from_numpy: every dtype and memory order, zero-copy, properties."""

import numpy as np
import pytest

import lipvol

DTYPES = [np.uint8, np.int8, np.uint16, np.int16, np.uint32, np.int32, np.float32, np.float64]


def blob(dtype, shape=(10, 12, 14)):
    """A smooth blob with values 0..100 (fits every supported type), ``[z, y, x]``."""
    nz, ny, nx = shape
    z, y, x = np.meshgrid(
        np.linspace(-1, 1, nz), np.linspace(-1, 1, ny), np.linspace(-1, 1, nx), indexing="ij"
    )
    v = 100.0 * np.exp(-2.0 * (x * x + 1.5 * y * y + 0.7 * z * z))
    if np.issubdtype(dtype, np.integer):
        v = np.round(v)
    return v.astype(dtype)


def test_supported_dtypes_are_the_cores():
    assert lipvol.DTYPES == tuple(np.dtype(d).name for d in DTYPES)


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: np.dtype(d).name)
def test_every_dtype_zero_copy(dtype):
    a = blob(dtype)
    v = lipvol.Volume.from_numpy(a, spacing=(0.5, 1, 2), origin=(1, 2, 3))
    assert v.dtype == np.dtype(dtype)
    assert v.shape == a.shape
    assert v.dims == (a.shape[2], a.shape[1], a.shape[0])
    assert v.spacing == (0.5, 1.0, 2.0)
    assert v.origin == (1.0, 2.0, 3.0)
    assert v.bounds == ((1.0, 2.0, 3.0), (1.0 + 13 * 0.5, 2.0 + 11, 3.0 + 9 * 2))
    assert v.value_range == (float(a.min()), float(a.max()))
    assert v.nbytes == a.nbytes
    assert v.zero_copy
    out = v.to_numpy()
    assert out is a
    assert np.shares_memory(out, a)
    assert v.info["format"] == "numpy" and v.info["source"] is None


def test_zero_copy_really_shares_memory():
    a = blob(np.float32)
    v = lipvol.Volume.from_numpy(a)
    r = lipvol.Renderer(v)
    before = r.render(50.0, width=48, height=40)
    # The volume reads `a` itself: a change to `a` shows in value_range at once.
    old = a[3, 4, 5]
    a[3, 4, 5] = 1000.0
    assert v.value_range[1] == 1000.0
    a[3, 4, 5] = old
    # A new renderer over the restored data renders exactly as before.
    again = lipvol.Renderer(v).render(50.0, width=48, height=40)
    np.testing.assert_array_equal(before.image, again.image)


def _layouts(a):
    """(name, array holding the same logical values as `a`, whether lipvol can use it in place)."""
    f = np.asfortranarray(a)
    big = a.astype(a.dtype.newbyteorder(">" if a.dtype.byteorder in "=<|" else "<"))
    padded = np.zeros((a.shape[0], a.shape[1], a.shape[2] * 2), a.dtype)
    padded[:, :, ::2] = a
    strided = padded[:, :, ::2]
    flipped_src = np.ascontiguousarray(a[::-1, :, ::-1])
    negative = flipped_src[::-1, :, ::-1]
    transposed = np.ascontiguousarray(a.transpose(2, 1, 0)).transpose(2, 1, 0)
    raw = np.zeros(a.nbytes + 1, np.uint8)
    unaligned = raw[1:].view(a.dtype).reshape(a.shape)
    unaligned[...] = a
    readonly = a.copy()
    readonly.flags.writeable = False
    layouts = [
        ("c", a, True),
        ("readonly", readonly, True),
        ("fortran", f, False),
        ("strided", strided, False),
        ("negative-strides", negative, False),
        ("transposed-view", transposed, False),
    ]
    if a.dtype.itemsize > 1:
        layouts.append(("byteswapped", big, False))
        layouts.append(("unaligned", unaligned, unaligned.flags.aligned))
    return layouts


@pytest.mark.parametrize("dtype", DTYPES, ids=lambda d: np.dtype(d).name)
def test_every_memory_order_gives_the_same_volume(dtype):
    a = blob(dtype)
    reference = lipvol.Renderer(lipvol.Volume.from_numpy(a)).render(50.0, width=40, height=32)
    for name, arr, in_place in _layouts(a):
        np.testing.assert_array_equal(arr, a)  # same logical values
        v = lipvol.Volume.from_numpy(arr)
        assert v.zero_copy == in_place, name
        assert v.dtype == np.dtype(dtype).newbyteorder("="), name  # never another type
        out = v.to_numpy()
        np.testing.assert_array_equal(out, a, err_msg=name)
        assert np.shares_memory(out, arr) == in_place, name
        if not in_place:
            assert out.flags.c_contiguous and not out.flags.writeable, name
            assert "copied once" in " ".join(v.info["notes"]), name
        img = lipvol.Renderer(v).render(50.0, width=40, height=32)
        np.testing.assert_array_equal(img.image, reference.image, err_msg=name)
        np.testing.assert_array_equal(img.depth, reference.depth, err_msg=name)


def test_subclasses_and_memmap(tmp_path):
    a = blob(np.int16)
    path = tmp_path / "vol.dat"
    mm = np.memmap(path, dtype=np.int16, mode="w+", shape=a.shape)
    mm[...] = a
    mm.flush()
    ro = np.memmap(path, dtype=np.int16, mode="r", shape=a.shape)
    v = lipvol.Volume.from_numpy(ro)
    assert v.zero_copy
    np.testing.assert_array_equal(v.to_numpy(), a)


def test_array_likes_are_accepted_without_type_change():
    nested = blob(np.float64).tolist()  # Python floats: NumPy makes float64
    v = lipvol.Volume.from_numpy(nested)
    assert v.dtype == np.float64
    with pytest.raises(TypeError, match="int64"):
        lipvol.Volume.from_numpy([[[1, 2], [3, 4]], [[5, 6], [7, 8]]])


def test_spacing_forms():
    a = blob(np.uint8)
    assert lipvol.Volume.from_numpy(a, spacing=2.5).spacing == (2.5, 2.5, 2.5)
    assert lipvol.Volume.from_numpy(a, spacing=np.array([1, 2, 3.5])).spacing == (1, 2, 3.5)
    assert lipvol.Volume.from_numpy(a, spacing=[1, 2, 3]).spacing == (1.0, 2.0, 3.0)
    assert lipvol.Volume.from_numpy(a).spacing == (1.0, 1.0, 1.0)
    assert lipvol.Volume.from_numpy(a).origin == (0.0, 0.0, 0.0)


def test_replace_nan():
    a = blob(np.float32)
    a[1, 2, 3] = np.nan
    a[2, 2, 2] = np.inf
    v = lipvol.Volume.from_numpy(a, replace_nan=-1.0)
    assert not v.zero_copy
    out = v.to_numpy()
    assert out[1, 2, 3] == -1.0 and out[2, 2, 2] == -1.0
    assert np.isnan(a[1, 2, 3])  # the caller's array is untouched
    assert "replaced 2 NaN/Inf" in v.info["notes"][0]
    assert not out.flags.writeable


def test_repr():
    v = lipvol.Volume.from_numpy(blob(np.uint16), spacing=(1, 1, 2))
    assert repr(v) == (
        "lipvol.Volume(shape=(10, 12, 14), dtype=uint16, spacing=(1.0, 1.0, 2.0), "
        "origin=(0.0, 0.0, 0.0), zero_copy=True)"
    )


def test_volume_outlives_the_callers_reference():
    import gc

    a = blob(np.float32)
    expected = a.copy()
    v = lipvol.Volume.from_numpy(a)
    r = lipvol.Renderer(v)
    del a, v
    gc.collect()
    np.testing.assert_array_equal(r.volume.to_numpy(), expected)
    r.render(50.0, width=16, height=16)


def oblique(seed=3):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    a = np.eye(4)
    a[:3, :3] = q @ np.diag([0.8, 1.1, 1.9])
    a[:3, 3] = rng.uniform(-20, 20, size=3)
    return a


def test_affine_places_an_oblique_grid():
    a = blob(np.float32)
    m = oblique()
    v = lipvol.Volume.from_numpy(a, affine=m)
    np.testing.assert_allclose(np.array(v.affine), m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v.spacing, np.linalg.norm(m[:3, :3], axis=0), rtol=1e-12)
    np.testing.assert_allclose(v.origin, m[:3, 3], rtol=0, atol=1e-12)
    # 3x4 is the same grid.
    v34 = lipvol.Volume.from_numpy(a, affine=m[:3])
    assert v34.affine == v.affine
    # A diagonal affine is spacing and origin.
    d = np.diag([0.5, 1.0, 2.0, 1.0])
    d[:3, 3] = (1, 2, 3)
    vd = lipvol.Volume.from_numpy(a, affine=d)
    vs = lipvol.Volume.from_numpy(a, spacing=(0.5, 1, 2), origin=(1, 2, 3))
    assert vd.affine == vs.affine
    np.testing.assert_array_equal(
        lipvol.Renderer(vd).render(50.0, width=40, height=32).depth,
        lipvol.Renderer(vs).render(50.0, width=40, height=32).depth,
    )


def test_affine_renders_as_the_same_grid_read_from_nifti(tmp_path):
    nib = pytest.importorskip("nibabel")
    a = blob(np.float32)
    m = oblique(5)
    p = tmp_path / "o.nii"
    nib.save(nib.Nifti1Image(a.T, m), str(p))  # nibabel holds [x, y, z]
    from_file = lipvol.open(p)
    m_file = np.array(from_file.affine)  # the sform as stored (float32-rounded)
    in_memory = lipvol.Volume.from_numpy(a, affine=m_file)
    assert in_memory.affine == from_file.affine
    want = lipvol.Renderer(from_file).render(50.0, width=48, height=40)
    got = lipvol.Renderer(in_memory).render(50.0, width=48, height=40)
    assert np.isfinite(want.depth).any()
    np.testing.assert_array_equal(got.depth, want.depth)
    np.testing.assert_array_equal(got.image, want.image)


@pytest.mark.parametrize(
    "affine, kwargs, needle",
    [
        (np.eye(4), {"spacing": 2.0}, "either affine or spacing"),
        (np.eye(4), {"origin": (1, 2, 3)}, "either affine or spacing"),
        (np.eye(3), {}, "4x4 or 3x4"),
        ([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]], {}, "last row"),
        (np.diag([1.0, 0.0, 1.0, 1.0]), {}, "column 1"),
        ([[1, 1, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0]], {}, "linearly dependent"),
        ([[1, 0, 0, float("nan")], [0, 1, 0, 0], [0, 0, 1, 0]], {}, "NaN"),
        ("eye", {}, "4x4 or 3x4"),
    ],
)
def test_bad_affines_are_refused(affine, kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        lipvol.Volume.from_numpy(blob(np.uint8), affine=affine, **kwargs)
