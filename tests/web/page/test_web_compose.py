"""Colour changes composed in the page, in Chromium: the server sends the views' weights once per
geometry and then only colours; the page's canvas must show the core's pixels (explorer.web.session.tint,
static/tint.js; here on its 2D path, the test browser's WebGL2 being SwiftShader's: test_web_compose_paths.py
tests both paths).  Messages are counted on the page's own websocket; pixels are read back from the canvas and
from an element screenshot of what the screen shows."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers.browser import BASE, set_state, settle, shown_scene, state
from helpers.compose import (
    COMPOSED,
    assert_like_core,
    assert_on_screen,
    canvas_pixels,
    decoded,
    hold_weights,
    open_page,
)

import explorer as ex
from explorer.export.compose import difference, heatmap, nice_scale
from explorer.renderer.render import render_models
from explorer.web.session.present import view_pixels

pytestmark = pytest.mark.browser


@pytest.fixture
def teacher(browser, explorer_server):
    """The teacher's page showing BASE, holding the weights of what it shows."""
    context, page, wire = open_page(browser, explorer_server.teacher_url)
    set_state(page, lock="off", show_diff=False, show_clipped=False, view_max=1024)   # setup
    settle(page, lambda scene: scene == BASE)
    hold_weights(page)
    yield page, wire
    context.close()


def compose_by_keys(page, key: str, *keys: str, until=None) -> ex.Scene:
    """Press ``keys`` on slider ``key`` and wait until the views show ``until(scene)`` (default:
    any change of the material or lights), composed in the page."""
    n = page.evaluate("window.explorerTint.composed")
    page.locator(f"#ctl-{key} [role=slider]").focus()
    for k in keys:
        page.keyboard.press(k)
    scene = settle(page, until or (lambda s: s.material != BASE.material or s.lights != BASE.lights))
    page.wait_for_function(COMPOSED, arg=n + 1, timeout=10_000)
    return scene


def test_a_colour_slider_repaints_both_views_in_the_page_and_no_image_comes(teacher):
    page, wire = teacher
    images, weights = wire.images(), wire.weights()
    kd = BASE.material.kd + 0.03
    compose_by_keys(page, "kd", "ArrowRight", "ArrowRight", "ArrowRight",
                    until=lambda s: s.material.kd == pytest.approx(kd))
    assert wire.images() == images and wire.weights() == weights
    side = state(page, "view_full")
    frames = render_models(shown_scene(page), window_size=(side, side))
    for view, model in (("a", "phong"), ("b", "blinn-phong")):
        shown = canvas_pixels(page, view)
        assert_like_core(shown, frames[model].to_uint8(), frames[model].mask, view)
        assert_on_screen(page, view, shown)
    assert "composed in the page" in page.inner_text("#page-time-a")


@pytest.mark.parametrize(("display", "shading"),
                         [("clamp", "flat"), ("tonemap", "vertex"), ("srgb", "pixel"),
                          ("exposure", "pixel"), ("tonemap-srgb", "flat")])
def test_the_page_maps_like_the_core_with_clipped_pixels_and_the_difference_view(browser, explorer_server,
                                                                              display, shading):
    """A light bright enough to clip; the displays, the magenta of clipped pixels and |Δ| as the core
    makes them (explorer.web.session.present.view_pixels, explorer.export.compose.heatmap), in every
    shading (the weights reach the pixels as the colours do)."""
    bright = BASE.with_(lights=(ex.PointLight(position=(2.0, 2.0, 4.0), intensity=2.5),),
                        view=dataclasses.replace(BASE.view, display=display, shading=shading))
    context, page, wire = open_page(browser, explorer_server.teacher_url, bright)
    try:
        set_state(page, lock="off", show_diff=True, show_clipped=True, view_max=1024)   # setup
        settle(page, lambda scene: scene == bright)
        page.wait_for_selector("#img-diff")
        hold_weights(page)
        images = wire.images()
        n = page.evaluate("window.explorerTint.composed")
        page.locator("#ctl-l0_intensity [role=slider]").focus()
        page.keyboard.press("ArrowRight")
        settle(page, lambda s: s.lights[0].intensity > 2.5)
        page.wait_for_function(COMPOSED, arg=n + 1, timeout=10_000)
        assert wire.images() == images
        side = state(page, "view_full")
        frames = render_models(shown_scene(page), window_size=(side, side))
        a, b = frames["phong"], frames["blinn-phong"]
        if display in ("clamp", "srgb"):
            assert a.clipped.sum() > 100                  # the case is there
        for view, frame in (("a", a), ("b", b)):
            assert_like_core(canvas_pixels(page, view), view_pixels(frame, display, True), frame.mask, view)
        d = difference(a.rgb, b.rgb)
        assert_like_core(canvas_pixels(page, "diff"), heatmap(d, nice_scale(d[a.mask].max()), a.mask),
                         a.mask, "diff")
        assert page.locator("#cv-diff").is_visible()
    finally:
        context.close()


def test_a_geometry_change_still_comes_as_an_image(teacher):
    page, wire = teacher
    compose_by_keys(page, "ka", "ArrowRight")
    images = wire.images()
    page.locator("#ctl-h [role=slider]").focus()
    page.keyboard.press("End")                                  # h: the lobes change
    scene = settle(page, lambda s: s.material.shininess != BASE.material.shininess)
    assert wire.images() > images
    assert page.locator("#cv-a").is_hidden() and page.locator("#cv-b").is_hidden()
    side = state(page, "view_full")
    frames = render_models(scene, window_size=(side, side))
    from helpers.browser import assert_screen_shows

    for view, model in (("a", "phong"), ("b", "blinn-phong")):
        assert_screen_shows(page, view, frames[model])


def test_a_follower_gets_images_of_a_colour_change_and_never_weights(teacher, browser, explorer_server):
    page, _ = teacher
    context, follower, wire = open_page(browser, explorer_server.url, None)
    try:
        page.wait_for_function("() => window.trame.state.get('follower_count') >= 1")
        follower.wait_for_function("() => document.documentElement.dataset.role === 'follower'")
        settle(follower)
        before = follower.evaluate("document.querySelector('#img-a').getAttribute('src')")
        scene = compose_by_keys(page, "kd", "ArrowLeft")
        follower.wait_for_function("old => { const s = window.trame.state; "
                                   "return s.get('shown_seq') === s.get('scene_seq') "
                                   "&& document.querySelector('#img-a').getAttribute('src') !== old; }",
                                   arg=before, timeout=30_000)
        assert wire.weights() == 0 and follower.locator("#cv-a").is_hidden()
        side = state(follower, "view_full")
        frame = render_models(scene, window_size=(side, side))["phong"]
        url = follower.evaluate("document.querySelector('#img-a').getAttribute('src')")
        shown = decoded(url)
        assert np.abs(shown.astype(int) - frame.to_uint8()).mean() < 2.0     # JPEG's error
    finally:
        context.close()
