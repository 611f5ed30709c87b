"""A closed surface is never lit through itself: a light behind a sphere lights none of the pixels
the camera sees — not at the silhouette either, on coarse and fine meshes, small and large frames.

The cause of the leak this guards against: near the outline a triangle that faces the camera can
have an *interpolated* normal that faces away; turning that normal towards the camera (two-sided
lighting decided per pixel) turned it into the surface, and a light behind the object lit the rim
(lesson 15, step 3: up to the frame's maximum on the rim away from the light).  The side the
camera sees is the triangle's, not the interpolated normal's.

The oracle is geometry, not the renderer: on a unit sphere seen from a camera at distance c, the
visible points have n·c_hat > 1/c; a point light at −s·c_hat (s > 0) then has n·(L − p) < 0 at
every one of them, so each pixel must show exactly E_a = I_a·k_a·C_d.
"""

from __future__ import annotations

import numpy as np
import pytest

import explorer as ex

MATERIAL = ex.Material(color=(0.8, 0.4, 0.2), ka=0.2, kd=0.5, ks=0.5, shininess=3.0)
CAMERAS = {"on axis": (0.0, 0.0, 5.0), "oblique": (0.4, 1.5, 4.5)}


def _scene(resolution: int, camera: tuple[float, float, float], light: ex.PointLight) -> ex.Scene:
    return ex.Scene(mesh=ex.MeshSpec("sphere", resolution), material=MATERIAL, lights=(light,),
                    camera=ex.Camera(position=camera))


def _ambient() -> np.ndarray:
    return 1.0 * MATERIAL.ka * np.array(MATERIAL.color)           # I_a = 1 (the default ambient light)


@pytest.mark.parametrize("shading", ["flat", "vertex", "pixel"])
@pytest.mark.parametrize("size", [128, 512])
@pytest.mark.parametrize("resolution", [16, 200])
@pytest.mark.parametrize("camera", CAMERAS.values(), ids=CAMERAS.keys())
def test_a_light_behind_the_sphere_lights_no_visible_pixel(camera, resolution, size, shading):
    c = np.array(camera)
    behind = ex.PointLight(position=tuple(-1.2 * c))              # opposite the camera, 1.2× as far
    frame = ex.render(_scene(resolution, camera, behind), shading=shading, window_size=(size, size))
    seen = frame.rgb[frame.mask]
    assert frame.mask.sum() > 0.1 * size * size
    lit = np.abs(seen - _ambient()).max(axis=1) > 1e-12
    assert not lit.any(), f"{lit.sum()} pixels lit by a light behind the sphere, up to {seen.max():.3f}"


@pytest.mark.parametrize("shading", ["vertex", "pixel"])
@pytest.mark.parametrize("size", [128, 512])
@pytest.mark.parametrize("resolution", [16, 200])
def test_lesson_15s_light_behind_left_leaves_the_right_half_unlit(resolution, size, shading):
    """The scene of the report: camera at (0, 0, 5), light behind-left at (−3, 0.5, −3).  On the
    visible cap (z > 1/5) every point with x > 0 has n·(L − p) = −3x + 0.5y − 3z − 1 < 0."""
    scene = _scene(resolution, (0.0, 0.0, 5.0), ex.PointLight(position=(-3.0, 0.5, -3.0)))
    frame = ex.render(scene, shading=shading, window_size=(size, size))
    right = frame.mask.copy()
    right[:, : size // 2 + 1] = False                             # columns right of the centre
    assert right.sum() > 0.05 * size * size
    seen = frame.rgb[right]
    np.testing.assert_allclose(seen, np.broadcast_to(_ambient(), seen.shape), rtol=0, atol=1e-12)
    left = frame.rgb[frame.mask][:, 0]
    assert left.max() > 1.5 * _ambient()[0]                       # the left rim is lit: the light is on


@pytest.mark.parametrize("shading", ["flat", "vertex", "pixel"])
def test_the_inside_is_still_lit_from_the_inside(shading):
    """Two-sided lighting still holds where the camera sees a triangle's back: inside the sphere,
    a light inside lights the inner wall the camera looks at."""
    scene = _scene(32, (0.0, 0.0, 0.1), ex.PointLight(position=(0.0, 0.0, 0.3)))
    scene = scene.with_(camera=ex.Camera(position=(0.0, 0.0, 0.1), focal_point=(0.0, 0.0, -1.0)))
    frame = ex.render(scene, shading=shading, window_size=(64, 64))
    assert frame.rgb[32, 32, 0] > 2 * _ambient()[0]
