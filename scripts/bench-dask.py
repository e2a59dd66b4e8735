#!/usr/bin/env python3
"""lipvol.dask.render on a LocalCluster of 1 and 2 worker processes against the
single-process Renderer, on one generated volume; prints JSON (and checks that every
depth image equals the single-process one).

    .venv/bin/python scripts/bench-dask.py --size 192 --chunk 64 --frames 5

Each worker runs rayon on --threads threads (RAYON_NUM_THREADS in its environment), so
that 1 worker x 2 threads and 2 workers x 1 thread use the same cores. Timings are wall
clock on whatever else this machine runs: compare ratios within one run.
"""

import argparse
import json
import os
import statistics
import time

import numpy as np


def volume(n, seed=1):
    """A smooth u8 field (a sum of sinusoids), like lipvol gen's blobs."""
    rng = np.random.default_rng(seed)
    z, y, x = np.meshgrid(*[np.arange(n, dtype=np.float32)] * 3, indexing="ij")
    s = np.zeros((n, n, n), np.float32)
    for _ in range(6):
        k = rng.uniform(0.02, 0.27, 3).astype(np.float32) * (64 / n)
        s += np.sin(k[0] * x + k[1] * y + k[2] * z + rng.uniform(0, 6.28))
    return np.clip(127.5 + 127.5 * s / 6, 0, 255).astype(np.uint8)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=192)
    ap.add_argument("--chunk", type=int, default=64)
    ap.add_argument("--width", type=int, default=512)
    ap.add_argument("--height", type=int, default=512)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--iso", type=float, default=128.0)
    ap.add_argument("--cores", type=int, default=2, help="cores to use in all (threads x workers)")
    ap.add_argument("--order", default="1,2", help="worker counts, in the order run")
    args = ap.parse_args()

    import dask.array as da
    import distributed

    import lipvol
    import lipvol.dask as ldask

    vol = volume(args.size)
    cams = [lipvol.Camera.orbit(azimuth=-60 + 15 * i, elevation=25, distance=2.2 * args.size) for i in range(args.frames)]
    out = {"size": args.size, "chunk": args.chunk, "image": [args.width, args.height], "frames": args.frames}

    t = time.perf_counter()
    renderer = lipvol.Renderer(lipvol.Volume.from_numpy(vol))
    out["single_build_s"] = time.perf_counter() - t
    want = {}
    times, cpu = [], []
    for i, cam in enumerate(cams):
        c = time.process_time()
        r = renderer.render(args.iso, camera=cam, width=args.width, height=args.height, threads=args.cores)
        cpu.append(time.process_time() - c)
        want[i] = r.depth
        times.append(r.stats["render_ms"] / 1e3)
    out["single_frame_s"] = statistics.median(times)
    out["single_frame_cpu_s"] = statistics.median(cpu)
    out["single_hit_fraction"] = float(np.isfinite(want[0]).mean())

    arr = da.from_array(vol, chunks=args.chunk)
    for workers in [int(w) for w in args.order.split(",")]:
        threads = max(args.cores // workers, 1)
        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            env={"RAYON_NUM_THREADS": str(threads)},
        )
        client = distributed.Client(cluster)
        try:
            t = time.perf_counter()
            first = ldask.render(arr, args.iso, camera=cams[0], width=args.width, height=args.height, client=client)
            first_s = time.perf_counter() - t
            assert np.array_equal(first.depth.view(np.uint32), want[0].view(np.uint32))
            frame_s, block_ms, block_px, block_cpu = [], [], [], []
            for i, cam in enumerate(cams):
                t = time.perf_counter()
                r = ldask.render(arr, args.iso, camera=cam, width=args.width, height=args.height, client=client)
                frame_s.append(time.perf_counter() - t)
                block_ms.extend(r.stats["block_render_ms"])
                block_px.extend(r.stats["block_pixels"])
                block_cpu.extend(r.stats["block_cpu_ms"])
                assert np.array_equal(r.depth.view(np.uint32), want[i].view(np.uint32)), f"frame {i} differs"
            out[f"workers_{workers}"] = {
                "threads_per_worker": threads,
                "blocks": first.stats["blocks"],
                "first_frame_s (read + build + render)": first_s,
                "build_cpu_s (sum over blocks)": first.stats["build_once_ms"] / 1e3,
                "frame_s (median)": statistics.median(frame_s),
                "block_render_ms (median)": statistics.median(block_ms),
                "block_render_ms (sum per frame)": sum(block_ms) / len(cams),
                "block_render_ms (max)": max(block_ms),
                "footprint_pixels (sum per frame)": sum(block_px) / len(cams),
                "ns_per_footprint_pixel (wall)": 1e6 * sum(block_ms) / max(sum(block_px), 1),
                "block_cpu_ms (sum per frame)": sum(block_cpu) / len(cams),
                "cpu_ns_per_footprint_pixel": 1e6 * sum(block_cpu) / max(sum(block_px), 1),
                "block_memory_bytes (median)": statistics.median(b["memory_bytes"] for b in ldask._PLANS[next(iter(ldask._PLANS))]["built"]),
            }
        finally:
            ldask.release(arr, client=client)
            client.close()
            cluster.close()

    # The merge, alone: two full-image partials.
    w, h = args.width, args.height
    part = {
        "x0": 0, "y0": 0, "w": w, "h": h,
        "entry": np.ones((h, w), np.uint8), "hit": np.random.rand(2, h, w),
        "owner": np.zeros((2, h, w), np.int32), "work": np.zeros((h, w), np.uint32),
        "blocks": 1, "block_seconds": [0.0], "block_pixels": [w * h], "block_cpu_seconds": [0.0],
    }
    t = time.perf_counter()
    for _ in range(5):
        ldask._combine(part, part)
    out["combine_full_image_ms"] = 1e3 * (time.perf_counter() - t) / 5
    out["partial_bytes_per_pixel"] = 1 + 16 + 8 + 4
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    main()
