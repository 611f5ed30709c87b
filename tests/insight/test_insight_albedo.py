"""The directional-albedo card: ρ(α), the fraction of the light arriving at incidence α that the
(white) material reflects, by quadrature of the core's own E — checked against an independent
quadrature of the lecture's formulas (tests/helpers/numerics.py: phong_albedo) and Lambert's k_d, and
in a real browser: the card shows the curve and its numbers, and N(h) moves them."""

from __future__ import annotations

import re

import numpy as np
import pytest
from helpers.browser import settle
from helpers.numerics import phong_albedo

import explorer as ex
from explorer.insight.albedo import albedo_plot_svg, albedo_text, directional_albedo

LOBE = ex.Material(ka=0.0, kd=0.0, ks=1.0, shininess=10.0, normalized=True)


def test_lambert_reflects_k_d_at_every_angle():
    curve = directional_albedo(ex.Material(ka=0.3, kd=0.6, ks=0.0, color=(0.2, 0.5, 0.9)))
    np.testing.assert_allclose(curve.albedo, 0.6, rtol=2e-4)               # colours made white, no E_a
    assert curve.bound == pytest.approx(0.6)


@pytest.mark.parametrize("brdf_cos", [False, True])
def test_the_normalised_lobe_as_an_independent_quadrature_gives_it(brdf_cos):
    curve = directional_albedo(LOBE.with_(brdf_cos=brdf_cos), angles_deg=np.array([0.0, 45.0, 75.0, 85.0]))
    expected = [phong_albedo(a, 10.0, brdf_cos, n=600) for a in (0.0, 45.0, 75.0, 85.0)]
    np.testing.assert_allclose(curve.albedo, expected, rtol=0.02)
    if not brdf_cos:
        assert curve.albedo[2] == pytest.approx(1.13, abs=0.02) and curve.albedo[3] > 1.9
    else:
        assert curve.albedo[1] == pytest.approx(np.cos(np.radians(45)), abs=0.02)


def test_the_plot_and_the_text_say_where_the_rule_is_broken():
    curve = directional_albedo(LOBE.with_(ks=0.5))
    svg = albedo_plot_svg(curve)
    assert svg.startswith("<svg") and 'class="albedo-curve"' in svg and "k_d + k_s = 0.5" in svg
    points = svg.split('class="albedo-curve" points="')[1].split('"')[0]
    assert len(re.findall(r"\d+\.\d,\d+\.\d", points)) == len(curve.angles_deg)
    assert "above k_d + k_s" in albedo_text(curve)
    assert "above" not in albedo_text(directional_albedo(LOBE.with_(ks=0.5, brdf_cos=True)))


@pytest.mark.browser
def test_the_page_shows_the_albedo_card_and_n_h_moves_its_numbers(page):
    card = page.locator("#albedo-card")
    card.scroll_into_view_if_needed()
    scene = settle(page)
    expected = directional_albedo(scene.material_for(scene.view.models[0]), scene.view.models[0])
    says = f"{expected.albedo[0]:.3g} at 0°"           # the card follows the frame: wait for this scene's
    page.wait_for_function("t => (document.querySelector('#albedo-text') || {}).innerText?.includes(t)",
                           arg=says, timeout=20_000)
    before = page.inner_text("#albedo-text")
    assert says in before and f"k_d + k_s = {expected.bound:.3g}" in before
    assert page.locator("#albedo-plot").evaluate("e => e.naturalWidth") > 100
    page.locator("#ctl-normalized input").check()
    settle(page, lambda s: s.material.normalized)
    normalised = directional_albedo(settle(page).material_for(scene.view.models[0]), scene.view.models[0])
    says = f"{normalised.albedo[0]:.3g} at 0°"
    assert says not in before
    page.wait_for_function("t => document.querySelector('#albedo-text').innerText.includes(t)",
                           arg=says, timeout=20_000)
    page.locator("#ctl-normalized input").uncheck()
    settle(page, lambda s: not s.material.normalized)
