"""A compiled reference pipeline — a benchmark yardstick, **not** the product's renderer or lighting.

    python -m explorer.benchmarks.compiled [--repeat N] [--size W H] [--resolution R]

What a per-pixel frame costs when written as plain compiled loops on **one thread**, without VTK
and without numpy passes: the renderer's own compiled z-buffer draws the triangle ids
(:func:`explorer.renderer.zbuffer.draw`, with the renderer's camera matrices and clipping
range), then one loop here reconstructs each covered pixel's
point and normal from perspective-correct barycentric weights, and lights it with the lecture's
E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i (Phong or Blinn-Phong; point lights with
f_att = 1/(c1 + c2·d + c3·d²), directional lights; a local viewer or one at infinity).

**The lighting here is a plain per-pixel loop** (:func:`_light`), written so that the real
renderer has something compiled to be measured against; the formulas it calls are the core's own
compiled scalar definitions (:mod:`explorer.core.pointwise`, the cosines of
:mod:`explorer.core.models`), so the package has one copy of the maths.  Nothing in the package
imports this module.  It covers what the
benchmark scene needs — no Fresnel W(α), no normalised lobe, no BRDF·cos form (such scenes are
refused).  Back faces are culled where the renderer culls them.  The loops
are plain scalar code in IEEE arithmetic (no fast-math, no SIMD): per pixel the shading is bound
by the latency of sqrt, division and libm's pow, which numpy's passes run vectorised.

:func:`main` times the renderer's per-pixel frame (``Renderer.render_models``, one model, a new
camera each time so nothing is cached) and this pipeline alternately, after a warm-up that
compiles the loops, and prints medians and their ratio (issue 15's goal: renderer ≤ 1.5×
reference).  ``tests/study/test_bench_compiled.py`` checks that both give the same image.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

import explorer as ex
from explorer.benchmarks.render import orbit, scene
from explorer.benchmarks.shade import machine
from explorer.core.jit import njit
from explorer.core.lights import DirectionalLight
from explorer.core.models import n_dot_halfway, r_dot_v
from explorer.core.pointwise import (
    attenuation,
    cos_alpha,
    dot,
    lobe,
    lobe_cutoff,
    towards_light,
    towards_viewer,
    unit,
)
from explorer.renderer.meshes import build_mesh
from explorer.renderer.projection import camera_matrices, clipping_range
from explorer.renderer.reconstruct import triangle_table
from explorer.renderer.render import Renderer
from explorer.renderer.zbuffer import default_raster, draw, edge, mesh_arrays

#: The goal of issue 15: the renderer's per-pixel frame at most this many times the reference's.
GOAL_RATIO = 1.5
#: Columns of the light table: kind (0 point, 1 directional), position or unit l, c1, c2, c3,
#: I·C_d·k_d (3), I·C_s·k_s (3).
LIGHT_COLUMNS = 13


@dataclass(frozen=True, eq=False)
class Mesh:
    """The reference's copy of a mesh: vertices, unit vertex normals, corners, culling."""

    points: np.ndarray          # (V, 3) float64
    normals: np.ndarray         # (V, 3) float64
    corners: np.ndarray         # (T, 3) int64
    bounds: tuple[float, ...]   # xmin, xmax, ymin, ymax, zmin, zmax
    cull: str                   # "none", "back" or "front" — as the renderer decides


@dataclass(frozen=True, eq=False)
class Lighting:
    """A scene's lighting for one model, packed for the compiled loop (colours pre-multiplied)."""

    lights: np.ndarray          # (L, LIGHT_COLUMNS)
    ambient: np.ndarray         # (3,) I_a·C_d·k_a
    shininess: float
    blinn: bool
    local: bool
    viewer: np.ndarray          # (3,) the eye (local) or the unit v towards the viewer (infinite)


def mesh_of(s: ex.Scene) -> Mesh:
    """The scene's mesh as the renderer prepares it (same vertices, normals and corners)."""
    prepared = build_mesh(s.mesh)
    table = triangle_table(prepared)
    points, corners, bounds = mesh_arrays(prepared)
    return Mesh(points=points, normals=np.ascontiguousarray(np.stack(table.normals, axis=1)),
                corners=corners, bounds=bounds, cull=table.cull)


def lighting_of(s: ex.Scene, model: str) -> Lighting:
    """The material, lights and viewer of ``s`` shaded with ``model`` ("phong" or "blinn-phong")."""
    if model not in ("phong", "blinn-phong"):
        raise ValueError(f"the reference shades phong or blinn-phong, not {model!r}")
    mat = s.material_for(model)
    if mat.fresnel or mat.normalized or mat.brdf_cos:
        raise ValueError("the reference has no Fresnel, normalised lobe or BRDF·cos form")
    rows = []
    for light in s.lights:
        if not light.enabled:
            continue
        radiance = light.radiance
        diffuse = radiance * np.asarray(mat.color) * mat.kd
        specular = radiance * np.asarray(mat.specular_color) * mat.ks
        if isinstance(light, DirectionalLight):
            head = [1.0, *light.to_light, 1.0, 0.0, 0.0]
        else:
            head = [0.0, *light.position, *light.attenuation]
        rows.append([*head, *diffuse, *specular])
    lights = np.array(rows, dtype=np.float64).reshape(-1, LIGHT_COLUMNS)
    ambient = s.ambient.radiance * np.asarray(mat.color) * mat.ka
    local = s.viewer == "local"
    d = np.asarray(s.camera.direction, dtype=np.float64)
    viewer = np.asarray(s.camera.position, dtype=np.float64) if local else -d / np.linalg.norm(d)
    return Lighting(lights=lights, ambient=np.asarray(ambient, dtype=np.float64),
                    shininess=float(mat.shininess), blinn=model == "blinn-phong", local=local,
                    viewer=viewer)


# --- the compiled loops -----------------------------------------------------------------------

# The lighting calls the core's compiled scalar formulas; compiled without a cache, because numba's
# cache would not notice when those (in another module) change (see explorer.core.jit).

@njit(nogil=True, inline="always", error_model="numpy", cache=False)
def _light(px: float, py: float, pz: float, nx: float, ny: float, nz: float, vx: float, vy: float,
           vz: float, has_v: bool, n_dot_v: float, lights: np.ndarray, k: int, shininess: float,
           cutoff: float, blinn: bool) -> tuple[float, float]:
    """Light k at one point (unit n, unit v): its diffuse weight cos α·f_att and specular weight
    (cos β)^h·f_att, by the core's own formulas and guards (:mod:`explorer.core.pointwise`, the
    registry's cosines of :mod:`explorer.core.models`)."""
    if lights[k, 0] == 0.0:                            # point light: L − p and 1/d, guarded
        lx, ly, lz, d, inv_d = towards_light(lights[k, 1], lights[k, 2], lights[k, 3], px, py, pz)
        f_att = attenuation(d, lights[k, 4], lights[k, 5], lights[k, 6])
    else:
        lx, ly, lz, inv_d, f_att = lights[k, 1], lights[k, 2], lights[k, 3], 1.0, 1.0
    n_dot_l = dot(nx, ny, nz, lx, ly, lz) * inv_d
    e_d = cos_alpha(n_dot_l) * f_att
    if not has_v:                                      # the eye at the point: no E_s
        return e_d, 0.0
    l_dot_v = dot(vx, vy, vz, lx, ly, lz) * inv_d
    c, defined = n_dot_halfway(n_dot_l, n_dot_v, l_dot_v) if blinn else r_dot_v(n_dot_l, n_dot_v, l_dot_v)
    return e_d, (lobe(c, n_dot_l, shininess, cutoff) * f_att if defined else 0.0)


@njit(nogil=True, inline="always", error_model="numpy", cache=False)
def _surface(px: float, py: float, t: int, corners: np.ndarray, screen: np.ndarray,
             points: np.ndarray, normals: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """The pixel centre (px, py) on triangle t: the point and (unnormalised) normal from
    perspective-correct barycentric weights — the screen's weights divided by w, normalised to
    sum 1."""
    a, b, c = corners[t, 0], corners[t, 1], corners[t, 2]
    x0, y0, x1, y1, x2, y2 = screen[a, 0], screen[a, 1], screen[b, 0], screen[b, 1], \
        screen[c, 0], screen[c, 1]
    q0 = edge(x1, y1, x2, y2, px, py) * screen[a, 3]
    q1 = edge(x2, y2, x0, y0, px, py) * screen[b, 3]
    q2 = edge(x0, y0, x1, y1, px, py) * screen[c, 3]
    s = 1.0 / (q0 + q1 + q2)
    q0, q1, q2 = q0 * s, q1 * s, q2 * s
    return (q0 * points[a, 0] + q1 * points[b, 0] + q2 * points[c, 0],
            q0 * points[a, 1] + q1 * points[b, 1] + q2 * points[c, 1],
            q0 * points[a, 2] + q1 * points[b, 2] + q2 * points[c, 2],
            q0 * normals[a, 0] + q1 * normals[b, 0] + q2 * normals[c, 0],
            q0 * normals[a, 1] + q1 * normals[b, 1] + q2 * normals[c, 1],
            q0 * normals[a, 2] + q1 * normals[b, 2] + q2 * normals[c, 2])


@njit(nogil=True, inline="always", error_model="numpy", cache=False)
def _seen_from_behind(t: int, corners: np.ndarray, points: np.ndarray, normals: np.ndarray,
                      tx: float, ty: float, tz: float) -> bool:
    """The renderer's two-sided rule (``TriangleTable.seen_from_behind``): does the camera, in the
    direction (tx, ty, tz) from the triangle, see the side of triangle t's plane that its vertex
    normals point away from?  σ·N·t < 0 with N = (p₁ − p₀)×(p₂ − p₀) and σ the side of N the
    normals' sum is on; a degenerate triangle (N = 0) by the normals' sum itself."""
    a, b, c = corners[t, 0], corners[t, 1], corners[t, 2]
    ex1, ey1, ez1 = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1], points[b, 2] - points[a, 2]
    ex2, ey2, ez2 = points[c, 0] - points[a, 0], points[c, 1] - points[a, 1], points[c, 2] - points[a, 2]
    fx, fy, fz = ey1 * ez2 - ez1 * ey2, ez1 * ex2 - ex1 * ez2, ex1 * ey2 - ey1 * ex2
    sx, sy, sz = (normals[a, 0] + normals[b, 0] + normals[c, 0], normals[a, 1] + normals[b, 1]
                  + normals[c, 1], normals[a, 2] + normals[b, 2] + normals[c, 2])
    sigma = -1.0 if fx * sx + fy * sy + fz * sz < 0.0 else 1.0
    side = sigma * (fx * tx + fy * ty + fz * tz)
    return side < 0.0 if side != 0.0 else sx * tx + sy * ty + sz * tz < 0.0


@njit(nogil=True, error_model="numpy", cache=False)
def shade(ids: np.ndarray, width: int, height: int, corners: np.ndarray, screen: np.ndarray,
          points: np.ndarray, normals: np.ndarray, ray: np.ndarray, parallel: bool,
          lights: np.ndarray, ambient: np.ndarray, shininess: float, blinn: bool, local: bool,
          viewer: np.ndarray, rgb: np.ndarray) -> None:
    """Every covered pixel: reconstruct point and normal, flip the normal where the camera sees the
    triangle's back (two-sided, as the renderer decides it), normalise it, and light it into row p
    of the (H·W, 3) ``rgb`` (zeroed before).  ``ray``: the eye (perspective: d = p − eye) or the
    direction of projection (parallel).  One loop body on purpose: split into a per-pixel function
    (inlined or not) it ran several times slower here."""
    cutoff = lobe_cutoff(shininess)
    for p in range(width * height):
        t = ids[p]
        if t < 0:
            continue
        row = p // width
        px, py = p - row * width + 0.5, row + 0.5
        qx, qy, qz, nx, ny, nz = _surface(px, py, t, corners, screen, points, normals)
        dx, dy, dz = (ray[0], ray[1], ray[2]) if parallel else (qx - ray[0], qy - ray[1], qz - ray[2])
        if _seen_from_behind(t, corners, points, normals, -dx, -dy, -dz):    # its back: flip
            nx, ny, nz = -nx, -ny, -nz
        nx, ny, nz, _ = unit(nx, ny, nz)                   # a zero normal stays zero
        if local:                                          # v = (E − p)/|E − p|
            vx, vy, vz, has_v = towards_viewer(viewer[0], viewer[1], viewer[2], qx, qy, qz)
        else:
            vx, vy, vz, has_v = viewer[0], viewer[1], viewer[2], True
        n_dot_v = dot(nx, ny, nz, vx, vy, vz)
        r, g, b = ambient[0], ambient[1], ambient[2]
        for k in range(lights.shape[0]):
            wd, ws = _light(qx, qy, qz, nx, ny, nz, vx, vy, vz, has_v, n_dot_v, lights, k, shininess,
                            cutoff, blinn)
            r += wd * lights[k, 7] + ws * lights[k, 10]
            g += wd * lights[k, 8] + ws * lights[k, 11]
            b += wd * lights[k, 9] + ws * lights[k, 12]
        rgb[p, 0], rgb[p, 1], rgb[p, 2] = r, g, b


def render(s: ex.Scene, mesh: Mesh, lighting: Lighting, size: tuple[int, int],
           timings: dict[str, float] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One frame of the reference pipeline: (rgb (H, W, 3), mask (H, W), ids (H, W)).  Per frame:
    the camera matrices, projection, z-buffer, reconstruction and lighting, all on this thread;
    ``timings`` (if given) receives the seconds of "raster" (matrices, projection, z-buffer) and
    "shade" (reconstruction and lighting)."""
    t0 = time.perf_counter()
    width, height = size
    matrices = camera_matrices(s.camera, width / height, clipping_range(mesh.bounds, s.camera))
    inside = all(lo <= e <= hi for e, lo, hi in zip(s.camera.position, mesh.bounds[::2],
                                                    mesh.bounds[1::2], strict=True))
    ids, screen = draw(mesh.points, mesh.corners, matrices, "none" if inside else mesh.cull, size)
    ids = ids.reshape(-1)
    t1 = time.perf_counter()
    rgb = np.zeros((width * height, 3))
    ray = np.asarray(matrices.direction if matrices.parallel else matrices.position, dtype=np.float64)
    shade(ids, width, height, mesh.corners, screen, mesh.points, mesh.normals, ray, matrices.parallel,
          lighting.lights, lighting.ambient, lighting.shininess, lighting.blinn, lighting.local,
          lighting.viewer, rgb)
    if timings is not None:
        timings["raster"], timings["shade"] = t1 - t0, time.perf_counter() - t1
    ids = ids.reshape(height, width)
    return rgb.reshape(height, width, 3), ids >= 0, ids


# --- the benchmark ----------------------------------------------------------------------------

def measure(repeat: int, size: tuple[int, int], resolution: int, models: Sequence[str],
            workers: int | None = None) -> tuple[dict[str, dict[str, list[float]]], int]:
    """Per model, the renderer's per-pixel frame and the reference's, alternately, ``repeat``
    times each after a warm-up; a new camera for every call.  ({case: {stage: seconds}}, the
    renderer's worker count)."""
    renderer = Renderer(workers=workers)
    base = scene(resolution)
    mesh = mesh_of(base)
    lit = {m: lighting_of(base, m) for m in models}
    cases = [(m, who) for m in models for who in ("renderer", "reference")]
    times: dict[str, dict[str, list[float]]] = {
        f"{who} {m}": {"frame": [], "raster": [], "reconstruct": [], "shade": []} for m, who in cases}
    step = 0
    for rounds in (2, repeat):                         # warm-up (compiles, caches meshes), then timed
        for _ in range(rounds):
            for m, who in cases:
                step += 1
                s = orbit(base, step)                  # a camera no call has seen
                stages: dict[str, float] = {}
                t0 = time.perf_counter()
                if who == "renderer":
                    stages = dict(renderer.render_models(s, (m,), "pixel", size)[m].timings)
                else:
                    render(s, mesh, lit[m], size, stages)
                elapsed = time.perf_counter() - t0
                if rounds == repeat:
                    t = times[f"{who} {m}"]
                    t["frame"].append(elapsed)
                    for key in ("raster", "reconstruct", "shade"):
                        t[key].append(stages.get(key, 0.0))
    n_workers = renderer.bands.workers
    renderer.close()
    return times, n_workers


def table(times: dict[str, dict[str, list[float]]], models: Sequence[str]) -> list[str]:
    """Medians (ms) per case and the ratio renderer/reference per model."""
    med = {case: {k: 1e3 * float(np.median(v)) for k, v in t.items()} for case, t in times.items()}
    lines = ["| model | pipeline | raster | reconstruct | shade | **frame** (min) |",
             "|---|---|---:|---:|---:|---:|"]
    for m in models:
        for who in ("renderer", "reference"):
            t, mins = med[f"{who} {m}"], 1e3 * min(times[f"{who} {m}"]["frame"])
            recon = f"{t['reconstruct']:.1f}" if who == "renderer" else "(in shade)"
            lines.append(f"| {m} | {who} | {t['raster']:.1f} | {recon} | {t['shade']:.1f} | "
                         f"**{t['frame']:.1f}** ({mins:.1f}) |")
    lines.append("")
    for m in models:
        ratios = np.array(times[f"renderer {m}"]["frame"]) / np.array(times[f"reference {m}"]["frame"])
        ratio = med[f"renderer {m}"]["frame"] / med[f"reference {m}"]["frame"]
        verdict = "met" if ratio <= GOAL_RATIO else "NOT met"
        lines.append(f"{m}: renderer/reference = {ratio:.2f} (ratio of medians; per-pair ratios "
                     f"{np.quantile(ratios, 0.25):.2f}–{np.quantile(ratios, 0.75):.2f} interquartile) "
                     f"— goal ≤ {GOAL_RATIO}×: {verdict}")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.compiled",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30, help="timed frames per case (default: 30)")
    parser.add_argument("--size", type=int, nargs=2, default=(512, 512), metavar=("W", "H"),
                        help="window size (default: 512 512)")
    parser.add_argument("--resolution", type=int, default=100,
                        help="sphere resolution (default: 100 = 19,600 triangles)")
    parser.add_argument("--models", nargs="+", default=["blinn-phong", "phong"],
                        choices=["phong", "blinn-phong"], help="models, one per frame")
    parser.add_argument("--workers", type=int, default=None,
                        help="the renderer's threads for the per-pixel stages (default: every core; "
                             "the reference always uses one)")
    args = parser.parse_args(argv)
    if args.repeat < 1 or min(args.size) < 16 or (args.workers is not None and args.workers < 1):
        parser.error("--repeat and --workers must be >= 1 and the size at least 16 × 16")
    size = (args.size[0], args.size[1])
    times, workers = measure(args.repeat, size, args.resolution, args.models, args.workers)
    triangles = 2 * args.resolution * (args.resolution - 2)
    print(f"per-pixel frame, one model, sphere of {triangles:,} triangles, {size[0]}×{size[1]}, "
          f"2 point lights, local viewer; renderer ({workers} worker(s), {default_raster()} raster) vs "
          f"the compiled reference (numba, 1 thread), alternating, medians of {args.repeat} frames, ms\n")
    print("\n".join(table(times, args.models)))
    print(f"\nmachine: {machine()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
