"""Orbiting, zooming and the projection switch for the explorer's camera (pure functions on Camera).

Dragging on a view turns the camera about the focal point: horizontal motion is an azimuth turn
about the view-up axis, vertical motion an elevation turn about the camera's right axis (view-up
turns with it, so the camera can go over the top without a flip).  The wheel dollies towards the
focal point (perspective) or shrinks the visible height (parallel projection).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.scene import Camera

#: Degrees of turn per pixel of drag.
DEGREES_PER_PIXEL = 0.4
#: Zoom factor per wheel "notch" (deltaY = 100).
ZOOM_PER_NOTCH = 1.1
#: Closest and farthest camera distance from the focal point, and the smallest parallel scale.
DISTANCE_RANGE = (0.05, 1.0e3)


def _rotate(v: np.ndarray, axis: np.ndarray, degrees: float) -> np.ndarray:
    """Rodrigues' rotation of v about the unit ``axis``."""
    t = math.radians(degrees)
    c, s = math.cos(t), math.sin(t)
    return v * c + np.cross(axis, v) * s + axis * (axis @ v) * (1.0 - c)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def orbit(camera: Camera, azimuth: float, elevation: float) -> Camera:
    """Turn the camera about its focal point by ``azimuth`` and ``elevation`` degrees (VTK's sense).

    >>> c = orbit(Camera(position=(0, 0, 5)), 90.0, 0.0)
    >>> [round(x, 9) + 0.0 for x in c.position]
    [5.0, 0.0, 0.0]
    """
    focal = np.asarray(camera.focal_point)
    offset = np.asarray(camera.position) - focal
    up = _unit(np.asarray(camera.view_up))
    right = np.cross(-offset, up)
    right = _unit(right)
    up = _unit(np.cross(right, -offset))          # orthogonal view-up
    offset = _rotate(offset, up, azimuth)          # VTK's Azimuth: right-handed about view-up
    right = _rotate(right, up, azimuth)
    offset = _rotate(offset, right, -elevation)    # VTK's Elevation: positive moves the camera up
    up = _rotate(up, right, -elevation)
    return camera.with_(position=tuple(float(x) for x in focal + offset),
                        view_up=tuple(float(x) for x in up))


def drag(camera: Camera, dx: float, dy: float) -> Camera:
    """Orbit for a mouse drag of (dx, dy) pixels (browser y grows downwards), as VTK's trackball:
    dragging right turns the object right, dragging down shows more of its top."""
    return orbit(camera, -dx * DEGREES_PER_PIXEL, dy * DEGREES_PER_PIXEL)


def zoom(camera: Camera, wheel_delta: float) -> Camera:
    """Zoom for a wheel delta (browser units, 100 per notch; negative = towards the object).

    >>> zoom(Camera(position=(0, 0, 5)), -100.0).position[2] < 5
    True
    """
    factor = ZOOM_PER_NOTCH ** (-float(wheel_delta) / 100.0)
    if camera.parallel_projection:
        return camera.with_(parallel_scale=max(camera.parallel_scale / factor, 1e-3))
    focal = np.asarray(camera.focal_point)
    offset = np.asarray(camera.position) - focal
    distance = float(np.linalg.norm(offset))
    new = min(max(distance / factor, DISTANCE_RANGE[0]), DISTANCE_RANGE[1])
    return camera.with_(position=tuple(float(x) for x in focal + offset * (new / distance)))


def with_projection(camera: Camera, *, parallel: bool) -> Camera:
    """Switch between perspective and parallel projection keeping the object's size on screen.

    The parallel scale is half the visible height at the focal point: d·tan(view_angle/2)
    (and back: d = parallel_scale / tan(view_angle/2)).
    """
    focal = np.asarray(camera.focal_point)
    offset = np.asarray(camera.position) - focal
    distance = float(np.linalg.norm(offset))
    half = math.tan(math.radians(camera.view_angle) / 2.0)
    if parallel:
        return camera.with_(parallel_projection=True, parallel_scale=distance * half)
    new = min(max(camera.parallel_scale / half, DISTANCE_RANGE[0]), DISTANCE_RANGE[1])
    return camera.with_(parallel_projection=False,
                        position=tuple(float(x) for x in focal + offset * (new / distance)))
