"""The insight cards' contents: specular lobe plot, the formula with live numbers, and the
directional albedo (the fraction of the light the material reflects, against α).

Both come from :mod:`explorer.insight` (the core's own functions); this module only picks the
inputs (the scene, the probed pixel) and turns the results into page-state values.  They are
computed after a frame has been shown, and skipped while newer frames wait.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ...core.models import REFLECTION_MODELS
from ...core.scene import Scene
from .plots import svg_data_url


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


def formula_updates(scene: Scene, frames: Mapping[str, Any] | None,
                    probe_at: tuple[str, int, int] | None) -> dict[str, Any]:
    """The formula of the current configuration; with a probed pixel, its numbers substituted."""
    from ...insight.formula import formula_data_url, formula_lines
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
        return {"formula_img": formula_data_url(lines), "formula_text": text,
                "formula_note": f"{name}; {where}"}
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
                    probe_at: tuple[str, int, int] | None) -> dict[str, Any]:
    """The insight cards: lobes, formula, albedo."""
    return {**lobe_updates(scene), **formula_updates(scene, frames, probe_at), **albedo_updates(scene)}
