"""lipvol.ChunkedRenderer (a volume read block by block into a cache bounded in bytes)
against the in-memory Renderer.render: the same depth and colour bit for bit, for several
block sizes, rays lying in the blocks' shared faces, the default (surface-framed) camera,
threshold changes, a cache smaller than the volume (evictions counted) and one that holds
everything (a second frame reads nothing); a Zarr store read a block at a time; bad input."""

import numpy as np
import pytest

import lipvol


def blobs(shape, seed=3):
    """A few Gaussian blobs, scaled to 0..255 (a u8 volume with real surfaces)."""
    rng = np.random.default_rng(seed)
    z, y, x = np.meshgrid(*[np.arange(n, dtype=np.float64) for n in shape], indexing="ij")
    f = np.zeros(shape)
    for _ in range(6):
        c = rng.uniform(0, 1, 3) * np.array(shape)
        r = rng.uniform(0.15, 0.3) * min(shape)
        f += np.exp(-((z - c[0]) ** 2 + (y - c[1]) ** 2 + (x - c[2]) ** 2) / (2 * r * r))
    return (255 * f / f.max()).astype(np.uint8)


class Counting:
    """An array-like over a NumPy array that counts its reads (the cache's loader calls)."""

    def __init__(self, a, chunks=None):
        self.a, self.shape, self.dtype, self.reads = a, a.shape, a.dtype, 0
        if chunks is not None:
            self.chunks = chunks

    def __getitem__(self, index):
        self.reads += 1
        return self.a[index]


def single(array, iso, camera, w, h, spacing=None, origin=None, **kw):
    vol = lipvol.Volume.from_numpy(array, spacing=spacing, origin=origin)
    return lipvol.Renderer(vol).render(iso, camera=camera, width=w, height=h, **kw)


def assert_same(got, want, min_hits=20):
    assert got.depth.dtype == np.float32 and got.depth.shape == want.depth.shape
    hits = np.isfinite(want.depth).sum()
    assert hits > want.depth.size // min_hits, f"only {hits} hits: the test would test nothing"
    differ = (got.depth.view(np.uint32) != want.depth.view(np.uint32)).sum()
    assert differ == 0, f"{differ} depths differ"
    assert np.array_equal(got.image, want.image), "colours differ"


VOL = blobs((30, 26, 34))
CAM = lipvol.Camera.orbit(azimuth=-50, elevation=30, distance=90.0)
BIG = "1G"


@pytest.mark.parametrize("block", [34, 16, (7, 9, 11), (2, 25, 3), 5])
def test_block_sizes_match_in_memory(block):
    r = lipvol.ChunkedRenderer(VOL, BIG, block=block)
    for iso in (60.0, 140.0):
        got = r.render(iso, camera=CAM, width=80, height=64)
        assert_same(got, single(VOL, iso, CAM, 80, 64))
    assert got.stats["blocks"] == r.blocks > 0


def test_shading_options_and_spacing_match():
    sp, org = (0.7, 1.1, 1.3), (-3.0, 2.0, 5.5)
    cam = lipvol.Camera.orbit(azimuth=30, elevation=-20, distance=110.0)
    opts = dict(color=(200, 120, 40), background=(10, 20, 30, 255), shading={"specular": 0.5}, method="dda")
    r = lipvol.ChunkedRenderer(VOL, BIG, block=(9, 8, 13), spacing=sp, origin=org)
    got = r.render(100.0, camera=cam, width=72, height=60, **opts)
    assert_same(got, single(VOL, 100.0, cam, 72, 60, spacing=sp, origin=org, **opts))


def test_rays_in_shared_block_faces():
    # Orthographic rays along each axis through integer sample coordinates: they lie in
    # the sample planes where the blocks meet (block 4: x = 4, 8, 12).
    n = 17
    vol = blobs((n, n, n), seed=5)
    r = lipvol.ChunkedRenderer(vol, BIG, block=4)
    c = (n - 1) / 2
    size = 2 * (n - 1)
    q = c + 0.25
    for eye, up in (
        ((q, q, -20.0), (0.0, 1.0, 0.0)),
        ((q, -20.0, q), (0.0, 0.0, 1.0)),
        ((40.0, q, q), (0.0, 0.0, 1.0)),
    ):
        target = tuple(c if e in (-20.0, 40.0) else e for e in eye)
        cam = lipvol.Camera.look_at_ortho(eye, target, up=up, height=float(n - 1))
        for iso in (100.0, 128.0):
            got = r.render(iso, camera=cam, width=size, height=size)
            assert_same(got, single(vol, iso, cam, size, size))


def test_default_camera_frames_the_surface_and_eye_inside():
    vol = blobs((28, 24, 20), seed=9).astype(np.float32)
    r = lipvol.ChunkedRenderer(vol, BIG, block=(10, 7, 6))
    for iso in (90.0, 200.0):
        assert_same(r.render(iso, width=64, height=48), single(vol, iso, None, 64, 48))
    inside = lipvol.Camera.look_at((9.5, 11.0, 13.0), (0.0, 0.0, 0.0), fov=80)
    got = r.render(30.0, camera=inside, width=64, height=48)
    assert_same(got, single(vol, 30.0, inside, 64, 48))


def test_small_cache_evicts_and_still_matches():
    src = Counting(VOL)
    # Room for the frame and a few of the 27 blocks of 10 x 9 x 12 cells.
    probe = lipvol.ChunkedRenderer(src, BIG, block=(10, 9, 12))
    one = max(lipvol._lipvol._block_memory(*_plan(probe, i)) [1] for i in range(probe.blocks))
    frame = lipvol._chunked.FRAME_BYTES_PER_PIXEL * 80 * 64
    limit = frame + 3 * one
    r = lipvol.ChunkedRenderer(src, limit, block=(10, 9, 12))
    cam2 = lipvol.Camera.look_at((-40.0, 70.0, 50.0), (15.0, 12.0, 14.0), fov=35)
    for iso, cam in ((60.0, CAM), (140.0, CAM), (100.0, cam2)):
        got = r.render(iso, camera=cam, width=80, height=64)
        assert_same(got, single(VOL, iso, cam, 80, 64))
        assert got.stats["evictions"] > 0, "the cache should have been too small to hold the frame's blocks"
        assert got.stats["loads"] > 3
    info = r.cache_info()
    assert info["evictions"] > 0 and info["held_blocks"] < r.blocks == 27
    assert info["peak_bytes"] <= limit
    assert info["held_bytes"] + frame <= limit


def test_framing_a_new_iso_reads_no_block_again():
    # The default camera frames the surface from every block's node ranges: the first
    # frame reads every block for that (and the cache, too small, drops them), later
    # thresholds only read the blocks they render.
    vol = blobs((28, 24, 20), seed=9).astype(np.float32)
    src = Counting(vol)
    probe = lipvol.ChunkedRenderer(src, BIG, block=(10, 7, 6))
    one = max(lipvol._lipvol._block_memory(*_plan(probe, i, "float32"))[1] for i in range(probe.blocks))
    limit = lipvol._chunked.FRAME_BYTES_PER_PIXEL * 64 * 48 + 3 * one + probe.cache_info()["ranges_bytes"]
    r = lipvol.ChunkedRenderer(src, limit, block=(10, 7, 6))
    first = r.render(90.0, width=64, height=48)
    assert_same(first, single(vol, 90.0, None, 64, 48))
    assert first.stats["loads"] > first.stats["blocks_rendered"] and first.stats["evictions"] > 0
    for iso in (200.0, 60.0):
        got = r.render(iso, width=64, height=48)
        assert_same(got, single(vol, iso, None, 64, 48))
        assert got.stats["loads"] <= got.stats["blocks_rendered"], "framing read blocks again"
    assert r.cache_info()["peak_bytes"] <= limit


def _plan(r, i, dtype="uint8"):
    s_lo, s_hi, lo, hi = r._boxes[i]
    return tuple(h - l for l, h in zip(s_lo, s_hi)), dtype, lo, hi


def test_cache_that_holds_everything_reads_nothing_again():
    src = Counting(VOL)
    r = lipvol.ChunkedRenderer(src, BIG, block=(11, 10, 12))
    first = r.render(100.0, camera=CAM, width=64, height=64)
    # Blocks left with no pixel to trace (behind nearer hits) are not read at all.
    assert first.stats["blocks_rendered"] + first.stats["blocks_skipped"] == r.blocks == 27
    assert first.stats["loads"] == first.stats["blocks_rendered"] == src.reads > 0
    again = r.render(100.0, camera=CAM, width=64, height=64)
    assert again.stats["loads"] == 0 and src.reads == first.stats["loads"]
    cam2 = lipvol.Camera.look_at((-40.0, 70.0, 50.0), (15.0, 12.0, 14.0), fov=35)
    for iso, cam in ((40.0, CAM), (60.0, cam2), (100.0, cam2), (100.0, None)):
        held = r.cache_info()["held_blocks"]
        got = r.render(iso, camera=cam, width=64, height=64)
        assert_same(got, single(VOL, iso, cam, 64, 64))
        # Only blocks never read before are read (each once); nothing is dropped.
        assert got.stats["evictions"] == 0
        assert r.cache_info()["held_blocks"] == held + got.stats["loads"] == src.reads
        assert got.stats["loads"] <= got.stats["blocks_rendered"]
    assert r.cache_info()["loads"] == src.reads <= 27, "a later frame read a held block again"
    # Every frame again: nothing read.
    before = src.reads
    for iso, cam in ((40.0, CAM), (60.0, cam2), (100.0, cam2), (100.0, None)):
        assert r.render(iso, camera=cam, width=64, height=64).stats["loads"] == 0
    assert src.reads == before
    r.release()
    r.render(100.0, camera=CAM, width=64, height=64)
    assert src.reads == before + first.stats["loads"]


def test_blocks_off_the_image_are_not_read():
    src = Counting(VOL)
    r = lipvol.ChunkedRenderer(src, BIG, block=8)
    # A narrow perspective view along z of the brightest blob.
    z, y, x = (float(c) for c in np.unravel_index(np.argmax(VOL), VOL.shape))
    cam = lipvol.Camera.look_at((x, y, -15.0), (x, y, z), up=(0.0, 1.0, 0.0), fov=12)
    got = r.render(200.0, camera=cam, width=48, height=48)
    assert_same(got, single(VOL, 200.0, cam, 48, 48))
    assert 0 < got.stats["blocks_rendered"] < r.blocks
    assert src.reads == got.stats["loads"] == got.stats["blocks_rendered"]


def test_default_block_is_the_sources_chunks():
    assert lipvol.ChunkedRenderer(Counting(VOL, chunks=(10, 13, 17)), BIG).blocks == 3 * 2 * 2
    assert lipvol.ChunkedRenderer(VOL, BIG).blocks == 1  # no chunks: 128 per block


def test_bool_and_memmap_sources(tmp_path):
    path = tmp_path / "v.npy"
    np.save(path, VOL)
    mm = np.load(path, mmap_mode="r")
    r = lipvol.ChunkedRenderer(mm, BIG, block=12)
    assert_same(r.render(140.0, camera=CAM, width=64, height=48), single(VOL, 140.0, CAM, 64, 48))
    mask = VOL > 120
    r = lipvol.ChunkedRenderer(mask, BIG, block=12)
    assert_same(r.render(0.5, camera=CAM, width=64, height=48), single(mask, 0.5, CAM, 64, 48))


def test_zarr_store_read_block_by_block(tmp_path):
    zarr = pytest.importorskip("zarr")
    path = str(tmp_path / "v.zarr")
    z = zarr.create_array(store=path, shape=VOL.shape, chunks=(8, 13, 9), dtype=VOL.dtype)
    z[...] = VOL
    r = lipvol.ChunkedRenderer(path, BIG)
    assert r.blocks == 4 * 2 * 4
    assert_same(r.render(100.0, camera=CAM, width=64, height=48), single(VOL, 100.0, CAM, 64, 48))
    # Each block's halo reaches into its neighbours' chunks: kept, each chunk is decoded once.
    info = r.cache_info()
    assert info["chunk_reads"] == 32 and info["chunk_hits"] > 32 and info["chunk_evictions"] == 0
    # A cache too small for the volume: blocks and chunks are dropped and read again.
    frame = lipvol._chunked.FRAME_BYTES_PER_PIXEL * 64 * 48
    small = lipvol.ChunkedRenderer(path, frame + 40_000)
    for iso, cam in ((100.0, CAM), (60.0, CAM)):
        assert_same(small.render(iso, camera=cam, width=64, height=48), single(VOL, iso, cam, 64, 48))
    info = small.cache_info()
    assert info["evictions"] > 0 and info["chunk_evictions"] > 0 and info["chunk_reads"] > 32
    assert info["peak_bytes"] <= frame + 40_000
    # An open zarr.Array, with its placement given.
    r = lipvol.ChunkedRenderer(zarr.open_array(path, mode="r"), BIG, block=16, spacing=(1, 2, 1), origin=(5, 0, 0))
    got = r.render(100.0, camera=CAM, width=64, height=48)
    assert_same(got, single(VOL, 100.0, CAM, 64, 48, spacing=(1, 2, 1), origin=(5, 0, 0)))


def test_ome_zarr_uses_the_full_level_and_its_placement(tmp_path):
    zarr = pytest.importorskip("zarr")
    ome_writer = pytest.importorskip("ome_zarr.writer")
    ome_format = pytest.importorskip("ome_zarr.format")
    # A time and a channel axis of length 1 (squeezed), three levels; each Zarr chunk of
    # the full level is one block.
    path = str(tmp_path / "img.ome.zarr")
    g = zarr.open_group(path, mode="w", zarr_format=3)
    ome_writer.write_image(
        VOL[None, None],
        g,
        scale_factors=(2, 4),
        axes="tczyx",
        fmt=ome_format.FormatV05(),
        scale={"t": 1.0, "c": 1.0, "z": 2.0, "y": 1.0, "x": 0.5},
        axes_units={a: "micrometer" for a in "zyx"},
        storage_options={"chunks": (1, 1, 10, 13, 17)},
    )
    r = lipvol.ChunkedRenderer(path, BIG)
    assert r.blocks == 3 * 2 * 2 and r.shape == VOL.shape
    cam = lipvol.Camera.orbit(azimuth=-50, elevation=30, distance=120.0)
    got = r.render(100.0, camera=cam, width=64, height=48)
    assert_same(got, single(VOL, 100.0, cam, 64, 48, spacing=(0.5, 1.0, 2.0)))
    # A coarser level, as asked.
    r = lipvol.ChunkedRenderer(path, BIG, level=1, block=8)
    small = lipvol.open_zarr(path, level=1)
    want = lipvol.Renderer(small).render(100.0, camera=cam, width=64, height=48)
    assert_same(r.render(100.0, camera=cam, width=64, height=48), want)


def test_refusals():
    with pytest.raises(MemoryError, match="one block of .* more than max_memory"):
        lipvol.ChunkedRenderer(VOL, "16K", block=34)
    r = lipvol.ChunkedRenderer(VOL, "2M", block=8)
    with pytest.raises(MemoryError, match="frame's buffers"):
        r.render(100.0, camera=CAM, width=512, height=512)
    with pytest.raises(TypeError, match="surfaces"):
        r.render(100.0, camera=CAM, surfaces=[100.0])
    with pytest.raises(TypeError, match="iso must be a number"):
        r.render("auto")
    with pytest.raises(ValueError, match="width must be 1 to"):
        r.render(100.0, width=0)
    with pytest.raises(TypeError, match="height must be an integer"):
        r.render(100.0, height=2.5)
    with pytest.raises(ValueError, match="not an exact method"):
        r.render(100.0, method="sampled")
    with pytest.raises(TypeError, match="max_memory is required"):
        lipvol.ChunkedRenderer(VOL, None)
    with pytest.raises(ValueError, match="3-D"):
        lipvol.ChunkedRenderer(VOL[0], BIG)
    with pytest.raises(TypeError, match="unsupported dtype"):
        lipvol.ChunkedRenderer(VOL.astype(np.complex64), BIG)
    with pytest.raises(ValueError, match="block must be"):
        lipvol.ChunkedRenderer(VOL, BIG, block=1)
    with pytest.raises(TypeError, match="has no shape"):
        lipvol.ChunkedRenderer([[[1, 2]]], BIG)
    with pytest.raises(TypeError, match="level and component"):
        lipvol.ChunkedRenderer(VOL, BIG, level=1)
    bad = VOL.astype(np.float32)
    bad[20, 3, 30] = np.nan
    r = lipvol.ChunkedRenderer(bad, BIG, block=8)
    with pytest.raises(ValueError, match=r"block of samples from \(x, y, z\) = .*source\[\d+:, \d+:, \d+:\].*NaN or infinite"):
        r.render(100.0, camera=CAM, width=32, height=32)


def test_readme_chunked_example_runs(tmp_path):
    # The README's Zarr lines and the ChunkedRenderer lines after them, as written, in a
    # fresh interpreter in a scratch directory; then what their comments say.
    import pathlib
    import subprocess
    import sys
    import textwrap

    pytest.importorskip("zarr")
    pytest.importorskip("ome_zarr")
    readme = (pathlib.Path(__file__).resolve().parents[2] / "README.md").read_text()
    start = readme.index("# Zarr v2/v3 and OME-Zarr")
    mine = readme.index("# Bigger than memory, in one process")
    example = readme[start : readme.index("\n\n", mine)]
    code = textwrap.dedent(
        """
        import numpy as np, lipvol, lipvol.dask
        z, y, x = np.mgrid[-1:1:96j, -1:1:96j, -1:1:96j]
        blob = (np.sin(4 * x) + np.sin(5 * y) + np.sin(6 * z) + 3 * (x*x + y*y + z*z)).astype(np.float32)
        """
    ) + example + textwrap.dedent(
        """
        want = lipvol.Renderer(lipvol.Volume.from_numpy(blob)).render(2.0, width=256, height=256)
        assert np.array_equal(res.depth.view(np.uint32), want.depth.view(np.uint32))
        assert np.array_equal(res.image, want.image)
        assert np.isfinite(want.depth).mean() > 0.2
        info = cr.cache_info()
        assert cr.blocks == 8 and info["loads"] > 8 and info["evictions"] > 0, info
        assert info["peak_bytes"] <= 10 * 2**20
        print("ok", info["loads"], info["evictions"])
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert out.returncode == 0 and out.stdout.startswith("ok"), out.stderr


def test_dask_array_source_uses_its_chunks():
    da = pytest.importorskip("dask.array")
    arr = da.from_array(VOL, chunks=((1, 14, 15), (25, 1), (8, 2, 24)))
    r = lipvol.ChunkedRenderer(arr, BIG)
    # A one-sample last chunk owns no cell (y: one block), a one-sample first one owns one
    # layer of cells (z: three blocks): as lipvol.dask cuts them.
    assert r.blocks == 3 * 1 * 3
    for iso in (60.0, 140.0):
        assert_same(r.render(iso, camera=CAM, width=80, height=64), single(VOL, iso, CAM, 80, 64))


@pytest.mark.parametrize("seed", range(6))
def test_random_volumes_blocks_cameras_and_caches(seed):
    # Random shapes, sample types, block sizes (down to 2), cameras (perspective and
    # orthographic, some eyes inside) and caches from "a few blocks" to "everything".
    rng = np.random.default_rng(100 + seed)
    shape = tuple(int(n) for n in rng.integers(9, 30, 3))
    dtype = [np.uint8, np.int16, np.float32, np.float64][seed % 4]
    vol = blobs(shape, seed=seed).astype(dtype)
    if dtype == np.int16:
        vol = (vol.astype(np.int16) - 100).astype(np.int16)
    block = tuple(int(b) for b in rng.integers(2, 14, 3))
    probe = lipvol.ChunkedRenderer(vol, BIG, block=block)
    name = np.dtype(dtype).name
    one = max(lipvol._lipvol._block_memory(*_plan(probe, i, name))[1] for i in range(probe.blocks))
    w, h = 48, 40
    frame = lipvol._chunked.FRAME_BYTES_PER_PIXEL * w * h
    limit = frame + probe.cache_info()["ranges_bytes"] + int(rng.integers(1, 6)) * one
    r = lipvol.ChunkedRenderer(vol, limit if seed % 3 else BIG, block=block)
    c = np.array(shape[::-1], float) / 2
    lo, hi = float(vol.min()), float(vol.max())
    hits = 0
    for k in range(3):
        iso = float(lo + (hi - lo) * rng.uniform(0.25, 0.75))
        if k == 0:
            cam = None
        elif k == 1:
            cam = lipvol.Camera.orbit(azimuth=float(rng.uniform(-180, 180)), elevation=float(rng.uniform(-80, 80)))
        else:
            eye = tuple(c + rng.uniform(-0.4, 0.4, 3) * np.array(shape[::-1]))
            cam = lipvol.Camera.look_at(eye, tuple(c + rng.uniform(-3, 3, 3) + 7), fov=70)
        got = r.render(iso, camera=cam, width=w, height=h)
        want = single(vol, iso, cam, w, h)
        assert np.array_equal(got.depth.view(np.uint32), want.depth.view(np.uint32)), (seed, k)
        assert np.array_equal(got.image, want.image), (seed, k)
        hits += int(np.isfinite(want.depth).sum())
    assert hits > w * h // 10, "too few hits: the test would test little"
    assert r.cache_info()["peak_bytes"] <= r.cache_info()["max_memory"]


def _both(vol, block, iso, cam, w, h, **kw):
    """The frame with the skip of pixels a nearer block already hit, and without it."""
    on = lipvol.ChunkedRenderer(vol, BIG, block=block, **kw)
    off = lipvol.ChunkedRenderer(vol, BIG, block=block, **kw)
    off._skip_hit_pixels = False
    return on.render(iso, camera=cam, width=w, height=h), off.render(iso, camera=cam, width=w, height=h)


def assert_bits(got, want, what):
    assert np.array_equal(got.depth.view(np.uint32), want.depth.view(np.uint32)), f"{what}: depths differ"
    assert np.array_equal(got.image, want.image), f"{what}: colours differ"


def test_pixels_hit_by_nearer_blocks_are_skipped():
    # A solid ball filling most of the volume, seen from outside: the near blocks hit
    # the surface, so the blocks behind it trace (almost) nothing, and the ones wholly
    # behind are not read at all.
    n = 40
    z, y, x = np.meshgrid(*[np.arange(n, dtype=np.float64)] * 3, indexing="ij")
    ball = (255 * np.clip(1.2 - np.sqrt((x - 19.5) ** 2 + (y - 20) ** 2 + (z - 19) ** 2) / 18, 0, 1)).astype(np.uint8)
    cam = lipvol.Camera.orbit(azimuth=-50, elevation=30, distance=120.0)
    src = Counting(ball)
    on = lipvol.ChunkedRenderer(src, BIG, block=8)
    got = on.render(80.0, camera=cam, width=96, height=80)
    off = lipvol.ChunkedRenderer(ball, BIG, block=8)
    off._skip_hit_pixels = False
    ref = off.render(80.0, camera=cam, width=96, height=80)
    assert_same(got, single(ball, 80.0, cam, 96, 80))
    assert_bits(got, ref, "skip vs no skip")
    s = got.stats
    assert s["pixels_skipped"] > s["pixels_traced"] // 4, s["pixels_skipped"]
    assert sum(1 for k in s["block_pixels_skipped"] if k > 0) > on.blocks // 4
    assert s["pixels_traced"] + s["pixels_skipped"] == ref.stats["pixels_traced"]
    assert ref.stats["pixels_skipped"] == 0 and ref.stats["blocks_skipped"] == 0
    assert s["blocks_skipped"] > 0 and s["blocks_rendered"] + s["blocks_skipped"] == ref.stats["blocks_rendered"]
    assert src.reads == s["loads"] == s["blocks_rendered"], "a block with nothing to trace was read"
    # Fewer cells sampled, the same image.
    assert s["samples"] < ref.stats["samples"]


@pytest.mark.parametrize("seed", range(8))
def test_skipping_equals_no_skip_on_random_scenes(seed):
    # Random volumes, blocks (down to 2), perspective views from outside and with the eye
    # inside, orthographic views (some along an axis through sample planes, where rays
    # lie in shared block faces): skipping changes no depth bit and no colour.
    rng = np.random.default_rng(700 + seed)
    shape = tuple(int(v) for v in rng.integers(10, 26, 3))
    vol = blobs(shape, seed=seed + 40).astype([np.uint8, np.float32][seed % 2])
    block = tuple(int(b) for b in rng.integers(2, 10, 3)) if seed % 3 else 4
    c = np.array(shape[::-1], float) / 2
    lo, hi = float(vol.min()), float(vol.max())
    w, h = 40, 36
    cams = [
        lipvol.Camera.orbit(azimuth=float(rng.uniform(-180, 180)), elevation=float(rng.uniform(-80, 80))),
        lipvol.Camera.look_at(tuple(c + rng.uniform(-0.3, 0.3, 3) * np.array(shape[::-1])), tuple(c + 5.0), fov=75),
        lipvol.Camera.look_at_ortho(
            tuple(c + np.array([0.25, 0.25, -40.0])), tuple(c + np.array([0.25, 0.25, 0.0])),
            up=(0.0, 1.0, 0.0), height=float(max(shape)),
        ),
        lipvol.Camera.look_at_ortho(
            tuple(c + rng.uniform(-30, 30, 3)), tuple(c), up=(0.0, 0.0, 1.0), height=float(max(shape)) * 1.3,
        ),
    ]
    skipped = 0
    for k, cam in enumerate(cams):
        iso = float(lo + (hi - lo) * rng.uniform(0.2, 0.7))
        got, ref = _both(vol, block, iso, cam, w, h)
        assert_bits(got, ref, f"seed {seed} camera {k}")
        assert_bits(got, single(vol, iso, cam, w, h), f"seed {seed} camera {k} vs in memory")
        skipped += got.stats["pixels_skipped"]
    assert skipped > 0, "no pixel was skipped: the test would not test the skip"


@pytest.mark.parametrize("seed", range(4))
def test_skipping_is_exact_in_any_block_order_on_noise(seed):
    # Random noise: surfaces in nearly every cell, so most blocks hit close to where a ray
    # enters them; with blocks 2-3 cells wide and the blocks shuffled, blocks visited later
    # keep beating what is merged, just past their entry: a skip test that is off by a
    # little would drop those hits and change depths.
    rng = np.random.default_rng(900 + seed)
    shape = tuple(int(v) for v in rng.integers(8, 14, 3))
    vol = rng.integers(0, 256, shape).astype(np.uint8)
    block = tuple(int(b) for b in rng.integers(2, 4, 3))
    c = np.array(shape[::-1], float) / 2
    w, h = 40, 36
    cams = [
        lipvol.Camera.orbit(azimuth=float(rng.uniform(-180, 180)), elevation=float(rng.uniform(-70, 70))),
        lipvol.Camera.look_at(tuple(c + 0.3), tuple(c + rng.uniform(-5, 5, 3)), fov=80),
        lipvol.Camera.look_at_ortho(
            tuple(c + rng.uniform(-30, 30, 3)), tuple(c), up=(0.0, 0.0, 1.0), height=float(max(shape)) * 1.2,
        ),
    ]
    skipped = 0
    for k, cam in enumerate(cams):
        want = single(vol, 128.0, cam, w, h)
        for order in (None, 1, 2, 3):
            r = lipvol.ChunkedRenderer(vol, BIG, block=block)
            r._order = order
            got = r.render(128.0, camera=cam, width=w, height=h)
            assert_bits(got, want, f"seed {seed} camera {k} order {order}")
            skipped += got.stats["pixels_skipped"]
    assert skipped > 0
