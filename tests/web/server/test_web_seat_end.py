"""When a student's seat ends (``explorer serve --sessions``), in headless Chromium: the page says
why and starts again, in a new explorer process, with the student's last scene; and a share link
opened on the class's address opens in the student's own explorer, whatever lesson step the
teacher sent.

The tests run on one class of their own with a short idle timeout; each looks at the page (the
card ``explorer/web/page/static/seatend.js`` shows, the scene read back from the new seat) and at
the processes (children of the class's server, read from ``/proc``).  The last one ends the class.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
from helpers.server import start_server

import explorer as ex
from explorer.io.scenelink import scene_from_url_param, scene_to_url_param

pytestmark = [pytest.mark.browser, pytest.mark.slow]       # a class of its own, a process per student

IDLE = 15             # --idle-timeout (s): a hidden page's explorer ends after it (a visible one beats: 5 s)
SEATS = 3
#: The page shows its views at the size it measured, and the scene it has now.
READY = """() => { const s = window.trame && window.trame.state;
  if (!s || !s.get('img_a') || s.get('busy') || s.get('refining')) return false;
  const i = document.querySelector('#img-a');
  return i && i.complete && i.naturalWidth > 0 && i.getAttribute('src') === s.get('img_a')
         && s.get('shown_seq') === s.get('scene_seq'); }"""
#: The page is hidden (another tab in front): it sends nothing, as a real hidden tab.
HIDE = """() => { Object.defineProperty(document, 'visibilityState', {value: 'hidden'});
                  document.dispatchEvent(new Event('visibilitychange')); }"""
#: A scene that is neither the teacher's nor a lesson's: a student's own.
MINE = ex.Scene(mesh=ex.MeshSpec("torus", resolution=40),
                material=ex.Material(ka=0.1, kd=0.45, ks=0.45, shininess=12.0),
                lights=(ex.PointLight(position=(-2.0, 3.0, 3.0)),),
                view=ex.ViewOptions(size=(256, 256)))


def children(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (zombies not counted: they have ended)."""
    out = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.add(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def wait_until(condition, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s: {what}")
        time.sleep(0.2)


def close(context, server, before: set[int]) -> None:
    """Close a student's browser and wait until the seats it took are given back (the next test
    needs one)."""
    mine = children(server.proc.pid) - before
    context.close()
    wait_until(lambda: not any(alive(p) for p in mine), 60, "a closed page's explorer ends")


def scene_now(page) -> ex.Scene:
    """The scene the student's explorer has now (read back from it, as a link)."""
    return scene_from_url_param(page.evaluate("window.trame.trigger('scene_link')"))


@pytest.fixture(scope="module")
def server():
    srv = start_server("--sessions", str(SEATS), "--idle-timeout", str(IDLE))
    yield srv
    srv.stop()


def open_student(browser, server, query: str = "", viewport=(1366, 768)):
    """A student's page at the class's address with the class code (and ``query``, e.g. a scene
    link) in a browser of its own, and the pid of the explorer process it got."""
    context = browser.new_context(viewport={"width": viewport[0], "height": viewport[1]})
    page = context.new_page()
    before = children(server.proc.pid)
    response = page.goto(server.student_url + query)
    assert response is not None and response.status == 200
    return context, page, seat_of(page, server, before)


def seat_of(page, server, before: set[int]) -> int:
    """Wait until ``page`` is a student's page showing its views; the one new process is its seat."""
    page.wait_for_function("() => document.documentElement.dataset.role === 'student'", timeout=60_000)
    page.wait_for_function(READY, timeout=120_000)
    new = children(server.proc.pid) - before
    assert len(new) == 1, f"expected one new explorer process, found {new}"
    return new.pop()


def make_it_mine(page) -> ex.Scene:
    """What a student does: k_s up six steps with the keyboard and the camera orbited; the scene
    their explorer has then."""
    ks = page.evaluate("window.trame.state.get('ks')")
    page.locator("#ctl-ks [role=slider]").focus()
    for _ in range(6):
        page.keyboard.press("ArrowRight")
    page.wait_for_function(f"() => window.trame.state.get('ks') > {ks} + 0.04")
    page.evaluate("window.trame.trigger('orbit', [30, 8])")
    deadline = time.monotonic() + 60
    while (scene := scene_now(page)).material.ks <= ks + 0.04:     # the page sends its state soon
        assert time.monotonic() < deadline, f"the explorer never got k_s > {ks + 0.04}: {scene}"
        page.wait_for_timeout(200)
    page.wait_for_function(READY, timeout=60_000)
    assert scene_now(page) == scene
    return scene


def the_card(page, timeout: float) -> dict:
    """Wait for the card saying the seat ended; what it says, and where the focus is."""
    page.wait_for_selector("#seat-end", state="visible", timeout=timeout * 1000)
    return page.evaluate("""() => {
        const q = (s) => document.querySelector(s), box = q('.seat-end-card').getBoundingClientRect();
        const restore = q('#seat-end-restore');
        return { title: q('#seat-end-title').innerText, reason: q('#seat-end-reason').innerText,
                 restore: !!restore && !restore.hidden && restore.getBoundingClientRect().width > 0,
                 focused: document.activeElement && document.activeElement.id,
                 inside: box.left >= 0 && box.top >= 0 && box.right <= innerWidth
                         && box.bottom <= innerHeight,
                 text_px: parseFloat(getComputedStyle(q('#seat-end-reason')).fontSize),
                 covers: q('#seat-end').getBoundingClientRect().width === innerWidth }; }""")


def test_an_idle_seat_says_why_and_starts_again_with_the_students_scene(browser, server):
    start = children(server.proc.pid)
    context, page, pid = open_student(browser, server)
    try:
        mine = make_it_mine(page)
        page.evaluate(HIDE)
        card = the_card(page, IDLE + 60)
        assert card["title"] == "Your explorer has closed"
        assert f"after {IDLE} seconds without use" in card["reason"]
        assert card["restore"] and card["focused"] == "seat-end-restore"    # Enter starts again
        assert card["inside"] and card["covers"] and card["text_px"] >= 16     # readable on a laptop
        wait_until(lambda: not alive(pid), 30, "the idle explorer's process ends")
        before = children(server.proc.pid)
        page.keyboard.press("Enter")
        again = seat_of(page, server, before)
        assert again != pid
        assert scene_now(page) == mine
        assert page.locator("#seat-end").count() == 0
    finally:
        close(context, server, start)


def test_a_lost_explorer_says_so_and_starts_again_with_the_scene_the_page_showed(browser, server):
    """The process killed (nothing could tell the page): the page says the connection was lost,
    and the scene it kept (the views' last settled scene) comes back in a new seat."""
    start = children(server.proc.pid)
    context, page, pid = open_student(browser, server)
    try:
        mine = make_it_mine(page)
        kept = "() => sessionStorage.getItem('explorer-last-scene')"
        page.wait_for_function(f"p => ({kept})() === p", arg=scene_to_url_param(mine), timeout=30_000)
        os.kill(pid, signal.SIGKILL)
        card = the_card(page, 30)
        assert card["title"] == "The connection to your explorer was lost"
        assert card["restore"]
        before = children(server.proc.pid)
        page.click("#seat-end-restore")
        seat_of(page, server, before)
        assert scene_now(page) == mine
    finally:
        close(context, server, start)


def test_a_link_opened_on_the_class_address_shows_its_scene_in_the_students_explorer(browser, server):
    """The teacher sent a lesson step; a student opens a share link without the token: their own
    explorer shows the link's scene, and the lesson card the teacher's step."""
    teacher_context = browser.new_context(viewport={"width": 1400, "height": 1000})
    teacher = teacher_context.new_page()
    teacher.goto(server.teacher_url)
    teacher.wait_for_function(READY, timeout=120_000)
    lesson = teacher.evaluate("window.trame.state.get('lessons_catalogue')")[0]["value"]
    teacher.evaluate("id => window.trame.state.set('lesson_pick', id)", lesson)
    teacher.wait_for_function("id => window.trame.state.get('lesson').lesson_id === id", arg=lesson)
    teacher.evaluate("window.trame.trigger('lesson_next')")
    teacher.wait_for_function("() => window.trame.state.get('lesson').step_index === 1")
    teacher.wait_for_function(READY, timeout=60_000)
    teacher.click("#class-send")
    teacher.wait_for_function("() => window.trame.state.get('class_note').includes('sent to the class')")
    teachers = scene_now(teacher)
    teacher_context.close()
    link = scene_to_url_param(MINE)
    linked = scene_from_url_param(link)
    assert linked != teachers
    start = children(server.proc.pid)
    context, page, _ = open_student(browser, server, "&scene=" + link)
    try:
        page.wait_for_function("id => { const l = window.trame.state.get('lesson');"
                               " return l && l.lesson_id === id && l.step_index === 1; }", arg=lesson,
                               timeout=60_000)
        page.wait_for_timeout(1500)                 # anything the step would still show, it has
        page.wait_for_function(READY, timeout=60_000)
        assert scene_now(page) == linked
    finally:
        close(context, server, start)


def test_the_class_ending_says_so_on_a_projector_too(browser, server):
    context, page, _ = open_student(browser, server, viewport=(1280, 720))
    try:
        page.click("#projector-toggle")
        page.wait_for_function("() => window.trame.state.get('projector') === true")
        server.stop()                                # the teacher stops the class's server
        card = the_card(page, 30)
        assert card["title"] == "Your explorer has closed"
        assert "the class has ended" in card["reason"]
        assert card["inside"] and card["text_px"] >= 22                   # read from the back row
    finally:
        context.close()
