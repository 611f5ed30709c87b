"""The pixel probe: every quantity of the lecture at one shaded point, computed by the core.

For a surface point p with unit normal n, a viewer and lights i (all vectors in world space):

- v = (eye − p)/|eye − p| (local viewer) or v = −(view direction) (viewer at infinity)
- l_i = (L_i − p)/d_i with d_i = |L_i − p| (point light), or l_i = −direction (directional, d = ∞)
- r_i = 2n(n·l_i) − l_i (:func:`~explorer.core.shading.reflect`),
  h⃗_i = (l_i + v)/|l_i + v| (:func:`~explorer.core.shading.halfway`)
- cos α_i = max(0, n·l_i);  cos β_i = r_i·v (Phong) or n·h⃗_i (Blinn-Phong)
- E_a = I_a·C_d·k_a,  E_d,i = I_i·C_d·k_d·cos α_i,  E_s,i = I_i·C_s·k_s·(cos β_i)^h
  (k_s → W(α_i) = k_s + (1 − k_s)(1 − cos α_i)^5 with Fresnel)
- f_att,i = 1/(c1 + c2·d_i + c3·d_i²)
- E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i

Every term comes from :mod:`explorer.core.shading`, and only the terms :func:`explorer.core.plan` keeps are
counted, so the probe's E equals :func:`explorer.shade` at that point.  For a rendered pixel
(:func:`probe`) the renderer's :meth:`Frame.sample` says which points the pixel was computed from:
one surface point (per-pixel shading), the face centroid (flat) or the three vertices blended with
barycentric weights w_j (per-vertex, Gouraud): E = Σ_j w_j·E(p_j).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..core.evaluate import term_colors, term_weights
from ..core.lights import DirectionalLight
from ..core.models import reflection_model
from ..core.plan import ShadingPlan
from ..core.scene import Scene
from ..core.shading import attenuation, fresnel, fresnel_rgb, halfway, reflect, specular_lobe
from ..core.validation import Vector3, check_choice, check_vector
from ..core.vectors import normalize

SUBSCRIPTS = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")
SAMPLE_NAMES = {"point": "surface point", "pixel": "surface point", "flat": "face centroid",
                "vertex": "vertex", "reference": "surface point"}


@dataclass(frozen=True)
class LightProbe:
    """One light at one point: its vectors, scalar products and E_d,i, E_s,i, f_att,i.

    ``d`` is None for a directional light (at infinity).  ``cos_beta`` is the model's r·v or n·h⃗,
    ``lobe`` = (cos β)^h with the core's guards, ``specular_weight`` = k_s or W(α).  A term the plan
    skips (light off, k_s = 0, …) is reported as zero with ``diffuse_on``/``specular_on`` False.
    """

    index: int
    kind: str
    active: bool
    skipped_because: str | None
    l: Vector3
    d: float | None
    n_dot_l: float
    cos_alpha: float
    r: Vector3
    r_dot_v: float
    h: Vector3
    n_dot_h: float
    cos_beta: float
    lobe: float
    specular_weight: float
    attenuation: str
    f_att: float
    diffuse_on: bool
    specular_on: bool
    E_d: Vector3
    E_s: Vector3
    contribution: Vector3  #: (E_d,i + E_s,i)·f_att,i
    #: W(α) per channel, F = F0 + (1 − F0)(1 − cos α)^5 with F0 = k_s·C_s (None: one W(α) or k_s)
    fresnel_rgb: Vector3 | None = None

    @property
    def incidence_deg(self) -> float:
        """α_i = arccos(n·l_i) in degrees (> 90° means the light is behind the surface)."""
        return math.degrees(math.acos(min(1.0, max(-1.0, self.n_dot_l))))


@dataclass(frozen=True)
class SampleProbe:
    """All quantities at one surface point: p, n, v, E_a, one :class:`LightProbe` per light, E."""

    point: Vector3
    normal: Vector3
    v: Vector3
    E_a: Vector3
    lights: tuple[LightProbe, ...]
    total: Vector3


@dataclass(frozen=True)
class ProbeResult:
    """What a pixel (or a point) was computed from, term by term: E = Σ_j w_j·E(p_j).

    ``shading`` is "pixel", "vertex", "flat" (from a frame) or "point" (:func:`probe_point`);
    ``samples`` has one entry (pixel, flat, point) or three (vertex); ``shininess`` is the exponent
    the model used (Blinn's matched h' when the scene asks for it).
    """

    model: str
    shading: str
    viewer: str
    shininess: float
    samples: tuple[SampleProbe, ...]
    weights: tuple[float, ...]
    total: Vector3
    fresnel: bool = False  #: k_s replaced by W(α)
    pixel: tuple[int, int] | None = None
    normalization: float = 1.0   #: N(h) on the lobe (1: not normalised)
    brdf_cos: bool = False       #: E_s × cos α (and E_d × (1 − W(α)) with Fresnel)
    triangle: int | None = None

    @property
    def sample(self) -> SampleProbe:
        """The first (for pixel, flat and point probes: the only) sample."""
        return self.samples[0]

    def as_rows(self) -> list[tuple[str, str]]:
        """(symbol, value) rows for a table in the lecture's notation, e.g. ("n·l₁", "0.832")."""
        rows = [("model", f"{reflection_model(self.model).heading}, h = {fmt(self.shininess)}"),
                ("shading", {"point": "at a point", "pixel": "per pixel (Phong shading)",
                             "flat": "flat (per face)", "vertex": "per vertex (Gouraud)",
                             "reference": "analytic reference surface"}
                 [self.shading])]
        if self.normalization != 1.0:
            rows.append(("lobe normalised", f"N(h) = {reflection_model(self.model).normalization_text}"
                                            f" = {fmt(self.normalization)}"))
        if self.brdf_cos:
            rows.append(("BRDF·cos form", "E_s × cos α" + (", E_d × (1 − W(α))" if self.fresnel else "")))
        if self.pixel is not None:
            rows.append(("pixel", f"row {self.pixel[0]}, column {self.pixel[1]}"))
        several = len(self.samples) > 1
        for j, (s, w) in enumerate(zip(self.samples, self.weights, strict=True)):
            name = SAMPLE_NAMES[self.shading]
            if several:
                rows.append((f"{name} {j + 1}", f"weight w{str(j + 1).translate(SUBSCRIPTS)} = {fmt(w)}"))
            elif self.shading != "point":
                rows.append((name, ""))
            rows.extend(_sample_rows(s, self.model, self.fresnel))
        if several:
            rows.append(("E = Σ w·E(vertex)", fmt_vec(self.total)))
        return rows

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly dict (floats, lists, None; no NaN) for trame state; includes ``rows``."""
        out = _plain(self)
        out["rows"] = [list(r) for r in self.as_rows()]
        return out


def fmt(x: float) -> str:
    """A number for people: 4 significant digits, no "-0"."""
    s = f"{x:.4g}"
    return "0" if s in ("-0", "0") else s


def fmt_vec(v: Vector3) -> str:
    """(x, y, z) with :func:`fmt` numbers."""
    return "(" + ", ".join(fmt(x) for x in v) + ")"


def _sample_rows(s: SampleProbe, model: str, fresnel_on: bool) -> list[tuple[str, str]]:
    rows = [("p", fmt_vec(s.point)), ("n", fmt_vec(s.normal)), ("v", fmt_vec(s.v)),
            ("E_a = I_a·C_d·k_a", fmt_vec(s.E_a))]
    for lp in s.lights:
        i = str(lp.index + 1).translate(SUBSCRIPTS)
        if not lp.active:
            rows.append((f"light {lp.index + 1} ({lp.kind})", f"skipped — {lp.skipped_because}"))
            continue
        terms = " + ".join(t for t, on in (("E_d", lp.diffuse_on), ("E_s", lp.specular_on)) if on)
        rows.append((f"light {lp.index + 1} ({lp.kind})", terms))
        rows += [(f"l{i}", fmt_vec(lp.l)), (f"d{i}", "∞" if lp.d is None else fmt(lp.d)),
                 (f"n·l{i} = cos α{i}", f"{fmt(lp.n_dot_l)} (α{i} = {lp.incidence_deg:.1f}°)"),
                 (f"r{i} = 2n(n·l{i}) − l{i}", fmt_vec(lp.r)), (f"r{i}·v", fmt(lp.r_dot_v)),
                 (f"h⃗{i} = (l{i}+v)/|l{i}+v|", fmt_vec(lp.h)), (f"n·h⃗{i}", fmt(lp.n_dot_h)),
                 (f"({reflection_model(model).text(i)})^h", fmt(lp.lobe)),
                 _weight_row(lp, i, fresnel_on),
                 (f"f_att,{lp.index + 1} = 1/(c1+c2·d+c3·d²)", fmt(lp.f_att)),
                 (f"E_d,{lp.index + 1}", fmt_vec(lp.E_d)), (f"E_s,{lp.index + 1}", fmt_vec(lp.E_s)),
                 (f"(E_d,{lp.index + 1} + E_s,{lp.index + 1})·f_att", fmt_vec(lp.contribution))]
    rows.append(("E = E_a + Σ (E_d + E_s)·f_att", fmt_vec(s.total)))
    return rows


def _weight_row(lp: LightProbe, i: str, fresnel_on: bool) -> tuple[str, str]:
    """The specular weight's row: k_s, W(α), or W(α) per channel (a tinted C_s) as RGB."""
    if lp.fresnel_rgb is not None:
        return (f"F(α{i}) = F0 + (1−F0)(1−cos α{i})⁵, F0 = k_s·C_s", fmt_vec(lp.fresnel_rgb))
    return (f"W(α{i}) = k_s + (1−k_s)(1−cos α{i})⁵" if fresnel_on else "k_s", fmt(lp.specular_weight))


def _plain(obj: Any) -> Any:
    """Dataclasses → dicts, tuples → lists, numpy scalars → float; refuses NaN/inf."""
    if hasattr(obj, "__dataclass_fields__"):
        return {f.name: _plain(getattr(obj, f.name)) for f in fields(obj)}
    if isinstance(obj, (tuple, list)):
        return [_plain(x) for x in obj]
    if isinstance(obj, (bool, str, int)) or obj is None:
        return obj
    x = float(obj)
    if not math.isfinite(x):
        raise ValueError(f"probe value {x} is not finite")
    return x


# --- computing ------------------------------------------------------------------------------------

def scene_plan(scene: Scene, model: str = "phong") -> ShadingPlan:
    """The :class:`~explorer.core.plan.ShadingPlan` the renderer uses: :meth:`Scene.plan
    <explorer.core.scene.Scene.plan>` (with Blinn's matched exponent where the view asks for it)."""
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an explorer.Scene, got {scene!r}")
    reflection_model(model)                               # a clear error for an unknown model
    return scene.plan(model)


def probe_point(scene: Scene, point: Any, normal: Any, model: str = "phong") -> ProbeResult:
    """Every term of E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i at one surface ``point`` with ``normal``.

    Equals ``explorer.shade([point], [normal], …)`` for the scene's material, lights and viewer.

    >>> import explorer as ex
    >>> scene = ex.Scene(material=ex.Material(color=(1, 1, 1), ka=0.1, kd=0.5, ks=0.4, shininess=10),
    ...                  lights=(ex.DirectionalLight(direction=(0, 0, -1)),),
    ...                  camera=ex.Camera(position=(0, 0, 5)), viewer="infinite")
    >>> r = probe_point(scene, (0, 0, 0), (0, 0, 1))
    >>> r.sample.lights[0].n_dot_l, r.sample.lights[0].r_dot_v, r.total
    (1.0, 1.0, (1.0, 1.0, 1.0))
    """
    p = scene_plan(scene, model)
    point = np.asarray(check_vector("point", point), dtype=np.float64)
    normal = np.asarray(check_vector("normal", normal), dtype=np.float64)
    return probe_with_plan(p, point[None], normal[None], (1.0,), shading="point")


def probe_with_plan(p: ShadingPlan, points: np.ndarray, normals: np.ndarray,
                    weights: Any = (1.0,), *, shading: str = "point",
                    pixel: tuple[int, int] | None = None, triangle: int | None = None) -> ProbeResult:
    """Probe the k points (k, 3) with normals (k, 3) blended with ``weights`` (k,), following ``p``."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    w = np.asarray(weights, dtype=np.float64).reshape(-1)
    if not (len(points) == len(normals) == len(w) >= 1):
        raise ValueError(f"points, normals and weights must have the same length k >= 1, got "
                         f"{len(points)}, {len(normals)} and {len(w)}")
    check_choice("shading", shading, tuple(SAMPLE_NAMES))
    samples = tuple(_probe_sample(p, points[j], normals[j]) for j in range(len(points)))
    total = sum(wj * np.asarray(s.total) for wj, s in zip(w, samples, strict=True))
    return ProbeResult(model=p.model, shading=shading, viewer=p.viewer,
                       shininess=float(p.material.shininess), fresnel=p.material.fresnel,
                       normalization=float(p.normalization), brdf_cos=p.brdf_cos,
                       samples=samples,
                       weights=tuple(float(x) for x in w), total=_vec(total), pixel=pixel,
                       triangle=None if triangle is None else int(triangle))


def probe(frame: Any, row: int, col: int) -> ProbeResult | None:
    """The probe of a rendered pixel: what ``frame.rgb[row, col]`` was computed from, term by term.

    Uses ``frame.sample(row, col)`` (points, normals, barycentric weights) and ``frame.plan``;
    returns None for a background pixel.  The result's ``total`` equals ``frame.rgb[row, col]``.
    """
    height, width = frame.rgb.shape[:2]
    for name, value, size in (("row", row, height), ("col", col, width)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < size:
            raise ValueError(f"{name} must be a whole number in [0, {size - 1}], got {value!r}")
    sample = frame.sample(int(row), int(col))
    if sample is None:
        return None
    # a degenerate face has no normal (0/0 when the renderer normalizes it): shaded as n = 0
    normals = np.nan_to_num(np.asarray(sample.normals, dtype=np.float64), nan=0.0)
    return probe_with_plan(frame.plan, sample.points, normals, sample.weights,
                           shading=frame.shading, pixel=(int(row), int(col)),
                           triangle=getattr(sample, "triangle", None))


def _probe_sample(p: ShadingPlan, point: np.ndarray, normal: np.ndarray) -> SampleProbe:
    """E_a and each light's terms at one point, summed as E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i.

    The terms are the core's own: the term weights W and colours C of
    :func:`~explorer.core.evaluate.term_weights` and :func:`~explorer.core.evaluate.term_colors`
    at this point, the numbers the renderer composes (E = Wᵀ·C).  The vectors and scalar products
    beside them (l, r, h⃗, n·l, r·v, n·h⃗, d, f_att, the lobe) explain where the weights come from.
    """
    n = _unit(normal)                                      # unit normal (zero stays zero)
    if p.viewer == "infinite":
        v = np.asarray(p.view_vector, dtype=np.float64)
    else:
        v = _unit(np.asarray(p.eye, dtype=np.float64) - point)
    w = term_weights([p], _columns(point), _columns(normal))[0][:, 0]
    terms = iter(w[:, None] * term_colors(p))              # one RGB row per term, in the plan's order
    e_a = next(terms) if p.ambient else np.zeros(3)
    lights = tuple(_probe_light(p, i, point, n, v, terms) for i in range(len(p.lights)))
    total = e_a + sum((np.asarray(lp.contribution) for lp in lights), np.zeros(3))
    return SampleProbe(point=_vec(point), normal=_vec(n), v=_vec(v), E_a=_vec(e_a), lights=lights,
                       total=_vec(total))


def _probe_light(p: ShadingPlan, i: int, point: np.ndarray, n: np.ndarray, v: np.ndarray,
                 terms: Iterator[np.ndarray]) -> LightProbe:
    """Light i at the point: its vectors for the reader, and its terms taken from ``terms``
    (the core's attenuated E_d,i·f_att,i and E_s,i·f_att,i, when the plan has them)."""
    lp, light, mat = p.lights[i], p.light_sources[i], p.material
    if isinstance(light, DirectionalLight):
        l, d, f_att = np.asarray(light.to_light), None, 1.0   # at infinity: no compensation
    else:
        to_light = np.asarray(light.position) - point          # L − p
        d = float(np.linalg.norm(to_light))
        l = _unit(to_light)                                    # d = 0: l undefined → 0, no light
        if lp.attenuation == "constant":                       # c2 = c3 = 0: the plan's 1/c1,
            f_att = lp.scale                                   # folded into I when shading
        else:
            f_att = float(attenuation(d, light.attenuation))   # 1/(c1 + c2·d + c3·d²)
    n_dot_l = float(n @ l)
    r = reflect(l, n)                                          # r = 2n(n·l) − l
    hv = halfway(l, v)                                         # h⃗ = (l + v)/|l + v|
    r_dot_v, n_dot_h = float(r @ v), float(n @ hv)
    cos_beta = _cos_beta(p, n_dot_l, float(n @ v), float(l @ v))
    if not v.any():                                            # viewer at the point: v undefined
        cos_beta = 0.0
    lobe = float(specular_lobe(cos_beta, mat.shininess, n_dot_l))
    weight = float(fresnel(mat.ks, n_dot_l)) if mat.fresnel else mat.ks
    e_d = next(terms) if lp.diffuse else np.zeros(3)           # E_d,i·f_att,i
    e_s = next(terms) if lp.specular else np.zeros(3)          # E_s,i·f_att,i
    per_channel = None
    if lp.specular and p.fresnel_per_channel:                  # its second row: (1 − C_s)·(1 − cos α)⁵
        e_s = e_s + next(terms)
        per_channel = _vec(fresnel_rgb(mat.ks, mat.specular_color, np.array(n_dot_l)))
    return LightProbe(
        index=i, kind=light.kind, active=lp.active, skipped_because=lp.skipped_because, l=_vec(l),
        d=d, n_dot_l=n_dot_l, cos_alpha=max(0.0, n_dot_l), r=_vec(r), r_dot_v=r_dot_v, h=_vec(hv),
        n_dot_h=n_dot_h, cos_beta=cos_beta, lobe=lobe, specular_weight=float(weight),
        attenuation=lp.attenuation, f_att=f_att, diffuse_on=lp.diffuse, specular_on=lp.specular,
        E_d=_vec(e_d / f_att), E_s=_vec(e_s / f_att), contribution=_vec(e_d + e_s),
        fresnel_rgb=per_channel)


def _cos_beta(p: ShadingPlan, n_dot_l: float, n_dot_v: float, l_dot_v: float) -> float:
    """cos β of the plan's model (r·v, n·h⃗, …) by the core's own scalar form; 0 where undefined."""
    c, defined = p.reflection.cosine(n_dot_l, n_dot_v, l_dot_v)
    return float(c) if defined else 0.0


def _columns(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One point as the core's three float64 columns."""
    a = np.asarray(a, dtype=np.float64).reshape(3)
    return a[0:1].copy(), a[1:2].copy(), a[2:3].copy()


def _unit(a: np.ndarray) -> np.ndarray:
    """a/|a| for one vector (the zero vector stays zero), by the core's normalize."""
    return normalize(a[None])[0]


def _vec(a: Any) -> Vector3:
    x, y, z = (float(c) + 0.0 for c in np.asarray(a, dtype=np.float64).reshape(3))
    return (x, y, z)
