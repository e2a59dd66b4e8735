#!/usr/bin/env bash
# A volume several times larger than the memory limit, indexed and rendered under it
# (issue 14): the limit is enforced by the kernel (a memory cgroup), not only by lipvol's
# own --max-memory accounting, and the images are compared with an unconstrained
# in-memory render of the same volume.
#
# Usage: scripts/bench-over-memory.sh [DIR]
#   env: SIZE=1024 samples per axis, LIMIT=256M, ISO=128, METHOD=lipschitz+, TIMEOUT=900 s
#   per constrained run.
# Needs root and a memory cgroup (v1 or v2); it says so and stops otherwise. It drops the
# page cache once (so the constrained runs read the file from disk and their pages are
# charged to the cgroup) and removes the cgroup it made. Not part of CI: it writes SIZE^3
# bytes and takes a few minutes.
set -euo pipefail

DIR=${1:-/tmp/lipvol-over-memory}
SIZE=${SIZE:-1024}
LIMIT=${LIMIT:-256M}
ISO=${ISO:-128}
METHOD=${METHOD:-lipschitz+}
TIMEOUT=${TIMEOUT:-900}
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
  PEAK=memory.peak; ANON="anon"
elif [ -d /sys/fs/cgroup/memory ]; then
  CG=/sys/fs/cgroup/memory/$NAME; mkdir "$CG"
  echo "$LIMIT_BYTES" > "$CG/memory.limit_in_bytes"
  echo "$LIMIT_BYTES" > "$CG/memory.memsw.limit_in_bytes" 2>/dev/null || true
  PEAK=memory.max_usage_in_bytes; ANON="rss"
else
  echo "bench-over-memory: no memory cgroup here"; exit 1
fi
trap 'rmdir "$CG" 2>/dev/null || true' EXIT

mkdir -p "$DIR"
VOL=$DIR/blobs$SIZE.nrrd
[ -f "$VOL" ] || "$LIPVOL" gen blobs --size "$SIZE" --no-gzip -o "$VOL"
VOLUME_BYTES=$(( SIZE * SIZE * SIZE ))
echo "volume $VOL: $VOLUME_BYTES bytes; limit $LIMIT ($LIMIT_BYTES bytes): $(awk "BEGIN{printf \"%.1f\", $VOLUME_BYTES/$LIMIT_BYTES}")x the limit"

RENDER=(--iso "$ISO" --method "$METHOD" --size 512x512 --threads 2)
t0=$(date +%s.%N)
"$LIPVOL" render "$VOL" "${RENDER[@]}" -o "$DIR/ref.png" --depth "$DIR/ref-depth.npy" --quiet
printf 'reference: read into memory, no limit, built and rendered in %.1f s\n' "$(echo "$(date +%s.%N) - $t0" | bc)"

# Runs a command inside the cgroup, killed after TIMEOUT s; prints its exit status, wall
# time, the cgroup's peak (anonymous memory and page cache together: the limit, once the
# file's pages fill it) and the peak of its anonymous memory alone (sampled every 0.1 s),
# and the page faults that read the disk.
constrained() {
  local what=$1; shift
  sync; echo 1 > /proc/sys/vm/drop_caches
  echo 0 > "$CG/$PEAK" 2>/dev/null || true
  local faults0; faults0=$(awk '/^pgmajfault /{print $2}' "$CG/memory.stat")
  local t0; t0=$(date +%s.%N)
  local rc=0
  timeout "$TIMEOUT" sh -c 'echo $$ > "$1/cgroup.procs"; shift; exec "$@"' sh "$CG" "$@" &
  local pid=$! anon_peak=0 anon
  while kill -0 "$pid" 2>/dev/null; do
    anon=$(awk -v k="$ANON" '$1 == k {print $2}' "$CG/memory.stat")
    [ "${anon:-0}" -gt "$anon_peak" ] && anon_peak=$anon
    sleep 0.1
  done
  wait "$pid" || rc=$?
  local t1; t1=$(date +%s.%N)
  local faults1; faults1=$(awk '/^pgmajfault /{print $2}' "$CG/memory.stat")
  printf '%-52s rc %3d  %7.1f s  cgroup peak %6.1f MiB  anonymous peak %6.1f MiB  disk faults %s\n' \
    "$what" "$rc" "$(echo "$t1 - $t0" | bc)" "$(echo "$(cat "$CG/$PEAK") / 1048576" | bc -l)" \
    "$(echo "$anon_peak / 1048576" | bc -l)" "$((faults1 - faults0))"
}

constrained "index --mmap --max-memory $LIMIT" "$LIPVOL" index "$VOL" --mmap --max-memory "$LIMIT" -o "$DIR/big.lvh"
constrained "render --mmap --index --max-memory $LIMIT ($METHOD, iso $ISO)" "$LIPVOL" render "$VOL" --mmap --index "$DIR/big.lvh" \
  --max-memory "$LIMIT" "${RENDER[@]}" -o "$DIR/mapped.png" --depth "$DIR/mapped-depth.npy" --quiet
constrained "render --mmap (builds) --max-memory $LIMIT ($METHOD, iso $ISO)" "$LIPVOL" render "$VOL" --mmap \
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
