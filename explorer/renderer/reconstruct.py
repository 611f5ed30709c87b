"""From the visibility buffer back to surface points: rays, barycentrics, interpolated attributes.

For every covered pixel we know *which* triangle is seen (:mod:`explorer.renderer.raster`); here we find
*where* on it, exactly:

1. the ray through the pixel centre (col + ½, row + ½) comes from the inverse of VTK's composite
   projection matrix, so it is the ray VTK rasterized (:mod:`explorer.renderer.rays`);
2. Möller–Trumbore intersects it with the triangle: p = o + t·d = w₀·p₀ + w₁·p₁ + w₂·p₂ with
   barycentric weights w₀ = 1 − w₁ − w₂;
3. the normal is interpolated, n = w₀·n₀ + w₁·n₁ + w₂·n₂ (Phong shading re-normalizes it in
   :func:`explorer.core.integrated.shade_columns`), and flipped where the camera sees the back of
   the triangle (two-sided lighting) — the back as the triangle's plane and its vertex normals
   define it, not where the interpolated normal faces away: near a silhouette a triangle facing
   the camera can have an interpolated normal facing away, and flipping that one would turn it
   into the surface, so that a light behind the object lit the rim — **a closed surface is never
   lit through itself**.

The ray is affine in the pixel's NDC (x, y), so per triangle Möller–Trumbore's determinant and
numerators are affine maps of (x, y) (:func:`explorer.renderer.kernels.triangle_maps`): they are set up
once per visible triangle, and per pixel only their three coefficients are read and evaluated.
Both steps are compiled loops (:mod:`explorer.renderer.kernels`); the results are kept structure-of-arrays
— one float64 column per coordinate — and the per-pixel work runs in bands over the cores
(:mod:`explorer.renderer.bands`).

Barycentrics are not clamped: where VTK's rasterizer and the exact ray disagree on a shared
edge (a tie within its sub-pixel precision) a weight can be slightly negative, which
extrapolates by a hair instead of jumping to the neighbour triangle.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from ..core.vectors import Columns, dot_columns
from . import kernels
from .bands import serial
from .projection import CameraMatrices
from .rays import Rays, camera_rays, ndc_axes

#: |d·N̂| below this fraction of max|d| (the ray within ~1e-12 rad of the triangle's plane) means
#: the ray runs along it: such pixels (a triangle seen exactly edge-on, or a degenerate one, N = 0)
#: take the triangle's centroid.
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
    frames: np.ndarray               # (6, 3, T): the six columns above, the rows of one array
    cull: str = "none"               # "back"/"front" for closed, consistently wound meshes

    @property
    def n_triangles(self) -> int:
        return self.corners.shape[0]

    @cached_property
    def centroid(self) -> Columns:
        """c = (p₀ + p₁ + p₂)/3 = p₀ + (e₁ + e₂)/3 per triangle."""
        return tuple(p + (a + b) / 3.0 for p, a, b in zip(self.p0, self.e1, self.e2, strict=True))

    def may_cull(self, eye: tuple[float, float, float]) -> str:
        """:attr:`cull`, unless ``eye`` is inside the mesh's bounding box: inside a closed mesh its
        back faces are what the camera sees (culling is only a saving when it cannot show)."""
        lows, highs = self.bounds
        inside = all(lo <= e <= hi for e, lo, hi in zip(eye, lows, highs, strict=True))
        return "none" if inside else self.cull

    @cached_property
    def bounds(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(lowest, highest) vertex coordinate on each axis."""
        return (tuple(float(c.min()) for c in self.points), tuple(float(c.max()) for c in self.points))

    @cached_property
    def face_normal(self) -> Columns:
        """The geometric normal e₁ × e₂ (unnormalized) per triangle: winding order decides its sign."""
        return _cross(self.e1, self.e2)

    @cached_property
    def normals_side(self) -> np.ndarray:
        """σ = sign(N·(n₀ + n₁ + n₂)) per triangle: +1 where the vertex normals lie on the side the
        face normal N points to, −1 on the other (1 when neither) — which side is the outside."""
        n_sum = tuple(3.0 * a + b + c for a, b, c in zip(self.n0, self.dn1, self.dn2, strict=True))
        return np.where(dot_columns(self.face_normal, n_sum) < 0.0, -1.0, 1.0)

    def seen_from_behind(self, faces: np.ndarray, towards_camera: Columns) -> np.ndarray:
        """Per triangle of ``faces``: does the camera (``towards_camera``, a vector from the
        triangle to it) see the side its normals point away from?  Decided by the triangle's plane,
        σ·N·(towards camera) < 0, not by an interpolated normal (which near a silhouette may face
        away on a triangle that faces the camera); a degenerate triangle (N = 0) by its normals."""
        normal = tuple(c[faces] for c in self.face_normal)
        side = self.normals_side[faces] * dot_columns(normal, towards_camera)
        n_sum = tuple(3.0 * a[faces] + b[faces] + c[faces]
                      for a, b, c in zip(self.n0, self.dn1, self.dn2, strict=True))
        fallback = dot_columns(n_sum, towards_camera)
        return np.where(side != 0.0, side < 0.0, fallback < 0.0)


def triangle_table(mesh: Any) -> TriangleTable:
    """Build the tables from a mesh prepared by :func:`explorer.renderer.meshes.build_mesh`."""
    points = np.asarray(mesh.points, dtype=np.float64)
    corners = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 4)[:, 1:]
    normals = np.asarray(mesh.point_data["Normals"], dtype=np.float64)
    p = [points[corners[:, i]] for i in range(3)]
    n = [normals[corners[:, i]] for i in range(3)]
    frames = np.ascontiguousarray(np.stack([p[0], p[1] - p[0], p[2] - p[0],
                                            n[0], n[1] - n[0], n[2] - n[0]]).transpose(0, 2, 1))
    p0, e1, e2, n0, dn1, dn2 = (tuple(f) for f in frames)
    return TriangleTable(corners=corners, points=_columns(points), normals=_columns(normals),
                         p0=p0, e1=e1, e2=e2, n0=n0, dn1=dn1, dn2=dn2, frames=frames,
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
    """Covered pixels and visible triangles of a visibility buffer (−1 = background); an id
    outside ``range(n_triangles)`` raises ``ValueError``."""
    pixel, triangle, faces, local = kernels.coverage(np.ascontiguousarray(ids).reshape(-1), n_triangles)
    return Coverage(shape=ids.shape, pixel=pixel, triangle=triangle, faces=faces, local=local)


#: Runs ``job(block)`` over blocks covering ``range(n)``: :class:`~explorer.renderer.bands.Bands` or
#: ``serial``.
BandRunner = Callable[..., None]


@dataclass(eq=False)
class Reconstruction:
    """What each covered pixel sees: on first use, its barycentric weights w₀, w₁, w₂, its
    position p and its two-sided normal n (unnormalized) — each computed band by band by the
    loops of :mod:`explorer.renderer.kernels`.

    ``inv_det``: 1/det of each pixel's ray and triangle, 0 where the ray runs along the triangle
    (|det| <= ``min_det``): those pixels, listed in ``along``, take their triangle's centroid.
    """

    cover: Coverage
    table: TriangleTable
    rays: Rays
    min_det: float
    run: BandRunner = serial
    _cache: dict[str, Any] = field(default_factory=dict)

    @property
    def pixel(self) -> np.ndarray:
        return self.cover.pixel

    @property
    def triangle(self) -> np.ndarray:
        return self.cover.triangle

    @property
    def inv_det(self) -> np.ndarray:
        if "inv_det" not in self._cache:
            self._barycentric()
        return self._cache["inv_det"]

    @property
    def along(self) -> np.ndarray:
        return np.flatnonzero(self.inv_det == 0.0)

    @property
    def w0(self) -> np.ndarray:
        if "w0" not in self._cache:
            self._cache["w0"] = 1.0 - self.w1 - self.w2
        return self._cache["w0"]

    @property
    def w1(self) -> np.ndarray:
        return self._barycentric()[0]

    @property
    def w2(self) -> np.ndarray:
        return self._barycentric()[1]

    @property
    def position(self) -> Columns:
        """p = o + t·d, the ray's hit on the triangle."""
        return self._surface()[0]

    @property
    def normal(self) -> Columns:
        """n ∝ n₀ + w₁·(n₁ − n₀) + w₂·(n₂ − n₀), flipped where the camera sees its triangle's back."""
        return self._surface()[1]

    def maps(self, *, surface: bool) -> np.ndarray:
        """The per-triangle affine maps of the visible triangles (:func:`~.kernels.triangle_maps`):
        the :data:`~.kernels.SURFACE_MAPS` or the :data:`~.kernels.BARYCENTRIC_MAPS`."""
        key = "surface maps" if surface else "weight maps"
        if key not in self._cache:
            self._cache[key] = kernels.triangle_maps(self.cover.faces, self.table.frames,
                                                     self.rays.parallel, *self._ray_arrays(), surface)
        return self._cache[key]

    def _ray_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The rays' affine part (3, 3) (rows u_x, u_y, u_1) and constant vector (3,)."""
        return np.array(self.rays.varying, dtype=np.float64), np.array(self.rays.constant, dtype=np.float64)

    def _per_pixel(self, kernel: Callable[..., None], inputs: tuple[Any, ...],
                   outputs: tuple[np.ndarray, ...]) -> np.ndarray:
        """Run ``kernel(start, stop, pixel, local, width, xs, ys, *inputs, min_det, inv_det,
        *outputs)`` over the covered pixels, one call per band; returns 1/det (and keeps it)."""
        n = self.pixel.size
        inv_det = np.empty(n)
        height, width = self.cover.shape
        xs, ys = ndc_axes(width, height)
        common = (self.pixel, self.cover.local, width, xs, ys)
        if n:
            self.run(n, lambda b: kernel(b.start, b.stop, *common, *inputs, self.min_det,
                                         inv_det, *outputs), block=n)
        self._cache.setdefault("inv_det", inv_det)
        return inv_det

    def _barycentric(self) -> tuple[np.ndarray, np.ndarray]:
        if "w" not in self._cache:
            w = np.empty((2, self.pixel.size))
            inv_det = self._per_pixel(kernels.barycentric, (self.maps(surface=False),), (w,))
            w[:, inv_det == 0.0] = 1.0 / 3.0
            self._cache["w"] = (w[0], w[1])
        return self._cache["w"]

    def _surface(self) -> tuple[Columns, Columns]:
        if "surface" not in self._cache:
            self._cache["surface"] = self._compute_surface()
        return self._cache["surface"]

    def _compute_surface(self) -> tuple[Columns, Columns]:
        n_px = self.pixel.size
        p, nrm = np.empty((3, n_px)), np.empty((3, n_px))
        rays = self.rays
        inputs = (self.maps(surface=True), rays.parallel, *self._ray_arrays())
        inv_det = self._per_pixel(kernels.surface, inputs, (p, nrm))
        position, normal = (p[0], p[1], p[2]), (nrm[0], nrm[1], nrm[2])
        along = np.flatnonzero(inv_det == 0.0)
        if along.size:
            self._centroids(along, position, normal)
        return position, normal

    def _centroids(self, bad: np.ndarray, p: Columns, nrm: Columns) -> None:
        """Pixels whose ray runs along the triangle: the ray's point nearest the centroid, and
        the normal at the centroid, n₀ + (n₁ − n₀ + n₂ − n₀)/3 (flipped where the camera sees the
        triangle's back, :meth:`TriangleTable.seen_from_behind`)."""
        tri = self.cover.triangle[bad]
        centre = tuple(c[tri] for c in self.table.centroid)
        height, width = self.cover.shape
        o, d = self.rays.at(self.pixel[bad], width, self.rays.tables(width, height))
        d_b = tuple(np.broadcast_to(c, tri.shape) for c in d)
        t = dot_columns(tuple(c - oo for c, oo in zip(centre, o, strict=True)), d_b) / dot_columns(d_b, d_b)
        n = [n0[tri] + (dn1[tri] + dn2[tri]) / 3.0 for n0, dn1, dn2 in
             zip(self.table.n0, self.table.dn1, self.table.dn2, strict=True)]
        sign = np.where(self.table.seen_from_behind(tri, tuple(-c for c in d_b)), -1.0, 1.0)
        for i in range(3):
            p[i][bad] = o[i] + t * d_b[i]
            nrm[i][bad] = n[i] * sign


def reconstruct(cover: Coverage, matrices: CameraMatrices, table: TriangleTable,
                run: BandRunner = serial) -> Reconstruction:
    """Where each covered pixel's ray meets its triangle.  Computed on first use: the affine maps
    of the visible triangles, then per pixel 1/det, the barycentrics, positions and normals (band
    by band through ``run``)."""
    rays = camera_rays(matrices)
    # |d| bounds: the direction is affine in (x, y), so its components peak at the screen's corners
    corner = np.array([[sx, sy, 1.0] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)])
    d_max = (float(np.abs(corner @ np.array(rays.varying)).max()) if not rays.parallel
             else float(np.abs(rays.constant).max()))
    return Reconstruction(cover=cover, table=table, rays=rays, min_det=PARALLEL_EPS * d_max, run=run)
