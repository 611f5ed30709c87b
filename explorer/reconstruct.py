"""From the visibility buffer back to surface points: rays, barycentrics, interpolated attributes.

For every covered pixel we know *which* triangle is seen (:mod:`explorer.raster`); here we find
*where* on it, exactly:

1. the ray through the pixel centre (col + ½, row + ½) comes from the inverse of VTK's composite
   projection matrix, so it is the ray VTK rasterized;
2. Möller–Trumbore intersects it with the triangle: p = o + t·d = w₀·p₀ + w₁·p₁ + w₂·p₂ with
   barycentric weights w₀ = 1 − w₁ − w₂;
3. the normal is interpolated, n = w₀·n₀ + w₁·n₁ + w₂·n₂ (Phong shading re-normalizes it in
   :func:`explorer.shading.shade_columns`), and flipped where it faces away from the camera
   (two-sided lighting: n·(−d) < 0 → n := −n).

Everything is structure-of-arrays: per-triangle tables hold one float64 column per coordinate
(x, y, z of p₀, e₁ = p₁ − p₀, e₂ = p₂ − p₀, n₀, n₁ − n₀, n₂ − n₀), gathered per pixel column
by column; what is constant per triangle for one camera is computed once per visible triangle.

Barycentrics are not clamped: where VTK's rasterizer and the exact ray disagree on a shared
edge (a tie within its sub-pixel precision) a weight can be slightly negative, which
extrapolates by a hair instead of jumping to the neighbour triangle.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .raster import CameraMatrices
from .vectors import Columns, dot_columns

#: |d·N| below this fraction of max|N|·max|d| means the ray runs along the triangle's plane;
#: such pixels (a triangle seen exactly edge-on, or degenerate) take the triangle's centroid.
PARALLEL_EPS = 1.0e-12


def _columns(a: np.ndarray) -> Columns:
    t = np.ascontiguousarray(np.asarray(a, dtype=np.float64).T)
    return t[0], t[1], t[2]


@dataclass(frozen=True, eq=False)
class TriangleTable:
    """Per-mesh tables (SoA): vertices, vertex normals, and per triangle p₀, e₁, e₂, n₀, n₁ − n₀, n₂ − n₀."""

    corners: np.ndarray              # (T, 3) vertex ids
    points: Columns                  # vertex positions, V each
    normals: Columns                 # unit vertex normals, V each
    p0: Columns
    e1: Columns
    e2: Columns
    n0: Columns
    dn1: Columns                     # n₁ − n₀
    dn2: Columns                     # n₂ − n₀
    cull: str = "none"               # "back"/"front" for closed, consistently wound meshes

    @property
    def n_triangles(self) -> int:
        return self.corners.shape[0]

    @cached_property
    def centroid(self) -> Columns:
        """c = (p₀ + p₁ + p₂)/3 = p₀ + (e₁ + e₂)/3 per triangle."""
        return tuple(p + (a + b) / 3.0 for p, a, b in zip(self.p0, self.e1, self.e2, strict=True))

    @cached_property
    def face_normal(self) -> Columns:
        """The geometric normal e₁ × e₂ (unnormalized) per triangle: winding order decides its sign."""
        return _cross(self.e1, self.e2)


def triangle_table(mesh: Any) -> TriangleTable:
    """Build the tables from a mesh prepared by :func:`explorer.meshes.build_mesh`."""
    points = np.asarray(mesh.points, dtype=np.float64)
    corners = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 4)[:, 1:]
    normals = np.asarray(mesh.point_data["Normals"], dtype=np.float64)
    p = [points[corners[:, i]] for i in range(3)]
    n = [normals[corners[:, i]] for i in range(3)]
    return TriangleTable(corners=corners, points=_columns(points), normals=_columns(normals),
                         p0=_columns(p[0]), e1=_columns(p[1] - p[0]), e2=_columns(p[2] - p[0]),
                         n0=_columns(n[0]), dn1=_columns(n[1] - n[0]), dn2=_columns(n[2] - n[0]),
                         cull=culling(points, corners))


def culling(points: np.ndarray, corners: np.ndarray) -> str:
    """Which faces VTK may skip: "back" for a closed, consistently wound, outward mesh.

    Closed means every edge (after merging vertices split for sharp normals) is shared by exactly
    two triangles that run through it in opposite directions; then the winding decides inside
    and outside, and the signed volume Σ p₀·(p₁ × p₂)/6 says which is which ("front" when the
    triangles are wound inwards).  Anything else (planes, open or non-manifold meshes): "none".
    """
    _, vertex = np.unique(points, axis=0, return_inverse=True)
    c = vertex.reshape(-1)[corners]
    n_v = int(vertex.max()) + 1
    a = c.reshape(-1)
    b = c[:, [1, 2, 0]].reshape(-1)
    if np.any(a == b):
        return "none"
    directed = np.unique(a * n_v + b, return_counts=True)
    if directed[1].max() > 1:                              # an edge run twice the same way
        return "none"
    if not np.isin(b * n_v + a, directed[0]).all():        # an edge without its twin: open
        return "none"
    p0, p1, p2 = (points[corners[:, i]] for i in range(3))
    volume = np.einsum("ij,ij->", p0, np.cross(p1, p2)) / 6.0
    if volume == 0.0:
        return "none"
    return "back" if volume > 0 else "front"


def _cross(a: Columns, b: Columns) -> Columns:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def ndc_axes(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """NDC of the pixel centres per column and per row: x = 2(col + ½)/W − 1, y = 1 − 2(row + ½)/H
    (row 0 at the top, y up)."""
    x = (np.arange(width) + 0.5) * (2.0 / width) - 1.0
    y = 1.0 - (np.arange(height) + 0.5) * (2.0 / height)
    return x, y


def pixel_rays(matrices: CameraMatrices, pixel: np.ndarray, width: int,
               height: int) -> tuple[Columns | tuple[float, ...], Columns | tuple[float, ...]]:
    """(origin, direction) of the rays through the pixel centres ``pixel`` (flat row·W + col).

    The inverse composite projection M⁻¹ maps NDC (x, y, z, 1) back to the world.
    Perspective: every ray starts at the eye; d = F(x, y) − eye for the far-plane point F —
    written homogeneously, h = M⁻¹(x, y, 1, 1), d ∝ (h_xyz − eye·h_w), which is affine in x and y.
    Parallel: d is the constant direction of projection; the origin is the near-plane point
    M⁻¹(x, y, −1, 1), also affine in x and y.
    """
    inv = matrices.inverse
    row, col = np.divmod(pixel, width)
    xs, ys = ndc_axes(width, height)
    if matrices.parallel:                          # o = M⁻¹(x, y, −1, 1); w = 1 for parallel
        h = [(inv[i, 0] * xs + (inv[i, 3] - inv[i, 2]))[col] + (inv[i, 1] * ys)[row] for i in range(4)]
        return (h[0] / h[3], h[1] / h[3], h[2] / h[3]), matrices.direction
    eye = np.asarray(matrices.position)
    a = inv[:3, 0] - eye * inv[3, 0]                       # d = a·x + b·y + c (up to a scale)
    b = inv[:3, 1] - eye * inv[3, 1]
    c = inv[:3, 2] + inv[:3, 3] - eye * (inv[3, 2] + inv[3, 3])
    if c @ np.asarray(matrices.direction) < 0:             # the centre ray must look forwards
        a, b, c = -a, -b, -c
    # x depends on the column only, y on the row only: one small table each, gathered per pixel
    return matrices.position, tuple((a[i] * xs + c[i])[col] + (b[i] * ys)[row] for i in range(3))


@dataclass(frozen=True, eq=False)
class Coverage:
    """Which pixels the mesh covers and by which triangles (from the visibility buffer alone).

    ``pixel``: flat indices row·W + col of covered pixels (ascending); ``triangle``: the id seen
    there; ``faces``: the ids of all visible triangles; ``local``: index into ``faces`` per pixel.
    """

    shape: tuple[int, int]
    pixel: np.ndarray
    triangle: np.ndarray
    faces: np.ndarray
    local: np.ndarray


def coverage(ids: np.ndarray, n_triangles: int) -> Coverage:
    """Covered pixels and visible triangles of a visibility buffer (−1 = background)."""
    flat = ids.reshape(-1)
    pixel = np.flatnonzero(flat >= 0)
    triangle = flat[pixel].astype(np.intp)
    seen = np.zeros(n_triangles, dtype=bool)
    seen[triangle] = True
    faces = np.flatnonzero(seen)
    slot = np.zeros(n_triangles, dtype=np.intp)
    slot[faces] = np.arange(faces.size)
    return Coverage(shape=ids.shape, pixel=pixel, triangle=triangle, faces=faces,
                    local=slot[triangle])


@dataclass(eq=False)
class Reconstruction:
    """What each covered pixel sees: barycentric weights w₀, w₁, w₂ on its triangle, the ray
    parameter t, and (on first use) the position p and two-sided normal n (unnormalized)."""

    cover: Coverage
    origin: Columns | tuple[float, ...]
    direction: Columns | tuple[float, ...]
    w1: np.ndarray
    w2: np.ndarray
    t: np.ndarray
    table: TriangleTable
    _cache: dict[str, Any] = field(default_factory=dict)

    @property
    def pixel(self) -> np.ndarray:
        return self.cover.pixel

    @property
    def triangle(self) -> np.ndarray:
        return self.cover.triangle

    @property
    def w0(self) -> np.ndarray:
        if "w0" not in self._cache:
            self._cache["w0"] = 1.0 - self.w1 - self.w2
        return self._cache["w0"]

    @property
    def position(self) -> Columns:
        """p = o + t·d, the ray's hit on the triangle."""
        if "position" not in self._cache:
            self._cache["position"] = tuple(o + self.t * d for o, d in
                                            zip(self.origin, self.direction, strict=True))
        return self._cache["position"]

    @property
    def normal(self) -> Columns:
        """n = n₀ + w₁·(n₁ − n₀) + w₂·(n₂ − n₀), flipped where n·d > 0 (facing away from the camera)."""
        if "normal" not in self._cache:
            tri, w1, w2, tab = self.triangle, self.w1, self.w2, self.table
            n = []
            for n0, dn1, dn2 in zip(tab.n0, tab.dn1, tab.dn2, strict=True):
                c = dn1[tri]                          # in place: n₀ + w₁·(n₁ − n₀) + w₂·(n₂ − n₀)
                c *= w1
                c += n0[tri]
                c2 = dn2[tri]
                c2 *= w2
                c += c2
                n.append(c)
            away = dot_columns(n, self.direction) > 0.0
            for c in n:
                np.negative(c, out=c, where=away)     # two-sided: turn it towards the camera
            self._cache["normal"] = tuple(n)
        return self._cache["normal"]


def reconstruct(cover: Coverage, matrices: CameraMatrices, table: TriangleTable) -> Reconstruction:
    """Intersect each covered pixel's ray with its triangle (Möller–Trumbore, vectorized).

    Möller–Trumbore with edges e₁, e₂ from p₀, s = o − p₀ and N = e₁ × e₂ reads
    det = −d·N, w₁ = d·(e₂ × s)/det, w₂ = d·(s × e₁)/det, t = s·N/det.  Whatever is constant per
    triangle is computed once per visible triangle: with a perspective camera s (o = eye) is, so
    only d varies per pixel; with a parallel camera d is constant and o varies.
    """
    height, width = cover.shape
    origin, d = pixel_rays(matrices, cover.pixel, width, height)
    f, local = cover.faces, cover.local
    p0 = tuple(c[f] for c in table.p0)
    e1 = tuple(c[f] for c in table.e1)
    e2 = tuple(c[f] for c in table.e2)
    n = _cross(e1, e2)
    n_len = np.sqrt(dot_columns(n, n))
    if not matrices.parallel:                        # per triangle: s, e₂ × s, s × e₁, s·N
        s = tuple(o - p for o, p in zip(origin, p0, strict=True))
        r, q, s_n = _cross(e2, s), _cross(s, e1), dot_columns(s, n)
        gather = [tuple(c[local] for c in v) for v in (n, r, q)]
        n_px, r_px, q_px = gather
        d_n = dot_columns(n_px, d)
        d_max = max(max(float(c.max(initial=0.0)), -float(c.min(initial=0.0))) for c in d)   # max |d|
        ok = np.abs(d_n) > PARALLEL_EPS * float(n_len.max(initial=0.0)) * d_max
        inv_det = np.divide(-1.0, d_n, out=np.zeros_like(d_n), where=ok)
        w1 = dot_columns(r_px, d) * inv_det
        w2 = dot_columns(q_px, d) * inv_det
        t = s_n[local] * inv_det
    else:                                            # per triangle: the affine maps o ↦ w₁, w₂, t
        d_n = dot_columns(n, d)
        ok_f = np.abs(d_n) > PARALLEL_EPS * float(n_len.max(initial=0.0))
        inv_det = np.divide(-1.0, d_n, out=np.zeros_like(d_n), where=ok_f)
        maps = []
        for vec in (_cross(d, e2), _cross(e1, d), n):   # w₁ = s·(d×e₂)/det, w₂ = s·(e₁×d)/det, t
            a = tuple(c * inv_det for c in vec)
            maps.append((tuple(c[local] for c in a), (-dot_columns(a, p0))[local]))
        w1, w2, t = (dot_columns(a, origin) + b for a, b in maps)
        ok = ok_f[local]
    if not ok.all():                                 # edge-on triangles: take the centroid
        bad = ~ok
        w1[bad] = w2[bad] = 1.0 / 3.0
        centre = tuple(col[cover.triangle[bad]] for col in table.centroid)
        o_bad = tuple(np.broadcast_to(c, ok.shape)[bad] for c in origin)
        d_bad = tuple(np.broadcast_to(c, ok.shape)[bad] for c in d)
        t[bad] = dot_columns(tuple(c - o for c, o in zip(centre, o_bad, strict=True)), d_bad) \
            / dot_columns(d_bad, d_bad)
    return Reconstruction(cover=cover, origin=origin, direction=d, w1=w1, w2=w2, t=t, table=table)
