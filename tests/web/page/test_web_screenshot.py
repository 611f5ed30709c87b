"""Screenshots for slides (issue 24, item 3), in headless Chromium.

On a laptop the views are a few hundred pixels; the screenshot is rendered anew by the core at
the width picked in the files card (default 1920), whatever the window: its panels are the
largest square ones whose layout fits that width (:func:`explorer.export.compose.layout` is the
oracle here), the PNG carries the scene at that size, and ``explorer render`` of the PNG gives
the same pixels.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from helpers.browser import ALL_PANELS, BASE, settle, state
from PIL import Image

from explorer.export.compose import layout
from explorer.export.pngmeta import read_scene
from explorer.io.scenelink import scene_to_url_param

pytestmark = pytest.mark.browser


@pytest.fixture
def laptop(browser, explorer_server):
    context = browser.new_context(viewport={"width": 1366, "height": 768}, accept_downloads=True)
    page = context.new_page()
    page.goto(explorer_server.teacher_url + "&scene=" + scene_to_url_param(BASE))
    page.wait_for_function("() => window.trame && window.trame.state "
                           "&& window.trame.state.get('scene_seq')")
    page.evaluate(f"window.trame.state.update({{show_diff: false, export_width: 1920, "   # setup: the
                  f"open_panels: {ALL_PANELS}}})")                 # shared server back to defaults
    settle(page, lambda scene: scene == BASE)
    yield page
    context.close()


def download(page, selector: str, path) -> Image.Image:
    with page.expect_download(timeout=120_000) as shot:
        page.click(selector)
    shot.value.save_as(path)
    image = Image.open(path)
    image.load()
    return image


def largest_fitting_side(width: int, n: int) -> int:
    """The oracle: the largest square panel side whose side-by-side layout is at most ``width``."""
    from explorer.core.limits import VIEW_SIDE_RANGE

    side = VIEW_SIDE_RANGE[1]
    while layout(n, (side, side)).width > width:
        side -= 1
    return side


@pytest.mark.parametrize("width", [1280, 1920])
def test_the_screenshot_is_rendered_at_the_chosen_width_whatever_the_window(laptop, tmp_path, width):
    page = laptop
    shown_side = state(page, "view_full")                   # what the laptop's views are drawn at
    if width != 1920:                                        # the default needs no choice
        page.locator("#ctl-export_width .v-field").click()
        page.get_by_role("option", name=f"{width} px").click()
        page.wait_for_function(f"() => window.trame.state.get('export_width') === {width}")
    image = download(page, "#screenshot", tmp_path / "shot.png")
    side = largest_fitting_side(width, 2)
    assert image.size[0] == layout(2, (side, side)).width and width - 6 <= image.size[0] <= width
    assert side > shown_side                                  # more than the screen had
    scene = read_scene(tmp_path / "shot.png")
    assert scene.view.size == (side, side) and scene.with_(view=BASE.view) == BASE
    assert page.inner_text("#export-note").startswith(
        f"last screenshot: {image.size[0]} × {image.size[1]} pixels, panels {side} × {side}")
    # rendered, not scaled up: the core's own frames at that size, as `explorer render` makes them
    again = tmp_path / "again.png"
    subprocess.run([sys.executable, "-m", "explorer", "render", str(tmp_path / "shot.png"), "-o", str(again)],
                   check=True, capture_output=True, timeout=180)
    assert np.array_equal(np.asarray(image.convert("RGB")), np.asarray(Image.open(again).convert("RGB")))


def test_the_app_bar_button_exports_a_full_hd_slide_with_the_difference_view(laptop, tmp_path):
    page = laptop
    page.evaluate("window.trame.state.update({show_diff: true})")      # setup: three panels
    page.wait_for_selector("#view-diff")
    image = download(page, "#toolbar-screenshot", tmp_path / "shot.png")
    side = largest_fitting_side(1920, 3)
    assert image.size[0] == layout(3, (side, side), footer=True).width <= 1920
    assert read_scene(tmp_path / "shot.png").view.size == (side, side)
