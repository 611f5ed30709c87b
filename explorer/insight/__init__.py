"""Insight panels of the web explorer, independent of any UI: lobe plot, pixel probe, formula.

- :mod:`explorer.insight.lobe`     the specular lobes (r·v)^h and (n·h⃗)^h' in the plane of incidence
- :mod:`explorer.insight.probe`    every term of E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i at a pixel
- :mod:`explorer.insight.formula`  the integrated formula of a configuration, numbers substituted
  (rendered offline by :mod:`explorer.insight.mathimage`)

Everything is computed by the core (:mod:`explorer.core.shading`, :func:`explorer.core.plan`); matplotlib is
imported only when an image is asked for.  The pixel probe is ``explorer.insight.probe.probe``
(not re-exported here, so that ``explorer.insight.probe`` stays the module).
"""

from __future__ import annotations

from .formula import formula_data_url, formula_image, formula_lines
from .lobe import (
    LobeCurves,
    highlight_incidence_deg,
    lobe_curves,
    lobe_plot_png,
    lobe_plot_svg,
    scene_lobe_curves,
)
from .probe import LightProbe, ProbeResult, SampleProbe, probe_point, probe_with_plan, scene_plan

__all__ = ["LightProbe", "LobeCurves", "ProbeResult", "SampleProbe", "formula_data_url", "formula_image",
           "formula_lines", "highlight_incidence_deg", "lobe_curves", "lobe_plot_png", "lobe_plot_svg",
           "probe_point", "probe_with_plan", "scene_lobe_curves", "scene_plan"]
