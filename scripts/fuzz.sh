#!/usr/bin/env bash
# Fuzzes every reader (docs/RELIABILITY.md): builds the cargo-fuzz targets on nightly, then
# runs each for RUNS executions (default 2.2 million) or SECONDS seconds, whichever comes
# first, from its seed corpus, and prints one line per target with the executions and
# whether it found a crash (kept under fuzz/artifacts/TARGET/).
#
#   scripts/fuzz.sh [TARGET...]     RUNS=... SECONDS_PER_TARGET=... to change the budget
#
# Needs `cargo install cargo-fuzz` and the nightly toolchain. The four file-based targets
# write each input to a scratch file: on ext4 a truncate-and-rewrite is flushed to disk at
# close (the `auto_da_alloc` rule), which made them 60 times slower, so the scratch files
# go to /dev/shm (tmpfs) when it exists.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
RUNS=${RUNS:-2200000}
SECONDS_PER_TARGET=${SECONDS_PER_TARGET:-1200}
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(vti tiff nrrd npy nifti metaimage dicom)
[ -d /dev/shm ] && export TMPDIR=/dev/shm
cargo +nightly fuzz build -O -s none
bin=target/x86_64-unknown-linux-gnu/release
work=$(mktemp -d)
for t in "${targets[@]}"; do
  mkdir -p "$work/$t" "artifacts/$t"
  log="$work/$t.log"
  status=0
  nice -n 15 "$bin/$t" "$work/$t" "seeds/$t" -runs="$RUNS" -max_total_time="$SECONDS_PER_TARGET" \
    -max_len=65536 -rss_limit_mb=2048 -artifact_prefix="artifacts/$t/" >"$log" 2>&1 || status=$?
  done_line=$(grep -E '^Done [0-9]+ runs' "$log" | tail -1 || true)
  if [ $status -eq 0 ]; then
    echo "$t: ${done_line:-no summary (see $log)}"
  else
    echo "$t: CRASH or limit (exit $status), see $log and fuzz/artifacts/$t/"
  fi
done
