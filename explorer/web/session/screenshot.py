"""Screenshots for slides: the views side by side at a chosen width, rendered anew for it.

The views on the screen are as large as the window lets them be (a laptop with a lesson open:
a few hundred pixels); a slide wants more.  So the screenshot is not a copy of the views: the
current scene is rendered again by the core with square panels as large as fit the chosen width
(:func:`export_side`, the margins of :func:`explorer.export.compose.layout` growing with the
panels), on the render thread, and composed exactly as ``explorer render`` composes it — the PNG
carries the scene at its panels' size, so ``explorer render shot.png`` gives the same pixels.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ...core.limits import VIEW_SIDE_RANGE
from ...core.scene import Scene
from ...core.validation import shown
from . import files
from .state import StateError

#: ``render(scene, (width, height))`` → model → Frame (on the render thread).
Render = Callable[[Scene, tuple[int, int]], dict[str, Any]]
#: The widths the files card offers (pixels), and the one a screenshot has unless asked.
EXPORT_WIDTHS: tuple[int, ...] = (1280, 1920, 2560, 3840)
DEFAULT_EXPORT_WIDTH = 1920
#: The files card's menu of widths.
EXPORT_ITEMS = [{"title": f"{w} px" + (" (full HD)" if w == 1920 else " (4K)" if w == 3840 else ""),
                 "value": w} for w in EXPORT_WIDTHS]


def check_export_width(value: Any) -> int:
    """The screenshot's width in pixels: one of :data:`EXPORT_WIDTHS`, or None for the default.

    >>> check_export_width(None), check_export_width(2560)
    (1920, 2560)
    >>> check_export_width("wide")
    Traceback (most recent call last):
    ...
    explorer.web.session.state.StateError: screenshot width must be one of 1280, 1920, ... got 'wide'
    """
    if value is None:
        return DEFAULT_EXPORT_WIDTH
    if isinstance(value, bool) or value not in EXPORT_WIDTHS:
        raise StateError(f"screenshot width must be one of {', '.join(map(str, EXPORT_WIDTHS))} "
                         f"pixels, got {shown(value)}")
    return int(value)


def export_side(width: int, n_panels: int) -> int:
    """The panels' side for a side-by-side picture at most ``width`` pixels wide: the largest
    square panel whose :func:`explorer.export.compose.layout` fits, within the core's view sizes
    (:data:`explorer.core.limits.VIEW_SIDE_RANGE`: a wider picture than that allows is narrower).

    >>> export_side(1920, 2), export_side(1920, 3), export_side(1280, 2)
    (916, 614, 611)
    """
    from ...export.compose import layout

    low, high = VIEW_SIDE_RANGE
    side = min(high, width // n_panels)
    while side > low and layout(n_panels, (side, side)).width > width:
        side -= 1
    return side


def screenshot_job(scene: Scene, options: Mapping[str, bool], width: Any,
                   render: Render) -> tuple[Callable[[], bytes], int]:
    """(the job that renders ``scene`` for a screenshot ``width`` pixels wide with ``render(scene,
    size)`` and composes the PNG — for the render thread —, the panels' side).  A width the card
    does not offer raises StateError."""
    width = check_export_width(width)
    diff = bool(options.get("show_diff")) and len(scene.view.models) >= 2
    side = export_side(width, len(scene.view.models) + diff)

    def job() -> bytes:
        return files.screenshot_png(render(scene, (side, side)), show_diff=bool(options.get("show_diff")),
                                    show_clipped=bool(options.get("show_clipped")))
    return job, side


def export_note(png: bytes, side: int) -> str:
    """What the files card says about the last screenshot: its size and its panels'."""
    import struct

    width, height = struct.unpack(">II", png[16:24])          # the PNG's IHDR chunk
    capped = " (the core's largest view)" if side == VIEW_SIDE_RANGE[1] else ""
    return f"last screenshot: {width} × {height} pixels, panels {side} × {side}{capped}, rendered for it"
