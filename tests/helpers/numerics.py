"""Helpers shared by the numerical tests (``from helpers.numerics import …``): :func:`strict`, an
independent evaluation of the lecture's model (:class:`Reference`, :data:`MODEL_MEANINGS`) and a
quadrature of the normalised lobe's directional albedo (:func:`phong_albedo`)."""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator

import numpy as np


@contextlib.contextmanager
def strict() -> Iterator[None]:
    """Every floating-point event raises, every warning is an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(all="raise"):
            yield


# --- an independent evaluation of the lecture's model, for the property tests ----------------

#: |l + v|² at or below this: h⃗ undefined, no Blinn highlight (the documented |l + v| <= 1e-6)
HALFWAY_LIMIT2 = 1.0e-12
#: the documented floor of the attenuation denominator
ATTENUATION_FLOOR = 1.0e-12


def _unit_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a/|a|, |a|) per row, rescaled by the largest component first (any finite a); 0 stays 0."""
    a = np.asarray(a, dtype=np.float64)
    big = np.abs(a).max(axis=1)
    safe = np.where(big > 0, big, 1.0)
    s = a / safe[:, None]
    with np.errstate(under="ignore"):
        s_len = np.sqrt(np.einsum("ij,ij->i", s, s))
    unit = np.where(big[:, None] > 0, s / np.where(s_len > 0, s_len, 1.0)[:, None], 0.0)
    return unit, big * s_len


def _lobe(c: np.ndarray, h: float) -> np.ndarray:
    """min(c, 1)^h where c > 0, else 0 (h = 0: 1 inside); monotone in c."""
    with np.errstate(under="ignore"):
        return np.where(c > 0, np.minimum(np.maximum(c, 0.0), 1.0) ** h, 0.0)


def _schlick(ks: float, cos_alpha: np.ndarray) -> np.ndarray:
    with np.errstate(under="ignore"):
        return ks + (1.0 - ks) * (1.0 - np.clip(cos_alpha, 0.0, 1.0)) ** 5


#: What each registered reflection model means, written here from the lecture and independently
#: of explorer.core.models: which cosine the lobe raises to h (r·v or n·h⃗) and whether Phong's
#: W(α) replaces the constant k_s.  A model registered without an entry here fails the tests.
MODEL_MEANINGS = {"phong": ("r·v", False), "blinn-phong": ("n·h", False), "phong-fresnel": ("r·v", True)}


class Reference:
    """E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i evaluated row by row from the vectors themselves.

    Written from the lecture's formulas and the guards documented in explorer/core/shading.py,
    not from the core's code: n, l, v are normalized explicitly, r = 2n(n·l) − l and
    h⃗ = (l + v)/|l + v| are built as vectors.

    Each term is an interval [lo, hi] per row and channel.  Where a decision (n·l > 0, cos β > 0,
    |l + v|² > 1e-12) is within its rounding error ``delta`` of its threshold, the interval holds
    both outcomes; elsewhere lo and hi differ only by the rounding of cos β raised to h.
    ``sharp`` rows are built so that n·l is computed exactly (axis-aligned or zero normals, points
    and lights on a binary grid): there the decision n·l > 0 is taken with no slack at all — so
    n·l = 0 exactly must give no highlight.
    """

    def __init__(self, points, normals, material, lights, *, eye=None, view_direction=None,
                 model="phong", ambient=None, sharp=None):
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        k = p.shape[0]
        n, _ = _unit_rows(np.asarray(normals, dtype=np.float64).reshape(-1, 3))
        sharp = np.zeros(k, bool) if sharp is None else np.asarray(sharp, bool)
        amb = ambient if ambient is not None else type_ambient()
        color_d, color_s = np.asarray(material.color), np.asarray(material.specular_color)
        self.ambient = np.tile(amb.intensity * np.asarray(amb.color) * color_d * material.ka, (k, 1))
        self.diffuse_lo = np.zeros((k, 3))
        self.diffuse_hi = np.zeros((k, 3))
        self.specular_lo = np.zeros((k, 3))
        self.specular_hi = np.zeros((k, 3))
        if eye is not None:
            v, v_len = _unit_rows(np.asarray(eye, dtype=np.float64) - p)
            v_defined = v_len > 0
        else:
            vd = -np.asarray(view_direction, dtype=np.float64)
            v = np.tile(_unit_rows(vd[None])[0], (k, 1))
            v_defined = np.ones(k, bool)
        h = material.shininess
        cosine, w_alpha = MODEL_MEANINGS[model]
        fresnel = material.fresnel or w_alpha
        # the lobe's normalisation: ∫(r·v)^h cos θ dω = 2π/(h + 2) against π for Lambert; Blinn's
        # (h + 8)/8 is the usual approximation (Real-Time Rendering)
        norm = ((h + 2.0) / 2.0 if cosine == "r·v" else (h + 8.0) / 8.0) if material.normalized else 1.0
        cos_form = material.brdf_cos                               # E_s·cos α, E_d·(1 − W(α))
        for light in lights:
            if not light.enabled:
                continue
            radiance = light.intensity * np.asarray(light.color)
            if light.kind == "point":
                l, d = _unit_rows(np.asarray(light.position, dtype=np.float64) - p)
                here = d > 0                                       # d = 0: this light adds nothing
                c1, c2, c3 = light.attenuation
                with np.errstate(under="ignore"):
                    f_att = 1.0 / np.maximum(c1 + c2 * d + c3 * d * d, ATTENUATION_FLOOR)
            else:
                l = np.tile(_unit_rows(-np.asarray(light.direction, dtype=np.float64)[None])[0], (k, 1))
                here = np.ones(k, bool)
                f_att = np.ones(k)
            f_att = np.where(here, f_att, 0.0)
            n_dot_l = np.einsum("ij,ij->i", n, l)
            delta = np.where(sharp, 0.0, 1e-13)
            nl_lo, nl_hi = n_dot_l - delta, n_dot_l + delta
            front_sure = nl_lo > 0                                 # certainly in front
            front_maybe = nl_hi > 0
            # on sharp rows the sign of n·l is exact, its value only to a few ulps (the core forms
            # n·(L − p)·(1/d)): W(α) = (1 − cos α)⁵ at cos α = 1 − ε is ε⁵, not 0
            nl_lo, nl_hi = nl_lo - 1e-15 * np.abs(n_dot_l), nl_hi + 1e-15 * np.abs(n_dot_l)
            d_lo, d_hi = np.maximum(nl_lo, 0), np.maximum(nl_hi, 0)
            if cos_form and fresnel:                               # both factors grow with n·l
                d_lo = d_lo * (1 - _schlick(material.ks, nl_lo))
                d_hi = d_hi * (1 - _schlick(material.ks, nl_hi))
            with np.errstate(under="ignore"):
                self.diffuse_lo += np.outer(d_lo * f_att, radiance * color_d * material.kd)
                self.diffuse_hi += np.outer(d_hi * f_att, radiance * color_d * material.kd)
            if cosine == "r·v":
                r = 2.0 * n * n_dot_l[:, None] - l
                c = np.einsum("ij,ij->i", r, v)
                c_delta = np.full(k, 1e-13)
                defined_sure = defined_maybe = v_defined
            else:
                s = l + v
                len2 = np.einsum("ij,ij->i", s, s)
                hv = s / np.sqrt(np.where(len2 > 0, len2, 1.0))[:, None]
                c = np.einsum("ij,ij->i", n, hv)
                # |l + v|² = 2 + 2 l·v as the core forms it is off by ~1e-15: n·h⃗ by ~1e-15/|l + v|²
                c_delta = 1e-13 + 1e-15 / np.sqrt(np.maximum(len2, 1e-300)) + 4e-15 / np.maximum(len2, 1e-300)
                defined_sure = v_defined & (len2 > HALFWAY_LIMIT2 + 1e-14)
                defined_maybe = v_defined & (len2 > HALFWAY_LIMIT2 - 1e-14)
            lobe_lo, lobe_hi = _lobe(c - c_delta, h), _lobe(c + c_delta, h)
            if fresnel:          # Schlick per channel: F0 = k_s·C_s (Real-Time Rendering 4th ed., 9.16)
                f0 = material.ks * color_s
                weight_lo, weight_hi = _schlick(f0, nl_hi[:, None]), _schlick(f0, nl_lo[:, None])
                color = radiance * norm
            else:
                weight_lo = weight_hi = np.ones((k, 1))
                color = radiance * color_s * material.ks * norm
            if cos_form:
                weight_lo = weight_lo * np.maximum(nl_lo, 0)[:, None]
                weight_hi = weight_hi * np.maximum(nl_hi, 0)[:, None]
            sure = front_sure & defined_sure & here
            maybe = front_maybe & defined_maybe & here
            with np.errstate(under="ignore"):
                self.specular_lo += np.where(sure, lobe_lo * f_att, 0.0)[:, None] * weight_lo * color
                self.specular_hi += np.where(maybe, lobe_hi * f_att, 0.0)[:, None] * weight_hi * color

    @property
    def lo(self) -> np.ndarray:
        return self.ambient + self.diffuse_lo + self.specular_lo

    @property
    def hi(self) -> np.ndarray:
        return self.ambient + self.diffuse_hi + self.specular_hi

    def check(self, rgb, part: str = "all", rtol: float = 1e-12) -> None:
        """Assert lo·(1 − rtol) <= rgb <= hi·(1 + rtol) (+1e-300) per row and channel, naming the rows."""
        lo, hi = {"all": (self.lo, self.hi),
                  "ambient+diffuse": (self.ambient + self.diffuse_lo, self.ambient + self.diffuse_hi),
                  "specular": (self.specular_lo, self.specular_hi)}[part]
        rgb = np.asarray(rgb)
        bad = ~((rgb >= lo * (1 - rtol) - 1e-300) & (rgb <= hi * (1 + rtol) + 1e-300))
        rows = np.flatnonzero(bad.any(axis=1))
        assert rows.size == 0, (f"{part}: rows {rows[:8].tolist()} outside the reference: "
                                f"got {rgb[rows[:3]].tolist()}, expected between {lo[rows[:3]].tolist()} "
                                f"and {hi[rows[:3]].tolist()}")


def type_ambient():
    """The default ambient light: white, intensity 1 (the lecture's I_a)."""
    from explorer import AmbientLight
    return AmbientLight()


# --- the directional albedo of the normalised lobe, by quadrature over the hemisphere ------------

def phong_albedo(alpha_deg: float, h: float, brdf_cos: bool, n: int = 2400) -> float:
    """The fraction of the light arriving at incidence α that the normalised lobe
    N(h)·(r·v)^h (× cos α in the BRDF·cos form) sends into the hemisphere: the outgoing
    ∫ E_s cos θ_v dω over the arriving I·cos α, against π for k_d = 1 (the explorer's units)."""
    a = np.radians(alpha_deg)
    theta = (np.arange(n) + 0.5) / n * np.pi / 2
    phi = (np.arange(2 * n) + 0.5) / (2 * n) * 2 * np.pi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    v = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)
    r = np.array([-np.sin(a), 0.0, np.cos(a)])                     # the mirror of l = (sin α, 0, cos α)
    lobe = (h + 2) / 2 * np.clip(v @ r, 0.0, None) ** h * (np.cos(a) if brdf_cos else 1.0)
    d_omega = np.sin(t) * (np.pi / 2 / n) * (2 * np.pi / (2 * n))
    return float((lobe * np.cos(t) * d_omega).sum() / (np.pi * np.cos(a)))
