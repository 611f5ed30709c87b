"""The registry of reflection models: every entry is shaded, rendered, probed and plotted, and a
model is one cosine and one entry (Phong with W(α) is Phong's cosine with W(α) for k_s)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numba
import numpy as np
import pytest
from helpers.numerics import MODEL_MEANINGS, Reference

import explorer as ex
from explorer.core.models import (
    COSINE_SIGNATURE,
    MODELS,
    REFLECTION_MODELS,
    ReflectionModel,
    reflection_model,
    register,
)
from explorer.insight.lobe import lobe_plot_svg, scene_lobe_curves
from explorer.insight.probe import probe

SVG = "{http://www.w3.org/2000/svg}"
SCENE = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=24),
                 material=ex.Material(color=(0.9, 0.5, 0.2), ka=0.1, kd=0.5, ks=0.3, shininess=20),
                 lights=(ex.PointLight(position=(3.0, 2.0, 4.0)),
                         ex.DirectionalLight(direction=(1.0, -0.5, -1.0), intensity=0.5)),
                 camera=ex.Camera(position=(0.0, 0.0, 4.0)), view=ex.ViewOptions(size=(64, 64)))


def test_every_registered_model_has_the_tests_own_meaning():
    # tests/helpers/numerics.py says, independently of the core, what each model computes
    assert set(MODEL_MEANINGS) == set(MODELS) == set(REFLECTION_MODELS)
    for name, (cosine, w_alpha) in MODEL_MEANINGS.items():
        entry = reflection_model(name)
        assert entry.cosine_symbol.replace("⃗", "") == cosine and entry.fresnel == w_alpha


@pytest.mark.parametrize("model", MODELS)
def test_every_registered_model_is_rendered_probed_and_plotted(model):
    scene = SCENE.with_(view=ex.ViewOptions(size=(64, 64), models=(model,)))
    frame = ex.render(scene, model=model)
    rows, cols = np.nonzero(frame.mask)
    assert frame.model == model and rows.size > 800
    # rendered: each pixel is the lecture's value at its point (the tests' own evaluation)
    row, col = int(rows[rows.size // 3]), int(cols[rows.size // 3])
    sample = frame.sample(row, col)
    Reference(sample.points, sample.normals, scene.material, scene.lights, eye=scene.camera.position,
              model=model, ambient=scene.ambient).check(frame.rgb[row, col][None])
    # probed: the probe of that pixel names the model and adds up to it
    result = probe(frame, row, col)
    assert result.model == model and result.as_rows()[0][1].startswith(REFLECTION_MODELS[model].title)
    np.testing.assert_allclose(result.total, frame.rgb[row, col], rtol=1e-9, atol=1e-12)
    # plotted: the lobe plot of the scene has this model's lobe, drawn
    curves = scene_lobe_curves(scene)
    root = ET.fromstring(lobe_plot_svg(curves))
    (polygon,) = [p for p in root.iter(f"{SVG}polygon") if p.get("class") == f"lobe-{model}"]
    assert len(polygon.get("points").split()) == len(curves.angles_deg) + 1


def test_phong_with_w_alpha_is_phong_with_fresnel_bit_for_bit():
    """The third model is Phong's cosine with W(α) in place of k_s, and nothing else."""
    fresnel_scene = SCENE.with_(material=SCENE.material.with_(fresnel=True))
    for shading in ("flat", "vertex", "pixel"):
        a = ex.render(SCENE.with_(view=ex.ViewOptions(size=(64, 64), shading=shading)), model="phong-fresnel")
        b = ex.render(fresnel_scene.with_(view=ex.ViewOptions(size=(64, 64), shading=shading)), model="phong")
        assert np.array_equal(a.rgb, b.rgb)
        assert not np.array_equal(a.rgb, ex.render(SCENE.with_(view=ex.ViewOptions(
            size=(64, 64), shading=shading)), model="phong").rgb)
    p = SCENE.plan("phong-fresnel")
    assert p.fresnel and p.material.fresnel and "Fresnel W(α)" in str(p)
    assert SCENE.material_for("phong-fresnel").fresnel and not SCENE.material.fresnel


def test_a_new_model_is_one_cosine_and_one_entry(monkeypatch):
    """Registering a model makes the plan, the evaluator and the lobe plot use its cosine: here
    a 'mirror only' model whose cos β is the Phong cosine squared-and-clipped is enough to show
    the core calls the entry's function and nothing else."""
    phong_cosine = REFLECTION_MODELS["phong"].cosine

    @numba.njit(COSINE_SIGNATURE)
    def squared(n_dot_l, n_dot_v, l_dot_v):
        c, defined = phong_cosine(n_dot_l, n_dot_v, l_dot_v)
        return c * abs(c), defined

    monkeypatch.setattr("explorer.core.models.REFLECTION_MODELS", dict(REFLECTION_MODELS))
    entry = register(ReflectionModel("squared", "Squared Phong", squared, "(r{i}·v)|r{i}·v|",
                                     r"(r_{i}\cdot v)|r_{i}\cdot v|", halfway=False, fresnel=False,
                                     definition="r = 2n(n·l) − l", source="a test"))
    points, normals = np.array([[0.0, 0.0, 0.0]] * 2), np.array([[0.0, 0.0, 1.0], [0.3, 0.0, 1.0]])
    mat = ex.Material(ka=0.0, kd=0.0, ks=1.0, shininess=3.0)
    light = [ex.DirectionalLight(direction=(0, -0.2, -1))]
    got = ex.shade(points, normals, mat, light, eye=(0.0, 1.0, 5.0), model="squared")
    phong = ex.shade(points, normals, mat, light, eye=(0.0, 1.0, 5.0), model="phong")
    assert np.allclose(got, phong ** 2, rtol=1e-12)                        # (c·|c|)^h = (c^h)² for c > 0
    assert not np.allclose(got, phong, rtol=1e-3)                          # not Phong's own lobe
    with pytest.raises(ValueError, match="already registered"):
        register(entry)


def test_unknown_models_are_refused_with_the_registered_names():
    with pytest.raises(ValueError, match="phong-fresnel"):
        ex.plan(ex.Material(), [ex.DirectionalLight()], view_direction=(0, 0, -1), model="cook-torrance")
    with pytest.raises(ValueError, match="different models"):
        ex.ViewOptions(models=("phong", "phong"))
