"""Property-based tests (hypothesis): random scenes plus the hard edges, several thousand cases.

- every scene, edges included, gives finite, non-negative numbers without a warning;
- the lecture's consistency rule as physics: with k_a + k_d + k_s <= 1 no surface reflects more
  than it receives, E <= I_a·k_a + Σ_i I_i·(k_d + k_s) per channel;
- moving the whole scene does not change the picture; diffuse light does not depend on the
  specular model; the terms add up; what the plan skips contributes exactly 0;
- any number of points (0, 1, many), float32 as well as float64.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numerics import strict

import explorer as ex
from explorer.core.integrated import shade_columns

MODELS = ("phong", "blinn-phong")
MANY = settings(max_examples=600, deadline=None)
SOME = settings(max_examples=250, deadline=None)


# --- strategies -------------------------------------------------------------------------------

unit = st.floats(0.0, 1.0)
colors = st.tuples(unit, unit, unit) | st.sampled_from([(1.0, 1.0, 1.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.5)])
shininess = st.sampled_from([0.0, 1.0, 2.0, 50.0, 500.0, 1e4, 1e6]) | st.floats(0.0, 1e4)
coordinate = st.floats(-10.0, 10.0) | st.sampled_from([0.0, 1.0, -1.0, 1e-300, 2.0**-1074])
vec3 = st.tuples(coordinate, coordinate, coordinate)
direction = vec3.filter(lambda d: math.hypot(*d) > 0)
attenuation = (st.tuples(st.floats(0, 10), st.floats(0, 10), st.floats(0, 10)).filter(lambda c: sum(c) > 0)
               | st.sampled_from([(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (2.0, 0.0, 0.0), (0.0, 1e6, 0.0),
                                  (1e-300, 0.0, 0.0)]))
intensity = st.floats(0.0, 10.0) | st.sampled_from([0.0, 1.0, 1e6])
materials = st.builds(ex.Material, color=colors, ka=unit, kd=unit, ks=unit, shininess=shininess,
                      specular_color=colors, fresnel=st.booleans())
point_lights = st.builds(ex.PointLight, position=vec3, color=colors, intensity=intensity,
                         attenuation=attenuation, enabled=st.booleans())
directional_lights = st.builds(ex.DirectionalLight, direction=direction, color=colors, intensity=intensity,
                               enabled=st.booleans())
light_lists = st.lists(point_lights | directional_lights, max_size=4)
viewers = (st.builds(lambda e: {"eye": e}, vec3) | st.builds(lambda d: {"view_direction": d}, direction))
ambients = st.builds(ex.AmbientLight, color=colors, intensity=st.floats(0.0, 2.0))
normal_entries = (st.floats(-1e3, 1e3) | st.sampled_from([0.0, 1e-200, -1e-200, 1e200, -1e300, 5e-324]))


@st.composite
def scenes(draw, n_max: int = 24):
    """A random scene whose points include the edges: points at a light or at the eye, zero,
    tiny and huge normals, normals at right angles to a light."""
    mat, lights, viewer = draw(materials), draw(light_lists), draw(viewers)
    model = draw(st.sampled_from(MODELS))
    n = draw(st.integers(0, n_max))
    points = draw(hnp.arrays(np.float64, (n, 3), elements=coordinate))
    normals = draw(hnp.arrays(np.float64, (n, 3), elements=normal_entries))
    for i in range(n):
        edge = draw(st.sampled_from(["none"] * 4 + ["at light", "at eye", "zero normal", "grazing"]))
        if edge == "at light" and any(lt.kind == "point" for lt in lights):
            points[i] = next(lt.position for lt in lights if lt.kind == "point")
        elif edge == "at eye" and "eye" in viewer:
            points[i] = viewer["eye"]
        elif edge == "zero normal":
            normals[i] = 0.0
        elif edge == "grazing" and lights:
            l = np.array(lights[0].to_light if lights[0].kind == "directional" else
                         np.subtract(lights[0].position, points[i]))
            t = np.cross(l, [0.3, -0.7, 0.2])
            if np.any(t):
                normals[i] = t                                # n·l = 0 (up to rounding)
    return points, normals, mat, lights, viewer, model, draw(ambients)


# --- finite, non-negative, quiet ----------------------------------------------------------------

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


# --- the consistency rule as physics ----------------------------------------------------------

consistent_materials = st.builds(ex.Material, color=colors, ka=unit, kd=unit, ks=unit, shininess=shininess,
                                 specular_color=colors, fresnel=st.just(False)).filter(
    lambda m: m.ka + m.kd + m.ks <= 1.0)
white = st.just((1.0, 1.0, 1.0))
unit_point_lights = st.builds(ex.PointLight, position=vec3, color=white, intensity=unit,
                              attenuation=st.tuples(st.floats(1.0, 5.0), st.floats(0, 2), st.floats(0, 2))
                              | st.just((1.0, 0.0, 0.0)))
unit_directional_lights = st.builds(ex.DirectionalLight, direction=direction, color=white, intensity=unit)
bright_spots = st.sampled_from(["none", "mirror"])


@MANY
@given(consistent_materials, st.lists(unit_point_lights | unit_directional_lights, min_size=1, max_size=4),
       viewers, st.sampled_from(MODELS), st.floats(0.0, 1.0), scenes(n_max=16), bright_spots)
def test_no_surface_reflects_more_than_it_receives(mat, lights, viewer, model, i_a, scene, spot):
    """E <= I_a·k_a + Σ_i I_i·(k_d + k_s) per channel (colours <= 1, f_att <= 1, Fresnel off).

    E_a = I_a·C_d·k_a <= I_a·k_a; E_d = I·C_d·k_d·cos α <= I·k_d; E_s = I·C_s·k_s·c^h <= I·k_s
    since c is clamped to <= 1.  With one light of intensity <= 1 this is the lecture's rule:
    k_a + k_d + k_s <= 1 keeps E <= 1 — no overflow.
    """
    points, normals = scene[0], scene[1]
    if spot == "mirror" and len(points) and lights[0].kind == "directional" and "view_direction" in viewer:
        v = ex.plan(mat, lights, **viewer).view_vector
        normals[0] = np.add(lights[0].to_light, v)           # n along h = l + v: the brightest spot
    amb = ex.AmbientLight(intensity=i_a)
    with strict():
        rgb = ex.shade(points, normals, mat, lights, **viewer, model=model, ambient=amb)
    bound = i_a * mat.ka + sum(lt.intensity for lt in lights) * (mat.kd + mat.ks)
    assert (rgb <= bound * (1 + 1e-12) + 1e-300).all()
    with strict():
        one = ex.shade(points, normals, mat, lights[:1], **viewer, model=model, ambient=amb)
    assert (one <= 1.0 + 1e-12).all()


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
        if model == "blinn-phong":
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
    """Points in [−1, 1]³, lights and eye at distance >= 2 (so d >= 0.27), h <= 1000."""
    n = draw(st.integers(1, n_max))
    points = draw(hnp.arrays(np.float64, (n, 3), elements=st.floats(-1, 1)))
    normals = draw(hnp.arrays(np.float64, (n, 3), elements=st.floats(-1, 1)))
    normals[np.linalg.norm(normals, axis=1) < 1e-3] = (0.0, 0.0, 1.0)   # zero normals are tested elsewhere

    def far(radius):
        return shell.map(lambda d: tuple(radius * np.asarray(d) / math.hypot(*d)))

    mat = draw(st.builds(ex.Material, color=colors, ka=unit, kd=unit, ks=unit,
                         shininess=st.floats(0, 1000) | st.sampled_from([0.0, 1.0, 1000.0]),
                         specular_color=colors, fresnel=st.booleans()))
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


# --- the terms: model independence, superposition, plan consistency ----------------------------

@MANY
@given(scenes())
def test_diffuse_and_ambient_do_not_depend_on_the_model(scene):
    points, normals, mat, lights, viewer, _, amb = scene
    no_spec = mat.with_(ks=0.0, fresnel=False)
    phong = ex.shade(points, normals, no_spec, lights, **viewer, model="phong", ambient=amb)
    blinn = ex.shade(points, normals, no_spec, lights, **viewer, model="blinn-phong", ambient=amb)
    assert (phong == blinn).all()


@MANY
@given(scenes())
def test_the_terms_add_up(scene):
    # E(k_a, k_d, k_s) = E(k_a, k_d, 0) + E(0, 0, k_s): skipping E_s removes exactly E_s
    points, normals, mat, lights, viewer, model, amb = scene
    full = ex.shade(points, normals, mat, lights, **viewer, model=model, ambient=amb)
    without_spec = ex.shade(points, normals, mat.with_(ks=0.0, fresnel=False), lights, **viewer, model=model,
                            ambient=amb)
    only_spec = ex.shade(points, normals, mat.with_(ka=0.0, kd=0.0), lights, **viewer, model=model,
                         ambient=amb)
    np.testing.assert_allclose(full, without_spec + only_spec, rtol=1e-12, atol=1e-300)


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
