#!/usr/bin/env bash
# The whole test suite: the Rust workspace (library, I/O, CLI), then the Python package
# in its own virtual environment. Installs what it needs; safe to re-run.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p lipvol-cli
cargo test --workspace
if [ -f scripts/test-python.sh ]; then
  bash scripts/test-python.sh
fi
