"""The formula card's picture and the screenshot's width in the session alone, without a browser
(issue 24, items 2 and 3; the page's side: tests/web/page/test_web_cards.py and test_web_screenshot.py).
"""

from __future__ import annotations

import base64
import io

import pytest
from helpers.session import Page
from PIL import Image


@pytest.fixture
def session_page():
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
