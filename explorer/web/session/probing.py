"""The pixel probe of a view: every term of the lecture at one pixel, computed by the core.

A probed spot is kept as fractions of the view's height and width, so that frames of another
size (smaller while something moves, another window) probe the same spot of the picture.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ...core.validation import shown

#: The two view slots of the page, first and second: state suffixes (``img_a``, ``model_b`` …).
VIEW_SLOTS = ("a", "b")


def view_keys(models: Any) -> dict[str, str]:
    """Each shown model → its view slot, in order: ``{"phong": "a", "blinn-phong": "b"}``."""
    return dict(zip(models, VIEW_SLOTS, strict=False))


def probe_spot(models: Any, size: tuple[int, int], view: Any, row: Any,
               col: Any) -> tuple[str, float, float]:
    """(model, row, column) of pixel (row, col) of ``view`` in frames of ``size`` = (width, height)
    showing ``models``, checked (StateError naming what is wrong), as fractions of the frame's
    height and width (the pixel's centre)."""
    from .state import StateError

    slots = {v: m for m, v in view_keys(models).items()}
    if not isinstance(view, str) or view not in slots:
        raise StateError(f"probe view must be one of {', '.join(map(repr, slots))} (the views "
                         f"shown), got {shown(view)}")
    w, h = size
    for name, value, side in (("row", row, h), ("column", col, w)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < side:
            raise StateError(f"probe {name} must be a pixel index in [0, {side - 1}], got {shown(value)}")
    return slots[view], (int(row) + 0.5) / h, (int(col) + 0.5) / w


def pixel_at(frames: Mapping[str, Any], at: tuple[str, float, float]) -> tuple[str, int, int]:
    """The pixel (model, row, column) of ``frames`` at ``at`` = (model, row, column) as fractions.

    >>> import numpy as np, types
    >>> frames = {"phong": types.SimpleNamespace(rgb=np.zeros((400, 200, 3)))}
    >>> pixel_at(frames, ("phong", 100.5 / 200, 60.5 / 100))
    ('phong', 201, 121)
    """
    model, v, u = at
    rows, cols = next(iter(frames.values())).rgb.shape[:2]
    return model, min(int(v * rows + 1e-9), rows - 1), min(int(u * cols + 1e-9), cols - 1)


def probe_view(frames: Mapping[str, Any], model: str, row: int, col: int) -> dict[str, Any] | None:
    """The page's ``probe`` value for pixel (row, col) of ``model``'s frame (None: no such pixel)."""
    from ...insight.probe import probe

    frame = frames.get(model)
    if frame is None or row >= frame.rgb.shape[0] or col >= frame.rgb.shape[1]:
        return None
    view = view_keys(frames)[model]
    result = probe(frame, row, col)
    if result is None:
        return {"view": view, "row": row, "col": col, "background": True, "rows": []}
    out = result.to_dict()
    out.update(view=view, row=row, col=col, background=False,
               rendered=[float(x) for x in frame.rgb[row, col]])
    return out
