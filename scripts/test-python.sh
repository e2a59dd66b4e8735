#!/usr/bin/env bash
# Builds the Python package and runs its tests, from a fresh clone given only a Rust
# toolchain and python3. Idempotent; re-runs only rebuild what changed.
#
#   scripts/test-python.sh              # everything
#   scripts/test-python.sh -k trace -x  # arguments go to pytest
#
# Environment: PYTHON (default python3), LIPVOL_VENV (default .venv), LIPVOL_SKIP_CLI=1
# (do not build the CLI; the tests that compare with it are then skipped unless a fresh
# binary exists), LIPVOL_CLI (use this CLI binary).
#
# The extension is built with its own CARGO_TARGET_DIR (target/py): building PyO3 for a
# Python extension and building the workspace need different settings, and sharing one
# target directory would rebuild PyO3 on every switch.
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PYTHON:-python3}
VENV=${LIPVOL_VENV:-.venv}
# pydicom (pure Python, ~11 s to install here) writes the synthetic DICOM series of
# tests/python/test_interop_imaging.py; SimpleITK (a 52 MB wheel) writes and reads the files
# of tests/python/test_interop_sitk.py. pip `vtk` (~570 MB, ~45 s) is not installed: its
# tests skip; the Rust tests read committed files VTK wrote.
# dask[distributed] runs tests/python/test_dask.py on a LocalCluster of worker processes.
# zarr (zarr-python 3: Zarr v2 and v3) is what lipvol.open_zarr reads with; ome-zarr
# (ome-zarr-py, pure Python) writes the OME-Zarr images of tests/python/test_zarr.py
# (the two, with the dask they pull in, ~35 s into a fresh venv here); fsspec and aiohttp
# are zarr-python's HTTP client, for the stores tests/python/test_zarr_http.py serves on
# loopback.
DEPS=(maturin numpy pytest pillow pynrrd nibabel tifffile pydicom SimpleITK selenium "dask[distributed]" "zarr>=3" ome-zarr fsspec aiohttp)

if [ ! -x "$VENV/bin/python" ]; then
    echo "== creating $VENV"
    "$PY" -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c "import maturin, numpy, pytest, PIL, nrrd, nibabel, tifffile, pydicom, SimpleITK, selenium, dask, distributed, zarr, ome_zarr, fsspec, aiohttp" 2>/dev/null; then
    echo "== installing ${DEPS[*]}"
    "$VENV/bin/python" -m pip install -q --upgrade pip
    "$VENV/bin/python" -m pip install -q "${DEPS[@]}"
fi

if [ "${LIPVOL_SKIP_CLI:-0}" != 1 ] && [ -z "${LIPVOL_CLI:-}" ]; then
    echo "== building the CLI (for the Python-vs-CLI tests)"
    cargo build --release --quiet -p lipvol-cli
fi

echo "== building and installing lipvol (maturin develop --release)"
VIRTUAL_ENV="$PWD/$VENV" CARGO_TARGET_DIR="$PWD/target/py" \
    "$VENV/bin/maturin" develop --release --quiet

if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
    echo "== NOTE: no chromium/chromedriver: the viewer's browser tests (tests/python/test_viewer.py) will be SKIPPED"
    echo "         (apt-get install -y chromium chromium-driver; .ci/run installs them)"
fi

echo "== pytest tests/python"
exec "$VENV/bin/python" -m pytest -rs tests/python "$@"
