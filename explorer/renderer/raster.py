"""Rasterization by VTK: a *visibility buffer* — which triangle covers each pixel centre.

The renderer's option ``raster="vtk"`` (``--raster vtk``), and the tests' oracle for the default,
:mod:`explorer.renderer.zbuffer`, which draws the same buffer without a GL stack.

VTK draws the triangle mesh unlit, every triangle in its own colour RGB = id + 1 (24 bits,
so up to 16 777 214 triangles), on a black background, with **anti-aliasing off** (multisampling
or FXAA would blend two ids into a third).  Reading the pixels back and decoding the colours gives
the triangle id per pixel (−1 = background); nothing else is taken from VTK — the lighting is
ours (:mod:`explorer.renderer.reconstruct`, :mod:`explorer.core.shading`).

Orientation: ``ids[row, col]`` with row 0 at the **top**, like ``pyvista.Plotter.screenshot()``
(VTK's buffers start at the bottom row).  The camera is copied into VTK on every render, and the
clipping range is reset from the mesh bounds so the whole mesh lies between the near and far
planes (a mesh behind the camera simply draws nothing).

OpenGL contexts belong to one thread.  All VTK calls therefore run on one private worker thread
per :class:`Rasterizer`, so callers may come from any thread (the web UI shades off its event
loop); a lock serializes them.
"""

from __future__ import annotations

import os
import sys
import threading
import time
import weakref
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numpy as np

from ..core.scene import Camera
from .projection import CameraMatrices, view_depths

#: Largest triangle count the 24-bit id colours can encode (0 is the background).
MAX_TRIANGLES = 2**24 - 2

#: Largest window side accepted.
MAX_WINDOW_SIDE = 4096


def id_colors(n_triangles: int) -> np.ndarray:
    """(T, 3) uint8 colours encoding triangle id + 1: R = low byte, G = middle, B = high byte."""
    if n_triangles > MAX_TRIANGLES:
        raise ValueError(f"meshes may have at most {MAX_TRIANGLES} triangles, got {n_triangles}")
    code = np.arange(1, n_triangles + 1, dtype=np.uint32)
    return np.stack([code & 0xFF, (code >> 8) & 0xFF, (code >> 16) & 0xFF], axis=1).astype(np.uint8)


def decode_ids(rgba: np.ndarray, width: int, height: int) -> np.ndarray:
    """VTK's RGBA bytes (bottom row first) → (H, W) int32 triangle ids, −1 for the background."""
    code = rgba.view(np.uint32).reshape(height, width)[::-1] & 0xFFFFFF
    return code.astype(np.int32) - 1


class _GL:
    """What lives on the VTK thread: the render window, its renderer, one actor per mesh."""

    def __init__(self, max_meshes: int) -> None:
        self.max_meshes = max_meshes
        self.window: Any = None
        self.renderer: Any = None
        self.actors: dict[Any, Any] = {}      # mesh key → vtkActor (insertion order = LRU order)

    def ensure_window(self) -> tuple[Any, Any]:
        if self.window is None:
            _prefer_egl_without_display()
            import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (registers the OpenGL window)
            from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow

            window = vtkRenderWindow()
            window.SetOffScreenRendering(True)
            window.SetMultiSamples(0)                  # anti-aliasing off: ids must stay exact
            window.SetAlphaBitPlanes(True)
            renderer = vtkRenderer()
            renderer.SetBackground(0.0, 0.0, 0.0)
            renderer.SetUseFXAA(False)
            window.AddRenderer(renderer)
            self.window, self.renderer = window, renderer
        return self.window, self.renderer

    def actor(self, key: Any, mesh: Any) -> Any:
        actor = self.actors.pop(key, None)
        if actor is None:
            actor = _id_actor(mesh)
            self.renderer.AddActor(actor)
            while len(self.actors) >= self.max_meshes:
                oldest = next(iter(self.actors))
                self.renderer.RemoveActor(self.actors.pop(oldest))
        self.actors[key] = actor               # most recently used last
        return actor

    def release(self) -> None:
        if self.window is None:
            return
        for actor in self.actors.values():
            self.renderer.RemoveActor(actor)
        self.actors.clear()
        self.window.Finalize()
        self.window = self.renderer = None


def _release(executor: ThreadPoolExecutor, gl: _GL) -> None:
    """Free the window on its own thread, then let the thread end (also when garbage-collected)."""
    try:
        executor.submit(gl.release)
    except RuntimeError:                        # interpreter shutting down: nothing to schedule
        pass
    executor.shutdown(wait=False)


class Rasterizer:
    """An off-screen VTK render window drawing visibility buffers; one actor per cached mesh."""

    def __init__(self, max_meshes: int = 4) -> None:
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="explorer-vtk")
        self._lock = threading.Lock()
        self._gl = _GL(max_meshes)
        self._finalizer = weakref.finalize(self, _release, self._executor, self._gl)
        self.renders = 0                       # how many visibility buffers VTK drew

    def visibility(self, key: Any, mesh: Any, camera: Camera, window_size: tuple[int, int],
                   *, cull: str = "none") -> tuple[np.ndarray, CameraMatrices, dict[str, float]]:
        """Draw ``mesh`` (triangles only) seen by ``camera``: (ids (H, W), camera matrices, timings).

        ``cull``: "none", "back" or "front" — which faces VTK may skip (closed meshes only).
        Thread-safe; the drawing itself happens on the VTK thread.
        """
        return self.submit(key, mesh, camera, window_size, cull=cull).result()

    def submit(self, key: Any, mesh: Any, camera: Camera, window_size: tuple[int, int],
               *, cull: str = "none") -> Future[tuple[np.ndarray, CameraMatrices, dict[str, float]]]:
        """:meth:`visibility` without waiting: a Future of its result.  VTK releases the GIL while
        it draws, so the caller can do other work meanwhile."""
        with self._lock:
            return self._executor.submit(self._draw, key, mesh, camera, window_size, cull)

    def close(self) -> None:
        """Release the render window and its thread (the object can not be used afterwards)."""
        with self._lock:
            self._finalizer()

    def _draw(self, key: Any, mesh: Any, camera: Camera, window_size: tuple[int, int],
              cull: str) -> tuple[np.ndarray, CameraMatrices, dict[str, float]]:
        """On the VTK thread: set up actor, culling, size and camera; draw; read the ids back."""
        from vtkmodules.util.numpy_support import vtk_to_numpy
        from vtkmodules.vtkCommonCore import vtkUnsignedCharArray

        t0 = time.perf_counter()
        window, renderer = self._gl.ensure_window()
        actor = self._gl.actor(key, mesh)
        for other in self._gl.actors.values():
            other.SetVisibility(other is actor)
        prop = actor.GetProperty()
        prop.SetBackfaceCulling(cull == "back")
        prop.SetFrontfaceCulling(cull == "front")
        width, height = window_size
        if tuple(window.GetSize()) != (width, height):
            window.SetSize(width, height)
        vtk_camera = renderer.GetActiveCamera()
        _set_camera(vtk_camera, camera)
        if view_depths(mesh.bounds, camera).max() <= 0.0:   # all of the mesh behind the camera:
            vtk_camera.SetClippingRange(0.01, 1.0)      # nothing to draw (VTK's reset would give a
            ids = np.full((height, width), -1, dtype=np.int32)    # degenerate range)
            t1 = t2 = time.perf_counter()
        else:
            renderer.ResetCameraClippingRange(*mesh.bounds)
            window.Render()
            t1 = time.perf_counter()
            buffer = vtkUnsignedCharArray()
            window.GetRGBACharPixelData(0, 0, width - 1, height - 1, 0, buffer, 0)
            ids = decode_ids(vtk_to_numpy(buffer), width, height)
            self.renders += 1
            t2 = time.perf_counter()
        return ids, _matrices(vtk_camera, camera, width / height), {"raster_render": t1 - t0,
                                                                  "readback": t2 - t1}


def _prefer_egl_without_display() -> None:
    """On Linux without an X display, ask VTK for its EGL window straight away (VTK would try X
    first, log "bad X server connection", and then fall back to EGL anyway)."""
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY") \
            and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def id_surface(mesh: Any) -> Any:
    """The triangles of ``mesh`` with unshared corners, each corner coloured with its triangle's
    id colour (point data "explorer_id"): three equal colours interpolate to exactly that colour.

    Why not cell colours: VTK draws cell scalars by looking each fragment's primitive up in a
    texture buffer, which made llvmpipe's draw 14 % slower at 20k triangles and 25 % at 200k
    (measured here) than per-vertex colours, although this surface has three times the vertices.
    """
    import pyvista as pv

    corners = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 4)[:, 1:]
    n = corners.shape[0]
    faces = np.empty((n, 4), dtype=np.int64)
    faces[:, 0] = 3
    faces[:, 1:] = np.arange(3 * n).reshape(n, 3)
    surface = pv.PolyData(np.asarray(mesh.points)[corners.reshape(-1)], faces=faces.reshape(-1))
    surface.point_data["explorer_id"] = np.repeat(id_colors(n), 3, axis=0)
    return surface


def _id_actor(mesh: Any) -> Any:
    """A VTK actor drawing each triangle unlit in its id colour."""
    from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper

    mapper = vtkPolyDataMapper()
    mapper.SetInputData(id_surface(mesh))
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectColorArray("explorer_id")
    mapper.SetColorModeToDirectScalars()       # uint8 RGB used as is, no lookup table
    mapper.ScalarVisibilityOn()
    mapper.InterpolateScalarsBeforeMappingOff()
    actor = vtkActor()
    actor.SetMapper(mapper)
    prop = actor.GetProperty()
    prop.LightingOff()                          # colour = the id colour, exactly
    prop.SetInterpolationToFlat()
    prop.SetAmbient(1.0)
    prop.SetDiffuse(0.0)
    prop.SetSpecular(0.0)
    return actor


def _set_camera(vtk_camera: Any, camera: Camera) -> None:
    """Copy every field of ``camera`` into the VTK camera (nothing stale survives)."""
    vtk_camera.SetPosition(*camera.position)
    vtk_camera.SetFocalPoint(*camera.focal_point)
    vtk_camera.SetViewUp(*camera.view_up)
    vtk_camera.SetViewAngle(camera.view_angle)
    vtk_camera.SetParallelProjection(camera.parallel_projection)
    vtk_camera.SetParallelScale(camera.parallel_scale)
    vtk_camera.OrthogonalizeViewUp()


def _matrices(vtk_camera: Any, camera: Camera, aspect: float) -> CameraMatrices:
    m = vtk_camera.GetCompositeProjectionTransformMatrix(aspect, -1.0, 1.0)
    projection = np.array([[m.GetElement(i, j) for j in range(4)] for i in range(4)])
    return CameraMatrices(projection=projection, inverse=np.linalg.inv(projection),
                          position=camera.position, direction=camera.direction,
                          parallel=camera.parallel_projection)
