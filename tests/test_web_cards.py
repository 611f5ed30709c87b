"""The cards under the views as a class reads them (issue 24, item 2), in headless Chromium.

The formula card's picture is drawn for the card's width × the screen's pixel ratio: its text is
at least 12 CSS pixels tall on a 1366×768 laptop (measured on the picture itself against
matplotlib's own mathtext at 12 px, not against the server's numbers), one image pixel per
device pixel.  The probe card shows every vector on one line.
"""

from __future__ import annotations

import base64
import io

import numpy as np
import pytest
from PIL import Image
from test_web_browser import BASE, settle, shown_scene, state

from explorer.io.scenelink import scene_to_url_param

SCREENS = [(1366, 768, 1), (1366, 768, 2), (1920, 1080, 1)]


def open_page(browser, server, width: int, height: int, dpr: float):
    context = browser.new_context(viewport={"width": width, "height": height}, device_scale_factor=dpr)
    page = context.new_page()
    page.goto(server.teacher_url + "&scene=" + scene_to_url_param(BASE))
    page.wait_for_function("() => window.trame && window.trame.state "
                           "&& window.trame.state.get('share_param')")
    page.evaluate("window.trame.trigger('clear_probe')")
    settle(page, lambda scene: scene == BASE)
    return context, page


def formula_drawn_for_this_page(page) -> None:
    """Wait until the formula shown was drawn for the card this page measured (and is painted)."""
    page.wait_for_function("""() => { const s = window.trame.state;
      const fit = document.documentElement.dataset.cardFit, img = document.querySelector('#formula-img');
      return fit && s.get('formula_fit') === fit && img && img.complete && img.naturalWidth > 0
             && img.getAttribute('src') === s.get('formula_img'); }""", timeout=60_000)


def ink_rows(rgba: np.ndarray) -> list[tuple[int, int]]:
    """(first, last + 1) of each band of rows holding ink, top to bottom (the formula's lines)."""
    inked = rgba[..., 3].max(axis=1) > 40
    bands, start = [], None
    for y, on in enumerate([*inked, False]):
        if on and start is None:
            start = y
        elif not on and start is not None:
            bands.append((start, y))
            start = None
    return bands


def mathtext_height(line: str, px: float) -> int:
    """The inked height in pixels of ``line`` as matplotlib's mathtext draws it with px-pixel text."""
    from matplotlib import mathtext
    from matplotlib.font_manager import FontProperties

    buf = io.BytesIO()
    import matplotlib

    with matplotlib.rc_context({"mathtext.fontset": "dejavusans"}):
        mathtext.math_to_image(line, buf, prop=FontProperties(size=px), dpi=72, format="png")
    rgba = np.asarray(Image.open(buf).convert("RGBA"))
    (top, bottom), *_ = ink_rows(rgba)
    return bottom - top


@pytest.mark.browser
@pytest.mark.parametrize(("width", "height", "dpr"), SCREENS)
def test_the_formula_is_drawn_at_its_size_with_text_the_back_row_reads(browser, explorer_server,
                                                                      width, height, dpr):
    from explorer.insight.formula import formula_lines

    context, page = open_page(browser, explorer_server, width, height, dpr)
    try:
        formula_drawn_for_this_page(page)
        img = page.locator("#formula-img")
        img.scroll_into_view_if_needed()
        natural_w, natural_h, shown_w, shown_h = page.evaluate(
            "() => { const i = document.querySelector('#formula-img'); const r = i.getBoundingClientRect();"
            " return [i.naturalWidth, i.naturalHeight, r.width, r.height]; }")
        # one image pixel per device pixel: the picture was drawn at the size it is shown
        assert natural_w == pytest.approx(dpr * shown_w, rel=0.01, abs=1.5)
        assert natural_h == pytest.approx(dpr * shown_h, rel=0.01, abs=1.5)
        # the text: the first line's inked height on the screen, against mathtext's at 12 px
        url = state(page, "formula_img")
        assert url.startswith("data:image/png;base64,")
        rgba = np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGBA"))
        lines = formula_lines(shown_scene(page), "phong")
        bands = ink_rows(rgba)
        assert len(bands) >= len(lines) >= 3                   # each line its own band of ink
        top, bottom = bands[0]
        on_screen = (bottom - top) * shown_h / natural_h        # CSS pixels
        assert on_screen >= 0.97 * mathtext_height(lines[0], 12.0), (on_screen, natural_w, shown_w)
        # and the whole formula is inside its card (12-px text of this formula fits every screen here)
        card = page.locator("#formula-card").bounding_box()
        box = img.bounding_box()
        assert box["x"] >= card["x"] and box["x"] + box["width"] <= card["x"] + card["width"] + 0.5
        page.screenshot(path=f"/tmp/test-web-cards-formula-{width}x{height}@{dpr}.png")
    finally:
        context.close()


@pytest.mark.browser
@pytest.mark.parametrize(("width", "height"), [(1366, 768), (1920, 1080)])
def test_the_probe_shows_each_vector_on_one_line(browser, explorer_server, width, height):
    context, page = open_page(browser, explorer_server, width, height, 1)
    try:
        box = page.locator("#img-a").bounding_box()
        page.mouse.click(box["x"] + 0.55 * box["width"], box["y"] + 0.4 * box["height"])
        page.wait_for_selector("#probe-table")
        page.locator("#probe-card").scroll_into_view_if_needed()
        cells = page.evaluate("""() => Array.from(document.querySelectorAll('#probe-table td')).map(td => {
            const r = document.createRange(); r.selectNodeContents(td);
            const lines = new Set(Array.from(r.getClientRects()).map(c => Math.round(c.top)));
            return [td.innerText.trim(), lines.size, td.getBoundingClientRect().right]; })""")
        vectors = [(text, n) for text, n, _ in cells if text.startswith("(") and text.count(",") == 2]
        assert len(vectors) >= 8                             # p, n, v, E_a, l, r, h, E_d, E_s, E …
        assert [text for text, n in vectors if n != 1] == []
        card = page.locator("#probe-card").bounding_box()
        assert max(right for _, _, right in cells) <= card["x"] + card["width"] + 0.5   # nothing cut off
    finally:
        context.close()


# --- the session alone (no browser) -----------------------------------------------------------

@pytest.fixture
def session_page():
    from test_web_session import Page

    p = Page()
    p.session.request_render()
    p.settle()
    yield p
    p.session.close()


def png_size(url: str) -> tuple[int, int]:
    assert url.startswith("data:image/png;base64,")
    return Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).size


def test_the_formula_is_drawn_again_for_the_cards_width_and_pixel_ratio(session_page):
    page = session_page
    assert page.session.set_card_fit([600, 2]) == {}
    values = page.settle()
    assert values["formula_fit"] == "600x2" and 12 <= values["formula_px"] <= 20
    width, _ = png_size(values["formula_img"])
    assert width == pytest.approx(2 * values["formula_width"], abs=1) and values["formula_width"] <= 600
    page.session.set_card_fit([60, 1])                     # a card too narrow even for 12-px text
    values = page.settle()
    assert values["formula_px"] == 12 and values["formula_width"] > 60   # it scrolls; text stays 12 px
    assert png_size(values["formula_img"])[0] == pytest.approx(values["formula_width"], abs=1)


@pytest.mark.parametrize("bad", ["wide", [600], [600, 0], [600.5, 1], [-1, 1], [600, float("nan")], None])
def test_a_bad_card_fit_is_refused_with_what_is_allowed(session_page, bad):
    before = session_page.session.rendering.card_fit
    updates = session_page.session.set_card_fit(bad)
    assert "card_fit must be [width, pixel ratio]" in updates["error"]
    assert "devicePixelRatio (a number > 0, at most 16)" in updates["error"]
    assert session_page.session.rendering.card_fit == before


def test_a_screenshot_width_the_card_does_not_offer_is_refused(session_page):
    from explorer.web.session.state import StateError

    for bad in (1000, "1920", True, 1920.5):
        with pytest.raises(StateError, match="screenshot width must be one of 1280, 1920, 2560, 3840"):
            session_page.session.screenshot_job(bad)
    job, side = session_page.session.screenshot_job(1280)
    png = session_page.session.worker.call(job).result(timeout=120)
    from explorer.export.compose import layout

    assert Image.open(io.BytesIO(png)).size[0] == layout(2, (side, side)).width <= 1280
