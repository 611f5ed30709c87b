"""Compiled per-pixel loops of the renderer (numba): coverage, the ray's hit and normal, blending.

Per covered pixel the reconstruction evaluates a handful of per-triangle affine maps of the
pixel's NDC (x, y) (:class:`explorer.reconstruct.TriangleMaps`).  Written with numpy that is about
forty whole-array passes, most of them gathers of one coefficient per pixel from per-triangle
columns; here it is one loop that reads a triangle's coefficients once (one row of a packed
table) and keeps every intermediate value in registers — the same arithmetic in the same order,
so the results are the numpy formulation's bit for bit (no fast-math, no fused multiply-add).

The same holds for the other per-pixel steps a GPU's rasterizer would do: listing the covered
pixels (:func:`coverage`) and, for flat and per-vertex shading, spreading the colours of the
faces or corners over the pixels (:func:`face_colours`, :func:`blend_corners`).

The loops release the GIL (``nogil``), so :mod:`explorer.bands` runs one band of pixels per core.
Nothing of the lecture's shading is here: the lighting stays in the numpy core
(:mod:`explorer.shading`).

The coefficient tables are (F, 3·k) float64, one row per visible triangle, each affine map
u(x, y) = u_x·x + u_y·y + u_1 stored as its three coefficients (u_x, u_y, u_1), evaluated as
(u_1 + u_x·x) + u_y·y.  A pixel's position in ``pixel`` (row·W + col) gives its NDC through
the tables ``xs`` (per column) and ``ys`` (per row) of :func:`explorer.rays.ndc_axes`; the
pixels must be in ascending order (as :func:`explorer.reconstruct.coverage` lists them), so that
the row is found by stepping forwards instead of by an integer division per pixel.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: The columns of the surface table: the maps det, t and the normal's x, y, z numerators.
SURFACE_MAPS = ("det", "t", "normal_x", "normal_y", "normal_z")
#: The columns of the weights table: the maps det, w₁ and w₂ numerators.
WEIGHT_MAPS = ("det", "w1", "w2")


@njit(nogil=True, cache=True, inline="always")
def _affine(c: np.ndarray, k: int, x: float, y: float) -> float:
    """The k-th map of coefficient row ``c`` at (x, y): (u_1 + u_x·x) + u_y·y."""
    return (c[3 * k + 2] + c[3 * k] * x) + c[3 * k + 1] * y


@njit(nogil=True, cache=True, inline="always")
def _inv_det(c: np.ndarray, x: float, y: float, min_det: float) -> float:
    """1/det of the pixel's ray and triangle; 0 where |det| <= ``min_det`` (ray along the plane)."""
    det = _affine(c, 0, x, y)
    return 1.0 / det if abs(det) > min_det else 0.0


@njit(nogil=True, cache=True, inline="always")
def _ray(varying: np.ndarray, j: int, x: float, y: float) -> float:
    """Component j of the ray's varying part at (x, y): (u_x·x + u_1) + u_y·y (as
    :meth:`explorer.rays.Rays.tables` splits it: a per-column and a per-row term)."""
    return (varying[0, j] * x + varying[2, j]) + varying[1, j] * y


@njit(nogil=True, cache=True)
def surface(start: int, stop: int, pixel: np.ndarray, local: np.ndarray, width: int,
            xs: np.ndarray, ys: np.ndarray, table: np.ndarray, parallel: bool,
            varying: np.ndarray, constant: np.ndarray, min_det: float,
            inv_det: np.ndarray, p: np.ndarray, n: np.ndarray) -> None:
    """Pixels ``start:stop``: 1/det into ``inv_det``, the hit p = o + t·d into the rows of the
    (3, N) ``p`` and the normal numerator, turned towards the camera (n·d <= 0), into ``n``.

    ``table``: the :data:`SURFACE_MAPS` per visible triangle; ``local``: each pixel's row in it.
    ``varying`` (3, 3): the ray's affine part, rows u_x, u_y, u_1 (the direction for a perspective
    camera, the origin for a parallel one); ``constant``: the eye or the direction.
    """
    fixed = (constant[0], constant[1], constant[2])
    row = pixel[start] // width if start < stop else 0
    for i in range(start, stop):
        while pixel[i] >= (row + 1) * width:         # pixels ascend: the row only grows
            row += 1
        x, y = xs[pixel[i] - row * width], ys[row]
        c = table[local[i]]
        r = _inv_det(c, x, y, min_det)
        inv_det[i] = r
        t = _affine(c, 1, x, y) * r
        moving = (_ray(varying, 0, x, y), _ray(varying, 1, x, y), _ray(varying, 2, x, y))
        o, d = (moving, fixed) if parallel else (fixed, moving)
        for j in range(3):
            p[j, i] = t * d[j] + o[j]                    # p = o + t·d
        nx, ny, nz = _affine(c, 2, x, y), _affine(c, 3, x, y), _affine(c, 4, x, y)
        if (nx * d[0] + ny * d[1]) + nz * d[2] > 0.0:    # facing away from the camera: flip
            nx, ny, nz = -nx, -ny, -nz
        n[0, i], n[1, i], n[2, i] = nx, ny, nz


@njit(nogil=True, cache=True)
def weights(start: int, stop: int, pixel: np.ndarray, local: np.ndarray, width: int,
            xs: np.ndarray, ys: np.ndarray, table: np.ndarray, min_det: float,
            inv_det: np.ndarray, w: np.ndarray) -> None:
    """Pixels ``start:stop``: 1/det into ``inv_det`` and the barycentric weights w₁, w₂ into the
    rows of the (2, N) ``w``; ``table``: the :data:`WEIGHT_MAPS` per visible triangle."""
    row = pixel[start] // width if start < stop else 0
    for i in range(start, stop):
        while pixel[i] >= (row + 1) * width:         # pixels ascend: the row only grows
            row += 1
        x, y = xs[pixel[i] - row * width], ys[row]
        c = table[local[i]]
        r = _inv_det(c, x, y, min_det)
        inv_det[i] = r
        w[0, i] = _affine(c, 1, x, y) * r
        w[1, i] = _affine(c, 2, x, y) * r


@njit(nogil=True, cache=True)
def coverage(ids: np.ndarray, n_triangles: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The covered pixels of the flat visibility buffer ``ids`` (−1 = background) in two passes:
    (pixel, triangle, faces, local) as :class:`explorer.reconstruct.Coverage` defines them."""
    seen = np.zeros(n_triangles, dtype=np.bool_)
    covered = 0
    for i in range(ids.size):
        t = ids[i]
        if t >= 0:
            if t >= n_triangles:                     # never index outside the tables
                raise ValueError("visibility buffer: a triangle id beyond the mesh's triangles")
            seen[t] = True
            covered += 1
    slot = np.empty(n_triangles, dtype=np.intp)
    visible = 0
    for t in range(n_triangles):
        if seen[t]:
            slot[t] = visible
            visible += 1
    faces = np.empty(visible, dtype=np.intp)
    for t in range(n_triangles):
        if seen[t]:
            faces[slot[t]] = t
    pixel = np.empty(covered, dtype=np.intp)
    triangle = np.empty(covered, dtype=np.intp)
    local = np.empty(covered, dtype=np.intp)
    j = 0
    for i in range(ids.size):
        t = ids[i]
        if t >= 0:
            pixel[j], triangle[j], local[j] = i, t, slot[t]
            j += 1
    return pixel, triangle, faces, local


@njit(nogil=True, cache=True)
def face_colours(start: int, stop: int, pixel: np.ndarray, local: np.ndarray, corners: np.ndarray,
                 e: np.ndarray, image: np.ndarray) -> None:
    """Flat: pixels ``start:stop`` take the colour E of their triangle's one sample
    (``corners[local[i], 0]``), written into row ``pixel[i]`` of the (H·W, 3) ``image``."""
    for i in range(start, stop):
        s, row = corners[local[i], 0], pixel[i]
        for c in range(3):
            image[row, c] = e[s, c]


@njit(nogil=True, cache=True)
def blend_corners(start: int, stop: int, pixel: np.ndarray, local: np.ndarray, corners: np.ndarray,
                  w1: np.ndarray, w2: np.ndarray, e: np.ndarray, image: np.ndarray) -> None:
    """Gouraud: pixels ``start:stop`` blend their triangle's corner colours,
    (w₀·E₀ + w₁·E₁) + w₂·E₂ with w₀ = (1 − w₁) − w₂, into row ``pixel[i]`` of ``image``."""
    for i in range(start, stop):
        f, row = local[i], pixel[i]
        s0, s1, s2 = corners[f, 0], corners[f, 1], corners[f, 2]
        b1, b2 = w1[i], w2[i]
        b0 = (1.0 - b1) - b2
        for c in range(3):
            image[row, c] = (e[s0, c] * b0 + e[s1, c] * b1) + e[s2, c] * b2
