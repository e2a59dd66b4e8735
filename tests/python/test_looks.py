"""Renderer.render's integrator, clip and colour options: the same images as the CLI's
--surface/--light/--shadows/--ao/--spp/--clip-plane/--clip-box/--caps/--color-by/
--colormap/--color-range/--colorbar (byte for byte, depth too), a clipped sphere's cap
against its analytic depth and disk (NumPy), and the refusals.

The CLI comparisons need its binary (conftest.find_cli) and are skipped with the reason
otherwise.
"""

import subprocess

import numpy as np
import pytest

import lipvol
from conftest import LOBSTER, LOBSTER_ISO, sphere_array


def run_cli(cli, *args, expect=0):
    proc = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == expect, proc.stderr
    return proc


def read_png(path):
    Image = pytest.importorskip("PIL.Image")
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA")).copy()


# (CLI arguments after the volume, the same as render's keyword arguments)
CASES = [
    (
        ["--surface", "20:#ff0000:0.4", "--surface", "60:0/0/255"],
        dict(surfaces=[(20, "#ff0000", 0.4), {"iso": 60, "color": (0, 0, 255)}]),
    ),
    (
        ["--iso", LOBSTER_ISO, "--light", "1,-1,2", "--shadows"],
        dict(iso=LOBSTER_ISO, light=(1, -1, 2), shadows=True),
    ),
    (
        ["--iso", LOBSTER_ISO, "--light", "point:300,-100,200", "--shadows", "--ao", "4,6", "--spp", "2"],
        dict(iso=LOBSTER_ISO, light={"point": (300, -100, 200)}, shadows=True, ao=(4, 6), spp=2),
    ),
    (
        ["--iso", LOBSTER_ISO, "--ao", "3"],
        dict(iso=LOBSTER_ISO, ao=3),
    ),
    (
        ["--iso", LOBSTER_ISO, "--clip-plane", "0,0,1,30", "--caps", "--colormap", "magma"],
        dict(iso=LOBSTER_ISO, clip_planes=[(0, 0, 1, 30)], caps=True, colormap="magma"),
    ),
    (
        ["--iso", LOBSTER_ISO, "--clip-box", "20,20,5,200,200,40", "--clip-plane", "1,1,0,250",
         "--caps", "above", "--color-by", "gradient", "--colorbar", "--light", "0,0,1", "--shadows"],
        dict(iso=LOBSTER_ISO, clip_box=(20, 20, 5, 200, 200, 40), clip_planes=[(1, 1, 0, 250)],
             caps="above", color_by="gradient", colorbar=True, light=(0, 0, 1), shadows=True),
    ),
    (
        ["--surface", "20", "--surface", "60:#00ff00:0.5", "--color-by", "value",
         "--color-range", "0,100", "--colormap", "turbo", "--colorbar"],
        dict(surfaces=[20, (60, "#00ff00", 0.5)], color_by="value", color_range=(0, 100),
             colormap="turbo", colorbar=True),
    ),
]


@pytest.mark.parametrize("cli_args, kwargs", CASES, ids=lambda v: " ".join(map(str, v)) if isinstance(v, list) else None)
def test_render_looks_equal_cli(cli, lobster_renderer, tmp_path, cli_args, kwargs):
    w, h = 120, 90
    png, depth = tmp_path / "cli.png", tmp_path / "depth.npy"
    run_cli(cli, "render", LOBSTER, "-o", png, "--size", f"{w}x{h}", "--depth", depth, "-q", *cli_args)
    res = lobster_renderer.render(width=w, height=h, **kwargs)
    np.testing.assert_array_equal(res.image, read_png(png))
    np.testing.assert_array_equal(res.depth, np.load(depth))


def test_color_by_a_second_volume_equals_cli(cli, lobster_renderer, lobster_volume, tmp_path):
    """A second volume on the lobster's grid (x * y, written by NumPy) colours the surface."""
    nz, ny, nx = lobster_volume.shape
    z, y, x = np.mgrid[0:nz, 0:ny, 0:nx].astype(np.float32)
    field = (x * y).astype(np.float32)
    path = tmp_path / "color.npy"
    np.save(path, field)
    w, h = 100, 80
    png = tmp_path / "cli.png"
    run_cli(cli, "render", LOBSTER, "--iso", LOBSTER_ISO, "-o", png, "--size", f"{w}x{h}", "-q",
            "--color-by", path, "--colormap", "cividis")
    res = lobster_renderer.render(LOBSTER_ISO, width=w, height=h,
                                  color_by=lipvol.Volume.from_numpy(field), colormap="cividis")
    np.testing.assert_array_equal(res.image, read_png(png))
    plain = lobster_renderer.render(LOBSTER_ISO, width=w, height=h)
    assert not np.array_equal(res.image, plain.image)


def test_sphere_cap_is_the_analytic_disk():
    """r^2 around the centre, iso R^2, cut by z <= c + 5 and seen from above: where the
    plane passes inside the sphere (rho^2 + 25 < R^2) the ray stops on the plane."""
    n, r, cut = 33, 12.0, 5.0
    c = (n - 1) / 2.0
    ren = lipvol.Renderer(lipvol.Volume.from_numpy(sphere_array(n)))
    eye_z, height, w = 60.0, 32.0, 64
    cam = lipvol.Camera.look_at_ortho((c, c, eye_z), (c, c, 0.0), (0, 1, 0), height=height)
    kw = dict(camera=cam, width=w, height=w, clip_planes=[(0, 0, 1, c + cut)])
    capped = ren.render(r * r, caps="below", **kw)
    open_ = ren.render(r * r, **kw)
    px = c + ((np.arange(w) + 0.5) / w - 0.5) * height
    X, Y = np.meshgrid(px, px[::-1])
    rho = np.hypot(X - c, Y - c)
    disk = np.sqrt(r * r - cut * cut)
    on_cap = capped.depth == np.float32(eye_z - (c + cut))
    # Away from the disk's edge (the trilinear r^2 is within 3/4 of the true r^2),
    # cap pixels are exactly those inside the disk.
    inner, outer = rho < disk - 0.5, rho > disk + 0.5
    assert on_cap[inner].all() and not on_cap[outer].any()
    assert inner.sum() > 1000
    # Without caps the same rays go through the cut and meet the back of the sphere.
    back = eye_z - (c - np.sqrt(np.maximum(r * r - rho * rho, 0.0)))
    np.testing.assert_allclose(open_.depth[inner], back[inner], atol=0.1)


def test_refusals(lobster_renderer, cli, tmp_path):
    small = lipvol.Volume.from_numpy(np.zeros((4, 5, 6), np.float32))
    with pytest.raises(ValueError, match="same grid"):
        lobster_renderer.render(LOBSTER_ISO, width=8, height=8, color_by=small)
    with pytest.raises(ValueError, match="clip"):
        lobster_renderer.render(LOBSTER_ISO, width=8, height=8, caps=True)
    with pytest.raises(ValueError, match="colormap"):
        lobster_renderer.render(LOBSTER_ISO, width=8, height=8, color_by="value", colormap="jet")
    with pytest.raises(ValueError, match="clip_planes\\[0\\]"):
        lobster_renderer.render(LOBSTER_ISO, width=8, height=8, clip_planes=[(0, 0, 0, 1)])
    with pytest.raises(ValueError, match="clip_box"):
        lobster_renderer.render(LOBSTER_ISO, width=8, height=8, clip_box=(0, 0, 0, 1, 1))
    with pytest.raises(ValueError, match="colorbar"):
        lobster_renderer.render(LOBSTER_ISO, width=8, height=8, colorbar=True)
    with pytest.raises(ValueError, match="shadows need a light"):
        lobster_renderer.render(LOBSTER_ISO, width=8, height=8, shadows=True)
    with pytest.raises(ValueError, match="opacity"):
        lobster_renderer.render(surfaces=[(40, None, 1.5)], width=8, height=8)
    with pytest.raises(ValueError, match="not both"):
        lobster_renderer.render(40, surfaces=[40], width=8, height=8)
    with pytest.raises(TypeError, match="iso"):
        lobster_renderer.render(width=8, height=8)
    with pytest.raises(ValueError, match="unknown key"):
        lobster_renderer.render(surfaces=[{"iso": 40, "alpha": 1}], width=8, height=8)
    with pytest.raises(ValueError, match="exact method"):
        lobster_renderer.render(surfaces=[(40, None, 0.5)], method="march", width=8, height=8)
    # The CLI refuses the same with exit code 2 and no image.
    out = tmp_path / "x.png"
    for args in (["--caps"], ["--color-by", tmp_path / "missing.npy"], ["--colormap", "jet"],
                 ["--clip-box", "0,0,0,1,1"], ["--colorbar"]):
        p = run_cli(cli, "render", LOBSTER, "--iso", LOBSTER_ISO, "-o", out, "--size", "8", "-q", *args, expect=2)
        assert p.stderr.strip() and not out.exists(), args


def test_colour_ranges_are_kept_between_renders(lobster_volume):
    """The field's value and gradient ranges are scanned for once per Renderer and kept;
    the images are those of a fresh Renderer, which scans again."""
    r = lipvol.Renderer(lobster_volume)
    for color_by in ("gradient", "value"):
        first = r.render(40, width=48, height=40, color_by=color_by, colorbar=True)
        again = r.render(40, width=48, height=40, color_by=color_by, colorbar=True)
        fresh = lipvol.Renderer(lobster_volume).render(
            40, width=48, height=40, color_by=color_by, colorbar=True
        )
        np.testing.assert_array_equal(again.image, first.image)
        np.testing.assert_array_equal(fresh.image, first.image)
