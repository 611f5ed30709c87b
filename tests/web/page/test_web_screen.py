"""What the class sees, checked on the screen in headless Chromium (issue 18): the app bar's glyphs,
views sized to the first screen and never upscaled, projector mode wholly on the screen, short
accessible names and key steps that change the picture, the keyboard, axe-core's WCAG 2.1 A/AA
rules, the warm start and the screenshots script.

The server is the session's shared one (``explorer_server``); every page opens a scene link, so it
starts from the same scene whatever ran before.
"""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest
from helpers.browser import (
    ALL_PANELS,
    BASE,
    non_blank,
    on_screen,
    pixels,
    set_state,
    settle,
    shown_scene,
    state,
)
from PIL import Image

import explorer as ex
from explorer.core.limits import VIEW_SIDE_RANGE
from explorer.io.scenelink import scene_to_url_param

pytestmark = pytest.mark.browser

#: Every button of the app bar, by id.
TOOLBAR = ("toolbar-drawer", "lesson-picker", "toolbar-screenshot", "toolbar-reset-camera",
           "projector-toggle")

BUTTONS_JS = """(selector) => Array.from(document.querySelectorAll(selector)).map(b => {
  const r = b.getBoundingClientRect(), icon = b.querySelector('.v-icon');
  const glyph = icon ? getComputedStyle(icon, '::before').content : 'none';
  const ir = icon ? icon.getBoundingClientRect() : {width: 0, height: 0};
  const hit = document.elementFromPoint(r.x + r.width / 2, r.y + r.height / 2);
  return {id: b.id, label: b.getAttribute('aria-label') || b.innerText.trim(), width: r.width,
          height: r.height, glyph, icon: ir.width * ir.height, mine: !!hit && b.contains(hit)}; })"""

BOXES_JS = """() => Array.from(document.querySelectorAll('.view-img')).map(i => {
  const r = i.getBoundingClientRect();
  return {id: i.id, x: r.x, y: r.y, right: r.right, bottom: r.bottom, width: r.width, height: r.height,
          natural: i.naturalWidth, naturalHeight: i.naturalHeight}; })"""

AXE_RULES = {"runOnly": {"type": "tag", "values": ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa"]}}


@pytest.fixture
def open_page(browser, explorer_server):
    """``open_page(width, height, scene=BASE)``: the teacher's page in a window of that size, settled."""
    contexts = []

    def open_(width: int, height: int, scene: ex.Scene = BASE, dpr: float = 1):
        context = browser.new_context(viewport={"width": width, "height": height}, device_scale_factor=dpr)
        contexts.append(context)
        pg = context.new_page()
        pg.goto(explorer_server.teacher_url + "&scene=" + scene_to_url_param(scene))
        pg.wait_for_function("() => window.trame && window.trame.state "
                             "&& window.trame.state.get('scene_seq')")
        pg.evaluate("window.trame.trigger('lesson_close')")
        pg.evaluate("window.trame.trigger('clear_probe')")
        # setup, not under test: the shared server's page state back to its defaults
        set_state(pg, projector=False, drawer=True, show_diff=False, show_clipped=False, lock="off",
                  view_max=1024)
        settle(pg, lambda shown: shown == scene)
        return pg

    yield open_
    for context in contexts:
        context.close()


def toolbar_bottom(page) -> float:
    box = page.locator("#toolbar").bounding_box()
    return box["y"] + box["height"]


def projector_on(page) -> None:
    page.click("#projector-toggle")
    page.wait_for_function("() => window.trame.state.get('projector') === true")
    page.mouse.move(5, page.viewport_size["height"] - 5)        # the tooltip closes
    settle(page)


def assert_views_on_screen(page, min_width: float) -> list[dict]:
    """Every view wholly inside the window below the app bar, at least ``min_width`` wide, square,
    rendered at its size on the screen (device pixels, up to the core's limit) and never shown
    larger than its pixels."""
    width, height = page.viewport_size["width"], page.viewport_size["height"]
    top = toolbar_bottom(page)
    dpr = page.evaluate("window.devicePixelRatio")
    boxes = page.evaluate(BOXES_JS)
    assert boxes
    for b in boxes:
        assert b["x"] >= 0 and b["right"] <= width and b["y"] >= top and b["bottom"] <= height, b
        assert b["width"] >= min_width, b
        assert abs(b["width"] - b["height"]) <= 1, b
        assert b["natural"] >= min(b["width"] * dpr, VIEW_SIDE_RANGE[1]) - 0.5, b
        assert b["natural"] >= b["width"] and b["natural"] == state(page, "view_full"), b
    return boxes


# --- the app bar -----------------------------------------------------------------------------------

def test_every_app_bar_button_shows_its_glyph_and_nothing_covers_the_app_bar(open_page):
    page = open_page(1366, 768)
    assert page.evaluate("document.fonts.check('24px \"Material Design Icons\"')")
    buttons = {b["id"]: b for b in page.evaluate(BUTTONS_JS, "#toolbar .v-btn")}
    assert set(TOOLBAR) <= set(buttons)
    for b in buttons.values():
        assert b["glyph"] not in ("none", "normal", '""'), b            # the icon font's character
        assert b["icon"] > 100 and b["width"] >= 24 and b["height"] >= 24, b
        assert b["mine"], f"something covers {b['id']}"
        assert b["label"], b
    # other icon buttons of the page (light, link, lesson): glyphs too
    others = page.evaluate(BUTTONS_JS, "#main .v-btn--icon, #drawer .v-btn--icon")
    assert len(others) >= 1 and all(b["glyph"] not in ("none", "normal", '""') for b in others), others
    # the bar is not covered anywhere, and the views start below it
    bar = page.locator("#toolbar").bounding_box()
    covered = page.evaluate("""(bar) => { const out = [];
        for (let x = 4; x < bar.width; x += 40) {
          const e = document.elementFromPoint(x, bar.y + bar.height / 2);
          if (!e || !e.closest('#toolbar')) out.push(x); } return out; }""", bar)
    assert covered == []
    assert all(b["y"] >= toolbar_bottom(page) for b in page.evaluate(BOXES_JS))
    # a tooltip still explains each button
    page.hover("#projector-toggle")
    page.wait_for_selector("[role=tooltip]:visible:has-text('Projector mode')")


# --- views sized to the screen ---------------------------------------------------------------------

@pytest.mark.parametrize(("width", "height", "least"), [(1366, 768, 420), (1920, 1080, 600)])
def test_both_views_fill_the_first_screen_and_are_never_upscaled(open_page, width, height, least):
    page = open_page(width, height)
    boxes = assert_views_on_screen(page, least)
    assert [b["id"] for b in boxes] == ["img-a", "img-b"]
    for key in ("img_a", "img_b"):
        assert pixels(page, key).shape == (state(page, "view_full"),) * 2 + (3,)
    for view in ("a", "b"):                                     # the timing line too
        assert page.locator(f"#time-{view}").bounding_box()["y"] < height


def test_a_hidpi_screen_gets_its_device_pixels_up_to_the_limit(open_page):
    page = open_page(1366, 768, dpr=2)                      # 936 device pixels a side: crisp
    assert [b["natural"] for b in assert_views_on_screen(page, 420)] == [936, 936]
    set_state(page, view_max=VIEW_SIDE_RANGE[1])            # the menu's largest: the core's limit
    page.set_viewport_size({"width": 1920, "height": 1080})   # 1490 wanted: under the core's 2048
    settle(page, lambda _: state(page, "view_full") == 1490)
    boxes = assert_views_on_screen(page, 600)               # shown at the view's size, not at 512
    assert all(b["natural"] == 1490 for b in boxes)
    set_state(page, view_max=1024)                          # the menu's 1024: at most 1 CSS px a pixel
    settle(page, lambda _: state(page, "view_full") == 1024)
    assert all(b["natural"] == 1024 and 600 <= b["width"] <= 1024 for b in page.evaluate(BOXES_JS))


@pytest.mark.slow
def test_the_views_follow_the_window_and_the_layout(open_page):
    page = open_page(1366, 768)
    small = state(page, "view_full")
    page.set_viewport_size({"width": 1920, "height": 1080})
    settle(page, lambda _: state(page, "view_full") != small)
    assert state(page, "view_full") > small + 100
    assert_views_on_screen(page, 600)
    if not page.locator("#ctl-show_diff input").is_visible():   # the display card, opened by a click
        page.locator("#panel-display .panel-title").click()
    page.locator("#ctl-show_diff input").check()                # three views share the row
    page.wait_for_selector("#img-diff")
    settle(page)
    assert len(assert_views_on_screen(page, 400)) == 3
    for view in ("#img-a", "#img-b", "#img-diff"):              # each painted on the screen
        non_blank(page, view)
    if not page.locator("#ctl-view_max").is_visible():          # the viewer card, opened by a click
        page.locator("#panel-viewer .panel-title").click()
    page.locator("#ctl-view_max .v-field").click()              # the menu caps the size
    page.get_by_role("option", name="384 × 384").click()
    settle(page, lambda _: state(page, "view_full") == 384)
    assert all(b["natural"] == 384 and b["width"] <= 384 for b in page.evaluate(BOXES_JS))
    for view in ("#img-a", "#img-b"):
        assert non_blank(page, view).shape[1] <= 385


# --- projector mode --------------------------------------------------------------------------------

@pytest.mark.parametrize(("width", "height"), [(1280, 720), (1920, 1080), (3840, 2160)])
def test_projector_mode_shows_every_view_wholly_and_not_upscaled(open_page, width, height):
    page = open_page(width, height)
    projector_on(page)
    boxes = assert_views_on_screen(page, min(0.4 * width, 0.7 * height, 1024) - 1)
    assert len(boxes) == 2
    for view in ("#img-a", "#img-b"):                               # painted, not just placed
        non_blank(page, view)
    sizes = page.evaluate("() => Array.from(document.querySelectorAll('.view-title'))"
                          ".map(e => parseFloat(getComputedStyle(e).fontSize))")
    assert min(sizes) >= 25                                         # readable from the back of the room
    assert not page.locator("#drawer").is_visible() or page.locator("#drawer").bounding_box()["x"] < 0
    page.click("#toolbar-drawer")                                   # the controls: one click away
    page.wait_for_function("() => window.trame.state.get('drawer') === true")
    # the drawer slides in: wait until the k_s control is wholly inside the window and stays put
    page.wait_for_function("""() => { const r = document.querySelector('#ctl-ks').getBoundingClientRect();
        const was = window.__ksLeft; window.__ksLeft = r.left;
        return r.width > 0 && r.left >= 0 && r.right <= window.innerWidth && was === r.left; }""",
                           polling=100)
    assert page.locator("#ctl-ks").is_visible()
    non_blank(page, "#ctl-ks", least=(200, 24))                     # the slider is painted there


# --- keyboard and assistive technology -------------------------------------------------------------

SLIDERS_JS = """() => Array.from(document.querySelectorAll('.control[data-desc]')).map(c => {
  const t = c.querySelector('[role=slider]'); if (!t) return null;
  const label = c.querySelector('.v-label');
  const desc = document.getElementById(t.getAttribute('aria-describedby'));
  return {id: c.id, label: label ? label.innerText.trim() : '', name: t.getAttribute('aria-label'),
          valuetext: t.getAttribute('aria-valuetext'), description: desc ? desc.textContent : ''}; })
  .filter(Boolean)"""


@pytest.mark.slow
def test_every_slider_is_named_by_its_symbol_and_one_arrow_key_changes_its_view(open_page):
    scene = BASE.with_(material=ex.Material(color=(0.8, 0.4, 0.2), ka=0.2, kd=0.6, ks=0.3, shininess=50.0))
    page = open_page(1366, 768, scene)
    page.evaluate(f"window.trame.state.set('open_panels', {ALL_PANELS})")     # every slider there is
    for key in ("ambient_intensity", "mesh_resolution", "l0_c3"):
        page.wait_for_selector(f"#ctl-{key} [role=slider]")
    # every panel's sliders are there, named and described (explorer.js adds the ARIA words)
    page.wait_for_function("() => { const s = (" + SLIDERS_JS + ")(); return s.length >= 13 "
                           "&& s.every(x => x.name && x.valuetext && x.description); }")
    sliders = page.evaluate(SLIDERS_JS)
    assert len(sliders) >= 13
    for s in sliders:
        assert s["name"].startswith(s["label"]) and len(s["name"]) <= 40, s    # "k_d, diffuse coefficient"
        assert s["valuetext"].startswith(s["label"] + " = "), s                 # "h = 50"
        assert len(s["description"]) > len(s["name"]), s                        # the tooltip's words
    assert page.get_attribute("#ctl-h [role=slider]", "aria-valuetext") == "h = 50"
    assert page.get_attribute("#ctl-kd [role=slider]", "aria-label") == "k_d, diffuse coefficient"
    assert page.get_attribute("#ctl-h [role=slider]", "aria-label") == "h, highlight exponent"
    for view, name in (("a", "Phong view"), ("b", "Blinn-Phong view")):
        assert page.get_attribute(f"#img-{view}", "aria-label") == name
        assert "orbit" in page.inner_text("#" + page.get_attribute(f"#img-{view}", "aria-describedby"))
    for s in sliders:
        thumb = page.locator(f"#{s['id']} [role=slider]")
        before_scene, before = shown_scene(page), on_screen(page)
        at_max = thumb.get_attribute("aria-valuenow") == thumb.get_attribute("aria-valuemax")
        thumb.focus()
        page.keyboard.press("ArrowLeft" if at_max else "ArrowRight")
        after_scene = settle(page, lambda shown, b=before_scene: shown != b)
        assert not np.array_equal(on_screen(page), before), f"{s['name']}: one key step changed nothing"
        if s["id"] == "ctl-h":
            ratio = after_scene.material.shininess / before_scene.material.shininess
            assert ratio >= 1.02, ratio
    kd = shown_scene(page).material.kd
    page.locator("#ctl-kd [role=slider]").focus()
    page.keyboard.press("PageUp")                                               # ten steps
    settle(page, lambda shown: abs(shown.material.kd - (kd + 0.1)) < 1e-9, timeout=20)
    thumb = page.locator("#ctl-kd [role=slider]")                               # and no further: the
    assert float(thumb.get_attribute("aria-valuenow")) == pytest.approx(kd + 0.1)  # widget agrees
    assert settle(page).material.kd == pytest.approx(kd + 0.1)
    non_blank(page, "#img-a")                                                   # and the view is painted


def test_tab_reaches_every_control_with_a_visible_focus_ring_and_the_probe_works_by_keys(open_page):
    page = open_page(1366, 768)
    page.evaluate("document.activeElement && document.activeElement.blur()")
    seen, rings = [], []
    for _ in range(160):
        page.keyboard.press("Tab")
        info = page.evaluate("""() => { const e = document.activeElement, s = getComputedStyle(e);
            return {id: e.id || (e.closest('[id]') || {}).id, role: e.getAttribute('role'), tag: e.tagName,
                    ring: s.outlineStyle !== 'none' && parseFloat(s.outlineWidth) >= 2}; }""")
        seen.append(info["id"])
        rings.append(info)
        if info["id"] == "img-b":
            break
    for wanted in (*TOOLBAR, "ctl-kd", "ctl-h", "img-a", "img-b"):
        assert wanted in seen, f"Tab never reached #{wanted}"
    assert [r for r in rings if not r["ring"] and r["tag"] != "BODY"] == []
    # the probe from the keyboard: Enter on a focused view probes its middle, Shift + arrows move it
    # (tests/web/page/test_web_layout.py: the larger step and what is announced)
    page.focus("#img-a")
    page.keyboard.press("Enter")
    page.wait_for_selector("#probe-table")
    side = state(page, "view_full")
    probe = state(page, "probe")
    assert (probe["row"], probe["col"]) == (side // 2, side // 2) and probe["view"] == "a"
    page.keyboard.press("Shift+ArrowRight")
    page.wait_for_function("c => window.trame.state.get('probe').col > c", arg=probe["col"])
    assert state(page, "probe")["col"] == side // 2 + 1                       # one pixel of the frame
    assert shown_scene(page).camera == BASE.camera                              # it did not orbit


def test_the_page_can_be_zoomed(open_page):
    page = open_page(1366, 768)
    content = page.get_attribute("meta[name=viewport]", "content")
    assert "maximum-scale" not in content and "user-scalable" not in content, content


@pytest.mark.parametrize("case", ["main page", "lesson", "projector mode", "follower"])
def test_axe_finds_no_wcag_21_a_or_aa_violation(open_page, browser, explorer_server, case):
    from axe_playwright_python.sync_playwright import Axe

    page = open_page(1366, 768)
    if case == "lesson":
        page.click("#lesson-picker")
        page.locator("#lesson-list .v-list-item", has_text="Specular").first.click()
        page.wait_for_selector("#lesson .lesson-task")
        settle(page)
    elif case == "projector mode":
        projector_on(page)
    elif case == "follower":
        context = browser.new_context(viewport={"width": 1366, "height": 768})
        page = context.new_page()
        page.goto(explorer_server.url)
        page.wait_for_function("() => document.documentElement.dataset.role === 'follower'")
        settle(page)
    results = Axe().run(page, options=AXE_RULES)
    assert results.violations_count == 0, results.generate_report()
    if case == "follower":
        context.close()


# --- the warm start --------------------------------------------------------------------------------

@pytest.mark.slow
def test_the_first_visitor_does_not_wait_for_the_compiler(browser, monkeypatch, tmp_path):
    from helpers.server import start_server

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))      # nothing compiled yet: a fresh install
    server = start_server()
    try:
        context = browser.new_context(viewport={"width": 1366, "height": 768})
        page = context.new_page()
        page.goto(server.teacher_url)
        # the compiler takes seconds with a cold cache: the page connects meanwhile and says so
        page.wait_for_selector("#busy-message:has-text('warming up')", timeout=60_000)
        page.wait_for_function("() => window.trame && window.trame.state "
                               "&& window.trame.state.get('time_a')", timeout=120_000)
        first = state(page, "time_a")                      # the first frame this visitor sees
        settle(page)
        total = float(re.search(r"total ([\d.]+) ms", first)[1])
        assert total < 600, first                  # without the warm-up: ~3 s (numba compiling)
        assert any(tmp_path.rglob("*.nbi"))        # the warm-up compiled (and cached) the loops
        context.close()
    finally:
        server.stop()


# --- the screenshots script ------------------------------------------------------------------------

@pytest.mark.slow
def test_the_screenshots_script_saves_every_state(tmp_path):
    from explorer.benchmarks.screens import SHOTS

    done = subprocess.run([sys.executable, "-m", "explorer.benchmarks.screens", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    for shot in SHOTS:
        path = tmp_path / f"{shot.name}.png"
        assert path.name in done.stdout
        image = np.asarray(Image.open(path).convert("RGB")).astype(int)
        assert image.shape == (round(shot.height * shot.dpr), round(shot.width * shot.dpr), 3)
        assert image.std() > 20 and len(np.unique(image.reshape(-1, 3)[::97], axis=0)) > 50, shot.name
        # the views are there: a dark square with a lit object, not a blank page
        assert (image.sum(axis=2) < 30).mean() > 0.05 and (image[..., 0] > 120).mean() > 0.01, shot.name
