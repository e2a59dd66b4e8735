"""Python renders and traces equal the CLI's, pixel for pixel and bit for bit.

Needs the CLI binary (see conftest.find_cli); skipped with the reason otherwise.
"""

import subprocess

import numpy as np
import pytest

import lipvol
from conftest import LOBSTER, LOBSTER_ISO


def run_cli(cli, *args):
    proc = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise AssertionError(f"lipvol {' '.join(map(str, args))} failed:\n{proc.stderr}")
    return proc


def read_png(path):
    Image = pytest.importorskip("PIL.Image")
    with Image.open(path) as im:
        assert im.mode == "RGBA"
        return np.asarray(im).copy()


# (CLI arguments, the same as Python keyword arguments of render)
CASES = [
    ([], {}),
    (["--method", "dda"], dict(method="dda")),
    (["--method", "lipschitz"], dict(method="lipschitz")),
    (["--azimuth", "30", "--elevation", "-20"], dict(camera=lipvol.Camera.orbit(30, -20))),
    (
        ["--azimuth", "200", "--elevation", "10", "--distance", "500", "--fov", "40"],
        dict(camera=lipvol.Camera.orbit(200, 10, distance=500, fov=40)),
    ),
    (["--ortho"], dict(camera=lipvol.Camera.orbit_ortho())),
    (
        ["--ortho", "--ortho-height", "150", "--azimuth", "10"],
        dict(camera=lipvol.Camera.orbit_ortho(10, height=150)),
    ),
    (["--eye", "400,-300,250"], dict(camera=lipvol.Camera.look_at((400, -300, 250)))),
    (
        ["--eye", "150,160,300", "--look-at", "150,160,0", "--up", "0,1,0", "--fov", "50"],
        dict(camera=lipvol.Camera.look_at((150, 160, 300), (150, 160, 0), (0, 1, 0), fov=50)),
    ),
    (
        ["--eye", "-200,160,40", "--ortho", "--ortho-height", "120"],
        dict(camera=lipvol.Camera.look_at_ortho((-200, 160, 40), height=120)),
    ),
    (
        ["--background", "#204060", "--color", "200,80,40"],
        dict(background="#204060", color=(200, 80, 40)),
    ),
    (["--background", "10,20,30,0"], dict(background=(10, 20, 30, 0))),
    # The camera controls of the CLI's ViewSpec, as Camera keywords.
    (["--view", "left", "--zoom", "1.5"], dict(camera=lipvol.Camera.orbit(view="left", zoom=1.5))),
    (
        ["--azimuth", "30", "--up", "0,1,0", "--roll", "20", "--margin", "0.1"],
        dict(camera=lipvol.Camera.orbit(30, up=(0, 1, 0), roll=20, margin=0.1)),
    ),
    (["--frame", "volume", "--ortho"], dict(camera=lipvol.Camera.orbit_ortho(frame="volume"))),
    (["--eye", "400,-300,250", "--roll", "45"], dict(camera=lipvol.Camera.look_at((400, -300, 250), roll=45))),
    # Shading weights and colour names.
    (
        ["--color", "steelblue", "--background", "white", "--ambient", "0.3", "--diffuse", "0.6",
         "--specular", "0.5", "--shininess", "8"],
        dict(color="steelblue", background="white",
             shading=lipvol.Shading(ambient=0.3, diffuse=0.6, specular=0.5, shininess=8)),
    ),
    (["--threads", "1"], dict(threads=1)),
]


@pytest.mark.parametrize("cli_args, kwargs", CASES, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_render_equals_cli(cli, lobster_renderer, tmp_path, cli_args, kwargs):
    w, h = 160, 120
    png, depth = tmp_path / "cli.png", tmp_path / "depth.npy"
    run_cli(
        cli, "render", LOBSTER, "--iso", LOBSTER_ISO, "-o", png, "--size", f"{w}x{h}",
        "--depth", depth, "-q", *cli_args,
    )
    res = lobster_renderer.render(LOBSTER_ISO, width=w, height=h, **kwargs)
    np.testing.assert_array_equal(res.image, read_png(png))
    np.testing.assert_array_equal(res.depth, np.load(depth))


def test_default_size_equals_cli(cli, lobster_renderer, tmp_path):
    png = tmp_path / "cli.png"
    run_cli(cli, "render", LOBSTER, "--iso", 80, "-o", png, "-q")
    res = lobster_renderer.render(80)
    np.testing.assert_array_equal(res.image, read_png(png))


def test_saved_png_equals_cli(cli, lobster_renderer, tmp_path):
    png = tmp_path / "cli.png"
    run_cli(cli, "render", LOBSTER, "--iso", LOBSTER_ISO, "-o", png, "--size", "96x64", "-q")
    mine = tmp_path / "py.png"
    lobster_renderer.render(LOBSTER_ISO, width=96, height=64).save(mine)
    np.testing.assert_array_equal(read_png(mine), read_png(png))


def test_numpy_volume_equals_cli_on_the_same_npy(cli, tmp_path):
    # An int16 volume with spacing and origin, through Python (zero-copy) and the CLI's .npy reader.
    rng = np.random.default_rng(7)
    z, y, x = np.mgrid[0:20, 0:24, 0:28].astype(np.float64)
    a = (1000 * np.sin(x / 4) * np.cos(y / 5) + 30 * z + rng.normal(0, 5, x.shape)).astype(np.int16)
    path = tmp_path / "vol.npy"
    np.save(path, a)
    png = tmp_path / "cli.png"
    run_cli(
        cli, "render", path, "--iso", 100, "-o", png, "--size", "80x60", "--spacing", "1,1.5,2",
        "--origin", "5,-3,1", "-q",
    )
    vol = lipvol.Volume.from_numpy(a, spacing=(1, 1.5, 2), origin=(5, -3, 1))
    assert vol.zero_copy
    res = lipvol.Renderer(vol).render(100, width=80, height=60)
    np.testing.assert_array_equal(res.image, read_png(png))


@pytest.mark.parametrize("method", lipvol.METHODS)
def test_trace_equals_cli(cli, lobster_renderer, tmp_path, method):
    rng = np.random.default_rng(3)
    n = 3000
    (x0, y0, z0), (x1, y1, z1) = lobster_renderer.volume.bounds
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2])
    # Rays from a shell around the volume towards random points inside it, some from inside.
    dirs_out = rng.normal(size=(n, 3))
    dirs_out /= np.linalg.norm(dirs_out, axis=1, keepdims=True)
    origins = centre + 400 * dirs_out
    origins[: n // 10] = centre + rng.uniform(-50, 50, size=(n // 10, 3))
    targets = centre + rng.uniform(-120, 120, size=(n, 3)) * [1, 1, 0.3]
    dirs = (targets - origins) * rng.uniform(0.5, 3.0, size=(n, 1))  # not unit length
    rays = tmp_path / "rays.npy"
    np.save(rays, np.hstack([origins, dirs]))
    out = tmp_path / "t.npy"
    run_cli(cli, "trace", LOBSTER, "--iso", LOBSTER_ISO, "--rays", rays, "--out", out, "--method", method, "-q")
    expected = np.load(out)
    got = lobster_renderer.trace(origins, dirs, LOBSTER_ISO, method=method)
    assert np.isfinite(got).sum() > n // 4
    np.testing.assert_array_equal(got, expected)
