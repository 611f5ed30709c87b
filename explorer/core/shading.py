"""The Phong reflectance model of the lecture, one function per formula.

The per-point formulas are written once, as compiled scalar functions, in
:mod:`explorer.core.pointwise`; the array functions here (``ex.diffuse``, ``ex.fresnel``,
``ex.attenuation``, …) apply those to arrays, and the evaluator's compiled loop calls them point
by point.

Notation (the seed's): I = light intensity · colour, C_d = diffuse (material) colour, C_s =
highlight colour, k_a, k_d, k_s = coefficients, h = exponent; n = unit surface normal, l = unit
vector to the light, v = unit vector to the viewer, r = 2n(n·l) − l the mirrored light vector,
h⃗ = (l + v)/|l + v| Blinn's halfway vector.  All colours are component-wise products.

- :func:`ambient`        E_a = I_a·C_d·k_a
- :func:`diffuse`        E_d = I·C_d·k_d·cos α,            cos α = n·l   (Lambert)
- :func:`phong_specular` E_s = I·C_s·k_s·(cos β)^h,        cos β = r·v   (Phong, 1975)
- :func:`blinn_specular` E_s = I·C_s·k_s·(n·h⃗)^h                         (Blinn, 1977)
- :func:`fresnel`        W(α) = k_s + (1 − k_s)(1 − cos α)^5            (Schlick's W(α))
- :func:`fresnel_rgb`    F = F0 + (1 − F0)(1 − cos α)^5, F0 = k_s·C_s   (W(α) per channel)
- :func:`attenuation`    f_att = 1/(c1 + c2·d + c3·d²)                  (distance compensation)
- :func:`~explorer.core.integrated.shade`  E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i  (the integrated model)

Guards (each hard case of the lecture's model, and what we return):

- n·l ≤ 0: the light is behind the surface — no E_d **and no E_s** (a highlight must not leak past
  the terminator, even though r·v can be positive there);
- cos β ≤ 0 → E_s = 0 (never pow of a negative number: (−0.5)^2.5 is NaN); cos β is clamped to
  ≤ 1 before the power, so rounding cannot make the lobe exceed 1 (1.0000001^h is 1.1 at h = 10⁶
  — small, but a highlight brighter than I·C_s·k_s breaks the consistency rule);
- h = 0: (cos β)^0 = 1 where cos β > 0 and 0 elsewhere — never pow(0, 0) = 1 behind the lobe;
- large h (10⁴ and more) underflows cleanly to 0;
- l + v = 0 (light exactly opposite the viewer, |l + v| <= 10⁻⁶): h⃗ is undefined → Blinn's
  E_s = 0;
- d = 0 (point light at the shaded point): l is undefined → the light contributes nothing there;
- zero-length normals (degenerate triangles): n = 0 → n·l = 0 → ambient only;
- a viewer exactly at the shaded point: v is undefined → no E_s;
- large coordinates: everything is computed in float64 (float32 input is widened first) from
  differences L − p and E − p, so moving the scene changes only their rounding; |coordinates|
  are bounded by 10¹⁵⁰, so no difference, d² or c3·d² can overflow.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from . import pointwise
from .lights import AmbientLight, Light
from .material import Material

#: |l + v|² at or below this (|l + v| <= 10⁻⁶) means "light opposite the viewer": h⃗ is undefined,
#: Blinn's E_s = 0.  Per point |l + v|² = 2 + 2 l·v carries a rounding error near 10⁻¹⁵, so a
#: smaller threshold could not be told apart from 0; :func:`halfway` uses the same one.
MIN_HALFWAY_LENGTH2 = 1.0e-12



# --- the terms, one formula each --------------------------------------------------------------

def ambient(ambient_light: AmbientLight, material: Material) -> np.ndarray:
    """E_a = I_a·C_d·k_a — "globally constant lighting", shape (3,).

    >>> import explorer as ex
    >>> ambient(ex.AmbientLight(), ex.Material(color=(1, 0.5, 0), ka=0.2)).tolist()
    [0.2, 0.1, 0.0]
    """
    return ambient_light.radiance * np.asarray(material.color) * material.ka


def lambert(n_dot_l: np.ndarray) -> np.ndarray:
    """cos α = max(0, n·l): Lambert's cosine law, zero behind the terminator
    (:func:`explorer.core.pointwise.cos_alpha` per element)."""
    return pointwise.cos_alpha_ufunc(n_dot_l)


def diffuse(light: Light, material: Material, n_dot_l: np.ndarray) -> np.ndarray:
    """E_d = I·C_d·k_d·cos α with cos α = max(0, n·l); shape (..., 3).

    >>> import explorer as ex
    >>> diffuse(ex.DirectionalLight(), ex.Material(color=(1, 1, 1), kd=0.5), np.array([0.5, -1.0])).tolist()
    [[0.25, 0.25, 0.25], [0.0, 0.0, 0.0]]
    """
    return np.multiply.outer(lambert(np.asarray(n_dot_l, dtype=np.float64)),
                             light.radiance * np.asarray(material.color) * material.kd)


def specular_lobe(cos_beta: np.ndarray, shininess: float, n_dot_l: np.ndarray) -> np.ndarray:
    """max(0, min(cos β, 1))^h where the light is in front (n·l > 0) and cos β > 0, else 0.

    ``cos_beta`` is r·v (Phong) or n·h⃗ (Blinn).  h = 0 gives 1 inside the lobe and 0 outside (no
    pow(0, 0) = 1); results below 2^-1021 (large h) are exactly 0
    (:func:`explorer.core.pointwise.lobe` per element).

    >>> specular_lobe(np.array([1.0000001, 0.5, -0.5, 0.0]), 2.0, np.ones(4)).tolist()
    [1.0, 0.25, 0.0, 0.0]
    >>> specular_lobe(np.array([0.5, 0.0]), 0.0, np.ones(2)).tolist()
    [1.0, 0.0]
    """
    with np.errstate(under="ignore"):                         # underflow to 0 is the answer
        return pointwise.lobe_ufunc(cos_beta, n_dot_l, shininess,
                                    pointwise.lobe_cutoff(float(shininess)))


def fresnel(ks: float, cos_alpha: np.ndarray) -> np.ndarray:
    """Schlick's W(α) = k_s + (1 − k_s)(1 − cos α)^5, α the angle of incidence (cos α = n·l).

    The seed's note 2: Phong's original formula had W(α) instead of the constant k_s, because
    reflection grows towards grazing angles (Fresnel).  cos α is clamped to [0, 1]
    (:func:`explorer.core.pointwise.schlick` per element).

    >>> fresnel(0.04, np.array([1.0, 0.0])).tolist()
    [0.04, 1.0]
    """
    with np.errstate(under="ignore"):                         # (1 − cos α)⁵ may vanish: right
        return pointwise.schlick_ufunc(ks, cos_alpha)


def reflect(l: np.ndarray, n: np.ndarray) -> np.ndarray:
    """r = 2n(n·l) − l, the light vector mirrored about the normal; (..., 3) arrays.

    >>> reflect(np.array([1.0, 0.0, 1.0]) / np.sqrt(2), np.array([0.0, 0.0, 1.0])).round(6).tolist()
    [-0.707107, 0.0, 0.707107]
    """
    n_dot_l = np.sum(n * l, axis=-1, keepdims=True)
    return 2.0 * n * n_dot_l - l


def halfway(l: np.ndarray, v: np.ndarray) -> np.ndarray:
    """h⃗ = (l + v)/|l + v|; the zero vector where l + v = 0 (light opposite the viewer).

    >>> halfway(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])).tolist()
    [0.0, 0.0, 0.0]
    """
    s = np.asarray(l, dtype=np.float64) + v
    with np.errstate(under="ignore"):                         # tiny components' squares vanish
        len2 = np.sum(s * s, axis=-1, keepdims=True)
        ok = len2 > MIN_HALFWAY_LENGTH2
        return np.where(ok, s / np.sqrt(np.where(ok, len2, 1.0)), 0.0)


def phong_specular(light: Light, material: Material, r_dot_v: np.ndarray,
                   n_dot_l: np.ndarray) -> np.ndarray:
    """E_s = I·C_s·k_s·(cos β)^h with cos β = r·v (Phong, 1975); shape (..., 3).

    With ``material.fresnel`` the constant k_s becomes W(α).
    """
    return _specular(light, material, specular_lobe(r_dot_v, material.shininess, n_dot_l), n_dot_l)


def blinn_specular(light: Light, material: Material, n_dot_h: np.ndarray,
                   n_dot_l: np.ndarray) -> np.ndarray:
    """E_s = I·C_s·k_s·(n·h⃗)^h with h⃗ = (l + v)/|l + v| (Blinn, 1977); shape (..., 3)."""
    return _specular(light, material, specular_lobe(n_dot_h, material.shininess, n_dot_l), n_dot_l)


def _specular(light: Light, material: Material, lobe: np.ndarray, n_dot_l: np.ndarray) -> np.ndarray:
    color = np.asarray(material.specular_color, dtype=np.float64)
    if material.fresnel and not np.all(color == 1.0):          # W(α) per channel (a tinted C_s)
        return np.multiply.outer(lobe, light.radiance) * fresnel_rgb(material.ks, color, n_dot_l)
    weight = fresnel(material.ks, n_dot_l) if material.fresnel else material.ks
    return np.multiply.outer(lobe * weight, light.radiance * color)


def fresnel_rgb(ks: float, specular_color: Sequence[float], cos_alpha: np.ndarray) -> np.ndarray:
    """W(α) per channel, Schlick with an RGB F0 = k_s·C_s: F = F0 + (1 − F0)(1 − cos α)^5, shape
    (..., 3) — what multiplies I·(cos β)^h in E_s with Fresnel (Real-Time Rendering, 4th ed.,
    eq. 9.16).  Written as C_s·W(α) + (1 − C_s)·(1 − cos α)^5, the core's two terms; for a white
    C_s it is W(α) itself, and a tinted highlight (a metal's) turns white at grazing light.

    >>> fresnel_rgb(1.0, (1.0, 0.78, 0.34), np.array([1.0, 0.0])).round(2).tolist()
    [[1.0, 0.78, 0.34], [1.0, 1.0, 1.0]]
    """
    color = np.asarray(specular_color, dtype=np.float64)
    w = fresnel(ks, cos_alpha)[..., None]
    grazing = fresnel(0.0, cos_alpha)[..., None]              # (1 − cos α)^5
    return color * w + (1.0 - color) * grazing


def attenuation(d: np.ndarray, c: Sequence[float]) -> np.ndarray:
    """f_att = 1/(c1 + c2·d + c3·d²), the lecture's compensation of light distance.

    The denominator is floored at :data:`~explorer.core.lights.MIN_ATTENUATION_DENOMINATOR` so
    the factor stays finite (:func:`explorer.core.pointwise.attenuation` per element).

    >>> attenuation(np.array([0.0, 1.0, 2.0]), (1.0, 0.0, 1.0)).tolist()
    [1.0, 0.5, 0.2]
    """
    c1, c2, c3 = c
    with np.errstate(under="ignore"):                         # tiny c2·d, c3·d² vanish: right
        return pointwise.attenuation_ufunc(d, c1, c2, c3)


def matched_blinn_exponent(shininess: float) -> float:
    """The Blinn-Phong exponent h' whose highlight has Phong's size, at normal incidence.

    With l = n the Phong lobe (r·v)^h = cos^h θ falls to one half at θ½ = arccos(2^(−1/h)); the
    halfway vector is then at θ½/2 from n, so (n·h⃗)^h' = ½ there gives
    h' = ln ½ / ln cos(θ½/2).  For large h this tends to 4h (the rule of thumb says 2–4×).

    >>> round(matched_blinn_exponent(100.0) / 100.0, 1)
    4.0
    """
    if shininess <= 0:
        return 0.0
    theta = np.arccos(2.0 ** (-1.0 / shininess))
    c = np.cos(theta / 2.0)
    return float(np.log(0.5) / np.log(c)) if c < 1.0 else 4.0 * shininess
