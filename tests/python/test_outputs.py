"""Outputs and options a newcomer meets (issue 12): the picture format from the extension,
the one colour convention (``Shading(color=)``, CSS names), ``threads=``, bool volumes
read as uint8 like the CLI, integer rays, and the camera controls of the CLI's ViewSpec."""

import warnings

import numpy as np
import pytest

import lipvol

W, H = 40, 32


@pytest.fixture(scope="module")
def sphere():
    n = 24
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32)
    c = (n - 1) / 2
    return np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2).astype(np.float32)


@pytest.fixture(scope="module")
def renderer(sphere):
    return lipvol.Renderer(lipvol.Volume.from_numpy(sphere))


def test_save_follows_the_extension(renderer, tmp_path):
    Image = pytest.importorskip("PIL.Image")
    res = renderer.render(8, width=W, height=H)
    for name in ("a.jpg", "b.JPEG", "c.jpeg"):
        res.save(tmp_path / name)
        with Image.open(tmp_path / name) as im:
            assert im.format == "JPEG" and im.size == (W, H) and im.mode == "RGB"
            rgb = np.asarray(im).astype(int)
        # The same picture up to JPEG's loss (quality 90); alpha is dropped.
        assert np.abs(rgb - res.image[..., :3].astype(int)).mean() < 3
    res.save(tmp_path / "d.png")
    with Image.open(tmp_path / "d.png") as im:
        assert im.format == "PNG"
        np.testing.assert_array_equal(np.asarray(im), res.image)
    for bad in ("x.bmp", "x", "x.tif"):
        with pytest.raises(ValueError, match=r"name it \.png, \.jpg or \.jpeg"):
            res.save(tmp_path / bad)
        assert not (tmp_path / bad).exists()


def test_one_colour_convention(renderer):
    flat = dict(ambient=1.0, diffuse=0.0, specular=0.0)
    # colour = base * ambient with only the ambient term: every hit pixel is the colour.
    for color, expect in [
        ((255, 0, 0), (255, 0, 0)),
        ("red", (255, 0, 0)),
        ("#00ff00", (0, 255, 0)),
        ("0,0,255", (0, 0, 255)),
        ("CornflowerBlue", (100, 149, 237)),
    ]:
        s = lipvol.Shading(color=color, **flat)
        assert s.color == expect
        res = renderer.render(8, width=W, height=H, shading=s, background="white")
        hit = np.isfinite(res.depth)
        assert hit.sum() > 50
        assert (res.image[hit][:, :3] == expect).all(), color
        assert (res.image[~hit][:, :3] == 255).all()
        # render(color=...) is the same convention.
        res2 = renderer.render(8, width=W, height=H, shading=lipvol.Shading(**flat), color=color, background="white")
        np.testing.assert_array_equal(res.image, res2.image)
    # The old 0..1 spelling still works, with a DeprecationWarning pointing to color=.
    with pytest.warns(DeprecationWarning, match="color="):
        old = lipvol.Shading(base=(1.0, 0.0, 0.0), **flat)
    assert old == lipvol.Shading(color="red", **flat)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lipvol.Shading(color=(1, 2, 3))  # no warning for the convention
    with pytest.raises(ValueError, match="give the surface colour once"):
        lipvol.Shading(base=(1.0, 0.0, 0.0), color="red")
    with pytest.raises(ValueError, match="not a CSS colour name"):
        lipvol.Shading(color="reddish")
    with pytest.raises(ValueError, match="'300' is not an integer from 0 to 255"):
        renderer.render(8, width=W, height=H, background="300,0,0")
    with pytest.raises(ValueError, match="#rrggbb"):
        renderer.render(8, width=W, height=H, color="ff0000")


def test_threads(renderer):
    images = []
    for n in (1, 3):
        res = renderer.render(8, width=W, height=H, threads=n)
        assert res.stats["threads"] == n
        images.append(res.image)
    np.testing.assert_array_equal(images[0], images[1])
    o, d = np.array([[-5.0, 11.5, 11.5]]), np.array([[1.0, 0, 0]])
    t1, s1 = renderer.trace(o, d, 8, threads=1, return_stats=True)
    t4 = renderer.trace(o, d, 8, threads=4)
    assert s1["threads"] == 1 and t1[0] == t4[0]
    assert abs(t1[0] - (5 + 11.5 - 8)) < 0.05
    for bad, exc in [(0, ValueError), (-1, ValueError), (5000, ValueError), (1.5, TypeError), (True, TypeError), ("2", TypeError)]:
        with pytest.raises(exc, match="threads"):
            renderer.render(8, width=W, height=H, threads=bad)


def test_bool_volumes_read_as_uint8_like_the_cli(sphere, tmp_path):
    mask = sphere < 8
    vol = lipvol.Volume.from_numpy(mask)
    assert vol.dtype == np.uint8 and vol.zero_copy
    assert "boolean array read as uint8 (0 and 1)" in vol.info["notes"]
    np.testing.assert_array_equal(vol.to_numpy(), mask.astype(np.uint8))
    # lipvol.open of the same array saved by NumPy: the same volume and the same note.
    np.save(tmp_path / "m.npy", mask)
    opened = lipvol.open(tmp_path / "m.npy")
    assert opened.dtype == np.uint8
    assert "boolean array read as uint8 (0 and 1)" in opened.info["notes"]
    a = lipvol.Renderer(vol).render(0.5, width=W, height=H)
    b = lipvol.Renderer(lipvol.Volume.from_numpy(mask.astype(np.uint8))).render(0.5, width=W, height=H)
    np.testing.assert_array_equal(a.image, b.image)


def test_integer_rays_equal_float_rays_and_bool_rays_are_refused(renderer):
    o = np.array([[-5, 11, 11], [11, 40, 11]], np.int32)
    d = np.array([[1, 0, 0], [0, -2, 0]], np.int64)
    np.testing.assert_array_equal(renderer.trace(o, d, 8), renderer.trace(o.astype(float), d.astype(float), 8))
    with pytest.raises(TypeError, match="real numbers"):
        renderer.trace(o, d.astype(bool), 8)


def test_camera_controls_match_the_cli_viewspec(renderer):
    vol = renderer.volume
    default = lipvol.Camera.orbit().resolve_for(vol, W, H, iso=8)
    # zoom F narrows the field of view: tan(fov'/2) = tan(fov/2) / F.
    zoomed = lipvol.Camera.orbit(zoom=2).resolve_for(vol, W, H, iso=8)
    assert np.isclose(np.tan(np.radians(zoomed["fov"]) / 2), np.tan(np.radians(default["fov"]) / 2) / 2)
    # A named view: "front" looks along +y (from -y), head (+z) up.
    front = lipvol.Camera.orbit(view="front").resolve_for(vol, W, H, iso=8)
    np.testing.assert_allclose(front["forward"], (0, 1, 0), atol=1e-12)
    np.testing.assert_allclose(front["up"], (0, 0, 1), atol=1e-12)
    # roll 90 turns the image counter-clockwise: the camera's up turns to its old right.
    rolled = lipvol.Camera.orbit(view="front", roll=90).resolve_for(vol, W, H, iso=8)
    np.testing.assert_allclose(rolled["up"], front["right"], atol=1e-12)
    up_y = lipvol.Camera.orbit(0, 0, up=(0, 1, 1)).resolve_for(vol, W, H)
    assert up_y["up"][1] > 0 and up_y["up"][2] > 0
    # A wider margin stands further away; framing the volume differs from the surface's box.
    far = lipvol.Camera.orbit(margin=0.3).resolve_for(vol, W, H, iso=8)
    assert np.linalg.norm(far["eye"]) != np.linalg.norm(default["eye"])
    assert lipvol.Camera.orbit(frame="volume") != lipvol.Camera.orbit()
    assert repr(lipvol.Camera.orbit(view="top", zoom=2.0, frame="volume")) == (
        "Camera.orbit(azimuth=None, elevation=None, distance=None, fov=30.0, view='top', zoom=2.0, frame='volume')"
    )
    for make, match in [
        (lambda: lipvol.Camera.orbit(30, view="front"), "--view names a direction"),
        (lambda: lipvol.Camera.orbit(distance=100, zoom=2), "--zoom scales the automatic framing"),
        (lambda: lipvol.Camera.orbit(elevation=100), "outside -90 .. 90"),
        (lambda: lipvol.Camera.orbit(view="sideways"), "unknown view 'sideways'"),
        (lambda: lipvol.Camera.orbit(frame="box"), "unknown framing 'box'"),
        (lambda: lipvol.Camera.orbit(margin=0.6), "margin 0.6 must be in 0 .. 0.5"),
        (lambda: lipvol.Camera.orbit(zoom=0), "zoom 0 must be finite and > 0"),
    ]:
        with pytest.raises(ValueError, match=match):
            make()


def test_raw_size_mismatch_suggests_the_header_skip(tmp_path):
    data = np.arange(4 * 5 * 6, dtype=np.uint16)
    p = tmp_path / "scan.raw"
    p.write_bytes(b"H" * 352 + data.tobytes())
    with pytest.raises(lipvol.FileFormatError, match=r"352-byte header would explain it \(header_skip=352\)"):
        lipvol.open(p, dims=(6, 5, 4), dtype="uint16")
    v = lipvol.open(p, dims=(6, 5, 4), dtype="uint16", header_skip=352)
    np.testing.assert_array_equal(v.to_numpy().ravel(), data)
