"""Camera rays: the ray through every pixel centre, as VTK rasterized it.

Pixel (row, col) has its centre at NDC x = 2(col + ½)/W − 1, y = 1 − 2(row + ½)/H (row 0 at
the top, y up).  Its ray o + t·d comes from the inverse of VTK's composite projection matrix, and
both o and d are *affine* functions of (x, y) — which is what lets :mod:`explorer.renderer.reconstruct`
write barycentrics as ratios of affine maps per triangle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.vectors import Columns
from .projection import CameraMatrices


def ndc_axes(width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """NDC of the pixel centres per column and per row: x = 2(col + ½)/W − 1, y = 1 − 2(row + ½)/H
    (row 0 at the top, y up)."""
    x = (np.arange(width) + 0.5) * (2.0 / width) - 1.0
    y = 1.0 - (np.arange(height) + 0.5) * (2.0 / height)
    return x, y


#: An affine map of NDC (x, y), u(x, y) = u_x·x + u_y·y + u_1: the vectors u_x, u_y, u_1.
Affine = tuple[np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Rays:
    """The camera's rays through NDC (x, y), o(x, y) + t·d(x, y), as affine maps of x and y.

    The inverse composite projection M⁻¹ maps NDC (x, y, z, 1) back to the world.
    Perspective: every ray starts at the eye; d = F(x, y) − eye for the far-plane point F —
    written homogeneously, h = M⁻¹(x, y, 1, 1), d ∝ (h_xyz − eye·h_w), which is affine in x and y.
    Parallel: d is the constant direction of projection; the origin is the near-plane point
    M⁻¹(x, y, −1, 1), also affine in x and y.  ``varying`` is d (perspective) or o (parallel).
    """

    parallel: bool
    varying: Affine
    constant: tuple[float, float, float]     # the eye (perspective) or the direction (parallel)

    def tables(self, width: int, height: int) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per component i, ``varying_i`` split into a per-column and a per-row table
        (u_x,i·x + u_1,i for every column, u_y,i·y for every row)."""
        xs, ys = ndc_axes(width, height)
        ux, uy, u1 = self.varying
        return [(ux[i] * xs + u1[i], uy[i] * ys) for i in range(3)]

    def at(self, pixel: np.ndarray, width: int, tables: list[tuple[np.ndarray, np.ndarray]]
           ) -> tuple[Columns | tuple[float, ...], Columns | tuple[float, ...]]:
        """(origin, direction) of the rays through the pixel centres ``pixel`` (flat row·W + col):
        the varying one as three columns, the constant one as three floats.  ``tables``: from
        :meth:`tables` — x depends on the column only, y on the row only, so each component is
        one small table per axis, gathered per pixel."""
        row, col = np.divmod(pixel, width)
        varying = tuple(by_col[col] + by_row[row] for by_col, by_row in tables)
        return (varying, self.constant) if self.parallel else (self.constant, varying)


def camera_rays(matrices: CameraMatrices) -> Rays:
    """The rays VTK rasterized with the camera ``matrices`` (see :class:`Rays`)."""
    inv = matrices.inverse
    if matrices.parallel:                          # o = M⁻¹(x, y, −1, 1) / w, w constant
        w = inv[3, 3] - inv[3, 2]
        return Rays(True, (inv[:3, 0] / w, inv[:3, 1] / w, (inv[:3, 3] - inv[:3, 2]) / w),
                    tuple(float(c) for c in matrices.direction))  # type: ignore[arg-type]
    eye = np.asarray(matrices.position)
    a = inv[:3, 0] - eye * inv[3, 0]                       # d = a·x + b·y + c (up to a scale)
    b = inv[:3, 1] - eye * inv[3, 1]
    c = inv[:3, 2] + inv[:3, 3] - eye * (inv[3, 2] + inv[3, 3])
    if c @ np.asarray(matrices.direction) < 0:             # the centre ray must look forwards
        a, b, c = -a, -b, -c
    return Rays(False, (a, b, c), tuple(float(e) for e in eye))  # type: ignore[arg-type]


def pixel_rays(matrices: CameraMatrices, pixel: np.ndarray, width: int,
               height: int) -> tuple[Columns | tuple[float, ...], Columns | tuple[float, ...]]:
    """(origin, direction) of the rays through the pixel centres ``pixel`` (flat row·W + col);
    the varying one as three columns, the constant one as three floats (see :class:`Rays`)."""
    rays = camera_rays(matrices)
    return rays.at(pixel, width, rays.tables(width, height))
