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
    def from_numpy(
        array: npt.ArrayLike,
        spacing: Union[float, _Triple, None] = None,
        origin: Optional[_Triple] = None,
        *,
        replace_nan: Optional[float] = None,
    ) -> "Volume":
        """A volume over a 3-D array ``array[z, y, x]``.

        ``spacing`` is ``(sx, sy, sz)`` (or one number for all three; default 1),
        ``origin`` the world position of sample ``[0, 0, 0]`` (default 0).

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
) -> Volume:
    """Reads a volume file: ``.nrrd``/``.nhdr`` (NRRD), ``.nii``/``.nii.gz``/``.hdr``/``.img``
    (NIfTI-1/2), ``.mha``/``.mhd`` (MetaImage), ``.npy`` (a 3-D array ``[z, y, x]``),
    ``.vti`` (VTK ImageData; ``array`` picks a point data array), ``.tif`` (multi-page,
    OME-TIFF, BigTIFF), ``.dcm``; a directory or glob pattern of TIFF slices or DICOM files
    (``series`` picks a SeriesInstanceUID when they hold several); or headerless raw data
    when ``dims=(nx, ny, nz)`` and ``dtype`` are given (with ``endian`` and ``header_skip``). The keywords are the CLI's options:
    ``spacing``/``origin`` override the file's; ``replace_nan`` replaces NaN/Inf samples
    instead of refusing them; ``max_bytes`` limits the sample allocation (default: the
    available memory).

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
    ) -> "Camera":
        """``None`` for any argument means its default.

        Orbit the volume's centre: ``azimuth`` degrees around +z from +x towards +y
        (default ``DEFAULT_AZIMUTH``), ``elevation`` degrees above the xy plane (default
        ``DEFAULT_ELEVATION``), ``distance`` world units from the centre (default: the
        volume fills the view), perspective with vertical field of view ``fov`` degrees
        (default ``DEFAULT_FOV``). Up is +z."""
    @staticmethod
    def orbit_ortho(
        azimuth: Optional[float] = None,
        elevation: Optional[float] = None,
        distance: Optional[float] = None,
        height: Optional[float] = None,
    ) -> "Camera":
        """``orbit`` with an orthographic projection ``height`` world units tall (default:
        frames the volume)."""
    @staticmethod
    def look_at(
        eye: _Triple,
        target: Optional[_Triple] = None,
        up: Optional[_Triple] = None,
        fov: Optional[float] = None,
    ) -> "Camera":
        """A camera at ``eye`` looking at ``target`` (default: the volume's centre) with
        ``up`` (default ``(0, 0, 1)``) giving the roll, perspective with vertical field of
        view ``fov`` degrees."""
    @staticmethod
    def look_at_ortho(
        eye: _Triple,
        target: Optional[_Triple] = None,
        up: Optional[_Triple] = None,
        height: Optional[float] = None,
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
    """Blinn-Phong shading with a headlight. ``base`` is the surface colour (linear RGB,
    0..1); the defaults are the core's (and the CLI's)."""

    def __init__(
        self,
        base: Optional[Sequence[float]] = None,
        ambient: Optional[float] = None,
        diffuse: Optional[float] = None,
        specular: Optional[float] = None,
        shininess: Optional[float] = None,
    ) -> None: ...
    @property
    def base(self) -> Tuple[float, float, float]: ...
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
        """The core's statistics (``rays``, ``hit_rays``, ``samples_per_ray_hit``, ...) and
        timings (``build_once_ms``, ``build_per_iso_ms``, ``render_ms``, ``threads``)."""
    @property
    def iso(self) -> float: ...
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
        """Writes the image as an 8-bit RGBA PNG (the CLI's writer)."""
    def to_pil(self) -> Any:
        """The image as a ``PIL.Image.Image`` (RGBA). Needs Pillow."""

class Renderer:
    """Casts rays through one volume. The constructor builds the threshold-independent
    hierarchy once (GIL released); ``render`` and ``trace`` then work for any iso-value
    and method, from several threads at once. Ctrl-C interrupts them."""

    def __init__(self, volume: Volume) -> None: ...
    @property
    def volume(self) -> Volume: ...
    @property
    def build_seconds(self) -> float:
        """Seconds taken to build the hierarchy."""
    def render(
        self,
        iso: Union[float, str],
        camera: Optional[Camera] = None,
        width: Optional[int] = None,
        height: Optional[int] = None,
        method: Optional[str] = None,
        background: Optional[_Color] = None,
        shading: Union[Shading, Mapping[str, Any], None] = None,
        color: Optional[_Color] = None,
        *,
        step: Optional[float] = None,
        step_histogram: bool = False,
    ) -> RenderResult:
        """Renders the iso-surface ``f(x) = iso``.

        ``camera`` defaults to ``Camera.orbit()``; ``width`` and ``height`` to
        ``DEFAULT_IMAGE_SIZE``; ``method`` to ``DEFAULT_METHOD`` (see ``METHODS``).
        ``background`` (default opaque black) and ``color`` (the surface; overrides
        ``shading.base``) are ``(r, g, b[, a])`` with 0-255 integers or ``"#rrggbb[aa]"``.
        ``step`` is the sampling step of ``march``/``macrocell`` in cells (default
        ``DEFAULT_STEP``); ``step_histogram=True`` also collects ``result.step_histogram``.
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
    ) -> Any:
        """Every crossing of the iso-values (one, or a sequence) along the rays, with an
        exact method: ``(ray, t, iso, direction)``, four arrays sorted by ray then ``t``
        (int64 ray index, float64 distance, int64 index into the iso-values sorted
        ascending, float64 +1 rising above the value / -1 falling below); with
        ``return_stats=True``, that tuple and the statistics. Without ``all_crossings``
        the first hit of any of the values, as for one."""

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
