"""Every bad input raises a Python exception with a useful message; none crashes."""

import numpy as np
import pytest

import lipvol
from conftest import sphere_array


@pytest.fixture(scope="module")
def volume():
    return lipvol.Volume.from_numpy(sphere_array(12))


@pytest.fixture(scope="module")
def renderer(volume):
    return lipvol.Renderer(volume)


# --- Volume.from_numpy -------------------------------------------------------------------


@pytest.mark.parametrize(
    "array, exc, match",
    [
        (np.zeros((4, 4)), ValueError, "3-D array.*2 dimension"),
        (np.zeros((2, 2, 2, 2)), ValueError, "3-D array.*4 dimension"),
        (np.float32(1.0), ValueError, "3-D array.*0 dimension"),
        (np.zeros((0, 4, 4), np.float32), ValueError, r"shape \(0, 4, 4\).*size 0 along z"),
        (np.zeros((4, 4, 1), np.float32), ValueError, "size 1 along x is too small"),
        (np.zeros((4, 1, 4), np.float32), ValueError, "size 1 along y"),
        (np.zeros((3, 3, 3), np.complex64), TypeError, "unsupported dtype complex64"),
        (np.zeros((3, 3, 3), np.complex128), TypeError, "unsupported dtype complex128"),
        (np.zeros((3, 3, 3), object), TypeError, "unsupported dtype object"),
        (np.zeros((3, 3, 3), np.float16), TypeError, "unsupported dtype float16"),
        (np.zeros((3, 3, 3), np.int64), TypeError, "unsupported dtype int64.*astype"),
        (np.zeros((3, 3, 3), np.uint64), TypeError, "unsupported dtype uint64"),
        (np.zeros((3, 3, 3), "U3"), TypeError, "unsupported dtype <U3"),
        (np.zeros((3, 3, 3), "datetime64[s]"), TypeError, "unsupported dtype"),
        (np.zeros((3, 3, 3), [("a", np.float32), ("b", np.float32)]), TypeError, "unsupported dtype"),
        (np.zeros((3, 3, 3), np.longdouble), TypeError, "unsupported dtype"),
        ("not an array", TypeError, "needs a 3-D NumPy array"),
        (None, TypeError, "needs a 3-D NumPy array"),
        (object(), ValueError, "3-D array"),
        ([[[1.0, 2.0], [3.0]]], TypeError, "cannot be converted"),
        (np.ma.masked_array(np.zeros((3, 3, 3), np.float32)), TypeError, "masked arrays"),
    ],
    ids=lambda v: None if not isinstance(v, str) else v[:20],
)
def test_bad_arrays(array, exc, match):
    with pytest.raises(exc, match=match):
        lipvol.Volume.from_numpy(array)


def test_nan_voxels():
    a = sphere_array(8)
    a[1, 2, 3] = np.nan
    a[4, 4, 4] = -np.inf
    with pytest.raises(ValueError, match=r"2 sample\(s\) are NaN or infinite, the first at \(x, y, z\) = \[3, 2, 1\].*replace_nan=VALUE"):
        lipvol.Volume.from_numpy(a)
    f64 = a.astype(np.float64)
    with pytest.raises(ValueError, match="NaN or infinite"):
        lipvol.Volume.from_numpy(f64[:, :, ::-1])  # copied path too
    with pytest.raises(ValueError, match="replace_nan is NaN: it must be a finite number"):
        lipvol.Volume.from_numpy(a, replace_nan=float("nan"))
    with pytest.raises(ValueError, match="replace_nan=1e40 is not a finite float32 value"):
        lipvol.Volume.from_numpy(a, replace_nan=1e40)
    assert lipvol.Volume.from_numpy(f64, replace_nan=1e40).value_range[1] == 1e40


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(spacing=(1, 0, 1)), "spacing along y is 0"),
        (dict(spacing=(1, 1, -2)), "spacing along z is -2"),
        (dict(spacing=(float("nan"), 1, 1)), "spacing along x is NaN"),
        (dict(spacing=(1, float("inf"), 1)), "spacing along y is inf"),
        (dict(spacing=0), "spacing along x is 0"),
        (dict(spacing=(1, 2)), "spacing must be three numbers"),
        (dict(spacing="1,1,1"), "spacing must be three numbers"),
        (dict(spacing=(1, "a", 1)), "spacing must be three numbers"),
        (dict(spacing=(1, None, 1)), "spacing must be three numbers"),
        (dict(origin=(0, 0)), "origin must be three numbers"),
        (dict(origin=(0, 0, float("inf"))), "origin along z is inf"),
        (dict(origin=5), "origin must be three numbers"),
    ],
)
def test_bad_placement(kwargs, match):
    with pytest.raises(ValueError, match=match):
        lipvol.Volume.from_numpy(sphere_array(6), **kwargs)


def test_volume_cannot_be_made_directly():
    with pytest.raises(TypeError):
        lipvol.Volume()


# --- Renderer ------------------------------------------------------------------------------


@pytest.mark.parametrize("thing", [None, np.zeros((3, 3, 3), np.float32), "vol.nrrd", 3])
def test_renderer_needs_a_volume(thing):
    with pytest.raises(TypeError, match="Renderer needs a lipvol.Volume"):
        lipvol.Renderer(thing)


@pytest.mark.parametrize(
    "iso, exc, match",
    [
        (float("nan"), ValueError, "iso-value NaN is not a finite number"),
        (float("inf"), ValueError, "iso-value inf is not a finite number"),
        (-float("inf"), ValueError, "not a finite number"),
        # Strings are the CLI's --iso forms: a number, "pN" or "auto".
        ("p101", ValueError, "percentile"),
        ("tall", ValueError, "not an iso-value"),
        (None, TypeError, "iso must be a number"),
        (True, TypeError, "iso must be a number"),
        ([1.0], TypeError, "iso must be a number"),
    ],
)
def test_bad_iso(renderer, iso, exc, match):
    with pytest.raises(exc, match=match):
        renderer.render(iso, width=8, height=8)
    if isinstance(iso, list):
        return  # trace takes a list of iso-values (test_crossings.py)
    with pytest.raises(exc, match=match):
        renderer.trace([[0, 0, -1]], [[0, 0, 1]], iso)


def _could_allocate(need):
    """Whether `need` bytes may be available (lipvol reads MemAvailable on Linux and assumes
    16 GiB elsewhere), with a margin."""
    avail = 16 * 2**30
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
    except OSError:
        pass
    return need <= avail * 1.1


@pytest.mark.parametrize(
    "size, exc, match",
    [
        (dict(width=0), ValueError, "width 0 is invalid"),
        (dict(height=-5), ValueError, "height -5 is invalid"),
        (dict(width=10**30), ValueError, "is invalid: an image side must be from 1 to"),
        (dict(width=lipvol.MAX_IMAGE_SIDE + 1), ValueError, "is invalid"),
        (dict(width=2.5), TypeError, "width must be a whole number"),
        (dict(height="64"), TypeError, "height must be a whole number"),
        (dict(width=True), TypeError, "width must be a whole number"),
        # Within the per-side limit, but beyond the pixel cap (16384^2): refused before
        # allocating, whatever memory the machine has (this once expected the memory
        # refusal, which the cap now always precedes, and failed when memory was short).
        (dict(width=lipvol.MAX_IMAGE_SIDE, height=lipvol.MAX_IMAGE_SIDE), ValueError,
         "at most 268435456 pixels"),
    ],
)
def test_absurd_image_sizes(renderer, size, exc, match):
    kw = dict(width=8, height=8)
    kw.update(size)
    with pytest.raises(exc, match=match):
        renderer.render(10.0, **kw)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(method="fastest"), ValueError, "unknown method 'fastest'.*lipschitz\\+"),
        (dict(method=""), ValueError, "unknown method"),
        (dict(method=3), TypeError, None),
        (dict(camera="orbit"), TypeError, "camera must be a lipvol.Camera"),
        (dict(camera=(1, 2, 3)), TypeError, "camera must be a lipvol.Camera"),
        (dict(background=(0, 0)), ValueError, "background .* is not a colour"),
        (dict(background=(0, 0, 256)), ValueError, "not a colour"),
        (dict(background=(0, 0, -1)), ValueError, "not a colour"),
        (dict(background=(0.5, 0, 0)), ValueError, "not a colour"),
        (dict(background="#12345"), ValueError, "not a colour"),
        (dict(background="reddish"), ValueError, "background 'reddish' is not a CSS colour name"),
        (dict(background=7), ValueError, "not a colour"),
        (dict(color="#zzzzzz"), ValueError, "color .* is not a colour"),
        (dict(shading="matte"), TypeError, "shading must be a lipvol.Shading"),
        (dict(shading={"ambient": -1}), ValueError, "ambient is -1"),
        (dict(shading={"glossiness": 1}), TypeError, "glossiness"),
        (dict(step=0), ValueError, "step: sampling step 0 is invalid"),
        (dict(step=float("nan")), ValueError, "sampling step NaN is invalid"),
        (dict(step="fine"), TypeError, "step must be a number"),
    ],
)
def test_bad_render_arguments(renderer, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        renderer.render(10.0, width=8, height=8, **kwargs)


# --- Cameras and shading -------------------------------------------------------------------


@pytest.mark.parametrize(
    "make, exc, match",
    [
        (lambda: lipvol.Camera.orbit(fov=0), ValueError, "field of view 0 degrees is outside"),
        (lambda: lipvol.Camera.orbit(fov=180), ValueError, "field of view 180"),
        (lambda: lipvol.Camera.orbit(fov=float("nan")), ValueError, "field of view NaN"),
        (lambda: lipvol.Camera.orbit(azimuth=float("nan")), ValueError, "azimuth NaN is not a finite number"),
        (lambda: lipvol.Camera.orbit(elevation=float("inf")), ValueError, "outside -90 .. 90"),
        (lambda: lipvol.Camera.orbit(elevation=100), ValueError, "outside -90 .. 90"),
        (lambda: lipvol.Camera.orbit(distance=0), ValueError, "distance 0 must be finite and > 0"),
        (lambda: lipvol.Camera.orbit(distance=-3), ValueError, "distance -3"),
        (lambda: lipvol.Camera.orbit(azimuth="east"), TypeError, "azimuth must be a number"),
        (lambda: lipvol.Camera.orbit_ortho(height=0), ValueError, "orthographic view height 0"),
        (lambda: lipvol.Camera.orbit_ortho(height=float("inf")), ValueError, "height inf"),
        (lambda: lipvol.Camera.look_at((1, 1, 1), (1, 1, 1)), ValueError, "eye and look-at point coincide"),
        (lambda: lipvol.Camera.look_at((0, 0, 0), (0, 0, 5)), ValueError, "up vector is zero or parallel"),
        (lambda: lipvol.Camera.look_at((0, 0, 0), (1, 0, 0), up=(0, 0, 0)), ValueError, "up vector is zero"),
        (lambda: lipvol.Camera.look_at((0, 0, float("nan"))), ValueError, "eye must be three finite numbers"),
        (lambda: lipvol.Camera.look_at((0, 0)), ValueError, "eye must be three numbers"),
        (lambda: lipvol.Camera.look_at(None), ValueError, "eye must be three numbers"),
        (lambda: lipvol.Camera.look_at((0, 0, 0), target="centre"), ValueError, "target must be three numbers"),
        (lambda: lipvol.Camera.look_at((0, 0, 0), fov=-1), ValueError, "field of view -1"),
        (lambda: lipvol.Camera.look_at_ortho((0, 0, 0), height=-1), ValueError, "height -1"),
        (lambda: lipvol.Camera(), TypeError, None),
        (lambda: lipvol.Shading(base=(1, 2, 3)), ValueError, "base must be three numbers.*color="),
        (lambda: lipvol.Shading(base=(1, 1)), ValueError, "base must be three numbers"),
        (lambda: lipvol.Shading(shininess=float("nan")), ValueError, "shininess is NaN"),
        (lambda: lipvol.Shading(diffuse=-0.1), ValueError, "diffuse is -0.1"),
    ],
)
def test_bad_cameras_and_shading(make, exc, match):
    with pytest.raises(exc, match=match):
        make()


def test_camera_that_fails_only_for_this_volume(renderer):
    # The default target is the volume's centre, known only at render time.
    cam = lipvol.Camera.look_at((5.5, 5.5, 5.5))
    with pytest.raises(ValueError, match="camera: .*coincide"):
        renderer.render(10.0, camera=cam, width=8, height=8)
    with pytest.raises(ValueError, match="coincide"):
        cam.rays(renderer.volume, 4, 4)
    # Looking straight down +z with up +z: parallel for this volume only.
    cam = lipvol.Camera.look_at((5.5, 5.5, 50))
    with pytest.raises(ValueError, match="parallel"):
        renderer.render(10.0, camera=cam, width=8, height=8)


def test_bad_rays_for_camera(volume):
    with pytest.raises(ValueError, match="width 0 is invalid"):
        lipvol.Camera.orbit().rays(volume, 0, 4)
    with pytest.raises(TypeError):
        lipvol.Camera.orbit().rays(np.zeros((3, 3, 3)), 4, 4)


def test_camera_rays_beyond_memory_are_refused(volume):
    side = lipvol.MAX_IMAGE_SIDE
    need = 48 * side * side  # two (N, 3) float64 arrays
    if _could_allocate(need):
        pytest.skip(f"this machine has the {need / 2**30:.0f} GiB the rays would need")
    with pytest.raises(ValueError, match="GiB of memory"):
        lipvol.Camera.orbit().rays(volume, side, side)


# --- trace ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "origins, directions, exc, match",
    [
        (np.zeros((4, 2)), np.zeros((4, 3)), ValueError, r"origins must have shape \(N, 3\)"),
        (np.zeros((4, 3)), np.zeros((4, 3, 1)), ValueError, "directions must have shape"),
        (np.zeros((4, 3)), np.ones((5, 3)), ValueError, "origins has 4 rows but directions has 5"),
        (np.zeros(()), np.ones((1, 3)), ValueError, "origins must have shape"),
        (np.zeros((2, 3)), np.zeros((2, 3)), ValueError, "ray 0: direction has zero length"),
        (np.zeros((2, 3)), [[1, 0, 0], [0, 0, 0]], ValueError, "ray 1: direction has zero length"),
        ([[0, 0, np.nan]], [[1, 0, 0]], ValueError, "ray 0: origin or direction is not finite"),
        ([[0, 0, 0]], [[np.inf, 0, 0]], ValueError, "not finite"),
        (np.zeros((1, 3), np.complex128), np.ones((1, 3)), TypeError, "origins must hold real numbers"),
        (np.zeros((1, 3)), np.ones((1, 3), object), TypeError, "directions must hold real numbers"),
        (np.zeros((1, 3), bool), np.ones((1, 3)), TypeError, "real numbers"),
        ("abc", np.ones((1, 3)), TypeError, "real numbers"),
        ([[0, 0], [0]], np.ones((1, 3)), TypeError, "cannot be read as an array"),
    ],
)
def test_bad_rays(renderer, origins, directions, exc, match):
    with pytest.raises(exc, match=match):
        renderer.trace(origins, directions, 10.0)


def test_bad_trace_method(renderer):
    with pytest.raises(ValueError, match="unknown method"):
        renderer.trace([[0, 0, -1]], [[0, 0, 1]], 10.0, method="nope")
    with pytest.raises(ValueError, match="sampling step -1 is invalid"):
        renderer.trace([[0, 0, -1]], [[0, 0, 1]], 10.0, method="march", step=-1)


def test_errors_leave_the_renderer_usable(renderer):
    for bad in (dict(width=0), dict(method="x"), dict(background="?")):
        with pytest.raises((TypeError, ValueError)):
            renderer.render(10.0, **{**dict(width=8, height=8), **bad})
    assert renderer.render(10.0, width=8, height=8).image.shape == (8, 8, 4)
