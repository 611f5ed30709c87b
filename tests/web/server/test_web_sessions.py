"""A class of students (``explorer serve --sessions N``), end to end in headless Chromium.

Every page at the students' URL gets its own explorer process, started by wslink's launcher; the
tests look at the pages (what each one shows) and at the processes (children of the server, read
from ``/proc``): independent scenes, the class full at N, seats given back when pages close, the
teacher's scene sent to the class, and no process left behind when the server ends.

The tests of this file run in order on one server (two seats, a short idle timeout): the first
opens two students' pages that the next ones use.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from helpers.browser import on_screen
from helpers.server import start_server

pytestmark = [pytest.mark.browser, pytest.mark.slow]       # servers of their own, a process per student

IDLE = 30             # --idle-timeout: long enough for a loaded machine; a closed page ends in 15 s
READY = """() => { const s = window.trame && window.trame.state;
  if (!s || !s.get('img_a') || s.get('busy') || s.get('refining')) return false;
  const fit = document.documentElement.dataset.viewFit;     // rendered at the size this page measured
  if (!fit || s.get('view_fit_shown') !== fit || document.documentElement.dataset.layoutPending) return false;
  const i = document.querySelector('#img-a');
  // a colour change composed in the page (explorer.web.session.tint): painted, unless a newer image came
  const tint = s.get('tint'), mine = window.explorerTint && window.explorerTint.last;
  const painted = !tint || tint.seq <= s.get('img_seq') || (mine && mine.seq === tint.seq);
  return i && i.complete && i.naturalWidth > 0 && i.getAttribute('src') === s.get('img_a') && painted
         && s.get('shown_seq') === s.get('scene_seq'); }"""


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (zombies not counted: they have ended)."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def wait_until(condition, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s: {what}")
        time.sleep(0.2)


def state(page, key: str):
    return page.evaluate("key => window.trame.state.get(key)", key)


#: The student's explorer has the scene ``p`` (a link parameter) now.
SHOWS_SCENE = "async p => (await window.trame.trigger('scene_link')) === p"


def ready(page) -> None:
    page.wait_for_function(READY, timeout=120_000)


def open_page(browser, url: str, role: str):
    """A browser of its own at ``url``: the page must say it is ``role`` and show its views."""
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    page = context.new_page()
    response = page.goto(url)
    assert response is not None and response.status == 200
    page.wait_for_function("r => document.documentElement.dataset.role === r", arg=role, timeout=120_000)
    ready(page)
    return context, page


def open_student(browser, server):
    """A student's page: the students' address, an explorer process of its own."""
    return open_page(browser, server.student_url, "student")


def open_teacher(browser, server):
    """The teacher's page: the token's address, the class's own explorer."""
    return open_page(browser, server.teacher_url, "teacher")


@pytest.fixture(scope="module")
def server():
    srv = start_server("--sessions", "2", "--idle-timeout", str(IDLE))
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def students(browser, server):
    """Two students' pages, open until ``test_closed_pages_give_their_seats_back`` closes them."""
    pages = [open_student(browser, server), open_student(browser, server)]
    yield pages
    for context, _ in pages:
        context.close()


def test_the_server_prints_the_teachers_and_the_students_url(server):
    assert server.first_line == server.teacher_url
    assert server.lines[1].startswith(f"students open {server.url} ")


def test_two_students_get_independent_scenes(server, students):
    (_, a), (_, b) = students
    assert len(children(server.proc.pid)) == 2                 # a process each
    b_image, b_kd = state(b, "img_a"), state(b, "kd")
    a_before, b_before = on_screen(a), on_screen(b)
    thumb = a.locator("#ctl-kd [role=slider]")
    thumb.focus()
    for _ in range(10):
        a.keyboard.press("ArrowRight")
    a.wait_for_function(f"() => window.trame.state.get('kd') > {b_kd} + 0.05")
    ready(a)
    assert on_screen(a).sum() > 1.05 * a_before.sum()           # a's views: more diffuse light
    b.wait_for_timeout(1500)                                   # time enough for a shared state to show
    assert state(b, "kd") == b_kd and state(b, "img_a") == b_image
    assert np.array_equal(on_screen(b), b_before)


def test_a_third_student_is_told_the_class_is_full(browser, server, students):
    context = browser.new_context()
    page = context.new_page()
    response = page.goto(server.student_url)
    assert response is not None and response.status == 503
    assert "The class is full" in page.inner_text("h1")
    context.close()
    # and a script asking the launcher directly gets no process either
    request = urllib.request.Request(server.url + "paraview/", data=b"{}", method="POST")
    with pytest.raises(urllib.error.HTTPError) as info:
        server.seat_opener().open(request, timeout=10)
    assert info.value.code == 503
    assert len(children(server.proc.pid)) == 2


def test_the_teacher_gets_in_when_the_class_is_full(browser, server, students):
    """The token's address is the teacher's own explorer, never one of the students' seats: with
    every seat taken it still opens (a first visit, no cookie yet) and nothing new is started."""
    context, teacher = open_teacher(browser, server)
    assert teacher.locator("#class-send").is_visible()
    assert len(children(server.proc.pid)) == 2
    context.close()


def test_closed_pages_give_their_seats_back(browser, server, students):
    pids = children(server.proc.pid)
    for context, _ in students:
        context.close()
    students.clear()
    wait_until(lambda: not any(alive(p) for p in pids), IDLE + 15, "the students' processes end")
    context, page = open_student(browser, server)             # a new visitor gets a seat
    assert len(children(server.proc.pid)) == 1
    context.close()


def test_a_visible_page_keeps_its_seat_while_the_student_reads(browser, server):
    """An open, visible page sends nothing the student does for longer than the idle timeout (they
    read): its "still here" keeps the seat, and the explorer still answers."""
    before = set(children(server.proc.pid))                # a page closed just before may still end
    context, page = open_student(browser, server)
    try:
        pids = set(children(server.proc.pid)) - before
        assert len(pids) == 1 and state(page, "heartbeat_ms") == 10_000      # a third of IDLE
        page.wait_for_timeout((IDLE + 10) * 1000)
        assert all(alive(p) for p in pids)
        page.evaluate("window.trame.state.update({ks: 0.15})")
        page.wait_for_function("() => window.trame.state.get('ks') === 0.15")
        ready(page)
    finally:
        context.close()
    wait_until(lambda: not any(alive(p) for p in pids), IDLE + 15, "the closed page's process ends")


def test_an_idle_students_process_ends(browser, server):
    context, page = open_student(browser, server)
    pids = children(server.proc.pid)
    assert len(pids) >= 1
    # the page stays open but hidden (another tab in front): it sends nothing, and the idle timeout
    # ends its explorer
    page.evaluate("""() => { Object.defineProperty(document, 'visibilityState', {value: 'hidden'});
                            document.dispatchEvent(new Event('visibilitychange')); }""")
    wait_until(lambda: not any(alive(p) for p in pids), IDLE + 15, "an idle student's process ends")
    context.close()


def test_send_my_scene_reaches_an_open_student_page(browser, server):
    s_context, student = open_student(browser, server)
    t_context, teacher = open_teacher(browser, server)
    assert teacher.locator("#class-send").get_attribute("aria-label") == "send my scene to the class"
    assert teacher.locator("#class-send .v-icon").get_attribute("class").count("mdi-cast-education") == 1
    teacher.evaluate("window.trame.state.update({ks: 0.05, h: 7})")
    teacher.evaluate("window.trame.trigger('orbit', [40, 10])")
    teacher.wait_for_function("() => window.trame.state.get('ks') === 0.05")
    ready(teacher)
    sent = teacher.evaluate("window.trame.trigger('scene_link')")
    teacher.click("#class-send")
    teacher.wait_for_function("() => window.trame.state.get('class_note').includes('sent to the class')")
    student.wait_for_function(SHOWS_SCENE, arg=sent, timeout=20_000)
    ready(student)
    # the student carries on from there: their change stays theirs
    student.evaluate("window.trame.state.update({ks: 0.5})")
    student.wait_for_function("() => window.trame.state.get('ks') === 0.5")
    teacher.wait_for_timeout(1500)
    assert state(teacher, "ks") == 0.05
    # "follow the teacher": the teacher's current scene, and the next change of it too
    student.click("#class-follow")
    student.wait_for_function(SHOWS_SCENE, arg=sent, timeout=20_000)
    teacher.evaluate("window.trame.state.update({ks: 0.3})")
    student.wait_for_function("() => window.trame.state.get('ks') === 0.3", timeout=20_000)
    assert state(student, "following") is True
    # until the student changes something: then they are on their own again
    student.evaluate("window.trame.state.update({ks: 0.7})")
    student.wait_for_function("() => window.trame.state.get('following') === false", timeout=20_000)
    teacher.evaluate("window.trame.state.update({ks: 0.2})")
    teacher.wait_for_timeout(2500)
    assert state(student, "ks") == 0.7
    s_context.close()
    t_context.close()


def test_a_lesson_step_is_sent_with_the_scene(browser, server):
    s_context, student = open_student(browser, server)
    t_context, teacher = open_teacher(browser, server)
    lesson = state(teacher, "lessons_catalogue")[0]["value"]
    teacher.evaluate("id => window.trame.state.set('lesson_pick', id)", lesson)
    teacher.wait_for_function("id => window.trame.state.get('lesson').lesson_id === id", arg=lesson)
    teacher.evaluate("window.trame.trigger('lesson_next')")
    teacher.wait_for_function("() => window.trame.state.get('lesson').step_index === 1")
    ready(teacher)
    teacher.click("#class-send")
    student.wait_for_function("id => { const l = window.trame.state.get('lesson');"
                              " return l.lesson_id === id && l.step_index === 1; }",
                              arg=lesson, timeout=30_000)
    s_context.close()
    t_context.close()


def test_every_students_process_ends_with_the_server():
    srv = start_server("--sessions", "2")
    try:
        request = urllib.request.Request(srv.url + "paraview/", data=b"{}", method="POST")
        with srv.seat_opener().open(request, timeout=150) as response:
            answer = json.loads(response.read())
        assert set(answer) >= {"sessionURL", "secret", "id"}
        assert answer["secret"] != "wslink-secret"
        pids = children(srv.proc.pid)
        assert len(pids) == 1
        cmdline = Path(f"/proc/{pids[0]}/cmdline").read_bytes()
        assert answer["secret"].encode() not in cmdline     # the secret is not on a command line
    finally:
        code = srv.stop()
    assert code == 0
    wait_until(lambda: not any(alive(p) for p in pids), 15, "no student's process outlives the server")


def test_a_killed_servers_students_end_too():
    srv = start_server("--sessions", "1")
    request = urllib.request.Request(srv.url + "paraview/", data=b"{}", method="POST")
    with srv.seat_opener().open(request, timeout=150):
        pass
    pids = children(srv.proc.pid)
    assert len(pids) == 1
    args = Path(f"/proc/{pids[0]}/cmdline").read_bytes().split(b"\0")
    class_dir = args[args.index(b"--student-of") + 1].decode()
    os.kill(srv.proc.pid, signal.SIGKILL)              # no clean-up at all: the kernel tells the child
    srv.proc.wait(10)
    wait_until(lambda: not alive(pids[0]), 20, "a student's process ends when its server is killed")
    shutil.rmtree(class_dir)                           # what the killed server could not remove
