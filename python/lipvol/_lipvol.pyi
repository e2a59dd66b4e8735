"""Type stubs for the native module ``lipvol._lipvol`` (re-exported by ``lipvol``)."""

import os
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

DEFAULT_METHOD: str
"""The method used when none is named (``"lipschitz+"``)."""
METHODS: Tuple[str, ...]
"""Names accepted by ``method=``."""
COLORMAPS: Tuple[str, ...]
"""The colormap names of ``Renderer.render(colormap=...)`` (the CLI's ``--colormap``)."""
EXACT_METHODS: Tuple[str, ...]
"""The methods that find exactly the reference's (``dda``'s) first hits; the others sample."""
DEFAULT_STEP: float
"""Default sampling step (cells) of the sampling methods (``march``, ``macrocell``)."""
DEFAULT_FOV: float
"""Default vertical field of view, degrees (the CLI's ``--fov``)."""
DEFAULT_AZIMUTH: float
"""Default orbit azimuth, degrees (the CLI's ``--azimuth``)."""
DEFAULT_ELEVATION: float
"""Default orbit elevation, degrees (the CLI's ``--elevation``)."""
DEFAULT_IMAGE_SIZE: int
"""Default image width and height in pixels (the CLI's ``--size``)."""
MAX_IMAGE_SIDE: int
"""Largest accepted image width or height."""
DTYPES: Tuple[str, ...]
"""The sample types lipvol reads natively (NumPy names)."""

_Triple = Union[Sequence[float], npt.NDArray[Any]]
_Color = Union[str, Sequence[int]]
_Path = Union[str, "os.PathLike[str]"]

class FileFormatError(OSError, ValueError):
    """A volume file lipvol cannot use: broken or truncated contents, an unsupported sample
    type or encoding, the wrong number of dimensions. The message names the file."""

class Volume:
    """A scalar volume: samples in their native type on a regular grid, indexed like a
    C-ordered NumPy array ``a[z, y, x]``. Sample ``(i, j, k)`` lies at world position
    ``origin + (i*sx, j*sy, k*sz)``.

    Make one with :meth:`Volume.from_numpy` or :func:`lipvol.open`.
    """

    @staticmethod
    def _with_source(volume: "Volume", source: Optional[str], format: str, notes: List[str]) -> "Volume": ...
    @staticmethod
    def from_numpy(
        array: npt.ArrayLike,
        spacing: Union[float, _Triple, None] = None,
        origin: Optional[_Triple] = None,
        *,
        affine: Optional[npt.ArrayLike] = None,
        replace_nan: Optional[float] = None,
    ) -> "Volume":
        """A volume over a 3-D array ``array[z, y, x]``.

        ``spacing`` is ``(sx, sy, sz)`` (or one number for all three; default 1),
        ``origin`` the world position of sample ``[0, 0, 0]`` (default 0).

        ``affine`` (4x4 or 3x4, e.g. nibabel's ``img.affine``) places an oblique grid
        instead: world ``(x, y, z, 1) = affine @ (i, j, k, 1)``, ``i`` along the last
        NumPy index; the lengths of its first three columns are the spacing. It cannot be
        given together with ``spacing`` or ``origin``.

        Supported dtypes: uint8, int8, uint16, int16, uint32, int32, float32, float64; any
        other dtype raises ``TypeError`` (lipvol never converts silently). A C-contiguous,
        aligned, native-byte-order array is used in place, without a copy (``zero_copy``);
        any other layout is copied once, keeping the dtype.

        NaN/Inf samples raise ``ValueError`` unless ``replace_nan`` gives a value for them.

        Do not write to a zero-copy array while a render is using it, and make a new
        ``Renderer`` after changing it: the hierarchy describes the samples it was built
        from.
        """
    @property
    def shape(self) -> Tuple[int, int, int]:
        """``(nz, ny, nx)``, the NumPy shape."""
    @property
    def dims(self) -> Tuple[int, int, int]:
        """``(nx, ny, nz)``: samples along x, y, z (NRRD ``sizes`` order, the CLI's)."""
    @property
    def dtype(self) -> np.dtype[Any]:
        """The sample type."""
    @property
    def spacing(self) -> Tuple[float, float, float]:
        """``(sx, sy, sz)``: world distance between neighbouring samples."""
    @property
    def origin(self) -> Tuple[float, float, float]:
        """``(x, y, z)``: world position of sample ``[0, 0, 0]``."""
    @property
    def bounds(self) -> Tuple[Tuple[float, float, float], Tuple[float, float, float]]:
        """``((xmin, ymin, zmin), (xmax, ymax, zmax))``: the world box of the samples."""
    @property
    def value_range(self) -> Tuple[float, float]:
        """``(min, max)`` of the samples (computed on each access)."""
    def histogram(
        self, bins: int = 64
    ) -> Tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        """``(counts, edges)`` of the finite samples, as ``numpy.histogram``."""
    @overload
    def percentile(self, q: float) -> float: ...
    @overload
    def percentile(self, q: Sequence[float]) -> list[float]: ...
    def suggest_iso(self) -> float:
        """The suggested iso-value (what ``iso="auto"`` uses)."""
    def iso_suggestions(self) -> Dict[str, Any]:
        """``valleys``, ``modes``, ``otsu`` and ``auto``, as ``lipvol info`` prints them."""
    @property
    def nbytes(self) -> int:
        """Bytes taken by the samples."""
    @property
    def zero_copy(self) -> bool:
        """True when the volume reads the caller's array in place."""
    @property
    def info(self) -> Dict[str, Any]:
        """``source`` (path or None), ``format`` (``"numpy"``, ``"nrrd"``, ``"nifti"``,
        ``"metaimage"``, ``"npy"``, ``"raw"``), ``notes``, ``comments``, ``frame``
        (``"RAS"``, ``"LPS"`` or None) and ``rescale`` ((slope, intercept) or None)."""
    @property
    def affine(self) -> List[Tuple[float, float, float, float]]:
        """The 4x4 index-to-world affine, row-major: world ``(x, y, z, 1) = A @ (i, j, k, 1)``
        with ``i`` along x (the last NumPy index)."""
    def to_numpy(self) -> npt.NDArray[Any]:
        """The samples ``[z, y, x]`` without copying: the caller's array when ``zero_copy``,
        otherwise a read-only view of lipvol's copy."""

def open(
    path: _Path,
    *,
    format: Optional[str] = None,
    series: Optional[str] = None,
    array: Optional[str] = None,
    spacing: Union[float, _Triple, None] = None,
    origin: Optional[_Triple] = None,
    dims: Optional[Sequence[int]] = None,
    dtype: Union[str, npt.DTypeLike, None] = None,
    endian: Optional[Literal["little", "big"]] = None,
    header_skip: Optional[int] = None,
    replace_nan: Optional[float] = None,
    max_bytes: Optional[int] = None,
    mmap: bool = False,
) -> Volume:
    """Reads a volume file: ``.nrrd``/``.nhdr`` (NRRD), ``.nii``/``.nii.gz``/``.hdr``/``.img``
    (NIfTI-1/2), ``.mha``/``.mhd`` (MetaImage), ``.npy`` (a 3-D array ``[z, y, x]``),
    ``.vti`` (VTK ImageData; ``array`` picks a point data array), ``.tif`` (multi-page,
    OME-TIFF, BigTIFF), ``.dcm``; a directory or glob pattern of TIFF slices or DICOM files
    (``series`` picks a SeriesInstanceUID when they hold several); or headerless raw data
    when ``dims=(nx, ny, nz)`` and ``dtype`` are given (with ``endian`` and ``header_skip``). The keywords are the CLI's options:
    ``spacing``/``origin`` override the file's; ``replace_nan`` replaces NaN/Inf samples
    instead of refusing them; ``max_bytes`` limits the sample allocation (default: the
    available memory). ``mmap=True`` maps the samples instead of reading them (raw,
    ``.npy``, raw-encoded NRRD, uncompressed NIfTI and MetaImage whose samples are in the
    machine's byte order and aligned): the file is not read at open and the samples do not
    count against ``max_bytes``; elsewhere it reads as usual and ``info["notes"]`` says why.
    The file must not be changed while the volume is in use.

    Raises ``FileNotFoundError`` for a missing file, other ``OSError`` subclasses for
    system failures, :class:`FileFormatError` for unusable contents, ``MemoryError`` when
    the data exceeds ``max_bytes``, and ``ValueError`` for bad arguments or NaN samples.
    """

class Camera:
    """Where the eye is, where it looks, and the projection, resolved against the volume
    when rendering (the default framing depends on it). The same conventions as the CLI."""

    @staticmethod
    def orbit(
        azimuth: Optional[float] = None,
        elevation: Optional[float] = None,
        distance: Optional[float] = None,
        fov: Optional[float] = None,
        *,
        view: Optional[Literal["front", "back", "left", "right", "top", "bottom"]] = None,
        up: Optional[_Triple] = None,
        roll: Optional[float] = None,
        zoom: Optional[float] = None,
        margin: Optional[float] = None,
        frame: Optional[Literal["surface", "volume"]] = None,
    ) -> "Camera":
        """``None`` for any argument means its default (the CLI's).

        Orbit the volume's centre: ``azimuth`` degrees around +z from +x towards +y
        (default ``DEFAULT_AZIMUTH``; wrapped into -180..180), ``elevation`` degrees above
        the xy plane, -90..90 (default ``DEFAULT_ELEVATION``), ``distance`` world units from
        the centre (default: the surface's box, or with ``frame="volume"`` the volume's,
        just fits the image less ``margin`` (0.05) on each side, magnified ``zoom``
        times), perspective with vertical field of view ``fov`` degrees (default
        ``DEFAULT_FOV``). ``view`` names a direction instead of the angles (head up);
        ``up`` replaces the up vector (+z); ``roll`` turns the image about the viewing axis
        (degrees, counter-clockwise). Conflicts (``view`` with angles, ``zoom`` with
        ``distance``) raise ValueError."""
    @staticmethod
    def orbit_ortho(
        azimuth: Optional[float] = None,
        elevation: Optional[float] = None,
        distance: Optional[float] = None,
        height: Optional[float] = None,
        *,
        view: Optional[Literal["front", "back", "left", "right", "top", "bottom"]] = None,
        up: Optional[_Triple] = None,
        roll: Optional[float] = None,
        zoom: Optional[float] = None,
        margin: Optional[float] = None,
        frame: Optional[Literal["surface", "volume"]] = None,
    ) -> "Camera":
        """``orbit`` with an orthographic projection ``height`` world units tall (default:
        fits the framed box)."""
    @staticmethod
    def look_at(
        eye: _Triple,
        target: Optional[_Triple] = None,
        up: Optional[_Triple] = None,
        fov: Optional[float] = None,
        *,
        roll: Optional[float] = None,
    ) -> "Camera":
        """A camera at ``eye`` looking at ``target`` (default: the volume's centre) with
        ``up`` (default ``(0, 0, 1)``) giving the roll (``roll`` degrees more about the
        viewing axis), perspective with vertical field of view ``fov`` degrees."""
    @staticmethod
    def look_at_ortho(
        eye: _Triple,
        target: Optional[_Triple] = None,
        up: Optional[_Triple] = None,
        height: Optional[float] = None,
        *,
        roll: Optional[float] = None,
    ) -> "Camera":
        """``look_at`` with an orthographic projection ``height`` world units tall
        (default: frames the volume)."""
    @property
    def kind(self) -> Literal["orbit", "look_at"]: ...
    @property
    def projection(self) -> Literal["perspective", "orthographic"]: ...
    def resolve_for(
        self,
        volume: Volume,
        width: Optional[int] = None,
        height: Optional[int] = None,
        *,
        iso: Optional[float] = None,
    ) -> Dict[str, Any]:
        """``eye``, ``forward``, ``right``, ``up`` and ``fov`` or ``height`` for ``volume``
        (an orbit without a distance frames the surface at ``iso``, else the volume)."""
    def rays(
        self,
        volume: Volume,
        width: Optional[int] = None,
        height: Optional[int] = None,
        *,
        iso: Optional[float] = None,
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The primary rays of a ``width`` x ``height`` image of ``volume``, row-major
        (row 0 at the top): ``(origins, directions)``, each ``(height * width, 3)``."""
    def __eq__(self, other: object) -> bool: ...

class Shading:
    """Blinn-Phong shading with a headlight. ``color`` is the surface colour in the one
    colour convention (0-255 components, ``"#rrggbb"``, a CSS name, as ``render(color=)``
    and the CLI's ``--color``); ``base``, its old spelling as linear 0..1 floats, still
    works with a DeprecationWarning. The defaults are the core's (and the CLI's)."""

    def __init__(
        self,
        base: Optional[Sequence[float]] = None,
        ambient: Optional[float] = None,
        diffuse: Optional[float] = None,
        specular: Optional[float] = None,
        shininess: Optional[float] = None,
        *,
        color: Optional[_Color] = None,
    ) -> None: ...
    @property
    def color(self) -> Tuple[int, int, int]:
        """The surface colour, 0-255."""
    @property
    def base(self) -> Tuple[float, float, float]:
        """The surface colour as linear 0..1 channels (what the shading formula uses)."""
    @property
    def ambient(self) -> float: ...
    @property
    def diffuse(self) -> float: ...
    @property
    def specular(self) -> float: ...
    @property
    def shininess(self) -> float: ...
    def __eq__(self, other: object) -> bool: ...

class RenderResult:
    """One rendered image. Shows inline in Jupyter (``_repr_png_``)."""

    @property
    def image(self) -> npt.NDArray[np.uint8]:
        """H x W x 4 RGBA, row 0 at the top."""
    @property
    def depth(self) -> npt.NDArray[np.float32]:
        """H x W world distance from the eye (or image plane) to the hit; ``inf`` where the
        ray found no surface."""
    @property
    def work(self) -> npt.NDArray[np.uint32]:
        """H x W field samples taken per pixel."""
    @property
    def stats(self) -> Dict[str, Any]:
        """The core's statistics (``rays``, ``hit_rays``, ``culled_rays``: the primary rays
        frame culling proved to meet no surface, never traversed; ``samples_per_ray_hit``, ...) and
        timings (``build_once_ms``, ``build_per_iso_ms``, ``render_ms``, ``threads``)."""
    @property
    def iso(self) -> float: ...
    @property
    def isos(self) -> List[float]:
        """Every surface's iso-value, in the order given."""
    @property
    def method(self) -> str: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def step_histogram(self) -> Optional[Tuple[npt.NDArray[np.float64], npt.NDArray[np.uint64]]]:
        """``(edges, counts)``: step lengths (cells) of every ray in logarithmic bins, when
        rendered with ``step_histogram=True``; otherwise None."""
    @property
    def interval(self) -> Tuple[float, float]:
        """``time.perf_counter()`` readings taken inside the native render (GIL released)
        when its work began and ended."""
    def _repr_png_(self) -> bytes:
        """The image as PNG bytes."""
    def save(self, path: _Path) -> None:
        """Writes the image in the format the extension names (the CLI's writer, atomic):
        ``.png`` (8-bit RGBA) or ``.jpg``/``.jpeg`` (RGB, quality 90, alpha dropped);
        another extension raises ValueError before anything is written."""
    def to_pil(self) -> Any:
        """The image as a ``PIL.Image.Image`` (RGBA). Needs Pillow."""

class Renderer:
    """Casts rays through one volume. The constructor builds the threshold-independent
    hierarchy once (GIL released); ``render`` and ``trace`` then work for any iso-value
    and method, from several threads at once. Ctrl-C interrupts them.

    ``index``: a saved hierarchy (``Renderer.save_index`` or ``lipvol index VOLUME -o
    FILE``) loaded instead of building one; a file that is damaged or was built from other
    samples raises :class:`FileFormatError` naming it.

    ``max_memory``: the most memory this renderer may hold, in bytes or as a size such as
    ``"512M"`` or ``"4G"`` (the CLI's ``--max-memory``). The samples (unless mapped with
    ``open(..., mmap=True)``), the hierarchy's build and each render's image buffers are
    checked against it before they are allocated; a threshold's own structures
    (``distance``'s map, ``levoy``'s occupancy bits, the leap maps) once built, before any
    ray; a ``trace``'s distances and any float64 copy of its rays; and every frame and
    screenshot of ``lipvol.view(renderer)``. :class:`MemoryError` (for the viewer, a
    refused request) says what does not fit; the cache of per-threshold leap maps gets what
    a 512 x 512 render leaves."""

    def __init__(
        self,
        volume: Volume,
        index: Optional[_Path] = None,
        *,
        max_memory: Optional[Union[int, str]] = None,
    ) -> None: ...
    def save_index(self, path: _Path) -> None:
        """Writes the hierarchy to ``path`` (atomically), for ``Renderer(volume, index=path)``
        and the CLI's ``--index``."""
    @property
    def volume(self) -> Volume: ...
    @property
    def build_seconds(self) -> float:
        """Seconds taken to build the hierarchy."""
    def render(
        self,
        iso: Union[float, str, None] = None,
        camera: Optional[Camera] = None,
        width: Optional[int] = None,
        height: Optional[int] = None,
        method: Optional[str] = None,
        background: Optional[_Color] = None,
        shading: Union[Shading, Mapping[str, Any], None] = None,
        color: Optional[_Color] = None,
        *,
        surfaces: Optional[Sequence[Union[float, str, Tuple[Any, ...], Mapping[str, Any]]]] = None,
        light: Union[Sequence[float], Mapping[str, Sequence[float]], None] = None,
        shadows: bool = False,
        ao: Union[int, Tuple[int, float], None] = None,
        spp: Optional[int] = None,
        clip_planes: Optional[Sequence[Sequence[float]]] = None,
        clip_box: Optional[Sequence[float]] = None,
        caps: Union[bool, Literal["above", "below"], None] = None,
        color_by: Union[Literal["value", "gradient"], Volume, None] = None,
        colormap: Optional[str] = None,
        color_range: Optional[Tuple[float, float]] = None,
        colorbar: bool = False,
        step: Optional[float] = None,
        step_histogram: bool = False,
        culling: bool = True,
        threads: Optional[int] = None,
    ) -> RenderResult:
        """Renders the iso-surface ``f(x) = iso``, or several ``surfaces``.

        The integrator and clip/colour options are the CLI's ``--surface``, ``--light``,
        ``--shadows``, ``--ao``, ``--spp``, ``--clip-plane``, ``--clip-box``, ``--caps``,
        ``--color-by``, ``--colormap``, ``--color-range``, ``--colorbar``: ``surfaces`` is
        a list of iso-values, ``(iso, color, opacity)`` tuples or dicts with those keys;
        ``light`` a direction ``(x, y, z)`` or ``{"point": (x, y, z)}``; ``ao`` ``N`` or
        ``(N, radius)``; ``clip_planes`` a list of ``(nx, ny, nz, d)`` keeping
        ``n . x <= d``; ``clip_box`` ``(x0, y0, z0, x1, y1, z1)``; ``caps`` ``True``,
        ``"above"`` or ``"below"``; ``color_by`` ``"value"``, ``"gradient"`` or a
        ``Volume`` on the same grid; ``colormap`` one of ``COLORMAPS``.

        ``camera`` defaults to ``Camera.orbit()``; ``width`` and ``height`` to
        ``DEFAULT_IMAGE_SIZE``; ``method`` to ``DEFAULT_METHOD`` (see ``METHODS``).
        ``background`` (default opaque black) and ``color`` (the surface; overrides
        ``shading.color``) are ``(r, g, b[, a])`` with 0-255 integers, ``"#rrggbb[aa]"``,
        ``"r,g,b"`` or a CSS colour name (``"white"``).
        ``step`` is the sampling step of ``march``/``macrocell`` in cells (default
        ``DEFAULT_STEP``); ``step_histogram=True`` also collects ``result.step_histogram``.
        ``culling=False`` traces every primary ray over its whole interval (no frame
        culling; the CLI's ``--culling off``): the same image, only the work differs.
        ``threads=N`` renders on a pool of N workers built for the call (default: all
        cores).
        """
    @overload
    def trace(
        self,
        origins: npt.ArrayLike,
        directions: npt.ArrayLike,
        iso: Union[float, str, Sequence[float]],
        method: Optional[str] = None,
        *,
        step: Optional[float] = None,
        return_stats: Literal[False] = False,
        all_crossings: Literal[False] = False,
        clip_planes: Optional[Sequence[Sequence[float]]] = None,
        clip_box: Optional[Sequence[float]] = None,
        culling: bool = True,
        threads: Optional[int] = None,
    ) -> npt.NDArray[np.float64]: ...
    @overload
    def trace(
        self,
        origins: npt.ArrayLike,
        directions: npt.ArrayLike,
        iso: Union[float, str, Sequence[float]],
        method: Optional[str] = None,
        *,
        step: Optional[float] = None,
        return_stats: Literal[True],
        all_crossings: Literal[False] = False,
        clip_planes: Optional[Sequence[Sequence[float]]] = None,
        clip_box: Optional[Sequence[float]] = None,
        culling: bool = True,
        threads: Optional[int] = None,
    ) -> Tuple[npt.NDArray[np.float64], Dict[str, Any]]: ...
    @overload
    def trace(
        self,
        origins: npt.ArrayLike,
        directions: npt.ArrayLike,
        iso: Union[float, str, Sequence[float]],
        method: Optional[str] = None,
        *,
        step: Optional[float] = None,
        return_stats: bool = False,
        all_crossings: Literal[True],
        clip_planes: Optional[Sequence[Sequence[float]]] = None,
        clip_box: Optional[Sequence[float]] = None,
        culling: bool = True,
        threads: Optional[int] = None,
    ) -> Any:
        """Every crossing of the iso-values (one, or a sequence) along the rays, with an
        exact method: ``(ray, t, iso, direction)``, four arrays sorted by ray then ``t``
        (int64 ray index, float64 distance, int64 index into the iso-values sorted
        ascending, float64 +1 rising above the value / -1 falling below); with
        ``return_stats=True``, that tuple and the statistics. Without ``all_crossings``
        the first hit of any of the values, as for one. ``culling=False`` traces every
        ray over its whole interval (the CLI's ``--culling off``): the same results, only
        the work differs."""

class Viewer:
    """A running browser viewer (see ``lipvol.view``)."""

    @property
    def url(self) -> str:
        """The page's address, with the access token."""
    @property
    def running(self) -> bool:
        """Whether the server still runs."""
    def close(self) -> None:
        """Stops the server; safe to call twice."""
    def __enter__(self) -> "Viewer": ...
    def __exit__(self, *args: Any) -> None: ...

def _view(renderer: Renderer, port: int = 0, host: str = "127.0.0.1", name: str = "volume") -> Viewer: ...

# lipvol.dask's native half (private: use lipvol.dask.render).
class _Block:
    def __init__(
        self,
        volume: Volume,
        dims: Tuple[int, int, int],
        spacing: Tuple[float, float, float],
        origin: Tuple[float, float, float],
        stored_lo: Tuple[int, int, int],
        lo: Tuple[int, int, int],
        hi: Tuple[int, int, int],
    ) -> None: ...
    @property
    def build_seconds(self) -> float: ...
    @property
    def memory_bytes(self) -> int: ...
    def surface_cells(self, iso: float) -> Optional[Tuple[Tuple[int, int, int], Tuple[int, int, int]]]: ...
    def surface_ranges(self) -> "_SurfaceRanges": ...
    def render(
        self,
        view: Dict[str, Any],
        width: int,
        height: int,
        iso: float,
        shade: bool = True,
        skip: Optional[npt.NDArray[np.bool_]] = None,
    ) -> Dict[str, Any]: ...
    def shade(
        self,
        view: Dict[str, Any],
        width: int,
        height: int,
        pixels: npt.NDArray[np.int64],
        ts: npt.NDArray[np.float64],
    ) -> npt.NDArray[np.uint8]: ...
    def footprint(self, view: Dict[str, Any], width: int, height: int) -> Tuple[int, int, int, int]: ...
    def crossings(
        self,
        view: Dict[str, Any],
        width: int,
        height: int,
        pixels: npt.NDArray[np.int64],
        isos: Sequence[float],
        styles: Sequence[Tuple[float, Tuple[float, float, float]]],
        given: Optional[
            Tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_], npt.NDArray[np.float64]]
        ] = None,
    ) -> Dict[str, Any]: ...

def _camera_frames_surface(camera: Optional[Camera] = None) -> bool: ...
def _dask_view(
    camera: Optional[Camera],
    dims: Tuple[int, int, int],
    spacing: Tuple[float, float, float],
    origin: Tuple[float, float, float],
    width: int,
    height: int,
    shading: Any = None,
    color: Any = None,
    background: Any = None,
    surface: Optional[Tuple[Tuple[int, int, int], Tuple[int, int, int]]] = None,
    iso: float = 0.0,
) -> Dict[str, Any]: ...
def _dask_styles(
    surfaces: Any, shading: Any = None, color: Any = None
) -> Tuple[bool, List[Tuple[float, float, Tuple[float, float, float]]], List[float]]: ...
def _composite(
    counts: npt.NDArray[np.uint32],
    iso: npt.NDArray[np.uint8],
    rgb: npt.NDArray[np.float64],
    t: npt.NDArray[np.float64],
    opacities: Sequence[float],
    background: Tuple[int, int, int, int],
) -> Tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32]]: ...
def _render_result(
    image: npt.NDArray[np.uint8],
    depth: npt.NDArray[np.float32],
    work: npt.NDArray[np.uint32],
    stats: Dict[str, Any],
    iso: float,
    method: str,
    width: int,
    height: int,
    interval: Tuple[float, float],
    isos: Optional[Sequence[float]] = None,
) -> RenderResult: ...

# lipvol.ChunkedRenderer's native half (private): a block's plan before its samples are read.
def _block_memory(
    stored_dims: Tuple[int, int, int], dtype: str, lo: Tuple[int, int, int], hi: Tuple[int, int, int]
) -> Tuple[int, int, int]:
    """``(held, peak, ranges)`` bytes of a block storing ``stored_dims`` samples (x, y, z)
    of ``dtype`` and owning cells ``lo..hi``: ``_Block.memory_bytes`` once built, the most
    its build holds, and its ``_SurfaceRanges``."""
def _block_entry_bounds(
    view: Dict[str, Any],
    dims: Tuple[int, int, int],
    spacing: Tuple[float, float, float],
    origin: Tuple[float, float, float],
    lo: Tuple[int, int, int],
    hi: Tuple[int, int, int],
    width: int,
    height: int,
) -> Optional[Tuple[int, int, int, int, npt.NDArray[np.float64]]]: ...
def _block_near(
    view: Dict[str, Any],
    dims: Tuple[int, int, int],
    spacing: Tuple[float, float, float],
    origin: Tuple[float, float, float],
    lo: Tuple[int, int, int],
    hi: Tuple[int, int, int],
) -> float: ...
def _block_footprint(
    view: Dict[str, Any],
    dims: Tuple[int, int, int],
    spacing: Tuple[float, float, float],
    origin: Tuple[float, float, float],
    lo: Tuple[int, int, int],
    hi: Tuple[int, int, int],
    width: int,
    height: int,
) -> Optional[Tuple[int, int, int, int]]:
    """``(x0, y0, w, h)``: the pixels ``_Block.render`` covers for the cell box ``lo..hi``
    (None: off the image)."""

class _SurfaceRanges:
    """A block's partial node ranges (``_Block.surface_ranges()``), kept after the block."""

    def surface_cells(self, iso: float) -> Optional[Tuple[Tuple[int, int, int], Tuple[int, int, int]]]: ...
    @property
    def memory_bytes(self) -> int: ...
