#!/usr/bin/env python3
"""Times `Renderer.trace` of a view's primary rays against `Renderer.render` of the same
view (issue 10, item 5), and the fixed cost of `trace` on rays that miss the volume.

    .venv/bin/python scripts/bench-trace.py [--volume data/lobster.nrrd] [--iso 40]
        [--size 1024] [--repeat 7] [--threads 2] [--methods lipschitz+,minmax]

Each configuration is timed round-robin (render, trace, miss rays, ...) so that load on
the machine hits all alike; the median wall time of each is printed, with the ratio
trace / render. Trace results are compared with the render's depth (bit for bit in
float32, as tests/python/test_render.py checks).
"""
import argparse
import statistics
import time
import warnings

import numpy as np

import lipvol


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--volume", default="data/lobster.nrrd")
    p.add_argument("--iso", type=float, default=40.0)
    p.add_argument("--size", type=int, default=1024)
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--methods", default="lipschitz+")
    p.add_argument("--miss", type=int, default=1_000_000, help="miss rays (0: none)")
    p.add_argument("--azimuth", type=float, default=-90.0)
    p.add_argument("--elevation", type=float, default=35.0)
    a = p.parse_args()
    # The miss rays hit nothing, which `trace` warns about on every call.
    warnings.simplefilter("ignore", UserWarning)

    vol = lipvol.open(a.volume)
    r = lipvol.Renderer(vol)
    cam = lipvol.Camera.orbit(a.azimuth, a.elevation)
    n = a.size
    o, d = cam.rays(vol, n, n, iso=a.iso)
    # Rays that miss the volume: from far outside, pointing away from it.
    lo = np.array([-1e4, -1e4, -1e4])
    mo = np.tile(lo, (a.miss, 1)) + np.random.default_rng(0).random((a.miss, 3))
    md = np.tile([-1.0, -0.5, -0.25], (a.miss, 1))
    methods = a.methods.split(",")
    times = {}

    def clock(key, f):
        t0 = time.perf_counter()
        out = f()
        times.setdefault(key, []).append(1e3 * (time.perf_counter() - t0))
        return out

    for m in methods:  # warm-up (per-threshold structures, lazily built masks)
        res = r.render(a.iso, camera=cam, width=n, height=n, method=m, threads=a.threads)
        t = r.trace(o, d, a.iso, method=m, threads=a.threads)
        same = np.array_equal(t.astype(np.float32).reshape(n, n), res.depth)
        print(f"{m}: trace == render depth (float32): {same}")
    stats = {}
    for _ in range(a.repeat):
        for m in methods:
            clock(("render", m), lambda: r.render(a.iso, camera=cam, width=n, height=n, method=m, threads=a.threads))
            _, s = clock(("trace", m), lambda: r.trace(o, d, a.iso, method=m, threads=a.threads, return_stats=True))
            for k in ("rays_ms", "trace_ms"):
                stats.setdefault((k, m), []).append(s[k])
        if a.miss:
            clock(("miss", methods[0]), lambda: r.trace(mo, md, a.iso, method=methods[0], threads=a.threads))
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"{a.volume} iso {a.iso} {n}x{n}, {a.threads} threads, median of {a.repeat} (ms)")
    for m in methods:
        rr, tt = med[("render", m)], med[("trace", m)]
        # Per round, trace / the render next to it: what load changes least.
        ratio = statistics.median(t / r_ for t, r_ in zip(times[("trace", m)], times[("render", m)]))
        rays_ms = statistics.median(stats[("rays_ms", m)])
        trace_ms = statistics.median(stats[("trace_ms", m)])
        print(
            f"  {m:12s} render {rr:8.1f}  trace {tt:8.1f} (rays_ms {rays_ms:.1f}, trace_ms {trace_ms:.1f})"
            f"  trace/render {tt / rr:.2f}, per round {ratio:.2f}"
        )
    if a.miss:
        print(f"  {a.miss} miss rays ({methods[0]}): {med[('miss', methods[0])]:.1f}")


if __name__ == "__main__":
    main()
