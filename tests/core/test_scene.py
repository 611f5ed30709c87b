"""Scene values: MeshSpec, Camera, ViewOptions and Scene accept what they document, refuse the rest."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import explorer as ex
from explorer.core.limits import MAX_LIGHT_DISTANCE, MAX_SCENE_COORDINATE, resolution_range
from explorer.core.scene import BUILTIN_MESHES

# ------------------------------------------------------------------------------------ MeshSpec

def test_mesh_spec_by_name_and_by_path():
    assert ex.MeshSpec("torus", resolution=32) == ex.MeshSpec(name="torus", resolution=32, path=None)
    spec = ex.MeshSpec(path=Path("meshes") / "bunny.stl")
    assert spec.path == "meshes/bunny.stl" and isinstance(spec.path, str) and spec.name == "file"


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"name": "sphre"}, "mesh name must be one of 'sphere'"),
    ({"name": "file"}, "mesh name must be one of"),
    ({"name": "torus", "resolution": 0}, "torus resolution (segments around the ring) must be a whole "
                                         "number in [3, 600], got 0"),
    ({"name": "torus", "resolution": 601}, "[3, 600], got 601"),
    ({"name": "sphere", "resolution": 2048}, "sphere resolution (θ = φ resolution) must be a whole number "
                                             "in [1, 512], got 2048"),
    ({"name": "plane", "resolution": 513}, "plane resolution (cells along each side)"),
    ({"name": "cylinder", "resolution": 1025}, "[3, 1024]"),
    ({"name": "icosphere", "resolution": 8}, "icosphere resolution (subdivisions) must be a whole number "
                                             "in [1, 7], got 8"),
    ({"name": "cube", "resolution": 2048}, "cube resolution (ignored by this mesh)"),
    ({"path": "a.stl", "resolution": 10 ** 400}, "got an integer of about 401 digits"),
    ({"name": "torus", "resolution": 32.0}, "whole number"),
    ({"name": "torus", "resolution": True}, "whole number"),
    ({"path": ""}, "non-empty string"),
    ({"path": 3}, "non-empty string"),
])
def test_mesh_spec_refuses_bad_fields(kwargs, words):
    with pytest.raises(ValueError) as info:
        ex.MeshSpec(**kwargs)
    assert words in str(info.value)


def test_every_builtin_name_is_accepted():
    for name in BUILTIN_MESHES:
        assert ex.MeshSpec(name).name == name


@pytest.mark.parametrize("name", BUILTIN_MESHES)
def test_every_builtin_takes_the_ends_of_its_resolution_range(name):
    low, high = resolution_range(name)
    assert ex.MeshSpec(name, resolution=low).resolution == low
    assert ex.MeshSpec(name, resolution=high).resolution == high


# -------------------------------------------------------------------------------------- Camera

def test_camera_direction_is_the_unit_direction_of_projection():
    assert ex.Camera(position=(0, 0, 5)).direction == (0.0, 0.0, -1.0)
    d = ex.Camera(position=(1, 2, 3), focal_point=(4, 6, 3), view_up=(0, 0, 1)).direction
    assert d == pytest.approx((0.6, 0.8, 0.0))


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"position": (0, 0, 0)}, "position and focal_point must differ"),
    ({"position": (0, 5, 0)}, "view_up must not be parallel"),
    ({"view_up": (0, 0, 0)}, "view_up must have non-zero length"),
    ({"view_angle": 0.0}, "view_angle must be a number in (0, 179]"),
    ({"view_angle": 180.0}, "(0, 179]"),
    ({"parallel_scale": 0.0}, "parallel_scale must be a number > 0"),
    ({"parallel_projection": 1}, "true or false"),
    ({"position": (0, 0, math.nan)}, "camera position[2]"),
    ({"focal_point": (0, 0)}, "three finite numbers"),
    ({"position": (0, 0, 1e308)}, "camera position[2] must be a number in [-10000, 10000], got 1e+308"),
    ({"focal_point": (-10000.5, 0, 0)}, "camera focal_point[0] must be a number in [-10000, 10000]"),
    ({"position": ["x" * 10 ** 6, 0, 0]}, "got 'xxxxx"),
])
def test_camera_refuses_bad_fields(kwargs, words):
    with pytest.raises(ValueError) as info:
        ex.Camera(**kwargs)
    assert words in str(info.value)


def test_camera_takes_coordinates_at_the_limit_and_messages_stay_short():
    edge = MAX_SCENE_COORDINATE
    cam = ex.Camera(position=(edge, -edge, edge), focal_point=(-edge, edge, 0.0))
    assert cam.position == (edge, -edge, edge)
    with pytest.raises(ValueError) as info:
        ex.Camera(position=["x" * 10 ** 6, 0, 0])
    assert len(str(info.value)) < 200


def test_camera_from_a_pyvista_camera_copies_every_field():
    import pyvista as pv

    cam = pv.Camera()
    cam.position, cam.focal_point, cam.up = (1.0, 2.0, 7.0), (0.5, 0.0, 0.0), (0.0, 1.0, 0.0)
    cam.view_angle, cam.parallel_projection, cam.parallel_scale = 40.0, True, 2.5
    ours = ex.Camera.from_pyvista(cam)
    assert ours.position == (1.0, 2.0, 7.0) and ours.focal_point == (0.5, 0.0, 0.0)
    assert ours.view_up == pytest.approx(tuple(cam.up))
    assert (ours.view_angle, ours.parallel_projection, ours.parallel_scale) == (40.0, True, 2.5)
    assert ex.Scene(camera=cam).camera == ours            # a Scene takes the pyvista camera too


# ---------------------------------------------------------------------------------- ViewOptions

@pytest.mark.parametrize(("kwargs", "words"), [
    ({"shading": "gouraud"}, "shading must be one of 'flat', 'vertex', 'pixel'"),
    ({"display": "gamma"}, "display must be one of 'clamp', 'tonemap'"),
    ({"blinn_exponent": "fitted"}, "'same', 'matched'"),
    ({"models": "phong"}, "models must list one or two"),
    ({"models": ()}, "one or two"),
    ({"models": ("phong", "blinn-phong", "phong")}, "one or two"),
    ({"models": ("cook-torrance",)}, "models entry must be one of"),
    ({"size": (15, 512)}, "[16, 2048]"),
    ({"size": (4096, 4096)}, "size must be (width, height), whole numbers in [16, 2048], got (4096, 4096)"),
    ({"size": (2049, 300)}, "[16, 2048]"),
    ({"size": (512,)}, "(width, height)"),
    ({"size": (512.0, 512)}, "whole numbers"),
])
def test_view_options_refuse_bad_fields(kwargs, words):
    with pytest.raises(ValueError) as info:
        ex.ViewOptions(**kwargs)
    assert words in str(info.value)


def test_view_options_store_tuples():
    view = ex.ViewOptions(models=["blinn-phong"], size=[640, 480])
    assert view.models == ("blinn-phong",) and view.size == (640, 480)
    assert ex.ViewOptions(size=(2048, 16)).size == (2048, 16)             # both ends, not square


# ---------------------------------------------------------------------------------------- Scene

def test_scene_mesh_from_a_name_a_path_or_a_pyvista_mesh():
    import pyvista as pv

    assert ex.Scene(mesh="torus").mesh == ex.MeshSpec("torus")
    assert ex.Scene(mesh="meshes/bunny.stl").mesh == ex.MeshSpec(path="meshes/bunny.stl")
    assert ex.Scene(mesh="bunny.ply").mesh == ex.MeshSpec(path="bunny.ply")
    assert ex.Scene(mesh=Path("/data/cow.obj")).mesh == ex.MeshSpec(path="/data/cow.obj")
    sphere = pv.Sphere()
    assert ex.Scene(mesh=sphere).mesh is sphere
    with pytest.raises(ValueError, match="mesh name must be one of"):
        ex.Scene(mesh="sphre")


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"mesh": None}, "mesh must be a MeshSpec, a built-in name"),
    ({"mesh": 3}, "a mesh file path or a PyVista mesh"),
    ({"material": {"ks": 0.5}}, "material must be an explorer.Material"),
    ({"ambient": 0.2}, "ambient must be an explorer.AmbientLight"),
    ({"lights": [ex.AmbientLight()]}, "lights[0] must be a PointLight or DirectionalLight"),
    ({"lights": [ex.PointLight()] * 5}, "lights may hold at most 4 lights, got 5"),
    ({"lights": [ex.DirectionalLight(), ex.PointLight(position=(0, 2e4, 0))]},
     "lights[1] (a point light) must be at most 10000 from the origin, got distance 20000"),
    ({"camera": (0, 0, 5)}, "camera must be an explorer.Camera or pyvista.Camera"),
    ({"viewer": "orthographic"}, "viewer must be one of 'local', 'infinite'"),
    ({"view": {"shading": "flat"}}, "view must be an explorer.ViewOptions"),
])
def test_scene_refuses_bad_parts(kwargs, words):
    with pytest.raises(ValueError) as info:
        ex.Scene(**kwargs)
    assert words in str(info.value)


def test_scene_takes_four_lights_at_the_largest_distance():
    u = MAX_LIGHT_DISTANCE / math.sqrt(3)
    lights = (ex.PointLight(position=(u, u, u)), ex.PointLight(position=(0, 0, -MAX_LIGHT_DISTANCE)),
              ex.DirectionalLight(direction=(1e300, 0, 0)), ex.PointLight())
    assert ex.Scene(lights=lights).lights == lights


def test_far_lights_stay_allowed_outside_a_scene():
    # the shading core's hard cases use lights far beyond a scene's limit
    far = ex.PointLight(position=(0.0, 0.0, 1e150))
    rgb = ex.shade([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], ex.Material(), [far], eye=(0, 0, 1e150))
    assert np.isfinite(rgb).all()


def test_scene_is_immutable_and_with_validates_again():
    scene = ex.Scene(lights=[ex.PointLight()])
    assert isinstance(scene.lights, tuple)
    with pytest.raises(AttributeError):
        scene.viewer = "infinite"          # type: ignore[misc]
    assert scene.with_(viewer="infinite").viewer == "infinite" and scene.viewer == "local"
    with pytest.raises(ValueError, match="viewer"):
        scene.with_(viewer="far")


def test_view_kwargs_give_the_eye_or_the_view_direction():
    cam = ex.Camera(position=(0, 0, 4), focal_point=(0, 0, 1))
    assert ex.Scene(camera=cam).view_kwargs() == {"eye": (0.0, 0.0, 4.0)}
    assert ex.Scene(camera=cam, viewer="infinite").view_kwargs() == {"view_direction": (0.0, 0.0, -1.0)}
