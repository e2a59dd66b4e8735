#!/usr/bin/env python3
"""What reading a Zarr store costs lipvol.open_zarr, against the other ways in.

    .venv/bin/python scripts/bench-zarr.py [--size 256] [--repeat 5] [--dir DIR]

Writes one u16 field (a sum of six sinusoids)
as a .npy, a plain Zarr v2 array and an OME-Zarr 0.5 image (Zarr v3, three levels, by
ome-zarr-py), with zarr-python's default codecs and 64^3 chunks, then times, in this
process and in one run (so the ratios hold whatever the machine's load):
Volume.from_numpy (in place), lipvol.open of the .npy (read, and mapped), open_zarr of
each store (level 0, and the level max_memory picks), and the hierarchy build
(lipvol.Renderer) that every way in is followed by. Each row checks that the samples are
the array's. Prints a Markdown table (median and best of --repeat).
"""

import argparse
import pathlib
import statistics
import tempfile
import time

import numpy as np
import zarr
from ome_zarr.format import FormatV05
from ome_zarr.writer import write_image

import lipvol


def field(n):
    z, y, x = np.meshgrid(*[np.linspace(0, 6 * np.pi, n, dtype=np.float32)] * 3, indexing="ij")
    f = np.sin(x) + np.sin(1.3 * y) + np.sin(0.7 * z) + np.sin(x + y) + np.sin(y + z) + np.sin(z + x)
    return np.round((f - f.min()) / (f.max() - f.min()) * 65535).astype(np.uint16)


def timed(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return out, statistics.median(times), min(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--dir", type=pathlib.Path, default=None)
    a = ap.parse_args()
    tmp = tempfile.TemporaryDirectory() if a.dir is None else None
    d = pathlib.Path(tmp.name if tmp else a.dir)
    arr = field(a.size)
    np.save(d / "f.npy", arr)
    z = zarr.create_array(str(d / "f.zarr"), shape=arr.shape, chunks=(64, 64, 64), dtype=arr.dtype, zarr_format=2)
    z[:] = arr
    g = zarr.open_group(str(d / "f.ome.zarr"), mode="w", zarr_format=3)
    write_image(arr, g, scale_factors=(2, 4), axes="zyx", fmt=FormatV05(), storage_options={"chunks": (64, 64, 64)})
    level1 = g["s1"]
    rows = [
        ("Volume.from_numpy (in place)", lambda: lipvol.Volume.from_numpy(arr), arr),
        ("lipvol.open(.npy)", lambda: lipvol.open(d / "f.npy"), arr),
        ("lipvol.open(.npy, mmap=True)", lambda: lipvol.open(d / "f.npy", mmap=True), arr),
        ("open_zarr, Zarr v2 array", lambda: lipvol.open_zarr(d / "f.zarr"), arr),
        ("open_zarr, OME-Zarr 0.5 level 0", lambda: lipvol.open_zarr(d / "f.ome.zarr"), arr),
        (
            f"open_zarr, max_memory -> level 1 {level1.shape}",
            lambda: lipvol.open_zarr(d / "f.ome.zarr", max_memory=level1.nbytes),
            level1[...],
        ),
    ]
    print(f"{a.size}^3 u16 ({arr.nbytes / 2**20:.1f} MiB), 64^3 chunks, zarr {zarr.__version__}, {a.repeat} repeats")
    print("| way in | median | best | / .npy read |")
    print("| --- | --- | --- | --- |")
    results = []
    for name, fn, want in rows:
        vol, med, best = timed(fn, a.repeat)
        assert np.array_equal(vol.to_numpy(), want), name
        results.append((name, med, best))
    npy = results[1][1]
    for name, med, best in results:
        print(f"| {name} | {1e3 * med:.1f} ms | {1e3 * best:.1f} ms | {med / npy:.2f} |")
    vol = lipvol.Volume.from_numpy(arr)
    _, med, best = timed(lambda: lipvol.Renderer(vol), a.repeat)
    print(f"| (then) hierarchy build, lipvol.Renderer | {1e3 * med:.1f} ms | {1e3 * best:.1f} ms | {med / npy:.2f} |")


if __name__ == "__main__":
    main()
