"""W(α) per channel: with Fresnel and a tinted C_s, F = F0 + (1 − F0)(1 − cos α)^5 for each channel
with F0 = k_s·C_s (Real-Time Rendering, 4th ed., eq. 9.16) — a metal's tint fades to white at
grazing light.  The oracle is Schlick's formula written here per channel; the core computes it as
C_s·W(α) + (1 − C_s)·(1 − cos α)^5 (two terms, so that its weights never depend on C_s).  A white
C_s keeps the single W(α) term, and so today's images (tests/imagehashes.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import explorer as ex
from explorer.core.evaluate import term_colors, term_labels, weight_key
from explorer.core.shading import fresnel, fresnel_rgb
from explorer.insight.formula import formula_lines
from explorer.insight.lobe import lobe_curves
from explorer.insight.probe import probe_with_plan

GOLD = (1.0, 0.78, 0.34)
NO_AMBIENT = ex.AmbientLight(intensity=0.0)


def schlick_rgb(ks, color, cos_alpha):
    f0 = ks * np.asarray(color, dtype=np.float64)
    grazing = (1.0 - np.clip(np.asarray(cos_alpha, dtype=np.float64), 0.0, 1.0)) ** 5
    return f0 + (1.0 - f0) * grazing[..., None]


def _mirror_highlight(alpha_deg, material, model="phong"):
    """E_s at a point of a plane lit at incidence α and seen from the mirror direction (cos β = 1)."""
    a = math.radians(alpha_deg)
    l = np.array([math.sin(a), 0.0, math.cos(a)])
    v = np.array([-math.sin(a), 0.0, math.cos(a)])
    light = ex.DirectionalLight(direction=tuple(-l))
    return ex.shade(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), material, light,
                    view_direction=tuple(-v), model=model, ambient=NO_AMBIENT)[0]


@pytest.mark.parametrize("model", ["phong", "blinn-phong", "phong-fresnel"])
def test_a_gold_highlight_at_87_degrees_is_near_white(model):
    gold = ex.Material(ka=0.0, kd=0.0, ks=1.0, shininess=50.0, specular_color=GOLD, fresnel=True)
    e = _mirror_highlight(87.0, gold, model)
    assert e[2] / e[0] >= 0.8 and e[1] / e[0] >= 0.9
    np.testing.assert_allclose(e, schlick_rgb(1.0, GOLD, math.cos(math.radians(87.0))), rtol=1e-12)
    head_on = _mirror_highlight(0.0, gold, model)
    np.testing.assert_allclose(head_on, GOLD, rtol=1e-12)                   # F = F0 = k_s·C_s
    if model != "phong-fresnel":                                            # that model is W(α) always
        without = _mirror_highlight(87.0, gold.with_(fresnel=False), model)
        assert without[2] / without[0] == pytest.approx(0.34)               # the constant k_s keeps the tint


def test_hard_cases_of_the_rgb_form():
    cos = np.array([1.0, 0.5, 0.0, -0.3, 1.2])                              # incl. behind and > 1
    f = fresnel_rgb(0.9, GOLD, cos)
    np.testing.assert_allclose(f, schlick_rgb(0.9, GOLD, cos), rtol=1e-14)
    np.testing.assert_array_equal(f[2], [1.0, 1.0, 1.0])                    # grazing: all of it
    np.testing.assert_array_equal(f[3], [1.0, 1.0, 1.0])                    # clamped like W(α)
    np.testing.assert_allclose(f[4], 0.9 * np.array(GOLD), rtol=1e-15)
    # C_s = 0: F0 = 0, still (1 − cos α)^5 at grazing — W(α) reflects even without a highlight colour
    black = ex.Material(ka=0.0, kd=0.0, ks=0.5, shininess=20.0, specular_color=(0.0, 0.0, 0.0), fresnel=True)
    e = _mirror_highlight(80.0, black)
    np.testing.assert_allclose(e, [(1 - math.cos(math.radians(80.0))) ** 5] * 3, rtol=1e-12)
    assert ex.plan(black, [ex.DirectionalLight()], eye=(0, 0, 5)).specular
    assert not ex.plan(black.with_(fresnel=False), [ex.DirectionalLight()], eye=(0, 0, 5)).specular
    # the light behind the surface: no E_s in any channel
    assert np.all(_mirror_highlight(95.0, black.with_(specular_color=GOLD)) == 0.0)


@settings(max_examples=200, deadline=None)
@given(st.floats(0, 1), st.tuples(*[st.floats(0, 1)] * 3), st.floats(0, 1), st.floats(0, 1))
def test_each_channel_lies_between_f0_and_1_and_grows_towards_grazing(ks, color, c1, c2):
    lo, hi = sorted((c1, c2))
    f_hi_cos, f_lo_cos = fresnel_rgb(ks, color, np.array([hi, lo]))
    f0 = ks * np.asarray(color)
    assert np.all(f_hi_cos >= f0 - 1e-12) and np.all(f_lo_cos <= 1.0 + 1e-12)
    assert np.all(f_lo_cos >= f_hi_cos - 1e-12)                             # smaller cos α: more
    np.testing.assert_allclose(f_hi_cos, schlick_rgb(ks, color, hi), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(st.floats(0, 1), st.floats(0, 1))
def test_a_white_c_s_is_the_one_w_of_k_s_exactly(ks, c):
    white = fresnel_rgb(ks, (1.0, 1.0, 1.0), np.array([c]))[0]
    assert np.all(white == fresnel(ks, np.array([c]))[0])
    plan = ex.plan(ex.Material(ks=ks, fresnel=True), [ex.DirectionalLight()], eye=(0, 0, 5))
    assert not plan.fresnel_per_channel
    assert [t for t, _ in term_labels(plan)].count("E_s") == (1 if plan.specular else 0)


def _plan(color, fresnel_on=True):
    material = ex.Material(ks=0.6, specular_color=color, fresnel=fresnel_on)
    return ex.plan(material, [ex.PointLight((2, 2, 5)), ex.DirectionalLight()], eye=(0, 0, 5))


def test_the_weights_depend_on_whether_c_s_is_tinted_not_on_the_tint():
    gold, copper, white = _plan(GOLD), _plan((0.95, 0.64, 0.54)), _plan((1.0, 1.0, 1.0))
    assert gold.fresnel_per_channel and copper.fresnel_per_channel and not white.fresnel_per_channel
    assert weight_key([gold]) == weight_key([copper]) != weight_key([white])
    assert weight_key([_plan(GOLD, False)]) == weight_key([_plan((1.0, 1.0, 1.0), False)])
    labels = term_labels(gold)
    assert labels.count(("E_s", 0)) == 2 and labels.count(("E_s", 1)) == 2
    assert term_colors(gold).shape == (len(labels), 3) and term_colors(white).shape == (len(labels) - 2, 3)
    # the second E_s row's colour is I·(1 − C_s): zero where C_s = 1
    np.testing.assert_allclose(term_colors(gold)[labels.index(("E_s", 0)) + 1], 1 - np.array(GOLD))


def test_a_rendered_gold_sphere_is_its_weights_times_its_colours():
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", 32), lights=(ex.PointLight((-3, 0.5, -3)),),
                     material=ex.Material(ka=0.0, kd=0.0, ks=0.9, shininess=30.0, specular_color=GOLD,
                                          fresnel=True))
    frame = ex.render(scene, window_size=(48, 48))
    w, c = frame.term_weights()
    np.testing.assert_allclose(np.einsum("thw,tc->hwc", w, c), frame.rgb, atol=1e-6)
    covered = frame.rgb[frame.mask]
    bright = covered[covered.sum(axis=1) > 0.05 * covered.sum(axis=1).max()]
    assert (bright[:, 2] / bright[:, 0]).max() > 0.5                       # the rim, whitened


def test_probe_formula_and_lobe_say_it_per_channel():
    material = ex.Material(ka=0.0, kd=0.0, ks=0.9, shininess=30.0, specular_color=GOLD, fresnel=True)
    a = math.radians(80.0)
    light = ex.DirectionalLight(direction=(-math.sin(a), 0.0, -math.cos(a)))
    plan = ex.plan(material, [light], eye=(-5 * math.sin(a), 0.0, 5 * math.cos(a)))
    result = probe_with_plan(plan, np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), [1.0], shading="point")
    rows = dict(result.as_rows())
    [(label, value)] = [(k, v) for k, v in rows.items() if k.startswith("F(α")]
    assert "F0 = k_s·C_s" in label
    expected = schlick_rgb(0.9, GOLD, math.cos(a))
    assert [float(x) for x in value.strip("()").split(",")] == pytest.approx(expected.tolist(), rel=1e-3)
    np.testing.assert_allclose(result.sample.lights[0].E_s, expected, rtol=1e-9)
    text = "\n".join(formula_lines(plan, probe_result=result))
    assert r"F_0 = k_s\,C_s" in text and "per channel" in text
    curves = lobe_curves(material, 80.0, models=("phong",))
    assert curves.lobes[0].weight_rgb == pytest.approx(tuple(expected), rel=1e-12)


def test_lessons_3_11_and_15_say_it():
    import re

    from explorer.lessons import load_lessons

    course = load_lessons()

    def text(lesson_id):
        lesson = course.get(lesson_id)
        return re.sub(r"\s+", " ", "\n".join([lesson.intro, *(s.text for s in lesson.steps),
                                              *(t.text for t in lesson.tasks)]))

    gold = _mirror_highlight(87.0, ex.Material(ka=0.0, kd=0.0, ks=1.0, specular_color=GOLD, fresnel=True))
    assert round(gold[2] / gold[0], 2) == 0.84
    assert "blue/red 0.84 instead of 0.34" in text("15-brdf-cos")
    assert "the visible Fresnel effect of a metal is its tint fading to white" in text("15-brdf-cos")
    assert "$F_0 = k_s·C_s$ per channel" in text("11-fresnel")
    assert "$k_s·C_s$ is the reflectance $F_0$ of each channel" in text("03-specular")
