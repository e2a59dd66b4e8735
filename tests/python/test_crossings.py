"""Renderer.trace(..., iso=[...], all_crossings=True): every crossing of several surfaces."""

import numpy as np
import pytest

import lipvol
from conftest import sphere_array


def test_all_crossings_of_two_spheres():
    # f = x^2 + y^2 + z^2 around sample 12 of 25: along a lattice line through the centre
    # the surfaces f = 16 and f = 49 pass through samples 4 and 7 away from the centre.
    r = lipvol.Renderer(lipvol.Volume.from_numpy(sphere_array(25, np.float64)))
    c = 12.0
    origins = np.array([[c, c, -5.0], [c, 40.0, 40.0], [30.0, c, c]])
    dirs = np.array([[0, 0, 1.0], [0, 0, 1.0], [-1.0, 0, 0]])
    exact = [m for m in lipvol.METHODS if m not in ("march", "macrocell")]
    for m in exact:
        ray, t, iso, direction = r.trace(origins, dirs, [49.0, 16.0], method=m, all_crossings=True)
        assert ray.dtype == np.int64 and iso.dtype == np.int64
        np.testing.assert_array_equal(ray, [0, 0, 0, 0, 2, 2, 2, 2], err_msg=m)
        # Iso indices refer to the values sorted ascending: 16 -> 0, 49 -> 1.
        np.testing.assert_array_equal(iso, [1, 0, 0, 1] * 2, err_msg=m)
        np.testing.assert_array_equal(direction, [-1, -1, 1, 1] * 2, err_msg=m)
        want = np.array([17 - 7, 17 - 4, 17 + 4, 17 + 7, 18 - 7, 18 - 4, 18 + 4, 18 + 7], float)
        np.testing.assert_allclose(t, want, rtol=1e-9, err_msg=m)
    # Without all_crossings: the first hit of either value.
    np.testing.assert_allclose(r.trace(origins, dirs, [16.0, 49.0]), [10.0, np.inf, 11.0])
    (ray, t, iso, direction), stats = r.trace(origins, dirs, 49.0, all_crossings=True, return_stats=True)
    assert len(t) == 4 and stats["rays"] == 3
    with pytest.raises(ValueError, match="use an exact method"):
        r.trace(origins, dirs, 49.0, method="march", all_crossings=True)
    with pytest.raises(ValueError, match="one iso-value at a time"):
        r.trace(origins, dirs, [16.0, 49.0], method="macrocell")
    with pytest.raises(ValueError, match="given twice"):
        r.trace(origins, dirs, [16.0, 16.0], all_crossings=True)
    with pytest.raises(TypeError, match=r"iso\[1\] must be a number"):
        r.trace(origins, dirs, [16.0, "x"], all_crossings=True)


def test_trace_with_clip_is_render_depth():
    """clip_planes/clip_box cut each ray as render does: the first hits of the camera's
    pixel rays are the depth of render with the same clip, and the clip changes them."""
    vol = lipvol.Volume.from_numpy(sphere_array(25, np.float64))
    r = lipvol.Renderer(vol)
    cam = lipvol.Camera.orbit(azimuth=35, elevation=25, distance=60)
    w, h = 40, 30
    origins, dirs = cam.rays(vol, w, h)
    clip = dict(clip_planes=[(1, 0.5, 0, 14.0)], clip_box=(2, 0, 3, 24, 23, 20))
    for m in ("dda", "lipschitz+", "levoy"):
        depth = r.render(49.0, camera=cam, width=w, height=h, method=m, **clip).depth
        t = r.trace(origins, dirs, 49.0, method=m, **clip).reshape(h, w)
        np.testing.assert_array_equal(np.isfinite(t), np.isfinite(depth), err_msg=m)
        hit = np.isfinite(t)
        np.testing.assert_allclose(t[hit], depth[hit], rtol=1e-6, err_msg=m)
        whole = r.trace(origins, dirs, 49.0, method=m).reshape(h, w)
        both = np.isfinite(whole) & hit
        moved = (np.isfinite(whole) != hit).sum() + (np.abs(whole[both] - t[both]) > 1e-6).sum()
        assert moved > 20, (m, moved)
    # All crossings: those of the whole rays inside the kept half-space x <= 13.5.
    ray, t, iso, d = r.trace(origins, dirs, [16.0, 49.0], all_crossings=True)
    keep = (origins[ray, 0] + t * dirs[ray, 0] / np.linalg.norm(dirs[ray], axis=1)) <= 13.5
    ray_c, t_c, iso_c, d_c = r.trace(
        origins, dirs, [16.0, 49.0], all_crossings=True, clip_planes=[(1, 0, 0, 13.5)]
    )
    assert 0 < keep.sum() < len(keep) - 10
    np.testing.assert_array_equal(ray_c, ray[keep])
    np.testing.assert_array_equal(iso_c, iso[keep])
    np.testing.assert_array_equal(d_c, d[keep])
    np.testing.assert_allclose(t_c, t[keep], rtol=1e-9)
    with pytest.raises(ValueError, match=r"clip_planes\[0\]"):
        r.trace(origins, dirs, 49.0, clip_planes=[(0, 0, 0, 1)])
    with pytest.raises(ValueError, match="clip_box"):
        r.trace(origins, dirs, 49.0, clip_box=(5, 0, 0, 1, 1, 1))
