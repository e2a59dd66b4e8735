"""The package: stubs match the module, docstrings exist, the example runs."""

import ast
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import lipvol

ROOT = pathlib.Path(__file__).resolve().parents[2]
PKG = ROOT / "python" / "lipvol"


def _stub():
    tree = ast.parse((PKG / "_lipvol.pyi").read_text())
    names, classes = set(), {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            names.add(node.name)
            classes[node.name] = {
                n.name for n in node.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("__")
            }
        elif isinstance(node, ast.FunctionDef):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names, classes


def test_stubs_cover_the_module():
    from lipvol import _lipvol

    stub_names, stub_classes = _stub()
    public = {n for n in dir(_lipvol) if not n.startswith("_")} | {"__version__"}
    assert {n for n in stub_names if not n.startswith("_")} | {"__version__"} == public
    for cls, methods in stub_classes.items():
        runtime = {
            n for n in dir(getattr(_lipvol, cls)) if not n.startswith("__")
        } - set(dir(OSError))
        assert methods == runtime, cls
    # The package adds the pure-Python helpers (python/lipvol/_view.py, _zarr.py,
    # _chunked.py) to the module.
    assert set(lipvol.__all__) == public | {"view", "open_zarr", "ChunkedRenderer"}
    assert (PKG / "py.typed").is_file()


def test_docstrings():
    for obj in (lipvol.Volume, lipvol.Renderer, lipvol.RenderResult, lipvol.Camera, lipvol.Shading,
                lipvol.open, lipvol.Volume.from_numpy, lipvol.Renderer.render, lipvol.Renderer.trace,
                lipvol.Camera.orbit, lipvol.Camera.look_at, lipvol.FileFormatError, lipvol.open_zarr,
                lipvol.ChunkedRenderer, lipvol.ChunkedRenderer.render):
        assert obj.__doc__ and len(obj.__doc__) > 20, obj
    assert lipvol.FileFormatError.__module__ == "lipvol"
    assert issubclass(lipvol.FileFormatError, OSError) and issubclass(lipvol.FileFormatError, ValueError)


def test_quickstart_example(tmp_path):
    Image = pytest.importorskip("PIL.Image")
    out = tmp_path / "sheet.png"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "quickstart.py"), "-o", str(out), "--size", "64"],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "wrote" in proc.stdout
    with Image.open(out) as im:
        sheet = np.asarray(im.convert("RGB"))
    gap, label = 6, 36
    assert sheet.shape == (64 + label + 2 * gap, 5 * 64 + 6 * gap, 3)
    for i in range(5):
        x = gap + i * (64 + gap)
        tile = sheet[gap : gap + 64, x : x + 64]
        assert (tile.max(axis=2) > 60).any(), f"image {i} shows no surface"
        text = sheet[gap + 64 : gap + 64 + label, x : x + 64]
        assert (text.min(axis=2) > 150).any(), f"image {i} has no label"
