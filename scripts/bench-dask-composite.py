#!/usr/bin/env python3
"""lipvol.dask.render of a composite (surfaces=) against the opaque render of the same
array, and both against the single-process Renderer, in one run, on LocalClusters of 1 and
2 worker processes; prints JSON. Every composite frame's image and depth are checked equal
to Renderer.render's (bit for bit), every opaque frame's depth too.

    .venv/bin/python scripts/bench-dask-composite.py --size 192 --chunk 64 --width 384 --frames 3

The volume is scripts/bench-dask.py's. Timings are wall clock on whatever else this
machine runs: compare ratios within one run.
"""

import argparse
import importlib.util
import json
import os
import pathlib
import statistics
import time

import numpy as np

SURFACES = [(96, "#3060ff", 0.3), (128, "#ffc828", 0.5), (160, "#ff2020", 0.8)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=192)
    ap.add_argument("--chunk", type=int, default=64)
    ap.add_argument("--width", type=int, default=384)
    ap.add_argument("--height", type=int, default=None)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--iso", type=float, default=128.0)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--order", default="1,2")
    args = ap.parse_args()
    height = args.height or args.width

    import dask.array as da
    import distributed

    import lipvol
    import lipvol.dask as ldask

    spec = importlib.util.spec_from_file_location("bench_dask", pathlib.Path(__file__).with_name("bench-dask.py"))
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    vol = bench.volume(args.size)
    cams = [lipvol.Camera.orbit(azimuth=-60 + 15 * i, elevation=25, distance=2.2 * args.size) for i in range(args.frames)]
    out = {"size": args.size, "chunk": args.chunk, "image": [args.width, height], "frames": args.frames,
           "surfaces": SURFACES, "iso (opaque)": args.iso}

    renderer = lipvol.Renderer(lipvol.Volume.from_numpy(vol))
    want = {}
    for kind, kw in (("opaque", {"iso": args.iso}), ("composite", {"surfaces": SURFACES})):
        wall, cpu = [], []
        for i, cam in enumerate(cams):
            c = time.process_time()
            r = renderer.render(camera=cam, width=args.width, height=height, threads=args.cores, **kw)
            cpu.append(time.process_time() - c)
            wall.append(r.stats["render_ms"] / 1e3)
            want[kind, i] = r
        out[f"single_{kind}_frame_s"] = statistics.median(wall)
        out[f"single_{kind}_frame_cpu_s"] = statistics.median(cpu)
        out[f"single_{kind}_samples"] = int(want[kind, 0].work.sum())

    arr = da.from_array(vol, chunks=args.chunk)
    for workers in [int(w) for w in args.order.split(",")]:
        threads = max(args.cores // workers, 1)
        cluster = distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, env={"RAYON_NUM_THREADS": str(threads)},
        )
        client = distributed.Client(cluster)
        res = {"threads_per_worker": threads}
        try:
            ldask.render(arr, args.iso, camera=cams[0], width=args.width, height=height, client=client)
            for kind, kw in (("opaque", {"iso": args.iso}), ("composite", {"surfaces": SURFACES})):
                frame_s, block_cpu, stats = [], [], []
                for i, cam in enumerate(cams):
                    t = time.perf_counter()
                    r = ldask.render(arr, camera=cam, width=args.width, height=height, client=client, **kw)
                    frame_s.append(time.perf_counter() - t)
                    block_cpu.append(sum(r.stats["block_cpu_ms"]) / 1e3)
                    stats.append(r.stats)
                    w = want[kind, i]
                    assert np.array_equal(r.depth.view(np.uint32), w.depth.view(np.uint32)), f"{kind} frame {i} depth"
                    if kind == "composite":
                        assert np.array_equal(r.image, w.image), f"composite frame {i} image"
                res[kind] = {
                    "blocks": stats[0]["blocks"],
                    "frame_s (median)": statistics.median(frame_s),
                    "frame_s (all)": frame_s,
                    "block_cpu_s (sum per frame, median)": statistics.median(block_cpu),
                    "samples (frame 0)": stats[0]["samples"],
                }
                if kind == "composite":
                    s = stats[0]
                    res[kind].update({
                        "segments (frame 0)": s["segments"],
                        "crossings returned (frame 0)": s["crossings"],
                        "crossings composited (frame 0)": s["composited_crossings"],
                        "entry rounds / re-walked segments (frame 0)": [s["entry_rounds"], s["rewalked_segments"]],
                        "record MB (frame 0, 1 + 2 + 8 x 4 + 4 x 2 + 10 x 2K bytes per segment, 33 per crossing)":
                            (s["segments"] * (1 + 2 + 32 + 8 + 20 * len(SURFACES)) + 33 * s["crossings"]) / 1e6,
                    })
        finally:
            ldask.release(arr, client=client)
            client.close()
            cluster.close()
        out[f"workers_{workers}"] = res
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    main()
