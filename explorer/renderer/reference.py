"""The analytic reference: exact surfaces instead of triangles, the same shading.

For the built-in sphere (|p| = R) and torus ((√(x²+y²) − R)² + z² = r²) every pixel centre's ray is
intersected with the exact surface, the exact normal is taken there, and the lecture's model is
evaluated by the same :func:`explorer.core.integrated.shade_columns` as the renderer.  What remains between
a rendered frame and the reference is therefore the error of the triangle mesh and of the shading
frequency alone (:func:`explorer.renderer.compare.compare`).

- rays: the same as the renderer's (the inverse of VTK's composite projection of the camera);
- sphere: t = −b ∓ √(b² − c) with b = d·(o − c₀), c = |o − c₀|² − R² (|d| = 1);
- torus: the quartic (|p|² + R² − r²)² = 4R²(x² + y²) along the ray, solved for all rays at once
  as the eigenvalues of its companion matrices, the smallest real positive root polished by
  Newton steps;
- normals: n = (p − c₀)/R (sphere), n = (p − R·(x, y, 0)/√(x²+y²))/r (torus), turned towards the
  camera (a camera inside the sphere sees its inside).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..core.integrated import shade_columns
from ..core.scene import MODELS, MeshSpec, Scene
from ..core.validation import check_choice
from .frame import Frame, PixelSample
from .meshes import SPHERE_RADIUS, TORUS_RING_RADIUS, TORUS_TUBE_RADIUS, sphere_normals, torus_normals
from .projection import CameraMatrices, camera_matrices
from .rays import pixel_rays
from .render import check_window_size

#: Meshes with an analytic reference, and the exact surface each one approximates.
ANALYTIC_SURFACES = {"sphere": "sphere", "icosphere": "sphere", "torus": "torus"}

#: |Im t| below this (relative to the torus size) counts as a real root of the quartic.
IMAGINARY_TOLERANCE = 1.0e-6


def analytic_surface(mesh: Any) -> str:
    """"sphere" or "torus" for meshes with an analytic reference; ValueError otherwise."""
    if isinstance(mesh, MeshSpec) and mesh.path is None and mesh.name in ANALYTIC_SURFACES:
        return ANALYTIC_SURFACES[mesh.name]
    shown = mesh.name if isinstance(mesh, MeshSpec) and mesh.path is None else (
        f"file {mesh.path!r}" if isinstance(mesh, MeshSpec) else type(mesh).__name__)
    raise ValueError(f"no analytic reference for mesh {shown}; the reference exists for the "
                     f"built-in meshes {', '.join(ANALYTIC_SURFACES)}")


def reference(scene: Scene, model: str | None = None,
              window_size: Sequence[int] | None = None) -> Frame:
    """The exact image of ``scene`` (sphere or torus): a :class:`~explorer.renderer.frame.Frame` with
    ``shading="reference"``; ``model`` and ``window_size`` default to ``scene.view``."""
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an explorer.Scene, got {type(scene).__name__}")
    surface = analytic_surface(scene.mesh)
    model = scene.view.models[0] if model is None else model
    check_choice("model", model, MODELS)
    width, height = check_window_size(scene.view.size if window_size is None else window_size)
    p = scene.plan(model)
    t0 = time.perf_counter()
    matrices = camera_matrices(scene.camera, width / height)
    pixel = np.arange(width * height)
    origin, direction = _rays(matrices, pixel, width, height)
    t_hit = (_trace_sphere if surface == "sphere" else _trace_torus)(origin, direction)
    hit = np.flatnonzero(np.isfinite(t_hit))
    position = np.stack([origin[:, i][hit] + t_hit[hit] * direction[:, i][hit] for i in range(3)], 1)
    normal = (sphere_normals if surface == "sphere" else torus_normals)(position)
    facing_away = np.einsum("ij,ij->i", normal, direction[hit]) > 0
    normal[facing_away] *= -1.0                      # two-sided, as the renderer
    t1 = time.perf_counter()
    pos_cols = tuple(np.ascontiguousarray(position[:, i]) for i in range(3))
    nrm_cols = tuple(np.ascontiguousarray(normal[:, i]) for i in range(3))
    rgb = np.zeros((width * height, 3))
    rgb[hit] = shade_columns(p, pos_cols, nrm_cols)
    t2 = time.perf_counter()
    mask = np.zeros(width * height, dtype=bool)
    mask[hit] = True

    def sampler(pixel_index: int, triangle: int) -> PixelSample:
        i = int(np.searchsorted(hit, pixel_index))
        return PixelSample(points=position[i:i + 1].copy(), normals=normal[i:i + 1].copy(),
                           weights=np.ones(1), triangle=-1)

    return Frame(rgb=rgb.reshape(height, width, 3), mask=mask.reshape(height, width),
                 timings={"trace": t1 - t0, "shade": t2 - t1, "total": t2 - t0}, plan=p,
                 scene=scene, shading="reference", model=model, window_size=(width, height),
                 ids=None, sampler=sampler)


def _rays(matrices: CameraMatrices, pixel: np.ndarray, width: int,
          height: int) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) origins and unit directions; parallel rays start in the plane of the camera
    position (what lies behind the camera is not seen, as with VTK's clipping range)."""
    origin, direction = pixel_rays(matrices, pixel, width, height)
    n = pixel.size
    d = np.stack([np.broadcast_to(np.asarray(c, dtype=np.float64), (n,)) for c in direction], 1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.stack([np.broadcast_to(np.asarray(c, dtype=np.float64), (n,)) for c in origin], 1)
    if matrices.parallel:
        eye = np.asarray(matrices.position)
        o = o + np.einsum("ij,ij->i", eye - o, d)[:, None] * d
    return o, d


def _trace_sphere(o: np.ndarray, d: np.ndarray, radius: float = SPHERE_RADIUS) -> np.ndarray:
    """Ray parameter of the first hit with |p| = R in front of the origin; inf for a miss."""
    b = np.einsum("ij,ij->i", o, d)
    c = np.einsum("ij,ij->i", o, o) - radius * radius
    disc = b * b - c
    root = np.sqrt(np.maximum(disc, 0.0))
    near, far = -b - root, -b + root
    t = np.where(near > 0, near, far)                # inside the sphere: the far side
    return np.where((disc >= 0) & (t > 0), t, np.inf)


def _trace_torus(o: np.ndarray, d: np.ndarray, ring: float = TORUS_RING_RADIUS,
                 tube: float = TORUS_TUBE_RADIUS) -> np.ndarray:
    """Ray parameter of the first hit with the torus about the z axis; inf for a miss.

    Only rays through the bounding sphere |p| ≤ R + r are solved; their origin is first moved
    to where they enter it (well-conditioned quartic).
    """
    t = np.full(o.shape[0], np.inf)
    t_enter = _enter_sphere(o, d, ring + tube)
    rays = np.flatnonzero(np.isfinite(t_enter))
    if rays.size == 0:
        return t
    start = t_enter[rays]
    oo = o[rays] + start[:, None] * d[rays]
    dd = d[rays]
    m = np.einsum("ij,ij->i", oo, dd)
    k = np.einsum("ij,ij->i", oo, oo) + ring * ring - tube * tube
    four_r2 = 4.0 * ring * ring
    coeffs = np.stack([
        4.0 * m,
        4.0 * m * m + 2.0 * k - four_r2 * (dd[:, 0] ** 2 + dd[:, 1] ** 2),
        4.0 * m * k - 2.0 * four_r2 * (oo[:, 0] * dd[:, 0] + oo[:, 1] * dd[:, 1]),
        k * k - four_r2 * (oo[:, 0] ** 2 + oo[:, 1] ** 2)], axis=1)
    companion = np.zeros((rays.size, 4, 4))
    companion[:, 0, :] = -coeffs
    companion[:, 1, 0] = companion[:, 2, 1] = companion[:, 3, 2] = 1.0
    roots = np.linalg.eigvals(companion)
    real = np.abs(roots.imag) < IMAGINARY_TOLERANCE * (ring + tube)
    candidates = np.where(real & (roots.real > -1e-9), roots.real, np.inf)
    s = candidates.min(axis=1)
    ok = np.isfinite(s)
    s_ok, c_ok = s[ok], coeffs[ok]
    for _ in range(3):                                # Newton polish of the chosen root
        f = (((s_ok + c_ok[:, 0]) * s_ok + c_ok[:, 1]) * s_ok + c_ok[:, 2]) * s_ok + c_ok[:, 3]
        df = ((4.0 * s_ok + 3.0 * c_ok[:, 0]) * s_ok + 2.0 * c_ok[:, 1]) * s_ok + c_ok[:, 2]
        step = np.divide(f, df, out=np.zeros_like(f), where=np.abs(df) > 1e-12)
        s_ok = s_ok - np.clip(step, -1e-3, 1e-3)
    hit = rays[ok]
    t[hit] = start[ok] + s_ok
    t[hit[t[hit] <= 0]] = np.inf
    return t


def _enter_sphere(o: np.ndarray, d: np.ndarray, radius: float) -> np.ndarray:
    """max(0, t where the ray enters |p| ≤ radius); inf when it misses the ball."""
    b = np.einsum("ij,ij->i", o, d)
    c = np.einsum("ij,ij->i", o, o) - radius * radius
    disc = b * b - c
    root = np.sqrt(np.maximum(disc, 0.0))
    far = -b + root
    enter = np.maximum(-b - root, 0.0)
    return np.where((disc > 0) & (far > 0), enter, np.inf)
