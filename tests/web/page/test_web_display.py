"""The page's display toggle in a real browser: clicking sRGB puts the sRGB-encoded core frame on
the screen (an element screenshot, not the state's data URL), each choice says what it does, and
the clipped-pixel switch is offered for the two displays that clip."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from helpers.browser import assert_screen_shows, settle, state

pytestmark = pytest.mark.browser


def _shown_as(frame, display: str):
    """``frame`` as ``assert_screen_shows`` reads it, mapped with ``display``."""
    return SimpleNamespace(rgb=frame.rgb, to_uint8=lambda *_, **__: frame.to_uint8(display))


#: No tooltip on the screen (a button's tooltip shows while the pointer rests on it after a click).
NO_TOOLTIP = """() => !Array.from(document.querySelectorAll('[role=tooltip]')).some(t =>
  t.innerText.trim() && t.getClientRects().length && getComputedStyle(t).visibility !== 'hidden')"""


def click(page, selector: str) -> None:
    """Click ``selector`` as a user does, then move the pointer off it: its tooltip goes, and the
    views are seen whole (a lingering tooltip covered a corner of the first view)."""
    page.click(selector)
    page.mouse.move(5, 5)
    page.wait_for_function(NO_TOOLTIP, timeout=10_000)


def test_clicking_srgb_shows_the_srgb_encoded_core_frame_and_clamp_brings_the_raw_one_back(page):
    from explorer.renderer.render import render_models

    for value, words in (("clamp", "no sRGB"), ("tonemap", "nothing clips"), ("srgb", "sRGB-encoded")):
        page.locator(f"#display-{value}").hover()                 # its own tooltip says what it does
        page.get_by_role("tooltip").filter(has_text=words).first.wait_for(state="visible", timeout=10_000)
    click(page, "#display-srgb")
    scene = settle(page, until=lambda s: s.view.display == "srgb")
    side = state(page, "view_full")
    frames = render_models(scene, window_size=(side, side))
    for view, model in (("a", "phong"), ("b", "blinn-phong")):
        assert_screen_shows(page, view, _shown_as(frames[model], "srgb"))
    raw, srgb = (frames["phong"].to_uint8(d).astype(int) for d in ("clamp", "srgb"))
    assert (srgb - raw)[frames["phong"].mask].mean() > 20          # the check tells the two apart
    assert page.locator("#ctl-show_clipped").is_visible()           # sRGB clips: marking applies
    click(page, "#display-tonemap")
    settle(page, until=lambda s: s.view.display == "tonemap")
    assert not page.locator("#ctl-show_clipped").is_visible()
    click(page, "#display-clamp")
    scene = settle(page, until=lambda s: s.view.display == "clamp")
    assert page.locator("#ctl-show_clipped").is_visible()
    frame = render_models(scene, window_size=(side, side))["phong"]
    assert_screen_shows(page, "a", _shown_as(frame, "clamp"))
    assert np.array_equal(frame.to_uint8(), frame.to_uint8("clamp"))


def test_exposure_and_tonemap_srgb_are_buttons_that_show_the_core_frame_and_fit_the_card(page):
    from explorer.renderer.render import render_models

    card = page.locator("#ctl-display").bounding_box()
    for value, words in (("exposure", "fixed white point"), ("tonemap-srgb", "then encoded")):
        button = page.locator(f"#display-{value}")
        box = button.bounding_box()
        assert box and card and box["x"] >= card["x"] - 1
        assert box["x"] + box["width"] <= card["x"] + card["width"] + 1
        button.hover()
        page.get_by_role("tooltip").filter(has_text=words).first.wait_for(state="visible", timeout=10_000)
        page.mouse.move(5, 5)
        click(page, f"#display-{value}")
        scene = settle(page, until=lambda s, v=value: s.view.display == v)
        side = state(page, "view_full")
        frames = render_models(scene, window_size=(side, side))
        assert_screen_shows(page, "a", _shown_as(frames["phong"], value))
        assert not page.locator("#ctl-show_clipped").is_visible()        # neither marks clipping
    click(page, "#display-clamp")
    settle(page, until=lambda s: s.view.display == "clamp")
