"""Composites (``surfaces=``) through lipvol.dask.render, in this process and on a real
dask.distributed LocalCluster with two worker processes, against the single-process
Renderer.render: the same depth and the same image bit for bit (the blocks return their
shaded crossings and the client composites them with the integrator's own arithmetic, so
no float sum is re-associated), for several chunkings, iso-sets and opacities, rays lying
in the blocks' shared faces, surfaces lying *in* a shared face (every crossing there on
the face, reported by exactly one block), a threshold change between frames, the default
camera and an eye inside the volume. One test shows what the entry-state check guards:
without it a face crossing is counted twice (or lost) and the image differs."""

import numpy as np
import pytest

import lipvol

da = pytest.importorskip("dask.array")
distributed = pytest.importorskip("distributed")
import lipvol.dask as ldask  # noqa: E402


def blobs(shape, seed=3):
    rng = np.random.default_rng(seed)
    z, y, x = np.meshgrid(*[np.arange(n, dtype=np.float64) for n in shape], indexing="ij")
    f = np.zeros(shape)
    for _ in range(6):
        c = rng.uniform(0, 1, 3) * np.array(shape)
        r = rng.uniform(0.15, 0.3) * min(shape)
        f += np.exp(-((z - c[0]) ** 2 + (y - c[1]) ** 2 + (x - c[2]) ** 2) / (2 * r * r))
    return (255 * f / f.max()).astype(np.uint8)


def single(array, camera, w, h, **kw):
    return lipvol.Renderer(lipvol.Volume.from_numpy(array)).render(camera=camera, width=w, height=h, **kw)


def assert_same(got, want, min_hits=20):
    assert got.depth.dtype == np.float32 and got.depth.shape == want.depth.shape
    assert got.isos == want.isos and got.iso == want.iso
    hits = np.isfinite(want.depth).sum()
    assert hits > want.depth.size // min_hits, f"only {hits} hits: the test would test nothing"
    assert np.array_equal(np.isfinite(got.depth), np.isfinite(want.depth)), "hit masks differ"
    differ = (got.depth.view(np.uint32) != want.depth.view(np.uint32)).sum()
    assert differ == 0, f"{differ} depths differ"
    bad = np.any(got.image != want.image, axis=2)
    assert not bad.any(), (
        f"{bad.sum()} pixels' colours differ, by up to "
        f"{np.abs(got.image.astype(int) - want.image.astype(int)).max()} levels"
    )


VOL = blobs((30, 26, 34))
CAM = lipvol.Camera.orbit(azimuth=-50, elevation=30, distance=90.0)
NESTED = [(60, "#3060ff", 0.3), (120, (255, 200, 40), 0.45), (190, "#ff2020", 0.9)]


def face_volume():
    """A float ramp in x whose samples at x = 8 and x = 12 (where the chunks of FACE_CHUNKS
    meet) are exactly 40 and 60, wobbling in y and z elsewhere: the surfaces f = 40 and
    f = 60 lie in those shared faces, and f = 50 crosses between them."""
    nz, ny, nx = 18, 17, 21
    z, y, x = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    f = 5.0 * x + (x - 8) * (x - 12) * (0.05 * np.sin(0.7 * y) + 0.04 * np.cos(0.5 * z))
    return f.astype(np.float32)


FACE_CHUNKS = ((6, 12), (9, 8), (8, 4, 9))
FACE_SURFACES = [(40.0, "#ffffff", 0.5), (50.0, "#20ff20", 0.25), (60.0, "#ff4040", 0.6)]


def face_cameras(vol):
    nz, ny, nx = vol.shape
    c = ((nx - 1) / 2, (ny - 1) / 2, (nz - 1) / 2)
    yield lipvol.Camera.look_at((-12.0, c[1] + 0.25, c[2] + 0.25), c, up=(0.0, 0.0, 1.0), fov=60)
    # Orthographic along +x through integer (y, z): rays in the shared faces y = 9, z = 6.
    yield lipvol.Camera.look_at_ortho((-20.0, c[1], c[2]), c, up=(0.0, 0.0, 1.0), height=float(nz - 1))
    yield lipvol.Camera.orbit(azimuth=-70, elevation=20, distance=40.0)


# Without a cluster (client=None and none current): blocks built and walked here.


def test_composite_without_cluster():
    for chunks in ((30, 26, 34), (11, 10, 12)):
        arr = da.from_array(VOL, chunks=chunks)
        got = ldask.render(arr, camera=CAM, width=64, height=56, client=None, surfaces=NESTED)
        assert_same(got, single(VOL, CAM, 64, 56, surfaces=NESTED))
        ldask.release(arr)


def test_spacing_origin_methods_background_and_u16_without_cluster():
    cam = lipvol.Camera.orbit(azimuth=30, elevation=-20, distance=80.0)
    vol16 = VOL.astype(np.uint16) * 200
    for vol, surfaces, spacing, origin, method in (
        (VOL, NESTED, (0.8, 1.3, 1.1), (-5.0, 2.0, 7.5), "dda"),
        (vol16, [(12000, None, 0.4), (30000, "#00ffff", 0.7)], (1.0, 1.0, 2.0), None, "minmax"),
    ):
        arr = da.from_array(vol, chunks=(9, 14, 11))
        kw = dict(surfaces=surfaces, method=method, background=(10, 20, 30, 255))
        got = ldask.render(arr, camera=cam, width=56, height=48, client=None, spacing=spacing, origin=origin, **kw)
        want = lipvol.Renderer(lipvol.Volume.from_numpy(vol, spacing=spacing, origin=origin)).render(
            camera=cam, width=56, height=48, **kw
        )
        assert_same(got, want)
        ldask.release(arr)


def test_readme_example():
    z, y, x = np.mgrid[-1:1:96j, -1:1:96j, -1:1:96j]
    blob = (np.sin(4 * x) + np.sin(5 * y) + np.sin(6 * z) + 3 * (x * x + y * y + z * z)).astype(np.float32)
    glass = [(1.0, "#3060ff", 0.4), (2.0, "#ff8000", 0.8)]
    arr = da.from_array(blob, chunks=48)
    res = ldask.render(arr, surfaces=glass, width=96, height=96, client=None)
    want = lipvol.Renderer(lipvol.Volume.from_numpy(blob)).render(surfaces=glass, width=96, height=96)
    assert_same(res, want)
    ldask.release(arr)


def test_face_crossings_without_cluster():
    vol = face_volume()
    arr = da.from_array(vol, chunks=FACE_CHUNKS)
    rounds = 0
    for cam in face_cameras(vol):
        got = ldask.render(arr, camera=cam, width=48, height=40, client=None, surfaces=FACE_SURFACES)
        assert_same(got, single(vol, cam, 48, 40, surfaces=FACE_SURFACES), min_hits=4)
        rounds += got.stats["entry_rounds"]
    # The surfaces in the faces make blocks guess their entry side wrong: the check ran.
    assert rounds > 0
    ldask.release(arr)


def test_without_the_entry_check_face_crossings_count_twice(monkeypatch):
    """The test above can fail: trusting every block's guessed entry state (the field's
    side at its entry point, no t_last) double-counts or drops crossings on the faces."""
    vol = face_volume()
    arr = da.from_array(vol, chunks=FACE_CHUNKS)
    cam = next(face_cameras(vol))
    want = single(vol, cam, 48, 40, surfaces=FACE_SURFACES)
    real = ldask._check_records

    def trusting(rec, order=None):
        order, live, wrong, expected = real(rec, order)
        return order, live, wrong[:0], tuple(e[:0] for e in expected)

    monkeypatch.setattr(ldask, "_check_records", trusting)
    got = ldask.render(arr, camera=cam, width=48, height=40, client=None, surfaces=FACE_SURFACES)
    assert np.any(got.image != want.image), "double-counted face crossings went unnoticed"
    monkeypatch.undo()
    got = ldask.render(arr, camera=cam, width=48, height=40, client=None, surfaces=FACE_SURFACES)
    assert_same(got, want, min_hits=4)
    ldask.release(arr)


def test_one_opaque_surface_is_the_plain_image():
    arr = da.from_array(VOL, chunks=(16, 13, 17))
    got = ldask.render(arr, camera=CAM, width=48, height=48, client=None, surfaces=[100])
    assert_same(got, single(VOL, CAM, 48, 48, surfaces=[100]))
    assert "entry_rounds" not in got.stats  # the first-hit path
    # With its own colour: the image of iso= with that colour. (Renderer.render(surfaces=
    # [(100, colour, 1.0)]) draws it in the shading's base colour instead: its plain fast
    # path, `Look::is_plain`, does not look at the surface's colour.)
    s = [(100, "#40c0ff", 1.0)]
    got = ldask.render(arr, camera=CAM, width=48, height=48, client=None, surfaces=s)
    assert_same(got, single(VOL, CAM, 48, 48, iso=100, color="#40c0ff"))
    ldask.release(arr)


def test_surfaces_refused_with_a_message():
    arr = da.from_array(VOL, chunks=16)
    with pytest.raises(ValueError, match="not both"):
        ldask.render(arr, 50.0, client=None, surfaces=[50.0])
    with pytest.raises(TypeError, match="must be a number"):
        ldask.render(arr, client=None, surfaces=["p50", 100.0])
    with pytest.raises(ValueError, match="opacity"):
        ldask.render(arr, client=None, surfaces=[(50.0, None, 1.5), 100.0])
    with pytest.raises(ValueError, match="twice"):
        ldask.render(arr, client=None, surfaces=[50.0, 50.0])
    with pytest.raises(TypeError, match="iso must be a number"):
        ldask.render(arr, client=None)


# On a LocalCluster of two worker processes.


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    )
    c = distributed.Client(cluster)
    yield c
    ldask.release(client=c)
    c.close()
    cluster.close()


@pytest.mark.parametrize(
    "chunks",
    [(16, 13, 17), (7, 9, 11), ((1, 14, 15), (25, 1), (8, 2, 24))],
)
def test_chunkings_match_single_process(client, chunks):
    arr = da.from_array(VOL, chunks=chunks)
    for surfaces in (NESTED, [(90, "#ffffff", 0.6)], [(50, None, 0.2), (70, None, 0.2), (140, None, 1.0)]):
        got = ldask.render(arr, camera=CAM, width=64, height=56, client=client, surfaces=surfaces)
        assert_same(got, single(VOL, CAM, 64, 56, surfaces=surfaces))
    assert got.stats["workers"] == 2 or got.stats["blocks"] < 2


def test_face_crossings_on_the_cluster(client):
    vol = face_volume()
    arr = da.from_array(vol, chunks=FACE_CHUNKS)
    for cam in face_cameras(vol):
        for surfaces in (FACE_SURFACES, [(40.0, None, 1.0), (60.0, None, 0.5)]):
            got = ldask.render(arr, camera=cam, width=48, height=40, client=client, surfaces=surfaces)
            assert_same(got, single(vol, cam, 48, 40, surfaces=surfaces), min_hits=4)


def test_rays_in_shared_block_faces(client):
    n = 17
    vol = blobs((n, n, n), seed=5)
    arr = da.from_array(vol, chunks=((3, 7, 7), (6, 6, 5), (4, 4, 1, 8)))
    c = (n - 1) / 2
    for eye, up in (((c, c, -20.0), (0.0, 1.0, 0.0)), ((40.0, c, c), (0.0, 0.0, 1.0))):
        target = tuple(c if e in (-20.0, 40.0) else e for e in eye)
        cam = lipvol.Camera.look_at_ortho(eye, target, up=up, height=float(n - 1))
        s = [(100, "#ffffff", 0.4), (128, "#ff8000", 0.7)]
        got = ldask.render(arr, camera=cam, width=32, height=32, client=client, surfaces=s)
        assert_same(got, single(vol, cam, 32, 32, surfaces=s))


def test_threshold_change_between_frames_rebuilds_nothing(client):
    arr = da.from_array(VOL, chunks=(11, 10, 12))
    ldask.release(arr, client=client)
    before = ldask.builds(client)
    ldask.render(arr, camera=CAM, width=48, height=48, client=client, surfaces=NESTED)
    built = ldask.builds(client) - before
    assert built == 27
    cam2 = lipvol.Camera.look_at((-40.0, 70.0, 50.0), (15.0, 12.0, 14.0), fov=35)
    for surfaces, cam in (([(80, None, 0.5), (150, None, 0.5)], cam2), ([(30, "#00ff00", 0.35), (200, None, 1.0)], CAM)):
        got = ldask.render(arr, camera=cam, width=48, height=48, client=client, surfaces=surfaces)
        assert_same(got, single(VOL, cam, 48, 48, surfaces=surfaces))
    assert ldask.builds(client) - before == built, "a later frame rebuilt blocks"


def test_default_camera_and_eye_inside(client):
    arr = da.from_array(VOL, chunks=(10, 13, 12))
    got = ldask.render(arr, width=48, height=40, client=client, surfaces=NESTED)
    assert_same(got, single(VOL, None, 48, 40, surfaces=NESTED))
    inside = lipvol.Camera.look_at((15.0, 11.0, 13.0), (30.0, 20.0, 0.0), fov=70)
    got = ldask.render(arr, camera=inside, width=48, height=40, client=client, surfaces=NESTED)
    assert_same(got, single(VOL, inside, 48, 40, surfaces=NESTED))
