"""Render a ``dask.array`` on a Dask cluster: ``lipvol.dask.render``.

Each chunk of the array becomes one *block*: the cells between its first sample and the
next chunk's first sample (so neighbouring blocks share the samples of their common face,
the one-sample overlap that keeps the trilinear field continuous), stored with two more
samples on every side for the shading gradient. A worker reads its block's samples once,
builds the block's hierarchy once and keeps it (a worker-side cache keyed by block); every
later frame, camera and threshold sends only the view and gets back a depth image
cropped to the block's screen footprint (per pixel: the entry side, and per side the
nearest hit and the block that found it). A worker folds its blocks' images into one,
and the workers' images merge by minimum depth in a tree reduction on the workers; then
each pixel's kept hit is coloured by the block that found it (a second, small round). Blocks trace the whole grid's rays and read their own
samples at an integer offset, so the merged depth is the single-volume render's exactly
(``lipvol::window`` states the argument).

>>> import dask.array as da, lipvol.dask
>>> from dask.distributed import Client, LocalCluster
>>> client = Client(LocalCluster(n_workers=2, processes=True))     # doctest: +SKIP
>>> arr = da.from_zarr("scan.zarr").rechunk(256)                    # doctest: +SKIP
>>> res = lipvol.dask.render(arr, 0.5, width=1024, height=768)     # doctest: +SKIP
>>> res.depth                                                      # doctest: +SKIP
>>> # An OME-Zarr path: its full level (a preview: max_memory=2**30 or level=2), with the
>>> # level's spacing and origin; each Zarr chunk is one block.
>>> res = lipvol.dask.render("scan.ome.zarr", 0.5, width=1024)     # doctest: +SKIP

What is supported: one opaque surface (``iso`` a number) or several composited front to
back (``surfaces=`` as ``Renderer.render`` takes it, iso-values as numbers), with the
headlight shading (``shading``, ``color``, ``background``), any exact ``method`` (they all
give this image; the blocks walk their own hierarchy). For a composite each block returns
its crossings, shaded, and the crossings query's state where its walk starts and ends;
the client puts each pixel's segments in ray order, re-walks the blocks that guessed
their entry state wrong, and composites with the integrator's own arithmetic, so the
image and depth are ``Renderer.render``'s bit for bit (the notes above
``_render_composite`` give the argument). Lights, shadows, ambient occlusion, clip planes
and colour-by are refused with a message: they need rays that leave a block and come
back.
"""

from __future__ import annotations

import itertools
import threading
import time

import numpy as np

from . import _lipvol
from ._lipvol import EXACT_METHODS, DEFAULT_METHOD, Volume, DEFAULT_IMAGE_SIZE

__all__ = ["render", "release", "builds"]

#: Samples stored past a block's cells on each side (the shading gradient's reach).
HALO = 2

_SUPPORTED = {"method", "background", "shading", "color", "surfaces"}

#: What picks the level of a Zarr store given as a path (``lipvol.open_zarr``'s options),
#: and ``chunks``: its blocks, when not the store's chunks.
_ZARR_OPTIONS = ("level", "max_memory", "component", "chunks")

# Worker side: the blocks this process holds, by key, and how many it has built.
_BLOCKS: dict = {}
_BUILT = [0]
_LOCK = threading.Lock()

# Client side: per (client, array, grid), the blocks' keys, boxes and workers.
_PLANS: dict = {}


def _new_block(where, source_name, samples, dims, spacing, origin, stored_lo, lo, hi):
    """A ``_Block`` over ``samples`` (its stored samples, ``[z, y, x]``) of the whole grid of
    ``dims``; a refusal of the samples names where the block lies in ``source_name``."""
    try:
        vol = Volume.from_numpy(np.ascontiguousarray(samples), spacing=spacing)
        return _lipvol._Block(vol, dims, spacing, origin, stored_lo, lo, hi)
    except (ValueError, TypeError) as e:
        # The block's own message counts samples from its first one: say where it is.
        x0, y0, z0 = stored_lo
        raise type(e)(
            f"{where}: the block of samples from (x, y, z) = {tuple(stored_lo)} "
            f"({source_name}[{z0}:, {y0}:, {x0}:], positions below are relative to it): {e}"
        ) from e


def _build(key, samples, dims, spacing, origin, stored_lo, lo, hi):
    """Worker: builds block ``key`` from its samples (a NumPy array [z, y, x]) and keeps
    it. Returns where it lives and what it cost."""
    with _LOCK:
        blk = _BLOCKS.get(key)
    if blk is None:
        blk = _new_block("lipvol.dask", "array", samples, dims, spacing, origin, stored_lo, lo, hi)
        with _LOCK:
            _BLOCKS[key] = blk
            _BUILT[0] += 1
    return {
        "worker": _worker_address(),
        "build_seconds": blk.build_seconds,
        "memory_bytes": blk.memory_bytes,
    }


def _worker_address():
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return None


def _held(key):
    with _LOCK:
        blk = _BLOCKS.get(key)
    if blk is None:
        raise RuntimeError(
            f"lipvol.dask: block {key!r} is not held by this worker (was it restarted?); "
            "call lipvol.dask.release() and render again to rebuild the blocks"
        )
    return blk


def _surfaces(keys, iso):
    """Worker: the surface boxes of the blocks it holds (None where a block has none)."""
    return [_held(k).surface_cells(iso) for k in keys]


def _render_block(key, index, view, width, height, iso):
    return _render_part(_held(key), index, view, width, height, iso)


def _render_part(blk, index, view, width, height, iso, skip=None):
    """Block ``blk`` (number ``index``)'s partial image of a frame, as ``_fold`` merges it
    (here and in ``lipvol.ChunkedRenderer``, python/lipvol/_chunked.py). ``skip`` (bool,
    the footprint's (h, w)): pixels not traced, reported as misses (``_chunked.py`` skips
    those a nearer block already hit: ``lipvol::window::entry_bounds`` says why that is
    exact)."""
    cpu = time.process_time()
    # Depths and sides only: colours are computed after the merge, for the one hit each
    # pixel keeps (`_shade_blocks`), not for every block's hit on both sides.
    if skip is None:
        part = blk.render(view, width, height, iso, shade=False)
    else:
        part = blk.render(view, width, height, iso, shade=False, skip=skip)
    del part["rgba"]
    part["owner"] = np.full((2, part["h"], part["w"]), index, np.int32)
    # CPU seconds of this process (all its render threads): what the block cost,
    # whatever else the machine runs.
    part["block_cpu_seconds"] = [time.process_time() - cpu]
    part["blocks"] = 1
    part["block_seconds"] = [part.pop("seconds")]
    part["block_pixels"] = [part["w"] * part["h"]]
    return part


def _render_blocks(items, view, width, height, iso):
    """Worker: renders every block it holds of this frame and merges them here, into one
    buffer over the union of their footprints, so that a frame costs one task per
    worker (plus the merge tree across workers), not one per block: the scheduler's
    per-task cost is what grows with the block count."""
    return _merge([_render_block(k, i, view, width, height, iso) for k, i in items])


def _shade_blocks(items, view, width, height):
    """Worker: the colours of the hits its blocks won, ``[(pixels, rgba), ...]``."""
    return [(px, _held(k).shade(view, width, height, px, ts)) for k, px, ts in items]


def _empty(parts):
    """A partial image over the union of the parts' rectangles, holding nothing yet."""
    parts = [p for p in parts if p["w"] * p["h"] > 0] or parts[:1]
    x0, y0 = min(p["x0"] for p in parts), min(p["y0"] for p in parts)
    w = max(p["x0"] + p["w"] for p in parts) - x0
    h = max(p["y0"] + p["h"] for p in parts) - y0
    return {
        "x0": x0,
        "y0": y0,
        "w": w,
        "h": h,
        "entry": np.zeros((h, w), np.uint8),
        "hit": np.full((2, h, w), np.inf),
        "owner": np.full((2, h, w), -1, np.int32),
        "work": np.zeros((h, w), np.uint32),
        "blocks": 0,
        "block_seconds": [],
        "block_pixels": [],
        "block_cpu_seconds": [],
    }


def _fold(acc, p):
    """Merges partial ``p`` into ``acc`` (whose rectangle holds ``p``'s), in place: the
    entry side is the larger ``entry`` (one block reports it, the others 0), and per
    side the nearer hit wins, with the block that found it (``owner``, which colours it
    later). Equal hits of two blocks have the same colour (both shade the whole grid's
    gradient there), so any order and grouping of folds gives the same image."""
    acc["blocks"] += p["blocks"]
    acc["block_seconds"] = acc["block_seconds"] + p["block_seconds"]
    acc["block_pixels"] = acc["block_pixels"] + p["block_pixels"]
    acc["block_cpu_seconds"] = acc["block_cpu_seconds"] + p["block_cpu_seconds"]
    if p["w"] * p["h"] == 0:
        return acc
    ys = slice(p["y0"] - acc["y0"], p["y0"] - acc["y0"] + p["h"])
    xs = slice(p["x0"] - acc["x0"], p["x0"] - acc["x0"] + p["w"])
    np.maximum(acc["entry"][ys, xs], p["entry"], out=acc["entry"][ys, xs])
    acc["work"][ys, xs] += p["work"]
    hit = acc["hit"][:, ys, xs]
    nearer = p["hit"] < hit
    np.copyto(hit, p["hit"], where=nearer)
    np.copyto(acc["owner"][:, ys, xs], p["owner"], where=nearer)
    return acc


def _merge(parts):
    acc = _empty(parts)
    for p in parts:
        _fold(acc, p)
    return acc


def _kept_hits(merged):
    """Per pixel of a merged partial image: whether it has a hit, the hit, the block that
    found it and the side (0: the ray starts below ``iso``, 1: above), each (h, w). The
    side is the one the block holding the ray's entry reported; no such block: a miss."""
    entry = merged["entry"]
    side = np.maximum(entry.astype(np.int64) - 1, 0)
    hit = np.take_along_axis(merged["hit"], side[None], axis=0)[0]
    owner = np.take_along_axis(merged["owner"], side[None], axis=0)[0]
    found = (entry > 0) & np.isfinite(hit)
    return found, hit, owner, side


def _combine(a, b):
    """Merges two partial images (the tree's step across workers)."""
    return _merge([a, b])


def _tree(items, combine):
    """Pairwise reduction, neighbours first (blocks are listed x fastest)."""
    while len(items) > 1:
        items = [
            combine(items[i], items[i + 1]) if i + 1 < len(items) else items[i]
            for i in range(0, len(items), 2)
        ]
    return items[0]


def _cell_cuts(chunks, n):
    """Cell boundaries along one axis from a chunking: chunk starts, clipped to the last
    cell (a one-sample last chunk owns no cell of its own)."""
    starts = list(itertools.accumulate((0,) + tuple(chunks)))[:-1]
    cuts = sorted({min(s, n - 1) for s in starts} | {n - 1})
    return cuts


def _blocks_of(shape, chunks):
    """Per block: (stored_lo, stored_hi, lo, hi), all (x, y, z), half-open samples for
    the stored part and cells for the owned part."""
    nz, ny, nx = shape
    n = (nx, ny, nz)
    cuts = [_cell_cuts(chunks[2], nx), _cell_cuts(chunks[1], ny), _cell_cuts(chunks[0], nz)]
    out = []
    for z0, z1 in zip(cuts[2], cuts[2][1:]):
        for y0, y1 in zip(cuts[1], cuts[1][1:]):
            for x0, x1 in zip(cuts[0], cuts[0][1:]):
                lo, hi = (x0, y0, z0), (x1, y1, z1)
                s_lo = tuple(max(lo[a] - HALO, 0) for a in range(3))
                s_hi = tuple(min(hi[a] + 1 + HALO, n[a]) for a in range(3))
                out.append((s_lo, s_hi, lo, hi))
    return out


def _triple(v, name, default):
    if v is None:
        return default
    try:
        t = tuple(float(x) for x in v)
    except TypeError:
        raise TypeError(f"{name} must be a sequence of three numbers (x, y, z), got {v!r}") from None
    if len(t) != 3:
        raise ValueError(f"{name} must have three numbers (x, y, z), got {len(t)}")
    return t


def _morton(p):
    """Interleaved bits of a block's first cell (x, y, z): nearby blocks, nearby keys."""
    key = 0
    for bit in range(21):
        for a in range(3):
            key |= ((p[a] >> bit) & 1) << (3 * bit + a)
    return key


def _client_or_none(client):
    if client is not None:
        return client
    try:
        from distributed import get_client

        return get_client()
    except (ImportError, ValueError):
        return None


def _plan(array, client, spacing, origin):
    """The blocks of ``array`` on ``client`` (built on first use, then reused)."""
    shape = tuple(int(s) for s in array.shape)
    dims = (shape[2], shape[1], shape[0])
    ident = (id(client) if client is not None else None, array.name, spacing, origin)
    plan = _PLANS.get(ident)
    if plan is not None:
        return plan
    boxes = _blocks_of(shape, array.chunks)
    keys = [f"lipvol-{array.name}-{spacing}-{origin}-{i}" for i in range(len(boxes))]
    args = []
    for key, (s_lo, s_hi, lo, hi) in zip(keys, boxes):
        part = array[s_lo[2] : s_hi[2], s_lo[1] : s_hi[1], s_lo[0] : s_hi[0]]
        args.append((key, part, dims, spacing, origin, s_lo, lo, hi))
    t0 = time.perf_counter()
    if client is None:
        built = [_build(k, part.compute(), *rest) for (k, part, *rest) in args]
    else:
        # Neighbouring blocks on the same worker: each worker's merged partial then
        # covers its bricks' footprint, not the whole image, and the tree across workers
        # moves less (docs/PERFORMANCE.md, issue 14's model). Blocks are taken in Morton
        # order of their position and cut into one contiguous run per worker.
        workers = sorted(client.scheduler_info()["workers"])
        order = sorted(range(len(boxes)), key=lambda i: _morton(boxes[i][2]))
        home = {}
        for rank, i in enumerate(order):
            home[i] = workers[rank * len(workers) // len(order)] if workers else None
        futures = []
        for i, (key, part, *rest) in enumerate(args):
            at = {"workers": [home[i]]} if home[i] else {}
            samples = client.compute(part, **at)
            futures.append(client.submit(_build, key, samples, *rest, pure=False, **at))
        built = client.gather(futures)
    plan = {
        "dims": dims,
        "keys": keys,
        "built": built,
        "build_wall_seconds": time.perf_counter() - t0,
        "client": client,
    }
    _PLANS[ident] = plan
    return plan


def _is_zarr_source(obj):
    """A path, or a zarr-python array, group or store: what ``lipvol.open_zarr`` opens."""
    if isinstance(obj, str) or hasattr(obj, "__fspath__"):
        return True
    module = type(obj).__module__ or ""
    return module == "zarr" or module.startswith("zarr.")


def builds(client=None):
    """How many blocks have been built, summed over the workers (and this process):
    a render that reuses its blocks leaves it unchanged."""
    client = _client_or_none(client)
    n = _BUILT[0]
    if client is not None:
        n += sum(client.run(_count_builds).values())
    return n


def _count_builds():
    return _BUILT[0]


def _forget(prefixes):
    with _LOCK:
        for k in [k for k in _BLOCKS if k.startswith(prefixes)]:
            del _BLOCKS[k]


def release(array=None, client=None):
    """Drops the blocks kept for ``array`` (all arrays when None) on the workers and here,
    so that memory is given back; the next render builds them again."""
    client = _client_or_none(client)
    name = None if array is None else array.name
    idents = [i for i in _PLANS if name is None or i[1] == name]
    prefixes = tuple(f"lipvol-{i[1]}-" for i in idents)
    for i in idents:
        del _PLANS[i]
    if prefixes:
        _forget(prefixes)
        if client is not None:
            client.run(_forget, prefixes)


def _view(camera, dims, spacing, origin, width, height, options, surface, iso):
    """The view every block of a frame is sent (``_dask_view``): the camera resolved once
    on the client, with the frame's shading options, as plain numbers."""
    return _lipvol._dask_view(
        camera,
        dims,
        spacing,
        origin,
        width,
        height,
        shading=options.get("shading"),
        color=options.get("color"),
        background=options.get("background"),
        surface=surface,
        iso=iso,
    )


def _frame_args(where, compute_with, iso, options, width, height):
    """The threshold, method and image size of a block-wise render, checked: ``(iso,
    method, width, height)``. ``compute_with`` names what computes a percentile for
    the message (a block-wise render sees no whole-volume histogram)."""
    if isinstance(iso, (bool, np.bool_)) or not isinstance(iso, (int, float, np.integer, np.floating)):
        raise TypeError(
            f"{where}: iso must be a number, got {iso!r} (percentiles and 'auto' need the "
            f"whole volume's histogram: compute it with {compute_with} and pass the value)"
        )
    iso = float(iso)
    if not np.isfinite(iso):
        raise ValueError(f"{where}: iso must be finite, got {iso}")
    method = options.get("method") or DEFAULT_METHOD
    if method not in EXACT_METHODS:
        raise ValueError(f"{where}: method {method!r} is not an exact method; one of {', '.join(EXACT_METHODS)}")
    width = DEFAULT_IMAGE_SIZE if width is None else width
    height = DEFAULT_IMAGE_SIZE if height is None else height
    for v, name in ((width, "width"), (height, "height")):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{where}: {name} must be an integer, got {v!r}")
    return iso, method, int(width), int(height)


def render(
    array,
    iso=None,
    camera=None,
    width=None,
    height=None,
    client=None,
    spacing=None,
    origin=None,
    **options,
):
    """Renders the iso-surface ``f = iso`` of a ``dask.array`` ``[z, y, x]`` (or of a Zarr
    store: see below) on a Dask cluster; returns a ``RenderResult`` whose ``depth`` and ``image`` are exactly those of
    ``Renderer(Volume.from_numpy(array, spacing, origin)).render(iso, camera, width,
    height, **options)`` (``work`` is the samples the blocks took, summed over them;
    ``stats`` has the blocks' build and render times). ``surfaces=[...]`` instead of
    ``iso`` (items an iso-value, ``(iso, color, opacity)`` or a dict, as in
    ``Renderer.render``) composites several surfaces front to back, with the same image
    and depth as ``Renderer.render(surfaces=...)`` bit for bit (one opaque surface is the
    plain image in its colour); its ``stats`` add ``segments`` (block-ray pairs),
    ``crossings``, ``composited_crossings``, ``entry_rounds`` and ``rewalked_segments``
    (the blocks walked again from the state the block before them left).

    ``client``: a ``distributed.Client`` (default: the current one; without any, the
    blocks are built and rendered in this process). Each chunk of ``array`` is one block,
    built once on a worker and kept there: later calls with the same array (same
    ``array.name``), spacing and origin, whatever the camera or ``iso``, build nothing
    (``builds()`` counts). ``release()`` drops them. ``options``: ``method`` (an exact
    method; all give this image), ``shading``, ``color``, ``background``, ``surfaces`` as
    in ``Renderer.render``.

    ``array`` may instead be a Zarr array or OME-Zarr image: a path (or a zarr-python
    array, group or store), opened as ``lipvol.open_zarr`` opens it but lazily
    (``dask.array.from_zarr``, one block per Zarr chunk, read on the workers). By default
    the full-resolution level (for final renders); ``level=`` or ``max_memory=`` (bytes of
    the level's samples, summed over all blocks) pick a coarser one for previews, and
    ``component=`` an image inside the store, as in ``open_zarr``. ``spacing`` and
    ``origin`` default to the level's metadata; given, they replace it. ``chunks=`` (as
    dask's ``rechunk`` takes it) makes blocks of another size than the store's chunks:
    each block costs a task and a footprint per frame (docs/PERFORMANCE.md), so small
    Zarr chunks (say 64^3 of a 2048^3 level) are better rendered as ``chunks=256``.
    """
    try:
        import dask.array as da
    except ImportError as e:  # pragma: no cover - dask is what this module is for
        raise ImportError("lipvol.dask needs dask: pip install 'dask[distributed]'") from e
    zarr_options = {k: options.pop(k) for k in _ZARR_OPTIONS if k in options}
    if _is_zarr_source(array):
        # A Zarr store: the chosen level, lazily, one block per Zarr chunk; its spacing and
        # origin from the metadata unless given (lipvol.open_zarr says how they are read).
        from ._zarr import _resolve

        chunks = zarr_options.pop("chunks", None)
        level, _, _ = _resolve(array, **zarr_options, placed=spacing is not None and origin is not None)
        meta_spacing, meta_origin = level.spacing_origin()
        array = level.dask()
        if chunks is not None:
            array = array.rechunk(chunks)
        spacing = meta_spacing if spacing is None else spacing
        origin = meta_origin if origin is None else origin
    elif zarr_options:
        raise TypeError(
            f"lipvol.dask.render: {', '.join(sorted(zarr_options))}: these pick the level, image or "
            "blocks of a Zarr store, given as a path or zarr object; a dask.array is rendered as "
            "it is (rechunk it yourself)"
        )
    if isinstance(array, bytes):
        raise TypeError("lipvol.dask.render: give a path as str or pathlib.Path, not bytes")
    if not isinstance(array, da.Array):
        raise TypeError(
            f"lipvol.dask.render needs a dask.array.Array [z, y, x], got {type(array).__name__}"
            " (for a NumPy array use lipvol.Renderer)"
        )
    if array.ndim != 3:
        raise ValueError(
            f"lipvol.dask.render needs a 3-D array indexed [z, y, x], got shape {array.shape}"
        )
    if min(array.shape) < 2:
        raise ValueError(
            f"lipvol.dask.render: the array of shape {array.shape} [z, y, x] needs at least 2 samples along each axis"
        )
    if any(np.isnan(c) for cs in array.chunks for c in cs):
        raise ValueError("lipvol.dask.render: the array's chunk sizes are unknown; call array.compute_chunk_sizes()")
    unknown = sorted(set(options) - _SUPPORTED)
    if unknown:
        raise TypeError(
            f"lipvol.dask.render does not support {', '.join(unknown)}: it draws opaque or "
            f"composited surfaces with the headlight shading (options: {', '.join(sorted(_SUPPORTED))})"
        )
    surfaces = options.get("surfaces")
    styles = None
    if surfaces is not None:
        if iso is not None:
            raise ValueError("lipvol.dask.render: give iso for one surface or surfaces for each, not both")
        composite, styles, isos = _lipvol._dask_styles(surfaces, options.get("shading"), options.get("color"))
        # The first surface frames the default view and names the result, as in
        # Renderer.render; one opaque surface is the plain first-hit image in its colour.
        iso = isos[0]
        if not composite:
            plain = _lipvol._dask_styles([iso], options.get("shading"), options.get("color"))[1][0][2]
            if tuple(styles[0][2]) != tuple(plain):
                # The surface's own colour (read as 0-255, so this is it exactly).
                options = dict(options, color=tuple(int(round(255 * c)) for c in styles[0][2]))
            styles = None
    elif iso is None:
        raise TypeError("lipvol.dask.render: iso must be a number for one surface, got None; or give surfaces=[...] for several")
    iso, method, width, height = _frame_args("lipvol.dask.render", "dask", iso, options, width, height)
    spacing = _triple(spacing, "spacing", (1.0, 1.0, 1.0))
    origin = _triple(origin, "origin", (0.0, 0.0, 0.0))

    client = _client_or_none(client)
    started = time.perf_counter()
    plan = _plan(array, client, spacing, origin)
    keys, built = plan["keys"], plan["built"]

    def submit(fn, *args, at=None):
        if client is None:
            return fn(*args)
        kw = {"pure": False}
        if at is not None:
            kw.update(workers=[at], allow_other_workers=False)
        return client.submit(fn, *args, **kw)

    by_worker: dict = {}
    home = {}
    for i, (k, b) in enumerate(zip(keys, built)):
        by_worker.setdefault(b["worker"], []).append(k)
        home[i] = b["worker"]

    surface = None
    if _lipvol._camera_frames_surface(camera):
        boxes = [submit(_surfaces, ks, iso, at=w) for w, ks in by_worker.items()]
        if client is not None:
            boxes = client.gather(boxes)
        boxes = [b for bs in boxes for b in bs if b is not None]
        if boxes:
            surface = (
                tuple(min(b[0][a] for b in boxes) for a in range(3)),
                tuple(max(b[1][a] for b in boxes) for a in range(3)),
            )
    view = _view(camera, plan["dims"], spacing, origin, width, height, options, surface, iso)
    if styles is not None:
        image, depth, work, extra = _render_composite(
            keys, home, by_worker, view, width, height, styles, submit, client
        )
        finished = time.perf_counter()
        stats = {
            "rays": width * height,
            "hit_rays": int(np.isfinite(depth).sum()),
            "samples": int(work.sum(dtype=np.uint64)),
            "blocks": len(keys),
            "workers": len({b["worker"] for b in built}),
            "build_once_ms": 1e3 * sum(b["build_seconds"] for b in built),
            **extra,
            "render_ms": 1e3 * (finished - started),
        }
        return _lipvol._render_result(
            image, depth, work, stats, iso, method, width, height, (started, finished), isos
        )
    index = {k: i for i, k in enumerate(keys)}
    parts = [
        submit(_render_blocks, [(k, index[k]) for k in ks], view, width, height, iso, at=w)
        for w, ks in by_worker.items()
    ]
    if client is None:
        merged = _tree(parts, _combine)
    else:
        merged = _tree(parts, lambda a, b: client.submit(_combine, a, b, pure=False)).result()

    bg = np.array(view["shading"][5], np.uint8)
    image = np.empty((height, width, 4), np.uint8)
    image[:] = bg
    depth = np.full((height, width), np.inf, np.float32)
    work = np.zeros((height, width), np.uint32)
    x0, y0, w, h = merged["x0"], merged["y0"], merged["w"], merged["h"]
    shade_started = time.perf_counter()
    if w and h:
        found, hit, owner, _ = _kept_hits(merged)
        d = depth[y0 : y0 + h, x0 : x0 + w]
        d[found] = hit[found].astype(np.float32)
        work[y0 : y0 + h, x0 : x0 + w] = merged["work"]
        # Second round: each kept hit is coloured by the block that found it.
        yy, xx = np.nonzero(found)
        pixels = ((yy + y0) * width + (xx + x0)).astype(np.int64)
        ts, who = hit[found], owner[found]
        jobs: dict = {}
        for i in np.unique(who):
            mine = who == i
            jobs.setdefault(home[int(i)], []).append((keys[int(i)], pixels[mine], ts[mine]))
        shaded = [submit(_shade_blocks, items, view, width, height, at=wk) for wk, items in jobs.items()]
        if client is not None:
            shaded = client.gather(shaded)
        flat = image.reshape(-1, 4)
        for results in shaded:
            for px, rgba in results:
                flat[px] = rgba
    finished = time.perf_counter()
    hits = int(np.isfinite(depth).sum())
    stats = {
        "rays": width * height,
        "hit_rays": hits,
        "samples": int(work.sum(dtype=np.uint64)),
        "blocks": len(keys),
        "workers": len({b["worker"] for b in built}),
        "build_once_ms": 1e3 * sum(b["build_seconds"] for b in built),
        "block_render_ms": [1e3 * s for s in merged["block_seconds"]],
        "block_pixels": merged["block_pixels"],
        "block_cpu_ms": [1e3 * s for s in merged["block_cpu_seconds"]],
        "shade_ms": 1e3 * (finished - shade_started),
        "render_ms": 1e3 * (finished - started),
    }
    return _lipvol._render_result(
        image,
        depth,
        work,
        stats,
        iso,
        method,
        width,
        height,
        (started, finished),
    )


# ---------------------------------------------------------------------------------------
# Composites (``surfaces=``: several iso-values, or one not opaque).
#
# Why not one premultiplied (colour, alpha) per block, merged by "over": it cannot equal
# ``Renderer.render``. (1) The whole walk stops at the first crossing where *its* opacity
# reaches 0.99; a block does not know the opacity in front of it, so its own composite
# holds crossings the whole walk never adds (up to 1% of the pixel, 2-3 levels of 255).
# (2) "over" re-associates the float sums. (3) A block that does not hold a ray's entry
# does not know which side of each iso-value the ray is on where it enters the block, nor
# whether the previous block already reported a crossing on their shared face (the
# tracker's ``t_last``): guessing wrong adds or drops a crossing on the face, the double
# count ``lipvol::window`` warns about. So a block returns its crossings themselves, each
# shaded (``t``, iso index, linear RGB) and the crossings query's state where its walk
# starts and ends; partial results concatenate in the tree reduction; the client orders
# each pixel's segments by entry and checks each block's entry state against the exit of
# the block before it on that ray, re-walks the (few) that started from a wrong guess
# with the state they should have had, and composites each pixel's crossings front to
# back with the integrator's own arithmetic (``lipvol._composite``).
#
# Why the order by entry is the ray order: blocks own disjoint boxes of cells, a ray's
# walk visits its cells in ray order, and each block's walk visits exactly the whole
# walk's cells in its box (``lipvol::window``), so along one ray the blocks' segments
# ``[t_in, t_out]`` are disjoint intervals (touching at most at an end), and sorting them
# by ``(t_in, t_out)`` (the block holding the entry first) lists them in the order the
# whole walk meets them. Concatenation is associative, so the tree may group the
# partials in any way; the order is restored per pixel by that key, never by grouping.
#
# Why each crossing is counted once: the whole walk's state (per iso-value: side and last
# crossing) changes only in the cells it solves, so the state at a block's first cell is
# the state where the previous block's walk left it. A block walked from exactly that
# state solves its cells as the whole walk does (same cubic, same ``Tracker``), so it
# reports a crossing on the shared face iff the whole walk reports it in this block's
# cell (the cell after the face), and suppresses it (``t <= t_last``) iff the whole walk
# reported it in the previous block's cell: the crossing belongs to the block of the cell
# the whole walk reports it in. The check is by induction along the ray: the block
# holding the entry reads the start sample as the whole walk does; if every block before
# ``B`` on the ray started from its true state, their exits are true, and ``B``'s entry is
# compared with the true one. A ``t_last`` before ``B``'s box entry acts as none (every
# cell of ``B`` starts at or after it), so states are compared with such ``t_last`` as
# ``-inf``. Each round makes at least the first wrong block of every ray right, so the
# rounds end; with the field's side at the block's entry as the guess, a ray needs a
# second round only where a surface meets a shared face.
# ---------------------------------------------------------------------------------------

_REC_FIELDS = (
    "block", "pixel", "on", "holds_entry", "stopped", "t_in", "t_out", "counts", "work",
    "entry_known", "entry_above", "entry_t_last", "exit_known", "exit_above", "exit_t_last",
)
_CROSS_FIELDS = ("t", "iso", "rgb")


def _cross_block(key, index, view, width, height, isos, styles, pixels=None, given=None):
    """Worker: block ``key``'s part of a composite for ``pixels`` (default: its footprint),
    the rays it is not on dropped. Records, one per (block, pixel), and their crossings."""
    blk = _held(key)
    if pixels is None:
        x0, y0, w, h = blk.footprint(view, width, height)
        yy, xx = np.mgrid[y0 : y0 + h, x0 : x0 + w]
        pixels = (yy * width + xx).ravel().astype(np.int64)
    cpu = time.process_time()
    part = blk.crossings(view, width, height, pixels, list(isos), list(styles), given)
    cpu = time.process_time() - cpu
    keep = part["on"] == 1
    crossing_keep = np.repeat(keep, part["counts"].astype(np.int64))
    rec = {f: part[f][keep] for f in _REC_FIELDS if f in part}
    rec["pixel"] = pixels[keep]
    rec["block"] = np.full(int(keep.sum()), index, np.int32)
    for f in _CROSS_FIELDS:
        rec[f] = part[f][crossing_keep]
    rec["block_seconds"] = [part["seconds"]]
    rec["block_cpu_seconds"] = [cpu]
    rec["block_pixels"] = [int(len(pixels))]
    rec["blocks"] = 1
    return rec


def _cross_blocks(items, view, width, height, isos, styles):
    """Worker: its blocks' parts of a composite, concatenated (one task per worker)."""
    return _concat_records([_cross_block(k, i, view, width, height, isos, styles) for k, i in items])


def _recross_blocks(items, view, width, height, isos, styles):
    """Worker: re-walks of its blocks for the given pixels from the given entry states."""
    return _concat_records(
        [_cross_block(k, i, view, width, height, isos, styles, px, given) for k, i, px, given in items]
    )


def _concat_records(parts):
    """Concatenates composite records (associative: the tree may group them any way)."""
    parts = [p for p in parts if p is not None]
    out = {}
    for f in _REC_FIELDS + _CROSS_FIELDS:
        out[f] = np.concatenate([p[f] for p in parts])
    for f in ("block_seconds", "block_cpu_seconds", "block_pixels"):
        out[f] = [x for p in parts for x in p[f]]
    out["blocks"] = sum(p["blocks"] for p in parts)
    return out


def _concat_pair(a, b):
    return _concat_records([a, b])


def _record_order(rec):
    """Records sorted by pixel, then in ray order: the entry block first, then by
    ``(t_in, t_out)`` (see the notes above)."""
    return np.lexsort((rec["t_out"], rec["t_in"], 1 - rec["holds_entry"].astype(np.int8), rec["pixel"]))


def _states_differ(known_a, above_a, last_a, known_b, above_b, last_b, t_in):
    """Per record, whether two crossings-query states act differently in a block whose box
    the ray enters at ``t_in``: sides differ (where known), or the last crossings do once
    those before ``t_in`` count as none."""
    cut = t_in[:, None]
    la = np.where(last_a < cut, -np.inf, last_a)
    lb = np.where(last_b < cut, -np.inf, last_b)
    side = (known_a != known_b) | ((known_a == 1) & (above_a != above_b))
    return (side | (la != lb)).any(axis=1)


def _check_records(rec, order=None):
    """The ray order of the records, which ones count (no block before them on the ray
    stopped), and the records whose entry state is not the exit of the one before:
    ``(order, live, wrong, expected)`` with ``expected`` the (known, above, t_last) each
    wrong record should have started from. ``order``: the ray order when known (a
    re-walk keeps every record's place, ``_replace_records``)."""
    if order is None:
        order = _record_order(rec)
    pix = rec["pixel"][order]
    first = np.ones(len(order), bool)
    first[1:] = pix[1:] != pix[:-1]
    holds = rec["holds_entry"][order] == 1
    if np.any(first & ~holds):
        bad = int(pix[first & ~holds][0])
        raise RuntimeError(
            f"lipvol.dask: pixel {bad}: no block reported the ray's first cell (a bug: please report it)"
        )
    stopped = rec["stopped"][order].astype(np.int64)
    # Stopped records before each one on its ray: a group-wise exclusive cumulative sum.
    cum = np.cumsum(stopped)
    starts = np.flatnonzero(first)
    group = np.cumsum(first) - 1
    before = cum - stopped - (cum[starts] - stopped[starts])[group]
    live = before == 0
    prev = np.arange(len(order)) - 1
    cand = np.flatnonzero(live & ~first)
    r, p = order[cand], order[prev[cand]]
    differ = _states_differ(
        rec["entry_known"][r], rec["entry_above"][r], rec["entry_t_last"][r],
        rec["exit_known"][p], rec["exit_above"][p], rec["exit_t_last"][p],
        rec["t_in"][r],
    )
    wrong = r[differ]
    src = p[differ]
    expected = (
        rec["exit_known"][src].astype(bool),
        rec["exit_above"][src].astype(bool),
        np.ascontiguousarray(rec["exit_t_last"][src]),
    )
    return order, live, wrong, expected


def _replace_records(rec, rows, fresh):
    """``rec`` with records ``rows`` replaced by ``fresh`` (their re-walks: the same
    blocks and pixels, so each keeps its place in the ray order; only its state and
    crossings change)."""
    mine = np.lexsort((rec["pixel"][rows], rec["block"][rows]))
    theirs = np.lexsort((fresh["pixel"], fresh["block"]))
    dst, src = rows[mine], theirs
    if not (
        np.array_equal(rec["block"][dst], fresh["block"][src])
        and np.array_equal(rec["pixel"][dst], fresh["pixel"][src])
    ):  # pragma: no cover - a re-walk answers for the rays it was given
        raise RuntimeError("lipvol.dask: a re-walk did not answer for its rays (a bug: please report it)")
    out = dict(rec)
    old_counts = rec["counts"].astype(np.int64)
    fresh_counts = fresh["counts"].astype(np.int64)
    # Where each record's crossings start in [rec's crossings, fresh's crossings].
    starts = np.cumsum(old_counts) - old_counts
    starts[dst] = len(rec["t"]) + (np.cumsum(fresh_counts) - fresh_counts)[src]
    for f in _REC_FIELDS:
        out[f] = rec[f].copy()
        out[f][dst] = fresh[f][src]
    counts = out["counts"].astype(np.int64)
    idx = np.repeat(starts, counts) + (np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts))
    for f in _CROSS_FIELDS:
        out[f] = np.concatenate([rec[f], fresh[f]])[idx]
    return out


def _composite_records(rec, order, live, width, height, background, opacities):
    """The image, depth and work of resolved records: each pixel's crossings in ray order,
    composited front to back (``lipvol._composite``)."""
    n = width * height
    counts = rec["counts"].astype(np.int64)
    offsets = np.cumsum(counts) - counts
    sel = order[live]
    c = counts[sel]
    total = int(c.sum())
    # The crossings of the selected records, record after record: offsets[r] + 0..c[r].
    starts = np.repeat(offsets[sel], c)
    within = np.arange(total) - np.repeat(np.cumsum(c) - c, c)
    idx = starts + within
    per_pixel = np.bincount(rec["pixel"][sel], weights=c, minlength=n).astype(np.uint32)
    rgba, depth = _lipvol._composite(
        per_pixel,
        np.ascontiguousarray(rec["iso"][idx]),
        np.ascontiguousarray(rec["rgb"][idx]),
        np.ascontiguousarray(rec["t"][idx]),
        list(opacities),
        tuple(int(v) for v in background),
    )
    work = np.bincount(rec["pixel"], weights=rec["work"], minlength=n).astype(np.uint32)
    return (
        rgba.reshape(height, width, 4),
        depth.reshape(height, width),
        work.reshape(height, width),
        total,
    )


def _render_composite(keys, home, by_worker, view, width, height, styles, submit, client):
    """The composite path of ``render``: records from every block, re-walks until every
    block on every ray started from the whole walk's state, then the front-to-back
    composite. Returns ``(image, depth, work, stats)``."""
    isos = tuple(s[0] for s in styles)
    block_styles = tuple((s[1], tuple(s[2])) for s in styles)
    index = {k: i for i, k in enumerate(keys)}
    parts = [
        submit(_cross_blocks, [(k, index[k]) for k in ks], view, width, height, isos, block_styles, at=w)
        for w, ks in by_worker.items()
    ]
    if client is None:
        rec = _tree(parts, _concat_pair)
    else:
        rec = _tree(parts, lambda a, b: client.submit(_concat_pair, a, b, pure=False)).result()
    first_walk = {f: list(rec[f]) for f in ("block_seconds", "block_cpu_seconds", "block_pixels")}
    rounds = rewalked = 0
    order = None
    while True:
        order, live, wrong, expected = _check_records(rec, order)
        if len(wrong) == 0:
            break
        rounds += 1
        if rounds > len(keys) + 1:  # pragma: no cover - the rounds end (notes above)
            raise RuntimeError("lipvol.dask: the composite's entry states did not settle (a bug: please report it)")
        rewalked += len(wrong)
        jobs: dict = {}
        blocks = rec["block"][wrong]
        for b in np.unique(blocks):
            mine = blocks == b
            given = tuple(np.ascontiguousarray(e[mine]) for e in expected)
            px = np.ascontiguousarray(rec["pixel"][wrong][mine])
            jobs.setdefault(home[int(b)], []).append((keys[int(b)], int(b), px, given))
        fresh = [submit(_recross_blocks, items, view, width, height, isos, block_styles, at=w) for w, items in jobs.items()]
        if client is not None:
            fresh = client.gather(fresh)
        rec = _replace_records(rec, wrong, _concat_records(fresh))
    bg = view["shading"][5]
    image, depth, work, composited = _composite_records(
        rec, order, live, width, height, bg, [s[1] for s in styles]
    )
    stats = {
        "block_render_ms": [1e3 * s for s in first_walk["block_seconds"]],
        "block_pixels": first_walk["block_pixels"],
        "block_cpu_ms": [1e3 * s for s in first_walk["block_cpu_seconds"]],
        "segments": int(len(rec["pixel"])),
        "crossings": int(len(rec["t"])),
        "composited_crossings": composited,
        "entry_rounds": rounds,
        "rewalked_segments": rewalked,
    }
    return image, depth, work, stats
