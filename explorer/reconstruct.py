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
(x, y, z of p₀, e₁ = p₁ − p₀, e₂ = p₂ − p₀, n₀, n₁, n₂), gathered per pixel column by column.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .raster import CameraMatrices
from .vectors import Columns, dot_columns

#: |det| below this (relative to |e₁||e₂||d|) means the ray runs along the triangle's plane;
#: such pixels (the triangle seen exactly edge-on) take the triangle's centroid.
PARALLEL_EPS = 1.0e-12


def _columns(a: np.ndarray) -> Columns:
    t = np.ascontiguousarray(np.asarray(a, dtype=np.float64).T)
    return t[0], t[1], t[2]


@dataclass(frozen=True, eq=False)
class TriangleTable:
    """Per-mesh tables (SoA): vertices, vertex normals, and per triangle p₀, e₁, e₂, n₀, n₁, n₂."""

    corners: np.ndarray              # (T, 3) vertex ids
    points: Columns                  # vertex positions, V each
    normals: Columns                 # unit vertex normals, V each
    p0: Columns
    e1: Columns
    e2: Columns
    n0: Columns
    n1: Columns
    n2: Columns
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
                         n0=_columns(n[0]), n1=_columns(n[1]), n2=_columns(n[2]),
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


def pixel_rays(matrices: CameraMatrices, pixel: np.ndarray, width: int,
               height: int) -> tuple[Columns, Columns]:
    """Rays (origin on the near plane, direction to the far plane) through pixel centres.

    ``pixel`` holds flat indices row·W + col (row 0 at the top).  NDC of the centre:
    x = 2(col + ½)/W − 1, y = 1 − 2(row + ½)/H; the points at z = −1 and z = +1 are unprojected
    with the inverse composite projection.
    """
    row, col = np.divmod(pixel, width)
    x = (col + 0.5) * (2.0 / width) - 1.0
    y = 1.0 - (row + 0.5) * (2.0 / height)
    inv = matrices.inverse

    def unproject(z: float) -> Columns:
        h = [inv[i, 0] * x + inv[i, 1] * y + (inv[i, 2] * z + inv[i, 3]) for i in range(4)]
        return h[0] / h[3], h[1] / h[3], h[2] / h[3]

    near, far = unproject(-1.0), unproject(1.0)
    return near, (far[0] - near[0], far[1] - near[1], far[2] - near[2])


@dataclass(eq=False)
class Reconstruction:
    """The covered pixels of one visibility buffer and what they see, per pixel (SoA).

    ``pixel`` flat indices, ``triangle`` ids, barycentric weights ``w0, w1, w2``; ``position`` and
    ``normal`` (two-sided: facing the camera, unnormalized) are computed on first use.
    """

    pixel: np.ndarray
    triangle: np.ndarray
    origin: Columns
    direction: Columns
    w1: np.ndarray
    w2: np.ndarray
    t: np.ndarray
    table: TriangleTable
    _cache: dict[str, Any] = field(default_factory=dict)

    @property
    def w0(self) -> np.ndarray:
        return 1.0 - self.w1 - self.w2

    @property
    def position(self) -> Columns:
        """p = o + t·d, the ray's hit on the triangle."""
        if "position" not in self._cache:
            self._cache["position"] = tuple(o + self.t * d for o, d in
                                            zip(self.origin, self.direction, strict=True))
        return self._cache["position"]

    @property
    def normal(self) -> Columns:
        """n = w₀·n₀ + w₁·n₁ + w₂·n₂, flipped where n·(−d) < 0 (it faces away from the camera)."""
        if "normal" not in self._cache:
            tri, w1, w2 = self.triangle, self.w1, self.w2
            w0 = self.w0
            tab = self.table
            n = tuple(a[tri] * w0 + b[tri] * w1 + c[tri] * w2
                      for a, b, c in zip(tab.n0, tab.n1, tab.n2, strict=True))
            sign = np.where(dot_columns(n, self.direction) > 0.0, -1.0, 1.0)
            self._cache["normal"] = (n[0] * sign, n[1] * sign, n[2] * sign)
        return self._cache["normal"]


def reconstruct(ids: np.ndarray, matrices: CameraMatrices, table: TriangleTable) -> Reconstruction:
    """Intersect each covered pixel's ray with its triangle (Möller–Trumbore, vectorized).

    With e₁, e₂ the triangle's edges from p₀, P = d × e₂, det = e₁·P, s = o − p₀, Q = s × e₁:
    w₁ = s·P/det, w₂ = d·Q/det, t = e₂·Q/det.
    """
    height, width = ids.shape
    flat = ids.reshape(-1)
    pixel = np.flatnonzero(flat >= 0)
    tri = flat[pixel].astype(np.intp)
    origin, d = pixel_rays(matrices, pixel, width, height)
    p0 = tuple(c[tri] for c in table.p0)
    e1 = tuple(c[tri] for c in table.e1)
    e2 = tuple(c[tri] for c in table.e2)
    pvec = _cross(d, e2)
    det = dot_columns(e1, pvec)
    s = (origin[0] - p0[0], origin[1] - p0[1], origin[2] - p0[2])
    qvec = _cross(s, e1)
    scale = np.sqrt(dot_columns(e1, e1) * dot_columns(e2, e2) * dot_columns(d, d))
    ok = np.abs(det) > PARALLEL_EPS * scale
    inv_det = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
    w1 = dot_columns(s, pvec) * inv_det
    w2 = dot_columns(d, qvec) * inv_det
    t = dot_columns(e2, qvec) * inv_det
    if not ok.all():                      # edge-on triangles: use the centroid
        bad = ~ok
        w1[bad] = w2[bad] = 1.0 / 3.0
        c = tuple(col[tri[bad]] for col in table.centroid)
        dd = tuple(col[bad] for col in d)
        oo = tuple(col[bad] for col in origin)
        t[bad] = dot_columns(tuple(ci - oi for ci, oi in zip(c, oo, strict=True)), dd) \
            / dot_columns(dd, dd)
    return Reconstruction(pixel=pixel, triangle=tri, origin=origin, direction=d, w1=w1, w2=w2,
                          t=t, table=table)
