"""The directional albedo: what fraction of the light arriving at incidence α a material reflects.

For light arriving from α (with I = 1, from a directional light) a unit of surface receives cos α;
it sends out ∫ E(v) cos θ_v dω over the hemisphere of viewing directions v.  In the explorer's
units (Lambert's E_d = I·C_d·k_d·cos α sends out π·k_d·cos α), the fraction reflected is

    ρ(α) = ∫ E(v) cos θ_v dω / (π·cos α)

— k_d for Lambert's term at every α, and for the whole material at most k_d + k_s if it
conserves energy (the lecture's consistency rule read as a statement about light: the "white
furnace" test of physically based rendering, Disney's BRDF Explorer draws the same curve).

:func:`directional_albedo` evaluates E with the core itself (``ex.shade``, the current model and
switches: the lecture's form, N(h), the BRDF·cos form, W(α)), on the material made white
(C_d = C_s = 1: the fraction of white light, comparable with k_d + k_s), by the midpoint rule on a
grid of viewing directions: the surface z = 0 at points on the unit hemisphere below a local eye
at the origin, so each point sees its own v.  :func:`albedo_plot_svg` draws ρ against α with the
k_d + k_s line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..core.integrated import shade
from ..core.lights import AmbientLight, DirectionalLight
from ..core.material import Material
from ..core.scene import Scene

#: The angles of incidence of the curve, degrees (90° itself receives no light: 89.5° is the last).
ANGLES_DEG = np.array([*range(0, 90, 5), 87.0, 89.5])
#: The viewing-direction grid: θ_v and φ_v cells (φ over a half turn: the plane of incidence is a
#: mirror plane of every model here).
THETA_CELLS, PHI_CELLS = 90, 90


@dataclass(frozen=True)
class AlbedoCurve:
    """ρ(α) of one model at :attr:`angles_deg`, and the consistency bound k_d + k_s."""

    model: str
    angles_deg: np.ndarray
    albedo: np.ndarray
    bound: float

    @property
    def largest(self) -> float:
        return float(self.albedo.max())


def _viewing_grid() -> tuple[np.ndarray, np.ndarray]:
    """(unit v per cell, the cell's cos θ_v·dω·2 — both halves of φ), midpoint rule."""
    dt, dp = (math.pi / 2) / THETA_CELLS, math.pi / PHI_CELLS
    theta = (np.arange(THETA_CELLS) + 0.5) * dt
    phi = (np.arange(PHI_CELLS) + 0.5) * dp
    t, p = np.meshgrid(theta, phi, indexing="ij")
    v = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1).reshape(-1, 3)
    weight = (np.cos(t) * np.sin(t) * dt * dp * 2.0).reshape(-1)
    return v, weight


def white(material: Material) -> Material:
    """The material with C_d = C_s = 1: its albedo is then comparable with k_d + k_s."""
    return replace(material, color=(1.0, 1.0, 1.0), specular_color=(1.0, 1.0, 1.0))


def directional_albedo(material: Material, model: str = "phong",
                       angles_deg: np.ndarray = ANGLES_DEG) -> AlbedoCurve:
    """ρ(α) = ∫ E(v) cos θ_v dω / (π cos α) for the white ``material`` shaded with ``model``.

    >>> curve = directional_albedo(Material(ka=0.0, kd=0.6, ks=0.0))
    >>> [round(float(x), 3) for x in curve.albedo[[0, -1]]], curve.bound
    ([0.6, 0.6], 0.6)
    """
    mat = white(material)
    v, weight = _viewing_grid()
    points, normals = -v, np.tile([0.0, 0.0, 1.0], (v.shape[0], 1))     # eye at 0: each sees its v
    dark = AmbientLight(intensity=0.0)
    rho = []
    for alpha in np.radians(np.asarray(angles_deg, dtype=np.float64)):
        light = DirectionalLight(direction=(-math.sin(alpha), 0.0, -math.cos(alpha)))
        e = shade(points, normals, mat, [light], eye=(0.0, 0.0, 0.0), model=model, ambient=dark)
        rho.append(float(e[:, 0] @ weight) / (math.pi * math.cos(alpha)))
    return AlbedoCurve(model=model, angles_deg=np.asarray(angles_deg, dtype=np.float64),
                       albedo=np.array(rho), bound=float(mat.kd + mat.ks))


def scene_albedo(scene: Scene, model: str | None = None) -> AlbedoCurve:
    """The curve of ``scene``'s material as ``model`` (default: its first view) shades it
    (Blinn's matched exponent included: :meth:`Scene.material_for`)."""
    model = model or scene.view.models[0]
    return directional_albedo(scene.material_for(model), model)


def albedo_plot_svg(curve: AlbedoCurve, *, width: int = 360, height: int = 200) -> str:
    """ρ against α (0–90°) as a self-contained SVG, with the dashed line k_d + k_s."""
    left, right, top, bottom = 40, 10, 12, 30
    top_value = max(1.0, curve.bound, curve.largest) * 1.08
    x = lambda a: left + (width - left - right) * a / 90.0                          # noqa: E731
    y = lambda r: top + (height - top - bottom) * (1.0 - r / top_value)             # noqa: E731
    pts = " ".join(f"{x(a):.1f},{y(r):.1f}" for a, r in zip(curve.angles_deg, curve.albedo, strict=True))
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" role="img" font-family="sans-serif" font-size="11">',
           f"<title>Directional albedo of {curve.model} against the angle of incidence</title>",
           f'<rect width="{width}" height="{height}" fill="white"/>']
    for tick in (0.0, 0.5, 1.0, 1.5, 2.0):
        if tick <= top_value:
            out.append(f'<line x1="{left}" y1="{y(tick):.1f}" x2="{width - right}" y2="{y(tick):.1f}" '
                       f'stroke="#ddd"/><text x="{left - 4}" y="{y(tick) + 4:.1f}" text-anchor="end">'
                       f'{tick:g}</text>')
    for a in (0, 30, 60, 90):
        out.append(f'<text x="{x(a):.1f}" y="{height - bottom + 14}" text-anchor="middle">{a}°</text>')
    out.append(f'<text x="{(left + width - right) / 2:.1f}" y="{height - 3}" text-anchor="middle">'
               "angle of incidence α</text>")
    out.append(f'<line class="albedo-bound" x1="{left}" y1="{y(curve.bound):.1f}" x2="{width - right}" '
               f'y2="{y(curve.bound):.1f}" stroke="#c62828" stroke-dasharray="5,4"/>'
               f'<text x="{width - right - 2}" y="{y(curve.bound) - 4:.1f}" text-anchor="end" '
               f'fill="#c62828">k_d + k_s = {curve.bound:.3g}</text>')
    out.append(f'<polyline class="albedo-curve" points="{pts}" fill="none" stroke="#1565c0" '
               'stroke-width="2"/>')
    out.append("</svg>")
    return "".join(out)


def albedo_text(curve: AlbedoCurve) -> str:
    """One line for the card: ρ at normal incidence, at 60°, 87° and 89.5°, and the bound."""
    def at(a: float) -> float:
        return float(np.interp(a, curve.angles_deg, curve.albedo))
    over = "" if curve.largest <= curve.bound * (1 + 1e-3) else \
        f" — above k_d + k_s: it reflects more light than the rule allows (largest {curve.largest:.3g})"
    return (f"reflected fraction ρ(α), colours white: {at(0):.3g} at 0°, {at(60):.3g} at 60°, "
            f"{at(87):.3g} at 87°, {at(89.5):.3g} at 89.5°; k_d + k_s = {curve.bound:.3g}{over}")
