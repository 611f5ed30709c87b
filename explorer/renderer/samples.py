"""The three shading frequencies: where the lighting is evaluated, and how a pixel is made from it.

- flat: one sample per visible face (its centroid and face normal), the face's colour on every
  one of its pixels;
- vertex (Gouraud): samples at the corners of the visible triangles, their colours blended with
  the pixel's barycentric weights;
- pixel (Phong shading): one sample per covered pixel, its hit point and interpolated normal.

Every sample's normal is two-sided — flipped where the camera sees the back of its triangle (the
side of the triangle's plane its vertex normals point away from) — so a surface seen from behind
is lit on the side the camera sees, and a closed surface is never lit through itself (near a
silhouette an interpolated normal may face away from the camera on a triangle that faces it:
it is not flipped, so a light behind the object does not light the rim).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.vectors import dot_columns
from . import kernels
from .frame import PixelSample
from .projection import CameraMatrices
from .reconstruct import Coverage, Reconstruction, TriangleTable


@dataclass(frozen=True, eq=False)
class Samples:
    """Where the lighting is evaluated, and how each covered pixel's colour is made from it.

    ``points``/``normals``: the sample points (SoA; normals two-sided, unnormalized).
    ``corners``: per visible triangle, the k sample ids its pixels blend (k = 1, flat: the face's
    own sample; k = 3, vertex: its corners), or None when sample i is covered pixel i (pixel).
    ``weights``: per pixel the barycentric w₁, w₂ for k = 3 (w₀ = 1 − w₁ − w₂), else None.
    Pixel i on visible triangle f shows Σ_j w_j·E(sample ``corners[f, j]``).
    """

    points: tuple[np.ndarray, ...]
    normals: tuple[np.ndarray, ...]
    corners: np.ndarray | None                       # (F, k) sample ids
    weights: tuple[np.ndarray, np.ndarray] | None    # w₁, w₂ per pixel

    def compose_into(self, image: np.ndarray, e: np.ndarray, cover: Coverage, block: slice) -> None:
        """The colours of the covered pixels ``block`` from the (S, 3) colours E of the samples,
        written into their rows of the (H·W, 3) ``image`` (compiled: :mod:`explorer.renderer.kernels`)."""
        args = (block.start, block.stop, cover.pixel, cover.local, self.corners)
        if self.weights is None:
            kernels.face_colours(*args, e, image)
        else:
            kernels.blend_corners(*args, *self.weights, e, image)

    def pixel_weights(self, weights: np.ndarray, cover: Coverage, n_pixels: int) -> np.ndarray:
        """The (terms, S) term weights of the samples carried to the pixels as the colours are:
        (terms, H·W) float32, 0 on the background — so that the image is Σ_t W_t·C_t per pixel
        (a pixel's colour is linear in its samples' colours, and so in the term colours C_t)."""
        terms = weights.shape[0]
        out = np.zeros((terms, n_pixels), dtype=np.float32)
        if self.corners is None:                       # a sample per covered pixel
            out[:, cover.pixel] = weights
            return out
        rows = np.zeros((n_pixels, 3))
        for t in range(0, terms, 3):                   # three terms at a time, as R, G, B
            group = weights[t:t + 3]
            e = np.zeros((weights.shape[1], 3))
            e[:, :group.shape[0]] = group.T
            self.compose_into(rows, e, cover, slice(0, cover.pixel.size))
            out[t:t + group.shape[0]] = rows.T[:group.shape[0]]
        return out

    def pixel_sample(self, i: int, triangle: int, face: int) -> PixelSample:
        """The samples of covered pixel number i on visible triangle number ``face`` (unit normals)."""
        ids = [i] if self.corners is None else [int(j) for j in self.corners[face]]
        n = np.array([[c[j] for c in self.normals] for j in ids])
        if self.weights is None:
            weights = [1.0] * len(ids)
        else:
            w1, w2 = float(self.weights[0][i]), float(self.weights[1][i])
            weights = [(1.0 - w1) - w2, w1, w2]
        return PixelSample(points=np.array([[c[j] for c in self.points] for j in ids]),
                           normals=n / np.linalg.norm(n, axis=1, keepdims=True),
                           weights=np.array(weights), triangle=triangle)


def _towards_camera(m: CameraMatrices, points: tuple[np.ndarray, ...]) -> tuple[Any, ...]:
    """A vector from ``points`` towards the camera: eye − p (perspective), −direction (parallel)."""
    if m.parallel:
        return tuple(-c for c in m.direction)
    return tuple(e - p for e, p in zip(m.position, points, strict=True))


def flat_samples(table: TriangleTable, cover: Coverage, camera: CameraMatrices) -> Samples:
    """Flat: one sample per visible face — its centroid, its face normal e₁ × e₂ turned to the camera."""
    centroid = tuple(c[cover.faces] for c in table.centroid)
    normal = tuple(c[cover.faces] for c in table.face_normal)
    sign = np.where(dot_columns(normal, _towards_camera(camera, centroid)) < 0, -1.0, 1.0)
    return Samples(centroid, tuple(c * sign for c in normal), np.arange(cover.faces.size)[:, None], None)


def vertex_samples(table: TriangleTable, cover: Coverage, camera: CameraMatrices,
                   rec: Reconstruction) -> Samples:
    """Gouraud: samples at the corners of the visible triangles, weights = barycentrics per pixel.

    A triangle seen from behind — the camera on the side of its plane its vertex normals point away
    from (:meth:`~explorer.renderer.reconstruct.TriangleTable.seen_from_behind`; not decided by
    the normal at the centroid, which near a silhouette can face away on a triangle facing the
    camera) — uses its vertices with −n.  Each (vertex, side) is one sample.
    """
    faces = cover.faces
    corners = table.corners[faces]                                   # (F, 3) vertex ids
    centroid = tuple(c[faces] for c in table.centroid)
    back = table.seen_from_behind(faces, _towards_camera(camera, centroid))
    n_v = table.points[0].size
    key = corners + (n_v * back)[:, None]                           # vertex id, + V for the back side
    used = np.zeros(2 * n_v, dtype=bool)
    used[key] = True
    needed = np.flatnonzero(used)                                    # the (vertex, side) pairs
    slot = np.cumsum(used) - 1                                       # key → sample number
    vertex = needed % n_v
    side = np.where(needed >= n_v, -1.0, 1.0)
    return Samples(tuple(c[vertex] for c in table.points),
                   tuple(c[vertex] * side for c in table.normals),
                   slot[key], (rec.w1, rec.w2))


def pixel_samples(rec: Reconstruction) -> Samples:
    """Phong shading: one sample per pixel — the hit point and the interpolated two-sided normal."""
    return Samples(rec.position, rec.normal, None, None)


def sampler(cover: Coverage, samples: Samples) -> Callable[[int, int], PixelSample]:
    """``sample(pixel_index, triangle)``: the samples behind one covered pixel (for the probe)."""
    def sample(pixel_index: int, triangle: int) -> PixelSample:
        i = int(np.searchsorted(cover.pixel, pixel_index))
        return samples.pixel_sample(i, triangle, int(cover.local[i]))
    return sample
