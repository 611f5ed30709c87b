"""Property-based tests (hypothesis): random scenes plus the hard edges, several thousand cases.

Two kinds of scene: :func:`scenes` (anything valid: tiny, huge and subnormal numbers) and
:func:`hard_scenes`, in which every example holds every edge of the model on purpose and exactly
(:data:`EDGES`: n·l = 0 and ±2^-q, d = 0 and d → 0, the eye at the point, |l + v| → 0, mirror
rows at r·v = n·h⃗ = 1, r·v = 0, zero, subnormal and huge normals; h from 0 to 10⁶).  Values are
compared with an independent float64 evaluation written in tests/helpers/numerics.py
(:class:`Reference`); the scenes are made in tests/helpers/strategies.py.

- every scene, edges included, gives finite, non-negative numbers without a warning, and the
  lecture's value; each guard of explorer/core/shading.py gives its defined value on its edge;
- a highlight never exceeds I·C_s·k_s (cos β clamped to <= 1), to the last bit;
- the lecture's consistency rule as physics: with k_a + k_d + k_s <= 1 no surface reflects more
  than it receives, E <= I_a·k_a + Σ_i I_i·(k_d + k_s) per channel;
- moving the whole scene (by up to 2²⁰, float64 and float32) does not change the picture, on the
  hard scenes with no row left out; float32 input is evaluated exactly in float64;
- diffuse light does not depend on the specular model; the terms add up, each being its term of
  the reference; what the plan skips contributes exactly 0;
- any number of points (0, 1, many), float32 as well as float64.

With every guard of the five that issue 17 found unguarded by this file broken in turn (the n·l > 0
gate removed or made >= 0, the clamp of cos β dropped, the |l + v| threshold 0, the eye-at-point
guard removed), several of these properties fail.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from helpers.numerics import MODEL_MEANINGS, Reference, strict
from helpers.strategies import (
    HARD,
    MANY,
    ON_GRID,
    SOME,
    attenuation,
    colors,
    direction,
    directional_lights,
    hard_scenes,
    hard_shininess,
    point_lights,
    scenes,
    shininess,
    unit,
)
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import explorer as ex
from explorer.core.integrated import shade_columns
from explorer.core.models import MODELS  # every registered reflection model

pytestmark = pytest.mark.slow          # hypothesis properties with many examples


# --- finite, non-negative, quiet, and the lecture's values ------------------------------------

@MANY
@given(scenes())
def test_any_scene_gives_finite_non_negative_numbers_without_warnings(scene):
    points, normals, mat, lights, viewer, model, amb = scene
    with strict():
        rgb = ex.shade(points, normals, mat, lights, **viewer, model=model, ambient=amb)
    assert rgb.shape == (len(points), 3) and rgb.dtype == np.float64
    assert np.isfinite(rgb).all() and (rgb >= 0).all()
    # never below the ambient term, which every point receives
    e_a = amb.intensity * np.asarray(amb.color) * np.asarray(mat.color) * mat.ka
    assert (rgb >= e_a * (1 - 1e-15)).all()
    # and the value of the lecture's formulas (an independent evaluation: tests/helpers/numerics.py)
    Reference(points, normals, mat, lights, **viewer, model=model, ambient=amb).check(rgb)


@SOME
@given(scenes(n_max=12))
def test_float32_input_is_accepted_and_quiet(scene):
    points, normals, mat, lights, viewer, model, amb = scene
    with np.errstate(under="ignore"):                         # float32 flushes 1e-200 to 0: fine
        points32 = points.astype(np.float32)
        normals32 = np.clip(normals, -1e38, 1e38).astype(np.float32)
    with strict():
        rgb = ex.shade(points32, normals32, mat, lights, **viewer, model=model, ambient=amb)
    assert rgb.dtype == np.float64 and np.isfinite(rgb).all() and (rgb >= 0).all()


# --- the guards: every edge, in every scene, has its defined value --------------------------------

@HARD
@given(hard_scenes())
def test_hard_scenes_give_the_lectures_values(scene):
    """Every row — the edges of EDGES included, none left out — is finite, quiet, >= E_a and
    within the independent evaluation's interval (exactly 0 where that is certain)."""
    rgb = scene.shade()
    assert np.isfinite(rgb).all() and (rgb >= 0).all()
    scene.reference().check(rgb)


def _only(scene, light, **material):
    """``scene`` lit by ``light`` alone, with the material's coefficients changed."""
    return scene.shade(lights=[light], material=scene.material.with_(**material))


@HARD
@given(hard_scenes())
def test_the_edges_get_their_defined_values(scene):
    """The guards of explorer/core/shading.py, row by row, for light 0 (on, with a colour):

    - n·l = 0 exactly (terminator rows): no E_d and no E_s, although r·v or n·h⃗ may be > 0;
    - a zero normal: ambient only, whatever the lights;
    - the viewer exactly at the point: no E_s (E_d does not need v);
    - a point light exactly at the point (d = 0): it adds nothing there;
    - Blinn with |l + v| <= 1e-6 (light opposite the viewer): no E_s, though n·l > 0 and n·h⃗ > 0;
    - n·l of either sign but tiny: E_s = 0 behind, and in front the highlight is what r·v gives.
    """
    light0, kinds = scene.lights[0], np.array(scene.kinds)
    amb, mat = scene.ambient, scene.material
    e_a = amb.intensity * np.asarray(amb.color) * np.asarray(mat.color) * mat.ka
    lit = _only(scene, light0)
    spec = _only(scene, light0, ka=0.0, kd=0.0, ks=max(mat.ks, 0.25))
    assert (scene.shade()[kinds == "zero normal"] == e_a).all()
    assert (lit[kinds == "terminator"] == e_a).all()
    assert (spec[kinds == "terminator"] == 0).all()
    if "eye" in scene.viewer:
        assert (spec[(scene.points == scene.viewer["eye"]).all(axis=1)] == 0).all()
    if light0.kind == "point":
        at_light = (scene.points == light0.position).all(axis=1)
        assert (lit[at_light] == e_a).all()
    if MODEL_MEANINGS[scene.model][0] == "n·h":
        v = (np.asarray(scene.viewer["eye"]) - scene.points if "eye" in scene.viewer
             else np.broadcast_to(-np.asarray(scene.viewer["view_direction"]), scene.points.shape))
        l = (np.asarray(light0.position) - scene.points if light0.kind == "point"
             else np.broadcast_to(light0.to_light, scene.points.shape))
        with np.errstate(invalid="ignore"):
            s = (l / np.linalg.norm(l, axis=1, keepdims=True) + v / np.linalg.norm(v, axis=1, keepdims=True))
        opposite = np.linalg.norm(s, axis=1) < 0.5e-6                 # NaN (l or v undefined): False
        assert (spec[opposite] == 0).all()
    tiny = kinds == "terminator ± tiny"
    behind = tiny & (np.einsum("ij,ij->i", scene.normals,
                               np.asarray(light0.position) - scene.points if light0.kind == "point"
                               else np.broadcast_to(light0.to_light, scene.points.shape)) < 0)
    assert (spec[behind] == 0).all()
    scene.reference(lights=[light0], material=mat.with_(ka=0.0, kd=0.0, ks=max(mat.ks, 0.25))).check(spec)


@HARD
@given(hard_scenes(), st.sampled_from([1e4, 1e5, 1e6]) | st.floats(1e3, 1e6), unit.filter(lambda k: k > 0))
def test_a_highlight_never_exceeds_its_colour(scene, h, ks):
    """E_s = I·C_s·k_s·(cos β)^h <= I·C_s·k_s exactly: cos β is clamped to <= 1 before the power,
    so the rounding that puts r·v or n·h⃗ at 1 + 2⁻⁵² on the mirror rows (n ∝ l + v) cannot give
    (1 + 2⁻⁵²)^h.  With one white light of intensity 1, C_s = 1 and no attenuation, E = k_s·lobe
    must be <= k_s with no tolerance at all; on the mirror rows it is the full k_s (to 1e-6).
    A model with W(α) in place of k_s has the weight k_s <= W(α) <= 1: there E <= I·C_s = 1."""
    light = scene.lights[0].with_(color=(1.0, 1.0, 1.0), intensity=1.0)
    if light.kind == "point":
        light = light.with_(attenuation=(1.0, 0.0, 0.0))
    mat = ex.Material(color=(1, 1, 1), ka=0.0, kd=0.0, ks=ks, shininess=h, specular_color=(1, 1, 1))
    rgb = scene.shade(lights=[light], material=mat)
    bound = 1.0 if MODEL_MEANINGS[scene.model][1] else ks
    assert (rgb <= bound).all(), rgb.max() - bound
    mirror = np.array(scene.kinds) == "mirror"
    assert (rgb[mirror] >= ks * (1 - 1e-6)).all()


@HARD
@given(hard_scenes())
def test_float32_hard_scenes_give_the_values_of_their_float32_numbers(scene):
    """float32 input is widened, never computed in: on the hard scenes (edges included) the result
    is bit for bit that of the same numbers in float64, and the lecture's value for them."""
    with np.errstate(under="ignore", over="ignore"):          # 5e-324 → 0, 1e300 → clipped: new numbers
        points32 = scene.points.astype(np.float32)
        normals32 = np.clip(scene.normals, -1e38, 1e38).astype(np.float32)
    rgb32 = scene.shade(points32, normals32)
    assert (rgb32 == scene.shade(points32.astype(np.float64), normals32.astype(np.float64))).all()
    scene.reference(points32.astype(np.float64), normals32.astype(np.float64)).check(rgb32)


# --- the consistency rule as physics ----------------------------------------------------------

consistent_materials = st.builds(ex.Material, color=colors, ka=unit, kd=unit, ks=unit,
                                 shininess=hard_shininess, specular_color=colors,
                                 fresnel=st.just(False)).filter(
    lambda m: m.ka + m.kd + m.ks <= 1.0)


@HARD
@given(hard_scenes(materials=consistent_materials), st.floats(0.0, 1.0),
       st.lists(unit, min_size=3, max_size=3))
def test_no_surface_reflects_more_than_it_receives(scene, i_a, intensities):
    """E <= I_a·k_a + Σ_i I_i·(k_d + k_s) per channel (colours <= 1, f_att <= 1, Fresnel off).

    E_a = I_a·C_d·k_a <= I_a·k_a; E_d = I·C_d·k_d·cos α <= I·k_d; E_s = I·C_s·k_s·c^h <= I·k_s
    since c is clamped to <= 1.  With one light of intensity <= 1 this is the lecture's rule:
    k_a + k_d + k_s <= 1 keeps E <= 1 — no overflow.  The scene's lights become white, of
    intensity <= 1 and c1 >= 1, where they were: its mirror, terminator and opposite rows were
    built from these very lights.  A model with W(α) in place of k_s has k_s <= W(α) <= 1, so
    there the bound has 1 for k_s and the rule does not hold (near grazing light W → 1).
    """
    lights = []
    for lt, i in zip(scene.lights, intensities, strict=False):
        lt = lt.with_(color=(1.0, 1.0, 1.0), intensity=i)
        if lt.kind == "point":
            c1, c2, c3 = lt.attenuation
            lt = lt.with_(attenuation=(max(c1, 1.0), c2, c3))
        lights.append(lt)
    amb = ex.AmbientLight(intensity=i_a)
    mat = scene.material
    rgb = scene.shade(lights=lights, ambient=amb)
    w_alpha = MODEL_MEANINGS[scene.model][1]
    weight = 1.0 if w_alpha else mat.ks
    bound = i_a * mat.ka + sum(lt.intensity for lt in lights if lt.enabled) * (mat.kd + weight)
    assert (rgb <= bound * (1 + 1e-12) + 1e-300).all()
    one = scene.shade(lights=lights[:1], ambient=amb)
    if not w_alpha:
        assert (one <= 1.0 + 1e-12).all()
    scene.reference(lights=lights, ambient=amb).check(rgb)


@SOME
@given(st.floats(0, 0.45), st.floats(0, 0.45), st.sampled_from(MODELS), shininess)
def test_the_bound_is_reached_where_light_viewer_and_normal_line_up(kd, ks, model, h):
    # l = v = n: cos α = 1, r·v = n·h = 1 → E = k_a + k_d + k_s exactly the bound
    mat = ex.Material(color=(1, 1, 1), ka=0.1, kd=kd, ks=ks, shininess=h)
    rgb = ex.shade(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), mat,
                   [ex.DirectionalLight(direction=(0, 0, -1))], view_direction=(0, 0, -1), model=model)
    np.testing.assert_allclose(rgb, [[0.1 + kd + ks] * 3], rtol=1e-14, atol=1e-15)


# --- translation invariance ---------------------------------------------------------------------

shell = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda d: math.hypot(*d) > 0.1)
translations = st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6), st.floats(-1e6, 1e6))


def _far_from_edges(points, normals, lights, viewer, model, shininess, margin):
    """Rows away from the model's own steps, which a rounding of the input may cross: the
    terminator (no highlight for n·l <= 0), the lobe's edge c = 0 when h < 1 (a step for h = 0,
    an infinite slope for 0 < h < 1) and Blinn's undefined h (|l + v| <= 1e-6)."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    if "eye" in viewer:
        v = np.asarray(viewer["eye"]) - points
        v /= np.linalg.norm(v, axis=1, keepdims=True)
    else:
        v = np.broadcast_to(-np.asarray(viewer["view_direction"]) / np.linalg.norm(viewer["view_direction"]),
                            points.shape)
    keep = np.ones(len(points), dtype=bool)
    for lt in lights:
        l = (np.asarray(lt.position) - points if lt.kind == "point"
             else np.broadcast_to(lt.to_light, points.shape))
        l = l / np.linalg.norm(l, axis=1, keepdims=True)
        n_dot_l = np.sum(n * l, axis=1)
        keep &= np.abs(n_dot_l) > margin
        if MODEL_MEANINGS[model][0] == "n·h":
            s = np.linalg.norm(l + v, axis=1)
            keep &= s > 1e-3
            c = np.sum(n * (l + v), axis=1) / np.maximum(s, 1e-3)
        else:
            c = np.sum((2 * n * n_dot_l[:, None] - l) * v, axis=1)
        if shininess < 1:
            keep &= np.abs(c) > 1e-3
    return keep


@st.composite
def unit_scenes(draw, n_max: int = 30):
    """Points in [−1, 1]³ off any grid, lights and eye at distance >= 2 (so d >= 0.27), h <= 10⁴.

    These scenes test the rounding of p + t and of float32 *off* the grid, where it changes the
    numbers; rows within a rounding of a step of the model are left out (_far_from_edges), since
    there the moved scene is a different scene.  The steps themselves are met exactly, with no
    row left out, by the hard scenes (test_translating_a_hard_scene_…, test_float32_hard_scenes_…)."""
    n = draw(st.integers(1, n_max))
    points = draw(hnp.arrays(np.float64, (n, 3), elements=st.floats(-1, 1)))
    normals = draw(hnp.arrays(np.float64, (n, 3), elements=st.floats(-1, 1)))
    normals[np.linalg.norm(normals, axis=1) < 1e-3] = (0.0, 0.0, 1.0)   # zero normals are tested elsewhere

    def far(radius):
        return shell.map(lambda d: tuple(radius * np.asarray(d) / math.hypot(*d)))

    mat = draw(st.builds(ex.Material, color=colors, ka=unit, kd=unit, ks=unit,
                         shininess=st.floats(0, 1e4) | st.sampled_from([0.0, 1.0, 1000.0, 1e4]),
                         specular_color=colors, fresnel=st.booleans(), brdf_cos=st.booleans()))
    point = st.builds(ex.PointLight, position=far(draw(st.floats(2, 5))), color=colors,
                      intensity=st.floats(0, 2), attenuation=attenuation.filter(lambda c: c[0] >= 0.1))
    directional = st.builds(ex.DirectionalLight, direction=shell, color=colors, intensity=st.floats(0, 2))
    lights = draw(st.lists(point | directional, min_size=1, max_size=3))
    viewer = draw(st.builds(lambda e: {"eye": e}, far(draw(st.floats(3, 6))))
                  | st.builds(lambda d: {"view_direction": d}, shell))
    return points, normals, mat, lights, viewer, draw(st.sampled_from(MODELS))


def _relative_error(a, b):
    return (np.abs(a - b) / np.maximum(1.0, np.abs(b))).max(initial=0.0)


@MANY
@given(unit_scenes(), translations)
def test_translating_the_whole_scene_changes_nothing(scene, t):
    points, normals, mat, lights, viewer, model = scene
    keep = _far_from_edges(points, normals, lights, viewer, model, mat.shininess, 1e-6)
    base = ex.shade(points, normals, mat, lights, **viewer, model=model)
    moved_lights = [lt.with_(position=tuple(np.add(lt.position, t))) if lt.kind == "point" else lt
                    for lt in lights]
    moved_viewer = {"eye": tuple(np.add(viewer["eye"], t))} if "eye" in viewer else viewer
    moved = ex.shade(points + t, normals, mat, moved_lights, **moved_viewer, model=model)
    assert _relative_error(moved[keep], base[keep]) <= 1e-4


@MANY
@given(unit_scenes())
def test_float32_inputs_agree_with_float64_at_unit_scale(scene):
    """Within 1e-5 for h <= 50 (input rounding, amplified by h: see test_hard_cases)."""
    points, normals, mat, lights, viewer, model = scene
    mat = mat.with_(shininess=min(mat.shininess, 50.0))
    keep = _far_from_edges(points, normals, lights, viewer, model, mat.shininess, 1e-5)
    rgb64 = ex.shade(points, normals, mat, lights, **viewer, model=model)
    rgb32 = ex.shade(points.astype(np.float32), normals.astype(np.float32), mat, lights, **viewer,
                     model=model)
    assert _relative_error(rgb32[keep], rgb64[keep]) <= 1e-5




# --- translation and float32 on the hard scenes: no row left out -------------------------------

whole_translations = st.tuples(*[st.integers(-2**20, 2**20) | st.sampled_from([10**6, -10**6])] * 3).map(
    lambda t: tuple(float(c) for c in t))


def _moved_scene(scene, t):
    lights = [lt.with_(position=tuple(np.add(lt.position, t))) if lt.kind == "point" else lt
              for lt in scene.lights]
    viewer = {"eye": tuple(np.add(scene.viewer["eye"], t))} if "eye" in scene.viewer else scene.viewer
    return lights, viewer


def _exactly_moved(moved, points, t):
    """Rows whose moved coordinates are exactly ``points + t`` (the same scene, moved)."""
    return (np.asarray(moved, dtype=np.float64) - t == points).all(axis=1)


@HARD
@given(hard_scenes(), whole_translations)
def test_translating_a_hard_scene_by_a_million_changes_nothing(scene, t):
    """All of it — terminator, d = 0, eye at the point, opposite light, zero and subnormal
    normals, h up to 10⁶ — moved by up to ±2²⁰ (> 10⁶).  On the 1/16 grid (and 2⁻³² near the
    lights) p + t is exact, so the moved scene is the same scene: every such row must agree
    within 1e-4 relative (in fact bit for bit, as the core works from L − p and E − p), and
    every row must have the lecture's value for the numbers it was given."""
    lights, viewer = _moved_scene(scene, t)
    for lt, old in zip(lights, scene.lights, strict=True):
        assert lt.kind == "directional" or np.subtract(lt.position, t).tolist() == list(old.position)
    if "eye" in viewer:
        assert np.subtract(viewer["eye"], t).tolist() == list(scene.viewer["eye"])
    moved_points = scene.points + t
    same = _exactly_moved(moved_points, scene.points, t)
    on_grid = np.isin(scene.kinds, ON_GRID)
    assert same[on_grid].all()                                # the premise: the grid rows move exactly
    base = scene.shade()
    moved = scene.shade(moved_points, lights=lights, **viewer)
    assert _relative_error(moved[same], base[same]) <= 1e-4
    scene.reference(moved_points, lights=lights, **viewer).check(moved)


@HARD
@given(hard_scenes(), st.tuples(*[st.integers(-2**19 + 8, 2**19 - 8)] * 3).map(
    lambda t: tuple(map(float, t))))
def test_translating_a_float32_hard_scene_changes_nothing(scene, t):
    """float32 points near 5·10⁵ (spacing 2⁻⁵ there): the grid rows are representable at both
    places, so the core must add no float32 error of its own there; every row, representable or
    not, gets the lecture's value for its float32 numbers."""
    lights, viewer = _moved_scene(scene, t)
    with np.errstate(under="ignore", over="ignore"):
        normals32 = np.clip(scene.normals, -1e38, 1e38).astype(np.float32)
        points32 = scene.points.astype(np.float32)
        moved32 = (scene.points + t).astype(np.float32)
    same = _exactly_moved(moved32, points32.astype(np.float64), t)
    assert same[np.isin(scene.kinds, ON_GRID) & ~np.isin(scene.kinds, ["near light"])].all()
    base = scene.shade(points32, normals32)
    moved = scene.shade(moved32, normals32, lights=lights, **viewer)
    assert _relative_error(moved[same], base[same]) <= 1e-4
    scene.reference(moved32.astype(np.float64), normals32.astype(np.float64), lights=lights,
                    **viewer).check(moved)


# --- the terms: model independence, superposition, plan consistency ----------------------------

@HARD
@given(hard_scenes())
def test_diffuse_and_ambient_do_not_depend_on_the_model(scene):
    """Without E_s, Phong and Blinn-Phong give the same numbers — and those are E_a + Σ E_d of
    the independent evaluation (which has no model in it), edges included."""
    no_spec = scene.material.with_(ks=0.0, fresnel=False)
    phong = scene.shade(material=no_spec, model="phong")
    blinn = scene.shade(material=no_spec, model="blinn-phong")
    assert (phong == blinn).all()
    scene.reference(material=no_spec, model="phong").check(phong, "ambient+diffuse")


@HARD
@given(hard_scenes())
def test_the_terms_add_up(scene):
    """E(k_a, k_d, k_s) = E(k_a, k_d, 0) + E(0, 0, k_s), and each part is its own term of the
    independent evaluation: E(k_a, k_d, 0) is E_a + Σ E_d, E(0, 0, k_s) is Σ E_s — skipping E_s
    removes exactly E_s, and k_a = k_d = 0 leaves exactly E_s."""
    mat = scene.material
    full = scene.shade()
    # k_s = 0 turns E_s off — unless W(α) is in its place (a W(α) model, or Fresnel weighting E_d
    # by 1 − W(α) in the BRDF·cos form): then no material does (even C_s = 0 has F0 = 0 and
    # reflects (1 − cos α)^5 at grazing light), so the plan is told to skip every E_s
    w_alpha = MODEL_MEANINGS[scene.model][1] or (mat.brdf_cos and mat.fresnel)
    if w_alpha:
        p = ex.plan(mat, scene.lights, model=scene.model, ambient=scene.ambient, **scene.viewer)
        skip = replace(p, specular=False, lights=tuple(replace(lp, specular=False) for lp in p.lights))
        cols = (tuple(np.ascontiguousarray(scene.points.T)), tuple(np.ascontiguousarray(scene.normals.T)))
        with strict():
            without_spec = shade_columns(skip, *cols)
    else:
        without_spec = scene.shade(material=mat.with_(ks=0.0, fresnel=False))
    only_spec = scene.shade(material=mat.with_(ka=0.0, kd=0.0))
    np.testing.assert_allclose(full, without_spec + only_spec, rtol=1e-12, atol=1e-300)
    ref = scene.reference()
    ref.check(full)
    ref.check(without_spec, "ambient+diffuse")
    ref.check(only_spec, "specular")


@MANY
@given(scenes(), st.lists(point_lights | directional_lights, max_size=3))
def test_lights_that_are_off_or_dark_are_no_lights(scene, extra):
    points, normals, mat, lights, viewer, model, amb = scene
    assume(len(lights) + len(extra) <= ex.core.lights.MAX_LIGHTS)
    dark = [lt.with_(intensity=0.0) if i % 2 else lt.with_(enabled=False) for i, lt in enumerate(extra)]
    rgb = ex.shade(points, normals, mat, lights, **viewer, model=model, ambient=amb)
    with_dark = ex.shade(points, normals, mat, dark[:1] + lights + dark[1:], **viewer, model=model,
                         ambient=amb)
    assert (rgb == with_dark).all()


@MANY
@given(scenes(), st.lists(directional_lights, min_size=1, max_size=4), direction)
def test_constant_halfway_equals_per_point_halfway(scene, lights, view_direction):
    points, normals, mat, _, _, _, amb = scene
    mat = mat.with_(ks=max(mat.ks, 0.05),
                    specular_color=mat.specular_color if any(mat.specular_color) else (1, 1, 1))
    p = ex.plan(mat, lights, view_direction=view_direction, model="blinn-phong", ambient=amb)
    assume(p.halfway_constant)
    forced = replace(p, halfway_constant=False, lights=tuple(
        replace(lp, halfway="per point") if lp.specular else lp for lp in p.lights))
    cols = tuple(np.ascontiguousarray(points.T)), tuple(np.ascontiguousarray(normals.T))
    with strict():
        a, b = shade_columns(p, *cols), shade_columns(forced, *cols)
    # away from the lobe's edges, where the two round differently and a step (h = 0, or the
    # guards n·l > 0, |l + v| > 1e-6) may fall either way: |n·l|, |n·h| > 1e-6, |l + v| > 1e-3
    v = np.asarray(p.view_vector)
    assume(all(np.linalg.norm(np.add(lt.to_light, v)) > 1e-3 for lt in lights))
    big = np.abs(normals).max(axis=1, keepdims=True, initial=0.0)
    scaled = np.divide(normals, big, out=np.zeros_like(normals), where=big > 0)   # no over/underflow
    n = scaled / np.maximum(np.linalg.norm(scaled, axis=1, keepdims=True), 1e-300)
    keep = np.ones(len(points), dtype=bool)
    for lt in lights:
        h = np.add(lt.to_light, v) / np.linalg.norm(np.add(lt.to_light, v))
        keep &= (np.abs(n @ np.asarray(lt.to_light)) > 1e-6) & (np.abs(n @ h) > 1e-6)
    # The two formulas for n·h differ by roundings: |l + v|² = 2 + 2 l·v per point cancels as
    # l → −v (relative error ≈ 2ε/|l + v|²), and c^h amplifies any error of c h-fold.  For
    # h <= 1000 and |l + v| >= 0.5 that stays below 1e-12.
    worst = min(float(np.linalg.norm(np.add(lt.to_light, v))) for lt in lights)
    tol = max(1e-12, 4 * max(1.0, mat.shininess) * 2.2e-16 / worst**2)
    np.testing.assert_allclose(a[keep], b[keep], rtol=tol, atol=tol)


# --- shapes and dtypes --------------------------------------------------------------------------

@SOME
@given(st.sampled_from([0, 1, 2, 3, 8191, 8192, 8193, 20000]), st.sampled_from([np.float32, np.float64]),
       st.sampled_from(MODELS))
def test_any_number_of_points(n, dtype, model):
    rng = np.random.default_rng(n)
    points, normals = rng.uniform(-1, 1, (n, 3)).astype(dtype), rng.normal(size=(n, 3)).astype(dtype)
    lights = [ex.PointLight(position=(2, 2, 2), attenuation=(1, 0.1, 0.01)), ex.DirectionalLight()]
    rgb = ex.shade(points, normals, ex.Material(), lights, eye=(0, 0, 4), model=model)
    assert rgb.shape == (n, 3) and rgb.dtype == np.float64 and rgb.flags.c_contiguous
    # each point's value does not depend on its neighbours (blocks are independent)
    if n > 2:
        i = rng.integers(0, n, 3)
        alone = ex.shade(points[i], normals[i], ex.Material(), lights, eye=(0, 0, 4), model=model)
        np.testing.assert_array_equal(alone, rgb[i])


@SOME
@given(scenes(n_max=10))
def test_non_contiguous_and_list_input(scene):
    points, normals, mat, lights, viewer, model, amb = scene
    rgb = ex.shade(points, normals, mat, lights, **viewer, model=model, ambient=amb)
    strided = ex.shade(np.asfortranarray(points), np.repeat(normals, 2, axis=0)[::2], mat, lights, **viewer,
                       model=model, ambient=amb)
    as_lists = ex.shade(points.tolist(), normals.tolist(), mat, lights, **viewer, model=model, ambient=amb) \
        if len(points) else rgb
    assert (strided == rgb).all() and (as_lists == rgb).all()
