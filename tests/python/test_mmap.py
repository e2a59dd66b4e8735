"""lipvol.open(path, mmap=True): the same samples and the same render as a read, without
reading the file; truncated files refused at open; maps declined (and said so) where the
bytes are not native samples."""

import numpy as np
import pytest

import lipvol


def ball(dtype, shape=(19, 17, 23)):
    z, y, x = np.mgrid[0 : shape[0], 0 : shape[1], 0 : shape[2]].astype(np.float64)
    r = np.sqrt((x - 10.3) ** 2 + (y - 8.1) ** 2 + (z - 9.7) ** 2)
    return (r if np.dtype(dtype).kind == "f" else r * 7).astype(dtype)


def mapped(v):
    return any(n.startswith("samples memory-mapped") for n in v.info["notes"])


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32, np.float64])
def test_mapped_npy_renders_like_a_read(tmp_path, dtype):
    a = ball(dtype)
    p = tmp_path / "a.npy"
    np.save(p, a)
    read = lipvol.open(p)
    mm = lipvol.open(p, mmap=True)
    assert not mapped(read) and mapped(mm), mm.info["notes"]
    # The samples are the file's, viewed in place (read-only), equal to NumPy's reading.
    view = mm.to_numpy()
    assert not view.flags.writeable
    np.testing.assert_array_equal(view, np.load(p))
    iso = 6.0 if np.dtype(dtype).kind == "f" else 42.0
    cam = lipvol.Camera.orbit(30, 20)
    r1 = lipvol.Renderer(read).render(iso, cam, 48, 40)
    r2 = lipvol.Renderer(mm).render(iso, cam, 48, 40)
    assert np.isfinite(r1.depth).any()
    np.testing.assert_array_equal(r1.depth, r2.depth)
    np.testing.assert_array_equal(r1.image, r2.image)


def test_mapped_raw_is_not_held_to_max_bytes(tmp_path):
    a = ball(np.uint16)
    p = tmp_path / "a.raw"
    a.tofile(p)
    kw = dict(dims=(23, 17, 19), dtype="uint16", max_bytes=1000)
    with pytest.raises(MemoryError):
        lipvol.open(p, **kw)
    v = lipvol.open(p, mmap=True, **kw)
    assert mapped(v)
    np.testing.assert_array_equal(v.to_numpy(), a)


def test_truncated_file_refused_at_open(tmp_path):
    p = tmp_path / "cut.npy"
    np.save(p, ball(np.uint16))
    data = p.read_bytes()
    p.write_bytes(data[:-5])
    with pytest.raises(lipvol.FileFormatError, match="cut.npy: .*bytes"):
        lipvol.open(p, mmap=True)


def test_big_endian_is_read_not_mapped(tmp_path):
    a = ball(np.dtype(">u2"))
    p = tmp_path / "big.npy"
    np.save(p, a)
    v = lipvol.open(p, mmap=True)
    assert not mapped(v)
    assert any("big-endian" in n for n in v.info["notes"]), v.info["notes"]
    np.testing.assert_array_equal(v.to_numpy(), a.astype(np.uint16))


def test_saved_index_renders_the_same_and_bad_ones_are_refused(tmp_path):
    a = ball(np.uint16)
    p = tmp_path / "a.npy"
    np.save(p, a)
    v = lipvol.open(p)
    built = lipvol.Renderer(v)
    idx = tmp_path / "a.lvh"
    built.save_index(idx)
    loaded = lipvol.Renderer(lipvol.open(p, mmap=True), index=idx)
    cam = lipvol.Camera.orbit(30, 20)
    for iso in (42.0, 60.0):
        r1 = built.render(iso, cam, 48, 40)
        r2 = loaded.render(iso, cam, 48, 40)
        np.testing.assert_array_equal(r1.depth, r2.depth)
        np.testing.assert_array_equal(r1.image, r2.image)
    # Other samples of the same shape: refused, naming the index.
    b = a.copy()
    b[3, 4, 5] += 1
    with pytest.raises(lipvol.FileFormatError, match="a.lvh: .*samples changed"):
        lipvol.Renderer(lipvol.Volume.from_numpy(b), index=idx)
    cut = tmp_path / "cut.lvh"
    cut.write_bytes(idx.read_bytes()[:-9])
    with pytest.raises(lipvol.FileFormatError, match="cut.lvh: .*cut short or damaged"):
        lipvol.Renderer(v, index=cut)
    with pytest.raises(FileNotFoundError):
        lipvol.Renderer(v, index=tmp_path / "missing.lvh")


def test_max_memory_refuses_what_does_not_fit_and_changes_nothing_else(tmp_path):
    a = ball(np.uint16)  # 14858 bytes of samples
    p = tmp_path / "a.npy"
    np.save(p, a)
    cam = lipvol.Camera.orbit(30, 20)
    free = lipvol.Renderer(lipvol.open(p)).render(42.0, cam, 64, 48)
    # The samples read into memory count; 10 KiB cannot hold them.
    with pytest.raises(MemoryError, match=r"samples .*more than max_memory 0\.0 MiB"):
        lipvol.Renderer(lipvol.open(p), max_memory=10 << 10)
    # Mapped, they do not; a 512 x 512 image's buffers (6 MiB) are still checked...
    mm = lipvol.open(p, mmap=True)
    assert mapped(mm)
    with pytest.raises(MemoryError, match="image buffers"):
        lipvol.Renderer(mm, max_memory="1M")
    # ...and each render's own size.
    r = lipvol.Renderer(mm, max_memory="7M")
    with pytest.raises(MemoryError, match="image buffers"):
        r.render(42.0, cam, 1024, 1024)
    # What fits renders what an unbudgeted renderer does, built or loaded from an index.
    np.testing.assert_array_equal(r.render(42.0, cam, 64, 48).image, free.image)
    index = tmp_path / "a.lvh"
    r.save_index(index)
    loaded = lipvol.Renderer(lipvol.open(p), index=index, max_memory="7M")
    got = loaded.render(42.0, cam, 64, 48)
    np.testing.assert_array_equal(got.depth, free.depth)
    np.testing.assert_array_equal(got.image, free.image)
    for bad, err in [(0, ValueError), ("12Q", ValueError), (True, TypeError), (1.5, TypeError)]:
        with pytest.raises(err, match="max_memory"):
            lipvol.Renderer(mm, max_memory=bad)


def test_max_memory_counts_a_traces_distances_and_ray_copies(tmp_path):
    p = tmp_path / "a.npy"
    np.save(p, ball(np.uint16))
    mm = lipvol.open(p, mmap=True)
    r = lipvol.Renderer(mm, max_memory="7M")  # a 512 x 512 render's 6 MiB fit
    free = lipvol.Renderer(mm)
    origin = np.array([-40.0, 8.0, 9.0])
    # 1M float64 directions are read in place; their 8 MB of distances do not fit.
    rng = np.random.default_rng(5)
    many = rng.normal(size=(1_000_000, 3)) * [0.1, 0.1, 0.1] + [1.0, 0.0, 0.0]
    with pytest.raises(MemoryError, match=r"distances 7\.6 MiB.*more than max_memory 7\.0 MiB"):
        r.trace(origin, many, 42.0)
    # 300k float32 rows are copied to float64 (6.9 MB) before tracing: that copy counts...
    some = many[:300_000]
    with pytest.raises(MemoryError, match=r"ray copies 6\.9 MiB"):
        r.trace(origin, some.astype(np.float32), 42.0)
    # ...the same rows as float64 are read in place and fit, with the unbudgeted answer.
    got = r.trace(origin, some, 42.0)
    assert np.isfinite(got).any()
    np.testing.assert_array_equal(got, free.trace(origin, some, 42.0))


def test_max_memory_counts_a_thresholds_own_structures(tmp_path):
    # A 192^3 u8 ball, mapped (its 7 MB of samples do not count): the default method's
    # leap maps are small, `distance`'s byte per cell (6.6 MiB) and `levoy`'s bits are not.
    n = 192
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32)
    a = np.minimum(np.sqrt((x - 95.3) ** 2 + (y - 96.1) ** 2 + (z - 94.7) ** 2), 255).astype(np.uint8)
    p = tmp_path / "big.npy"
    np.save(p, a)
    mm = lipvol.open(p, mmap=True)
    r = lipvol.Renderer(mm, max_memory="7.6M")
    cam = lipvol.Camera.orbit(30, 20)
    free_tracer = lipvol.Renderer(mm)
    free = free_tracer.render(60.0, cam, 512, 512)
    np.testing.assert_array_equal(r.render(60.0, cam, 512, 512).depth, free.depth)
    with pytest.raises(MemoryError, match=r"distance map 6\.6 MiB"):
        r.render(60.0, cam, 512, 512, method="distance")
    with pytest.raises(MemoryError, match=r"occupancy bits"):
        r.render(60.0, cam, 512, 512, method="levoy")
    # A trace counts them too (it holds no image: the hierarchy and the map, 7.4 MiB).
    tracer = lipvol.Renderer(mm, max_memory="7.1M")
    rays = ([-40.0, 96.0, 96.0], [[1.0, 0.0, 0.0]] * 1000)
    with pytest.raises(MemoryError, match=r"hierarchy 0\.8 MiB.*distance map 6\.6 MiB"):
        tracer.trace(*rays, 60.0, method="distance")
    np.testing.assert_array_equal(tracer.trace(*rays, 60.0), free_tracer.trace(*rays, 60.0))
