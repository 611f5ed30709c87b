"""The page's sliders come from one control table (explorer.web.session.controls): their ranges, and
a typed-in field where a slider covers only part of what the core accepts — in real Chromium."""

from __future__ import annotations

import pytest
from helpers.browser import settle, state

from explorer.web.session.controls import CONTROLS

pytestmark = pytest.mark.browser

SLIDERS = [key for key, c in CONTROLS.items() if c.slider is not None and key[:2] in ("ka", "kd", "ks", "l0",
                                                                                        "am")]


def test_every_slider_has_its_tables_range_and_a_field_when_it_covers_part(page):
    page.set_viewport_size({"width": 1366, "height": 768})
    for key in SLIDERS:
        c = CONTROLS[key]
        control = page.locator(f"#ctl-{key}")
        control.scroll_into_view_if_needed()
        thumb = control.locator("[role=slider]")
        assert float(thumb.get_attribute("aria-valuemin")) == c.slider[0], key
        assert float(thumb.get_attribute("aria-valuemax")) == c.slider[1], key
        field = control.locator("input[type=number]")
        assert field.count() == (1 if c.typed else 0), key
        if c.typed:                       # visible, wide enough for "1000000", with its name
            box = field.bounding_box()
            assert field.is_visible() and box["width"] >= 40 and box["height"] >= 16, (key, box)
            assert field.get_attribute("aria-label").endswith(", exact")
    page.locator("#ctl-l0_intensity").screenshot(path="/tmp/shots/control-intensity-1366.png")


@pytest.mark.parametrize(("key", "typed", "read"), [
    ("l0_intensity", "12", lambda s: s.lights[0].intensity),
    ("l0_c1", "40", lambda s: s.lights[0].attenuation[0]),
    ("ambient_intensity", "3.5", lambda s: s.ambient.intensity),
])
def test_a_value_past_the_slider_is_typed_and_kept(page, key, typed, read):
    field = page.locator(f"#ctl-{key} input[type=number]")
    field.scroll_into_view_if_needed()
    field.fill(typed)
    field.press("Tab")
    scene = settle(page, lambda s: read(s) == float(typed))
    page.wait_for_timeout(500)                 # the slider, past its end, must not pull it back
    assert state(page, key) == float(typed) and read(scene) == float(typed)
    assert field.input_value() == typed


def test_a_value_past_the_cores_limit_is_refused_with_its_range(page):
    field = page.locator("#ctl-l0_intensity input[type=number]")
    field.scroll_into_view_if_needed()
    field.fill("2e6")
    field.press("Tab")
    page.wait_for_function("() => window.trame.state.get('error')")
    assert state(page, "error") == "light 1 intensity I must be a number in [0, 1e+06], got 2000000"
    assert state(page, "l0_intensity") == 1.0                   # set back: nothing half-changed


def test_a_new_servers_first_page_has_the_attenuation_plot(browser):
    """The plot of 1/(c1 + c2·d + c3·d²) is drawn for published frames: the warm-up's small frames of
    the same scene must not count as drawn (the first page then had no plot)."""
    from helpers.server import start_server

    server = start_server()
    try:
        pg = browser.new_page(viewport={"width": 1366, "height": 768})
        pg.goto(server.teacher_url)
        pg.wait_for_function("() => window.trame && window.trame.state && window.trame.state.get('img_a')",
                             timeout=90_000)
        pg.evaluate("window.trame.state.set('open_panels', ['lights'])")
        plot = pg.locator("#att-plot-0")
        plot.wait_for(timeout=30_000)
        assert state(pg, "l0_att_plot").startswith("data:image/svg+xml")
        plot.scroll_into_view_if_needed()
        assert plot.bounding_box()["height"] > 50
    finally:
        server.stop()


def test_every_control_of_the_table_on_the_page_says_the_tables_words(page):
    """Each control the table gives a tooltip has its element, with the table's tooltip as its
    description and its symbol as its label (light 1 of the four slots; h has its own log slider)."""
    keys = [k for k, c in CONTROLS.items() if c.tooltip and not k[1:2].isdigit() or k.startswith("l0_")]
    checked = 0
    for key in keys:
        c = CONTROLS[key]
        if not c.tooltip:
            continue
        control = page.locator(f"#ctl-{key}")
        assert control.count() == 1, key
        assert control.get_attribute("data-tip").startswith(c.tooltip), key
        if key != "h":
            assert c.symbol in control.inner_text(), key
        checked += 1
    assert checked >= 18
