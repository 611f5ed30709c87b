"""Rasterization in compiled loops: the visibility buffer without a GL stack.

The same visibility buffer as :mod:`explorer.renderer.raster` (VTK through EGL) — ``ids[row, col]``
the id of the triangle seen at each pixel centre, −1 for the background, row 0 at the top — drawn
by numba on the CPU with the renderer's own camera matrices (:mod:`explorer.renderer.projection`,
VTK's formulas, the clipping range reset from the mesh's bounds before every draw).

1. **Project.** Each vertex p through the composite matrix M = P·V to clip coordinates
   (x, y, z, w), then to the screen: column x_s = (x/w + 1)·W/2, row y_s = (1 − y/w)·H/2, depth
   z/w ∈ [−1, 1].
2. **Clip** against the near plane (z ≥ −w) and the far plane (z ≤ w) in clip coordinates
   (Sutherland–Hodgman), as OpenGL does: a camera inside a closed mesh sees the triangles that
   cross the near plane cut there, not dropped.  The other four planes need no clipping: pixels
   outside the window are never visited.
3. **Cull** where the renderer may (``TriangleTable.may_cull``): counter-clockwise in NDC is the
   front; the screen's y points down, so there the front's signed area is negative.  A triangle of
   zero area is not drawn.
4. **Fill rule: pixel centres, top-left.**  The corners are snapped to 1/256 pixel (8 sub-pixel
   bits, as GPUs and Mesa's llvmpipe do: without it ~0.1 % of VTK's pixels, all on edges, went
   to the neighbour triangle; with it a few in a million).  Pixel (col, row) is covered when its centre
   (col + ½, row + ½) lies inside the triangle, or on an edge that is a *top* edge (horizontal,
   the triangle below it) or a *left* edge (the triangle to its right) — Direct3D's and OpenGL's
   usual rule, so a pixel centre on an edge shared by two triangles belongs to exactly one of them.
   On the grid the edge functions are exact (corners within ~10⁵ pixels of the window); for the
   far corners a clipped triangle can have, each edge function is evaluated from the edge's two
   corners in one fixed order (whichever triangle asks), so the two triangles of a shared edge
   always see the same value with opposite signs: no cracks, no pixel covered by two neighbours.
5. **Depth test:** the NDC depth z/w, interpolated linearly on the screen (where it is affine),
   against a float64 depth buffer cleared to +∞; a fragment passes when it is **nearer or as
   near** (OpenGL's ``GL_LEQUAL``, VTK's choice), so of two triangles at exactly the same depth
   the later one in the mesh wins.

Compared with VTK's ids (``tests/renderer/test_zbuffer.py``) the two agree on ≥ 99.9 % of the pixels
and differ only on edges (a pixel whose neighbour shows another id): Mesa keeps depth in 24 bits
and its edge functions in fixed point, this module computes both in float64.

One thread draws; it releases the GIL, so the renderer makes its black images meanwhile.
"""

from __future__ import annotations

import os
import threading
import time
import weakref
from collections import OrderedDict
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numpy as np

from ..core.jit import njit
from ..core.scene import Camera
from .projection import CameraMatrices, camera_matrices, clipping_range, view_depths

#: ``cull`` as the loops take it.
CULL = {"none": 0, "back": 1, "front": 2}

#: Sub-pixel steps per pixel the corners are snapped to (8 bits, as GPUs and Mesa's llvmpipe do).
SUBPIXELS = 256.0

#: A triangle clipped by two planes has at most 5 corners; room for the clipper's two buffers.
_MAX_POLYGON = 8


@njit(nogil=True, inline="always", error_model="numpy")
def to_screen(x: float, y: float, z: float, w: float, width: int,
              height: int) -> tuple[float, float, float, float]:
    """Clip coordinates → (column, row (0 at the top), NDC depth z/w, 1/w)."""
    inv_w = 1.0 / w
    return (x * inv_w + 1.0) * 0.5 * width, (1.0 - y * inv_w) * 0.5 * height, z * inv_w, inv_w


@njit(nogil=True, inline="always", error_model="numpy")
def snap(v: float) -> float:
    """A screen coordinate on the sub-pixel grid: the nearest multiple of 1/:data:`SUBPIXELS`."""
    return np.round(v * SUBPIXELS) / SUBPIXELS


@njit(nogil=True, error_model="numpy")
def project(points: np.ndarray, m: np.ndarray, width: int, height: int, clip: np.ndarray,
            screen: np.ndarray, grid: np.ndarray) -> None:
    """Each vertex through the composite matrix ``m``, into three (V, 4) arrays: ``clip`` its clip
    coordinates (x, y, z, w); where w > 0 (in front of the eye) ``screen`` :func:`to_screen` of
    them (column, row, depth, 1/w) and ``grid`` what :func:`rasterise` reads — column and row
    :func:`snap`-ped, depth, and 1.0 when the vertex lies between the near and far planes, else 0.0
    (a compact copy: the corners of 200k triangles are read in the order of the mesh)."""
    for i in range(points.shape[0]):
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        for k in range(4):
            clip[i, k] = m[k, 0] * x + m[k, 1] * y + m[k, 2] * z + m[k, 3]
        w = clip[i, 3]
        if w > 0.0:
            screen[i, 0], screen[i, 1], screen[i, 2], screen[i, 3] = to_screen(
                clip[i, 0], clip[i, 1], clip[i, 2], w, width, height)
            grid[i, 0], grid[i, 1], grid[i, 2] = snap(screen[i, 0]), snap(screen[i, 1]), screen[i, 2]
            grid[i, 3] = 1.0 if -w <= clip[i, 2] <= w else 0.0
        else:
            screen[i, :] = np.nan
            grid[i, :3], grid[i, 3] = np.nan, 0.0


@njit(nogil=True, inline="always", error_model="numpy")
def edge(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> float:
    """Twice the signed area of (a, b, p) on the screen (y down): > 0 when p is right of a → b."""
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


@njit(nogil=True, inline="always", error_model="numpy")
def _canonical(ax: float, ay: float, bx: float, by: float) -> tuple[float, float, float, float, float]:
    """The edge a → b as (lo, hi, sign): its corners in one fixed order, whichever way it is run,
    so that ``sign · edge(lo, hi, p)`` is exactly −1 times the value for b → a."""
    if ax < bx or (ax == bx and ay < by):
        return ax, ay, bx, by, 1.0
    return bx, by, ax, ay, -1.0


@njit(nogil=True, inline="always", error_model="numpy")
def _top_left(ax: float, ay: float, bx: float, by: float) -> bool:
    """Whether a → b is a top or left edge of a triangle wound clockwise on the screen (y down)."""
    return (ay == by and bx > ax) or by < ay


@njit(nogil=True, error_model="numpy")
def fill(x0: float, y0: float, z0: float, x1: float, y1: float, z1: float, x2: float, y2: float,
         z2: float, t: int, cull: int, width: int, height: int, depth: np.ndarray,
         ids: np.ndarray) -> None:
    """One triangle (screen corners (x, y) on the sub-pixel grid, with depths z) into the
    z-buffer with id ``t``: the pixel centres it covers by the top-left rule, each kept where its
    depth passes (≤)."""
    area = edge(x0, y0, x1, y1, x2, y2)
    if area == 0.0 or (cull == 1 and area > 0.0) or (cull == 2 and area < 0.0):
        return
    if area < 0.0:                                     # wound clockwise on the screen from here on
        x1, y1, z1, x2, y2, z2, area = x2, y2, z2, x1, y1, z1, -area
    inv_area = 1.0 / area
    col0 = int(max(np.ceil(min(x0, x1, x2) - 0.5), 0.0))
    col1 = int(min(np.floor(max(x0, x1, x2) - 0.5), width - 1.0))
    row0 = int(max(np.ceil(min(y0, y1, y2) - 0.5), 0.0))
    row1 = int(min(np.floor(max(y0, y1, y2) - 0.5), height - 1.0))
    if col0 > col1 or row0 > row1:                     # a sliver between pixel centres
        return
    # edge i runs from corner i+1 to corner i+2; its function is corner i's barycentric weight
    a0x, a0y, b0x, b0y, s0 = _canonical(x1, y1, x2, y2)
    a1x, a1y, b1x, b1y, s1 = _canonical(x2, y2, x0, y0)
    a2x, a2y, b2x, b2y, s2 = _canonical(x0, y0, x1, y1)
    tl0, tl1, tl2 = _top_left(x1, y1, x2, y2), _top_left(x2, y2, x0, y0), _top_left(x0, y0, x1, y1)
    for row in range(row0, row1 + 1):
        py = row + 0.5
        r0, r1, r2 = (b0x - a0x) * (py - a0y), (b1x - a1x) * (py - a1y), (b2x - a2x) * (py - a2y)
        for col in range(col0, col1 + 1):
            px = col + 0.5                             # edge(a, b, p) = r − (b_y − a_y)·(p_x − a_x)
            w0 = s0 * (r0 - (b0y - a0y) * (px - a0x))
            w1 = s1 * (r1 - (b1y - a1y) * (px - a1x))
            w2 = s2 * (r2 - (b2y - a2y) * (px - a2x))
            if (w0 > 0.0 or (w0 == 0.0 and tl0)) and (w1 > 0.0 or (w1 == 0.0 and tl1)) \
                    and (w2 > 0.0 or (w2 == 0.0 and tl2)):
                d = (w0 * z0 + w1 * z1 + w2 * z2) * inv_area
                p = row * width + col
                if d <= depth[p]:
                    depth[p] = d
                    ids[p] = t


@njit(nogil=True, inline="always", error_model="numpy")
def _before(p: np.ndarray, q: np.ndarray) -> bool:
    """Lexicographic order of two clip-space points: a segment's ends are always taken in it."""
    for k in range(4):
        if p[k] != q[k]:
            return p[k] < q[k]
    return False


@njit(nogil=True, error_model="numpy")
def clip_polygon(src: np.ndarray, n: int, dst: np.ndarray, side: float) -> int:
    """Sutherland–Hodgman: the first ``n`` corners of ``src`` (clip coordinates) cut by the plane
    w + side·z ≥ 0 (side +1: the near plane, −1: the far plane) into ``dst``; returns how many.
    Where an edge crosses the plane the new corner is interpolated from its two ends in
    :func:`_before` order, so two triangles sharing the edge get the same corner."""
    m = 0
    for i in range(n):
        j = (i + 1) % n
        di, dj = src[i, 3] + side * src[i, 2], src[j, 3] + side * src[j, 2]
        if di >= 0.0:
            dst[m, :] = src[i, :]
            m += 1
        if (di >= 0.0) != (dj >= 0.0):
            p, q, dp, dq = (i, j, di, dj) if _before(src[i], src[j]) else (j, i, dj, di)
            s = dp / (dp - dq)
            for k in range(4):
                dst[m, k] = src[p, k] + s * (src[q, k] - src[p, k])
            m += 1
    return m


@njit(nogil=True, error_model="numpy")
def _fill_clipped(clip: np.ndarray, a: int, b: int, c: int, t: int, cull: int, width: int,
                  height: int, depth: np.ndarray, ids: np.ndarray, poly: np.ndarray,
                  spare: np.ndarray) -> None:
    """Triangle (a, b, c), which crosses the near or the far plane: clipped, then filled as a fan."""
    poly[0, :], poly[1, :], poly[2, :] = clip[a, :], clip[b, :], clip[c, :]
    n = clip_polygon(spare, clip_polygon(poly, 3, spare, 1.0), poly, -1.0)
    for i in range(n):
        x, y, spare[i, 2], _ = to_screen(poly[i, 0], poly[i, 1], poly[i, 2], poly[i, 3], width,
                                         height)
        spare[i, 0], spare[i, 1] = snap(x), snap(y)
    for i in range(1, n - 1):
        fill(spare[0, 0], spare[0, 1], spare[0, 2], spare[i, 0], spare[i, 1], spare[i, 2],
             spare[i + 1, 0], spare[i + 1, 1], spare[i + 1, 2], t, cull, width, height, depth, ids)


@njit(nogil=True, error_model="numpy")
def rasterise(corners: np.ndarray, clip: np.ndarray, grid: np.ndarray, cull: int, width: int,
              height: int, depth: np.ndarray, ids: np.ndarray) -> None:
    """The z-buffer: per pixel centre the nearest triangle's id into the flat ``ids`` (−1 where
    none); ``cull``: 0 none, 1 back faces, 2 front faces.  Triangles wholly between the near and
    far planes are filled from their projected corners (``grid``), the others clipped first."""
    depth[:] = np.inf
    ids[:] = -1
    poly, spare = np.empty((_MAX_POLYGON, 4)), np.empty((_MAX_POLYGON, 4))
    for t in range(corners.shape[0]):
        a, b, c = corners[t, 0], corners[t, 1], corners[t, 2]
        if grid[a, 3] + grid[b, 3] + grid[c, 3] == 3.0:
            fill(grid[a, 0], grid[a, 1], grid[a, 2], grid[b, 0], grid[b, 1], grid[b, 2],
                 grid[c, 0], grid[c, 1], grid[c, 2], t, cull, width, height, depth, ids)
        else:
            _fill_clipped(clip, a, b, c, t, cull, width, height, depth, ids, poly, spare)


def draw(points: np.ndarray, corners: np.ndarray, matrices: CameraMatrices, cull: str,
         size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """The visibility buffer of the triangles ``corners`` (T, 3) of ``points`` (V, 3) seen
    through ``matrices``: (ids (H, W) int32, −1 for the background; the vertices' screen
    coordinates (V, 4): column, row, NDC depth, 1/w — NaN behind the eye)."""
    width, height = size
    clip, screen, grid = (np.empty((points.shape[0], 4)) for _ in range(3))
    project(points, matrices.projection, width, height, clip, screen, grid)
    ids = np.empty(width * height, dtype=np.int32)
    rasterise(corners, clip, grid, CULL[cull], width, height, np.empty(width * height), ids)
    return ids.reshape(height, width), screen


def mesh_arrays(mesh: Any) -> tuple[np.ndarray, np.ndarray, tuple[float, ...]]:
    """(points (V, 3), corners (T, 3), bounds (xmin, xmax, ymin, ymax, zmin, zmax)) of a triangle
    mesh prepared by :func:`explorer.renderer.meshes.build_mesh`."""
    points = np.ascontiguousarray(mesh.points, dtype=np.float64)
    corners = np.ascontiguousarray(np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 4)[:, 1:])
    bounds = tuple(float(v) for v in np.column_stack([points.min(axis=0), points.max(axis=0)]).ravel())
    return points, corners, bounds


def visibility(points: np.ndarray, corners: np.ndarray, bounds: tuple[float, ...], camera: Camera,
               size: tuple[int, int], cull: str = "none") -> tuple[np.ndarray, CameraMatrices]:
    """(ids (H, W), camera matrices) of a mesh seen by ``camera``, the clipping range reset from
    ``bounds`` as VTK does; a mesh wholly behind the eye draws nothing."""
    width, height = size
    if view_depths(bounds, camera).max() <= 0.0:        # VTK's reset would give a degenerate range
        return np.full((height, width), -1, dtype=np.int32), camera_matrices(camera, width / height,
                                                                             (0.01, 1.0))
    matrices = camera_matrices(camera, width / height, clipping_range(bounds, camera))
    return draw(points, corners, matrices, cull, size)[0], matrices


class ZBuffer:
    """Visibility buffers drawn by the compiled loops on a thread of their own (the interface of
    :class:`explorer.renderer.raster.Rasterizer`); each mesh's arrays are kept (LRU)."""

    def __init__(self, max_meshes: int = 4) -> None:
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="explorer-zbuffer")
        self._lock = threading.Lock()
        self._meshes: OrderedDict[Any, tuple[np.ndarray, np.ndarray, tuple[float, ...]]] = OrderedDict()
        self._max_meshes = max_meshes
        # the thread ends when the object is closed or dropped (the finalizer holds no reference to it)
        self._finalizer = weakref.finalize(self, self._executor.shutdown, wait=False)
        self.renders = 0                       # how many visibility buffers were drawn

    def visibility(self, key: Any, mesh: Any, camera: Camera, window_size: tuple[int, int],
                   *, cull: str = "none") -> tuple[np.ndarray, CameraMatrices, dict[str, float]]:
        """Draw ``mesh`` seen by ``camera``: (ids (H, W), camera matrices, timings)."""
        return self.submit(key, mesh, camera, window_size, cull=cull).result()

    def submit(self, key: Any, mesh: Any, camera: Camera, window_size: tuple[int, int],
               *, cull: str = "none") -> Future[tuple[np.ndarray, CameraMatrices, dict[str, float]]]:
        """:meth:`visibility` without waiting: a Future of its result (the loops release the GIL)."""
        with self._lock:
            return self._executor.submit(self._draw, key, mesh, camera, window_size, cull)

    def close(self) -> None:
        """End the drawing thread and forget the meshes."""
        with self._lock:
            self._finalizer()
            self._meshes.clear()

    def _draw(self, key: Any, mesh: Any, camera: Camera, window_size: tuple[int, int],
              cull: str) -> tuple[np.ndarray, CameraMatrices, dict[str, float]]:
        t0 = time.perf_counter()
        arrays = self._meshes.pop(key, None) or mesh_arrays(mesh)
        self._meshes[key] = arrays                 # most recently used last
        while len(self._meshes) > self._max_meshes:
            self._meshes.popitem(last=False)
        ids, matrices = visibility(*arrays, camera, window_size, cull)
        self.renders += 1
        return ids, matrices, {"raster_render": time.perf_counter() - t0, "readback": 0.0}


#: What a :class:`~explorer.renderer.render.Renderer` can draw its visibility buffers with: the
#: compiled loops of this module ("numba", the default: no GL needed) or VTK through EGL/OpenGL
#: ("vtk", :mod:`explorer.renderer.raster`).
RASTERS = ("numba", "vtk")

#: The environment variable that names the default rasteriser (``explorer serve --raster vtk``
#: sets it, so that a class's student processes draw the same way).
RASTER_VARIABLE = "EXPLORER_RASTER"


def check_raster(raster: object, what: str = "raster") -> str:
    """``raster`` if it names a rasteriser, else a ValueError saying which ones there are."""
    if raster not in RASTERS:
        raise ValueError(f"{what} must be one of {', '.join(RASTERS)}, got {raster!r}")
    return str(raster)


def default_raster() -> str:
    """The rasteriser named by ``$EXPLORER_RASTER``, "numba" when it is unset or empty."""
    return check_raster(os.environ.get(RASTER_VARIABLE) or "numba", f"${RASTER_VARIABLE}")


def rasterizer(raster: str, max_meshes: int) -> Any:
    """A new :class:`ZBuffer` ("numba") or VTK :class:`~explorer.renderer.raster.Rasterizer` ("vtk")."""
    if check_raster(raster) == "vtk":
        from .raster import Rasterizer

        return Rasterizer(max_meshes=max_meshes)
    return ZBuffer(max_meshes=max_meshes)
