"""Renderer.trace reads its ray arrays in place (C-contiguous aligned float64) or converts
them once (other layouts and dtypes), checks them in parallel, and gives the same bits
whatever the layout; a bad row of a large batch is named by its index."""

import numpy as np
import pytest

import lipvol
from conftest import sphere_array


@pytest.fixture(scope="module")
def renderer():
    return lipvol.Renderer(lipvol.Volume.from_numpy(sphere_array(24)))


@pytest.fixture(scope="module")
def rays():
    """20000 rays (several of the tracer's chunks), most through the sphere's volume, with
    directions of random lengths; and their first hits at iso 60 from contiguous float64."""
    rng = np.random.default_rng(10)
    n = 20000
    origins = rng.uniform(-20, 43, (n, 3))
    targets = rng.uniform(3, 20, (n, 3))
    directions = (targets - origins) * rng.uniform(0.01, 50, (n, 1))
    return origins, directions


def ref(renderer, o, d, **kw):
    return renderer.trace(np.ascontiguousarray(o, np.float64), np.ascontiguousarray(d, np.float64), 60.0, **kw)


def same_bits(a, b):
    assert a.dtype == b.dtype == np.float64 and a.shape == b.shape
    np.testing.assert_array_equal(a.view(np.uint64), b.view(np.uint64))


def test_hits_are_found(renderer, rays):
    t = ref(renderer, *rays)
    assert 0.2 < np.isfinite(t).mean() < 0.95


def test_non_contiguous_layouts(renderer, rays):
    o, d = rays
    want = ref(renderer, o, d)
    # Columns of one (N, 6) array: rows 48 bytes apart.
    both = np.hstack([o, d])
    same_bits(renderer.trace(both[:, :3], both[:, 3:], 60.0), want)
    # Fortran order, reversed rows, every other row.
    same_bits(renderer.trace(np.asfortranarray(o), np.asfortranarray(d), 60.0), want)
    same_bits(renderer.trace(o[::-1], d[::-1], 60.0), want[::-1].copy())
    same_bits(renderer.trace(o[::2], d[::2], 60.0), want[::2].copy())
    # Transposed storage: (3, N).T
    same_bits(renderer.trace(np.ascontiguousarray(o.T).T, np.ascontiguousarray(d.T).T, 60.0), want)


def test_byte_order_alignment_and_read_only(renderer, rays):
    o, d = rays
    want = ref(renderer, o, d)
    same_bits(renderer.trace(o.astype(">f8"), d.astype(">f8"), 60.0), want)
    # An unaligned float64 buffer (offset by one byte) is copied, not read in place.
    buf = np.zeros(o.nbytes + 1, np.uint8)
    un = np.frombuffer(buf.data, dtype=np.float64, count=o.size, offset=1).reshape(o.shape)
    assert not un.flags.aligned
    un[...] = o
    same_bits(renderer.trace(un, d, 60.0), want)
    ro_o, ro_d = o.copy(), d.copy()
    ro_o.flags.writeable = False
    ro_d.flags.writeable = False
    same_bits(renderer.trace(ro_o, ro_d, 60.0), want)
    # The same array for both (read twice, borrowed twice).
    same_bits(renderer.trace(d, d, 60.0), ref(renderer, d, d))


def test_inputs_are_left_untouched_and_writable(renderer, rays):
    o, d = (a.copy() for a in rays)
    before = (o.copy(), d.copy())
    renderer.trace(o, d, 60.0, threads=2)
    np.testing.assert_array_equal(o, before[0])
    np.testing.assert_array_equal(d, before[1])
    o[0, 0] = 1.0  # no borrow is left behind
    assert o.flags.writeable and d.flags.writeable


@pytest.mark.parametrize("dtype", [np.float32, np.float16, np.int32, np.int64, np.uint16, np.int8])
def test_other_dtypes_convert_once(renderer, dtype):
    rng = np.random.default_rng(3)
    n = 9000
    if np.issubdtype(dtype, np.integer):
        lo = -20 if np.issubdtype(dtype, np.signedinteger) else 0
        o = rng.integers(lo, 44, (n, 3)).astype(dtype)
        d = rng.integers(-5, 6, (n, 3))
        d[np.all(d == 0, axis=1)] = [1, 2, 3]
        if not np.issubdtype(dtype, np.signedinteger):
            d = np.abs(d)
            d[np.all(d == 0, axis=1)] = [1, 2, 3]
        d = d.astype(dtype)
    else:
        o = rng.uniform(-20, 43, (n, 3)).astype(dtype)
        d = (rng.uniform(3, 20, (n, 3)) - o).astype(dtype)
    same_bits(renderer.trace(o, d, 60.0), ref(renderer, o.astype(np.float64), d.astype(np.float64)))
    # Mixed: float32 origins, int directions.
    same_bits(renderer.trace(o.astype(np.float32), d, 60.0), ref(renderer, o.astype(np.float32).astype(np.float64), d))


def test_broadcast_rows_are_not_materialised_but_trace_alike(renderer, rays):
    o, d = rays
    eye = np.array([40.0, -15.0, 30.0])
    dirs = np.array([11.5, 11.5, 11.5]) - eye + d * 0.01
    want = ref(renderer, np.tile(eye, (len(dirs), 1)), dirs)
    assert np.isfinite(want).any()
    same_bits(renderer.trace(eye, dirs, 60.0), want)
    same_bits(renderer.trace(eye[None, :], dirs, 60.0), want)
    same_bits(renderer.trace(list(eye), dirs, 60.0), want)
    one_dir = np.array([0.2, 0.3, 1.0])
    want = ref(renderer, o, np.tile(one_dir, (len(o), 1)))
    same_bits(renderer.trace(o, one_dir, 60.0), want)
    same_bits(renderer.trace(o, one_dir.astype(np.float32), 60.0), ref(renderer, o, np.tile(one_dir.astype(np.float32), (len(o), 1))))
    # Crossings and stats too.
    c = renderer.trace(eye, dirs, [50.0, 60.0], all_crossings=True)
    c_ref = renderer.trace(np.tile(eye, (len(dirs), 1)), dirs, [50.0, 60.0], all_crossings=True)
    for a, b in zip(c, c_ref):
        np.testing.assert_array_equal(a, b)
    _, s = renderer.trace(eye, dirs, 60.0, return_stats=True)
    _, s_ref = renderer.trace(np.tile(eye, (len(dirs), 1)), dirs, 60.0, return_stats=True)
    assert s["rays"] == s_ref["rays"] == len(dirs) and s["hit_rays"] == s_ref["hit_rays"]


@pytest.mark.parametrize("threads", [None, 1, 2])
def test_a_bad_row_in_a_large_batch_is_named(renderer, threads):
    n = 200_000
    o = np.zeros((n, 3))
    d = np.tile([1.0, 0.5, 0.25], (n, 1))
    d[123_457] = 0.0
    with pytest.raises(ValueError, match=r"^trace: ray 123457: direction has zero length$"):
        renderer.trace(o, d, 60.0, threads=threads)
    # The smallest bad index is named, whatever the chunks that find them.
    o[150_000, 1] = np.nan
    o[4097, 2] = np.inf
    with pytest.raises(ValueError, match=r"^trace: ray 4097: origin or direction is not finite$"):
        renderer.trace(o, d, 60.0, threads=threads)
    # The same in a non-contiguous float32 copy and with a broadcast origin.
    with pytest.raises(ValueError, match=r"ray 4097: origin or direction is not finite"):
        renderer.trace(np.asfortranarray(o.astype(np.float32)), d, 60.0, threads=threads)
    with pytest.raises(ValueError, match=r"^trace: ray 123457: direction has zero length$"):
        renderer.trace([0.0, 0.0, 0.0], d, 60.0, threads=threads)
    with pytest.raises(ValueError, match=r"^trace: ray 0: direction has zero length$"):
        renderer.trace(o[:5000], [0, 0, 0], 60.0, threads=threads)
    with pytest.raises(ValueError, match=r"^trace: ray 199999: direction has zero length$"):
        d[123_457] = 1.0
        d[-1] = 0.0
        renderer.trace(np.zeros(3), d, 60.0, threads=threads)


@pytest.mark.parametrize("method", lipvol.METHODS)
def test_a_views_rays_are_culled_like_its_render(renderer, method):
    # 160 x 128 = 20480 rays from one eye: enough for trace to cull them as a render culls
    # its tiles (exact methods); the distances are the render's depth either way.
    w, h = 160, 128
    cam = lipvol.Camera.orbit(30, 20)
    res = renderer.render(60.0, camera=cam, width=w, height=h, method=method)
    origins, dirs = cam.rays(renderer.volume, w, h, iso=60.0)
    t, stats = renderer.trace(origins, dirs, 60.0, method=method, return_stats=True)
    np.testing.assert_array_equal(t.astype(np.float32).reshape(h, w), res.depth)
    t1 = renderer.trace(origins[0], dirs, 60.0, method=method)
    same_bits(t1, t)
    if method in lipvol.EXACT_METHODS:
        assert stats["culled_rays"] > 0
        # Shuffled: each ray finds its own tile; the same distances.
        perm = np.random.default_rng(1).permutation(len(dirs))
        same_bits(renderer.trace(origins[0], dirs[perm], 60.0, method=method), t[perm])
    else:
        assert stats["culled_rays"] == 0


@pytest.mark.parametrize("method", ["lipschitz+", "dda"])
def test_culling_false_traces_every_ray_with_the_same_results(renderer, method):
    # The bundle of the test above, culled and not: the same bits (distances, image,
    # depth), and no ray culled with culling=False (the CLI's --culling off).
    w, h = 160, 128
    cam = lipvol.Camera.orbit(30, 20)
    origins, dirs = cam.rays(renderer.volume, w, h, iso=60.0)
    t, s = renderer.trace(origins, dirs, 60.0, method=method, return_stats=True)
    t_off, s_off = renderer.trace(origins, dirs, 60.0, method=method, return_stats=True, culling=False)
    same_bits(t_off, t)
    assert s["culled_rays"] > 0 and s_off["culled_rays"] == 0
    on = renderer.render(60.0, camera=cam, width=w, height=h, method=method)
    off = renderer.render(60.0, camera=cam, width=w, height=h, method=method, culling=False)
    np.testing.assert_array_equal(on.image, off.image)
    np.testing.assert_array_equal(on.depth, off.depth)
    assert on.stats["culled_rays"] > 0 and off.stats["culled_rays"] == 0


@pytest.mark.parametrize("method", ["lipschitz+", "minmax", "dda"])
def test_an_orthographic_views_rays_are_culled_like_its_render(renderer, method):
    # 160 x 128 rays of one direction from distinct origins (an orthographic camera's):
    # culled through a synthetic orthographic camera (exact methods), the distances the
    # render's depth and the same bits as unculled, the direction given per ray or once.
    w, h = 160, 128
    cam = lipvol.Camera.orbit_ortho(30, 20)
    res = renderer.render(60.0, camera=cam, width=w, height=h, method=method)
    origins, dirs = cam.rays(renderer.volume, w, h, iso=60.0)
    t, stats = renderer.trace(origins, dirs, 60.0, method=method, return_stats=True)
    np.testing.assert_array_equal(t.astype(np.float32).reshape(h, w), res.depth)
    t_off, s_off = renderer.trace(origins, dirs, 60.0, method=method, return_stats=True, culling=False)
    same_bits(t_off, t)
    assert s_off["culled_rays"] == 0
    same_bits(renderer.trace(origins, dirs[0], 60.0, method=method), t)
    assert stats["culled_rays"] > 0
    # Shuffled: each ray finds its own tile from its origin; the same distances.
    rng = np.random.default_rng(2)
    perm = rng.permutation(len(dirs))
    same_bits(renderer.trace(origins[perm], dirs[0], 60.0, method=method), t[perm])
