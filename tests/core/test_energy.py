"""Energy: the normalised lobe reflects k_s of the light, and the BRDF·cos form has no step at
the terminator and keeps the light W(α) reflects out of E_d — each against the lecture's
formulas written here, not the core's."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import explorer as ex
from explorer.core.integrated import shade_columns

SUN = [ex.DirectionalLight(direction=(0.0, 0.0, -1.0))]   # l = n = (0, 0, 1)


def _hemisphere_integral(model: str, material: ex.Material) -> float:
    """∫ E cos θ dω over the viewer's hemisphere, with l = n: points on the plane z = 0 at
    x = tan θ seen from an eye at (0, 0, 1) see it at θ from n (the lobe is symmetric about n)."""
    theta = np.linspace(0.0, np.pi / 2, 200_001)[:-1]
    points = np.stack([np.tan(theta), np.zeros_like(theta), np.zeros_like(theta)], axis=1)
    normals = np.tile([0.0, 0.0, 1.0], (theta.size, 1))
    e = ex.shade(points, normals, material, SUN, eye=(0.0, 0.0, 1.0), model=model)[:, 0]
    return 2 * np.pi * float(np.trapezoid(e * np.cos(theta) * np.sin(theta), theta))


@pytest.mark.parametrize("h", [0.0, 1.0, 10.0, 30.0, 100.0, 1000.0])
def test_the_normalised_phong_lobe_reflects_what_lamberts_cosine_does(h):
    """∫ (r·v)^h cos θ dω = 2π/(h + 2) at normal incidence; times N(h) = (h + 2)/2 it is π, what
    Lambert's cos α (k_d = 1) reflects: k_s of the light, whatever h."""
    white = dict(color=(1, 1, 1), ka=0.0, shininess=h)
    lambert = _hemisphere_integral("phong", ex.Material(**white, kd=1.0, ks=0.0))
    plain = _hemisphere_integral("phong", ex.Material(**white, kd=0.0, ks=1.0))
    normalised = _hemisphere_integral("phong", ex.Material(**white, kd=0.0, ks=1.0, normalized=True))
    assert lambert == pytest.approx(np.pi, rel=1e-8)
    assert plain == pytest.approx(2 * np.pi / (h + 2), rel=1e-7)
    assert normalised == pytest.approx(np.pi, rel=1e-7)


@pytest.mark.parametrize("h", [10.0, 30.0, 100.0, 1000.0])
def test_the_normalised_blinn_lobe_is_close(h):
    """(h + 8)/8 is an approximation for (n·h⃗)^h: within 8 % of π, closer as h grows."""
    normalised = _hemisphere_integral("blinn-phong", ex.Material(color=(1, 1, 1), ka=0.0, kd=0.0, ks=1.0,
                                                                 shininess=h, normalized=True))
    assert normalised == pytest.approx(np.pi, rel=0.08 if h < 100 else 0.02)


def test_a_sharper_normalised_highlight_is_brighter():
    def peak(h):
        mat = ex.Material(ka=0, kd=0, ks=0.2, shininess=h, normalized=True)
        return ex.shade([[0, 0, 0]], [[0, 0, 1]], mat, SUN, view_direction=(0, 0, -1))[0, 0]

    peak = {h: peak(h) for h in (10.0, 100.0)}
    assert peak[10.0] == pytest.approx(0.2 * 6.0) and peak[100.0] == pytest.approx(0.2 * 51.0)
    p = ex.plan(ex.Material(shininess=30.0, normalized=True), SUN, view_direction=(0, 0, -1),
                model="blinn-phong")
    assert p.normalization == pytest.approx(38.0 / 8.0) and "lobe normalised: × (h+8)/8 = 4.75" in str(p)
    assert ex.plan(ex.Material(shininess=30.0), SUN, view_direction=(0, 0, -1)).normalization == 1.0


def _across_the_terminator(material: ex.Material, model: str) -> tuple[np.ndarray, np.ndarray]:
    """E along the unit circle in the plane y = 0, lit from +x by a light just behind the viewer's
    side: the terminator (n·l = 0) is crossed at φ = 0; returns n·l and E (red channel)."""
    phi = np.linspace(-0.3, 0.3, 6001)                         # φ = 0: n ⟂ l
    normals = np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], axis=1)
    light = [ex.DirectionalLight(direction=(-1.0, 0.0, 0.0))]   # l = +x
    v_dir = (0.7, 0.0, -0.714)                                  # viewer low on the −x side: r·v > 0
    e = ex.shade(np.zeros_like(normals), normals, material, light, view_direction=v_dir, model=model)
    return normals[:, 0], e[:, 0]


@pytest.mark.parametrize("model", ["phong", "blinn-phong"])
def test_the_brdf_cos_form_has_no_step_at_the_terminator(model):
    """E_s has no n·l factor in the lecture's form and is cut to 0 at n·l = 0, where r → −l and
    r·v = −l·v > 0: a step.  Weighted by cos α it falls to 0 continuously."""
    spec = ex.Material(color=(1, 1, 1), ka=0.0, kd=0.0, ks=1.0, shininess=1.0)
    n_dot_l, step = _across_the_terminator(spec, model)
    _, smooth = _across_the_terminator(spec.with_(brdf_cos=True), model)
    lit = n_dot_l > 0
    assert np.abs(np.diff(step)).max() > 0.2                  # the cut: a jump between neighbours
    assert np.abs(np.diff(smooth)).max() < 1e-3               # continuous
    assert (smooth[~lit] == 0).all() and (step[~lit] == 0).all()
    np.testing.assert_allclose(smooth[lit], step[lit] * n_dot_l[lit], rtol=1e-12)


def test_with_fresnel_the_brdf_cos_form_takes_w_out_of_e_d():
    """E_d·(1 − W(α)), W(α) = k_s + (1 − k_s)(1 − cos α)⁵: light reflected at the surface does not
    enter it; without the BRDF·cos form E_d keeps k_d whatever W(α)."""
    cos_alpha = np.linspace(0.01, 1.0, 50)
    normals = np.stack([np.sqrt(1 - cos_alpha ** 2), np.zeros_like(cos_alpha), cos_alpha], axis=1)
    diffuse = ex.Material(color=(1, 1, 1), ka=0.0, kd=0.6, ks=0.04, shininess=30.0, fresnel=True)

    def e_d(material):                                  # E_d alone: W(α) reflects even with C_s = 0
        p = ex.plan(material, SUN, view_direction=(0, 0, -1), ambient=ex.AmbientLight(intensity=0.0))
        skip = dataclasses.replace(p, specular=False, lights=tuple(
            dataclasses.replace(lp, specular=False) for lp in p.lights))
        cols = tuple(np.zeros(len(normals)) for _ in range(3)), tuple(np.ascontiguousarray(normals.T))
        return shade_columns(skip, *cols)[:, 0]

    lecture, cos_form = e_d(diffuse), e_d(diffuse.with_(brdf_cos=True))
    w = 0.04 + 0.96 * (1 - cos_alpha) ** 5
    np.testing.assert_allclose(lecture, 0.6 * cos_alpha, rtol=1e-12)
    np.testing.assert_allclose(cos_form, 0.6 * cos_alpha * (1 - w), rtol=1e-12)
