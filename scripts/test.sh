#!/usr/bin/env bash
# The whole test suite: the Rust workspace (library, I/O, plots, CLI), then the Python
# package, built and installed into a virtual environment (.venv) that this creates.
# Needs only a Rust toolchain and python3; installs the rest; safe to re-run. The
# viewer's browser tests run when chromium and chromedriver are installed and are
# skipped (with the reason printed) otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test
bash scripts/test-python.sh
