"""``lipvol.view``: explore a volume's thresholds live in the browser."""

from __future__ import annotations

import os
import webbrowser
from typing import Optional, Union

from ._lipvol import Renderer, Viewer, Volume, _view


def _in_notebook() -> bool:
    try:
        from IPython import get_ipython  # type: ignore[import-not-found]
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def view(
    volume_or_renderer: Union[Volume, Renderer],
    port: Optional[int] = None,
    open_browser: bool = True,
    *,
    host: str = "127.0.0.1",
    name: Optional[str] = None,
    height: int = 600,
) -> Viewer:
    """Serves the browser viewer for a volume (or a ``Renderer``, reusing its hierarchy).

    The server runs in a background thread of this process, in Rust, without the GIL; the
    call returns at once with a ``Viewer`` (``.url`` with the access token, ``.close()``).
    ``port``: ``None`` picks a free one. In Jupyter the page is shown in an IFrame below
    the cell; elsewhere ``open_browser`` opens the system's browser. ``host``: anything
    but loopback makes the volume reachable from other machines (with the token).
    """
    if isinstance(volume_or_renderer, Renderer):
        renderer = volume_or_renderer
    elif isinstance(volume_or_renderer, Volume):
        renderer = Renderer(volume_or_renderer)
    else:
        raise TypeError(
            "view needs a lipvol.Volume or lipvol.Renderer, got "
            f"{type(volume_or_renderer).__name__}"
        )
    if name is None:
        source = renderer.volume.info.get("source")
        name = os.path.basename(source) if source else "array"
    if port is not None and not (isinstance(port, int) and 0 <= port <= 65535):
        raise ValueError(f"port {port!r} must be an integer from 0 to 65535")
    viewer = _view(renderer, port=port or 0, host=host, name=name)
    if _in_notebook():
        from IPython.display import IFrame, display  # type: ignore[import-not-found]

        display(IFrame(viewer.url, width="100%", height=height))
    elif open_browser:
        webbrowser.open(viewer.url)
    return viewer
