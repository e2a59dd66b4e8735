#!/usr/bin/env bash
# Regenerates docs/REPRODUCTION.md: the paper suite benchmark, its tables, the figures.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lipvol-cli
target/release/lipvol bench --suite paper --size 512x512 --repeat 3 \
  --json docs/bench/paper-512.json --step-histogram docs/figures/steps-sphere32.png \
  | tee docs/bench/paper-512.txt
python3 scripts/report.py fill docs/REPRODUCTION.template.md docs/bench/paper-512.json \
  > docs/REPRODUCTION.md
scripts/figures.sh
