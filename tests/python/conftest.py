"""Shared fixtures for the Python tests of lipvol.

The tests that compare with the CLI need its binary: $LIPVOL_CLI, or target/release/lipvol,
or target/debug/lipvol (scripts/test-python.sh builds the release one first). Without it,
or when it is older than the Rust sources, those tests are skipped with the reason.
Skip reasons are always printed in the summary (``-rs``), so that a test that could not run
here says so and why. The shipped volumes in data/ are required: a missing one fails.
"""

import os
import pathlib
import shutil

import numpy as np
import pytest

import lipvol

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "data"
LOBSTER = DATA / "lobster.nrrd"
LOBSTER_ISO = 40.0


def pytest_configure(config):
    # Show every skip and its reason in the short summary.
    chars = config.option.reportchars or ""
    if "s" not in chars and "a" not in chars and "A" not in chars:
        config.option.reportchars = chars + "s"


def _newest_source_mtime():
    newest = 0.0
    # Every crate the CLI may be built from (all but the bindings).
    for src in (ROOT / "crates").iterdir():
        if src.name == "lipvol-py" or not src.is_dir():
            continue
        for p in src.rglob("*"):
            if p.suffix in (".rs", ".toml") and "target" not in p.parts:
                newest = max(newest, p.stat().st_mtime)
    return newest


def find_cli():
    """The CLI binary and why it is missing (None, reason) or (path, None)."""
    env = os.environ.get("LIPVOL_CLI")
    if env:
        p = pathlib.Path(env)
        if not p.is_file():
            return None, f"LIPVOL_CLI={env} does not exist"
        return p, None
    candidates = [ROOT / "target" / "release" / "lipvol", ROOT / "target" / "debug" / "lipvol"]
    found = [p for p in candidates if p.is_file()]
    if not found:
        on_path = shutil.which("lipvol")
        if on_path:
            return pathlib.Path(on_path), None
        return None, (
            "the lipvol CLI is not built (no target/release/lipvol or target/debug/lipvol): "
            "run `cargo build --release -p lipvol-cli` or scripts/test-python.sh"
        )
    newest = _newest_source_mtime()
    fresh = [p for p in found if p.stat().st_mtime >= newest]
    if not fresh:
        return None, (
            f"the lipvol CLI binary ({found[0]}) is older than the Rust sources: rebuild it "
            "with `cargo build --release -p lipvol-cli` (scripts/test-python.sh does)"
        )
    return fresh[0], None


@pytest.fixture(scope="session")
def cli():
    path, reason = find_cli()
    if path is None:
        pytest.skip(reason)
    return path


@pytest.fixture(scope="session")
def lobster_volume():
    # The repository ships it (data/README.md): its absence is a broken checkout, a failure.
    assert LOBSTER.is_file(), f"{LOBSTER} is missing: the repository ships it"
    return lipvol.open(LOBSTER)


@pytest.fixture(scope="session")
def lobster_renderer(lobster_volume):
    return lipvol.Renderer(lobster_volume)


@pytest.fixture(scope="module")
def dask_client():
    """A ``dask.distributed`` client of a two-process ``LocalCluster`` on loopback (one
    thread per worker), its lipvol blocks released and the cluster closed after the module."""
    distributed = pytest.importorskip("distributed")
    import lipvol.dask as ldask

    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    )
    c = distributed.Client(cluster)
    yield c
    ldask.release(client=c)
    c.close()
    cluster.close()


def sphere_array(n=24, dtype=np.float32, scale=1.0):
    """x^2 + y^2 + z^2 around the centre, in index units, as `dtype` (``[z, y, x]``)."""
    c = (n - 1) / 2.0
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float64) - c
    v = (x * x + y * y + z * z) * scale
    return v.astype(dtype)


@pytest.fixture
def sphere():
    return sphere_array()
