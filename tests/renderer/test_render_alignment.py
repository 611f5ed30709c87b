"""Pixel alignment contract: frame pixel (row, col) shows what a real PyVista screenshot shows there."""

import numpy as np
import pytest
import pyvista as pv

import explorer as ex

CAMERAS = {
    "perspective": ex.Camera(position=(1.5, 2.0, 4.0), focal_point=(0.1, 0.0, 0.0), view_up=(0, 1, 0.2),
                             view_angle=35.0),
    "parallel": ex.Camera(position=(3.0, 1.0, 2.0), focal_point=(0.0, 0.2, 0.0), parallel_projection=True,
                          parallel_scale=1.3),
    "close, wide": ex.Camera(position=(0.3, -0.4, 1.9), focal_point=(0.0, 0.0, 0.0), view_angle=70.0),
}


def screenshot(mesh, camera, size, anti_aliasing=True):
    """A white-on-black PyVista screenshot of ``mesh`` with ``camera``."""
    pl = pv.Plotter(off_screen=True, window_size=size)
    try:
        if not anti_aliasing:
            pl.disable_anti_aliasing()
        pl.add_mesh(mesh, color="white", lighting=False)
        pl.background_color = "black"
        pl.camera.position, pl.camera.focal_point, pl.camera.up = (camera.position, camera.focal_point,
                                                                   camera.view_up)
        pl.camera.view_angle = camera.view_angle
        pl.camera.parallel_projection = camera.parallel_projection
        pl.camera.parallel_scale = camera.parallel_scale
        pl.renderer.ResetCameraClippingRange()
        return pl.screenshot().max(axis=2)
    finally:
        pl.close()


@pytest.mark.parametrize("camera", CAMERAS.values(), ids=CAMERAS.keys())
@pytest.mark.parametrize("size", [(160, 100), (75, 121)])
def test_silhouettes_coincide_with_a_pyvista_screenshot(camera, size):
    scene = ex.Scene(mesh=ex.MeshSpec("torus", 40), lights=(ex.PointLight(),), camera=camera)
    frame = ex.render(scene, shading="pixel", window_size=size)
    shot = screenshot(ex.build_mesh(scene.mesh), camera, size, anti_aliasing=False)
    assert shot.shape == frame.mask.shape
    assert 0.05 < frame.mask.mean() < 0.9                       # a real silhouette, in view
    # without anti-aliasing both sample the pixel centre: identical but for exact edge ties
    assert ((shot > 127) != frame.mask).sum() <= 2


def test_with_pyvistas_default_anti_aliasing_only_edge_pixels_differ():
    camera = CAMERAS["perspective"]
    scene = ex.Scene(mesh=ex.MeshSpec("torus", 40), lights=(ex.PointLight(),), camera=camera)
    frame = ex.render(scene, window_size=(160, 100))
    shot = screenshot(ex.build_mesh(scene.mesh), camera, (160, 100), anti_aliasing=True)
    assert (frame.mask[shot == 255]).all()                      # fully covered there → covered here
    assert not frame.mask[shot == 0].any()                      # not covered there → background here


def test_a_mirrored_view_would_be_caught():
    # the test above must be able to fail: an image upside down does not match
    camera = CAMERAS["perspective"]
    scene = ex.Scene(mesh=ex.MeshSpec("torus", 40), lights=(ex.PointLight(),), camera=camera)
    frame = ex.render(scene, window_size=(160, 100))
    shot = screenshot(ex.build_mesh(scene.mesh), camera, (160, 100), anti_aliasing=False)
    assert ((shot[::-1] > 127) != frame.mask).sum() > 100
    assert ((np.roll(shot, 1, axis=1) > 127) != frame.mask).sum() > 20


def test_the_colours_follow_the_same_geometry():
    # a light from the left: the left half of the sphere is brighter in the frame, as in the scene
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", 32), lights=(ex.DirectionalLight((1, 0, 0)),),
                     camera=ex.Camera(position=(0, 0, 5)))
    frame = ex.render(scene, window_size=(64, 64))
    assert frame.rgb[32, 16].sum() > 3 * frame.rgb[32, 48].sum()
    up = ex.render(scene.with_(lights=(ex.DirectionalLight((0, -1, 0)),)), window_size=(64, 64))
    assert up.rgb[16, 32].sum() > 3 * up.rgb[48, 32].sum()      # row 0 is the top
