"""The pixel probe: hand-computed terms, equality with ex.shade, and with rendered pixels."""

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import explorer as ex
from explorer.insight.probe import probe, probe_point, probe_with_plan, scene_plan

# --- a configuration computed by hand --------------------------------------------------------
# p = 0, n = (0, 0, 1), viewer at infinity looking down −z: v = (0, 0, 1).
# Light 1: point light at (3, 0, 4): d = 5, l = (0.6, 0, 0.8), n·l = 0.8,
#   r = 2n(n·l) − l = (−0.6, 0, 0.8), r·v = 0.8;  l + v = (0.6, 0, 1.8), n·h⃗ = 1.8/√3.6 = 3/√10,
#   (n·h⃗)² = 0.9;  f_att = 1/(1 + 0.2·5 + 0.04·25) = 1/3.
# Light 2: directional, travelling (0, 0, −1), red, intensity 0.5: l = (0, 0, 1), n·l = 1, r·v = 1.
# Material C_d = (1, 0.5, 0.25), k_a = 0.2, k_d = 0.5, k_s = 0.3, h = 2, C_s = white; I_a = 1.
MATERIAL = ex.Material(color=(1.0, 0.5, 0.25), ka=0.2, kd=0.5, ks=0.3, shininess=2.0)
LIGHTS = (ex.PointLight(position=(3.0, 0.0, 4.0), attenuation=(1.0, 0.2, 0.04)),
          ex.DirectionalLight(direction=(0.0, 0.0, -1.0), color=(1.0, 0.0, 0.0), intensity=0.5))
HAND = ex.Scene(material=MATERIAL, lights=LIGHTS, camera=ex.Camera(position=(0.0, 0.0, 5.0)),
                viewer="infinite")
E_A = np.array([0.2, 0.1, 0.05])
E_D1 = np.array([0.4, 0.2, 0.1])                 # 1·(1, 0.5, 0.25)·0.5·0.8
E_D2 = np.array([0.25, 0.0, 0.0])                # 0.5·(1, 0, 0)·(1, 0.5, 0.25)·0.5·1
E_S2 = np.array([0.15, 0.0, 0.0])                # 0.5·(1, 0, 0)·0.3·1²


def hand_probe(model="phong", scene=HAND):
    return probe_point(scene, (0.0, 0.0, 0.0), (0.0, 0.0, 2.0), model)   # normal not unit on purpose


def test_hand_computed_vectors_and_products():
    s = hand_probe().sample
    assert s.normal == (0.0, 0.0, 1.0)
    assert s.v == pytest.approx((0.0, 0.0, 1.0))
    one, two = s.lights
    assert one.l == pytest.approx((0.6, 0.0, 0.8))
    assert one.d == pytest.approx(5.0)
    assert one.n_dot_l == pytest.approx(0.8)
    assert one.incidence_deg == pytest.approx(math.degrees(math.acos(0.8)))
    assert one.r == pytest.approx((-0.6, 0.0, 0.8))
    assert one.r_dot_v == pytest.approx(0.8)
    assert one.h == pytest.approx((0.6 / math.sqrt(3.6), 0.0, 1.8 / math.sqrt(3.6)))
    assert one.n_dot_h == pytest.approx(3.0 / math.sqrt(10.0))
    assert one.f_att == pytest.approx(1.0 / 3.0)
    assert one.attenuation == "distance"
    assert two.d is None and two.f_att == 1.0 and two.l == (0.0, 0.0, 1.0)


def test_hand_computed_phong_terms():
    r = hand_probe("phong")
    one, two = r.sample.lights
    assert r.sample.E_a == pytest.approx(tuple(E_A))
    assert one.E_d == pytest.approx(tuple(E_D1))
    assert one.lobe == pytest.approx(0.64)                       # (r·v)^h = 0.8²
    assert one.E_s == pytest.approx((0.192,) * 3)                # 0.3·0.64
    assert one.contribution == pytest.approx(tuple((E_D1 + 0.192) / 3.0))
    assert two.E_d == pytest.approx(tuple(E_D2)) and two.E_s == pytest.approx(tuple(E_S2))
    expected = E_A + (E_D1 + 0.192) / 3.0 + E_D2 + E_S2
    np.testing.assert_allclose(r.total, expected, rtol=1e-12)


def test_hand_computed_blinn_terms():
    r = hand_probe("blinn-phong")
    one = r.sample.lights[0]
    assert one.cos_beta == pytest.approx(3.0 / math.sqrt(10.0))
    assert one.E_s == pytest.approx((0.27,) * 3)                 # 0.3·(n·h⃗)² = 0.3·0.9
    np.testing.assert_allclose(r.total, E_A + (E_D1 + 0.27) / 3.0 + E_D2 + E_S2, rtol=1e-12)


def test_hand_computed_fresnel_weight():
    scene = HAND.with_(material=MATERIAL.with_(fresnel=True))
    one = hand_probe("phong", scene).sample.lights[0]
    w = 0.3 + 0.7 * 0.2 ** 5                                     # W(α) = k_s + (1 − k_s)(1 − cos α)⁵
    assert one.specular_weight == pytest.approx(w)
    assert one.E_s == pytest.approx((w * 0.64,) * 3)


def test_matched_blinn_exponent_is_used():
    scene = HAND.with_(view=ex.ViewOptions(blinn_exponent="matched"))
    r = hand_probe("blinn-phong", scene)
    h = ex.matched_blinn_exponent(2.0)
    assert r.shininess == pytest.approx(h)
    assert r.sample.lights[0].lobe == pytest.approx(0.9 ** (h / 2.0))   # (n·h⃗)^h' = (0.9)^(h'/2)
    assert hand_probe("phong", scene).shininess == 2.0


def test_plan_skips_terms():
    scene = HAND.with_(material=MATERIAL.with_(ks=0.0, ka=0.0),
                       lights=(LIGHTS[0], LIGHTS[1].with_(enabled=False)))
    r = hand_probe("phong", scene)
    one, two = r.sample.lights
    assert r.sample.E_a == (0.0, 0.0, 0.0)
    assert one.specular_on is False and one.E_s == (0.0, 0.0, 0.0)
    assert two.active is False and two.skipped_because == "switched off"
    assert two.E_d == (0.0, 0.0, 0.0) and two.n_dot_l == pytest.approx(1.0)   # vectors still shown
    np.testing.assert_allclose(r.total, E_D1 / 3.0, rtol=1e-12)


def test_degenerate_points():
    # the eye exactly at the point: v undefined → no highlight (also for Blinn, where h⃗ would be l)
    scene = ex.Scene(material=MATERIAL, lights=(ex.DirectionalLight(direction=(0, 0, -1)),),
                     camera=ex.Camera(position=(0.0, 0.0, 1.0)))
    for model in ex.core.scene.MODELS:
        r = probe_point(scene, (0.0, 0.0, 1.0), (0.0, 0.0, 1.0), model)
        assert r.sample.v == (0.0, 0.0, 0.0)
        assert r.sample.lights[0].E_s == (0.0, 0.0, 0.0)
        np.testing.assert_allclose(r.total, ex.shade([[0, 0, 1.0]], [[0, 0, 1.0]], MATERIAL,
                                                     scene.lights, eye=(0, 0, 1.0), model=model)[0])
    # a point light at the point: l undefined → that light gives nothing
    scene = HAND.with_(lights=(ex.PointLight(position=(0.0, 0.0, 0.0)),))
    one = hand_probe("phong", scene).sample.lights[0]
    assert one.d == 0.0 and one.l == (0.0, 0.0, 0.0) and one.contribution == (0.0, 0.0, 0.0)
    # light behind the surface: no E_d and no E_s, though r·v > 0
    scene = HAND.with_(lights=(ex.DirectionalLight(direction=(1.0, 0.0, 0.1)),),
                       camera=ex.Camera(position=(5.0, 0.0, 1.0)), viewer="local")
    one = hand_probe("phong", scene).sample.lights[0]
    assert one.n_dot_l < 0 and one.r_dot_v > 0 and one.contribution == (0.0, 0.0, 0.0)
    # a zero normal (degenerate triangle): ambient only
    r = probe_point(HAND, (0, 0, 0), (0, 0, 0))
    np.testing.assert_allclose(r.total, E_A, rtol=1e-12)


def test_blend_of_three_vertices():
    p = scene_plan(HAND, "phong")
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    nrm = np.array([[0.0, 0.0, 1.0], [0.2, 0.0, 1.0], [0.0, 0.3, 1.0]])
    w = np.array([0.2, 0.3, 0.5])
    r = probe_with_plan(p, pts, nrm, w, shading="vertex")
    e = ex.shade(pts, nrm, MATERIAL, LIGHTS, view_direction=HAND.camera.direction)
    np.testing.assert_allclose(r.total, w @ e, rtol=1e-12)
    rows = dict(r.as_rows())
    assert "vertex 3" in rows and rows["vertex 3"] == "weight w₃ = 0.5"
    assert "E = Σ w·E(vertex)" in rows


def test_rows_and_dict():
    r = hand_probe("blinn-phong", HAND.with_(lights=(LIGHTS[0], LIGHTS[1].with_(enabled=False))))
    rows = r.as_rows()
    assert all(isinstance(a, str) and isinstance(b, str) for a, b in rows)
    table = dict(rows)
    assert table["n·l₁ = cos α₁"].startswith("0.8 ")
    assert table["d₁"] == "5" and table["r₁·v"] == "0.8"
    assert table["(n·h⃗₁)^h"] == "0.9"
    assert table["light 2 (directional)"] == "skipped — switched off"
    assert table["model"].startswith("Blinn-Phong")
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["model"] == "blinn-phong" and d["samples"][0]["lights"][1]["d"] is None
    assert d["total"] == pytest.approx(list(r.total))
    assert ["d₁", "5"] in d["rows"]


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="model"):
        probe_point(HAND, (0, 0, 0), (0, 0, 1), "gouraud")
    with pytest.raises(ValueError, match="point"):
        probe_point(HAND, (0, 0), (0, 0, 1))
    with pytest.raises(ValueError, match="normal"):
        probe_point(HAND, (0, 0, 0), (0, float("nan"), 1))
    with pytest.raises(ValueError, match="scene"):
        probe_point("sphere", (0, 0, 0), (0, 0, 1))
    with pytest.raises(ValueError, match="same length"):
        probe_with_plan(scene_plan(HAND), np.zeros((3, 3)), np.zeros((3, 3)), [1.0])


# --- the probe equals ex.shade, for random scenes -----------------------------------------------

unit = st.floats(0.0, 1.0)
colors = st.tuples(unit, unit, unit)
coordinate = st.floats(-10.0, 10.0)
vectors = st.tuples(coordinate, coordinate, coordinate)
directions = vectors.filter(lambda d: math.hypot(*d) > 1e-3)
point_lights = st.builds(ex.PointLight, position=vectors, color=colors, intensity=st.floats(0.0, 5.0),
                         attenuation=st.tuples(st.floats(0.0, 2.0), st.floats(0.0, 1.0),
                                               st.floats(0.0, 1.0)).filter(lambda c: sum(c) > 0),
                         enabled=st.booleans())
directional_lights = st.builds(ex.DirectionalLight, direction=directions, color=colors,
                               intensity=st.floats(0.0, 5.0), enabled=st.booleans())
materials = st.builds(ex.Material, color=colors, ka=unit, kd=unit, ks=unit,
                      shininess=st.floats(0.0, 1000.0), specular_color=colors, fresnel=st.booleans())


@st.composite
def scenes(draw):
    camera = draw(directions)
    assume(math.hypot(camera[0], camera[2]) > 1e-3)         # view_up (0, 1, 0) not parallel
    return ex.Scene(material=draw(materials),
                    lights=tuple(draw(st.lists(st.one_of(point_lights, directional_lights), max_size=4))),
                    ambient=ex.AmbientLight(color=draw(colors), intensity=draw(st.floats(0.0, 2.0))),
                    camera=ex.Camera(position=camera),
                    viewer=draw(st.sampled_from(ex.core.scene.VIEWERS)),
                    view=ex.ViewOptions(blinn_exponent=draw(st.sampled_from(("same", "matched")))))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=scenes(), point=vectors, normal=vectors, model=st.sampled_from(ex.core.scene.MODELS))
def test_probe_equals_shade(scene, point, normal, model):
    material = scene.material
    if model == "blinn-phong" and scene.view.blinn_exponent == "matched":
        material = material.with_(shininess=ex.matched_blinn_exponent(material.shininess))
    expected = ex.shade(np.array([point]), np.array([normal]), material, scene.lights, model=model,
                        ambient=scene.ambient, **scene.view_kwargs())[0]
    r = probe_point(scene, point, normal, model)
    np.testing.assert_allclose(r.total, expected, rtol=1e-9, atol=1e-12)
    # and the total is the sum of the reported terms
    s = r.sample
    summed = np.asarray(s.E_a) + sum(((np.asarray(t.E_d) + t.E_s) * t.f_att for t in s.lights),
                                     np.zeros(3))
    np.testing.assert_allclose(r.total, summed, rtol=1e-12, atol=1e-15)
    json.dumps(r.to_dict(), allow_nan=False)


# --- the probe of rendered pixels --------------------------------------------------------------

RENDER_SCENE = ex.Scene(
    mesh=ex.MeshSpec("sphere", resolution=12),
    material=ex.Material(ka=0.1, kd=0.6, ks=0.5, shininess=30.0),
    lights=(ex.PointLight(position=(2.0, 2.0, 3.0), attenuation=(1.0, 0.1, 0.02)),
            ex.DirectionalLight(direction=(1.0, -0.5, -1.0), color=(0.4, 0.6, 1.0))),
    camera=ex.Camera(position=(0.0, 0.0, 4.0)), view=ex.ViewOptions(blinn_exponent="matched"))


@pytest.fixture(scope="module")
def frames():
    from explorer.renderer.render import render
    return {(s, m): render(RENDER_SCENE, shading=s, model=m, window_size=(64, 64))
            for s in ("pixel", "vertex", "flat") for m in ex.core.scene.MODELS}


@pytest.mark.parametrize("shading", ["pixel", "vertex", "flat"])
@pytest.mark.parametrize("model", ex.core.scene.MODELS)
def test_probe_equals_rendered_pixel(frames, shading, model):
    frame = frames[shading, model]
    rows, cols = np.nonzero(frame.mask)
    assert rows.size > 500
    picks = np.linspace(0, rows.size - 1, 25).astype(int)
    for row, col in zip(rows[picks], cols[picks], strict=True):
        r = probe(frame, int(row), int(col))
        assert r is not None and r.shading == shading and r.pixel == (row, col)
        assert len(r.samples) == (3 if shading == "vertex" else 1)
        assert r.triangle == frame.ids[row, col]
        np.testing.assert_allclose(r.total, frame.rgb[row, col], rtol=1e-9, atol=1e-12)


def test_probe_of_the_highlight_pixel(frames):
    frame = frames["pixel", "phong"]
    row, col = np.unravel_index(np.argmax(frame.rgb.sum(axis=-1)), frame.mask.shape)
    r = probe(frame, int(row), int(col))
    s = r.sample
    # the samples are surface points with unit normals; the terms add up to the pixel
    assert np.linalg.norm(s.normal) == pytest.approx(1.0)
    assert max(t.r_dot_v for t in s.lights) > 0.95              # near the mirror direction
    expected = ex.shade(np.array([s.point]), np.array([s.normal]), RENDER_SCENE.material,
                        RENDER_SCENE.lights, eye=RENDER_SCENE.camera.position)[0]
    np.testing.assert_allclose(frame.rgb[row, col], expected, rtol=1e-9)


def test_probe_background_and_bad_pixel(frames):
    frame = frames["pixel", "phong"]
    assert not frame.mask[0, 0]
    assert probe(frame, 0, 0) is None
    with pytest.raises(ValueError, match="row"):
        probe(frame, 64, 0)
    with pytest.raises(ValueError, match="col"):
        probe(frame, 0, -1)


def test_scene_plan_matches_the_renderer():
    from explorer.renderer.render import effective_material
    for model in ex.core.scene.MODELS:
        assert scene_plan(RENDER_SCENE, model).material == effective_material(RENDER_SCENE, model)
