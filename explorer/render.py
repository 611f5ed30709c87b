"""The renderer: a Scene → an image, lighting evaluated per face, per vertex or per pixel.

The data flow is the lecture's pipeline, one stage per module::

    scene → plan → rasterize (VTK, ids only) → reconstruct (rays, barycentrics) → shade (numpy)

- ``"flat"``: one face normal, lighting evaluated once per face at its centroid;
- ``"vertex"`` (Gouraud): lighting at the vertices with the vertex normals, the colours
  interpolated across the triangle with the pixel's barycentric weights;
- ``"pixel"`` (Phong shading): position and normal interpolated, the normal re-normalized, the
  lighting evaluated per pixel.

All three use the same :func:`explorer.shading.shade_columns`, so they differ only where the
lecture says they do.  Two-sided lighting: a surface seen from behind is shaded with its flipped
normal (flat: per face; vertex: per triangle; pixel: per pixel).

A :class:`Renderer` caches what does not change between two scenes: the prepared mesh and its
triangle tables, the VTK actor, and per (mesh, camera, window size) the visibility buffer and its
reconstruction.  Changing only material, lights or ambient light re-shades; moving the camera
rasterizes again (ids only).  The module-level :func:`render` uses one shared Renderer.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

import numpy as np

from .frame import Frame, PixelSample
from .material import Material
from .meshes import build_mesh
from .plan import ShadingPlan, plan
from .raster import MAX_WINDOW_SIDE, CameraMatrices, Rasterizer
from .reconstruct import Reconstruction, TriangleTable, reconstruct, triangle_table
from .scene import MODELS, SHADINGS, MeshSpec, Scene
from .shading import matched_blinn_exponent, shade_columns
from .validation import check_choice
from .vectors import dot_columns

__all__ = ["Frame", "PixelSample", "Renderer", "effective_material", "render", "render_models"]


def effective_material(scene: Scene, model: str) -> Material:
    """The material shaded for ``model``: with Blinn-Phong and ``view.blinn_exponent == "matched"``
    the exponent is h' = :func:`~explorer.shading.matched_blinn_exponent` (h), else the scene's."""
    check_choice("model", model, MODELS)
    if model == "blinn-phong" and scene.view.blinn_exponent == "matched":
        return scene.material.with_(shininess=matched_blinn_exponent(scene.material.shininess))
    return scene.material


def shading_plan(scene: Scene, model: str) -> ShadingPlan:
    """The plan for shading ``scene`` with ``model`` (viewer from ``scene.viewer``)."""
    return plan(effective_material(scene, model), scene.lights, ambient=scene.ambient,
                model=model, **scene.view_kwargs())


def check_window_size(window_size: object) -> tuple[int, int]:
    """(width, height), whole numbers in [1, 4096]."""
    if not isinstance(window_size, (list, tuple)) or len(window_size) != 2 or any(
            isinstance(s, bool) or not isinstance(s, (int, np.integer)) or not 1 <= s <= MAX_WINDOW_SIDE
            for s in window_size):
        raise ValueError(f"window_size must be (width, height), whole numbers in [1, {MAX_WINDOW_SIDE}], "
                         f"got {window_size!r}")
    return int(window_size[0]), int(window_size[1])


class _Raster:
    """One visibility buffer and (lazily) its reconstruction."""

    def __init__(self, ids: np.ndarray, matrices: CameraMatrices, table: TriangleTable,
                 timings: dict[str, float]) -> None:
        self.ids, self.matrices, self.table, self.timings = ids, matrices, table, timings
        self._reconstruction: Reconstruction | None = None

    def reconstruction(self, counters: dict[str, int]) -> tuple[Reconstruction, float]:
        if self._reconstruction is not None:
            return self._reconstruction, 0.0
        t0 = time.perf_counter()
        self._reconstruction = reconstruct(self.ids, self.matrices, self.table)
        counters["reconstruct"] += 1
        return self._reconstruction, time.perf_counter() - t0


class Renderer:
    """Renders scenes, caching meshes, triangle tables and visibility buffers (LRU, bounded).

    Thread-safe: calls are serialized by a lock; VTK runs on its own thread.
    ``counters`` counts the expensive steps actually done ("mesh", "raster", "reconstruct",
    "shade") — re-rendering after a material change leaves "raster" unchanged.
    """

    def __init__(self, *, max_meshes: int = 4, max_rasters: int = 6) -> None:
        self._lock = threading.RLock()
        self._meshes: OrderedDict[Any, tuple[Any, Any, TriangleTable]] = OrderedDict()
        self._rasters: OrderedDict[Any, _Raster] = OrderedDict()
        self._max_meshes, self._max_rasters = max_meshes, max_rasters
        self._rasterizer: Rasterizer | None = None
        self.counters = {"mesh": 0, "raster": 0, "reconstruct": 0, "shade": 0}

    def render(self, scene: Scene, shading: str | None = None, model: str | None = None,
               window_size: Sequence[int] | None = None) -> Frame:
        """One frame of ``scene``; ``shading``, ``model`` and ``window_size`` default to
        ``scene.view`` (its shading, its first model, its size)."""
        model = scene.view.models[0] if model is None else model
        return self.render_models(scene, (model,), shading, window_size)[model]

    def render_models(self, scene: Scene, models: Sequence[str] | None = None,
                      shading: str | None = None,
                      window_size: Sequence[int] | None = None) -> dict[str, Frame]:
        """A frame per reflection model (default ``scene.view.models``), sharing raster and
        reconstruction; ``{model: Frame}``."""
        if not isinstance(scene, Scene):
            raise ValueError(f"scene must be an explorer.Scene, got {type(scene).__name__}")
        models = tuple(scene.view.models if models is None else
                       ((models,) if isinstance(models, str) else models))
        if not models:
            raise ValueError(f"models must name at least one of {MODELS!r}")
        for m in models:
            check_choice("model", m, MODELS)
        shading = scene.view.shading if shading is None else shading
        check_choice("shading", shading, SHADINGS)
        size = check_window_size(scene.view.size if window_size is None else window_size)
        plans = {m: shading_plan(scene, m) for m in models}     # validate before any work
        with self._lock:
            t0 = time.perf_counter()
            raster, raster_time = self._raster(scene, size)
            rec, rec_time = (raster.reconstruction(self.counters) if shading != "flat"
                             else (None, 0.0))
            frames = {}
            for m in models:
                t1 = time.perf_counter()
                rgb, sampler = _SHADERS[shading](raster, rec, plans[m])
                self.counters["shade"] += 1
                shade_time = time.perf_counter() - t1
                total = raster_time + rec_time + shade_time if frames else time.perf_counter() - t0
                timings = {"raster": raster_time, "reconstruct": rec_time, "shade": shade_time,
                           "total": total, **({k: v for k, v in raster.timings.items()}
                                              if raster_time else {})}
                frames[m] = Frame(rgb=rgb, mask=raster.ids >= 0, timings=timings, plan=plans[m],
                                  scene=scene, shading=shading, model=m, window_size=size, ids=raster.ids,
                                  sampler=sampler)
            return frames

    def close(self) -> None:
        """Free the VTK window and the caches."""
        with self._lock:
            if self._rasterizer is not None:
                self._rasterizer.close()
                self._rasterizer = None
            self._meshes.clear()
            self._rasters.clear()

    # --- caches -----------------------------------------------------------------------------

    def _mesh(self, mesh: Any) -> tuple[Any, Any, TriangleTable]:
        """(cache key, prepared mesh, triangle table) for a MeshSpec or a PyVista mesh."""
        if isinstance(mesh, MeshSpec):
            key: Any = ("spec", mesh)
        else:   # by identity and VTK modification time; the entry keeps the object alive
            key = ("object", id(mesh), int(mesh.GetMTime()) if hasattr(mesh, "GetMTime") else 0)
        entry = self._meshes.pop(key, None)
        if entry is None:
            prepared = build_mesh(mesh)
            entry = (mesh, prepared, triangle_table(prepared))
            self.counters["mesh"] += 1
            while len(self._meshes) >= self._max_meshes:
                self._meshes.popitem(last=False)
        self._meshes[key] = entry
        return key, entry[1], entry[2]

    def _raster(self, scene: Scene, size: tuple[int, int]) -> tuple[_Raster, float]:
        key, prepared, table = self._mesh(scene.mesh)
        raster_key = (key, scene.camera, size)
        raster = self._rasters.pop(raster_key, None)
        elapsed = 0.0
        if raster is None:
            t0 = time.perf_counter()
            if self._rasterizer is None:
                self._rasterizer = Rasterizer(max_meshes=self._max_meshes)
            ids, matrices, timings = self._rasterizer.visibility(key, prepared, scene.camera, size,
                                                                 cull=table.cull)
            raster = _Raster(ids, matrices, table, timings)
            self.counters["raster"] += 1
            elapsed = time.perf_counter() - t0
            while len(self._rasters) >= self._max_rasters:
                self._rasters.popitem(last=False)
        self._rasters[raster_key] = raster
        return raster, elapsed


# --- the three shading frequencies ----------------------------------------------------------

def _towards_camera(m: CameraMatrices, points: tuple[np.ndarray, ...]) -> tuple[Any, ...]:
    """A vector from ``points`` towards the camera: eye − p (perspective), −direction (parallel)."""
    if m.parallel:
        return tuple(-c for c in m.direction)
    return tuple(e - p for e, p in zip(m.position, points, strict=True))


def _visible(raster: _Raster) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(covered pixel indices, their triangle ids, the ids of the triangles seen at all)."""
    flat = raster.ids.reshape(-1)
    pixel = np.flatnonzero(flat >= 0)
    tri = flat[pixel]
    seen = np.zeros(raster.table.n_triangles, dtype=bool)
    seen[tri] = True
    return pixel, tri, np.flatnonzero(seen)


def _image(raster: _Raster, pixel: np.ndarray, rgb: np.ndarray) -> np.ndarray:
    height, width = raster.ids.shape
    image = np.zeros((height * width, 3))
    image[pixel] = rgb
    return image.reshape(height, width, 3)


def _shade_flat(raster: _Raster, rec: Reconstruction | None, p: ShadingPlan) -> tuple[np.ndarray, Any]:
    """Lighting once per visible face, at its centroid, with the face normal (flipped to the camera)."""
    table = raster.table
    pixel, tri, faces = _visible(raster)
    centroid = tuple(c[faces] for c in table.centroid)
    normal = tuple(c[faces] for c in table.face_normal)
    sign = np.where(dot_columns(normal, _towards_camera(raster.matrices, centroid)) < 0, -1.0, 1.0)
    normal = tuple(c * sign for c in normal)
    face_rgb = shade_columns(p, centroid, normal)
    slot = np.zeros(table.n_triangles, dtype=np.intp)
    slot[faces] = np.arange(faces.size)
    rgb = _image(raster, pixel, face_rgb[slot[tri]])

    def sampler(pixel_index: int, triangle: int) -> PixelSample:
        k = slot[triangle]
        n = np.array([[c[k] for c in normal]])
        return PixelSample(points=np.array([[c[k] for c in centroid]]),
                           normals=n / np.linalg.norm(n), weights=np.ones(1), triangle=triangle)

    return rgb, sampler


def _shade_vertex(raster: _Raster, rec: Reconstruction, p: ShadingPlan) -> tuple[np.ndarray, Any]:
    """Gouraud: lighting at the corners of the visible triangles, colours interpolated per pixel.

    A triangle faces the camera when its interpolated normal at the centroid, n₀ + n₁ + n₂, does;
    a back-facing triangle uses its vertices shaded with −n.  Each (vertex, side) pair is shaded
    once.
    """
    table = raster.table
    _, _, faces = _visible(raster)
    corners = table.corners[faces]                                   # (F, 3) vertex ids
    n_sum = tuple(a[faces] + b[faces] + c[faces] for a, b, c in zip(table.n0, table.n1, table.n2,
                                                                    strict=True))
    centroid = tuple(c[faces] for c in table.centroid)
    back = dot_columns(n_sum, _towards_camera(raster.matrices, centroid)) < 0
    n_v = table.points[0].size
    key = corners + (n_v * back)[:, None]                           # vertex id, + V for the back side
    needed, slot_of_corner = np.unique(key.reshape(-1), return_inverse=True)
    vertex = needed % n_v
    side = np.where(needed >= n_v, -1.0, 1.0)
    points = tuple(c[vertex] for c in table.points)
    normals = tuple(c[vertex] * side for c in table.normals)
    vertex_rgb = shade_columns(p, points, normals)
    face_slot = np.zeros((table.n_triangles, 3), dtype=np.intp)
    face_slot[faces] = slot_of_corner.reshape(-1, 3)
    s = face_slot[rec.triangle]
    w0, w1, w2 = rec.w0, rec.w1, rec.w2
    rgb = (vertex_rgb[s[:, 0]] * w0[:, None] + vertex_rgb[s[:, 1]] * w1[:, None]
           + vertex_rgb[s[:, 2]] * w2[:, None])
    image = _image(raster, rec.pixel, rgb)

    def sampler(pixel_index: int, triangle: int) -> PixelSample:
        index = int(np.searchsorted(rec.pixel, pixel_index))
        k = face_slot[triangle]
        return PixelSample(points=np.array([[c[j] for c in points] for j in k]),
                           normals=np.array([[c[j] for c in normals] for j in k]),
                           weights=np.array([w0[index], w1[index], w2[index]]), triangle=triangle)

    return image, sampler


def _shade_pixel(raster: _Raster, rec: Reconstruction, p: ShadingPlan) -> tuple[np.ndarray, Any]:
    """Phong shading: interpolated position and normal (flipped to the camera) per pixel."""
    position, normal = rec.position, rec.normal
    image = _image(raster, rec.pixel, shade_columns(p, position, normal))

    def sampler(pixel_index: int, triangle: int) -> PixelSample:
        index = int(np.searchsorted(rec.pixel, pixel_index))
        n = np.array([[c[index] for c in normal]])
        return PixelSample(points=np.array([[c[index] for c in position]]),
                           normals=n / np.linalg.norm(n), weights=np.ones(1), triangle=triangle)

    return image, sampler


_SHADERS = {"flat": _shade_flat, "vertex": _shade_vertex, "pixel": _shade_pixel}


# --- the shared renderer --------------------------------------------------------------------

_DEFAULT: Renderer | None = None
_DEFAULT_LOCK = threading.Lock()


def default_renderer() -> Renderer:
    """The Renderer behind :func:`render` (created on first use)."""
    global _DEFAULT
    with _DEFAULT_LOCK:
        if _DEFAULT is None:
            _DEFAULT = Renderer()
        return _DEFAULT


def render(scene: Scene, shading: str | None = None, model: str | None = None,
           window_size: Sequence[int] | None = None) -> Frame:
    """Render ``scene`` with the shared, caching :class:`Renderer` (see :meth:`Renderer.render`)."""
    return default_renderer().render(scene, shading, model, window_size)


def render_models(scene: Scene, models: Sequence[str] | None = None, shading: str | None = None,
                  window_size: Sequence[int] | None = None) -> dict[str, Frame]:
    """:meth:`Renderer.render_models` on the shared renderer."""
    return default_renderer().render_models(scene, models, shading, window_size)
