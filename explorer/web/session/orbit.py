"""The page's camera gestures in the camera's own moves (:class:`explorer.core.scene.Camera`).

Dragging on a view orbits the camera about the focal point (:meth:`Camera.orbit`): horizontal
motion turns it about view-up, vertical motion about its right axis.  The wheel zooms
(:meth:`Camera.dolly`): towards the focal point in perspective, a smaller visible height in
parallel projection.  Here only the units are decided: degrees per pixel, zoom per notch.
"""

from __future__ import annotations

from ...core.scene import Camera

#: Degrees of turn per pixel of drag.
DEGREES_PER_PIXEL = 0.4
#: Zoom factor per wheel "notch" (deltaY = 100).
ZOOM_PER_NOTCH = 1.1


def drag(camera: Camera, dx: float, dy: float) -> Camera:
    """Orbit for a mouse drag of (dx, dy) pixels (browser y grows downwards), as VTK's trackball:
    dragging right turns the object right, dragging down shows more of its top."""
    return camera.orbit(-dx * DEGREES_PER_PIXEL, dy * DEGREES_PER_PIXEL)


def zoom(camera: Camera, wheel_delta: float) -> Camera:
    """Zoom for a wheel delta (browser units, 100 per notch; negative = towards the object).

    >>> zoom(Camera(position=(0, 0, 5)), -100.0).position[2] < 5
    True
    """
    return camera.dolly(ZOOM_PER_NOTCH ** (-float(wheel_delta) / 100.0))
