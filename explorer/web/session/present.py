"""From rendered frames to what the page shows: JPEG data URLs, the |Δ| heat-map, readouts.

The views are plain ``<img>`` elements bound to JPEG data URLs in the trame state — measured on
this machine the lowest-latency way to get a numpy image into the browser (≈ 1 ms to encode a
512² JPEG; PNG is kept for the lossless screenshot export).  Nothing here computes lighting: the
pixels come from :class:`explorer.renderer.render.Frame`, the heat-map from :mod:`explorer.export.compose`.
"""

from __future__ import annotations

import base64
import io
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from PIL import Image

#: JPEG quality of the live views (90: highlights stay crisp, a 512² view is ~30–60 kB).
JPEG_QUALITY = 90
#: Order of the timing stages in the readout.
STAGES = ("raster", "reconstruct", "weights", "shade", "encode", "total")
#: Stages the renderer skips when it can reuse its cache (then their time is 0): "weights" after
#: a change of colours only (k_d, C_d, a light's intensity, …) — the frame is just re-coloured.
CACHED = ("raster", "reconstruct", "weights")


def jpeg_data_url(pixels: np.ndarray, quality: int = JPEG_QUALITY) -> str:
    """(H, W, 3) uint8 → ``data:image/jpeg;base64,…``."""
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(pixels, dtype=np.uint8), "RGB").save(
        buffer, format="JPEG", quality=quality)
    return "data:image/jpeg;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def png_data_url(pixels: np.ndarray) -> str:
    """(H, W, 3) uint8 → ``data:image/png;base64,…`` (small, lossless images: colour bars)."""
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(pixels, dtype=np.uint8), "RGB").save(buffer, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def view_pixels(frame: Any, display: str, mark_clipped: bool) -> np.ndarray:
    """The frame as 8-bit pixels; with a display that clips (clamp, srgb), clipped ("overflowing")
    pixels marked."""
    from ...export.compose import CLIPPED_COLOR
    from ...renderer.frame import CLIPPING_DISPLAYS

    pixels = frame.to_uint8(display=display)
    if mark_clipped and display in CLIPPING_DISPLAYS:
        clipped = np.asarray(frame.clipped, bool)
        if clipped.any():
            pixels = pixels.copy()
            pixels[clipped] = CLIPPED_COLOR
    return pixels


def timing_line(timings: Mapping[str, float]) -> str:
    """``raster 3.1 · reconstruct 4.0 · shade 7.9 · encode 1.2 · total 16.2 ms``; a stage the
    renderer took from its cache (time 0) reads "cached".

    >>> timing_line({"raster": 0.0, "shade": 0.0079, "total": 0.0081})
    'raster cached · shade 7.9 · total 8.1 ms'
    """
    def value(stage: str) -> str:
        t = timings[stage]
        return "cached" if t == 0 and stage in CACHED else f"{t * 1e3:.1f}"

    parts = [f"{stage} {value(stage)}" for stage in STAGES if stage in timings]
    return " · ".join(parts) + " ms"


def diff_view(frames: Mapping[str, Any], image: bool = True) -> dict[str, Any]:
    """The |Phong − Blinn-Phong| heat-map (max over R, G, B, linear units) with its scale (the
    image only with ``image``)."""
    from ...export.compose import difference, heatmap, nice_scale

    a, b = (frames[m] for m in list(frames)[:2])
    d = difference(a.rgb, b.rgb)
    mask = np.asarray(a.mask, bool) | np.asarray(b.mask, bool)
    largest = float(d[mask].max()) if mask.any() else 0.0
    top = nice_scale(largest)
    out = {"diff_scale": top, "diff_max": largest, "diff_bar": colour_bar(top)}
    if image:
        out["img_diff"] = jpeg_data_url(heatmap(d, top, mask))
    return out


_BARS: dict[float, str] = {}


def colour_bar(top: float) -> str:
    """A horizontal strip 0 → ``top`` in the heat-map's colours, as a PNG data URL (cached)."""
    if top not in _BARS:
        from ...export.compose import heatmap

        ramp = np.tile(np.linspace(0.0, top, 256), (12, 1))
        _BARS[top] = png_data_url(heatmap(ramp, top))
    return _BARS[top]


def present(frames: Mapping[str, Any], *, display: str, mark_clipped: bool, show_diff: bool,
            keys: Mapping[str, str], slots: Sequence[str] = (), images: bool = True) -> dict[str, Any]:
    """State updates for one render: an image, a timing line, plan lines and clipped count per view.

    ``images=False``: the page composes the views itself (:mod:`explorer.web.session.tint`) — everything
    but the images (no JPEG is encoded; the |Δ| view's scale and largest value still come).

    ``keys`` maps model → the state suffix of its view (``{"phong": "a", "blinn-phong": "b"}``);
    ``slots``: every view's suffix — those no model uses are emptied.
    """
    first = next(iter(frames.values()))
    out: dict[str, Any] = {"view_w": int(first.rgb.shape[1]), "view_h": int(first.rgb.shape[0])}
    for model, frame in frames.items():
        key = keys[model]
        timings = dict(frame.timings)
        if images:
            t0 = time.perf_counter()
            out[f"img_{key}"] = jpeg_data_url(view_pixels(frame, display, mark_clipped))
            timings["encode"] = time.perf_counter() - t0
        out[f"time_{key}"] = timing_line(timings)
        out[f"plan_{key}"] = list(frame.plan.summary())
        if mark_clipped:          # frame.clipped costs a few ms: only when it is shown
            covered = int(np.count_nonzero(frame.mask))
            out[f"clipped_{key}"] = (f"{int(np.count_nonzero(frame.clipped))} of {covered} "
                                     "covered pixels clipped (some channel > 1)")
    shown = {keys[m] for m in frames}
    for key in [*keys.values(), *slots]:
        if key not in shown:                          # a view the scene does not show
            out.update({f"img_{key}": "", f"time_{key}": "", f"plan_{key}": []})
    if show_diff and len(frames) >= 2:
        out.update(diff_view(frames, images))
    elif images:
        out["img_diff"] = ""
    return out
