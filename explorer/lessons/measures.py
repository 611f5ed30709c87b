"""What an image task can measure on a rendered frame: a small, fixed registry.

Every measure reads the frame's linear HDR ``rgb`` (unclamped, as the renderer computed it) on the
pixels the mesh covers inside a region.  Brightness is the luminance
Y = 0.2126·R + 0.7152·G + 0.0722·B (Rec. 709 weights) of those linear values.

============================ ==================================================================
measure                      meaning
============================ ==================================================================
``mean_brightness``          mean Y over the covered pixels of the region
``max_brightness``           largest Y there
``highlight_area``           pixels whose E_s (its luminance) ≥ ``threshold``·(largest E_s)
                             (threshold default 0.9); NaN — "no highlight" — where E_s is 0
                             everywhere (k_s = 0, C_s = 0, the light off …)
``highlight_radius``         √(highlight_area / π): the radius of a disc of that area, pixels
``mean_ambient``             mean Y of the term E_a alone (from the frame's term weights)
``mean_diffuse``             mean Y of E_d alone (all lights, or ``light = i``), ``max_diffuse``
``mean_specular``            mean Y of E_s alone (all lights, or ``light = i``), ``max_specular``
``specular_whiteness``       min/max of the RGB of E_s summed over the region: 1 for a white
                             highlight, 0.34 for gold's C_s (NaN without a highlight)
``clipped_fraction``         share of covered pixels where some channel > 1 (the "overflow")
``coverage``                 share of the region's pixels covered by the mesh
``mean_code``                mean 8-bit code the display sends to the screen (the scene's
                             ``view.display``: clamp, tonemap, srgb, exposure or tonemap-srgb),
                             0 … 255, as the luma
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

The term measures read E = Σ_t W_t·C_t (:meth:`explorer.renderer.frame.Frame.term_weights`): a
task about one term measures that term, which k_a, I or another term cannot fake.  A frame without
term weights (an analytic reference) has the highlight of its whole brightness.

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
    "highlight_area": "highlight area in pixels (E_s ≥ threshold·max E_s)",
    "highlight_radius": "highlight radius in pixels (of a disc with the highlight's area)",
    "clipped_fraction": "share of the object's pixels that overflow (a channel > 1)",
    "coverage": "share of the region covered by the object",
    "mean_code": "mean 8-bit code the display sends to the screen (0 … 255)",
    "mean_displayed": "mean luminance the screen emits (sRGB monitor, relative to white, 0 … 1)",
    "max_error": "largest error against the exact render, in 8-bit levels (sphere and torus)",
    "mean_error": "mean error against the exact render, in 8-bit levels (sphere and torus)",
    "mean_ambient": "mean brightness of the ambient term E_a alone",
    "mean_diffuse": "mean brightness of the diffuse term E_d alone",
    "max_diffuse": "largest brightness of the diffuse term E_d alone",
    "mean_specular": "mean brightness of the specular term E_s alone",
    "max_specular": "largest brightness of the specular term E_s alone",
    "specular_whiteness": "how white the highlight is: min/max of the RGB of E_s (1 = white)",
}
#: Measures of one term of E (from the frame's term weights); E_d and E_s may name a light.
TERM_MEASURES = ("mean_ambient", "mean_diffuse", "max_diffuse", "mean_specular", "max_specular",
                 "specular_whiteness")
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


def term_rows(plan: Any, term: str, light: int | None = None) -> list[int]:
    """The rows of the frame's term weights (in :func:`explorer.core.evaluate.term_colors`'s
    order: E_a, then per active light E_d, E_s) that belong to ``term`` ("E_a", "E_d", "E_s"),
    of every light or of light number ``light``."""
    from ..core.evaluate import term_labels

    return [k for k, (name, i) in enumerate(term_labels(plan))
            if name == term and (light is None or i == light)]


def term_rgb(frame: Any, term: str, light: int | None = None) -> np.ndarray | None:
    """(H, W, 3) one term of E alone, Σ_rows W_t·C_t; None for a frame without term weights."""
    if getattr(frame, "weigher", None) is None:
        return None
    w, c = frame.term_weights()
    rows = term_rows(frame.plan, term, light)
    if not rows:
        return np.zeros((*np.shape(frame.mask), 3))
    return np.tensordot(np.asarray(w[rows], dtype=np.float64), c[rows], axes=(0, 0))


def term_brightness(frame: Any, term: str, light: int | None = None) -> np.ndarray | None:
    """(H, W) luminance of one term of E alone, Y(Σ_rows W_t·C_t); None for a frame without term
    weights."""
    rgb = term_rgb(frame, term, light)
    return None if rgb is None else brightness(rgb)


def _whiteness(frame: Any, region: str, threshold: float, light: int | None = None) -> float:
    """min/max of the RGB of E_s summed over the region's object pixels (NaN: no highlight)."""
    inside = region_mask(region, np.shape(frame.mask)) & np.asarray(frame.mask, bool)
    rgb = term_rgb(frame, "E_s", light)
    if rgb is None or not inside.any():
        return float("nan")
    total = rgb[inside].sum(axis=0)
    return float(total.min() / total.max()) if total.max() > 0 else float("nan")


def _term(term: str, reduce: str) -> Callable[..., float]:
    def value(frame: Any, region: str, threshold: float, light: int | None = None) -> float:
        inside = region_mask(region, np.shape(frame.mask)) & np.asarray(frame.mask, bool)
        y = term_brightness(frame, term, light)
        if y is None or not inside.any():
            return float("nan")
        return float(y[inside].mean() if reduce == "mean" else y[inside].max())
    return value


def _highlight_area(frame: Any, region: str, threshold: float, light: int | None = None) -> float:
    """Pixels whose E_s ≥ threshold·max E_s (the whole brightness for a frame without term
    weights); NaN without a highlight (E_s = 0 there) or without object pixels."""
    inside, y = _pixels(frame, region)
    specular = term_brightness(frame, "E_s", light)
    if specular is not None:
        y = specular
    if not inside.any():
        return float("nan")
    values = y[inside]
    top = values.max()
    if top <= 0:
        return float("nan") if specular is not None else 0.0
    return float(np.count_nonzero(values >= threshold * top))


def _highlight_radius(frame: Any, region: str, threshold: float, light: int | None = None) -> float:
    return float(np.sqrt(_highlight_area(frame, region, threshold, light) / np.pi))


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


_FUNCTIONS: dict[str, Callable[..., float]] = {
    "mean_brightness": _mean, "max_brightness": _max, "highlight_area": _highlight_area,
    "highlight_radius": _highlight_radius, "clipped_fraction": _clipped, "coverage": _coverage,
    "max_error": _max_error, "mean_error": _mean_error, "mean_code": _mean_code,
    "mean_displayed": _mean_displayed,
    "mean_ambient": _term("E_a", "mean"), "mean_diffuse": _term("E_d", "mean"),
    "max_diffuse": _term("E_d", "max"), "mean_specular": _term("E_s", "mean"),
    "max_specular": _term("E_s", "max"), "specular_whiteness": _whiteness,
}


def measure(frame: Any, name: str, region: str = "all", threshold: float = 0.9,
            light: int | None = None) -> float:
    """The named measure of ``frame`` in ``region``; NaN where the region shows no object.

    ``frame`` is an :class:`explorer.renderer.render.Frame` (or anything with ``rgb``, ``mask`` and
    ``clipped`` arrays; the error measures also read its ``scene``, ``model`` and ``window_size``
    and render the exact image of that scene the same size; ``mean_code`` and ``mean_displayed``
    call its ``to_uint8()``, the scene's display).
    """
    if name not in _FUNCTIONS:
        raise ValueError(f"unknown measure {name!r}; allowed: {', '.join(MEASURES)}")
    if name in TERM_MEASURES or name.startswith("highlight_"):
        return _FUNCTIONS[name](frame, region, threshold, light)  # type: ignore[call-arg]
    return _FUNCTIONS[name](frame, region, threshold)
