#!/usr/bin/env bash
# The figures of docs/REPRODUCTION.md: Fig. 8 (work images) and Fig. 7 (step-length
# histograms) for the lobster, and the README picture.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p lipvol-cli
bin=target/release/lipvol
out=docs/figures
mkdir -p "$out"
for m in lipschitz lipschitz+ minmax dda; do
  $bin render data/lobster.nrrd --iso 40 --method "$m" -o "$out/lobster-$m.png" \
    --work-image "$out/work-lobster-$m.png" -q
done
$bin bench --suite none data/lobster.nrrd --iso 40 --repeat 1 \
  --methods lipschitz,lipschitz+,minmax,distance,march,dda \
  --step-histogram "$out/steps-lobster.png" > /dev/null
$bin render data/lobster.nrrd --iso 40 -o docs/lobster.png --size 640x512 -q
