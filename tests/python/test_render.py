"""Renderer.render / trace, cameras, shading and the result object."""

import io

import numpy as np
import pytest

import lipvol
from conftest import sphere_array

W, H = 64, 48


@pytest.fixture(scope="module")
def renderer():
    return lipvol.Renderer(lipvol.Volume.from_numpy(sphere_array(24)))


def test_result_arrays(renderer):
    res = renderer.render(60.0, width=W, height=H)
    assert res.image.shape == (H, W, 4) and res.image.dtype == np.uint8
    assert res.depth.shape == (H, W) and res.depth.dtype == np.float32
    assert res.work.shape == (H, W) and res.work.dtype == np.uint32
    assert (res.width, res.height, res.iso, res.method) == (W, H, 60.0, lipvol.DEFAULT_METHOD)
    hit = np.isfinite(res.depth)
    assert 0 < hit.sum() < W * H
    assert np.isposinf(res.depth[~hit]).all()
    # Background pixels are the default opaque black; hits are lit surface.
    assert (res.image[~hit] == [0, 0, 0, 255]).all()
    assert (res.image[hit][:, 3] == 255).all() and res.image[hit][:, :3].max() > 100
    s = res.stats
    assert s["rays"] == W * H
    assert s["hit_rays"] == hit.sum()
    assert s["hit_rays"] + s["miss_rays"] == s["rays_in_volume"]
    assert s["samples_hit"] + s["samples_miss"] == res.work.sum()
    for key in ("samples_per_ray_hit", "avg_step_hit", "render_ms", "build_once_ms", "build_per_iso_ms"):
        assert isinstance(s[key], float)
    assert s["threads"] >= 1
    start, end = res.interval
    assert start <= end


def test_defaults_are_the_clis():
    assert lipvol.DEFAULT_IMAGE_SIZE == 512
    assert lipvol.DEFAULT_METHOD in lipvol.METHODS
    assert lipvol.Camera.orbit() == lipvol.Camera.orbit(
        lipvol.DEFAULT_AZIMUTH, lipvol.DEFAULT_ELEVATION, None, lipvol.DEFAULT_FOV
    )


def test_default_size(renderer):
    res = renderer.render(60.0)
    assert res.image.shape == (lipvol.DEFAULT_IMAGE_SIZE, lipvol.DEFAULT_IMAGE_SIZE, 4)
    explicit = renderer.render(
        60.0,
        camera=lipvol.Camera.orbit(),
        width=lipvol.DEFAULT_IMAGE_SIZE,
        height=lipvol.DEFAULT_IMAGE_SIZE,
        method=lipvol.DEFAULT_METHOD,
        background=(0, 0, 0, 255),
        shading=lipvol.Shading(),
    )
    np.testing.assert_array_equal(res.image, explicit.image)


@pytest.mark.parametrize("method", lipvol.METHODS)
def test_trace_equals_render_depth(renderer, method):
    cam = lipvol.Camera.orbit(30, 20)
    res = renderer.render(60.0, camera=cam, width=W, height=H, method=method)
    origins, dirs = cam.rays(renderer.volume, W, H, iso=60.0)
    assert origins.shape == (W * H, 3) and dirs.shape == (W * H, 3)
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=1), 1.0)
    t = renderer.trace(origins, dirs, 60.0, method=method)
    assert t.dtype == np.float64 and t.shape == (W * H,)
    np.testing.assert_array_equal(t.astype(np.float32).reshape(H, W), res.depth)


def test_exact_methods_agree(renderer):
    assert {"dda", "global", "lipschitz", "lipschitz+"} <= set(lipvol.EXACT_METHODS) <= set(lipvol.METHODS)
    cam = lipvol.Camera.orbit(10, 35)
    ref = renderer.render(60.0, camera=cam, width=W, height=H, method="dda")
    for m in lipvol.EXACT_METHODS:
        res = renderer.render(60.0, camera=cam, width=W, height=H, method=m)
        np.testing.assert_allclose(res.depth, ref.depth, rtol=1e-5, atol=1e-4)


def test_trace_hits_a_sphere_exactly():
    # f = x^2 + y^2 + z^2 around sample 12 of 25: along a lattice line through the centre,
    # f is interpolated linearly between samples, and the surface f = 36 passes through
    # the samples 6 away from the centre, so the hit distances are exact.
    r = lipvol.Renderer(lipvol.Volume.from_numpy(sphere_array(25, np.float64)))
    c = 12.0
    origins = np.array([[c, c, -5.0], [c, -5.0, c], [30.0, c, c]])
    dirs = np.array([[0, 0, 1.0], [0, 2.0, 0], [-1.0, 0, 0]])  # directions need not be unit
    t = r.trace(origins, dirs, 36.0)
    np.testing.assert_allclose(t, [11.0, 11.0, 12.0], rtol=1e-12)
    for m in lipvol.METHODS:
        np.testing.assert_allclose(r.trace(origins, dirs, 36.0, method=m), [11.0, 11.0, 12.0], rtol=1e-9, err_msg=m)
    # Misses are inf; one origin row broadcasts to all directions.
    t = r.trace([c, c, -5.0], [[0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0]], 36.0)
    assert np.isfinite(t[0]) and np.isposinf(t[1]) and np.isposinf(t[2])
    empty = r.trace(np.zeros((0, 3)), np.zeros((0, 3)), 36.0)
    assert empty.shape == (0,) and empty.dtype == np.float64
    t, stats = r.trace(origins, dirs, 36.0, return_stats=True)
    assert stats["rays"] == 3 and stats["hit_rays"] == 3


def test_trace_accepts_other_real_dtypes(renderer):
    c = 11.5
    o64 = np.array([[c, c, -5.0]])
    d64 = np.array([[0.0, 0.0, 1.0]])
    ref = renderer.trace(o64, d64, 36.0)
    for dt in (np.float32, np.int32, np.int64):
        if np.issubdtype(dt, np.integer):
            o, d = np.array([[11, 11, -5]], dt), np.array([[0, 0, 1]], dt)
            expect = renderer.trace(o.astype(float), d.astype(float), 36.0)
        else:
            o, d, expect = o64.astype(dt), d64.astype(dt), ref
        np.testing.assert_array_equal(renderer.trace(o, d, 36.0), expect)


@pytest.mark.parametrize(
    "camera",
    [
        lipvol.Camera.orbit(),
        lipvol.Camera.orbit(0, 0),
        lipvol.Camera.orbit(45, 90),  # straight down: up becomes +y
        lipvol.Camera.orbit(120, -30, distance=80, fov=45),
        lipvol.Camera.orbit_ortho(30, 20),
        lipvol.Camera.orbit_ortho(30, 20, height=40),
        lipvol.Camera.look_at((60, 50, 40)),
        lipvol.Camera.look_at((60, 50, 40), target=(11.5, 11.5, 11.5), up=(0, 0, 1), fov=20),
        lipvol.Camera.look_at_ortho((-40, 11.5, 11.5), up=(0, 1, 0)),
        lipvol.Camera.look_at_ortho((-40, 11.5, 11.5), target=(0, 11.5, 11.5), height=30),
    ],
    ids=repr,
)
def test_cameras_see_the_sphere(renderer, camera):
    res = renderer.render(60.0, camera=camera, width=W, height=H)
    assert np.isfinite(res.depth).any()
    info = camera.resolve_for(renderer.volume)
    assert set(info) >= {"eye", "forward", "right", "up"}
    assert ("fov" in info) == (camera.projection == "perspective")


def test_camera_properties_and_repr():
    c = lipvol.Camera.look_at_ortho((1, 2, 3), height=4)
    assert c.kind == "look_at" and c.projection == "orthographic"
    assert repr(c) == "Camera.look_at_ortho(eye=(1.0, 2.0, 3.0), target=None, up=(0.0, 0.0, 1.0), height=4.0)"
    o = lipvol.Camera.orbit(10, 20, 30, 40)
    assert o.kind == "orbit" and o.projection == "perspective"
    assert repr(o) == "Camera.orbit(azimuth=10.0, elevation=20.0, distance=30.0, fov=40.0)"
    assert lipvol.Camera.orbit(10, 20, 30, 40) == o
    assert lipvol.Camera.orbit(10, 20, 30, 41) != o


def test_default_look_at_target_is_the_centre(renderer):
    a = renderer.render(60.0, camera=lipvol.Camera.look_at((60, 50, 40)), width=W, height=H)
    b = renderer.render(
        60.0, camera=lipvol.Camera.look_at((60, 50, 40), (11.5, 11.5, 11.5)), width=W, height=H
    )
    np.testing.assert_array_equal(a.image, b.image)


def test_background_color_and_shading(renderer):
    base = renderer.render(60.0, width=W, height=H)
    miss = ~np.isfinite(base.depth)
    for bg, expect in [
        ((10, 20, 30), [10, 20, 30, 255]),
        ((10, 20, 30, 0), [10, 20, 30, 0]),
        ("#ff8000", [255, 128, 0, 255]),
        ("#ff800080", [255, 128, 0, 128]),
        ("1,2,3,4", [1, 2, 3, 4]),
        (np.array([5, 6, 7]), [5, 6, 7, 255]),
    ]:
        res = renderer.render(60.0, width=W, height=H, background=bg)
        assert (res.image[miss] == expect).all(), bg
        np.testing.assert_array_equal(res.image[~miss], base.image[~miss])
    red = renderer.render(60.0, width=W, height=H, color=(255, 0, 0))
    assert (red.image[~miss][:, 1:3] <= red.image[~miss][:, :1]).all()
    flat = renderer.render(
        60.0, width=W, height=H, shading=lipvol.Shading(ambient=1.0, diffuse=0.0, specular=0.0)
    )
    hit = flat.image[~miss][:, :3]
    assert (hit == hit[0]).all()  # unlit: one colour
    as_dict = renderer.render(60.0, width=W, height=H, shading={"ambient": 1.0, "diffuse": 0.0, "specular": 0.0})
    np.testing.assert_array_equal(as_dict.image, flat.image)
    s = lipvol.Shading()
    assert s == lipvol.Shading(color=s.color, ambient=s.ambient, diffuse=s.diffuse, specular=s.specular, shininess=s.shininess)
    assert repr(s).startswith("Shading(color=(235, 204, 158), ")


def test_repr_png_to_pil_and_save(renderer, tmp_path):
    PIL = pytest.importorskip("PIL.Image")
    res = renderer.render(60.0, width=W, height=H)
    png = res._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    np.testing.assert_array_equal(np.asarray(PIL.open(io.BytesIO(png))), res.image)
    pil = res.to_pil()
    assert pil.size == (W, H) and pil.mode == "RGBA"
    np.testing.assert_array_equal(np.asarray(pil), res.image)
    out = tmp_path / "r.png"
    res.save(out)
    np.testing.assert_array_equal(np.asarray(PIL.open(out)), res.image)
    res.save(str(tmp_path / "s.png"))
    assert repr(res) == f"lipvol.RenderResult({W} x {H}, iso=60.0, method='{lipvol.DEFAULT_METHOD}')"


def test_every_method_renders(renderer):
    for m in lipvol.METHODS:
        res = renderer.render(60.0, width=32, height=32, method=m)
        assert res.method == m and np.isfinite(res.depth).any()


def test_renderer_properties(renderer):
    assert isinstance(renderer.volume, lipvol.Volume)
    assert renderer.build_seconds >= 0
    assert repr(renderer).startswith("lipvol.Renderer(shape=(24, 24, 24), dtype=float32")


def test_sampling_step_and_step_histogram(renderer):
    sampling = [m for m in lipvol.METHODS if m not in lipvol.EXACT_METHODS]
    for m in sampling:
        coarse = renderer.render(60.0, width=W, height=H, method=m, step=2.0)
        fine = renderer.render(60.0, width=W, height=H, method=m, step=0.1)
        default = renderer.render(60.0, width=W, height=H, method=m)
        explicit = renderer.render(60.0, width=W, height=H, method=m, step=lipvol.DEFAULT_STEP)
        np.testing.assert_array_equal(default.image, explicit.image)
        assert fine.stats["samples_hit"] > coarse.stats["samples_hit"]
    res = renderer.render(60.0, width=W, height=H, step_histogram=True)
    edges, counts = res.step_histogram
    assert edges.shape == (counts.shape[0] + 1,) and counts.dtype == np.uint64
    assert (np.diff(edges) > 0).all()
    assert counts.sum() == res.stats["steps_hit"] + res.stats["steps_miss"]
    assert renderer.render(60.0, width=8, height=8).step_histogram is None
