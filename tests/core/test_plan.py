"""`plan`: which terms and vectors a scene needs — and `shade` computing only those."""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
import pytest

import explorer as ex
import explorer.core.evaluate as evaluate
import explorer.core.pointwise as pointwise
from explorer.core.integrated import shade_columns
from explorer.core.models import COSINE_SIGNATURE, REFLECTION_MODELS

MAT = ex.Material()
N_UP = np.array([[0.0, 0.0, 1.0]])


def plan(lights, material=MAT, **kw):
    kw.setdefault("model", "blinn-phong")
    if "eye" not in kw:
        kw.setdefault("view_direction", (0, 0, -1))
    return ex.plan(material, lights, **kw)


# --- which lights are skipped, and why ----------------------------------------------------------

@pytest.mark.parametrize(("light", "material", "reason"), [
    (ex.PointLight(enabled=False), MAT, "switched off"),
    (ex.DirectionalLight(enabled=False, intensity=0.0), MAT, "switched off"),
    (ex.PointLight(intensity=0.0), MAT, "zero intensity"),
    (ex.DirectionalLight(color=(0, 0, 0)), MAT, "zero intensity"),
    (ex.PointLight(), MAT.with_(kd=0.0, ks=0.0), "k_d = k_s = 0"),
    (ex.PointLight(), MAT.with_(color=(0, 0, 0), ks=0.0), "no colour to reflect"),
    (ex.PointLight(), MAT.with_(ks=0.5, kd=0.0, specular_color=(0, 0, 0)), "no colour to reflect"),
])
def test_skipped_lights_and_why(light, material, reason):
    p = plan([ex.DirectionalLight(), light], material)
    lp = p.lights[1]
    assert not lp.active and lp.skipped_because == reason
    assert not lp.diffuse and not lp.specular
    assert lp.describe() == f"light 2 ({light.kind}): skipped — {reason}"
    assert p.active_lights == tuple(x for x in p.lights if x.active)


def test_active_lights_keep_their_index():
    p = plan([ex.PointLight(enabled=False), ex.DirectionalLight(), ex.PointLight(intensity=0)])
    assert [lp.index for lp in p.active_lights] == [1]
    assert [lp.index for lp in p.lights] == [0, 1, 2]


# --- which terms ------------------------------------------------------------------------------

def test_specular_off_when_ks_is_zero():
    p = plan([ex.DirectionalLight()], MAT.with_(ks=0.0))
    assert not p.specular and p.lights[0].diffuse and not p.lights[0].specular
    assert "terms: E_a + E_d" in str(p) and "E_s" not in str(p)
    assert not p.halfway_constant and p.lights[0].halfway == "none"


def test_fresnel_keeps_specular_on_with_ks_zero():
    # W(α) = k_s + (1 − k_s)(1 − cos α)^5 = (1 − cos α)^5 > 0 for k_s = 0: still a highlight
    p = plan([ex.DirectionalLight()], MAT.with_(ks=0.0, kd=0.0, fresnel=True))
    assert p.specular and p.lights[0].active and p.lights[0].specular and not p.lights[0].diffuse
    assert "Fresnel" in str(p)
    # the value: l at 60° (cos α = 0.5) and v = r (r·v = 1): E_s = I·C_s·(1 − 0.5)^5 = 1/32
    l = (math.sin(math.pi / 3), 0.0, 0.5)
    r = (-l[0], 0.0, 0.5)                                     # 2n(n·l) − l
    rgb = ex.shade(np.zeros((1, 3)), N_UP, MAT.with_(ka=0.0, kd=0.0, ks=0.0, fresnel=True),
                   [ex.DirectionalLight(direction=tuple(-c for c in l))],
                   view_direction=tuple(-c for c in r), model="phong")
    np.testing.assert_allclose(rgb, [[1 / 32] * 3], rtol=1e-12)


@pytest.mark.parametrize(("material", "ambient", "on"), [
    (MAT, None, True),
    (MAT.with_(ka=0.0), None, False),
    (MAT.with_(color=(0, 0, 0)), None, False),
    (MAT, ex.AmbientLight(intensity=0.0), False),
    (MAT, ex.AmbientLight(color=(0, 0, 0)), False),
])
def test_ambient_term(material, ambient, on):
    p = plan([ex.DirectionalLight()], material, ambient=ambient)
    assert p.ambient is on
    assert ("E_a" in str(p).splitlines()[0]) is on


def test_nothing_to_compute_is_black_and_says_so():
    p = plan([ex.PointLight(enabled=False)], MAT.with_(ka=0.0))
    assert "terms: none (black)" in str(p)
    rgb = ex.shade(np.zeros((3, 3)), np.tile(N_UP, (3, 1)), MAT.with_(ka=0.0), [ex.PointLight(enabled=False)],
                   eye=(0, 0, 4))
    assert (rgb == 0).all()


# --- attenuation ------------------------------------------------------------------------------

@pytest.mark.parametrize(("light", "mode", "scale"), [
    (ex.DirectionalLight(), "none", 1.0),
    (ex.PointLight(attenuation=(1, 0, 0)), "none", 1.0),
    (ex.PointLight(attenuation=(2, 0, 0)), "constant", 0.5),
    (ex.PointLight(attenuation=(0.25, 0, 0)), "constant", 4.0),
    (ex.PointLight(attenuation=(1e-20, 0, 0)), "constant", 1e12),   # floored like attenuation()
    (ex.PointLight(attenuation=(1, 0.1, 0)), "distance", 1.0),
    (ex.PointLight(attenuation=(1, 0, 0.01)), "distance", 1.0),
    (ex.PointLight(attenuation=(0, 0, 1)), "distance", 1.0),
])
def test_attenuation_modes(light, mode, scale):
    lp = plan([light]).lights[0]
    assert lp.attenuation == mode and lp.scale == scale
    text = {"none": "no attenuation", "constant": "constant attenuation 1/c₁",
            "distance": "1/(c₁ + c₂·d + c₃·d²) per point"}[mode]
    assert text in lp.describe()


def test_constant_attenuation_equals_per_point_evaluation():
    # (c1, 0, 0) is folded into the light's colour as 1/c1; computing 1/(c1 + 0·d + 0·d²) per point
    # must give the same
    rng = np.random.default_rng(0)
    points, normals = rng.uniform(-1, 1, (500, 3)), rng.normal(size=(500, 3))
    for c1 in [0.3, 1.0, 2.5]:
        lights = [ex.PointLight(position=(2, 1, 3), attenuation=(c1, 0, 0))]
        p = ex.plan(MAT, lights, eye=(0, 0, 5))
        forced = _replace_lights(p, attenuation="distance", scale=1.0)
        cols = tuple(np.ascontiguousarray(points.T)), tuple(np.ascontiguousarray(normals.T))
        np.testing.assert_allclose(shade_columns(forced, *cols), shade_columns(p, *cols),
                                   rtol=1e-14, atol=1e-15)


def _replace_lights(p, **changes):
    from dataclasses import replace
    return replace(p, lights=tuple(replace(lp, **changes) if lp.active else lp for lp in p.lights))


# --- the halfway vector -----------------------------------------------------------------------

@pytest.mark.parametrize(("lights", "viewer", "model", "constant"), [
    ([ex.DirectionalLight()], {"view_direction": (0, 0, -1)}, "blinn-phong", True),
    ([ex.DirectionalLight(), ex.DirectionalLight(direction=(1, 0, 0))], {"view_direction": (0, 0, -1)},
     "blinn-phong", True),
    ([ex.DirectionalLight(), ex.PointLight()], {"view_direction": (0, 0, -1)}, "blinn-phong", False),
    ([ex.DirectionalLight()], {"eye": (0, 0, 5)}, "blinn-phong", False),
    ([ex.DirectionalLight()], {"view_direction": (0, 0, -1)}, "phong", False),
    # a point light that is off does not count: every *active* light is directional
    ([ex.DirectionalLight(), ex.PointLight(enabled=False)], {"view_direction": (0, 0, -1)},
     "blinn-phong", True),
    ([ex.DirectionalLight(), ex.PointLight(intensity=0)], {"view_direction": (0, 0, -1)},
     "blinn-phong", True),
    ([], {"view_direction": (0, 0, -1)}, "blinn-phong", False),
])
def test_halfway_constant_only_for_blinn_directional_lights_and_viewer_at_infinity(lights, viewer, model,
                                                                                    constant):
    p = ex.plan(MAT, lights, model=model, **viewer)
    assert p.halfway_constant is constant
    modes = {lp.halfway for lp in p.active_lights}
    if model == "phong":
        assert modes <= {"none"}
    elif constant:
        assert modes == {"constant"} and "h⃗ constant: computed once per light (Blinn 1977)" in str(p)
    elif lights and viewer.get("eye"):
        assert modes == {"per point"}


def test_halfway_needs_specular():
    p = ex.plan(MAT.with_(ks=0.0), [ex.DirectionalLight()], view_direction=(0, 0, -1), model="blinn-phong")
    assert not p.halfway_constant and p.lights[0].halfway == "none"


def test_constant_halfway_equals_per_point_halfway():
    rng = np.random.default_rng(1)
    points, normals = rng.uniform(-1, 1, (2000, 3)), rng.normal(size=(2000, 3))
    cols = tuple(np.ascontiguousarray(points.T)), tuple(np.ascontiguousarray(normals.T))
    for h in [1.0, 40.0, 800.0]:
        lights = [ex.DirectionalLight(direction=tuple(rng.normal(size=3))) for _ in range(3)]
        p = ex.plan(MAT.with_(shininess=h), lights, view_direction=tuple(rng.normal(size=3)),
                    model="blinn-phong")
        assert p.halfway_constant
        per_point = _replace_lights(p, halfway="per point")
        a, b = shade_columns(p, *cols), shade_columns(per_point, *cols)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
        assert (a > 0.2).any()


# --- the viewer -------------------------------------------------------------------------------

def test_viewer_fields():
    p = ex.plan(MAT, [ex.DirectionalLight()], view_direction=(0, 0, -4))
    assert p.viewer == "infinite" and p.view_vector == (0.0, 0.0, 1.0) and p.eye is None
    assert "viewer: at infinity, v constant" in str(p)
    p = ex.plan(MAT, [ex.DirectionalLight()], view_direction=(1e-300, -1e-300, 0))   # no underflow
    assert p.view_vector == pytest.approx((-1 / math.sqrt(2), 1 / math.sqrt(2), 0.0))
    p = ex.plan(MAT, [ex.DirectionalLight()], eye=(1, 2, 3))
    assert p.viewer == "local" and p.eye == (1.0, 2.0, 3.0) and p.view_vector is None
    assert "viewer: local, v per point" in str(p)


def test_light_vector_constant_only_for_directional_lights():
    p = plan([ex.DirectionalLight(), ex.PointLight()])
    assert [lp.light_vector for lp in p.lights] == ["constant", "per point"]


# --- the printable report -----------------------------------------------------------------------

def test_str_plan_is_a_readable_report():
    lights = [ex.PointLight(), ex.PointLight(attenuation=(1, 0.1, 0.01)), ex.DirectionalLight(),
              ex.PointLight(enabled=False)]
    p = ex.plan(MAT.with_(fresnel=True), lights, eye=(0, 0, 5), model="blinn-phong")
    assert str(p).splitlines() == [
        "model: blinn-phong; terms: E_a + E_d + E_s",
        "viewer: local, v per point",
        "specular weight: Fresnel W(α) (Schlick) instead of k_s",
        "h⃗ = (l+v)/|l+v| per point",
        "light 1 (point): E_d + E_s, no attenuation, h⃗ per point",
        "light 2 (point): E_d + E_s, 1/(c₁ + c₂·d + c₃·d²) per point, h⃗ per point",
        "light 3 (directional): E_d + E_s, no attenuation, h⃗ per point",
        "light 4 (point): skipped — switched off",
    ]
    assert p.summary() == str(p).splitlines()
    q = ex.plan(MAT.with_(ks=0), [ex.DirectionalLight()], view_direction=(0, 0, -1), model="phong")
    assert str(q).splitlines() == ["model: phong; terms: E_a + E_d", "viewer: at infinity, v constant",
                                   "light 1 (directional): E_d, no attenuation"]


# --- shade follows the plan: a skipped term is not computed -------------------------------------

def _scene(n=300):
    rng = np.random.default_rng(3)
    return rng.uniform(-1, 1, (n, 3)), rng.normal(size=(n, 3))


@numba.njit(COSINE_SIGNATURE)
def _everywhere_one(n_dot_l, n_dot_v, l_dot_v):
    """A cosine that puts every point into the highlight: where the loop calls it, E_s changes."""
    return 1.0, True


def _with_cosine(monkeypatch, model, cosine):
    entry = dataclasses.replace(REFLECTION_MODELS[model], cosine=cosine)
    monkeypatch.setitem(REFLECTION_MODELS, model, entry)


def test_no_specular_work_when_the_plan_skips_it(monkeypatch):
    # the compiled loop does what the light table says: no E_s row, no cos β, no lobe
    points, normals = _scene()
    lights = [ex.PointLight(position=(2, 2, 2)), ex.DirectionalLight()]
    p = ex.plan(MAT.with_(ks=0.0), lights, eye=(0, 0, 5))
    table = evaluate.light_table(p)
    assert table[:, pointwise.SPECULAR].tolist() == [0.0, 0.0]
    assert table[:, pointwise.DIFFUSE].tolist() == [1.0, 1.0]
    full = ex.shade(points, normals, MAT.with_(ks=0.0), lights, eye=(0, 0, 5))
    with_ks = ex.shade(points, normals, MAT, lights, eye=(0, 0, 5))
    _with_cosine(monkeypatch, "phong", _everywhere_one)
    assert (ex.shade(points, normals, MAT.with_(ks=0.0), lights, eye=(0, 0, 5)) == full).all()
    # ... and where the plan has E_s, the loop does call the entry's cosine
    assert not (ex.shade(points, normals, MAT, lights, eye=(0, 0, 5)) == with_ks).all()


def test_no_attenuation_work_for_identity_or_constant():
    lights = [ex.PointLight(position=(2, 2, 2)), ex.PointLight(position=(-2, 1, 2), attenuation=(2, 0, 0)),
              ex.DirectionalLight(), ex.PointLight(position=(0, 1, 2), attenuation=(1, 0.1, 0.02))]
    table = evaluate.light_table(ex.plan(MAT, lights, eye=(0, 0, 5)))
    assert table[:, pointwise.DISTANCE].tolist() == [0.0, 0.0, 0.0, 1.0]   # f_att per point: only the last


def test_no_per_point_halfway_when_it_is_constant(monkeypatch):
    points, normals = _scene()
    lights = [ex.DirectionalLight(), ex.DirectionalLight(direction=(1, -1, 0))]
    p = ex.plan(MAT, lights, view_direction=(0, 0, -1), model="blinn-phong")
    assert evaluate.light_table(p)[:, pointwise.HALFWAY_CONSTANT].tolist() == [1.0, 1.0]
    full = ex.shade(points, normals, MAT, lights, view_direction=(0, 0, -1), model="blinn-phong")
    local = ex.shade(points, normals, MAT, lights, eye=(0, 0, 5), model="blinn-phong")
    _with_cosine(monkeypatch, "blinn-phong", _everywhere_one)
    again = ex.shade(points, normals, MAT, lights, view_direction=(0, 0, -1), model="blinn-phong")
    assert (again == full).all()                                         # n·h⃗ per point never formed
    # a local eye needs n·h⃗ per point: there the entry's cosine is called
    assert not (ex.shade(points, normals, MAT, lights, eye=(0, 0, 5), model="blinn-phong") == local).all()


def test_skipped_lights_do_no_work():
    lights = [ex.PointLight(position=(1, 1, 1)), ex.PointLight(position=(2, 2, 2), enabled=False),
              ex.PointLight(position=(3, 3, 3), intensity=0.0)]
    table = evaluate.light_table(ex.plan(MAT, lights, eye=(0, 0, 5)))
    assert table[:, pointwise.WHERE:pointwise.WHERE + 3].tolist() == [[1.0, 1.0, 1.0]]


def test_plan_consistency_skipped_terms_contribute_exactly_zero():
    points, normals = _scene(1000)
    base = [ex.PointLight(position=(2, 1, 3), attenuation=(1, 0.1, 0.02)), ex.DirectionalLight()]
    for model in ["phong", "blinn-phong"]:
        rgb = ex.shade(points, normals, MAT, base, eye=(0, 0, 5), model=model)
        more = base + [ex.PointLight(intensity=0.0), ex.DirectionalLight(enabled=False)]
        assert (ex.shade(points, normals, MAT, more, eye=(0, 0, 5), model=model) == rgb).all()
        # k_s = 0 (no Fresnel) and C_s = 0 both remove exactly the specular term
        no_ks = ex.shade(points, normals, MAT.with_(ks=0.0), base, eye=(0, 0, 5), model=model)
        black_cs = ex.shade(points, normals, MAT.with_(specular_color=(0, 0, 0)), base, eye=(0, 0, 5),
                            model=model)
        assert (no_ks == black_cs).all() and (no_ks <= rgb).all() and (no_ks < rgb).any()


