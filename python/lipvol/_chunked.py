"""``lipvol.ChunkedRenderer``: a volume larger than memory, rendered in this process from
its blocks, read on demand into a cache bounded in bytes.

The blocks are ``lipvol.dask``'s (``lipvol::window::Block``: the cells between one chunk's
first sample and the next one's, stored with the one-sample overlap and a two-sample halo,
with a hierarchy of their own), and a frame merges them exactly as ``lipvol.dask.render``
does, through the same functions (``dask._render_part``, ``dask._fold``,
``dask._kept_hits``): per pixel the entry side comes from the block holding the ray's
entry and the hit is the least over the blocks for that side, which is the whole volume's
first hit (``lipvol::window`` proves it). The merge is order-independent; the blocks are
taken nearest the camera first, and each traces only the pixels whose merged hit on the
known entry side is still beyond its box's entry (``lipvol::window::entry_bounds`` proves
that skipping the others changes no depth, owner or colour); a block left with no pixel
to trace is not read at all.

**Colour without a second pass.** ``lipvol.dask`` colours each kept hit after the merge,
by the block that found it (``owner``); here that block may have been evicted by then.
So each block colours, right after its fold, the pixels it now owns (where it became the
nearest hit; on the side the entry block reported, or both sides while no block has):
``_fold`` takes a new owner only for a strictly nearer hit, so the colour last written for
a pixel is the final owner's at the final hit, which is what ``lipvol.dask`` (and so the
whole-volume render) gives.

**Memory.** ``max_memory`` bounds the blocks held (samples, hierarchy, node ranges:
``_Block.memory_bytes``), the decoded source chunks held (a block's halo reaches into its
neighbours' chunks), the block being built (its peak, planned before it is read:
``lipvol::window::block_memory_bytes``), the frame's buffers (``FRAME_BYTES_PER_PIXEL``
per pixel), and every block's node ranges, kept once it is read so that the default
camera frames the surface at a new iso without reading blocks again (an eighth of a byte
per cell, set aside from the start). Before a block or chunk is read, the least recently
used blocks and chunks are dropped until all of that fits. Not counted: the process
itself (Python, NumPy, zarr: ~50 MiB of RSS), the source's own decode buffers, and what
the allocator keeps of freed buffers (docs/PERFORMANCE.md measures both).
"""

from __future__ import annotations

import collections
import threading
import time
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import _lipvol
from . import dask as _dask
from ._lipvol import DTYPES, MAX_IMAGE_SIDE

__all__ = ["ChunkedRenderer"]

#: Bytes per pixel a frame holds besides the blocks: the merged partial image (entry 1,
#: hits 16, owners 8, work 4), the colours of both sides (8), one block's partial image
#: in Python and in Rust while it is made (2 x 29), the kept hits (21) and the result
#: (image 4, depth 4, work 4): 127, rounded up.
FRAME_BYTES_PER_PIXEL = 128

#: Block side (cells) when the source has no chunks of its own.
DEFAULT_BLOCK = 128

_SUPPORTED = {"method", "background", "shading", "color"}


def _mib(n):
    return f"{n / 2**20:.1f} MiB"


class _LevelSource:
    """A level of a Zarr store (``lipvol._zarr._Level``) as an array ``[z, y, x]``: its
    squeezed axes dropped and its axes put in z, y, x order, read a region at a time."""

    def __init__(self, level):
        self.level = level
        self.shape = level.shape
        self.dtype = np.dtype(level.array.dtype)
        stored = list(level.array.chunks)
        kept = [c for c, t in zip(stored, level.take) if isinstance(t, slice)]
        self.chunks = tuple(int(kept[a]) for a in level.order)

    def __getitem__(self, zyx):
        # Spatial axis a of (z, y, x) is kept axis order[a]; squeezed axes take index 0.
        kept = [None, None, None]
        for a, sl in enumerate(zyx):
            kept[self.level.order[a]] = sl
        it = iter(kept)
        index = tuple(next(it) if isinstance(t, slice) else t for t in self.level.take)
        a = np.asarray(self.level.array[index])
        return a if self.level.order == (0, 1, 2) else a.transpose(self.level.order)


def _split(n, b):
    """Chunk sizes (in samples) of ``n`` samples cut every ``b``."""
    sizes = (b,) * (n // b)
    return sizes + ((n % b,) if n % b else ())


def _chunks_of(source, shape, block):
    """Per axis (z, y, x), the chunk sizes whose starts cut the blocks."""
    if block is None:
        chunks = getattr(source, "chunks", None)
        if (
            isinstance(chunks, tuple)
            and len(chunks) == 3
            and all(isinstance(c, tuple) for c in chunks)
            and all(sum(c) == n for c, n in zip(chunks, shape))
        ):
            return chunks  # a dask array's chunks, as they are
        if (
            isinstance(chunks, tuple)
            and len(chunks) == 3
            and all(isinstance(c, (int, np.integer)) and c >= 1 for c in chunks)
        ):
            block = tuple(int(c) for c in chunks)  # a zarr / h5py chunk shape
        else:
            block = DEFAULT_BLOCK
    if isinstance(block, (int, np.integer)) and not isinstance(block, bool):
        block = (int(block),) * 3
    try:
        block = tuple(block)
    except TypeError:
        raise TypeError(
            f"lipvol.ChunkedRenderer: block must be a number of samples or (z, y, x), got {block!r}"
        ) from None
    if len(block) != 3 or any(
        isinstance(b, bool) or not isinstance(b, (int, np.integer)) or b < 2 for b in block
    ):
        raise ValueError(
            f"lipvol.ChunkedRenderer: block must be a whole number of samples >= 2 or three of "
            f"them (z, y, x), got {block!r}"
        )
    return tuple(_split(n, int(b)) for n, b in zip(shape, block))


def _regular_chunks(source):
    """The source's chunk shape ``(z, y, x)`` when it has one (zarr, h5py, a Zarr level),
    else None (NumPy, a memory map, a dask array: read a region directly)."""
    chunks = getattr(source, "chunks", None)
    if (
        isinstance(chunks, tuple)
        and len(chunks) == 3
        and all(isinstance(c, (int, np.integer)) and not isinstance(c, bool) and c >= 1 for c in chunks)
    ):
        return tuple(int(c) for c in chunks)
    return None


class ChunkedRenderer:
    """Renders an array ``[z, y, x]`` too large for memory, in this process, block by block
    through a cache of at most ``max_memory`` bytes (``"512M"``, ``"4G"`` or a number).

    ``source``: any array-like ``[z, y, x]`` with ``shape``, ``dtype`` and slicing — a
    ``zarr.Array``, an ``h5py.Dataset``, a ``numpy.memmap``, a ``dask.array`` — or a Zarr /
    OME-Zarr path (or zarr group or store), opened as ``lipvol.open_zarr`` opens it but
    read a block at a time: its full-resolution level unless ``level=``, ``component=``
    an image inside the store, spacing and origin from its metadata unless given.

    ``block``: cells per block along each axis (a number or ``(z, y, x)``); by default the
    source's chunks (a Zarr or HDF5 chunk shape, a dask array's chunks), else 128. Each
    block reads its cells' samples, the next block's first sample (the shared face) and
    a halo of two more on every side (for the shading gradient): blocks several times
    a Zarr chunk's side decode fewer neighbouring chunks per block.

    ``render`` returns the ``RenderResult`` of ``Renderer(Volume.from_numpy(source[...],
    spacing, origin)).render(iso, camera, width, height, **options)`` bit for bit (depth
    and colour). One opaque surface with the headlight shading: ``options`` are
    ``method`` (an exact method), ``shading``, ``color`` and ``background``; composites
    (``surfaces=``), lights, shadows, AO, clipping and colour-by are refused. Blocks off
    the image are not read. A later frame, camera or threshold reuses the blocks held;
    nothing is read again while they all fit. The default camera frames the surface,
    which needs every block's node ranges: the first such frame reads every block once
    (the ranges are kept, so later thresholds read none for it). ``cache_info()`` counts
    loads and evictions.
    """

    def __init__(
        self,
        source: Any,
        max_memory: Union[int, str],
        *,
        block: Union[int, Sequence[int], None] = None,
        spacing: Optional[Sequence[float]] = None,
        origin: Optional[Sequence[float]] = None,
        level: Optional[int] = None,
        component: Optional[str] = None,
    ) -> None:
        where = "lipvol.ChunkedRenderer"
        if max_memory is None:
            raise TypeError(f"{where}: max_memory is required (bytes, or a size such as '512M')")
        limit = int(_lipvol._memory_size(max_memory, f"{where}: max_memory"))
        self._max_memory = limit
        if _dask._is_zarr_source(source):
            from ._zarr import _resolve

            lv, _, _ = _resolve(
                source,
                level=level,
                component=component,
                placed=spacing is not None and origin is not None,
            )
            meta_spacing, meta_origin = lv.spacing_origin()
            spacing = meta_spacing if spacing is None else spacing
            origin = meta_origin if origin is None else origin
            source = _LevelSource(lv)
        elif level is not None or component is not None:
            raise TypeError(
                f"{where}: level and component pick a level or image of a Zarr store (a path or "
                f"zarr object), not of a {type(source).__name__}"
            )
        if isinstance(source, bytes):
            raise TypeError(f"{where}: give a path as str or pathlib.Path, not bytes")
        for attr in ("shape", "dtype", "__getitem__"):
            if not hasattr(source, attr):
                raise TypeError(
                    f"{where} needs an array-like [z, y, x] with shape, dtype and slicing (zarr, "
                    f"h5py, numpy.memmap, dask) or a Zarr path; {type(source).__name__} has no {attr}"
                )
        shape = tuple(int(n) for n in source.shape)
        if len(shape) != 3:
            raise ValueError(f"{where} needs a 3-D array indexed [z, y, x], got shape {shape}")
        if min(shape) < 2:
            raise ValueError(f"{where}: the array of shape {shape} [z, y, x] needs at least 2 samples along each axis")
        dt = np.dtype(source.dtype)
        name = "uint8" if dt.kind == "b" else dt.newbyteorder("=").name
        if dt.fields is not None or dt.subdtype is not None or name not in DTYPES:
            raise TypeError(
                f"{where}: unsupported dtype {dt}; lipvol reads {', '.join(DTYPES)} (and bool) and "
                "never converts silently"
            )
        self._source = source
        self._shape = shape
        self._dims = (shape[2], shape[1], shape[0])
        self._spacing = _dask._triple(spacing, "spacing", (1.0, 1.0, 1.0))
        self._origin = _dask._triple(origin, "origin", (0.0, 0.0, 0.0))
        self._chunks = _chunks_of(source, shape, block)
        self._boxes = _dask._blocks_of(shape, self._chunks)
        self._plans = [
            _lipvol._block_memory(tuple(h - l for l, h in zip(s_lo, s_hi)), name, lo, hi)
            for s_lo, s_hi, lo, hi in self._boxes
        ]
        # Source chunks (a Zarr or HDF5 chunk shape): a block's stored samples overlap its
        # neighbours' chunks (the halo, the shared face), so each block would decode up to
        # 27 chunks for one chunk's worth; decoded chunks are kept in the same cache.
        self._chunk = _regular_chunks(source)
        self._itemsize = dt.itemsize
        chunk_bytes = 0 if self._chunk is None else int(np.prod(self._chunk)) * dt.itemsize
        self._chunk_bytes = chunk_bytes
        # The blocks' node ranges, kept once read (an eighth of a byte per cell), are set
        # aside from the start; the cache gets the rest.
        self._summary_bytes = sum(p[2] for p in self._plans)
        self._limit = limit - self._summary_bytes
        i = max(range(len(self._plans)), key=lambda i: self._plans[i][1])
        if self._plans[i][1] + chunk_bytes > self._limit:
            s_lo, s_hi = self._boxes[i][:2]
            raise MemoryError(
                f"{where}: one block of {tuple(h - l for l, h in zip(s_lo, s_hi))[::-1]} samples "
                f"[z, y, x] needs about {_mib(self._plans[i][1])} while it is built (samples, "
                f"hierarchy build, node ranges)"
                + (f" and one source chunk {_mib(chunk_bytes)} while it is read" if chunk_bytes else "")
                + f", more than max_memory {_mib(limit)} less the blocks' node ranges kept for "
                f"framing ({_mib(self._summary_bytes)}): give a smaller block= or a larger max_memory"
            )
        # ("block", i) -> _Block and ("chunk", (kz, ky, kx)) -> ndarray, with their bytes,
        # least recently used first.
        self._lru = collections.OrderedDict()
        self._lru_bytes = 0
        # Block number -> its partial node ranges (`_SurfaceRanges`), kept once read: they
        # frame the surface at any iso without the block. Their bytes are set aside.
        self._summaries = {}
        self._surface = collections.OrderedDict()  # iso -> framed cell box (or None)
        self._counts = {
            "loads": 0,
            "evictions": 0,
            "hits": 0,
            "load_seconds": 0.0,
            "chunk_reads": 0,
            "chunk_hits": 0,
            "chunk_evictions": 0,
        }
        self._peak = 0
        self._lock = threading.RLock()
        # Trace only the pixels a nearer block has not already hit in front of this one
        # (`_render`); False: every block traces its whole footprint (the tests compare).
        self._skip_hit_pixels = True
        self._order = None

    # -- the cache ------------------------------------------------------------------------

    def _held_blocks(self):
        """Block numbers held, least recently used first."""
        return [k[1] for k in self._lru if k[0] == "block"]

    def _make_room(self, need):
        """Drops the least recently used entries until ``need`` more bytes fit."""
        while self._lru and self._lru_bytes + need > self._limit:
            (kind, _), (_, nbytes) = self._lru.popitem(last=False)
            self._lru_bytes -= nbytes
            self._counts["evictions" if kind == "block" else "chunk_evictions"] += 1
        self._peak = max(self._peak, self._lru_bytes + need + self._summary_bytes)

    def _keep(self, key, obj, nbytes):
        self._lru[key] = (obj, nbytes)
        self._lru_bytes += nbytes

    def _read(self, s_lo, s_hi, reserve):
        """The source's samples ``s_lo..s_hi`` (x, y, z, half-open) as a C-ordered array
        [z, y, x]; through the chunk cache when the source has regular chunks. ``reserve``:
        bytes held beside the cache meanwhile (the frame, the block being made)."""
        zyx = [(s_lo[2], s_hi[2]), (s_lo[1], s_hi[1]), (s_lo[0], s_hi[0])]
        if self._chunk is None:
            samples = self._source[tuple(slice(a, b) for a, b in zyx)]
            return np.ascontiguousarray(np.asarray(samples))
        c = self._chunk
        out = np.empty(tuple(b - a for a, b in zyx), self._source.dtype)
        ranges = [range(a // n, (b - 1) // n + 1) for (a, b), n in zip(zyx, c)]
        for k in ((kz, ky, kx) for kz in ranges[0] for ky in ranges[1] for kx in ranges[2]):
            box = [(k[a] * c[a], min((k[a] + 1) * c[a], self._shape[a])) for a in range(3)]
            entry = self._lru.get(("chunk", k))
            if entry is not None:
                self._lru.move_to_end(("chunk", k))
                self._counts["chunk_hits"] += 1
                chunk = entry[0]
            else:
                nbytes = int(np.prod([b - a for a, b in box])) * self._itemsize
                self._make_room(nbytes + reserve)
                chunk = np.asarray(self._source[tuple(slice(a, b) for a, b in box)])
                self._keep(("chunk", k), chunk, nbytes)
                self._counts["chunk_reads"] += 1
            # The part of the chunk inside the region, and where it goes.
            src = tuple(slice(max(a, ca) - ca, min(b, cb) - ca) for (a, b), (ca, cb) in zip(zyx, box))
            dst = tuple(slice(max(a, ca) - a, min(b, cb) - a) for (a, b), (ca, cb) in zip(zyx, box))
            out[dst] = chunk[src]
        return out

    def _load(self, i, reserve):
        """Block ``i``, from the cache or read now; ``reserve``: bytes the frame holds."""
        entry = self._lru.get(("block", i))
        if entry is not None:
            self._lru.move_to_end(("block", i))
            self._counts["hits"] += 1
            return entry[0]
        peak = self._plans[i][1]
        self._make_room(peak + reserve)
        started = time.perf_counter()
        s_lo, s_hi, lo, hi = self._boxes[i]
        samples = self._read(s_lo, s_hi, reserve + peak)
        if samples.dtype.kind == "b":
            samples = samples.view(np.uint8)
        blk = _dask._new_block(
            "lipvol.ChunkedRenderer", "source", samples, self._dims, self._spacing, self._origin, s_lo, lo, hi
        )
        del samples
        self._summaries.setdefault(i, blk.surface_ranges())
        self._keep(("block", i), blk, blk.memory_bytes)
        self._counts["loads"] += 1
        self._counts["load_seconds"] += time.perf_counter() - started
        return blk

    def cache_info(self) -> Dict[str, Any]:
        """Counts since this renderer was made: ``loads`` (blocks read and built),
        ``evictions`` (of blocks), ``hits`` (blocks found held); ``chunk_reads``,
        ``chunk_hits`` and ``chunk_evictions`` of the source's decoded chunks (a Zarr or
        HDF5 source); ``held_blocks``, ``held_chunks`` and ``held_bytes`` (both) now;
        ``ranges_bytes``, set aside for every block's node ranges (kept once a block is
        read, to frame the surface at any iso); ``peak_bytes``, the most planned at once
        (those, held blocks and chunks, the block being built, the frame's buffers), never
        above ``max_memory``; ``blocks`` in all."""
        with self._lock:
            info = dict(self._counts)
            info.update(
                held_blocks=sum(1 for k in self._lru if k[0] == "block"),
                held_chunks=sum(1 for k in self._lru if k[0] == "chunk"),
                held_bytes=self._lru_bytes,
                peak_bytes=self._peak,
                blocks=len(self._boxes),
                max_memory=self._max_memory,
                ranges_bytes=self._summary_bytes,
            )
            return info

    def release(self) -> None:
        """Drops every block and chunk held (the next render reads them again)."""
        with self._lock:
            self._lru.clear()
            self._lru_bytes = 0

    @property
    def shape(self) -> Tuple[int, int, int]:
        """The source's shape ``(z, y, x)``."""
        return self._shape

    @property
    def blocks(self) -> int:
        """How many blocks the volume is cut into."""
        return len(self._boxes)

    def __repr__(self):
        info = self.cache_info()
        return (
            f"lipvol.ChunkedRenderer(shape={self._shape}, blocks={info['blocks']}, "
            f"held={info['held_blocks']} ({_mib(info['held_bytes'])}), "
            f"max_memory={_mib(self._max_memory)})"
        )

    # -- a frame --------------------------------------------------------------------------

    def _surface_box(self, iso, reserve):
        """The cell box the default camera frames at ``iso``: the union of the blocks'
        ``surface_cells`` (as ``lipvol.dask``), from their kept node ranges; only blocks
        never read yet are read for it. Kept per iso."""
        if iso in self._surface:
            self._surface.move_to_end(iso)
            return self._surface[iso]
        boxes = []
        for i in range(len(self._boxes)):
            summary = self._summaries.get(i)
            if summary is None:
                self._load(i, reserve)
                summary = self._summaries[i]
            b = summary.surface_cells(iso)
            if b is not None:
                boxes.append(b)
        box = None
        if boxes:
            box = (
                tuple(min(b[0][a] for b in boxes) for a in range(3)),
                tuple(max(b[1][a] for b in boxes) for a in range(3)),
            )
        self._surface[iso] = box
        while len(self._surface) > 64:
            self._surface.popitem(last=False)
        return box

    def render(
        self,
        iso: float,
        camera: Optional["_lipvol.Camera"] = None,
        width: Optional[int] = None,
        height: Optional[int] = None,
        **options: Any,
    ) -> "_lipvol.RenderResult":
        """Renders the iso-surface ``f = iso``; see the class. ``stats`` adds ``blocks``,
        ``blocks_rendered`` (those on the image), and this frame's ``loads``,
        ``evictions`` and ``cache_hits``."""
        where = "lipvol.ChunkedRenderer.render"
        unknown = sorted(set(options) - _SUPPORTED)
        if unknown:
            raise TypeError(
                f"{where} does not support {', '.join(unknown)}: it draws one opaque surface "
                f"with the headlight shading (options: {', '.join(sorted(_SUPPORTED))}); "
                "composites, lights and clipping need lipvol.Renderer on an in-memory volume"
            )
        iso, method, width, height = _dask._frame_args(where, "the source", iso, options, width, height)
        for v, name in ((width, "width"), (height, "height")):
            if not 1 <= v <= MAX_IMAGE_SIDE:
                raise ValueError(f"{where}: {name} must be 1 to {MAX_IMAGE_SIDE} pixels, got {v}")
        with self._lock:
            return self._render(iso, camera, width, height, method, options)

    def _render(self, iso, camera, width, height, method, options):
        started = time.perf_counter()
        before = dict(self._counts)
        reserve = FRAME_BYTES_PER_PIXEL * width * height
        largest = max(p[1] for p in self._plans) + self._chunk_bytes
        if reserve + largest > self._limit:
            raise MemoryError(
                f"lipvol.ChunkedRenderer.render: a {width} x {height} frame's buffers "
                f"({_mib(reserve)}) and one block while it is built and read ({_mib(largest)}) need "
                f"{_mib(reserve + largest)}, more than max_memory {_mib(self._max_memory)} less the "
                f"blocks' node ranges kept for framing ({_mib(self._summary_bytes)}): give a "
                "smaller image, a smaller block= or a larger max_memory"
            )
        # What was held for a larger frame may not fit beside this one's buffers.
        self._make_room(reserve)
        surface = None
        if _lipvol._camera_frames_surface(camera):
            surface = self._surface_box(iso, reserve)
        dims, spacing, origin = self._dims, self._spacing, self._origin
        view = _dask._view(camera, dims, spacing, origin, width, height, options, surface, iso)
        visible = [
            i
            for i, (_, _, lo, hi) in enumerate(self._boxes)
            if _lipvol._block_footprint(view, dims, spacing, origin, lo, hi, width, height) is not None
        ]
        if self._skip_hit_pixels:
            # Nearest first (`lipvol::window::near_key`), so that the pixels a block would
            # only hit behind what nearer blocks already hit are skipped (below).
            near = {i: _lipvol._block_near(view, dims, spacing, origin, *self._boxes[i][2:]) for i in visible}
            order = sorted(visible, key=lambda i: (near[i], i))
            if self._order is not None:
                # Tests only (a seed): the skip is exact in any order, and a shuffled one
                # exercises it where later blocks still beat what is merged.
                np.random.default_rng(self._order).shuffle(order)
        else:
            # Held blocks first (no read), then the others in storage order (x fastest),
            # so that a block's neighbours, whose halos reach into the same source
            # chunks, are read while those chunks are still held.
            on_image = set(visible)
            held = [i for i in self._held_blocks() if i in on_image]
            order = held + sorted(on_image - set(held))

        acc = _dask._empty([{"x0": 0, "y0": 0, "w": width, "h": height}])
        rgba = np.zeros((2, height * width, 4), np.uint8)
        traced, skipped, unread = [], [], 0
        for i in order:
            skip = None
            if self._skip_hit_pixels:
                # Skip a pixel where the entry side is known and its merged hit t* is
                # already <= the block box's entry t_in: this block's hits there are all
                # >= t_in (it is not the entry block: that one reported the side), and
                # `_fold` keeps the hit and owner on ties, so the merged entry, hit and
                # owner (hence colour) are those without skipping
                # (`lipvol::window::entry_bounds` states the proof).
                _, _, lo, hi = self._boxes[i]
                x0, y0, w, h, bound = _lipvol._block_entry_bounds(view, dims, spacing, origin, lo, hi, width, height)
                entry = acc["entry"][y0 : y0 + h, x0 : x0 + w]
                side = np.maximum(entry.astype(np.intp) - 1, 0)
                best = np.take_along_axis(acc["hit"][:, y0 : y0 + h, x0 : x0 + w], side[None], axis=0)[0]
                skip = (entry > 0) & (best <= bound)
                n_skip = int(skip.sum())
                if n_skip == w * h:
                    # Nothing left to trace: the block is neither read nor rendered.
                    skipped.append(n_skip)
                    traced.append(0)
                    unread += 1
                    continue
            blk = self._load(i, reserve)
            part = _dask._render_part(blk, i, view, width, height, iso, skip=skip)
            if skip is not None:
                skipped.append(n_skip)
                traced.append(part["w"] * part["h"] - n_skip)
            else:
                skipped.append(0)
                traced.append(part["w"] * part["h"])
            _dask._fold(acc, part)
            if part["w"] * part["h"] == 0:
                continue
            x0, y0, w, h = part["x0"], part["y0"], part["w"], part["h"]
            entry = acc["entry"][y0 : y0 + h, x0 : x0 + w]
            for s in range(2):
                # The pixels this block now owns on side s, where s may be the kept side.
                mine = (acc["owner"][s, y0 : y0 + h, x0 : x0 + w] == i) & ((entry == 0) | (entry == s + 1))
                yy, xx = np.nonzero(mine)
                if yy.size == 0:
                    continue
                pixels = ((yy + y0) * width + (xx + x0)).astype(np.int64)
                ts = np.ascontiguousarray(acc["hit"][s, y0 : y0 + h, x0 : x0 + w][mine])
                rgba[s, pixels] = blk.shade(view, width, height, pixels, ts)
            del part

        found, hit, _, side = _dask._kept_hits(acc)
        bg = np.array(view["shading"][5], np.uint8)
        image = np.empty((height, width, 4), np.uint8)
        image[:] = bg
        depth = np.full((height, width), np.inf, np.float32)
        depth[found] = hit[found].astype(np.float32)
        flat = image.reshape(-1, 4)
        idx = np.flatnonzero(found)
        flat[idx] = rgba[side.reshape(-1)[idx], idx]
        work = acc["work"]
        finished = time.perf_counter()
        stats = {
            "rays": width * height,
            "hit_rays": int(found.sum()),
            "samples": int(work.sum(dtype=np.uint64)),
            "blocks": len(self._boxes),
            "blocks_rendered": len(order) - unread,
            "blocks_skipped": unread,
            "block_pixels_traced": traced,
            "block_pixels_skipped": skipped,
            "pixels_traced": sum(traced),
            "pixels_skipped": sum(skipped),
            "loads": self._counts["loads"] - before["loads"],
            "evictions": self._counts["evictions"] - before["evictions"],
            "cache_hits": self._counts["hits"] - before["hits"],
            "load_ms": 1e3 * (self._counts["load_seconds"] - before["load_seconds"]),
            "chunk_reads": self._counts["chunk_reads"] - before["chunk_reads"],
            "held_bytes": self._lru_bytes,
            "max_memory": self._max_memory,
            "block_render_ms": [1e3 * s for s in acc["block_seconds"]],
            "render_ms": 1e3 * (finished - started),
        }
        return _lipvol._render_result(
            image,
            depth,
            np.ascontiguousarray(work, np.uint32),
            stats,
            iso,
            method,
            width,
            height,
            (started, finished),
        )
