#!/usr/bin/env bash
# A volume several times larger than the memory limit, indexed and rendered under it
# (issue 14): the limit is enforced by the kernel (a memory cgroup), not only by lipvol's
# own --max-memory accounting, and the images are compared with an unconstrained
# in-memory render of the same volume.
#
# Usage: scripts/bench-over-memory.sh [DIR]   (env: SIZE=1024 samples per axis, LIMIT=256M)
# Needs root and a memory cgroup (v1 or v2); it says so and stops otherwise. It drops the
# page cache once (so the constrained runs read the file from disk and their pages are
# charged to the cgroup) and removes the cgroup it made. Not part of CI: it writes SIZE^3
# bytes and takes a few minutes.
set -euo pipefail

DIR=${1:-/tmp/lipvol-over-memory}
SIZE=${SIZE:-1024}
LIMIT=${LIMIT:-256M}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
LIPVOL=${LIPVOL:-$ROOT/target/release/lipvol}

[ "$(id -u)" = 0 ] || { echo "bench-over-memory: needs root (it makes a memory cgroup)"; exit 1; }
[ -x "$LIPVOL" ] || { echo "bench-over-memory: build first: cargo build --release -p lipvol-cli"; exit 1; }

bytes() { case "$1" in *G) echo $(( ${1%G} << 30 ));; *M) echo $(( ${1%M} << 20 ));; *) echo "$1";; esac; }
LIMIT_BYTES=$(bytes "$LIMIT")

# The cgroup: v2 where the memory controller is there, else v1.
NAME=lipvol-over-memory-$$
if [ -f /sys/fs/cgroup/cgroup.controllers ] && grep -qw memory /sys/fs/cgroup/cgroup.controllers; then
  CG=/sys/fs/cgroup/$NAME; mkdir "$CG"
  echo "$LIMIT_BYTES" > "$CG/memory.max"; echo 0 > "$CG/memory.swap.max" 2>/dev/null || true
  PEAK=memory.peak; EVENTS="memory.events"
elif [ -d /sys/fs/cgroup/memory ]; then
  CG=/sys/fs/cgroup/memory/$NAME; mkdir "$CG"
  echo "$LIMIT_BYTES" > "$CG/memory.limit_in_bytes"
  echo "$LIMIT_BYTES" > "$CG/memory.memsw.limit_in_bytes" 2>/dev/null || true
  PEAK=memory.max_usage_in_bytes; EVENTS=memory.failcnt
else
  echo "bench-over-memory: no memory cgroup here"; exit 1
fi
trap 'rmdir "$CG" 2>/dev/null || true' EXIT

mkdir -p "$DIR"
VOL=$DIR/blobs$SIZE.nrrd
[ -f "$VOL" ] || "$LIPVOL" gen blobs --size "$SIZE" --no-gzip -o "$VOL"
VOLUME_BYTES=$(( SIZE * SIZE * SIZE ))
echo "volume $VOL: $VOLUME_BYTES bytes; limit $LIMIT ($LIMIT_BYTES bytes): $(awk "BEGIN{printf \"%.1f\", $VOLUME_BYTES/$LIMIT_BYTES}")x the limit"

RENDER=(--iso 128 --size 512x512 --threads 2)
echo "reference: an in-memory render, no limit"
"$LIPVOL" render "$VOL" "${RENDER[@]}" -o "$DIR/ref.png" --depth "$DIR/ref-depth.npy" --quiet

# Runs a command inside the cgroup; prints its wall time, the cgroup's peak and limit hits.
constrained() {
  local what=$1; shift
  sync; echo 1 > /proc/sys/vm/drop_caches
  echo 0 > "$CG/$PEAK" 2>/dev/null || true
  local t0=$(date +%s.%N) rc=0
  sh -c 'echo $$ > "$1/cgroup.procs"; shift; exec "$@"' sh "$CG" "$@" || rc=$?
  local t1=$(date +%s.%N)
  local events; events=$(if [ "$EVENTS" = memory.events ]; then awk '/^max /{print $2}' "$CG/$EVENTS"; else cat "$CG/$EVENTS"; fi)
  printf '%-44s rc %d  %6.1f s  cgroup peak %5.1f MiB  limit hits %s\n' "$what" "$rc" \
    "$(echo "$t1 - $t0" | bc)" "$(echo "$(cat "$CG/$PEAK") / 1048576" | bc -l)" "$events"
}

constrained "index --mmap --max-memory $LIMIT" "$LIPVOL" index "$VOL" --mmap --max-memory "$LIMIT" -o "$DIR/big.lvh"
constrained "render --mmap --index --max-memory $LIMIT" "$LIPVOL" render "$VOL" --mmap --index "$DIR/big.lvh" \
  --max-memory "$LIMIT" "${RENDER[@]}" -o "$DIR/mapped.png" --depth "$DIR/mapped-depth.npy" --quiet
constrained "render --mmap (builds) --max-memory $LIMIT" "$LIPVOL" render "$VOL" --mmap \
  --max-memory "$LIMIT" "${RENDER[@]}" -o "$DIR/built.png" --depth "$DIR/built-depth.npy" --quiet
echo "without --mmap, lipvol refuses before reading (exit 2):"
constrained "render --max-memory $LIMIT (no --mmap)" "$LIPVOL" render "$VOL" --max-memory "$LIMIT" \
  "${RENDER[@]}" -o "$DIR/refused.png" --quiet || true

for run in mapped built; do
  if cmp -s "$DIR/ref.png" "$DIR/$run.png" && cmp -s "$DIR/ref-depth.npy" "$DIR/$run-depth.npy"; then
    echo "$run: image and depth equal the in-memory render, byte for byte"
  else
    echo "$run: DIFFERS from the in-memory render"; exit 1
  fi
done
