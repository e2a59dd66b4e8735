#!/usr/bin/env python3
"""Renders a generated Zarr store several times larger than ``max_memory`` with
``lipvol.ChunkedRenderer`` in one process and reports the process's peak RSS (issue 14:
"a chunked source behind a bounded LRU cache"); with ``--compare``, also the in-memory
render of the same store (``open_zarr`` + ``Renderer``) in another process, its peak RSS,
and whether the two images are equal bit for bit.

    .venv/bin/python scripts/chunked-memory.py                     # 512^3 float32, 128M
    .venv/bin/python scripts/chunked-memory.py --n 384 --compare

Each measurement runs in a fresh interpreter (``VmHWM``: its peak RSS), after a
baseline: the same interpreter with lipvol, NumPy and zarr imported and the store opened,
so that "peak - baseline" is what the render added. The store is written slab by slab
(never whole in memory) into --dir and kept for the next run.
"""

import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))

# A smooth field with many surfaces: three sine waves over a radial ramp (as
# `lipvol gen waves`-like volumes), in [-3, 6].
FIELD = """
def slab(n, z0, z1):
    import numpy as np
    z, y, x = np.meshgrid(
        np.linspace(-1, 1, n)[z0:z1], np.linspace(-1, 1, n), np.linspace(-1, 1, n), indexing="ij"
    )
    return (np.sin(7 * x) + np.sin(9 * y) + np.sin(11 * z) + 2 * (x * x + y * y + z * z)).astype(np.float32)
"""

CHILD = r"""
import json, sys, time
import numpy as np, zarr, lipvol
args = json.loads(sys.argv[1])
arr = zarr.open_array(args["store"], mode="r")
def rss_mib():
    # VmHWM: this process image's peak RSS (ru_maxrss would carry the parent's peak
    # across fork and exec).
    with open("/proc/self/status") as f:
        return next(int(l.split()[1]) for l in f if l.startswith("VmHWM:")) / 1024.0
out = {"baseline_rss_mib": rss_mib()}
cam = lipvol.Camera.orbit(azimuth=-40, elevation=25)
t0 = time.perf_counter()
if args["mode"] == "chunked":
    r = lipvol.ChunkedRenderer(arr, args["max_memory"], block=args["block"])
    r._skip_hit_pixels = args.get("skip", True)
    out["blocks"] = r.blocks
    frames = []
    for iso in args["isos"]:
        t = time.perf_counter()
        res = r.render(iso, camera=cam, width=args["size"], height=args["size"])
        s = res.stats
        frames.append({"iso": iso, "seconds": time.perf_counter() - t, "loads": s["loads"],
                       "evictions": s["evictions"], "cache_hits": s["cache_hits"],
                       "chunk_reads": s["chunk_reads"],
                       "load_ms": s["load_ms"], "blocks_rendered": s["blocks_rendered"],
                       "blocks_skipped": s["blocks_skipped"], "pixels_traced": s["pixels_traced"],
                       "pixels_skipped": s["pixels_skipped"], "samples": s["samples"]})
    out["frames"] = frames
    out["cache"] = r.cache_info()
elif args["mode"] == "memory":
    vol = lipvol.Volume.from_numpy(arr[...])
    t = time.perf_counter()
    rr = lipvol.Renderer(vol)
    out["build_seconds"] = time.perf_counter() - t
    frames = []
    for iso in args["isos"]:
        t = time.perf_counter()
        res = rr.render(iso, camera=cam, width=args["size"], height=args["size"])
        frames.append({"iso": iso, "seconds": time.perf_counter() - t})
    out["frames"] = frames
out["seconds"] = time.perf_counter() - t0
if args.get("save"):
    np.savez(args["save"], depth=res.depth, image=res.image)
out["peak_rss_mib"] = rss_mib()
print(json.dumps(out))
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=512, help="samples per side (float32)")
    ap.add_argument("--chunk", type=int, default=128, help="Zarr chunk side")
    ap.add_argument("--block", type=int, default=128, help="ChunkedRenderer block side")
    ap.add_argument("--max-memory", default="128M")
    ap.add_argument("--size", type=int, default=384, help="image side")
    ap.add_argument("--iso", type=float, nargs="+", default=[1.5, 2.5])
    ap.add_argument("--dir", default="/tmp/lipvol-chunked-bench")
    ap.add_argument("--compare", action="store_true", help="also render in memory and compare")
    ap.add_argument("--no-skip-too", action="store_true",
                    help="also run ChunkedRenderer with every block tracing its whole footprint (no skip of pixels already hit)")
    a = ap.parse_args()

    import zarr

    os.makedirs(a.dir, exist_ok=True)
    store = os.path.join(a.dir, f"waves{a.n}-c{a.chunk}.zarr")
    if not os.path.exists(os.path.join(store, "zarr.json")):
        t = time.perf_counter()
        z = zarr.create_array(store=store + ".tmp", shape=(a.n,) * 3, chunks=(a.chunk,) * 3, dtype="float32", overwrite=True)
        ns = {}
        exec(FIELD, ns)
        for z0 in range(0, a.n, a.chunk):
            z1 = min(z0 + a.chunk, a.n)
            z[z0:z1] = ns["slab"](a.n, z0, z1)
        os.replace(store + ".tmp", store)
        print(f"wrote {store} in {time.perf_counter() - t:.1f} s", file=sys.stderr)
    nbytes = 4 * a.n**3
    py = sys.executable

    def run(mode, **extra):
        args = dict(store=store, mode=mode, max_memory=a.max_memory, block=a.block, size=a.size, isos=a.iso, **extra)
        p = subprocess.run([py, "-c", CHILD, json.dumps(args)], capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"{mode} failed:\n{p.stderr}")
        return json.loads(p.stdout)

    report = {"store": store, "samples_mib": nbytes / 2**20, "max_memory": a.max_memory, "image": a.size,
              "chunk": a.chunk, "block": a.block, "cpus": os.cpu_count()}
    report["chunked"] = run("chunked", save=os.path.join(a.dir, "chunked.npz") if a.compare else None)
    if a.no_skip_too:
        report["chunked_no_skip"] = run("chunked", skip=False)
    if a.compare:
        import numpy as np

        report["memory"] = run("memory", save=os.path.join(a.dir, "memory.npz"))
        c, m = np.load(os.path.join(a.dir, "chunked.npz")), np.load(os.path.join(a.dir, "memory.npz"))
        report["depth_equal_bits"] = bool(np.array_equal(c["depth"].view(np.uint32), m["depth"].view(np.uint32)))
        report["image_equal"] = bool(np.array_equal(c["image"], m["image"]))
        report["hit_fraction"] = float(np.isfinite(m["depth"]).mean())
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
