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
from helpers.browser import BASE, settle, shown_scene, state
from PIL import Image

from explorer.io.scenelink import scene_to_url_param

SCREENS = [(1366, 768, 1), (1366, 768, 2), (1920, 1080, 1)]


def open_page(browser, server, width: int, height: int, dpr: float):
    context = browser.new_context(viewport={"width": width, "height": height}, device_scale_factor=dpr)
    page = context.new_page()
    page.goto(server.teacher_url + "&scene=" + scene_to_url_param(BASE))
    page.wait_for_function("() => window.trame && window.trame.state "
                           "&& window.trame.state.get('scene_seq')")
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
