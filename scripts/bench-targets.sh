#!/usr/bin/env bash
# Issue 5's target runs: every method on the 200^3 sphere, the lobster, a 256^3 real scan
# (embryo) and a 512^3 generated field, 1024 x 1024, 2 threads; one JSON per volume in
# docs/bench/, then the targets table (scripts/report.py targets).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs/bench}
size=${SIZE:-1024x1024}
repeat=${REPEAT:-3}
mkdir -p "$out"
cargo build --release -q -p lipvol-cli
bin=target/release/lipvol
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$bin gen sphere --size 200 -o "$tmp/sphere200.nrrd"
$bin gen blobs --size 512 -o "$tmp/blobs512.nrrd"
run() { # name volume iso
  RAYON_NUM_THREADS=2 $bin bench --suite none "$2" --iso "$3" --size "$size" --repeat "$repeat" \
    --json "$tmp/$1.json" | tee "$out/targets-$1.txt"
}
run sphere200 "$tmp/sphere200.nrrd" 6400
run lobster data/lobster.nrrd 40
run embryo data/embryo.nrrd 40
run blobs512 "$tmp/blobs512.nrrd" 160
python3 - "$out/targets-1024.json" "$tmp"/{sphere200,lobster,embryo,blobs512}.json <<'PY'
import json, os, sys
records = []
for path in sys.argv[2:]:
    name = os.path.basename(path)[:-5]
    for r in json.load(open(path)):
        r["volume"] = name
        records.append(r)
json.dump(records, open(sys.argv[1], "w"), indent=1)
PY
python3 scripts/report.py targets "$out/targets-1024.json"
