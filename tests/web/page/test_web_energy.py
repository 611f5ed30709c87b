"""The material card's energy switches in a real browser: the normalised lobe and the BRDF·cos
form reach the scene, the plan under each view says what they compute, and the screen shows the
core's frame of the switched scene."""

from __future__ import annotations

import re

import numpy as np
import pytest
from helpers.browser import assert_screen_shows, on_screen, settle, state

pytestmark = pytest.mark.browser


def _click(page, selector: str, on: bool) -> None:
    """Check or uncheck a switch with the mouse, then move away so its tooltip leaves the views."""
    box = page.locator(selector).bounding_box()
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    title = page.locator("#view-a .view-title").bounding_box()        # nothing there has a tooltip
    page.mouse.move(title["x"] + title["width"] + 20, title["y"] + 4)
    words = "lobe times" if "normalized" in selector else "like E_d"    # the switch's own tooltip
    page.locator(".v-tooltip .v-overlay__content", has_text=words).wait_for(state="hidden", timeout=10_000)
    assert page.locator(selector).is_checked() == on


def test_the_normalised_lobe_switch_brightens_the_highlight_and_says_so(page):
    from explorer.renderer.render import render_models

    switch = page.locator("#ctl-normalized")
    assert switch.is_visible() and "normalised lobe N(h)" in switch.inner_text()
    before = on_screen(page)
    _click(page, "#ctl-normalized input", True)                       # the widget, not set_state
    scene = settle(page, until=lambda s: s.material.normalized)
    h = scene.material.shininess
    plan_a, plan_b = page.inner_text("#plan-a"), page.inner_text("#plan-b")
    assert re.search(r"lobe normalised: × \(h\+2\)/2 = " + re.escape(f"{(h + 2) / 2:.4g}"), plan_a), plan_a
    assert "lobe normalised: × (h+8)/8" in plan_b, plan_b                # Blinn-Phong's own N(h)
    side = state(page, "view_full")
    frames = render_models(scene, window_size=(side, side))
    assert_screen_shows(page, "a", frames["phong"])
    after = on_screen(page)
    assert after.max() >= before.max() and after.sum() > before.sum()   # the highlight got brighter
    _click(page, "#ctl-normalized input", False)
    settle(page, until=lambda s: not s.material.normalized)
    assert "lobe normalised" not in page.inner_text("#plan-a")


def test_the_brdf_cos_switch_weights_the_highlight_by_cos_alpha(page):
    from explorer.renderer.render import render_models

    _click(page, "#ctl-brdf_cos input", True)
    scene = settle(page, until=lambda s: s.material.brdf_cos)
    assert "BRDF·cos: E_s × cos α" in page.inner_text("#plan-a")
    side = state(page, "view_full")
    frames = render_models(scene, window_size=(side, side))
    assert_screen_shows(page, "b", frames["blinn-phong"])
    lecture = render_models(scene.with_(material=scene.material.with_(brdf_cos=False)),
                            window_size=(side, side))["phong"]
    covered = frames["phong"].mask
    assert (frames["phong"].rgb[covered] <= lecture.rgb[covered] + 1e-12).all()   # cos α ≤ 1
    assert np.abs(frames["phong"].rgb - lecture.rgb).max() > 0.01                 # and it shows
    _click(page, "#ctl-brdf_cos input", False)
    settle(page, until=lambda s: not s.material.brdf_cos)
