"""Small plots drawn as SVG from numbers the core computed (no matplotlib on the hot path).

:func:`attenuation_svg` draws the lecture's distance compensation f_att = 1/(c1 + c2·d + c3·d²)
against d, with the band of distances from the light to the mesh shaded, so a student sees which
part of the curve actually lights the object.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ...core.shading import attenuation

WIDTH, HEIGHT = 280, 140
LEFT, RIGHT, TOP, BOTTOM = 34, 8, 10, 28
CURVE = "#1565c0"
BAND = "#ffb74d"


def _nice_ceiling(x: float) -> float:
    """The smallest of 1, 2, 5 × 10^k ≥ x."""
    if not math.isfinite(x) or x <= 0:
        return 1.0
    k = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10.0 ** k >= x * (1 - 1e-9):
            return m * 10.0 ** k
    return 10.0 ** (k + 1)


def _num(x: float) -> str:
    return f"{x:.3g}"


def attenuation_svg(c: Sequence[float], d_range: tuple[float, float] | None) -> str:
    """SVG text: f_att(d) for d from 0 to past the mesh's far side, the mesh's [d_near, d_far] shaded.

    >>> "<svg" in attenuation_svg((1.0, 0.0, 0.1), (2.0, 4.0))
    True
    """
    far = d_range[1] if d_range else 5.0
    d_max = _nice_ceiling(max(far * 1.25, 1.0))
    d = np.linspace(0.0, d_max, 121)
    f = attenuation(d, tuple(float(x) for x in c))
    y_max = _nice_ceiling(float(f[d >= 0.02 * d_max].max()))
    pw, ph = WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM

    def px(dv: float) -> float:
        return LEFT + pw * dv / d_max

    def py(fv: float) -> float:
        return TOP + ph * (1.0 - min(fv, y_max) / y_max)

    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" '
             f'viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif" font-size="10">',
             f'<rect width="{WIDTH}" height="{HEIGHT}" fill="white"/>']
    if d_range:
        x0, x1 = px(d_range[0]), px(d_range[1])
        parts.append(f'<rect x="{x0:.1f}" y="{TOP}" width="{max(x1 - x0, 1.5):.1f}" height="{ph}" '
                     f'fill="{BAND}" fill-opacity="0.45"><title>distances from the light to the mesh: '
                     f'{_num(d_range[0])} … {_num(d_range[1])}</title></rect>')
    points = " ".join(f"{px(a):.1f},{py(b):.1f}" for a, b in zip(d, f, strict=True))
    parts += [f'<polyline points="{points}" fill="none" stroke="{CURVE}" stroke-width="2"/>',
              f'<line x1="{LEFT}" y1="{TOP + ph}" x2="{LEFT + pw}" y2="{TOP + ph}" stroke="#444"/>',
              f'<line x1="{LEFT}" y1="{TOP}" x2="{LEFT}" y2="{TOP + ph}" stroke="#444"/>',
              f'<text x="{LEFT - 4}" y="{TOP + 8}" text-anchor="end">{_num(y_max)}</text>',
              f'<text x="{LEFT - 4}" y="{TOP + ph}" text-anchor="end">0</text>',
              f'<text x="{LEFT}" y="{HEIGHT - 14}" text-anchor="middle">0</text>',
              f'<text x="{LEFT + pw}" y="{HEIGHT - 14}" text-anchor="end">{_num(d_max)}</text>',
              f'<text x="{LEFT + pw / 2}" y="{HEIGHT - 3}" text-anchor="middle">distance d</text>',
              f'<text x="{LEFT + 6}" y="{TOP + 10}" fill="{CURVE}">1/(c1 + c2·d + c3·d²)</text>']
    parts.append("</svg>")
    return "".join(parts)


def svg_data_url(svg: str) -> str:
    """SVG text → ``data:image/svg+xml;base64,…`` for an ``<img>``."""
    return "data:image/svg+xml;base64," + base64.b64encode(svg.encode("utf-8")).decode("ascii")


class AttenuationPlots:
    """Per point light of a scene: the plot of 1/(c1 + c2·d + c3·d²) with the mesh's distances.

    The distance range [d_near, d_far] from each point light to the mesh's vertices is cached per
    mesh and light positions (a slider of c1, c2 or c3 re-draws only the curve); the plots are
    drawn again only when what they show changes (the mesh or a light).
    """

    def __init__(self) -> None:
        self._ranges: dict[Any, list[tuple[float, float] | None]] = {}
        self._drawn: Any = None

    def updates(self, scene: Any) -> dict[str, Any]:
        """Page-state updates ``l{i}_att_plot`` (an SVG data URL) and ``l{i}_att_text`` per light;
        none when the plots already show ``scene``'s lights and mesh."""
        key = (scene.mesh, scene.lights)
        if key == self._drawn:
            return {}
        self._drawn = key
        ranges = self._distance_ranges(scene)
        out: dict[str, Any] = {}
        for i, light in enumerate(scene.lights):
            if light.kind != "point":
                out[f"l{i}_att_plot"], out[f"l{i}_att_text"] = "", "directional: no attenuation"
                continue
            r = ranges[i]
            out[f"l{i}_att_plot"] = svg_data_url(attenuation_svg(light.attenuation, r))
            out[f"l{i}_att_text"] = "" if r is None else f"mesh at d = {r[0]:.3g} … {r[1]:.3g}"
        return out

    def _distance_ranges(self, scene: Any) -> list[tuple[float, float] | None]:
        from ...renderer.meshes import build_mesh

        key = (scene.mesh, tuple(getattr(light, "position", None) for light in scene.lights))
        if key not in self._ranges:
            points = np.asarray(build_mesh(scene.mesh).points, dtype=np.float64)
            out: list[tuple[float, float] | None] = []
            for light in scene.lights:
                if light.kind != "point":
                    out.append(None)
                    continue
                d = np.linalg.norm(points - np.asarray(light.position), axis=1)
                out.append((float(d.min()), float(d.max())))
            if len(self._ranges) > 32:
                self._ranges.clear()
            self._ranges[key] = out
        return self._ranges[key]
