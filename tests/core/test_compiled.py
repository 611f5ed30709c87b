"""The compiled lighting, the way the renderer calls it, against an independent float64 evaluation.

``ex.shade`` and the renderer both evaluate the lighting with one compiled loop
(:func:`explorer.core.evaluate.term_weights` → :func:`explorer.core.pointwise.light_weights`).
The hard-case and property tests reach it through ``ex.shade``; here it is called as
``Renderer._shade`` calls it — the plans of two models side by side (sharing the geometry), the
samples in bands, the weights written into views of one larger array — and each term's weight ×
colour is compared, term by term and light by light, with the independent evaluation of
tests/helpers/numerics.py (:class:`Reference`: explicit vectors, r and h⃗ built, written from the
lecture and not from the package).  The scenes are the hard scenes of tests/helpers/strategies.py,
every one holding every edge: n·l = 0 exactly, l = −v, d = 0, the eye at the point, zero normals,
h from 0 to 10⁶ (here also exactly 0, 1 and 10⁴).  Then real frames: every covered pixel of the
renderer against the same evaluation at the point and normal it was shaded from.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.numerics import Reference, strict
from helpers.strategies import HARD, hard_scenes
from hypothesis import given, settings
from hypothesis import strategies as st

import explorer as ex
from explorer.core.evaluate import compose, term_colors, term_weights
from explorer.core.models import MODELS
from explorer.renderer.render import render_models

pytestmark = pytest.mark.slow          # hypothesis on the hard scenes, every pixel of real frames

#: the exponents the issue names, besides hard_scenes' own (0 to 10⁶)
EXPONENTS = st.sampled_from([0.0, 1.0, 1e4])
NO_AMBIENT = ex.AmbientLight(intensity=0.0)


def _columns(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return tuple(np.ascontiguousarray(rows[:, j], dtype=np.float64) for j in range(3))


def _plans(scene, material, models):
    return [ex.plan(material, scene.lights, ambient=scene.ambient, model=m, **scene.viewer) for m in models]


def _renderer_weights(plans, points, normals, bands=3):
    """term_weights as Renderer._shade calls it: all plans at once, band by band, into views of
    one (terms, N) array per plan."""
    position, normal = _columns(points), _columns(normals)
    n = points.shape[0]
    weights = [np.full((term_colors(q).shape[0], n), np.nan) for q in plans]
    edges = [n * i // bands for i in range(bands + 1)]
    with strict():
        for b in (slice(edges[i], edges[i + 1]) for i in range(bands)):
            term_weights(plans, tuple(c[b] for c in position), tuple(c[b] for c in normal),
                         out=[w[:, b] for w in weights])
    return weights


def _check_terms(scene, material, plan, weights):
    """Each light's E_d,i and E_s,i (weight row × colour row) within the reference's interval for
    that light alone; E_a's weight is exactly 1."""
    colors = term_colors(plan)
    assert weights.shape == (colors.shape[0], scene.points.shape[0])
    assert np.isfinite(weights).all() and (weights >= 0).all()
    row = 0
    if plan.ambient:
        assert (weights[0] == 1.0).all()
        row = 1
    for lp in plan.active_lights:
        alone = Reference(scene.points, scene.normals, material, [scene.lights[lp.index]],
                          ambient=NO_AMBIENT, model=plan.model, sharp=scene.sharp, **scene.viewer)
        if lp.diffuse:
            alone.check(np.outer(weights[row], colors[row]), part="ambient+diffuse")
            row += 1
        if lp.specular:                        # two rows with W(α) per channel (a tinted C_s)
            rows = 2 if plan.fresnel_per_channel else 1
            alone.check(sum(np.outer(weights[row + j], colors[row + j]) for j in range(rows)),
                        part="specular")
            row += rows
    assert row == colors.shape[0]


@HARD
@given(hard_scenes(), st.sampled_from(MODELS), EXPONENTS | st.none())
def test_the_renderers_weights_are_the_lectures_terms(scene, other, h):
    """Two models side by side, as the views show them, on scenes with every edge."""
    material = scene.material if h is None else scene.material.with_(shininess=h)
    models = [scene.model, other]
    plans = _plans(scene, material, models)
    for q, w in zip(plans, _renderer_weights(plans, scene.points, scene.normals), strict=True):
        _check_terms(scene, q.material, q, w)


@HARD
@given(hard_scenes())
def test_models_with_other_terms_side_by_side_get_their_own(scene):
    """With k_s = 0 Phong and Blinn-Phong have no E_s but Phong with W(α) has one (W(α) > 0 at
    grazing light): three plans, two kinds of rows, each plan its own weights (before the compiled
    loop, the W(α) view's E_s rows were never written when it was shown beside Phong)."""
    material = scene.material.with_(ks=0.0)
    plans = _plans(scene, material, ["phong", "phong-fresnel", "blinn-phong"])
    for q, w in zip(plans, _renderer_weights(plans, scene.points, scene.normals), strict=True):
        _check_terms(scene, q.material, q, w)


@HARD
@given(hard_scenes(), EXPONENTS | st.none())
def test_ex_shade_and_the_renderers_path_give_the_same_numbers(scene, h):
    """ex.shade (one plan, rows) and the renderer's path (two plans sharing the geometry, columns,
    bands) give the same weights — and so the same colours — to the last bit."""
    material = scene.material if h is None else scene.material.with_(shininess=h)
    models = [scene.model, "blinn-phong" if scene.model != "blinn-phong" else "phong"]
    plans = _plans(scene, material, models)
    together = _renderer_weights(plans, scene.points, scene.normals)
    for q, w in zip(plans, together, strict=True):
        alone = _renderer_weights([q], scene.points, scene.normals, bands=1)[0]
        assert np.array_equal(alone, w)
        with strict():
            rgb = ex.shade(scene.points, scene.normals, material, scene.lights, model=q.model,
                           ambient=scene.ambient, **scene.viewer)
            assert np.array_equal(rgb, compose(w, term_colors(q)))
        scene.reference(material=material, model=q.model).check(rgb)


lights = st.lists(st.builds(ex.PointLight, position=st.tuples(*[st.floats(-4, 4)] * 3),
                            attenuation=st.sampled_from([(1.0, 0.0, 0.0), (1.0, 0.2, 0.05), (2.0, 0.0, 0.0)]),
                            intensity=st.floats(0.1, 2.0))
                  | st.builds(ex.DirectionalLight, direction=st.tuples(*[st.floats(-1, 1)] * 3).filter(
                      lambda d: math.hypot(*d) > 0.1)), min_size=1, max_size=3)


@settings(max_examples=25, deadline=None)
@given(lights, st.booleans(), st.sampled_from([0.0, 1.0, 10.0, 100.0, 1e4]), st.booleans(), st.booleans())
def test_every_rendered_pixel_is_the_lectures_value(light_list, local, h, fresnel, brdf_cos):
    """A real per-pixel frame, both models: each covered pixel is E at the point and normal the
    renderer shaded it from (PixelSample), by the independent evaluation."""
    material = ex.Material(color=(0.9, 0.6, 0.3), ka=0.1, kd=0.6, ks=0.3, shininess=h, fresnel=fresnel,
                           brdf_cos=brdf_cos)
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", 24), material=material, lights=tuple(light_list),
                     camera=ex.Camera(position=(0.5, 1.5, 4.5)), viewer="local" if local else "infinite",
                     view=ex.ViewOptions(size=(40, 40), shading="pixel"))
    frames = render_models(scene, MODELS)
    for model, frame in frames.items():
        rows, cols = np.nonzero(frame.mask)
        assert rows.size > 200
        samples = [frame.sample(int(r), int(c)) for r, c in zip(rows, cols, strict=True)]
        points = np.array([s.points[0] for s in samples])
        normals = np.array([s.normals[0] for s in samples])
        p = frame.plan
        viewer = {"eye": p.eye} if local else {"view_direction": tuple(-c for c in p.view_vector)}
        Reference(points, normals, scene.material_for(model), list(light_list), model=model,
                  ambient=scene.ambient, **viewer).check(frame.rgb[rows, cols])
