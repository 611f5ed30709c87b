"""The insight cards' contents: specular lobe plot, the formula with live numbers, and the
directional albedo (the fraction of the light the material reflects, against α).

Both come from :mod:`explorer.insight` (the core's own functions); this module only picks the
inputs (the scene, the probed pixel) and turns the results into page-state values.  They are
computed after a frame has been shown, and skipped while newer frames wait.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ...core.models import REFLECTION_MODELS
from ...core.scene import Scene
from ...core.validation import shown
from .plots import svg_data_url
from .state import StateError

#: The formula's text size in CSS pixels: as large as the card's width allows, within this range
#: (12 px is read from the back row; a formula wider than its card at 12 px scrolls in the card).
FORMULA_PX = (12.0, 20.0)
#: The formula card's content width (CSS px) and the screen's devicePixelRatio until a page
#: has measured them (``card_fit``).
DEFAULT_CARD_FIT = (480, 1.0)
#: A pixel ratio outside this range is drawn as its nearest end (mathtext's dpi 36 … 576).
DPR_RANGE = (0.5, 8.0)


def lobe_updates(scene: Scene) -> dict[str, Any]:
    """The polar lobe plot for the first light that is on (state keys ``lobe_plot``, ``lobe_text``)."""
    from ...insight.lobe import lobe_plot_svg, scene_lobe_curves

    index = next((i for i, light in enumerate(scene.lights) if light.enabled), None)
    if index is None:
        return {"lobe_plot": "", "lobe_text": "no light is on: no specular lobe"}
    try:
        curves = scene_lobe_curves(scene, index)
    except ValueError as exc:
        return {"lobe_plot": "", "lobe_text": str(exc)}
    text = f"light {index + 1}, incidence α = {curves.incidence_deg:.1f}° at the focal point"
    if all(lobe.fwhm_deg is not None for lobe in curves.lobes):
        text += "; width at half maximum: " + ", ".join(
            f"{lobe.title} {lobe.fwhm_deg:.1f}°" for lobe in curves.lobes)
    return {"lobe_plot": svg_data_url(lobe_plot_svg(curves)), "lobe_text": text}


def check_card_fit(value: Any) -> tuple[int, float]:
    """The page's ``card_fit``: [the formula card's content width in CSS pixels, devicePixelRatio].

    >>> check_card_fit([412, 1.25])
    (412, 1.25)
    >>> check_card_fit([412, "2x"])
    Traceback (most recent call last):
    ...
    explorer.web.session.state.StateError: card_fit must be [width, pixel ratio]... got [412, '2x']
    """
    ok = (isinstance(value, (list, tuple)) and len(value) == 2
          and all(not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) for v in value)
          and float(value[0]).is_integer() and 0 <= value[0] <= 100_000 and 0 < value[1] <= 16)
    if not ok:
        raise StateError("card_fit must be [width, pixel ratio]: the formula card's width in CSS "
                         "pixels (a whole number 0 … 100000) and devicePixelRatio (a number > 0, at "
                         f"most 16), got {shown(value)}")
    return int(value[0]), float(value[1])


def formula_px(lines: Sequence[str], width: float) -> float:
    """The text size (CSS px) at which the formula's widest line fills ``width`` CSS pixels,
    rounded down to half a pixel, within :data:`FORMULA_PX` (line widths grow with the size).

    >>> formula_px(["E = E_a"], 4000), formula_px(["E = E_a"], 10)
    (20.0, 12.0)
    """
    from ...insight.mathimage import image_width

    low, high = FORMULA_PX
    fill = low * width / image_width(lines, fontsize=low, dpi=72)    # at 72 dpi: F-pixel text
    return min(max(math.floor(2 * fill) / 2, low), high)


def formula_picture(lines: Sequence[str], fit: tuple[int, float]) -> dict[str, Any]:
    """The formula as a PNG drawn at the size the card shows it × the screen's pixel ratio, and
    the width it is shown at (CSS px: one device pixel per image pixel)."""
    from ...insight.mathimage import formula_data_url, image_width

    width, dpr = fit
    dpr = min(max(dpr, DPR_RANGE[0]), DPR_RANGE[1])
    px, dpi = formula_px(lines, width), round(72 * dpr)
    natural = image_width(lines, fontsize=px, dpi=dpi)
    ratio = int(fit[1]) if float(fit[1]).is_integer() else repr(fit[1])     # as the page writes it
    return {"formula_img": formula_data_url(lines, fmt="png", fontsize=px, dpi=dpi),
            "formula_width": round(natural / dpr, 2), "formula_px": px,
            "formula_fit": f"{width}x{ratio}"}


def formula_updates(scene: Scene, frames: Mapping[str, Any] | None,
                    probe_at: tuple[str, int, int] | None,
                    fit: tuple[int, float] = DEFAULT_CARD_FIT) -> dict[str, Any]:
    """The formula of the current configuration; with a probed pixel, its numbers substituted;
    drawn for the formula card's width and pixel ratio ``fit`` (see :func:`formula_picture`)."""
    from ...insight.formula import formula_lines
    from ...insight.probe import probe

    model = probe_at[0] if probe_at else scene.view.models[0]
    result = None
    if probe_at and frames and model in frames:
        frame = frames[model]
        _, row, col = probe_at
        if row < frame.rgb.shape[0] and col < frame.rgb.shape[1]:
            result = probe(frame, row, col)
    name = REFLECTION_MODELS[model].title
    where = (f"numbers of pixel (row {probe_at[1]}, column {probe_at[2]})" if result is not None
             else "click a pixel to substitute its numbers")
    try:
        lines = formula_lines(scene, model, result)
        text = "\n".join(formula_lines(scene, model, result, notation="text"))
        return {**formula_picture(lines, fit), "formula_text": text, "formula_note": f"{name}; {where}"}
    except ValueError as exc:
        return {"formula_img": "", "formula_text": "", "formula_note": f"formula unavailable: {exc}"}


def albedo_updates(scene: Scene) -> dict[str, Any]:
    """The directional albedo ρ(α) of the first view's model (state keys ``albedo_plot``,
    ``albedo_text``), by quadrature of the core's own E (:mod:`explorer.insight.albedo`)."""
    from ...insight.albedo import albedo_plot_svg, albedo_text, scene_albedo

    try:
        curve = scene_albedo(scene)
    except ValueError as exc:
        return {"albedo_plot": "", "albedo_text": str(exc)}
    name = REFLECTION_MODELS[curve.model].title
    return {"albedo_plot": svg_data_url(albedo_plot_svg(curve)),
            "albedo_text": f"{name}: {albedo_text(curve)}"}


def insight_updates(scene: Scene, frames: Mapping[str, Any] | None,
                    probe_at: tuple[str, int, int] | None,
                    fit: tuple[int, float] = DEFAULT_CARD_FIT) -> dict[str, Any]:
    """The insight cards: lobes, formula (for the card's ``fit``), albedo."""
    return {**lobe_updates(scene), **formula_updates(scene, frames, probe_at, fit), **albedo_updates(scene)}
