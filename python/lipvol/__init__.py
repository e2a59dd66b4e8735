"""lipvol: exact iso-surface ray casting of scalar volumes, NumPy in, images out.

>>> import numpy as np, lipvol
>>> z, y, x = np.mgrid[-1:1:64j, -1:1:64j, -1:1:64j]
>>> vol = lipvol.Volume.from_numpy((x*x + y*y + z*z).astype(np.float32))
>>> r = lipvol.Renderer(vol)                 # builds the hierarchy once
>>> res = r.render(0.5, width=256, height=256)
>>> res.image.shape, res.image.dtype
((256, 256, 4), dtype('uint8'))

Volumes are indexed ``array[z, y, x]`` (C order, x fastest), as NRRD files and the CLI
see them. Renders and traces run in Rust on all cores with the GIL released; Ctrl-C
interrupts them. The defaults (image size, camera, method, shading) are the CLI's.
"""

from ._lipvol import (
    COLORMAPS,
    DEFAULT_AZIMUTH,
    DEFAULT_ELEVATION,
    DEFAULT_FOV,
    DEFAULT_IMAGE_SIZE,
    DEFAULT_METHOD,
    DEFAULT_STEP,
    DTYPES,
    EXACT_METHODS,
    MAX_IMAGE_SIDE,
    METHODS,
    Camera,
    FileFormatError,
    Renderer,
    RenderResult,
    Shading,
    Viewer,
    Volume,
    __version__,
    open,
)
from ._chunked import ChunkedRenderer
from ._view import view
from ._zarr import open_zarr

__all__ = [
    "COLORMAPS",
    "Camera",
    "ChunkedRenderer",
    "DEFAULT_AZIMUTH",
    "DEFAULT_ELEVATION",
    "DEFAULT_FOV",
    "DEFAULT_IMAGE_SIZE",
    "DEFAULT_METHOD",
    "DEFAULT_STEP",
    "DTYPES",
    "EXACT_METHODS",
    "FileFormatError",
    "MAX_IMAGE_SIDE",
    "METHODS",
    "RenderResult",
    "Renderer",
    "Shading",
    "Viewer",
    "Volume",
    "__version__",
    "open",
    "open_zarr",
    "view",
]
