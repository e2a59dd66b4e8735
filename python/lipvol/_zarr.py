"""``lipvol.open_zarr``: Zarr arrays and OME-Zarr images, Zarr v2 and v3, through zarr-python.

Zarr is read here, in Python, through zarr-python (3.x reads and writes both Zarr formats),
not in Rust through the ``zarrs`` crate: that crate brings C codec libraries (blosc, zstd,
lz4) and minutes of build to every CLI user, and Zarr's users are in Python already (dask,
napari, ome-zarr-py). The CLI and ``lipvol.open`` refuse a Zarr store with a message naming
this function (docs/ARCHITECTURE.md, "Zarr").

What a store may hold:

- a plain Zarr array: 3-D ``[z, y, x]``, or more axes of which all but the last three have
  length 1 (squeezed). A v3 array's ``dimension_names`` are read like OME-Zarr axis names.
  Spacing 1 and origin 0 unless given.
- an OME-Zarr image (NGFF 0.4 in Zarr v2: ``multiscales`` in ``.zattrs``; 0.5 in Zarr v3:
  ``attributes.ome.multiscales`` in ``zarr.json``; 0.1-0.3 too): exactly three ``space``
  axes, any other axis (time, channel) of length 1 (squeezed; a longer one is refused:
  lipvol renders one scalar field). A level's world placement is its
  ``coordinateTransformations`` (a scale, then a translation) followed by the multiscale's
  own, composed: world = s2 * (s1 * index + t1) + t2. Spatial axes with different length
  units are converted to the smallest of them.

The level: ``level=`` names it (0 the finest); else the finest level whose samples fit in
``max_memory`` bytes; else level 0 (the full resolution).
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from . import _lipvol
from ._lipvol import DTYPES, FileFormatError, Volume

__all__ = ["open_zarr"]

# What makes a directory a Zarr store: v2's array, group and attribute files, v3's one file.
_METADATA_FILES = (".zarray", ".zgroup", ".zattrs", "zarr.json")

# NGFF axis units of length (UDUNITS-2 names the spec allows), in metres.
_LENGTH_UNITS = {
    "angstrom": 1e-10,
    "attometer": 1e-18,
    "centimeter": 1e-2,
    "decimeter": 1e-1,
    "exameter": 1e18,
    "femtometer": 1e-15,
    "foot": 0.3048,
    "gigameter": 1e9,
    "hectometer": 1e2,
    "inch": 0.0254,
    "kilometer": 1e3,
    "megameter": 1e6,
    "meter": 1.0,
    "micrometer": 1e-6,
    "mile": 1609.344,
    "millimeter": 1e-3,
    "nanometer": 1e-9,
    "parsec": 3.0856775814913673e16,
    "petameter": 1e15,
    "picometer": 1e-12,
    "terameter": 1e12,
    "yard": 0.9144,
    "yoctometer": 1e-24,
    "yottameter": 1e24,
    "zeptometer": 1e-21,
    "zettameter": 1e21,
}


def _zarr():
    try:
        import zarr
    except ImportError as e:
        raise ImportError(
            "lipvol.open_zarr needs zarr-python 3 (it reads Zarr v2 and v3): pip install 'zarr>=3'"
        ) from e
    major = int(str(zarr.__version__).split(".")[0])
    if major < 3:
        raise ImportError(
            f"lipvol.open_zarr needs zarr-python 3 (it reads Zarr v2 and v3), found {zarr.__version__}: "
            "pip install -U 'zarr>=3'"
        )
    return zarr


class _Level:
    """One level of an image: its array, how its axes map to [z, y, x] and where it lies."""

    def __init__(self, array, index, name, take, order, scale, translation):
        self.array = array  # a zarr.Array
        self.index = index  # position in the multiscale (0: finest)
        self.name = name  # its path in the group
        self.take = take  # per stored axis: slice(None) for a spatial one, 0 for a squeezed one
        self.order = order  # spatial axes' positions among the kept ones, as (z, y, x)
        self.scale = scale  # (z, y, x) world units per sample
        self.translation = translation  # (z, y, x) world position of sample 0

    @property
    def shape(self) -> Tuple[int, int, int]:
        kept = [n for n, t in zip(self.array.shape, self.take) if isinstance(t, slice)]
        return tuple(int(kept[a]) for a in self.order)

    @property
    def nbytes(self) -> int:
        return math.prod(self.shape) * self.array.dtype.itemsize

    def spacing_origin(self):
        """(spacing, origin) as (x, y, z)."""
        s, t = self.scale, self.translation
        return (s[2], s[1], s[0]), (t[2], t[1], t[0])

    def numpy(self) -> np.ndarray:
        """The level's samples, read now, as NumPy [z, y, x]."""
        a = np.asarray(self.array[tuple(self.take)])
        return a if self.order == (0, 1, 2) else a.transpose(self.order)

    def dask(self):
        """The level as a lazy dask.array [z, y, x], one chunk per Zarr chunk."""
        import dask.array as da

        a = da.from_zarr(self.array)[tuple(self.take)]
        return a if self.order == (0, 1, 2) else a.transpose(self.order)


def _describe(path) -> str:
    if isinstance(path, (str, os.PathLike)):
        return os.fspath(path)
    return repr(path)


def _fail(where: str, problem: str) -> FileFormatError:
    return FileFormatError(f"{where}: {problem}")


def _node(store, component, where):
    """The zarr Array or Group that ``store`` (and ``component`` inside it) names."""
    zarr = _zarr()
    if isinstance(store, (zarr.Array, zarr.Group)):
        node = store
    else:
        if isinstance(store, (str, os.PathLike)):
            p = os.fspath(store)
            if "://" not in p and not os.path.exists(p):
                raise FileNotFoundError(2, "no such file or directory", p)
            if os.path.isfile(p):
                if os.path.basename(p) in _METADATA_FILES:
                    # A store's metadata file, as a user may point at it: the store is its directory.
                    store = os.path.dirname(os.path.abspath(p))
                else:
                    raise _fail(where, "is a file, not a Zarr store (a Zarr store is a directory holding zarr.json, or .zarray or .zgroup)")
        try:
            node = zarr.open(store=store, mode="r")
        except (zarr.errors.NodeNotFoundError, FileNotFoundError) as e:
            raise _fail(
                where,
                "is not a Zarr array or group: it holds no zarr.json (Zarr v3) and no .zarray or "
                f".zgroup (Zarr v2) ({e})",
            ) from None
        except (ValueError, TypeError, KeyError, json.JSONDecodeError) as e:
            raise _fail(where, f"its Zarr metadata cannot be read: {e}") from None
    if component not in (None, ""):
        if not isinstance(node, zarr.Group):
            raise ValueError(f"lipvol.open_zarr: component={component!r} given, but {where} is an array, not a group")
        try:
            node = node[component]
        except KeyError:
            raise _fail(where, f"has no array or group {component!r} ({_contents(node)})") from None
    return node


def _parent_image(node, store):
    """For an array that is one level of an OME-Zarr image (opened by its own path, as
    ``dask.array.from_zarr(path, component="0")`` users do), the image group and the
    level's name; None for any other array. Without this, the level's spacing and origin
    would silently be 1 and 0."""
    zarr = _zarr()
    path = (node.path or "").strip("/")
    try:
        if path:
            parent_path, _, name = path.rpartition("/")
            parent = zarr.open_group(store=node.store, path=parent_path, mode="r")
        elif isinstance(store, (str, os.PathLike)) and "://" not in os.fspath(store):
            p = os.path.abspath(os.fspath(store))
            name = os.path.basename(p)
            parent = zarr.open_group(os.path.dirname(p), mode="r")
        else:
            return None
    except (zarr.errors.NodeNotFoundError, FileNotFoundError, KeyError, ValueError, TypeError, OSError):
        return None
    multiscales, _ = _multiscales(dict(parent.attrs))
    if not isinstance(multiscales, list) or not multiscales or not isinstance(multiscales[0], dict):
        return None
    paths = [d.get("path") for d in multiscales[0].get("datasets") or [] if isinstance(d, dict)]
    return (parent, name) if name in paths else None


def _contents(group) -> str:
    arrays = sorted(group.array_keys())
    groups = sorted(group.group_keys())
    parts = []
    if arrays:
        parts.append("arrays: " + ", ".join(arrays))
    if groups:
        parts.append("groups: " + ", ".join(groups))
    return "; ".join(parts) or "it is empty"


def _multiscales(attrs) -> Tuple[Optional[list], Optional[str]]:
    """The ``multiscales`` list and NGFF version: 0.5 keeps them under ``ome``."""
    ome = attrs.get("ome")
    if isinstance(ome, dict) and "multiscales" in ome:
        return ome["multiscales"], str(ome.get("version", "0.5"))
    ms = attrs.get("multiscales")
    if ms is None:
        return None, None
    version = ms[0].get("version") if isinstance(ms, list) and ms and isinstance(ms[0], dict) else None
    return ms, str(version) if version is not None else None


def _axes(raw, ndim, where) -> List[Dict[str, Any]]:
    """NGFF axes as dicts {name, type, unit}; 0.3 lists names, 0.1 and 0.2 imply tczyx."""
    if raw is None:
        if ndim != 5:
            raise _fail(where, f"OME-Zarr without axes (NGFF 0.1/0.2) implies 5 axes (t, c, z, y, x); the array has {ndim}")
        raw = ["t", "c", "z", "y", "x"]
    out = []
    for a in raw:
        if isinstance(a, str):
            kind = "space" if a in ("x", "y", "z") else {"t": "time", "c": "channel"}.get(a)
            out.append({"name": a, "type": kind, "unit": None})
        elif isinstance(a, dict) and "name" in a:
            out.append({"name": str(a["name"]), "type": a.get("type"), "unit": a.get("unit")})
        else:
            raise _fail(where, f"OME-Zarr axis {a!r} is neither a name nor an object with a name")
    if len(out) != ndim:
        raise _fail(where, f"OME-Zarr metadata names {len(out)} axes but the array has {ndim} dimensions")
    return out


def _compose(transforms, ndim, where, what):
    """Composes a list of NGFF coordinate transformations into per-axis (scale, translation):
    applying ``scale`` a then ``translation`` b to x gives a*x + b, so each scale multiplies
    both, each translation adds to the translation."""
    scale = [1.0] * ndim
    shift = [0.0] * ndim
    for t in transforms or []:
        kind = t.get("type") if isinstance(t, dict) else None
        if kind == "identity":
            continue
        if kind not in ("scale", "translation"):
            raise _fail(where, f"{what}: coordinate transformation {t!r} is not supported (lipvol reads scale and translation)")
        if kind not in t:
            raise _fail(where, f"{what}: the {kind} is given by {sorted(set(t) - {'type'})} (a path to binary data?); lipvol reads it inline only")
        v = t[kind]
        if not isinstance(v, list) or len(v) != ndim:
            raise _fail(where, f"{what}: the {kind} {v!r} must list {ndim} numbers, one per axis")
        try:
            v = [float(x) for x in v]
        except (TypeError, ValueError):
            raise _fail(where, f"{what}: the {kind} {v!r} must list numbers") from None
        if not all(math.isfinite(x) for x in v):
            raise _fail(where, f"{what}: the {kind} {v!r} must be finite")
        if kind == "scale":
            scale = [s * x for s, x in zip(scale, v)]
            shift = [s * x for s, x in zip(shift, v)]
        else:
            shift = [s + x for s, x in zip(shift, v)]
    return scale, shift


def _spatial(axes, shape, where, level_name):
    """Which stored axes are z, y, x, and the index that squeezes the others.

    Returns (take, order, spatial indices (z, y, x), units (z, y, x))."""
    space = [i for i, a in enumerate(axes) if a["type"] == "space" or (a["type"] is None and a["name"] in ("x", "y", "z"))]
    if len(space) != 3:
        names = ", ".join(f"{a['name']} ({a['type'] or 'no type'})" for a in axes)
        raise _fail(where, f"lipvol renders 3 spatial axes (z, y, x); the image's axes are {names}")
    take = []
    for i, (a, n) in enumerate(zip(axes, shape)):
        if i in space:
            take.append(slice(None))
        elif n == 1:
            take.append(0)
        else:
            kind = a["type"] or "non-spatial"
            raise _fail(
                where,
                f"axis {a['name']!r} ({kind}) of level {level_name!r} has {n} samples: lipvol renders one "
                f"scalar volume; pick one, e.g. Volume.from_numpy(zarr.open(path)[{level_name!r}][...]) with "
                f"that axis indexed, or write it as its own image",
            )
    names = [axes[i]["name"].lower() for i in space]
    if sorted(names) == ["x", "y", "z"]:
        zyx = tuple(space[names.index(c)] for c in "zyx")
    else:
        zyx = tuple(space)  # unnamed spatial axes: stored order is z, y, x (NGFF's order)
    order = tuple(space.index(i) for i in zyx)
    units = tuple(axes[i]["unit"] for i in zyx)
    return take, order, zyx, units


def _unit_factors(units, where):
    """Factors turning each axis's length into one common unit (the smallest given), and
    that unit's name (None when no axis has one)."""
    given = [u for u in units if u]
    if not given or all(u == given[0] for u in units):
        return (1.0, 1.0, 1.0), (given[0] if given else None), None
    if not all(u in _LENGTH_UNITS for u in given) or len(given) != 3:
        # Refused later unless the caller gives spacing and origin (then units do not matter).
        return None, None, (
            f"{where}: the spatial axes have different units (z, y, x) = {units}, not all of them "
            "lengths lipvol can convert: give spacing= and origin= yourself"
        )
    common = min(given, key=lambda u: _LENGTH_UNITS[u])
    factors = tuple(_LENGTH_UNITS[u] / _LENGTH_UNITS[common] for u in units)
    note = f"the spatial axes' units {units} (z, y, x) converted to {common}"
    return factors, common, note


def _levels(node, where):
    """The image's levels (finest first) and what the metadata says, for a group or array."""
    zarr = _zarr()
    fmt = node.metadata.zarr_format
    if isinstance(node, zarr.Array):
        shape = tuple(int(n) for n in node.shape)
        names = getattr(node.metadata, "dimension_names", None)
        if names and all(names):
            axes = [
                {"name": str(n), "type": "space" if str(n).lower() in ("x", "y", "z") else None, "unit": None}
                for n in names
            ]
            if sum(a["type"] == "space" for a in axes) != 3:
                # Names that are not x, y, z: the last three are the volume (NumPy's order).
                axes = [{"name": str(n), "type": "space" if i >= len(names) - 3 else None, "unit": None} for i, n in enumerate(names)]
        else:
            if len(shape) < 3:
                raise _fail(where, f"the Zarr array has {len(shape)} dimension(s) with shape {shape}; a volume needs 3 [z, y, x]")
            axes = [{"name": f"dim_{i}", "type": "space" if i >= len(shape) - 3 else None, "unit": None} for i in range(len(shape))]
        take, order, _, _ = _spatial(axes, shape, where, node.path or "")
        level = _Level(node, 0, node.path or "", take, order, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
        return [level], {"kind": "zarr", "zarr_format": fmt, "ngff": None, "unit": None, "notes": [], "units_problem": None}

    multiscales, version = _multiscales(dict(node.attrs))
    if multiscales is None:
        raise _fail(
            where,
            "is a Zarr group without OME-Zarr multiscales metadata: name the array to open with "
            f"component= ({_contents(node)})",
        )
    if not isinstance(multiscales, list) or not multiscales or not isinstance(multiscales[0], dict):
        raise _fail(where, f"OME-Zarr multiscales metadata must be a non-empty list of objects, got {multiscales!r}")
    ms = multiscales[0]  # the spec: the first is the one to use when a reader picks one
    datasets = ms.get("datasets")
    if not isinstance(datasets, list) or not datasets:
        raise _fail(where, "OME-Zarr multiscales lists no datasets (levels)")
    levels = []
    unit = None
    notes = []
    units_problem = None
    for i, d in enumerate(datasets):
        name = d.get("path") if isinstance(d, dict) else None
        if not isinstance(name, str):
            raise _fail(where, f"OME-Zarr dataset {i} has no path: {d!r}")
        try:
            arr = node[name]
        except KeyError:
            raise _fail(where, f"OME-Zarr level {i} names array {name!r}, which the group does not hold ({_contents(node)})") from None
        if not isinstance(arr, zarr.Array):
            raise _fail(where, f"OME-Zarr level {i} ({name!r}) is a group, not an array")
        shape = tuple(int(n) for n in arr.shape)
        axes = _axes(ms.get("axes"), len(shape), where)
        take, order, zyx, units = _spatial(axes, shape, where, name)
        s1, t1 = _compose(d.get("coordinateTransformations"), len(shape), where, f"level {i} ({name!r})")
        s2, t2 = _compose(ms.get("coordinateTransformations"), len(shape), where, "the multiscale")
        # world = s2 * (s1 * index + t1) + t2
        scale = [s2[a] * s1[a] for a in range(len(shape))]
        shift = [s2[a] * t1[a] + t2[a] for a in range(len(shape))]
        factors, unit, note = _unit_factors(units, where)
        if factors is None:
            factors, units_problem = (1.0, 1.0, 1.0), note
        elif note and i == 0:
            notes.append(note)
        sc = tuple(scale[zyx[a]] * factors[a] for a in range(3))
        tr = tuple(shift[zyx[a]] * factors[a] for a in range(3))
        if not all(s > 0 for s in sc):
            raise _fail(where, f"OME-Zarr level {i} ({name!r}) has a scale {sc} (z, y, x) that is not positive")
        levels.append(_Level(arr, i, name, take, order, sc, tr))
    meta = {"kind": "ome-zarr", "zarr_format": fmt, "ngff": version, "unit": unit, "notes": notes}
    meta["units_problem"] = units_problem
    return levels, meta


def _memory_arg(max_memory):
    """Bytes, or a size such as "2G" (as ``Renderer(max_memory=...)`` and ``--max-memory``)."""
    if max_memory is None:
        return None
    return _lipvol._memory_size(max_memory, "lipvol.open_zarr: max_memory")


def _gib(n: int) -> str:
    return f"{n / 2**30:.3g} GiB" if n >= 2**30 else f"{n / 2**20:.3g} MiB" if n >= 2**20 else f"{n} bytes"


def _choose(levels, level, max_memory, where):
    if level is not None:
        if isinstance(level, bool) or not isinstance(level, (int, np.integer)):
            raise TypeError(f"lipvol.open_zarr: level must be an integer (0 the finest), got {level!r}")
        if not 0 <= level < len(levels):
            raise ValueError(
                f"lipvol.open_zarr: {where} has {len(levels)} level(s) (0 to {len(levels) - 1}); no level {level}"
            )
        chosen = levels[int(level)]
        if max_memory is not None and chosen.nbytes > max_memory:
            raise MemoryError(
                f"lipvol.open_zarr: level {level} of {where} needs {_gib(chosen.nbytes)} for its samples, "
                f"more than max_memory={max_memory} ({_gib(max_memory)})"
            )
        return chosen, f"level {chosen.index} ({chosen.name!r}) of {len(levels)}, as asked"
    if max_memory is None:
        return levels[0], f"level 0 ({levels[0].name!r}) of {len(levels)}, the full resolution"
    for lv in levels:
        if lv.nbytes <= max_memory:
            return lv, (
                f"level {lv.index} ({lv.name!r}) of {len(levels)}: the finest whose samples "
                f"({_gib(lv.nbytes)}) fit max_memory={max_memory}"
            )
    sizes = ", ".join(f"{lv.index}: {_gib(lv.nbytes)}" for lv in levels)
    raise MemoryError(
        f"lipvol.open_zarr: no level of {where} fits max_memory={max_memory} ({_gib(max_memory)}); "
        f"the levels' samples take {sizes}"
    )


def _check_dtype(lv, where):
    dt = np.dtype(lv.array.dtype)
    if dt.kind == "b":
        return
    if dt.fields is not None or dt.subdtype is not None or dt.newbyteorder("=").name not in DTYPES:
        raise _fail(
            where,
            f"level {lv.index} ({lv.name!r}) holds {dt} samples; lipvol reads {', '.join(DTYPES)} (and bool) "
            "and never converts silently: convert explicitly, e.g. "
            "Volume.from_numpy(zarr.open(path)[...].astype(numpy.float32), spacing=..., origin=...)",
        )


def _resolve(store, level=None, max_memory=None, component=None, placed=False):
    """(level, metadata, where): the chosen level of ``store`` and what its metadata says.
    ``placed``: the caller gives spacing and origin, so the metadata's units need not agree."""
    where = _describe(store)
    if component not in (None, ""):
        where = f"{where} (component {component!r})"
    max_memory = _memory_arg(max_memory)
    node = _node(store, component, where)
    image = _parent_image(node, store) if isinstance(node, _zarr().Array) else None
    if image is not None:
        # One level of an OME-Zarr image, opened by its own path: that level, placed by
        # the image's metadata.
        group, name = image
        levels, meta = _levels(group, where)
        own = next(lv.index for lv in levels if lv.name == name)
        if level is not None and level != own:
            raise ValueError(
                f"lipvol.open_zarr: {where} is level {own} of its OME-Zarr image; level={level} "
                "asks for another: open the image (its directory) to choose levels"
            )
        level = own
        meta["notes"] = meta["notes"] + ["opened by the level's own path; placed by its image's multiscales metadata"]
    else:
        levels, meta = _levels(node, where)
    if meta["units_problem"] and not placed:
        raise FileFormatError(meta["units_problem"])
    chosen, why = _choose(levels, level, max_memory, where)
    _check_dtype(chosen, where)
    meta["levels"] = [lv.shape for lv in levels]
    meta["why"] = why
    return chosen, meta, where


def _notes(lv, meta, spacing, origin) -> List[str]:
    fmt = f"Zarr v{meta['zarr_format']}"
    if meta["kind"] == "ome-zarr":
        head = f"OME-Zarr (NGFF {meta['ngff'] or '?'}, {fmt}): {meta['why']}, shape {lv.shape} [z, y, x]"
    else:
        head = f"{fmt} array, shape {lv.shape} [z, y, x]"
    notes = [head] + list(meta["notes"])
    if meta["unit"]:
        notes.append(f"world units: {meta['unit']}")
    if spacing is not None or origin is not None:
        notes.append("spacing/origin given by the caller, not read from the metadata")
    return notes


def open_zarr(
    store,
    *,
    level: Optional[int] = None,
    max_memory: Optional[Union[int, str]] = None,
    component: Optional[str] = None,
    spacing=None,
    origin=None,
    replace_nan=None,
) -> Volume:
    """Reads a Zarr array or an OME-Zarr image (Zarr v2 or v3) into a ``lipvol.Volume``.

    ``store``: a path (a ``.zarr`` directory), a URL or store zarr-python opens, or an open
    ``zarr.Array`` / ``zarr.Group``. ``component``: the array or image group inside it
    (as in ``dask.array.from_zarr``), e.g. ``"0"`` for a bioformats2raw layout.

    OME-Zarr: ``level`` picks a level (0 the finest); without it the finest level whose
    samples fit ``max_memory`` (bytes, or a size such as ``"2G"``), and without that too level 0. Spacing and origin
    are the level's ``coordinateTransformations`` composed with the multiscale's, in the
    axes' unit (``info["notes"]`` names it); ``spacing``/``origin`` (x, y, z) replace them.
    Axes other than z, y, x must have length 1 (they are squeezed).

    A plain array is 3-D ``[z, y, x]`` (leading length-1 axes are squeezed), spacing 1 and
    origin 0 unless given. ``replace_nan`` as in ``Volume.from_numpy``.

    Raises ``FileNotFoundError`` (no such path), ``lipvol.FileFormatError`` (not Zarr,
    unsupported metadata, axes or dtype), ``MemoryError`` (no level fits ``max_memory``),
    ``ValueError``/``TypeError`` (bad arguments).
    """
    lv, meta, where = _resolve(store, level, max_memory, component, spacing is not None and origin is not None)
    sp, org = lv.spacing_origin()
    # Given ones are checked by from_numpy, as there (spacing may be one number).
    sp = sp if spacing is None else spacing
    org = org if origin is None else origin
    data = lv.numpy()
    vol = Volume.from_numpy(data, spacing=sp, origin=org, replace_nan=replace_nan)
    source = os.fspath(store) if isinstance(store, (str, os.PathLike)) else None
    return Volume._with_source(vol, source, meta["kind"], _notes(lv, meta, spacing, origin))
