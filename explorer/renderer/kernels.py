"""Compiled per-pixel loops of the renderer (numba): the work a GPU's rasterizer would do.

- :func:`coverage` lists the covered pixels and the visible triangles of a visibility buffer;
- :func:`triangle_maps` sets up Möller–Trumbore once per visible triangle, as affine maps of the
  pixel's NDC (x, y);
- :func:`surface` and :func:`barycentric` evaluate those maps per pixel: the ray's hit, the
  interpolated two-sided normal (turned by the triangle's side, not its own), the barycentric weights;
- :func:`face_colours` and :func:`blend_corners` spread the colours of faces (flat) or corners
  (per vertex) over the pixels; :func:`put_rows` writes the per-pixel colours (Phong shading)
  into the image.

Why compiled: per pixel these steps are short formulas on a few gathered values.  Written as
whole-array numpy, each formula would be a dozen passes and every coefficient a separate
fancy-index gather — about forty passes per pixel.  Here a loop reads a triangle's row of a
packed table once and keeps every intermediate value in registers.  The arithmetic is that of
the formulas written out in numpy, in the same order, with no fast-math (so no fused
multiply-add): bit for bit the same image.

Nothing of the lecture's shading is here: the lighting is the core's
(:func:`explorer.core.evaluate.term_weights`, compiled there from :mod:`explorer.core.pointwise`).
The loops release the GIL (``nogil``), so :mod:`explorer.renderer.bands` runs one band of pixels
per core.

Conventions: a coefficient table is (F, 3·k) float64, one row per visible triangle, each affine
map u(x, y) = u_x·x + u_y·y + u_1 stored as (u_x, u_y, u_1) and evaluated as (u_1 + u_x·x) + u_y·y.
A pixel's index in ``pixel`` (row·W + col) gives its NDC through the tables ``xs`` (per column)
and ``ys`` (per row) of :func:`explorer.renderer.rays.ndc_axes`; the pixels must ascend (as
:func:`coverage` lists them), so that the row is found by stepping forwards instead of by an
integer division per pixel.  ``local`` is each pixel's row in the tables of visible triangles.
"""

from __future__ import annotations

import numpy as np

from ..core.jit import njit
from ..core.validation import Vector3

#: The columns of the surface table: the maps det, t and the normal's x, y, z numerators.
SURFACE_MAPS = ("det", "t", "normal_x", "normal_y", "normal_z")
#: The columns of the barycentric table: the maps det, w₁ and w₂ numerators.
BARYCENTRIC_MAPS = ("det", "w1", "w2")
#: Their widths: three coefficients (u_x, u_y, u_1) per map.
SURFACE_COLUMNS, BARYCENTRIC_COLUMNS = 3 * len(SURFACE_MAPS), 3 * len(BARYCENTRIC_MAPS)


@njit(nogil=True, inline="always")
def _dot(a: Vector3, b: Vector3) -> float:
    return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]


@njit(nogil=True, inline="always")
def _cross(a: Vector3, b: Vector3) -> Vector3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(nogil=True, inline="always")
def _map(f: Vector3, ux: Vector3, uy: Vector3, u1: Vector3, k: float) -> Vector3:
    """f·u(x, y)·k as a map's coefficients, u(x, y) = u_x·x + u_y·y + u_1."""
    return (_dot(f, ux) * k, _dot(f, uy) * k, _dot(f, u1) * k)


@njit(nogil=True, inline="always")
def _column(a: np.ndarray, i: int) -> Vector3:
    """Column i of a (3, T) array as a vector."""
    return (a[0, i], a[1, i], a[2, i])


@njit(nogil=True, inline="always")
def _put(out: np.ndarray, f: int, k: int, m: Vector3) -> None:
    """Map number k of row f: its coefficients u_x, u_y, u_1."""
    out[f, 3 * k], out[f, 3 * k + 1], out[f, 3 * k + 2] = m


@njit(nogil=True, inline="always")
def _normals_side(n: Vector3, n0: Vector3, dn1: Vector3, dn2: Vector3) -> float:
    """σ = sign(N·(n₀ + n₁ + n₂)) = sign(N·(3n₀ + (n₁ − n₀) + (n₂ − n₀))): +1 when the vertex
    normals lie on the side the face normal N = e₁ × e₂ points to, −1 for the other (1 when neither)."""
    side = _dot(n, (3.0 * n0[0] + dn1[0] + dn2[0], 3.0 * n0[1] + dn1[1] + dn2[1],
                    3.0 * n0[2] + dn1[2] + dn2[2]))
    return -1.0 if side < 0.0 else 1.0


@njit(nogil=True)
def triangle_maps(faces: np.ndarray, frames: np.ndarray, parallel: bool, varying: np.ndarray,
                  constant: np.ndarray, surface: bool) -> np.ndarray:
    """Möller–Trumbore for each triangle of ``faces``, as affine maps of the pixel's NDC (x, y).

    With s = o − p₀ and N = e₁ × e₂ the ray o + t·d meets the triangle where
    det = −d·N, w₁ = d·(e₂ × s)/det, w₂ = d·(s × e₁)/det, t = s·N/det.  For a perspective camera
    s is constant per triangle and d affine in (x, y); for a parallel one d is constant and s
    affine — either way det and the numerators of w₁, w₂ and t are affine in (x, y):
    barycentrics are ratios of affine functions (perspective-correct interpolation).  So is the
    interpolated normal: n₀ + w₁·(n₁ − n₀) + w₂·(n₂ − n₀) = [n₀·det + (n₁ − n₀)·w₁num +
    (n₂ − n₀)·w₂num]/det, whose numerator is n times det: det = −d·N > 0 where the camera sees
    the side N points to, so the numerator times σ (:func:`_normals_side`) is n **two-sided**,
    turned to the side of the *triangle* the camera sees — never by the interpolated normal, which
    near a silhouette may face away on a triangle facing the camera (flipped, it would let a light
    behind the object light the rim: a closed surface is never lit through itself).  All maps of
    a triangle are scaled by the same 1/|N|, so det = −d·N̂; a degenerate one (N = 0) keeps 1.

    ``frames`` (6, 3, T): p₀, e₁, e₂, n₀, n₁ − n₀, n₂ − n₀ of every triangle; ``varying`` and
    ``constant`` as for :func:`surface`.  Returns the :data:`SURFACE_MAPS` (``surface``) or the
    :data:`BARYCENTRIC_MAPS` table, one row per triangle of ``faces``.
    """
    ux = (varying[0, 0], varying[0, 1], varying[0, 2])
    uy = (varying[1, 0], varying[1, 1], varying[1, 2])
    u1 = (varying[2, 0], varying[2, 1], varying[2, 2])
    fixed = (constant[0], constant[1], constant[2])
    out = np.empty((faces.size, SURFACE_COLUMNS if surface else BARYCENTRIC_COLUMNS))
    for f in range(faces.size):
        tri = faces[f]
        p0, e1, e2 = _column(frames[0], tri), _column(frames[1], tri), _column(frames[2], tri)
        n = _cross(e1, e2)
        n_len = np.sqrt(_dot(n, n))
        k = 1.0 / n_len if n_len > 0.0 else 1.0
        if parallel:                                 # d constant, s = u_x·x + u_y·y + (u_1 − p₀)
            d = fixed
            s1 = (u1[0] - p0[0], u1[1] - p0[1], u1[2] - p0[2])
            det = (0.0, 0.0, -_dot(n, d) * k)
            w1, w2 = _map(_cross(d, e2), ux, uy, s1, k), _map(_cross(e1, d), ux, uy, s1, k)
            t_map = _map(n, ux, uy, s1, k)
        else:                                        # s = eye − p₀ constant, d = u_x·x + u_y·y + u_1
            s = (fixed[0] - p0[0], fixed[1] - p0[1], fixed[2] - p0[2])
            m = _map(n, ux, uy, u1, k)
            det = (-m[0], -m[1], -m[2])
            w1, w2 = _map(_cross(e2, s), ux, uy, u1, k), _map(_cross(s, e1), ux, uy, u1, k)
            t_map = (0.0, 0.0, _dot(s, n) * k)
        _put(out, f, 0, det)
        if not surface:
            _put(out, f, 1, w1)
            _put(out, f, 2, w2)
            continue
        _put(out, f, 1, t_map)
        n0, dn1, dn2 = _column(frames[3], tri), _column(frames[4], tri), _column(frames[5], tri)
        sigma = _normals_side(n, n0, dn1, dn2)
        for i in range(3):                           # σ·(n₀·det + (n₁ − n₀)·w₁ + (n₂ − n₀)·w₂)
            for j in range(3):
                c = dn1[i] * w1[j] + dn2[i] * w2[j]
                if j == 2 or not parallel:           # a parallel camera's det has no x, y terms
                    c += n0[i] * det[j]
                out[f, 6 + 3 * i + j] = c * sigma
    return out


@njit(nogil=True, inline="always")
def _ndc(p: int, row: int, width: int, xs: np.ndarray, ys: np.ndarray) -> tuple[int, float, float]:
    """(row, x, y) of flat pixel index ``p``, searching forwards from ``row`` (pixels ascend, so
    the row only grows: no integer division per pixel)."""
    while p >= (row + 1) * width:
        row += 1
    return row, xs[p - row * width], ys[row]


@njit(nogil=True, inline="always")
def _affine(c: np.ndarray, k: int, x: float, y: float) -> float:
    """The k-th map of coefficient row ``c`` at (x, y): (u_1 + u_x·x) + u_y·y."""
    return (c[3 * k + 2] + c[3 * k] * x) + c[3 * k + 1] * y


@njit(nogil=True, inline="always")
def _inv_det(c: np.ndarray, x: float, y: float, min_det: float) -> float:
    """1/det of the pixel's ray and triangle; 0 where |det| <= ``min_det`` (ray along the plane)."""
    det = _affine(c, 0, x, y)
    return 1.0 / det if abs(det) > min_det else 0.0


@njit(nogil=True, inline="always")
def _ray(varying: np.ndarray, j: int, x: float, y: float) -> float:
    """Component j of the ray's varying part at (x, y): (u_x·x + u_1) + u_y·y (as
    :meth:`explorer.renderer.rays.Rays.tables` splits it: a per-column and a per-row term)."""
    return (varying[0, j] * x + varying[2, j]) + varying[1, j] * y


@njit(nogil=True, inline="always")
def _pixel(i: int, row: int, pixel: np.ndarray, local: np.ndarray, width: int, xs: np.ndarray,
           ys: np.ndarray, table: np.ndarray, min_det: float) -> tuple[int, float, float, np.ndarray, float]:
    """Covered pixel number i: (its row, its NDC x and y, its triangle's table row, 1/det there)."""
    row, x, y = _ndc(pixel[i], row, width, xs, ys)
    c = table[local[i]]
    return row, x, y, c, _inv_det(c, x, y, min_det)


@njit(nogil=True)
def surface(start: int, stop: int, pixel: np.ndarray, local: np.ndarray, width: int,
            xs: np.ndarray, ys: np.ndarray, table: np.ndarray, parallel: bool,
            varying: np.ndarray, constant: np.ndarray, min_det: float,
            inv_det: np.ndarray, p: np.ndarray, n: np.ndarray) -> None:
    """Pixels ``start:stop``: 1/det into ``inv_det``, the hit p = o + t·d into the rows of the
    (3, N) ``p`` and the normal numerator — already turned to the side of its triangle the
    camera sees (:func:`triangle_maps`) — into ``n``.

    ``table``: the :data:`SURFACE_MAPS` per visible triangle; ``local``: each pixel's row in it.
    ``varying`` (3, 3): the ray's affine part, rows u_x, u_y, u_1 (the direction for a perspective
    camera, the origin for a parallel one); ``constant``: the eye or the direction.
    """
    fixed = (constant[0], constant[1], constant[2])
    row = pixel[start] // width if start < stop else 0
    for i in range(start, stop):
        row, x, y, c, r = _pixel(i, row, pixel, local, width, xs, ys, table, min_det)
        inv_det[i] = r
        t = _affine(c, 1, x, y) * r
        moving = (_ray(varying, 0, x, y), _ray(varying, 1, x, y), _ray(varying, 2, x, y))
        o, d = (moving, fixed) if parallel else (fixed, moving)
        for j in range(3):
            p[j, i] = t * d[j] + o[j]                    # p = o + t·d
        n[0, i], n[1, i], n[2, i] = _affine(c, 2, x, y), _affine(c, 3, x, y), _affine(c, 4, x, y)


@njit(nogil=True)
def barycentric(start: int, stop: int, pixel: np.ndarray, local: np.ndarray, width: int,
            xs: np.ndarray, ys: np.ndarray, table: np.ndarray, min_det: float,
            inv_det: np.ndarray, w: np.ndarray) -> None:
    """Pixels ``start:stop``: 1/det into ``inv_det`` and the barycentric weights w₁, w₂ into the
    rows of the (2, N) ``w``; ``table``: the :data:`BARYCENTRIC_MAPS` per visible triangle."""
    row = pixel[start] // width if start < stop else 0
    for i in range(start, stop):
        row, x, y, c, r = _pixel(i, row, pixel, local, width, xs, ys, table, min_det)
        inv_det[i] = r
        w[0, i] = _affine(c, 1, x, y) * r
        w[1, i] = _affine(c, 2, x, y) * r


@njit(nogil=True)
def coverage(ids: np.ndarray, n_triangles: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The covered pixels of the flat visibility buffer ``ids`` (−1 = background) in two passes:
    (pixel, triangle, faces, local) as :class:`explorer.renderer.reconstruct.Coverage` defines them."""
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


@njit(nogil=True)
def face_colours(start: int, stop: int, pixel: np.ndarray, local: np.ndarray, corners: np.ndarray,
                 e: np.ndarray, image: np.ndarray) -> None:
    """Flat: pixels ``start:stop`` take the colour E of their triangle's one sample
    (``corners[local[i], 0]``), written into row ``pixel[i]`` of the (H·W, 3) ``image``."""
    for i in range(start, stop):
        s, row = corners[local[i], 0], pixel[i]
        for c in range(3):
            image[row, c] = e[s, c]


@njit(nogil=True)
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


@njit(nogil=True)
def put_rows(rows: np.ndarray, e: np.ndarray, image: np.ndarray) -> None:
    """Phong shading: pixel i's colour E (row i of the (k, 3) ``e``) into row ``rows[i]`` of the
    (H·W, 3) ``image`` — numpy's ``image[rows] = e``, without its per-element index arithmetic."""
    for i in range(rows.size):
        row = rows[i]
        for c in range(3):
            image[row, c] = e[i, c]
