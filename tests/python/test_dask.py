"""lipvol.dask.render on a real dask.distributed LocalCluster (two worker processes on
loopback) against the single-process Renderer.render: the same depth image bit for bit
(and the same colours), for several chunkings, rays lying in the blocks' shared faces, the
default (surface-framed) camera, an eye inside the volume, and thresholds changed between
frames without rebuilding a block."""

import numpy as np
import pytest

import lipvol

da = pytest.importorskip("dask.array")
distributed = pytest.importorskip("distributed")
import lipvol.dask as ldask  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    c = distributed.Client(cluster)
    yield c
    ldask.release(client=c)
    c.close()
    cluster.close()


def blobs(shape, seed=3, dtype=np.uint8):
    """A few Gaussian blobs, scaled to 0..255 (a u8 volume with real surfaces)."""
    rng = np.random.default_rng(seed)
    z, y, x = np.meshgrid(*[np.arange(n, dtype=np.float64) for n in shape], indexing="ij")
    f = np.zeros(shape)
    for _ in range(6):
        c = rng.uniform(0, 1, 3) * np.array(shape)
        r = rng.uniform(0.15, 0.3) * min(shape)
        f += np.exp(-((z - c[0]) ** 2 + (y - c[1]) ** 2 + (x - c[2]) ** 2) / (2 * r * r))
    f = 255 * f / f.max()
    return f.astype(dtype) if dtype != np.float32 else f.astype(np.float32)


def single(array, iso, camera, w, h, spacing=None, origin=None, **kw):
    vol = lipvol.Volume.from_numpy(array, spacing=spacing, origin=origin)
    return lipvol.Renderer(vol).render(iso, camera=camera, width=w, height=h, **kw)


def assert_same(got, want):
    assert got.depth.dtype == np.float32 and got.depth.shape == want.depth.shape
    hits = np.isfinite(want.depth).sum()
    assert hits > want.depth.size // 20, f"only {hits} hits: the test would test nothing"
    differ = (got.depth.view(np.uint32) != want.depth.view(np.uint32)).sum()
    assert differ == 0, f"{differ} depths differ"
    assert np.array_equal(got.image, want.image), "colours differ"


VOL = blobs((30, 26, 34))
CAM = lipvol.Camera.orbit(azimuth=-50, elevation=30, distance=90.0)


@pytest.mark.parametrize(
    "chunks",
    [
        (30, 26, 34),  # one block
        (16, 13, 17),
        (7, 9, 11),
        ((1, 14, 15), (25, 1), (8, 2, 24)),  # one-sample chunks at both ends, 2-wide blocks
    ],
)
def test_chunkings_match_single_process(client, chunks):
    arr = da.from_array(VOL, chunks=chunks)
    for iso in (60.0, 140.0):
        got = ldask.render(arr, iso, camera=CAM, width=80, height=64, client=client)
        assert_same(got, single(VOL, iso, CAM, 80, 64))
        # A one-sample last chunk owns no cell: its samples close the block before it.
        per_axis = [len(c) - (c[-1] == 1) for c in arr.chunks]
        assert got.stats["blocks"] == np.prod(per_axis)


def test_threshold_change_rebuilds_nothing(client):
    arr = da.from_array(VOL, chunks=(11, 10, 12))
    ldask.release(arr, client=client)
    before = ldask.builds(client)
    first = ldask.render(arr, 100.0, camera=CAM, width=64, height=64, client=client)
    built = ldask.builds(client) - before
    assert built == first.stats["blocks"] == 27
    assert first.stats["workers"] == 2, "both worker processes should hold blocks"
    cam2 = lipvol.Camera.look_at((-40.0, 70.0, 50.0), (15.0, 12.0, 14.0), fov=35)
    for iso, cam in ((40.0, CAM), (60.0, cam2), (100.0, cam2)):
        got = ldask.render(arr, iso, camera=cam, width=64, height=64, client=client)
        assert_same(got, single(VOL, iso, cam, 64, 64))
    assert ldask.builds(client) - before == built, "a later frame rebuilt blocks"


def test_rays_in_shared_block_faces(client):
    # Orthographic rays along each axis through integer sample coordinates: they lie in
    # the sample planes where the chunks meet (x = 4, 8, 9, ...).
    n = 17
    vol = blobs((n, n, n), seed=5)
    arr = da.from_array(vol, chunks=((3, 7, 7), (6, 6, 5), (4, 4, 1, 8)))
    c = (n - 1) / 2
    size = 2 * (n - 1)
    q = c + 0.25
    for eye, up in (
        ((q, q, -20.0), (0.0, 1.0, 0.0)),
        ((q, -20.0, q), (0.0, 0.0, 1.0)),
        ((40.0, q, q), (0.0, 0.0, 1.0)),
    ):
        target = tuple(c if e in (-20.0, 40.0) else e for e in eye)
        cam = lipvol.Camera.look_at_ortho(eye, target, up=up, height=float(n - 1))
        for iso in (100.0, 128.0):
            got = ldask.render(arr, iso, camera=cam, width=size, height=size, client=client)
            assert_same(got, single(vol, iso, cam, size, size))


def test_default_camera_frames_the_surface_and_eye_inside(client):
    vol = blobs((28, 24, 20), seed=9).astype(np.float32)
    spacing, origin = (0.8, 1.1, 1.3), (-4.0, 2.5, 0.25)
    arr = da.from_array(vol, chunks=(9, 12, 7))
    # The default camera (an orbit framing the surface at iso).
    got = ldask.render(arr, 150.0, width=72, height=60, client=client, spacing=spacing, origin=origin)
    assert_same(got, single(vol, 150.0, None, 72, 60, spacing, origin))
    # An eye inside the volume, looking across several blocks.
    cam = lipvol.Camera.look_at((8.0, 14.0, 12.0), (30.0, 0.0, 30.0), fov=100)
    got = ldask.render(arr, 90.0, camera=cam, width=64, height=48, client=client, spacing=spacing, origin=origin)
    assert_same(got, single(vol, 90.0, cam, 64, 48, spacing, origin))
    # Shading, colour and background go to the workers as numbers.
    kw = dict(color="#3366cc", background=(10, 20, 30, 255), shading={"specular": 0.6})
    got = ldask.render(arr, 90.0, camera=cam, width=64, height=48, client=client, spacing=spacing, origin=origin, **kw)
    assert_same(got, single(vol, 90.0, cam, 64, 48, spacing, origin, **kw))


def test_bad_arguments_are_refused_clearly(client):
    arr = da.from_array(VOL, chunks=16)
    with pytest.raises(TypeError, match="dask.array"):
        ldask.render(VOL, 100.0, client=client)
    with pytest.raises(TypeError, match="shadows"):
        ldask.render(arr, 100.0, client=client, shadows=True)
    with pytest.raises(TypeError, match="iso must be a number"):
        ldask.render(arr, "p99", client=client)
    with pytest.raises(ValueError, match="not an exact method"):
        ldask.render(arr, 100.0, client=client, method="march")
    with pytest.raises(ValueError, match="3-D"):
        ldask.render(da.zeros((4, 4), chunks=2), 1.0, client=client)
    with pytest.raises(ValueError, match="at least 2 samples"):
        ldask.render(da.zeros((1, 4, 4), chunks=2), 1.0, client=client)
    bad = VOL.astype(np.float32)
    bad[20, 3, 30] = np.nan
    with pytest.raises(ValueError, match=r"block of samples from \(x, y, z\) = \(\d+, \d+, \d+\).*NaN or infinite"):
        ldask.render(da.from_array(bad, chunks=16), 100.0, client=client)


def test_release_gives_blocks_back_and_the_next_render_rebuilds(client):
    arr = da.from_array(VOL[:20, :20, :20], chunks=10)
    ldask.render(arr, 100.0, camera=CAM, width=32, height=32, client=client)
    before = ldask.builds(client)
    ldask.render(arr, 120.0, camera=CAM, width=32, height=32, client=client)
    assert ldask.builds(client) == before
    held = sum(client.run(lambda: len(ldask._BLOCKS)).values())
    ldask.release(arr, client=client)
    assert sum(client.run(lambda: len(ldask._BLOCKS)).values()) == held - 8
    ldask.render(arr, 100.0, camera=CAM, width=32, height=32, client=client)
    assert ldask.builds(client) == before + 8


def test_without_a_cluster_runs_in_this_process():
    # The README's example: no distributed client anywhere, so the blocks are built and
    # rendered in this process (run in a fresh interpreter: the module's cluster fixture
    # would otherwise be the current client).
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent(
        """
        import numpy as np, dask.array as da, lipvol, lipvol.dask
        z, y, x = np.mgrid[-1:1:96j, -1:1:96j, -1:1:96j]
        blob = (np.sin(4 * x) + np.sin(5 * y) + np.sin(6 * z) + 3 * (x*x + y*y + z*z)).astype(np.float32)
        vol = lipvol.Volume.from_numpy(blob, spacing=(1, 1, 1))
        res = lipvol.dask.render(da.from_array(blob, chunks=48), 2.0, width=256, height=256)
        want = lipvol.Renderer(vol).render(2.0, width=256, height=256)
        assert np.array_equal(res.depth.view(np.uint32), want.depth.view(np.uint32))
        assert np.array_equal(res.image, want.image)
        assert np.isfinite(want.depth).mean() > 0.2
        assert res.stats["blocks"] == 8 and lipvol.dask.builds() == 8
        print("ok")
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
