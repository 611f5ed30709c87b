"""Page state ⇄ Scene (explorer.web.session.state), camera orbit (.orbit): plain Python, no browser."""

from __future__ import annotations

import math

import numpy as np
import pytest

import explorer as ex
from explorer.core import limits
from explorer.core.validation import shown
from explorer.web.session.orbit import drag, zoom
from explorer.web.session.state import (
    LIGHT_SLOTS,
    MAX_DISTANCE,
    SCENE_KEYS,
    SIZES,
    StateError,
    angles_from_vector,
    hex_to_rgb,
    rgb_to_hex,
    scene_from_state,
    size_items,
    state_from_scene,
    unit_from_angles,
)


def rich_scene() -> ex.Scene:
    return ex.Scene(
        mesh=ex.MeshSpec("torus", resolution=40),
        material=ex.Material(color=(0.33, 0.5, 0.71), ka=0.05, kd=0.55, ks=0.4, shininess=123.4,
                             specular_color=(0.9, 0.8, 0.1), fresnel=True),
        lights=(ex.PointLight(position=(1.3, 2.9, -3.1), color=(1, 0.2, 0.3), intensity=2.5,
                              attenuation=(1.0, 0.1, 0.02), enabled=False),
                ex.DirectionalLight(direction=(-0.3, -1.0, -0.7), intensity=0.7)),
        ambient=ex.AmbientLight(color=(0.2, 0.3, 0.4), intensity=0.5),
        camera=ex.Camera(position=(1.0, 2.0, 6.0)), viewer="local",
        view=ex.ViewOptions(shading="vertex", display="tonemap", blinn_exponent="matched", size=(384, 384)))


@pytest.mark.parametrize("scene", [ex.Scene(), rich_scene()], ids=["default", "rich"])
def test_untouched_state_gives_back_the_exact_scene(scene):
    assert scene_from_state(state_from_scene(scene), scene) == scene


def test_state_keys_cover_every_scene_control():
    assert set(state_from_scene(rich_scene())) == set(SCENE_KEYS)


def test_each_control_reaches_the_scene():
    base = rich_scene()
    values = state_from_scene(base) | {"ks": 0.0, "h": 7.0, "color": "#ff0000", "viewer": "infinite",
                                       "l1_azimuth": 90.0, "l1_elevation": 0.0, "shading": "flat",
                                       "mesh_resolution": 12, "n_lights": 2, "ambient_intensity": 0.0,
                                       "model_a": "blinn-phong", "model_b": "none"}
    scene = scene_from_state(values, base)
    assert scene.material.ks == 0.0 and scene.material.shininess == 7.0
    assert scene.material.color == (1.0, 0.0, 0.0)
    assert scene.viewer == "infinite" and scene.camera.parallel_projection
    # a directional light at azimuth 90°, elevation 0° shines from +x: it travels along −x
    assert np.allclose(scene.lights[1].direction, (-1.0, 0.0, 0.0))
    assert scene.view.shading == "flat" and scene.mesh == ex.MeshSpec("torus", resolution=12)
    assert scene.ambient.intensity == 0.0
    assert scene.view.models == ("blinn-phong",)
    assert scene.lights[0] == base.lights[0]                # untouched light kept exactly


def test_point_light_placed_by_azimuth_elevation_distance():
    base = ex.Scene(lights=(ex.PointLight(),))
    values = state_from_scene(base) | {"l0_azimuth": 0.0, "l0_elevation": 90.0, "l0_distance": 4.0}
    light = scene_from_state(values, base).lights[0]
    assert np.allclose(light.position, (0.0, 4.0, 0.0))


def test_removing_lights_by_count_and_switching_kind():
    base = rich_scene()
    values = state_from_scene(base)
    assert scene_from_state(values | {"n_lights": 0}, base).lights == ()
    light = scene_from_state(values | {"l0_kind": "directional"}, base).lights[0]
    assert isinstance(light, ex.DirectionalLight)
    # the direction points from where the point light was towards the origin
    assert np.allclose(np.asarray(light.to_light), np.asarray(base.lights[0].position)
                       / np.linalg.norm(base.lights[0].position), atol=2e-3)


GARBAGE = [
    ("ks", "lots", "k_s"), ("ks", 1.5, "k_s"), ("ks", None, "k_s"), ("ks", True, "k_s"),
    ("ks", float("nan"), "k_s"), ("ka", -0.1, "k_a"), ("h", -1.0, "h (highlight"),
    ("h", "50", "h (highlight"), ("color", "red", "C_d"), ("color", "#12345", "C_d"),
    ("spec_color", 7, "C_s"),
    ("fresnel", "yes", "Fresnel"),
    ("l0_kind", "laser", "light 1 kind"), ("l0_intensity", float("inf"), "light 1 intensity"),
    ("l0_elevation", 91.0, "light 1 elevation"), ("l0_on", 1, "light 1 on/off"),
    ("n_lights", 5, "number of lights"), ("n_lights", 1.5, "number of lights"),
    ("mesh_name", "teapot2", "mesh"), ("mesh_resolution", 0, "mesh resolution"),
    ("mesh_resolution", 513, "mesh resolution (sphere)"), ("shading", "phong", "shading"),
    ("viewer", "far", "viewer"), ("display", "hdr", "display"),
    ("model_a", "gouraud", "first view's reflection model"),
    ("model_b", "phong", "different reflection models"), ("model_a", "none", "first view's"),
    ("blinn_exponent", 2, "Blinn exponent"), ("size", 3000, "view size"), ("size", 8, "view size"),
    ("size", "1000x8", "view size"), ("size", [512, 512], "view size"), ("size", True, "view size"),
    ("ambient_intensity", [1], "I_a"), ("ambient_color", {"r": 1}, "ambient colour"),
    ("mesh_name", [1, 2], "mesh"), ("model_b", {"a": 1}, "second view's reflection model"),
    ("l0_kind", ["point"], "kind"),
    ("ks", 10 ** 400, "k_s"), ("l0_distance", 10001.0, "light 1 distance d"),
    ("n_lights", 10 ** 30, "lights"),
]


@pytest.mark.parametrize("key, value, named", GARBAGE, ids=[f"{k}={v!r}" for k, v, _ in GARBAGE])
def test_garbage_is_refused_naming_the_control(key, value, named):
    base = ex.Scene(lights=(ex.PointLight(),))
    with pytest.raises(StateError) as info:
        scene_from_state(state_from_scene(base) | {key: value}, base)
    assert named in str(info.value) and shown(value) in str(info.value)


def test_a_huge_value_is_shown_shortened():
    base = ex.Scene()
    for value in ("x" * 100_000, list(range(100_000)), 10 ** 5000):
        with pytest.raises(StateError) as info:
            scene_from_state(state_from_scene(base) | {"ks": value}, base)
        assert len(str(info.value)) < 200 and "k_s" in str(info.value)


# --- one set of limits: the page accepts every scene the core accepts ----------------------------

def test_the_page_ranges_are_the_cores():
    assert LIGHT_SLOTS == limits.MAX_LIGHTS and MAX_DISTANCE == limits.MAX_LIGHT_DISTANCE
    base = ex.Scene()
    for name, (low, high) in limits.RESOLUTION_RANGES.items():
        for res in (low, high):
            values = state_from_scene(base) | {"mesh_name": name, "mesh_resolution": res}
            assert scene_from_state(values, base).mesh == ex.MeshSpec(name, resolution=res)
        with pytest.raises(StateError, match=rf"\[{low}, {high}\], got {high + 1}"):
            scene_from_state(state_from_scene(base) | {"mesh_name": name, "mesh_resolution": high + 1}, base)
    low, high = limits.VIEW_SIDE_RANGE
    for size in (low, high, f"{high}x{low}", "1000x300"):
        assert scene_from_state(state_from_scene(base) | {"size": size}, base).view.size \
            == ((size, size) if isinstance(size, int) else tuple(map(int, size.split("x"))))


def edge_scenes() -> list[ex.Scene]:
    """Scenes at the edges of every limit (resolutions, sizes, lights, coordinates)."""
    d, c = limits.MAX_LIGHT_DISTANCE, limits.MAX_SCENE_COORDINATE
    lights = (ex.PointLight(position=(0.0, 0.0, d)), ex.PointLight(position=(d / 3, -2 * d / 3, 2 * d / 3)),
              ex.DirectionalLight(direction=(1e300, -1.0, 0.0)), ex.PointLight(position=(0.0, 0.0, 0.0)))
    out = [ex.Scene(mesh=ex.MeshSpec(name, resolution=res), lights=lights[:n],
                    camera=ex.Camera(position=(c, -c, c), focal_point=(-c, c, -c)),
                    view=ex.ViewOptions(size=size))
           for n, size in ((4, (1000, 300)), (0, (16, 1024)), (1, (1024, 1024)), (2, (37, 16)))
           for name, (low, high) in limits.RESOLUTION_RANGES.items() for res in (low, high)]
    out.append(ex.Scene(mesh=ex.MeshSpec("cube", resolution=limits.OTHER_RESOLUTION_RANGE[1])))
    out.append(ex.Scene(mesh=ex.MeshSpec(path="/tmp/x.stl", resolution=1000), viewer="infinite",
                        camera=ex.Camera(parallel_projection=True)))
    return out


@pytest.mark.parametrize("scene", edge_scenes())
def test_a_scene_at_the_edge_of_every_limit_keeps_every_control_working(scene):
    values = state_from_scene(scene)
    assert scene_from_state(values, scene) == scene                  # untouched: the same scene
    changed = scene_from_state(values | {"ks": 0.5}, scene)          # one control moved
    assert changed == scene.with_(material=scene.material.with_(ks=0.5))
    moved = scene_from_state(values | {"l0_azimuth": 33.0, "l0_elevation": 21.0}, scene) if scene.lights \
        else scene                                                   # re-placed at the largest d
    assert isinstance(moved, ex.Scene)


def test_a_size_outside_the_menu_is_shown_and_kept():
    scene = ex.Scene(view=ex.ViewOptions(size=(1000, 300)))
    values = state_from_scene(scene)
    assert values["size"] == "1000x300"
    assert {"title": "1000 × 300", "value": "1000x300"} in size_items(scene.view.size)
    assert scene_from_state(values | {"h": 10.0}, scene).view.size == (1000, 300)
    assert scene_from_state(values | {"size": 512}, scene).view.size == (512, 512)
    assert size_items((512, 512)) == [{"title": f"{s} × {s}", "value": s} for s in SIZES]


def test_all_zero_attenuation_is_refused():
    base = ex.Scene(lights=(ex.PointLight(),))
    values = state_from_scene(base) | {"l0_c1": 0.0, "l0_c2": 0.0, "l0_c3": 0.0}
    with pytest.raises(StateError, match="must not all be zero"):
        scene_from_state(values, base)


def test_file_mesh_needs_an_upload_and_resolution_depends_on_the_mesh():
    base = ex.Scene()
    with pytest.raises(StateError, match="upload"):
        scene_from_state(state_from_scene(base) | {"mesh_name": "file"}, base)
    with pytest.raises(StateError, match=r"\[1, 7\]"):
        scene_from_state(state_from_scene(base) | {"mesh_name": "icosphere", "mesh_resolution": 64}, base)


def test_state_refuses_scenes_the_page_cannot_show():
    import pyvista as pv

    with pytest.raises(StateError, match="built-in meshes and uploaded mesh files only"):
        state_from_scene(ex.Scene(mesh=pv.Sphere()))
    with pytest.raises(ValueError, match="at most 4 lights"):      # the page's four slots are the core's
        ex.Scene(lights=(ex.PointLight(),) * (LIGHT_SLOTS + 1))


def test_colour_and_angle_helpers():
    assert hex_to_rgb("#ff8000") == (1.0, 128 / 255, 0.0)
    assert rgb_to_hex((1.0, 128 / 255, 0.0)) == "#ff8000"
    with pytest.raises(StateError):
        hex_to_rgb("#gg0000")
    for az, el in ((0.0, 0.0), (45.0, 35.3), (-120.0, -10.0)):
        u = unit_from_angles(az, el)
        assert math.isclose(math.hypot(*u), 1.0)
        assert angles_from_vector(tuple(3 * x for x in u)) == (az, el, 3.0)


# --- camera orbit --------------------------------------------------------------------------------

def test_orbit_turns_about_the_focal_point_and_keeps_the_distance():
    cam = ex.Camera(position=(0, 0, 5))
    turned = cam.orbit(90.0, 0.0)
    assert np.allclose(turned.position, (5, 0, 0), atol=1e-12)
    up = cam.orbit(0.0, 90.0)
    assert np.allclose(up.position, (0, 5, 0), atol=1e-12)
    assert np.allclose(up.view_up, (0, 0, -1), atol=1e-12)      # view-up turned with the camera
    moved = drag(cam, 37.0, -12.0)
    assert math.isclose(np.linalg.norm(moved.position), 5.0)
    assert not np.allclose(moved.position, cam.position)


def test_zoom_dollies_or_scales_and_projection_keeps_the_size():
    cam = ex.Camera(position=(0, 0, 5))
    assert zoom(cam, -100).position[2] < 5 < zoom(cam, 100).position[2]
    par = cam.with_projection(parallel=True)
    assert par.parallel_projection
    assert math.isclose(par.parallel_scale, 5 * math.tan(math.radians(15)))
    assert zoom(par, -100).parallel_scale < par.parallel_scale
    back = par.with_projection(parallel=False)
    assert not back.parallel_projection and np.allclose(back.position, cam.position)


