"""The specular lobes of the reflection models in the plane of incidence, as numbers and as a plot.

In the plane of incidence (x, z) with n = (0, 0, 1), the light vector l makes the angle α with n
(l on the left: l = (−sin α, 0, cos α)), so the mirrored light vector r = 2n(n·l) − l lies at +α.
For a viewer at angle θ_v from n, v = (sin θ_v, 0, cos θ_v), and each registered model's lobe is
(cos β)^h with its own cos β (:mod:`explorer.core.models`), e.g.

- Phong (1975):       (r·v)^h     = cos^h(θ_v − α)
- Blinn-Phong (1977): (n·h⃗)^h'   with h⃗ = (l + v)/|l + v|, in this plane cos^h'((θ_v − α)/2)

evaluated by the core's own scalar forms and guards (:func:`explorer.core.shading.specular_lobe`:
zero behind the lobe and when n·l ≤ 0).  Both peak at the mirror direction θ_v = α; Blinn's lobe
is about twice as wide at the same exponent, and
:func:`explorer.core.shading.matched_blinn_exponent` makes the widths equal.  The plot shows the
lobe, peak 1; the specular weight k_s or W(α) that multiplies it is named in the legend.

:func:`lobe_plot_svg` draws them as a small polar plot built from plain SVG elements (no scripts, no
fonts to fetch); :func:`lobe_plot_png` draws them with matplotlib (imported only then).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.lights import DirectionalLight
from ..core.material import MAX_SHININESS, Material
from ..core.models import MODELS, cos_beta, reflection_model
from ..core.scene import Scene
from ..core.shading import fresnel, fresnel_rgb, reflect, specular_lobe
from ..core.validation import check_real
from ..core.vectors import normalize

NORMAL = np.array([0.0, 0.0, 1.0])
#: Colours of the lobes — the first view's model, the second's, … — and of the light vector.
LOBE_COLORS, LIGHT_COLOR = ("#1f5fbf", "#d2452b", "#2a8f3a"), "#c99700"
REFINE_SAMPLES, REFINE_STEPS = 48, 4   # half-maximum brackets: 180°/47⁴ ≈ 4e-5°, then interpolated


@dataclass(frozen=True)
class Lobe:
    """One model's lobe: its exponent, values (radii of the polar plot, peak 1) and width.

    ``fwhm_deg`` is the full width at half maximum in θ_v (cut at the horizon ±90°), None when the
    lobe is zero (light behind).  ``weight`` is the factor in front of it at this incidence: k_s,
    or W(α) for a Fresnel model; ``weight_rgb`` W(α) per channel, F = F0 + (1 − F0)(1 − cos α)^5
    with F0 = k_s·C_s, where Fresnel meets a tinted C_s (else None).
    """

    model: str
    shininess: float
    values: np.ndarray
    fwhm_deg: float | None
    weight: float
    weight_rgb: tuple[float, float, float] | None = None

    @property
    def title(self) -> str:
        """The model's name for people."""
        return reflection_model(self.model).title


@dataclass(frozen=True)
class LobeCurves:
    """The lobes sampled over θ_v ∈ [−90°, 90°] (``angles_deg``: ``n`` uniform samples plus the
    mirror direction), one :class:`Lobe` per model, in the order asked for."""

    incidence_deg: float
    angles_deg: np.ndarray
    light: tuple[float, float, float]
    mirror: tuple[float, float, float]
    mirror_deg: float
    lobes: tuple[Lobe, ...]

    def __getitem__(self, model: str) -> Lobe:
        """The lobe of ``model``."""
        for lobe in self.lobes:
            if lobe.model == model:
                return lobe
        raise KeyError(f"no lobe of model {model!r}; these curves have "
                       f"{', '.join(lb.model for lb in self.lobes)}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly: lists of floats, None for an undefined width."""
        def plain(v: Any) -> Any:
            return v.tolist() if isinstance(v, np.ndarray) else list(v) if isinstance(v, tuple) else v
        out = {k: plain(v) for k, v in self.__dict__.items() if k != "lobes"}
        out["lobes"] = [{k: plain(v) for k, v in lb.__dict__.items()} for lb in self.lobes]
        return out


def light_vector(incidence_deg: float) -> np.ndarray:
    """l = (−sin α, 0, cos α): the unit vector to the light, at α from n = (0, 0, 1)."""
    if abs(incidence_deg) == 90.0:                 # grazing light: n·l = 0 exactly, no highlight
        return np.array([-math.copysign(1.0, incidence_deg), 0.0, 0.0])
    a = math.radians(incidence_deg)
    return np.array([-math.sin(a), 0.0, math.cos(a)])


def view_vectors(angles_deg: np.ndarray) -> np.ndarray:
    """v = (sin θ_v, 0, cos θ_v) for each θ_v, shape (N, 3)."""
    t = np.radians(angles_deg)
    return np.stack([np.sin(t), np.zeros_like(t), np.cos(t)], axis=-1)


def lobe_values(model: str, l: np.ndarray, angles_deg: np.ndarray, h: float) -> np.ndarray:
    """(cos β)^h of ``model`` at the view angles θ_v (any shape), by the model's own cos β from
    n·l, n·v and l·v and the core's guards (:func:`~explorer.core.shading.specular_lobe`)."""
    v = view_vectors(np.asarray(angles_deg, dtype=np.float64))
    n_dot_v = np.ascontiguousarray(v[..., 2])
    n_dot_l = np.full(n_dot_v.shape, float(NORMAL @ l))
    c, defined = cos_beta(model, n_dot_l, n_dot_v, v @ l)
    return specular_lobe(np.where(defined, c, 0.0), h, n_dot_l)   # undefined: no highlight


def lobe_curves(material: Material, incidence_deg: float, *,
                models: Sequence[str] = ("phong", "blinn-phong"),
                shininess: Mapping[str, float] | None = None, n: int = 361) -> LobeCurves:
    """Each model's lobe (cos β)^h against θ_v for light at α = ``incidence_deg``.

    h = ``material.shininess``, or ``shininess[model]`` where given (e.g. Blinn's matched h').

    >>> import explorer as ex
    >>> c = lobe_curves(ex.Material(shininess=50), 30.0)
    >>> round(c.mirror_deg, 6), float(c["phong"].values.max())
    (30.0, 1.0)
    >>> c["blinn-phong"].fwhm_deg > c["phong"].fwhm_deg
    True
    """
    if not isinstance(material, Material):
        raise ValueError(f"material must be an explorer.Material, got {material!r}")
    alpha = check_real("incidence_deg", incidence_deg, low=-90.0, high=90.0)
    if isinstance(models, str) or not models or len(set(models)) != len(models):
        raise ValueError(f"models must list different names of {MODELS!r}, got {models!r}")
    entries = [reflection_model(m) for m in models]
    exponents = dict(shininess or {})
    for m, h in exponents.items():
        reflection_model(m)
        check_real(f"shininess of {m}", h, low=0.0, high=8 * MAX_SHININESS)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 3 <= n <= 100_001:
        raise ValueError(f"n must be a whole number of samples in [3, 100001], got {n!r}")
    l = light_vector(alpha)
    r = reflect(l, NORMAL)
    mirror_deg = math.degrees(math.atan2(r[0], r[2]))
    angles = np.union1d(np.linspace(-90.0, 90.0, int(n)), [mirror_deg])
    lobes = []
    for entry in entries:
        h = float(exponents.get(entry.name, material.shininess))
        mat = entry.material(material)
        weight = float(fresnel(mat.ks, np.array(l[2]))) if mat.fresnel else mat.ks
        tinted = mat.fresnel and tuple(mat.specular_color) != (1.0, 1.0, 1.0)
        per_channel = (tuple(float(c) for c in fresnel_rgb(mat.ks, mat.specular_color, np.array(l[2])))
                       if tinted else None)
        lobes.append(Lobe(entry.name, h, lobe_values(entry.name, l, angles, h),
                          _half_max_width(entry.name, l, mirror_deg, h), weight, per_channel))
    return LobeCurves(incidence_deg=alpha, angles_deg=angles, light=_vec(l), mirror=_vec(r),
                      mirror_deg=mirror_deg, lobes=tuple(lobes))


def _half_max_width(model: str, l: np.ndarray, mirror_deg: float, h: float) -> float | None:
    """Full width at half maximum: where lobe(θ) = ½·lobe(mirror), on each side of the peak.

    The lobes fall monotonically away from the mirror direction in this plane, so each crossing
    is bracketed and the bracket narrowed by sampling it (REFINE_SAMPLES points, REFINE_STEPS
    times), then linearly interpolated.  Where the lobe is still above half at the horizon, the
    horizon (±90°) bounds the width.
    """
    peak = float(lobe_values(model, l, np.array([mirror_deg]), h)[0])
    if peak <= 0:
        return None
    half = peak / 2.0
    inside = np.full(2, mirror_deg)                  # brackets [inside, outside]: left, right
    outside = np.array([-90.0, 90.0])
    steps = np.linspace(0.0, 1.0, REFINE_SAMPLES)
    rows = np.arange(2)
    for _ in range(REFINE_STEPS):
        theta = inside[:, None] + (outside - inside)[:, None] * steps       # (2, K)
        values = lobe_values(model, l, theta, h)
        above = values >= half                          # True from the peak until the crossing
        last = np.minimum(np.sum(np.cumprod(above, axis=1), axis=1) - 1, REFINE_SAMPLES - 2)
        last = np.maximum(last, 0)
        inside, outside = theta[rows, last], theta[rows, last + 1]
        v_in, v_out = values[rows, last], values[rows, last + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.clip((v_in - half) / (v_in - v_out), 0.0, 1.0)
    crossing = np.where(v_out >= half, outside, inside + np.nan_to_num(frac) * (outside - inside))
    return float(crossing[1] - crossing[0])


def highlight_incidence_deg(scene: Scene, light_index: int = 0) -> float:
    """α at the point the viewer sees the light's mirror highlight, taken at the focal point f.

    There n = h⃗ bisects l and v, so α = ½·arccos(l·v) with l and v from f.
    """
    lights = scene.lights
    if not lights:
        raise ValueError("the scene has no lights, so there is no angle of incidence")
    if isinstance(light_index, bool) or not isinstance(light_index, int) \
            or not 0 <= light_index < len(lights):
        raise ValueError(f"light_index must be a whole number in [0, {len(lights) - 1}], "
                         f"got {light_index!r}")
    light, f = lights[light_index], np.asarray(scene.camera.focal_point)
    l = (np.asarray(light.to_light) if isinstance(light, DirectionalLight)
         else normalize((np.asarray(light.position) - f)[None])[0])
    v = (-np.asarray(scene.camera.direction) if scene.viewer == "infinite"
         else normalize((np.asarray(scene.camera.position) - f)[None])[0])
    if not l.any():
        return 0.0
    return 0.5 * math.degrees(math.acos(min(1.0, max(-1.0, float(l @ v)))))


def scene_lobe_curves(scene: Scene, light_index: int = 0, *, n: int = 361) -> LobeCurves:
    """:func:`lobe_curves` of the models the scene shows, for its material at
    :func:`highlight_incidence_deg`, each with the exponent the renderer uses (:meth:`Scene.material_for
    <explorer.core.scene.Scene.material_for>`: h, or Blinn's matched h')."""
    models = scene.view.models
    return lobe_curves(scene.material, highlight_incidence_deg(scene, light_index), models=models,
                       shininess={m: scene.material_for(m).shininess for m in models}, n=n)


def _vec(a: np.ndarray) -> tuple[float, float, float]:
    x, y, z = (float(c) + 0.0 for c in a)
    return (x, y, z)


# --- the SVG plot ---------------------------------------------------------------------------------

def lobe_plot_svg(curves: LobeCurves, *, width: int = 360, height: int = 220, labels: bool = True,
                  background: str | None = "white") -> str:
    """A polar plot of both lobes as a self-contained SVG string (plain elements, inline, offline).

    The surface is the horizontal line, n points up, θ_v is measured from n (clockwise positive),
    the radius is the lobe value (1 at the rim).  Draws the guide arcs ½ and 1, n, l, r, one lobe
    per model in :data:`LOBE_COLORS` and a legend line per model, e.g. "Phong (r·v)^h, h = 30".
    """
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, int) or not 60 <= value <= 4000:
            raise ValueError(f"{name} must be a whole number of pixels in [60, 4000], got {value!r}")
    legend_h = (4 + len(curves.lobes) * (max(9, min(14, width // 28)) + 5)) if labels else 0
    font = max(9, min(14, width // 28))
    margin = font // 2 + 4 if labels else 2
    # the arrows reach 1.12, their labels 1.22 of the radius: keep them inside, below the legend
    radius = max(10.0, min((width / 2 - 6) / 1.25, (height - legend_h - margin - 10) / 1.25))
    cx, cy = width / 2, height - 10

    def at(theta_deg: Any, rho: Any) -> tuple[Any, Any]:
        t = np.radians(theta_deg)
        return cx + radius * rho * np.sin(t), cy - radius * rho * np.cos(t)

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" role="img" font-family="sans-serif" '
           f'font-size="{font}">',
           f"<title>Specular lobes at incidence α = {curves.incidence_deg:.1f}°: "
           + "; ".join(f"{reflection_model(lb.model).heading}, h = {lb.shininess:g}" for lb in curves.lobes)
           + "</title>"]
    if background:
        out.append(f'<rect width="{width}" height="{height}" fill="{_attr(background)}"/>')
    for rho in (0.5, 1.0):                                     # guide arcs
        (x0, y0), (x1, y1) = at(-90.0, rho), at(90.0, rho)
        out.append(f'<path d="M{x0:.1f},{y0:.1f} A{radius * rho:.1f},{radius * rho:.1f} 0 0 1 '
                   f'{x1:.1f},{y1:.1f}" fill="none" stroke="#bbb" stroke-dasharray="3,3"/>')
    for lobe, color in zip(curves.lobes, LOBE_COLORS, strict=False):
        xs, ys = at(curves.angles_deg, lobe.values)
        pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in zip(xs.tolist(), ys.tolist(), strict=True))
        out.append(f'<polygon class="lobe-{lobe.model}" points="{cx:.1f},{cy:.1f} {pts}" fill="{color}" '
                   f'fill-opacity="0.18" stroke="{color}" stroke-width="1.6" stroke-linejoin="round"/>')
    out.append(f'<line x1="4" y1="{cy:.1f}" x2="{width - 4}" y2="{cy:.1f}" stroke="#444" '
               'stroke-width="2"/>')                           # the surface
    alpha, mirror = -curves.incidence_deg, curves.mirror_deg
    for theta, color, name, dash in ((0.0, "#444", "n", ""), (alpha, LIGHT_COLOR, "l", ""),
                                     (mirror, "#666", "r", ' stroke-dasharray="5,3"')):
        out.extend(_arrow(at, theta, 1.12, color, dash))
        if labels:
            x, y = at(theta, 1.12 + 0.1)
            out.append(f'<text x="{x:.1f}" y="{y + font / 3:.1f}" text-anchor="middle" fill="{color}" '
                       f'font-style="italic" font-weight="bold">{name}</text>')
    if labels:
        out.extend(_angle_mark(at, alpha, font))
        out.extend(_legend(curves, font))
    out.append("</svg>")
    return "\n".join(out)


def _arrow(at: Any, theta: float, length: float, color: str, dash: str) -> list[str]:
    """A line from the origin to ``length`` along θ, with a filled triangular head."""
    (x0, y0), (x1, y1) = at(0.0, 0.0), at(theta, length)
    dx, dy = x1 - x0, y1 - y0
    size = max(1e-9, math.hypot(dx, dy))
    ux, uy, head = dx / size, dy / size, 7.0
    px, py = -uy * head * 0.45, ux * head * 0.45
    bx, by = x1 - ux * head, y1 - uy * head
    return [f'<line x1="{x0:.1f}" y1="{y0:.1f}" x2="{bx:.1f}" y2="{by:.1f}" stroke="{color}" '
            f'stroke-width="1.8"{dash}/>',
            f'<polygon points="{x1:.1f},{y1:.1f} {bx + px:.1f},{by + py:.1f} {bx - px:.1f},{by - py:.1f}" '
            f'fill="{color}"/>']


def _angle_mark(at: Any, alpha: float, font: int) -> list[str]:
    """The arc from n to l, labelled α = …°."""
    if abs(alpha) < 0.5:
        return []
    (x0, y0), (x1, y1) = at(0.0, 0.3), at(alpha, 0.3)
    arc = at(0.0, 0.0)[1] - y0                                 # 0.3 of the plot's radius
    sweep = 0 if alpha < 0 else 1
    (tx, ty) = at(alpha * 0.6, 0.36)
    anchor = "end" if alpha < 0 else "start"
    return [f'<path d="M{x0:.1f},{y0:.1f} A{arc:.1f},{arc:.1f} 0 0 {sweep} {x1:.1f},{y1:.1f}" '
            f'fill="none" stroke="{LIGHT_COLOR}"/>',
            f'<text x="{tx:.1f}" y="{ty:.1f}" text-anchor="{anchor}" fill="{LIGHT_COLOR}" '
            f'font-size="{font - 1}">α = {-alpha:.0f}°</text>']


def _legend(curves: LobeCurves, font: int) -> list[str]:
    """A legend line per lobe with its swatch: the model, its lobe with the exponent as a
    superscript, h, the half-maximum width, and W(α) where it replaces k_s."""
    out = []
    for row, (lobe, color) in enumerate(zip(curves.lobes, LOBE_COLORS, strict=False)):
        entry = reflection_model(lobe.model)
        y = 6 + row * (font + 5)
        width = "" if lobe.fwhm_deg is None else f", width {lobe.fwhm_deg:.1f}° at ½ max"
        weight = f", W(α) = {lobe.weight:.3g}" if entry.fresnel else ""
        if lobe.weight_rgb is not None:                       # W(α) per channel: F0 = k_s·C_s
            weight = ", F(α) = (" + ", ".join(f"{c:.2g}" for c in lobe.weight_rgb) + ")"
        out.append(f'<rect x="6" y="{y}" width="{font}" height="{font}" fill="{color}" '
                   f'fill-opacity="0.5" stroke="{color}"/>')
        out.append(f'<text class="legend-{lobe.model}" x="{font + 11}" y="{y + font - 1}" fill="#222">'
                   f'{entry.title} ({entry.cosine_symbol})<tspan baseline-shift="super" '
                   f'font-size="{font - 3}">h</tspan>, h = {lobe.shininess:.3g}{width}{weight}</text>')
    return out


def _attr(text: str) -> str:
    """A value safe inside a double-quoted XML attribute."""
    return text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")


# --- the matplotlib plot --------------------------------------------------------------------------

def lobe_plot_png(curves: LobeCurves, *, width: int = 480, height: int = 300, dpi: int = 100,
                  labels: bool = True) -> bytes:
    """The same polar plot as :func:`lobe_plot_svg`, drawn with matplotlib, as PNG bytes.

    The figure is ``width`` × ``height`` pixels at ``dpi``, trimmed to the drawing.
    """
    import io

    from matplotlib.figure import Figure

    for name, value in (("width", width), ("height", height), ("dpi", dpi)):
        if isinstance(value, bool) or not isinstance(value, int) or not 30 <= value <= 4000:
            raise ValueError(f"{name} must be a whole number in [30, 4000], got {value!r}")
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    ax = fig.add_axes((0.04, 0.02, 0.92, 0.8 if labels else 0.96), projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)                 # θ_v clockwise from n: the mirror side is on the right
    ax.set_thetamin(-90)
    ax.set_thetamax(90)
    ax.set_ylim(0, 1.15)
    ax.set_yticks([0.5, 1.0])
    t = np.radians(curves.angles_deg)
    for lobe, color in zip(curves.lobes, LOBE_COLORS, strict=False):
        entry, rho = reflection_model(lobe.model), lobe.values
        label = f"{entry.title} $({entry.tex()})^h$, h = {lobe.shininess:.3g}"
        ax.plot(t, rho, color=color, label=label if labels else None)
        ax.fill(t, rho, color=color, alpha=0.15)
    for theta, color, name in ((0.0, "#444", "n"), (-curves.incidence_deg, LIGHT_COLOR, "l"),
                               (curves.mirror_deg, "#666", "r")):
        ax.annotate("", xy=(math.radians(theta), 1.1), xytext=(0, 0),
                    arrowprops={"arrowstyle": "->", "color": color, "lw": 1.5})
        if labels:
            ax.text(math.radians(theta), 1.2, f"${name}$", color=color, ha="center", va="center")
    if labels:
        fig.legend(loc="upper left", fontsize="small", frameon=False)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight", pad_inches=0.05)
    return buf.getvalue()
