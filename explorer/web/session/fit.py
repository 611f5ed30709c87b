"""How large the live views are rendered: the teacher's screen decides, the scene does not.

The page measures the box each view may fill on the first screen (see ``static/explorer.js``:
the width of the views' row shared by the views, the height from the views' top to the bottom of
the window) in *device* pixels (CSS pixels × ``devicePixelRatio``) and sends it as ``view_fit``
= [width, height].  The views are rendered square, as large as fits that box, at most
``view_max`` (the "largest view size" menu) and within the core's limits
(:data:`explorer.core.limits.VIEW_SIDE_RANGE`, 16 … 2048, so that a 4K projector or a HiDPI
laptop fills its views) — so a view is never shown larger than it was rendered.

This is a render option of the page, not part of the scene: scene files and links keep the
scene's own ``view.size`` (what ``explorer render`` uses), a screenshot embeds the size its
pixels have.  One server has one shared state, so *the teacher's* page decides the size (the
server refuses a follower's changes); a follower's page scales the teacher's images down to fit
its own window and never up beyond their pixels.

While a slider or the camera moves, frames are rendered at most :data:`INTERACTIVE_SIDE` a side
and shown scaled to the view's size; once the motion pauses for :data:`REFINE_DELAY` seconds the
view is rendered again at its full size (VTK's interactive and still renders).
"""

from __future__ import annotations

import math
from typing import Any

from ...core.limits import VIEW_SIDE_RANGE
from ...core.validation import shown
from .state import StateError

#: Largest side of a frame rendered while something moves (then shown scaled to the view).
INTERACTIVE_SIDE = 512
#: Seconds without a change before a view rendered smaller is rendered at its full size.
REFINE_DELAY = 0.2
#: The "largest view size" menu: sides in pixels (the last is the core's limit).
MAX_SIDES: tuple[int, ...] = (256, 384, 512, 768, 1024, VIEW_SIDE_RANGE[1])
#: What the menu offers, as the page's items.
MAX_SIDE_ITEMS = [{"title": f"{s} × {s}" + (" (as large as fits)" if s == MAX_SIDES[-1] else ""),
                   "value": s} for s in MAX_SIDES]
#: A measured box larger than this (device pixels) is not a screen.
_MAX_MEASURE = 100_000


def check_fit(value: Any) -> tuple[int, int]:
    """The page's ``view_fit``: [width, height] in device pixels, each a whole number ≥ 0.

    >>> check_fit([700.0, 640])
    (700, 640)
    >>> check_fit("big")
    Traceback (most recent call last):
    ...
    explorer.web.session.state.StateError: view_fit must be [width, height] in pixels, got 'big'
    """
    ok = isinstance(value, (list, tuple)) and len(value) == 2 and all(
        not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
        and float(v).is_integer() and 0 <= v <= _MAX_MEASURE for v in value)
    if not ok:
        raise StateError(f"view_fit must be [width, height] in pixels, got {shown(value)}")
    return int(value[0]), int(value[1])


def check_max_side(value: Any) -> int:
    """The "largest view size" menu's value: one of :data:`MAX_SIDES`."""
    if isinstance(value, bool) or value not in MAX_SIDES:
        raise StateError(f"largest view size must be one of {', '.join(map(str, MAX_SIDES))}, "
                         f"got {shown(value)}")
    return int(value)


def fitted_size(fit: tuple[int, int], max_side: int) -> tuple[int, int]:
    """The square frame size for a box ``fit`` (device pixels), at most ``max_side`` a side and
    within :data:`VIEW_SIDE_RANGE`.

    >>> fitted_size((1490, 1700), 2048), fitted_size((1490, 1700), 1024), fitted_size((3, 2), 1024)
    ((1490, 1490), (1024, 1024), (16, 16))
    """
    low, high = VIEW_SIDE_RANGE
    side = max(low, min(fit[0], fit[1], max_side, high))
    return side, side


def interactive_size(size: tuple[int, int]) -> tuple[int, int]:
    """The size of frames rendered while something moves: ``size`` scaled down to at most
    :data:`INTERACTIVE_SIDE` a side (the aspect kept), or ``size`` itself if it is that small.

    >>> interactive_size((1024, 1024)), interactive_size((1000, 300)), interactive_size((256, 256))
    ((512, 512), (512, 154), (256, 256))
    """
    w, h = size
    scale = INTERACTIVE_SIDE / max(w, h)
    if scale >= 1.0:
        return w, h
    low = VIEW_SIDE_RANGE[0]
    return max(low, round(w * scale)), max(low, round(h * scale))
