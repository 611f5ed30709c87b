"""The Phong reflectance model of the lecture, one function per formula.

Notation (the seed's): I = light intensity · colour, C_d = diffuse (material) colour, C_s =
highlight colour, k_a, k_d, k_s = coefficients, h = exponent; n = unit surface normal, l = unit
vector to the light, v = unit vector to the viewer, r = 2n(n·l) − l the mirrored light vector,
h⃗ = (l + v)/|l + v| Blinn's halfway vector.  All colours are component-wise products.

- :func:`ambient`        E_a = I_a·C_d·k_a
- :func:`diffuse`        E_d = I·C_d·k_d·cos α,            cos α = n·l   (Lambert)
- :func:`phong_specular` E_s = I·C_s·k_s·(cos β)^h,        cos β = r·v   (Phong, 1975)
- :func:`blinn_specular` E_s = I·C_s·k_s·(n·h⃗)^h                         (Blinn, 1977)
- :func:`fresnel`        W(α) = k_s + (1 − k_s)(1 − cos α)^5            (Schlick's W(α))
- :func:`attenuation`    f_att = 1/(c1 + c2·d + c3·d²)                  (distance compensation)
- :func:`shade`          E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i

Guards (each hard case of the lecture's model, and what we return):

- n·l ≤ 0: the light is behind the surface — no E_d **and no E_s** (a highlight must not leak past
  the terminator, even though r·v can be positive there);
- cos β ≤ 0 → E_s = 0; cos β is clamped to ≤ 1 before the power (rounding must not give
  1.0000001^h, which grows without bound for large h);
- h = 0: (cos β)^0 = 1 where cos β > 0 and 0 elsewhere — never pow(0, 0) = 1 behind the lobe;
- large h (10⁴ and more) underflows cleanly to 0;
- l + v = 0 (light exactly opposite the viewer): h⃗ is undefined → Blinn's E_s = 0;
- d = 0 (point light at the shaded point): l is undefined → the light contributes nothing there;
- zero-length normals (degenerate triangles): n = 0 → n·l = 0 → ambient only;
- a viewer exactly at the shaded point: v is undefined → no E_s.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .lights import AmbientLight, DirectionalLight, Light
from .material import Material
from .plan import ShadingPlan, plan
from .validation import check_point_columns
from .vectors import Columns, dot_columns, normalize_columns

#: The attenuation denominator c1 + c2·d + c3·d² is floored here so 1/att stays finite when a
#: light without constant term (c1 = 0) sits almost on the surface.
MIN_ATTENUATION_DENOMINATOR = 1.0e-12

#: |l + v|² below this means "light opposite the viewer": h⃗ is undefined, Blinn's E_s = 0.
MIN_HALFWAY_LENGTH2 = 1.0e-24


# --- the terms, one formula each --------------------------------------------------------------

def ambient(ambient_light: AmbientLight, material: Material) -> np.ndarray:
    """E_a = I_a·C_d·k_a — "globally constant lighting", shape (3,).

    >>> import explorer as ex
    >>> ambient(ex.AmbientLight(), ex.Material(color=(1, 0.5, 0), ka=0.2)).tolist()
    [0.2, 0.1, 0.0]
    """
    return ambient_light.radiance * np.asarray(material.color) * material.ka


def lambert(n_dot_l: np.ndarray) -> np.ndarray:
    """cos α = max(0, n·l): Lambert's cosine law, zero behind the terminator."""
    return np.maximum(n_dot_l, 0.0)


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
    pow(0, 0) = 1); results below 2^-1021 (large h) are flushed to exactly 0.

    >>> specular_lobe(np.array([1.0000001, 0.5, -0.5, 0.0]), 2.0, np.ones(4)).tolist()
    [1.0, 0.25, 0.0, 0.0]
    >>> specular_lobe(np.array([0.5, 0.0]), 0.0, np.ones(2)).tolist()
    [1.0, 0.0]
    """
    c, n_dot_l = np.broadcast_arrays(np.asarray(cos_beta, dtype=np.float64),
                                     np.asarray(n_dot_l, dtype=np.float64))
    return _lobe_inplace(np.array(c), shininess, n_dot_l)


def fresnel(ks: float, cos_alpha: np.ndarray) -> np.ndarray:
    """Schlick's W(α) = k_s + (1 − k_s)(1 − cos α)^5, α the angle of incidence (cos α = n·l).

    The seed's note 2: Phong's original formula had W(α) instead of the constant k_s, because
    reflection grows towards grazing angles (Fresnel).

    >>> fresnel(0.04, np.array([1.0, 0.0])).tolist()
    [0.04, 1.0]
    """
    t = 1.0 - np.clip(cos_alpha, 0.0, 1.0)
    t2 = t * t
    return ks + (1.0 - ks) * (t2 * t2 * t)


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
    weight = fresnel(material.ks, n_dot_l) if material.fresnel else material.ks
    return np.multiply.outer(lobe * weight, light.radiance * np.asarray(material.specular_color))


def attenuation(d: np.ndarray, c: Sequence[float]) -> np.ndarray:
    """f_att = 1/(c1 + c2·d + c3·d²), the lecture's compensation of light distance.

    The denominator is floored at :data:`MIN_ATTENUATION_DENOMINATOR` so the factor stays finite.

    >>> attenuation(np.array([0.0, 1.0, 2.0]), (1.0, 0.0, 1.0)).tolist()
    [1.0, 0.5, 0.2]
    """
    c1, c2, c3 = c
    d = np.asarray(d, dtype=np.float64)
    return 1.0 / np.maximum(c1 + d * (c2 + c3 * d), MIN_ATTENUATION_DENOMINATOR)


SPECULAR_MODELS = {"phong": phong_specular, "blinn-phong": blinn_specular}


# --- the integrated model ---------------------------------------------------------------------

def shade(points: np.ndarray, normals: np.ndarray, material: Material,
          lights: Sequence[Light] | Light, *, eye: Sequence[float] | None = None,
          view_direction: Sequence[float] | None = None, model: str = "phong",
          ambient: AmbientLight | None = None) -> np.ndarray:
    """E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i at every point: linear, unclamped RGB, shape (N, 3).

    Parameters
    ----------
    points, normals : (N, 3) arrays, float32 or float64
        Surface points and normals (normalized here; zero normals give ambient only).
    material : Material
    lights : list of PointLight / DirectionalLight
    eye : (3,), optional
        Local viewer: v points from each point to ``eye``.
    view_direction : (3,), optional
        Viewer at infinity: the direction the camera looks; v = −view_direction/|view_direction|.
    model : {"phong", "blinn-phong"}, default: "phong"
    ambient : AmbientLight, default: white, intensity 1

    Examples
    --------
    >>> import numpy as np, explorer as ex
    >>> rgb = ex.shade(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]),
    ...                ex.Material(color=(1, 1, 1), ka=0.1, kd=0.5, ks=0.4, shininess=10),
    ...                [ex.DirectionalLight(direction=(0, 0, -1))], view_direction=(0, 0, -1))
    >>> rgb.round(12).tolist()   # E_a + E_d + E_s = 0.1 + 0.5·1 + 0.4·1^10
    [[1.0, 1.0, 1.0]]
    """
    p = plan(material, lights, ambient=ambient, eye=eye, view_direction=view_direction, model=model)
    position = check_point_columns("points", points)
    normal = check_point_columns("normals", normals)
    if position.shape != normal.shape:
        raise ValueError("points and normals must have the same shape, "
                         f"got {position.shape[::-1]} and {normal.shape[::-1]}")
    return shade_columns(p, tuple(position), tuple(normal))


#: Points shaded per block: the ~20 temporaries of one block stay in the CPU's L2 cache, which
#: makes numpy's memory-bound element-wise arithmetic about twice as fast as whole-array passes.
CHUNK = 16000


def shade_columns(p: ShadingPlan, position: Columns, normal: Columns) -> np.ndarray:
    """:func:`shade` on structure-of-arrays input (the renderer's hot path), following plan ``p``.

    ``position`` and ``normal`` are three float64 columns each; inputs are trusted (validated by
    the caller).  Returns (N, 3) linear RGB.
    """
    n_pts = position[0].shape[0]
    e_a = ambient(p.ambient_light, p.material) if p.ambient else np.zeros(3)
    if not p.active_lights:
        return np.broadcast_to(e_a, (n_pts, 3)).copy()
    rgb = np.empty((n_pts, 3))
    colors = _term_colors(p)
    for start in range(0, n_pts, CHUNK):
        block = slice(start, start + CHUNK)
        weights = _term_weights(p, tuple(c[block] for c in position),
                                tuple(c[block] for c in normal))
        out = rgb[block]
        np.matmul(np.stack(weights).T, colors, out=out)   # Σ_i (E_d,i + E_s,i)
        if p.ambient:
            out += e_a                                    # + E_a
    return rgb


def _term_colors(p: ShadingPlan) -> np.ndarray:
    """The constant RGB factor of each per-point weight, in the order :func:`_term_weights` emits:
    I·C_d·k_d for a diffuse term, I·C_s·k_s (or I·C_s with Fresnel's W(α)) for a specular one."""
    mat = p.material
    rows = []
    for lp in p.active_lights:
        radiance = p.light_sources[lp.index].radiance * lp.scale
        if lp.diffuse:
            rows.append(radiance * np.asarray(mat.color) * mat.kd)
        if lp.specular:
            rows.append(radiance * np.asarray(mat.specular_color) * (1.0 if mat.fresnel else mat.ks))
    return np.array(rows).reshape(-1, 3)


def _term_weights(p: ShadingPlan, position: Columns, normal: Columns) -> list[np.ndarray]:
    """Per-point weights: cos α·f_att for each diffuse term, lobe·(W(α))·f_att for each specular.

    Only scalar products are formed per point.  With unit n, l, v:

    - r·v = (2n(n·l) − l)·v = 2(n·l)(n·v) − l·v            (r itself is never formed)
    - n·h⃗ = n·(l + v)/|l + v| = (n·l + n·v)/√(2 + 2 l·v)   (h⃗ itself is never formed)
    - l = (L − p)/d, so n·l = n·(L − p)/d and l·v = (L − p)·v/d  (l is never normalized)
    """
    mat = p.material
    weights: list[np.ndarray] = []
    if not p.active_lights:
        return weights
    n, _ = normalize_columns(normal)                          # unit normals (zero stays zero)
    if p.specular:
        v, v_len = _view_vector(p, position)                  # unit, towards the viewer
        n_dot_v = dot_columns(n, v)
        viewer_at_point = p.viewer == "local" and not v_len.min() > 0
    for lp in p.active_lights:
        light = p.light_sources[lp.index]
        if isinstance(light, DirectionalLight):
            l = light.to_light                                # constant unit vector
            n_dot_l = dot_columns(n, l)
            inv_d = d = None
        else:
            lx, ly, lz = light.position
            to_light = (lx - position[0], ly - position[1], lz - position[2])   # L − p
            d = _length(to_light)
            # d = 0 (light at the point): n·(L − p) = 0 there, so 0·(1/tiny) = 0 — no light
            inv_d = 1.0 / np.maximum(d, np.finfo(np.float64).tiny)
            n_dot_l = dot_columns(n, to_light)
            n_dot_l *= inv_d
        cos_alpha = lambert(n_dot_l)
        f_att = attenuation(d, light.attenuation) if lp.attenuation == "distance" else None
        if lp.diffuse:
            weights.append(cos_alpha * f_att if f_att is not None else cos_alpha)
        if not lp.specular:
            continue
        if lp.halfway == "constant":                          # Blinn 1977: h⃗ once per light
            cos_beta = dot_columns(n, tuple(halfway(np.asarray(l), np.asarray(v))))
        else:
            if inv_d is None:
                l_dot_v = dot_columns(v, l)
            else:
                l_dot_v = dot_columns(v, to_light)
                l_dot_v *= inv_d
            if p.model == "phong":
                cos_beta = n_dot_l * n_dot_v
                cos_beta *= 2.0
                cos_beta -= l_dot_v                           # r·v
            else:
                cos_beta = _n_dot_halfway(n_dot_l, n_dot_v, l_dot_v)
            if viewer_at_point:
                cos_beta = np.where(v_len > 0, cos_beta, 0.0)  # v undefined: no highlight
        w = _lobe_inplace(cos_beta, mat.shininess, n_dot_l)
        if mat.fresnel:
            w *= fresnel(mat.ks, cos_alpha)
        if f_att is not None:
            w *= f_att
        weights.append(w)
    return weights


def _length(a: Columns) -> np.ndarray:
    """|a| per row (rescaled where the square would under- or overflow)."""
    return normalize_columns(a, unit=False)[1]


def _n_dot_halfway(n_dot_l: np.ndarray, n_dot_v: np.ndarray, l_dot_v: np.ndarray) -> np.ndarray:
    """n·h⃗ = (n·l + n·v)/|l + v| with |l + v|² = 2 + 2 l·v; 0 where l + v = 0 (h⃗ undefined)."""
    len2 = l_dot_v * 2.0
    len2 += 2.0
    cos = n_dot_l + n_dot_v
    opposite = len2 <= MIN_HALFWAY_LENGTH2 ** 0.5        # |l + v| < 1e-6: light opposite the viewer
    cos /= np.sqrt(np.maximum(len2, MIN_HALFWAY_LENGTH2))
    cos[opposite] = 0.0
    return cos


def _lobe_inplace(cos_beta: np.ndarray, shininess: float, n_dot_l: np.ndarray) -> np.ndarray:
    """:func:`specular_lobe`, overwriting ``cos_beta`` when it can (same guards, fewer temporaries)."""
    # Only c above the underflow cutoff can give a normal float: c^h >= 2^-1021.  Everything else
    # (c <= 0 included) is 0.  Raising 1.0 instead of those c, then masking, keeps pow() away
    # from zeros and from results that underflow — both take a slow path in libm (10-40×) — and
    # makes h = 0 give exactly 1 inside the lobe and 0 outside (never pow(0, 0) = 1).
    cutoff = 2.0 ** (-1021.0 / shininess) if shininess > 0 else 0.0
    inside = cos_beta > cutoff
    inside &= n_dot_l > 0                                  # light behind the surface: no highlight
    c = np.where(inside, cos_beta, 1.0)
    np.minimum(c, 1.0, out=c)                              # rounding must not give 1.0000001^h
    with np.errstate(under="ignore"):
        np.power(c, shininess, out=c)
    c *= inside
    return c


def _view_vector(p: ShadingPlan, position: Columns) -> tuple[Columns | np.ndarray, np.ndarray]:
    """v: towards the eye per point (local viewer), or one constant vector (viewer at infinity)."""
    if p.viewer == "infinite":
        return np.asarray(p.view_vector), np.ones(1)
    ex, ey, ez = p.eye  # type: ignore[misc]
    return normalize_columns((ex - position[0], ey - position[1], ez - position[2]))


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
