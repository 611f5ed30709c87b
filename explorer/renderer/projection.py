"""The camera's matrices, as VTK computes them, in numpy: world → eye → clip → NDC.

Both rasterisers draw with these matrices (:mod:`explorer.renderer.zbuffer` uses them directly,
:mod:`explorer.renderer.raster` hands the camera to VTK and reads VTK's back), and the
reconstruction inverts them to find the ray through each pixel (:mod:`explorer.renderer.rays`).
They are VTK's ``vtkCamera`` formulas, so that the two rasterisers agree to rounding:

- the **view** matrix V (``vtkPerspectiveTransform::SetupCamera``): rows s = û × n̂, u = n̂ × s and
  n̂ = (E − F)/|E − F| (the view-plane normal, pointing back at the eye), then −E moved to the origin;
- the **projection** P (``vtkCamera::ComputeProjectionTransform``, depth mapped to [−1, 1]):
  perspective ``glFrustum`` with half-height n·tan(θ/2) (θ = the vertical view angle) and
  half-width that times the aspect W/H; parallel ``glOrtho`` with half-height the parallel scale;
- the **clipping range** [n, f] reset from the mesh's bounding box before every draw
  (``vtkRenderer::ResetCameraClippingRange``): the nearest and farthest box corner along the view,
  a breathing room of half the depth on each side, the near plane at least 0.001·f in front of the
  eye (inside a closed mesh the near plane clips what is closer than that).

The composite matrix M = P·V maps a world point p to clip coordinates (x, y, z, w); NDC is
(x, y, z)/w, and pixel (col, row) has its centre at x_ndc = 2(col + ½)/W − 1,
y_ndc = 1 − 2(row + ½)/H (row 0 at the top).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core.scene import Camera

#: VTK's default clipping range of a new camera (used when no mesh bounds are given).
DEFAULT_CLIPPING_RANGE = (0.01, 1000.01)

#: ``vtkRenderer``'s ClippingRangeExpansion: the depth range grows by this fraction on each side.
CLIPPING_RANGE_EXPANSION = 0.5

#: The near plane is at least this fraction of the far plane's distance (VTK with a 24-bit depth buffer).
NEAR_CLIPPING_PLANE_TOLERANCE = 0.001


@dataclass(frozen=True)
class CameraMatrices:
    """The camera as used for one render: composite projection (world → NDC) and its inverse."""

    projection: np.ndarray         # (4, 4) world → clip coordinates (÷ w: NDC)
    inverse: np.ndarray            # (4, 4) NDC → world
    position: tuple[float, float, float]
    direction: tuple[float, float, float]
    parallel: bool


def view_matrix(camera: Camera) -> np.ndarray:
    """V: world → eye coordinates (the eye at the origin looking down −z, view-up along +y)."""
    eye = np.asarray(camera.position, dtype=np.float64)
    n = eye - np.asarray(camera.focal_point, dtype=np.float64)
    n /= math.sqrt(float(n @ n))
    s = np.cross(np.asarray(camera.view_up, dtype=np.float64), n)
    s /= math.sqrt(float(s @ s))
    u = np.cross(n, s)
    v = np.eye(4)
    v[0, :3], v[1, :3], v[2, :3] = s, u, n
    v[:3, 3] = -(v[:3, :3] @ eye)
    return v


def projection_matrix(camera: Camera, aspect: float, near: float, far: float) -> np.ndarray:
    """P: eye → clip coordinates, ``glFrustum`` (perspective) or ``glOrtho`` (parallel)."""
    p = np.zeros((4, 4))
    if camera.parallel_projection:
        height = camera.parallel_scale
        p[0, 0], p[1, 1] = 1.0 / (height * aspect), 1.0 / height
        p[2, 2], p[2, 3] = -2.0 / (far - near), -(far + near) / (far - near)
        p[3, 3] = 1.0
    else:
        height = near * math.tan(math.radians(camera.view_angle) / 2.0)
        p[0, 0], p[1, 1] = near / (height * aspect), near / height
        p[2, 2], p[2, 3] = -(far + near) / (far - near), -2.0 * far * near / (far - near)
        p[3, 2] = -1.0
    return p


def view_depths(bounds: Sequence[float], camera: Camera) -> np.ndarray:
    """How far in front of the eye (along the view direction) each of the 8 corners of the
    bounding box (xmin, xmax, ymin, ymax, zmin, zmax) lies."""
    b = np.asarray(bounds, dtype=np.float64).reshape(3, 2)
    corners = np.array(np.meshgrid(b[0], b[1], b[2], indexing="ij")).reshape(3, -1).T
    return (corners - np.asarray(camera.position)) @ np.asarray(camera.direction)


def clipping_range(bounds: Sequence[float], camera: Camera) -> tuple[float, float]:
    """VTK's ``ResetCameraClippingRange(bounds)``: [n, f] holding the whole box, with room."""
    depths = view_depths(bounds, camera)
    near, far = float(depths.min()), max(float(depths.max()), 1e-18)
    if camera.parallel_projection:               # far − near at least a fifth of the view's height
        min_gap = 0.2 * camera.parallel_scale
    else:
        min_gap = 0.2 * math.tan(math.radians(camera.view_angle) / 2.0) * far
    if far - near < min_gap:
        grow = min_gap - far + near
        far, near = far + grow / 2.0, near - grow / 2.0
    near = max(near, 0.0)                        # what lies behind the eye does not count
    near = 0.99 * near - (far - near) * CLIPPING_RANGE_EXPANSION
    far = 1.01 * far + (far - near) * CLIPPING_RANGE_EXPANSION    # (VTK uses the new near here)
    if near >= far:
        near = 0.01 * far
    return max(near, NEAR_CLIPPING_PLANE_TOLERANCE * far), far


def camera_matrices(camera: Camera, aspect: float,
                    near_far: tuple[float, float] = DEFAULT_CLIPPING_RANGE) -> CameraMatrices:
    """M = P·V for ``camera`` at ``aspect`` = W/H between the clipping planes ``near_far``
    (VTK's default, or :func:`clipping_range` of a mesh's bounds).

    >>> m = camera_matrices(Camera(position=(0, 0, 5)), 1.0)
    >>> p = m.projection @ (0.0, 0.0, 0.0, 1.0)           # the focal point: the image's centre
    >>> [round(float(x), 9) + 0.0 for x in p[:2] / p[3]]
    [0.0, 0.0]
    """
    near, far = near_far
    composite = projection_matrix(camera, aspect, near, far) @ view_matrix(camera)
    return CameraMatrices(projection=composite, inverse=np.linalg.inv(composite),
                          position=camera.position, direction=camera.direction,
                          parallel=camera.parallel_projection)
