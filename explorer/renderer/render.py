"""The renderer: a Scene → an image, lighting evaluated per face, per vertex or per pixel.

The data flow is the lecture's pipeline, one stage per module::

    scene → plan → rasterize (ids only: zbuffer, or VTK) → reconstruct (rays, barycentrics) → shade

- ``"flat"``: one face normal, lighting evaluated once per face at its centroid;
- ``"vertex"`` (Gouraud): lighting at the vertices with the vertex normals, the colours
  interpolated across the triangle with the pixel's barycentric weights;
- ``"pixel"`` (Phong shading): position and normal interpolated, the normal re-normalized, the
  lighting evaluated per pixel.

The samples of each frequency, and how a pixel's colour is made from them, are in
:mod:`explorer.renderer.samples`.  All three are lit by the same numpy core (the terms' weights of
:func:`explorer.core.evaluate.term_weights` times their colours, as in
:func:`explorer.core.integrated.shade`), so they differ only where the lecture says they do.
Two-sided lighting: a surface seen from behind is shaded with its flipped normal, decided per
triangle by the side of its plane the camera sees (a closed surface is never lit through itself).

A :class:`Renderer` caches what does not change between two scenes: the prepared mesh and its
triangle tables, the rasteriser's copy of it (VTK: an actor), and per (mesh, camera, window size)
the visibility buffer and its reconstruction.  Changing only material, lights or ambient light
re-shades; moving the camera rasterizes again (ids only).  :func:`render` uses a shared Renderer.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.evaluate import compose, term_colors, term_weights, weight_key
from ..core.material import Material
from ..core.plan import ShadingPlan
from ..core.scene import MODELS, SHADINGS, MeshSpec, Scene
from ..core.validation import check_choice
from . import kernels
from .bands import Bands, serial
from .frame import Frame, PixelSample
from .meshes import build_mesh
from .projection import CameraMatrices
from .raster import MAX_WINDOW_SIDE
from .reconstruct import (
    BandRunner,
    Coverage,
    Reconstruction,
    TriangleTable,
    coverage,
    reconstruct,
    triangle_table,
)
from .samples import Samples, flat_samples, pixel_samples, sampler, vertex_samples
from .zbuffer import check_raster, default_raster, rasterizer

#: Visibility buffers with their reconstructions take ~80 bytes per pixel; the cache keeps at
#: most this many pixels (six 512² buffers, ~130 MB) besides the one in use.
MAX_CACHED_PIXELS = 6 * 512 * 512

#: The per-sample term weights of the last frame are kept for re-colouring when they need at most
#: this many bytes (two models, two lights at 512²: ~10 MB); larger frames are shaded in blocks.
MAX_CACHED_WEIGHT_BYTES = 64 * 2**20

__all__ = ["Frame", "PixelSample", "Renderer", "effective_material", "render", "render_models"]


def effective_material(scene: Scene, model: str) -> Material:
    """The material shaded for ``model``: :meth:`explorer.core.scene.Scene.material_for`."""
    return scene.material_for(model)


def checked_models(scene: Scene, models: Sequence[str] | str | None) -> tuple[str, ...]:
    """The reflection models to render for ``scene``: ``models`` (one name or several), or the
    scene's own ``view.models``; each checked."""
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an explorer.Scene, got {type(scene).__name__}")
    models = tuple(scene.view.models if models is None else
                   ((models,) if isinstance(models, str) else models))
    if not models:
        raise ValueError(f"models must name at least one of {MODELS!r}")
    for m in models:
        check_choice("model", m, MODELS)
    return models


def check_window_size(window_size: object) -> tuple[int, int]:
    """(width, height), whole numbers in [1, 4096]."""
    if not isinstance(window_size, (list, tuple)) or len(window_size) != 2 or any(
            isinstance(s, bool) or not isinstance(s, (int, np.integer)) or not 1 <= s <= MAX_WINDOW_SIDE
            for s in window_size):
        raise ValueError(f"window_size must be (width, height), whole numbers in [1, {MAX_WINDOW_SIDE}], "
                         f"got {window_size!r}")
    return int(window_size[0]), int(window_size[1])


class _Raster:
    """One visibility buffer, its coverage, and (on first use) its reconstruction and the
    samples of each shading frequency — all independent of material and lights."""

    def __init__(self, ids: np.ndarray, matrices: CameraMatrices, table: TriangleTable,
                 timings: dict[str, float]) -> None:
        self.ids, self.matrices, self.table, self.timings = ids, matrices, table, timings
        self.mask = ids >= 0
        self.cover: Coverage = coverage(ids, table.n_triangles)
        self._reconstruction: Reconstruction | None = None
        self._samples: dict[str, Samples] = {}

    def samples(self, shading: str, counters: dict[str, int],
                bands: BandRunner = serial) -> tuple[Samples, float]:
        """The samples for ``shading`` and the seconds spent making them now (0 when cached)."""
        if shading in self._samples:
            return self._samples[shading], 0.0
        t0 = time.perf_counter()
        if shading == "flat":
            samples = flat_samples(self.table, self.cover, self.matrices)
        else:
            if self._reconstruction is None:
                self._reconstruction = reconstruct(self.cover, self.matrices, self.table, bands)
                counters["reconstruct"] += 1
            rec = self._reconstruction
            samples = (vertex_samples(self.table, self.cover, self.matrices, rec) if shading == "vertex"
                       else pixel_samples(rec))
        self._samples[shading] = samples
        return samples, time.perf_counter() - t0


@dataclass(eq=False)
class _Weights:
    """The term weights of one frame's samples: (terms, S) per plan, with what they depend on."""

    raster: _Raster
    shading: str
    key: tuple[Any, ...]
    weights: list[np.ndarray]

    def matches(self, raster: _Raster, shading: str, key: tuple[Any, ...]) -> bool:
        return self.raster is raster and self.shading == shading and self.key == key


class Renderer:
    """Renders scenes, caching meshes, triangle tables and visibility buffers (LRU, bounded).

    ``raster``: what draws the visibility buffers, "numba" (:mod:`explorer.renderer.zbuffer`, no
    GL needed) or "vtk" (:mod:`explorer.renderer.raster`, EGL/OpenGL); default ``$EXPLORER_RASTER``,
    else "numba".  Thread-safe: calls are serialized by a lock; the rasteriser runs on its own thread.
    ``counters`` counts the expensive steps actually done ("mesh", "raster", "reconstruct",
    "weights", "shade") — re-rendering after a material change leaves "raster" unchanged, and
    after a change of colours only (k_d, C_d, a light's intensity, …) also "weights".
    """

    def __init__(self, *, max_meshes: int = 4, max_rasters: int = 6, workers: int | None = None,
                 raster: str | None = None) -> None:
        self.raster = default_raster() if raster is None else check_raster(raster)
        self._lock = threading.RLock()
        self.bands = Bands(workers)             # per-pixel stages: one band of the image per core
        self._meshes: OrderedDict[Any, tuple[Any, Any, TriangleTable]] = OrderedDict()
        self._rasters: OrderedDict[Any, _Raster] = OrderedDict()
        self._max_meshes, self._max_rasters = max_meshes, max_rasters
        self._rasterizer: Any = None            # a ZBuffer or VTK's Rasterizer, made on first use
        self.counters = {"mesh": 0, "raster": 0, "reconstruct": 0, "weights": 0, "shade": 0}
        self._weights: _Weights | None = None   # the last frame's term weights, for re-colouring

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
        models = checked_models(scene, models)
        shading = scene.view.shading if shading is None else shading
        check_choice("shading", shading, SHADINGS)
        size = check_window_size(scene.view.size if window_size is None else window_size)
        plans = {m: scene.plan(m) for m in models}     # validate before any work
        with self._lock:
            t0 = time.perf_counter()
            # the black images are made while the ids are drawn (GIL released), off the critical path
            raster, raster_time, images = self._raster(
                scene, size, meanwhile=lambda drawing: _black_images(size, len(models), touch=drawing))
            samples, rec_time = raster.samples(shading, self.counters, self.bands)
            shared = time.perf_counter() - t0

            # Both models in one pass: n, v, l, d, n·l, f_att and E_d are shared, only the
            # specular lobes are evaluated per model; the covered pixels in bands, one per core.
            t1 = time.perf_counter()
            weights_time = self._shade(raster, shading, samples, [plans[m] for m in models],
                                       [i.reshape(-1, 3) for i in images])
            kept = self._weights if weights_time is not None else None
            shade_time = (time.perf_counter() - t1) / len(models)   # each model's share
            self.counters["shade"] += len(models)
            frames = {}
            for m, rgb in zip(models, images, strict=True):
                timings = {"raster": raster_time, "reconstruct": rec_time, "shade": shade_time,
                           "total": shared + shade_time, **(raster.timings if raster_time else {})}
                if weights_time is not None:
                    timings["weights"] = weights_time / len(models)
                frames[m] = Frame(rgb=rgb, mask=raster.mask, timings=timings, plan=plans[m],
                                  scene=scene, shading=shading, model=m, window_size=size,
                                  ids=raster.ids, sampler=sampler(raster.cover, samples),
                                  weigher=_weigher(raster, samples, plans[m], kept, models.index(m)))
            return frames

    def trim(self, keep: int = 0) -> None:
        """Drop the cached visibility buffers but the ``keep`` most recent (and the kept term
        weights): a student's explorer keeps only what its view needs, and an idle one gives its
        memory back; the next frame rebuilds what it needs."""
        with self._lock:
            if len(self._rasters) > keep:
                self._weights = None
            while len(self._rasters) > max(keep, 0):
                self._rasters.popitem(last=False)

    def close(self) -> None:
        """Free the rasteriser (VTK's window), the worker threads and the caches."""
        with self._lock:
            self.bands.close()
            if self._rasterizer is not None:
                self._rasterizer.close()
                self._rasterizer = None
            self._meshes.clear()
            self._rasters.clear()

    def _shade(self, raster: _Raster, shading: str, samples: Samples, plans: list[ShadingPlan],
               images: list[np.ndarray]) -> float | None:
        """Every covered pixel's colour into the (P, 3) ``images``, one per plan; returns the
        seconds spent on the samples' term weights (0 when the last frame's are re-used; None
        when a frame too large to keep them had them computed block by block with the colours).

        E = Wᵀ·C: the weights W (:func:`~explorer.core.evaluate.term_weights`, the lighting's
        geometry) times the term colours C.  When only colours changed since the last frame (same
        visibility buffer, same :func:`~explorer.core.evaluate.weight_key`), W is re-used and only the
        product is formed.  Per pixel, the pixels go in bands, one per core, block by block (small
        matrix products: a large one would start OpenBLAS's own threads, which then spin against
        the bands)."""
        key = weight_key(plans)
        colors = [term_colors(q) for q in plans]
        n_samples = samples.points[0].size

        def weigh(b: slice, out: list[np.ndarray] | None = None) -> list[np.ndarray]:
            return term_weights(plans, tuple(c[b] for c in samples.points),
                                tuple(c[b] for c in samples.normals), out=out)

        last = self._weights
        weights_time: float | None = 0.0
        if last is not None and last.matches(raster, shading, key):
            weights: list[np.ndarray] | None = last.weights
        else:
            self.counters["weights"] += 1
            if sum(c.shape[0] for c in colors) * n_samples * 8 <= MAX_CACHED_WEIGHT_BYTES:
                weights = [np.empty((c.shape[0], n_samples)) for c in colors]
                t0 = time.perf_counter()
                self._per_sample(samples, lambda b: weigh(b, [w[:, b] for w in weights]))
                weights_time = time.perf_counter() - t0
                self._weights = _Weights(raster, shading, key, weights)
            else:                               # too large to keep: block by block, then gone
                weights, weights_time, self._weights = None, None, None

        def block_weights(b: slice) -> list[np.ndarray]:
            return weigh(b) if weights is None else [w[:, b] for w in weights]

        pixel = raster.cover.pixel
        if samples.corners is None:             # a sample per pixel: colour straight into the images
            def colour_pixels(b: slice) -> None:
                rows = pixel[b]
                for image, w, c in zip(images, block_weights(b), colors, strict=True):
                    kernels.put_rows(rows, compose(w, c), image)
            self._per_sample(samples, colour_pixels)
            return weights_time
        colours = [np.empty((n_samples, 3)) for _ in plans]   # per vertex or face: the samples,

        def colour_samples(b: slice) -> None:
            for e, w, c in zip(colours, block_weights(b), colors, strict=True):
                compose(w, c, out=e[b])
        self._per_sample(samples, colour_samples)

        def blend(b: slice) -> None:                          # then their pixels
            for image, e in zip(images, colours, strict=True):
                samples.compose_into(image, e, raster.cover, b)
        self.bands(pixel.size, blend, block=max(pixel.size, 1))        # one call per band
        return weights_time

    def _per_sample(self, samples: Samples, job: Callable[[slice], object]) -> None:
        """``job(block)`` over the samples: in bands when there is one per pixel, else serially
        (a few per triangle)."""
        (self.bands if samples.corners is None else serial)(samples.points[0].size, job)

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

    def _raster(self, scene: Scene, size: tuple[int, int],
                meanwhile: Callable[[bool], Any]) -> tuple[_Raster, float, Any]:
        """(visibility buffer, seconds spent drawing it now (0 when cached), ``meanwhile(drawing)``):
        ``meanwhile(True)`` runs on this thread while the ids are drawn, ``meanwhile(False)`` after a
        cache hit."""
        key, prepared, table = self._mesh(scene.mesh)
        raster_key = (key, scene.camera, size)
        raster = self._rasters.pop(raster_key, None)
        elapsed = 0.0
        if raster is None:
            t0 = time.perf_counter()
            if self._rasterizer is None:
                self._rasterizer = rasterizer(self.raster, self._max_meshes)
            drawing = self._rasterizer.submit(key, prepared, scene.camera, size,
                                              cull=table.may_cull(scene.camera.position))
            extra = meanwhile(True)
            ids, matrices, timings = drawing.result()
            raster = _Raster(ids, matrices, table, timings)
            self.counters["raster"] += 1
            elapsed = time.perf_counter() - t0
        else:
            extra = meanwhile(False)
        self._rasters[raster_key] = raster                      # most recently used last
        pixels = sum(r.ids.size for r in self._rasters.values())
        while len(self._rasters) > 1 and (len(self._rasters) > self._max_rasters
                                          or pixels > MAX_CACHED_PIXELS):
            _, oldest = self._rasters.popitem(last=False)
            pixels -= oldest.ids.size
        return raster, elapsed, extra


def _weigher(raster: _Raster, samples: Samples, plan: ShadingPlan, kept: _Weights | None,
             k: int) -> Callable[[], np.ndarray]:
    """``Frame.weigher``: the frame's term weights per pixel, (terms, H·W) float32 — from the
    weights kept for re-colouring, or (a frame too large to keep them) evaluated again."""
    def weigh() -> np.ndarray:
        if kept is not None:
            w = kept.weights[k]
        else:
            w = term_weights([plan], samples.points, samples.normals)[0]
        return samples.pixel_weights(w, raster.cover, raster.ids.size)
    return weigh


def _black_images(size: tuple[int, int], count: int, *, touch: bool) -> list[np.ndarray]:
    """``count`` black (H, W, 3) images of ``size`` = (W, H), for the covered pixels' colours to
    be scattered into.  ``touch``: write the zeros now (while the ids are drawn), so that the memory is
    ready before the scatter; else leave zeroing to the allocator (pages untouched by the
    scatter may never need it)."""
    width, height = size
    if not touch:
        return [np.zeros((height, width, 3)) for _ in range(count)]
    images = [np.empty((height, width, 3)) for _ in range(count)]
    for image in images:
        image.fill(0.0)
    return images


# --- the shared renderer --------------------------------------------------------------------

_SHARED: dict[tuple[str, str], Renderer] = {}
_SHARED_LOCK = threading.Lock()


def default_renderer(name: str = "default", raster: str | None = None) -> Renderer:
    """The shared Renderer called ``name`` drawing with ``raster`` (default: :func:`default_raster`),
    created on first use: "default" is the one behind :func:`render`; a separate name (the study
    panel's "study") keeps its own caches."""
    key = (name, default_raster() if raster is None else check_raster(raster))
    with _SHARED_LOCK:
        if key not in _SHARED:
            _SHARED[key] = Renderer(raster=key[1])
        return _SHARED[key]


def render(scene: Scene, shading: str | None = None, model: str | None = None,
           window_size: Sequence[int] | None = None, *, raster: str | None = None) -> Frame:
    """Render ``scene`` with the shared, caching :class:`Renderer` (see :meth:`Renderer.render`);
    ``raster``: "numba" or "vtk" (see :class:`Renderer`)."""
    return default_renderer(raster=raster).render(scene, shading, model, window_size)


def render_models(scene: Scene, models: Sequence[str] | None = None, shading: str | None = None,
                  window_size: Sequence[int] | None = None, *,
                  raster: str | None = None) -> dict[str, Frame]:
    """:meth:`Renderer.render_models` on the shared renderer drawing with ``raster``."""
    return default_renderer(raster=raster).render_models(scene, models, shading, window_size)
