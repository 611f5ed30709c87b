"""No hand-kept twins in the core: the weight key is what the compiled loop is given, the tables'
columns come from one ordered list each, and the registry of models is read where it is checked."""

from __future__ import annotations

import inspect

import numba
import numpy as np
import pytest

import explorer as ex
import explorer.core.evaluate as evaluate
import explorer.core.pointwise as pointwise
from explorer.core.models import (
    BUILTIN_MODELS,
    COSINE_SIGNATURE,
    MODELS,
    REFLECTION_MODELS,
    ReflectionModel,
    register,
    unregister,
)
from explorer.export.cli import _models
from explorer.insight.lobe import scene_lobe_curves
from explorer.io.scenefile import SceneFileError, scene_from_string, scene_to_string
from explorer.io.scenelink import scene_from_url_param, scene_to_url_param
from explorer.lessons.taskspec import parse_task
from explorer.renderer.reference import reference
from explorer.renderer.render import Renderer, render_models

LIGHTS = (ex.PointLight((2.0, 3.0, 4.0), attenuation=(1.0, 0.1, 0.02)),
          ex.DirectionalLight((-1.0, -1.0, -1.0), intensity=0.5))
SCENE = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=24), lights=LIGHTS,
                 material=ex.Material(color=(0.9, 0.5, 0.2), ka=0.1, kd=0.5, ks=0.3, shininess=20,
                                      specular_color=(1.0, 0.8, 0.6)),
                 camera=ex.Camera(position=(0.0, 0.0, 4.0)), view=ex.ViewOptions(size=(48, 48)))


def _plans(models=("phong", "blinn-phong"), **plan_args):
    args = {"eye": (0.0, 0.0, 6.0), **plan_args}
    return [ex.plan(ex.Material(shininess=20.0), list(LIGHTS), model=m, **args) for m in models]


# --- the columns: one ordered list of (name, width) per table ------------------------------------

@pytest.mark.parametrize("layout, width", [(pointwise.LIGHT_LAYOUT, pointwise.LIGHT_COLUMNS),
                                           (pointwise.SPEC_LAYOUT, pointwise.SPEC_COLUMNS)])
def test_every_column_constant_is_its_place_in_the_one_list(layout, width):
    start = 0
    for name, w in layout:                                # the running sum of the widths, in order
        assert getattr(pointwise, name) == start, name
        start += w
    assert width == start and len({name for name, _ in layout}) == len(layout)


def test_the_light_table_holds_each_light_where_its_columns_say():
    p = ex.plan(ex.Material(), list(LIGHTS), view_direction=(0, 0, -1), model="blinn-phong")
    table = evaluate.light_table(p)
    point, directional = table
    c = {name: slice(getattr(pointwise, name), getattr(pointwise, name) + w)
         for name, w in pointwise.LIGHT_LAYOUT}
    assert point[c["POINT"]].tolist() == [1.0] and directional[c["POINT"]].tolist() == [0.0]
    assert point[c["WHERE"]].tolist() == [2.0, 3.0, 4.0]
    np.testing.assert_allclose(directional[c["WHERE"]], np.ones(3) / np.sqrt(3), rtol=1e-15)
    assert point[c["COEFFICIENTS"]].tolist() == [1.0, 0.1, 0.02] and point[c["DISTANCE"]].tolist() == [1.0]
    assert directional[c["HALFWAY_CONSTANT"]].tolist() == [1.0]      # l and v constant: h⃗ once
    h = np.array([1.0, 1.0, 1.0]) / np.sqrt(3) + np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(directional[c["HALFWAY"]], h / np.linalg.norm(h), rtol=1e-15)
    assert (table[:, c["DIFFUSE"]] == 1).all() and (table[:, c["SPECULAR"]] == 1).all()


def test_a_row_is_refused_with_an_unknown_column_or_a_wrong_width():
    with pytest.raises(ValueError, match="no column"):
        evaluate.layout_row(pointwise.LIGHT_LAYOUT, {"WHEREABOUTS": 1.0})
    with pytest.raises(ValueError, match="WHERE is 3 wide, got 2"):
        evaluate.layout_row(pointwise.LIGHT_LAYOUT, {"WHERE": (1.0, 2.0)})


# --- the weight key: the loop's own inputs ---------------------------------------------------------

def test_the_loop_is_given_exactly_the_loop_inputs_and_the_points():
    """A parameter added to the compiled loop must be a field of LoopInputs (which the key
    hashes): the loop's parameters are the points, the shared inputs, each plan's own inputs and
    rows, and the flag of a second plan — nothing else."""
    fields = evaluate.LoopInputs._fields
    shared, own = fields[:evaluate.SHARED], fields[evaluate.SHARED:]
    expected = ["px", "py", "pz", "nx", "ny", "nz", *shared, *(f"{f}_a" for f in own), "out_a",
                *(f"{f}_b" for f in own), "out_b", "two"]
    assert list(inspect.signature(pointwise.light_weights.py_func).parameters) == expected


def _changed(value, index):
    """``value`` changed at ``index`` (an array element, a flag, or anything else)."""
    if isinstance(value, np.ndarray):
        value = value.copy()
        value.flat[index] += 0.5
        return value
    return (not value) if isinstance(value, bool) else object()


@pytest.mark.parametrize("table, layout", [("light_table", pointwise.LIGHT_LAYOUT),
                                           ("spec_row", pointwise.SPEC_LAYOUT)])
def test_every_column_the_loop_reads_is_in_the_key(monkeypatch, table, layout):
    plans = _plans()
    reference = evaluate.weight_key(plans)
    build = getattr(evaluate, table)
    for name, width in layout:
        for k in range(width):
            column = getattr(pointwise, name) + k

            def changed(p, column=column):
                rows = build(p).copy()
                rows[..., column] += 0.5
                return rows
            monkeypatch.setattr(evaluate, table, changed)
            assert evaluate.weight_key(plans) != reference, f"{name}[{k}]"
            monkeypatch.setattr(evaluate, table, build)
    assert evaluate.weight_key(plans) == reference


def test_every_input_of_the_loop_is_in_the_key(monkeypatch):
    plans = _plans()
    reference, inputs = evaluate.weight_key(plans), evaluate.loop_inputs
    for field in evaluate.LoopInputs._fields:
        def changed(q, field=field):
            given = inputs(q)
            return given._replace(**{field: _changed(getattr(given, field), 0)})
        monkeypatch.setattr(evaluate, "loop_inputs", changed)
        assert evaluate.weight_key(plans) != reference, field
    monkeypatch.setattr(evaluate, "loop_inputs", inputs)
    assert evaluate.weight_key(plans) == reference


# every colour of the scene changed (C_s stays tinted: white or tinted decides W(α)'s rows)
COLOUR_ONLY = {"material": ex.Material(color=(0.2, 0.9, 0.4), ka=0.3, kd=0.2, ks=0.3, shininess=20,
                                       specular_color=(1.0, 0.5, 0.1), normalized=True),
               "lights": (ex.PointLight((2.0, 3.0, 4.0), color=(0.3, 0.6, 1.0), intensity=2.0,
                                        attenuation=(1.0, 0.1, 0.02)),
                          ex.DirectionalLight((-1.0, -1.0, -1.0), color=(1.0, 0.2, 0.2), intensity=0.3)),
               "ambient": ex.AmbientLight(color=(0.2, 0.2, 1.0), intensity=0.8)}


def test_two_scenes_differing_only_in_colours_share_a_key_and_the_renderer_recolours():
    recoloured = SCENE.with_(**COLOUR_ONLY)
    assert recoloured != SCENE
    for model in MODELS:
        assert evaluate.weight_key([SCENE.plan(model)]) == evaluate.weight_key([recoloured.plan(model)])
        # k_s is a colour where it is a factor, geometry where W(α) starts from it
        more_ks = recoloured.with_(material=recoloured.material.with_(ks=0.6))
        same = evaluate.weight_key([more_ks.plan(model)]) == evaluate.weight_key([recoloured.plan(model)])
        assert same == (not REFLECTION_MODELS[model].fresnel), model
    renderer, fresh = Renderer(), Renderer()
    try:
        renderer.render_models(SCENE, ("phong", "blinn-phong"))
        counted = renderer.counters["weights"]
        again = renderer.render_models(recoloured, ("phong", "blinn-phong"))
        assert renderer.counters["weights"] == counted                  # re-coloured, not re-shaded
        anew = fresh.render_models(recoloured, ("phong", "blinn-phong"))
        for model in again:
            assert np.array_equal(again[model].rgb, anew[model].rgb)
    finally:
        renderer.close()
        fresh.close()


def test_a_constant_attenuation_is_a_colour_but_one_per_point_is_geometry():
    def key(attenuation):
        light = ex.PointLight((1, 2, 3), attenuation=attenuation)
        return evaluate.weight_key([ex.plan(ex.Material(), [light], eye=(0, 0, 5))])
    assert key((2.0, 0.0, 0.0)) == key((4.0, 0.0, 0.0)) != key((2.0, 0.1, 0.0)) != key((2.0, 0.2, 0.0))


# --- the registry, read where it is checked ---------------------------------------------------------

@numba.njit(COSINE_SIGNATURE)
def _phong_squared(n_dot_l, n_dot_v, l_dot_v):
    c = 2.0 * n_dot_l * n_dot_v - l_dot_v
    return c * abs(c), True


@numba.njit(COSINE_SIGNATURE)
def _phong_cubed(n_dot_l, n_dot_v, l_dot_v):
    c = 2.0 * n_dot_l * n_dot_v - l_dot_v
    return c * c * c, True


def _entry(name, cosine):
    return ReflectionModel(name, "Phong squared", cosine, "(r{i}·v)²", r"(r_{i}\cdot v)^2", halfway=False,
                           fresnel=False, definition="r = 2n(n·l) − l", source="a test of the registry")


@pytest.fixture
def outside_model():
    """A model registered from outside the package, unregistered afterwards."""
    name = "twin-test-squared"
    register(_entry(name, _phong_squared))
    try:
        yield name
    finally:
        if name in REFLECTION_MODELS:
            unregister(name)
    assert name not in MODELS


def test_a_model_registered_from_outside_is_rendered(outside_model):
    name = outside_model
    assert name in MODELS and MODELS[-1] == name and len(MODELS) == len(BUILTIN_MODELS) + 1
    scene = SCENE.with_(view=ex.ViewOptions(size=(48, 48), models=(name, "phong")))
    frames = render_models(scene)
    assert set(frames) == {name, "phong"}
    mask = frames[name].mask
    assert mask.sum() > 500 and not np.array_equal(frames[name].rgb[mask], frames["phong"].rgb[mask])
    # its lobe is Phong's squared: E_s alone, per point, is the square of Phong's (c > 0)
    points, normals = np.array([[0.0, 0.0, 0.0]] * 2), np.array([[0.0, 0.0, 1.0], [0.3, 0.0, 1.0]])
    specular = ex.Material(ka=0.0, kd=0.0, ks=1.0, shininess=3.0)
    light = [ex.DirectionalLight(direction=(0, -0.2, -1))]
    got = ex.shade(points, normals, specular, light, eye=(0.0, 1.0, 5.0), model=name)
    phong = ex.shade(points, normals, specular, light, eye=(0.0, 1.0, 5.0), model="phong")
    np.testing.assert_allclose(got, phong ** 2, rtol=1e-12)


def test_a_model_registered_from_outside_passes_every_check(outside_model):
    """Every check of a model's name accepts it, in modules imported before it was registered."""
    name = outside_model
    scene = SCENE.with_(view=ex.ViewOptions(size=(32, 32), models=(name,)))
    text = scene_to_string(scene)
    assert scene_from_string(text).view.models == (name,)
    with pytest.raises(SceneFileError, match=f"did you mean {name!r}"):
        scene_from_string(text.replace(name, name[:-2] + name[-1] + name[-2]))     # a typo
    assert scene_from_url_param(scene_to_url_param(scene)).view.models == (name,)
    assert _models([f"phong,{name.upper()}"]) == ("phong", name)
    assert scene_lobe_curves(scene.with_(view=ex.ViewOptions(models=("phong", name))))[name].model == name
    assert reference(scene).model == name
    task = parse_task({"kind": "plan", "text": "E_s", "field": "specular", "value": True, "model": name,
                       "solution": {"material": {"ks": 0.5}}},
                      "t", "phong")
    assert task.model == name
    assert parse_task({"kind": "plan", "text": "this model", "field": "model", "value": name,
                       "solution": {"view": {"models": [name]}}}, "u", "phong").value == name


def test_a_model_unregistered_is_refused_again_everywhere(outside_model):
    text = scene_to_string(SCENE.with_(view=ex.ViewOptions(models=(outside_model,))))
    unregister(outside_model)
    assert outside_model not in MODELS
    with pytest.raises(ValueError, match="phong-fresnel"):
        ex.ViewOptions(models=(outside_model,))
    with pytest.raises(SceneFileError, match=outside_model):
        scene_from_string(text)


def test_a_renamed_cosine_never_reuses_stale_weights(outside_model):
    """Registered again under the same name with another cosine, a model's weights are new: the
    key holds the cosine the loop calls, not the model's name."""
    scene = SCENE.with_(view=ex.ViewOptions(size=(48, 48), models=(outside_model,)))
    renderer, fresh = Renderer(), Renderer()
    try:
        before = renderer.render(scene).rgb
        unregister(outside_model)
        register(_entry(outside_model, _phong_cubed))
        after, expected = renderer.render(scene).rgb, fresh.render(scene).rgb
        assert np.array_equal(after, expected) and not np.array_equal(after, before)
    finally:
        renderer.close()
        fresh.close()


def test_register_and_unregister_refuse_what_cannot_work():
    with pytest.raises(ValueError, match="already registered"):
        register(REFLECTION_MODELS["phong"])
    with pytest.raises(ValueError, match="lower-case letters"):
        register(_entry("Phong Squared", _phong_squared))
    with pytest.raises(ValueError, match=r"njit\(COSINE_SIGNATURE\)"):
        register(_entry("plain-python", _phong_squared.py_func))
    with pytest.raises(ValueError, match="ReflectionModel"):
        register("phong")
    for name in BUILTIN_MODELS:
        with pytest.raises(ValueError, match="built-in"):
            unregister(name)
    with pytest.raises(ValueError, match="must be one of"):
        unregister("cook-torrance")
    assert tuple(MODELS) == BUILTIN_MODELS == ("phong", "blinn-phong", "phong-fresnel")


# --- the mutation check keeps up with the code ----------------------------------------------------

def test_every_mutation_of_the_mutation_check_still_applies():
    """tests/mutations.py names code by its text: when the code moves on, a mutation no longer
    applies and the check stops — found here, not after its 10-minute baseline."""
    import mutations

    assert mutations.stale(mutations.ROOT, mutations.CORE + mutations.HIDDEN) == []
