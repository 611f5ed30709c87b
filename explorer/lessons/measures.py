"""What an image task can measure on a rendered frame: a small, fixed registry.

Every measure reads the frame's linear HDR ``rgb`` (unclamped, as the renderer computed it) on the
pixels the mesh covers inside a region.  Brightness is the luminance
Y = 0.2126·R + 0.7152·G + 0.0722·B (Rec. 709 weights) of those linear values.

============================ ==================================================================
measure                      meaning
============================ ==================================================================
``mean_brightness``          mean Y over the covered pixels of the region
``max_brightness``           largest Y there
``highlight_area``           pixels whose Y ≥ ``threshold``·(largest Y) (threshold default 0.9)
``highlight_radius``         √(highlight_area / π): the radius of a disc of that area, pixels
``clipped_fraction``         share of covered pixels where some channel > 1 (the "overflow")
``coverage``                 share of the region's pixels covered by the mesh
``mean_code``                mean 8-bit code the display sends to the screen (the scene's
                             ``view.display``: clamp, tonemap or srgb), 0 … 255, as the luma
                             0.2126·R' + 0.7152·G' + 0.0722·B' of the codes
``mean_displayed``           mean luminance the screen emits there, relative to its white, 0 … 1:
                             each code decoded as a monitor that follows sRGB does (≈ code^2.2),
                             then Y — what the student sees, where ``mean_brightness`` is what the
                             core computed
``max_error``                largest error against the exact (analytic) render of the same
                             scene, in 8-bit levels: |ΔE| = (|ΔR| + |ΔG| + |ΔB|)/3 × 255, over
                             the pixels both cover (sphere and torus only; NaN for other meshes)
``mean_error``               the mean of that error
============================ ==================================================================

Regions: ``all``, ``left_half``, ``right_half``, ``top_half``, ``bottom_half`` and ``center``
(the middle half of the width and of the height).  Pixel counts depend on the frame size: compare
them with ``compare = "ratio"`` (to the step's start) or ``"relative_to"`` (another region/model).

With the "srgb" display the screen emits what the core computed (``mean_displayed`` ≈
``mean_brightness`` below 1); with "clamp" it emits about E^2.2: E ≈ 0.28 is code 71, 6 % of white.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])

REGIONS: dict[str, str] = {
    "all": "the whole image",
    "left_half": "the left half of the image",
    "right_half": "the right half of the image",
    "top_half": "the top half of the image",
    "bottom_half": "the bottom half of the image",
    "center": "the middle of the image (half its width and height)",
}

MEASURES: dict[str, str] = {
    "mean_brightness": "mean brightness (luminance) of the object",
    "max_brightness": "largest brightness on the object",
    "highlight_area": "highlight area in pixels (brightness ≥ threshold·max)",
    "highlight_radius": "highlight radius in pixels (of a disc with the highlight's area)",
    "clipped_fraction": "share of the object's pixels that overflow (a channel > 1)",
    "coverage": "share of the region covered by the object",
    "mean_code": "mean 8-bit code the display sends to the screen (0 … 255)",
    "mean_displayed": "mean luminance the screen emits (sRGB monitor, relative to white, 0 … 1)",
    "max_error": "largest error against the exact render, in 8-bit levels (sphere and torus)",
    "mean_error": "mean error against the exact render, in 8-bit levels (sphere and torus)",
}
#: Measures that need the exact reference render (:mod:`explorer.renderer.reference`).
REFERENCE_MEASURES = ("max_error", "mean_error")


def region_mask(name: str, shape: tuple[int, int]) -> np.ndarray:
    """Boolean (H, W) mask of a named region.

    >>> region_mask("left_half", (2, 4)).astype(int).tolist()
    [[1, 1, 0, 0], [1, 1, 0, 0]]
    """
    if name not in REGIONS:
        raise ValueError(f"unknown region {name!r}; allowed: {', '.join(REGIONS)}")
    h, w = shape
    rows = np.arange(h)[:, None] + 0.5
    cols = np.arange(w)[None, :] + 0.5
    if name == "all":
        m = np.ones((h, w), bool)
    elif name == "left_half":
        m = np.broadcast_to(cols < w / 2, (h, w))
    elif name == "right_half":
        m = np.broadcast_to(cols > w / 2, (h, w))
    elif name == "top_half":
        m = np.broadcast_to(rows < h / 2, (h, w))
    elif name == "bottom_half":
        m = np.broadcast_to(rows > h / 2, (h, w))
    else:
        m = (np.abs(rows - h / 2) < h / 4) & (np.abs(cols - w / 2) < w / 4)
    return np.array(m, bool)


def brightness(rgb: np.ndarray) -> np.ndarray:
    """Y = 0.2126·R + 0.7152·G + 0.0722·B per pixel (linear values)."""
    return np.asarray(rgb, dtype=np.float64) @ LUMINANCE


def _pixels(frame: Any, region: str) -> tuple[np.ndarray, np.ndarray]:
    mask = np.asarray(frame.mask, bool)
    inside = region_mask(region, mask.shape) & mask
    return inside, brightness(frame.rgb)


def _mean(frame: Any, region: str, threshold: float) -> float:
    inside, y = _pixels(frame, region)
    return float(y[inside].mean()) if inside.any() else float("nan")


def _max(frame: Any, region: str, threshold: float) -> float:
    inside, y = _pixels(frame, region)
    return float(y[inside].max()) if inside.any() else float("nan")


def _highlight_area(frame: Any, region: str, threshold: float) -> float:
    inside, y = _pixels(frame, region)
    if not inside.any():
        return float("nan")
    values = y[inside]
    top = values.max()
    return float(np.count_nonzero(values >= threshold * top)) if top > 0 else 0.0


def _highlight_radius(frame: Any, region: str, threshold: float) -> float:
    return float(np.sqrt(_highlight_area(frame, region, threshold) / np.pi))


def _clipped(frame: Any, region: str, threshold: float) -> float:
    inside, _ = _pixels(frame, region)
    if not inside.any():
        return float("nan")
    return float(np.asarray(frame.clipped, bool)[inside].mean())


def _coverage(frame: Any, region: str, threshold: float) -> float:
    mask = np.asarray(frame.mask, bool)
    return float(mask[region_mask(region, mask.shape)].mean())


def _codes(frame: Any, region: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(covered pixels of the region, the (H, W, 3) codes of the frame's own display) or None."""
    inside = region_mask(region, np.shape(frame.mask)) & np.asarray(frame.mask, bool)
    if not inside.any():
        return None
    return inside, np.asarray(frame.to_uint8(), dtype=np.float64)


def _mean_code(frame: Any, region: str, threshold: float) -> float:
    got = _codes(frame, region)
    if got is None:
        return float("nan")
    inside, codes = got
    return float((codes[inside] @ LUMINANCE).mean())


def _mean_displayed(frame: Any, region: str, threshold: float) -> float:
    from ..renderer.frame import srgb_decode

    got = _codes(frame, region)
    if got is None:
        return float("nan")
    inside, codes = got
    return float((srgb_decode(codes[inside] / 255.0) @ LUMINANCE).mean())


def has_reference(scene: Any) -> bool:
    """True if the exact render exists for ``scene``'s mesh (the built-in sphere and torus)."""
    from ..renderer.reference import analytic_surface

    try:
        analytic_surface(scene.mesh)
    except ValueError:
        return False
    return True


def _error(frame: Any, region: str) -> np.ndarray:
    """|ΔE| in 8-bit levels against the exact render, on the region's pixels both frames cover."""
    from ..renderer.compare import LEVELS, error_image
    from ..renderer.reference import reference

    if not has_reference(frame.scene):
        return np.empty(0)
    exact = reference(frame.scene, frame.model, frame.window_size)
    both = np.asarray(frame.mask, bool) & np.asarray(exact.mask, bool)
    inside = region_mask(region, both.shape) & both
    return error_image(frame.rgb, exact.rgb, inside)[inside] * LEVELS


def _max_error(frame: Any, region: str, threshold: float) -> float:
    e = _error(frame, region)
    return float(e.max()) if e.size else float("nan")


def _mean_error(frame: Any, region: str, threshold: float) -> float:
    e = _error(frame, region)
    return float(e.mean()) if e.size else float("nan")


_FUNCTIONS: dict[str, Callable[[Any, str, float], float]] = {
    "mean_brightness": _mean, "max_brightness": _max, "highlight_area": _highlight_area,
    "highlight_radius": _highlight_radius, "clipped_fraction": _clipped, "coverage": _coverage,
    "max_error": _max_error, "mean_error": _mean_error, "mean_code": _mean_code,
    "mean_displayed": _mean_displayed,
}


def measure(frame: Any, name: str, region: str = "all", threshold: float = 0.9) -> float:
    """The named measure of ``frame`` in ``region``; NaN where the region shows no object.

    ``frame`` is an :class:`explorer.renderer.render.Frame` (or anything with ``rgb``, ``mask`` and
    ``clipped`` arrays; the error measures also read its ``scene``, ``model`` and ``window_size``
    and render the exact image of that scene the same size; ``mean_code`` and ``mean_displayed``
    call its ``to_uint8()``, the scene's display).
    """
    if name not in _FUNCTIONS:
        raise ValueError(f"unknown measure {name!r}; allowed: {', '.join(MEASURES)}")
    return _FUNCTIONS[name](frame, region, threshold)
