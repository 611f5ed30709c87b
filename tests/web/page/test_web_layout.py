"""The page's layout on classroom screens, in headless Chromium (explorer.web.page: layout, views,
lessons, classbar; static/explorer.css and explorer.js).

With a lesson open the views stay the largest thing on screen and the step's task is in sight
together with both views: on a 1366×768 laptop, on a 1920×1080 screen, on a 1280×720 projector
with the controls opened over the views, and on a laptop zoomed to 200 % (683×384 CSS px at two
device pixels each) without sideways scrolling.  Then the keyboard (skip link, the probe moved
pixel by pixel and announced), the start (placeholders while the compiler warms up), the wording
of the class bars, and the small things: the model menus on the view titles, the shading
frequency on one line, the numbered lesson picker.
"""

from __future__ import annotations

import pytest
from helpers.browser import BASE, set_state, settle, shown_scene, state
from helpers.server import start_server

from explorer.core.limits import VIEW_SIDE_RANGE
from explorer.io.scenelink import scene_to_url_param

pytestmark = pytest.mark.browser

#: Lesson 7 shows both views (Phong and Blinn-Phong); its picker entry.
LESSON_7 = "the halfway vector"

#: Element boxes in CSS pixels (x, y, width, height), the window, what scrolls.
BOXES = """() => { const box = s => { const e = document.querySelector(s); if (!e) return null;
    const r = e.getBoundingClientRect(); return {x: r.x, y: r.y, w: r.width, h: r.height}; };
  const d = document.documentElement;
  return {a: box('#img-a'), b: box('#img-b'), task: box('.lesson-task'), now: box('#lesson-now'),
          side: box('#content-side'), drawer: box('#drawer'), vw: d.clientWidth, vh: d.clientHeight,
          scroll_w: d.scrollWidth, natural: document.querySelector('#img-a').naturalWidth}; }"""

#: Every icon glyph inside ``selector`` that is shown: its class and whether the font drew one.
GLYPHS = """sel => Array.from(document.querySelectorAll(sel + ' .v-icon')).filter(i => i.offsetParent)
  .map(i => ({cls: i.className, glyph: getComputedStyle(i, '::before').content,
              w: i.getBoundingClientRect().width}))"""


@pytest.fixture
def open_page(browser, explorer_server):
    """A teacher's page of its own size (and device pixel ratio), the views settled on BASE."""
    contexts = []

    def open_(width: int, height: int, dpr: float = 1.0, drawer: bool = True):
        context = browser.new_context(viewport={"width": width, "height": height}, device_scale_factor=dpr)
        contexts.append(context)
        page = context.new_page()
        page.goto(explorer_server.teacher_url + "&scene=" + scene_to_url_param(BASE))
        page.wait_for_function("() => window.trame && window.trame.state "
                               "&& window.trame.state.get('scene_seq')")
        page.evaluate("window.trame.trigger('lesson_close')")
        page.evaluate("window.trame.trigger('clear_probe')")
        # setup, not under test: the shared server's page state back to its defaults
        set_state(page, projector=False, show_diff=False, show_clipped=False, lock="off",
                  view_max=VIEW_SIDE_RANGE[1], open_panels=["material"])
        page.evaluate("window.trame.trigger('scene_link')")   # answered after the projector's change,
        set_state(page, drawer=drawer)                          # which opens the drawer
        settle(page, lambda shown: shown == BASE)
        return page

    yield open_
    for context in contexts:
        context.close()


def open_lesson_7(page) -> None:
    """Lesson 7 from the app bar's picker, as a teacher opens it."""
    page.click("#lesson-picker")
    page.locator("#lesson-list .v-list-item", has_text=LESSON_7).click()
    page.wait_for_selector("#lesson .lesson-task")
    settle(page)


def inside(box: dict, vw: float, vh: float) -> bool:
    """``box`` lies wholly in the window (vw × vh CSS px)."""
    return (box["x"] >= 0 and box["y"] >= 0
            and box["x"] + box["w"] <= vw + 0.5 and box["y"] + box["h"] <= vh + 0.5)


def assert_lesson_beside_the_views(page, least: float, task: bool = True) -> dict:
    """Both views at least ``least`` CSS px and wholly on the screen, the lesson column beside them
    (not over them), no sideways scrolling; with ``task`` the step's first task wholly in sight too."""
    boxes = page.evaluate(BOXES)
    vw, vh = boxes["vw"], boxes["vh"]
    for view in ("a", "b"):
        box = boxes[view]
        assert box is not None and min(box["w"], box["h"]) >= least, (view, box, least)
        assert inside(box, vw, vh), (view, box, vw, vh)
    side = boxes["side"]
    assert side["x"] >= boxes["b"]["x"] + boxes["b"]["w"] and side["x"] + side["w"] <= vw + 0.5, boxes
    assert boxes["scroll_w"] <= vw, f"the page scrolls sideways: {boxes['scroll_w']} > {vw}"
    if task:
        assert inside(boxes["task"], vw, vh), boxes
        now, task = boxes["now"], boxes["task"]   # not cut off by the lesson's own column either
        assert now["y"] <= task["y"] and task["y"] + task["h"] <= now["y"] + now["h"] + 0.5, boxes
    return boxes


def assert_glyphs(page, selector: str) -> None:
    """Every shown icon in ``selector`` has a glyph of the icon font (not an empty box)."""
    icons = page.evaluate(GLYPHS, selector)
    assert icons, f"no icon shown in {selector}"
    blank = [i for i in icons if i["glyph"] in ("none", "normal", '""') or i["w"] < 8]
    assert blank == [], blank


# --- a lesson beside the views on every classroom screen ----------------------------------------------

@pytest.mark.parametrize(("width", "height", "least"), [(1366, 768, 300), (1920, 1080, 500)])
def test_a_lesson_leaves_both_views_large_and_its_task_in_sight(open_page, width, height, least):
    page = open_page(width, height)
    open_lesson_7(page)
    boxes = assert_lesson_beside_the_views(page, least)
    assert boxes["drawer"]["x"] >= 0                         # with the controls beside them
    assert state(page, "view_full") == round(boxes["a"]["w"])   # rendered at the size shown
    assert_glyphs(page, "#lesson")                           # the task's state, the step buttons
    assert_glyphs(page, "#views")                            # the model menus' arrows
    assert page.locator(".lesson-task .lesson-task-icon").first.evaluate(
        "e => e.classList.contains('mdi-checkbox-blank-circle-outline')")      # open: not done yet


def test_a_new_step_brings_its_text_to_the_top_of_the_lesson_column(open_page):
    page = open_page(1366, 768)
    open_lesson_7(page)
    assert page.evaluate("() => document.querySelector('#lesson-read').scrollTop") == 0   # the intro first
    page.click("#lesson-next")
    page.wait_for_function("() => window.trame.state.get('lesson').step_index === 1")
    page.wait_for_function("""() => { const read = document.querySelector('#lesson-read');
        const step = document.querySelector('#lesson-step').getBoundingClientRect();
        const box = read.getBoundingClientRect();
        return read.scrollTop > 0 && Math.abs(step.top - box.top) < 2; }""")
    assert "2." in page.inner_text("#lesson-step").split("\n")[0]              # the second step's title
    assert_lesson_beside_the_views(page, 300)
    page.click("#lesson-previous")
    page.wait_for_function("() => window.trame.state.get('lesson').step_index === 0")


def test_in_projector_mode_the_controls_open_over_the_views_not_beside(open_page):
    page = open_page(1280, 720)
    open_lesson_7(page)
    page.click("#projector-toggle")
    page.wait_for_function("() => window.trame.state.get('projector') === true")
    settle(page)
    before = assert_lesson_beside_the_views(page, 300)
    page.click("#toolbar-drawer")                            # the controls, from the menu button
    page.wait_for_function("() => window.trame.state.get('drawer') === true")
    page.wait_for_timeout(600)                               # the drawer's slide and a layout pass
    settle(page)
    after = assert_lesson_beside_the_views(page, 300)
    assert after["drawer"]["x"] == 0 and after["drawer"]["w"] >= 300          # open, on the screen
    assert after["a"] == before["a"] and after["b"] == before["b"]              # the views did not move
    assert page.locator("#ctl-ka [role=slider]").is_visible()
    page.mouse.click(1200, 700)                              # a click beside it closes it
    page.wait_for_function("() => window.trame.state.get('drawer') === false")


def test_at_200_percent_zoom_nothing_scrolls_sideways_and_the_views_stay_150_px(open_page):
    page = open_page(683, 384, dpr=2, drawer=False)          # a 1366×768 laptop zoomed to 200 %
    open_lesson_7(page)
    boxes = assert_lesson_beside_the_views(page, 150, task=False)
    assert boxes["natural"] == round(2 * boxes["a"]["w"])    # two device pixels per CSS pixel
    page.click("#toolbar-drawer")                            # the controls lie over the page
    page.wait_for_function("() => window.trame.state.get('drawer') === true")
    page.wait_for_timeout(600)
    settle(page)
    assert page.evaluate(BOXES)["a"] == boxes["a"]
    assert page.evaluate("() => document.documentElement.scrollWidth") <= 683


def test_a_page_opened_on_a_narrow_window_starts_with_the_controls_closed(open_page):
    page = open_page(900, 700)                               # the fixture opened them (shared state)
    page.reload()
    page.wait_for_function("() => window.trame && window.trame.state "
                           "&& document.documentElement.dataset.role")
    page.wait_for_function("() => window.trame.state.get('drawer') === false")
    settle(page)
    assert page.evaluate("() => document.querySelector('#img-a').getBoundingClientRect().x") < 100


@pytest.mark.slow
def test_a_4k_projector_gets_views_rendered_above_1024(open_page):
    page = open_page(3840, 2160)
    page.click("#projector-toggle")
    page.wait_for_function("() => window.trame.state.get('projector') === true")
    settle(page, timeout=120)
    boxes = page.evaluate(BOXES)
    assert 1024 < boxes["natural"] <= VIEW_SIDE_RANGE[1]
    assert boxes["natural"] == round(boxes["a"]["w"])        # one image pixel per screen pixel
    assert boxes["a"]["w"] > 1500                            # the two views fill the 4K screen


def test_the_difference_view_keeps_its_scale_inside_it(open_page):
    page = open_page(1366, 768)
    open_lesson_7(page)
    set_state(page, show_diff=True)
    page.wait_for_selector("#img-diff")
    settle(page)
    view = page.locator("#view-diff").bounding_box()
    scale = page.locator("#view-diff .diff-scale").evaluate(
        "e => Array.from(e.children).map(c => c.getBoundingClientRect().right)")
    assert max(scale) <= view["x"] + view["width"] + 0.5
    side = page.locator("#content-side").bounding_box()
    assert view["x"] + view["width"] <= side["x"]


# --- the keyboard -------------------------------------------------------------------------------------

def test_skip_to_the_views_is_the_first_tab_stop_and_focuses_the_first_view(open_page):
    page = open_page(1366, 768)
    page.evaluate("document.activeElement && document.activeElement.blur()")
    page.keyboard.press("Tab")
    assert page.evaluate("() => document.activeElement.id") == "skip-link"
    link = page.locator("#skip-link").bounding_box()
    assert link["y"] >= 0 and link["x"] >= 0 and link["width"] > 60              # visible when focused
    assert page.locator("#skip-link").inner_text() == "skip to the views"
    page.keyboard.press("Enter")
    page.wait_for_function("() => document.activeElement && document.activeElement.id === 'img-a'")
    page.keyboard.press("Tab")                                # on from the views, not from the top
    assert page.evaluate("() => document.activeElement.closest('#views, #title-b') !== null")
    page.evaluate("document.activeElement.blur()")
    assert page.locator("#skip-link").bounding_box()["y"] < 0                   # hidden again


def probe_said(page, row: int, col: int) -> str:
    page.wait_for_function("([r, c]) => { const p = window.trame.state.get('probe');"
                           " return p && p.row === r && p.col === c; }", arg=[row, col])
    page.wait_for_function("t => document.querySelector('#probe-said').innerText.includes(t)",
                           arg=f"row {row}, column {col}")
    return page.inner_text("#probe-said")


def test_the_probe_moves_one_pixel_or_ten_from_the_keyboard_and_is_announced(open_page):
    page = open_page(1366, 768)
    page.focus("#img-a")
    page.keyboard.press("Enter")
    side = state(page, "view_full")
    row = col = side // 2
    probe_said(page, row, col)
    page.keyboard.press("Shift+ArrowRight")
    probe_said(page, row, col + 1)
    page.keyboard.press("Shift+ArrowUp")
    probe_said(page, row - 1, col + 1)
    page.keyboard.press("Shift+Alt+ArrowLeft")
    probe_said(page, row - 1, col + 1 - 10)
    page.keyboard.press("Control+Shift+ArrowDown")
    said = probe_said(page, row + 9, col - 9)
    probe = state(page, "probe")                              # the server's probe of that pixel
    total = [r for r in probe["rows"] if r[0].startswith("E = ")][-1]
    assert said == f"probe at row {row + 9}, column {col - 9}: {total[0]} = {total[1]}"
    assert page.get_attribute("#probe-said", "aria-live") == "polite"
    assert shown_scene(page).camera == BASE.camera                               # nothing orbited


# --- small things -------------------------------------------------------------------------------------

def test_each_views_title_opens_its_model_menu(open_page):
    page = open_page(1366, 768)
    page.click("#title-b")
    page.locator("#model-list-b .v-list-item", has_text="Phong with W(α)").click()
    page.wait_for_function("() => window.trame.state.get('model_b') === 'phong-fresnel'")
    settle(page, lambda scene: scene.view.models == ("phong", "phong-fresnel"))
    assert page.inner_text("#title-b") == "Phong with W(α)"
    page.click("#title-b")
    page.locator("#model-list-b .v-list-item", has_text="Blinn-Phong").click()
    settle(page, lambda scene: scene.view.models == ("phong", "blinn-phong"))
    assert page.get_attribute("#title-a", "aria-haspopup") in ("menu", "true")


def test_the_shading_frequencies_sit_on_one_line_at_1366(open_page):
    page = open_page(1366, 768)
    set_state(page, open_panels=["mesh"])
    page.wait_for_selector("#ctl-shading .v-btn")
    page.wait_for_timeout(400)
    buttons = page.locator("#ctl-shading .v-btn").evaluate_all(
        "bs => bs.map(b => { const r = b.getBoundingClientRect(); return [b.innerText, r.top, r.right]; })")
    assert len(buttons) == 3 and len({round(top) for _, top, _ in buttons}) == 1, buttons
    assert max(right for _, _, right in buttons) <= page.locator("#drawer").bounding_box()["width"]


def test_the_lesson_picker_is_numbered_and_its_tooltip_leaves_the_list_free(open_page):
    page = open_page(1366, 768)
    page.hover("#lesson-picker")
    page.wait_for_selector(".v-tooltip .v-overlay__content:has-text('Open a lesson')")
    page.click("#lesson-picker")
    items = page.locator("#lesson-list .v-list-item")
    items.first.wait_for()
    page.wait_for_timeout(500)                               # the tooltip's closing transition
    titles = items.all_inner_texts()
    assert [t.split(".", 1)[0] for t in titles] == [str(n) for n in range(1, len(titles) + 1)]
    first = items.first.bounding_box()
    for tip in page.locator(".v-tooltip .v-overlay__content").all():
        if tip.is_visible():
            box = tip.bounding_box()
            assert (box["y"] + box["height"] <= first["y"] or box["y"] >= first["y"] + first["height"]
                    or box["x"] + box["width"] <= first["x"] or box["x"] >= first["x"] + first["width"]), box
    page.keyboard.press("Escape")


# --- the start -----------------------------------------------------------------------------------------

PLACEHOLDERS = """() => { const d = document.documentElement;
  const shown = Array.from(document.querySelectorAll('img')).filter(i => i.offsetParent);
  return {placeholders: Array.from(document.querySelectorAll('.view-placeholder'))
            .filter(p => p.offsetParent).map(p => { const r = p.getBoundingClientRect();
              return {w: r.width, h: r.height, text: p.innerText}; }),
          broken: shown.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.id || i.className),
          scroll_w: d.scrollWidth, vw: d.clientWidth,
          overflowing: Array.from(document.querySelectorAll('#views .view *')).filter(e =>
            e.scrollWidth > e.clientWidth + 1 && getComputedStyle(e).overflowX === 'visible'
            && e.getBoundingClientRect().right > e.closest('.view').getBoundingClientRect().right + 1)
            .map(e => e.className)}; }"""


@pytest.mark.slow
def test_while_warming_up_the_views_are_placeholders_not_broken_images(browser, monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))      # nothing compiled yet: a fresh install
    server = start_server()
    try:
        context = browser.new_context(viewport={"width": 1366, "height": 768})
        page = context.new_page()
        page.goto(server.teacher_url)
        page.wait_for_selector("#placeholder-a", timeout=60_000)
        seen = 0
        while not state(page, "img_a") and seen < 20:        # the first seconds, looked at often
            facts = page.evaluate(PLACEHOLDERS)
            if state(page, "img_a"):
                break
            assert facts["broken"] == [] and facts["overflowing"] == [], facts
            assert facts["scroll_w"] <= facts["vw"], facts
            assert len(facts["placeholders"]) == 2, facts
            # "warming up …" while the loops compile, then "rendering …" until the first frame
            # (which one the page shows first depends on how quickly this machine compiles)
            assert all(p["w"] > 300 and abs(p["w"] - p["h"]) < 1
                       and p["text"].strip() in ("warming up …", "rendering …")
                       for p in facts["placeholders"]), facts
            seen += 1
            page.wait_for_timeout(250)
        assert seen > 0, "the first frame came before the page could look"
        page.wait_for_function("() => window.trame.state.get('img_a')", timeout=120_000)
        page.wait_for_selector("#placeholder-a", state="detached")
        assert page.locator("#img-a").is_visible()
        context.close()
    finally:
        server.stop()


# --- the class bars --------------------------------------------------------------------------------

@pytest.mark.slow
def test_one_student_is_singular_and_a_students_explorer_says_it_is_theirs(browser):
    server = start_server("--sessions", "2", "--idle-timeout", "120")
    contexts = []

    def open_(url: str, role: str):
        context = browser.new_context(viewport={"width": 1366, "height": 768})
        contexts.append(context)
        page = context.new_page()
        page.goto(url)
        page.wait_for_function("r => document.documentElement.dataset.role === r", arg=role, timeout=60_000)
        page.wait_for_function("() => window.trame && window.trame.state", timeout=60_000)
        return page

    try:
        teacher = open_(server.teacher_url, "teacher")
        student = open_(server.student_url, "student")
        own = student.locator("#own-explorer")
        own.wait_for(timeout=60_000)
        assert own.inner_text().strip() == "your own explorer"
        box, bar = own.bounding_box(), student.locator("#toolbar").bounding_box()
        assert bar["y"] <= box["y"] and box["y"] + box["height"] <= bar["y"] + bar["height"]    # app bar
        assert teacher.locator("#own-explorer").count() == 0
        teacher.wait_for_function("() => document.querySelector('#class-students').innerText.trim() "
                                  "=== '1 student'", timeout=60_000)
        open_(server.student_url, "student")
        teacher.wait_for_function("() => document.querySelector('#class-students').innerText.trim() "
                                  "=== '2 students'", timeout=60_000)
    finally:
        for context in contexts:
            context.close()
        server.stop()
