"""The integrated formula of the current configuration, in the lecture's notation, numbers substituted.

    E = E_a + Σ_i (E_d,i + E_s,i)/(c1 + c2·d_i + c3·d_i²)

with E_a = I_a·C_d·k_a, E_d,i = I_i·C_d·k_d·cos α_i and E_s,i = I_i·C_s·k_s·(r_i·v)^h (Phong) or
I_i·C_s·k_s·(n·h⃗_i)^h (Blinn-Phong), k_s replaced by W(α_i) with Fresnel.  Only the terms
:func:`explorer.core.plan` keeps are written (k_s = 0 → no E_s, a light switched off → not in the sum,
attenuation (1, 0, 0) → no denominator …).  With a probe result the per-pixel values (n·l_i = 0.83,
d_i, f_att,i …) are substituted too.

:func:`formula_lines` gives matplotlib mathtext strings (``$…$`` segments; a subset of LaTeX) or
plain text made from the same strings; :func:`formula_image` (from :mod:`explorer.insight.mathimage`)
renders them offline with matplotlib's mathtext (no LaTeX, no network) to SVG or PNG,
:func:`formula_data_url` as a data URL.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..core.lights import AmbientLight, check_lights
from ..core.material import Material
from ..core.plan import ShadingPlan, plan
from ..core.scene import Scene
from ..core.shading import ambient, attenuation
from .mathimage import FORMATS, formula_data_url, formula_image
from .probe import ProbeResult, SampleProbe, scene_plan

__all__ = ["FORMATS", "NOTATIONS", "formula_data_url", "formula_image", "formula_lines", "num", "rgb",
           "to_text"]

NOTATIONS = ("mathtext", "text")


def formula_lines(source: Scene | ShadingPlan | tuple[Any, ...], model: str | None = None,
                  probe_result: ProbeResult | None = None, *, notation: str = "mathtext") -> list[str]:
    """The formula of ``source`` (a Scene, a ShadingPlan, or (material, lights[, ambient])) as lines.

    ``model`` defaults to the scene's first view model (or the plan's).  ``notation="text"`` gives
    plain text (E = E_a + Σ …) instead of mathtext.

    >>> import explorer as ex
    >>> scene = ex.Scene(material=ex.Material(ks=0.0), lights=(ex.DirectionalLight(),))
    >>> formula_lines(scene, "phong", notation="text")[:2]
    ['E = E_a + E_d,1', 'E_a = I_a C_d k_a = 1·(0.8, 0.4, 0.2)·0.1 = (0.08, 0.04, 0.02)']
    """
    if notation not in NOTATIONS:
        raise ValueError(f"notation must be one of {NOTATIONS!r}, got {notation!r}")
    p, base_h = _plan_of(source, model)
    if probe_result is not None:
        if not isinstance(probe_result, ProbeResult):
            raise ValueError(f"probe_result must be a ProbeResult or None, got {probe_result!r}")
        if probe_result.model != p.model or len(probe_result.sample.lights) != len(p.lights):
            raise ValueError("probe_result was computed for another configuration "
                             f"(model {probe_result.model!r}, {len(probe_result.sample.lights)} lights)")
    lines = _math_lines(p, base_h, probe_result)
    return lines if notation == "mathtext" else [to_text(s) for s in lines]


def _plan_of(source: Any, model: str | None) -> tuple[ShadingPlan, float | None]:
    """The plan, and the material's own h when the plan's exponent is Blinn's matched h'."""
    if isinstance(source, ShadingPlan):
        if model is not None and model != source.model:
            raise ValueError(f"model {model!r} differs from the plan's model {source.model!r}")
        return source, None
    if isinstance(source, Scene):
        p = scene_plan(source, model or source.view.models[0])
        h = source.material.shininess
        return p, (h if p.material.shininess != h else None)
    if isinstance(source, tuple) and len(source) in (2, 3) and isinstance(source[0], Material):
        amb = source[2] if len(source) == 3 else AmbientLight()
        return plan(source[0], check_lights(source[1]), ambient=amb, view_direction=(0, 0, -1),
                    model=model or "phong"), None
    raise ValueError("source must be an explorer.Scene, a ShadingPlan or (material, lights[, ambient]), "
                     f"got {source!r}")


# --- building the lines (mathtext) -------------------------------------------------------------

def _math_lines(p: ShadingPlan, base_h: float | None, pr: ProbeResult | None) -> list[str]:
    mat = p.material
    active = p.active_lights
    s = pr.sample if pr is not None and len(pr.samples) == 1 else None
    lines = [_general(p)]
    explicit = _explicit(p)
    if explicit != lines[0]:
        lines.append(explicit)
    if p.reflection.matched_exponent is not None and p.specular:
        if base_h is not None:
            lines.append(rf"$h' = {num(mat.shininess / base_h)}\,h = {num(mat.shininess)}$"
                         " (Blinn exponent matched to Phong's highlight)")
    if p.reflection.halfway and p.specular and p.halfway_constant:
        lines.append(r"$\vec{h}_i$ constant: computed once per light (Blinn 1977)")
    if p.ambient:
        e_a = ambient(p.ambient_light, mat)
        lines.append(rf"$E_a = I_a\,C_d\,k_a = {rgb(p.ambient_light.radiance)}\cdot {rgb(mat.color)}"
                     rf"\cdot {num(mat.ka)} = {rgb(e_a)}$")
    for lp in p.lights:
        light = p.light_sources[lp.index]
        i = lp.index + 1
        if not lp.active:
            lines.append(f"light {i} ({light.kind}): skipped — {lp.skipped_because}")
            continue
        lt = s.lights[lp.index] if s is not None else None
        radiance = rgb(light.radiance)
        if lt is not None:
            d = r"\infty" if lt.d is None else num(lt.d)
            known = [rf"n\cdot l_{{{i}}} = {num(lt.n_dot_l, 4)}", rf"d_{{{i}}} = {d}"]
            if lp.specular:
                known.append(rf"{p.reflection.tex(i)} = {num(lt.cos_beta, 4)}")
            lines.append(f"light {i} ({light.kind}) at the probed point: $" + r",\ ".join(known) + "$")
        if lp.diffuse:
            lines.extend(_diffuse_lines(p, i, radiance, lt))
        if lp.specular:
            lines.extend(_specular_lines(p, i, radiance, lt, base_h))
        lines.extend(_attenuation_lines(light.attenuation if lp.kind == "point" else None,
                                        lp.attenuation, i, lt))
    if not p.ambient and not active:
        lines.append("(no term contributes: the image is black)")
    if pr is not None:
        lines.append(_total_line(pr))
    return lines


def _general(p: ShadingPlan) -> str:
    """E = E_a + Σ_i (E_d,i + E_s,i)/(c1 + c2·d_i + c3·d_i²), only with the terms the plan keeps."""
    active = p.active_lights
    k = "i" if len(active) > 1 else str(active[0].index + 1) if active else "i"
    terms = [t for t, on in ((rf"E_{{d,{k}}}", any(lp.diffuse for lp in active)),
                             (rf"E_{{s,{k}}}", p.specular)) if on]
    parts = ["E_a"] if p.ambient else []
    if active and terms:
        numer = " + ".join(terms)
        if any(lp.attenuation != "none" for lp in active):
            light_sum = rf"\dfrac{{{numer}}}{{c_1 + c_2\,d_{k} + c_3\,d_{k}^2}}"
        else:
            light_sum = f"({numer})" if len(terms) > 1 and len(active) > 1 else numer
        if len(active) > 1:
            ids = [lp.index + 1 for lp in active]
            below = (f"i=1}}^{{{len(ids)}" if ids == list(range(1, len(ids) + 1))
                     else r"i \in \{" + ", ".join(map(str, ids)) + r"\}")
            light_sum = rf"\sum_{{{below}}} {light_sum}"
        parts.append(light_sum)
    return "$E = " + (" + ".join(parts) or "0") + "$"


def _explicit(p: ShadingPlan) -> str:
    """E written out per active light, the attenuation constants substituted."""
    parts = ["E_a"] if p.ambient else []
    for lp in p.active_lights:
        i = lp.index + 1
        numer = " + ".join(t for t, on in ((rf"E_{{d,{i}}}", lp.diffuse), (rf"E_{{s,{i}}}", lp.specular))
                           if on)
        light = p.light_sources[lp.index]
        if lp.attenuation == "none":
            parts.append(numer)
        else:
            parts.append(rf"\dfrac{{{numer}}}{{{_denominator(light.attenuation, i)}}}")
    return "$E = " + (" + ".join(parts) or "0") + "$"


def _denominator(c: Sequence[float], i: int) -> str:
    """c1 + c2·d_i + c3·d_i² with the numbers, zero terms left out."""
    terms = [(c[0], ""), (c[1], rf"\,d_{{{i}}}"), (c[2], rf"\,d_{{{i}}}^2")]
    return " + ".join(num(k) + t for k, t in terms if k != 0)


def _diffuse_lines(p: ShadingPlan, i: int, radiance: str, lt: Any) -> list[str]:
    """E_d,i = I_i·C_d·k_d·cos α_i (× (1 − W(α_i)) in the BRDF·cos form with Fresnel)."""
    mat = p.material
    kept = p.brdf_cos and p.fresnel                         # the light not reflected at the surface
    factor = rf"\,(1 - W(\alpha_{{{i}}}))" if kept else ""
    lines = [rf"$E_{{d,{i}}} = I_{{{i}}}\,C_d\,k_d\,\cos\alpha_{{{i}}}{factor} = {radiance}\cdot "
             rf"{rgb(mat.color)}\cdot {num(mat.kd)}\,(n\cdot l_{{{i}}}){factor}$"]
    if lt is not None:
        kept_num = rf"\cdot {num(1.0 - lt.specular_weight, 4)}" if kept else ""
        lines.append(rf"$\quad = {radiance}\cdot {rgb(mat.color)}\cdot {num(mat.kd)}\cdot "
                     rf"{num(lt.cos_alpha, 4)}{kept_num} = {rgb(lt.E_d)}$")
    return lines


def _specular_lines(p: ShadingPlan, i: int, radiance: str, lt: Any, base_h: float | None) -> list[str]:
    """E_s,i = I_i·C_s·k_s·(r_i·v)^h or ·(n·h⃗_i)^h, k_s → W(α_i) with Fresnel; probe values substituted."""
    mat = p.material
    if p.fresnel_per_channel:
        return _per_channel_lines(p, i, radiance, lt, base_h)
    weight = rf"W(\alpha_{{{i}}})" if mat.fresnel else "k_s"
    weight_num = weight if mat.fresnel else num(mat.ks)
    lobe = f"({p.reflection.tex(i)})"
    exp = "h" if base_h is None else "{h'}"
    norm = r"\,N(h)" if p.normalization != 1.0 else ""          # the lobe's normalisation
    norm_num = rf"\cdot {num(p.normalization)}" if norm else ""
    cos = rf"\,\cos\alpha_{{{i}}}" if p.brdf_cos else ""        # the BRDF·cos form
    head = rf"$E_{{s,{i}}} = I_{{{i}}}\,C_s\,{weight}{norm}\,{lobe}^{exp}{cos} = {radiance}"
    lines = [head + rf"\cdot {rgb(mat.specular_color)}\cdot {weight_num}{norm_num}\,"
             rf"{lobe}^{{{num(mat.shininess)}}}{cos}$"]
    if lt is not None:
        if lt.lobe > 0:
            lobe_num = rf"{num(lt.cos_beta, 4)}^{{{num(mat.shininess)}}}"
            why = ""
        else:
            lobe_num = "0"
            why = (" (light behind the surface: no highlight)" if lt.n_dot_l <= 0
                   else " (outside the lobe)")
        cos_num = rf"\cdot {num(lt.cos_alpha, 4)}" if cos else ""
        lines.append(rf"$\quad = {radiance}\cdot {rgb(mat.specular_color)}\cdot "
                     rf"{num(lt.specular_weight)}{norm_num}\cdot {lobe_num}{cos_num} = {rgb(lt.E_s)}$" + why)
    if norm:
        lines.append(rf"$N(h) = {p.reflection.normalization_text.replace('h', num(mat.shininess))}"
                     rf" = {num(p.normalization)}$ (the lobe normalised: it reflects $k_s$ of the light)")
    if mat.fresnel:
        w = (rf"$W(\alpha_{{{i}}}) = k_s + (1 - k_s)(1 - \cos\alpha_{{{i}}})^5 = {num(mat.ks)} + "
             rf"{num(1 - mat.ks)}\,(1 - \cos\alpha_{{{i}}})^5")
        if lt is not None:
            w += rf" = {num(lt.specular_weight)}"
        lines.append(w + "$")
    return lines


def _per_channel_lines(p: ShadingPlan, i: int, radiance: str, lt: Any, base_h: float | None) -> list[str]:
    """E_s,i = I_i·F(α_i)·(cos β)^h with W(α) per channel: F = F0 + (1 − F0)(1 − cos α)^5, F0 = k_s·C_s."""
    mat = p.material
    lobe, exp = f"({p.reflection.tex(i)})", "h" if base_h is None else "{h'}"
    norm = r"\,N(h)" if p.normalization != 1.0 else ""
    norm_num = rf"\cdot {num(p.normalization)}" if norm else ""
    cos = rf"\,\cos\alpha_{{{i}}}" if p.brdf_cos else ""
    lines = [rf"$E_{{s,{i}}} = I_{{{i}}}\,F(\alpha_{{{i}}}){norm}\,{lobe}^{exp}{cos} = {radiance}\cdot "
             rf"F(\alpha_{{{i}}}){norm_num}\,{lobe}^{{{num(mat.shininess)}}}{cos}$"]
    f0 = tuple(mat.ks * c for c in mat.specular_color)
    f = (rf"$F(\alpha_{{{i}}}) = F_0 + (1 - F_0)(1 - \cos\alpha_{{{i}}})^5$ per channel, "
         rf"$F_0 = k_s\,C_s = {rgb(f0)}$")
    if lt is not None and lt.fresnel_rgb is not None:
        f += rf" $= {rgb(lt.fresnel_rgb)}$"
        lobe_num = rf"{num(lt.cos_beta, 4)}^{{{num(mat.shininess)}}}" if lt.lobe > 0 else "0"
        cos_num = rf"\cdot {num(lt.cos_alpha, 4)}" if cos else ""
        lines.append(rf"$\quad = {radiance}\cdot {rgb(lt.fresnel_rgb)}{norm_num}\cdot {lobe_num}"
                     rf"{cos_num} = {rgb(lt.E_s)}$")
    return [*lines, f + " (a tinted highlight turns white at grazing light)"]


def _attenuation_lines(c: Sequence[float] | None, kind: str, i: int, lt: Any) -> list[str]:
    if kind == "none" or c is None:
        return []
    if kind == "constant":
        f_att = float(attenuation(np.zeros(1), c)[0])       # the core's 1/c1, floored as it shades
        return [rf"$f_{{\mathrm{{att}},{i}}} = 1/c_1 = 1/{num(c[0])} = {num(f_att)}$"
                " (constant: folded into the light's intensity)"]
    line = (rf"$f_{{\mathrm{{att}},{i}}} = \dfrac{{1}}{{c_1 + c_2\,d_{{{i}}} + c_3\,d_{{{i}}}^2}}"
            rf" = \dfrac{{1}}{{{_denominator(c, i)}}}")
    if lt is not None and lt.d is not None:
        line += rf" = {num(lt.f_att)}"
    return [line + "$"]


def _total_line(pr: ProbeResult) -> str:
    if len(pr.samples) == 1:
        s: SampleProbe = pr.sample
        parts = [rgb(s.E_a)] if any(s.E_a) else []
        parts += [rgb(lt.contribution) for lt in s.lights if lt.active]
        return "$E = " + (" + ".join(parts) or "0") + rf" = {rgb(pr.total)}$"
    blend = " + ".join(rf"{num(w)}\cdot{rgb(s.total)}" for w, s in zip(pr.weights, pr.samples, strict=True))
    return (r"per vertex (Gouraud): $E = w_1 E(p_1) + w_2 E(p_2) + w_3 E(p_3) = "
            rf"{blend} = {rgb(pr.total)}$")


def num(x: float, digits: int = 3) -> str:
    """A number for mathtext: ``digits`` significant digits, powers of ten as ×10^k."""
    s = f"{float(x):.{digits}g}"
    if "e" in s:
        mant, exp = s.split("e")
        s = rf"{mant}\times10^{{{int(exp)}}}"
    return "0" if s == "-0" else s


def rgb(c: Any) -> str:
    """An RGB colour as (r, g, b), or one number when the three channels are equal."""
    c = np.asarray(c, dtype=np.float64).reshape(3)
    if c[0] == c[1] == c[2]:
        return num(c[0])
    return "(" + ", ".join(num(x) for x in c) + ")"


# --- plain text from the mathtext ----------------------------------------------------------------

_COMMANDS = {r"\cdot": "·", r"\,": " ", r"\ ": " ", r"\quad": "  ", r"\alpha": "α", r"\cos": "cos ",
             r"\sum": "Σ", r"\in": "∈ ", r"\{": "{", r"\}": "}", r"\times": "×", r"\infty": "∞"}
_COMMAND_ORDER = sorted(_COMMANDS, key=len, reverse=True)       # \infty before \in
_SUP = str.maketrans("0123456789-h", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻ʰ")
_SUB = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


def to_text(line: str) -> str:
    """Plain text of a mathtext line: \\frac{a}{b} → (a)/(b), x^{2} → x², l_{1} → l₁, \\cdot → ·.

    >>> to_text(r"$E = \\frac{E_{d,1}}{1 + 0.1\\,d_{1}^2}$, $(r_1\\cdot v)^{50}$")
    'E = E_d,1/(1 + 0.1 d₁²), (r₁·v)⁵⁰'
    """
    out, pos = [], 0
    for m in re.finditer(r"\$([^$]*)\$", line):
        out.append(line[pos:m.start()])
        out.append(_math_to_text(m.group(1)))
        pos = m.end()
    out.append(line[pos:])
    return "".join(out)


def _group(s: str, i: int) -> tuple[str, int]:
    """The {…} group (or single character) of ``s`` starting at ``i``, and the index after it."""
    if s[i] != "{":
        return s[i], i + 1
    depth = 0
    for j in range(i, len(s)):
        depth += {"{": 1, "}": -1}.get(s[j], 0)
        if depth == 0:
            return s[i + 1:j], j + 1
    raise ValueError(f"unbalanced braces in {s!r}")


def _math_to_text(s: str) -> str:
    out, i = [], 0
    while i < len(s):
        if s.startswith((r"\frac", r"\dfrac"), i):
            a, i = _group(s, i + (5 if s.startswith(r"\frac", i) else 6))
            b, i = _group(s, i)
            a, b = _math_to_text(a), _math_to_text(b)
            out.append(f"{_paren(a)}/{_paren(b)}")
        elif s.startswith(r"\sum", i):                       # Σ_{i=1..2}, Σ_{i ∈ {1, 3}}
            i += 4
            below = above = ""
            if s.startswith("_", i):
                below, i = _group(s, i + 1)
            if s.startswith("^", i):
                above, i = _group(s, i + 1)
            below, above = _math_to_text(below), _math_to_text(above)
            out.append("Σ" + (f"_{{{below}..{above}}}" if above else f"_{{{below}}}" if below else ""))
        elif s.startswith(r"\vec", i):                       # h⃗: combining arrow above
            arg, i = _group(s, i + 4)
            out.append(_math_to_text(arg) + "\u20d7")
        elif s.startswith(r"\mathrm", i):
            arg, i = _group(s, i + 7)
            out.append(_math_to_text(arg))
        elif s[i] in "^_":
            arg, j = _group(s, i + 1)
            t = _math_to_text(arg)
            table = _SUP if s[i] == "^" else _SUB
            allowed = "0123456789-h" if s[i] == "^" else "0123456789"
            out.append(t.translate(table) if t and all(ch in allowed for ch in t)
                       else s[i] + _paren(t))
            i = j
        else:
            for cmd in _COMMAND_ORDER:
                if s.startswith(cmd, i):
                    out.append(_COMMANDS[cmd])
                    i += len(cmd)
                    if cmd[-1].isalpha():                  # as in TeX: spaces after \cdot end it
                        while i < len(s) and s[i] == " ":
                            i += 1
                    break
            else:
                out.append(s[i])
                i += 1
    return "".join(out)


def _paren(t: str) -> str:
    return f"({t})" if any(ch in t for ch in " +-·") else t
