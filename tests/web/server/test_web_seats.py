"""The teacher's list of the class (sessions mode): a row per seat with its lesson, step, tasks done,
time on the step and idle time, live; "send my scene" to one seat reaches that seat alone.

The status files cross a process boundary: rows are built only from checked, bounded fields.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from helpers.server import start_server
from PIL import Image

from explorer.web.server.seats import (
    MAX_STATUS_CHARS,
    STALE,
    read_seats,
    seat_port,
    seat_row,
    seat_status,
    status_name,
)

LESSON = {"lesson_id": "lambert", "lesson_title": "Lambert's law", "step_index": 2, "step_count": 5,
          "tasks": [{"state": "done"}, {"state": "done"}, {"state": "open"}]}


def test_a_status_becomes_the_row_the_teacher_reads():
    now = 1_798_000_000.0                                            # a clock of today (epoch s)
    row = seat_row(4, 9003, seat_status(LESSON, idle=150.0, on_step_since=now - 200, now=now), now=now + 1)
    assert row == {"seat": 4, "port": 9003, "lesson": "Lambert's law", "step": "3 of 5", "tasks": "2 of 3",
                   "all_done": False, "idle": "2 min", "on_step": "3 min", "quiet": True}
    done = dict(LESSON, tasks=[{"state": "done"}])
    assert seat_row(1, 9000, seat_status(done, 3.0, now - 10, now=now), now=now)["all_done"] is True
    none = seat_row(2, 9001, seat_status({"lesson_id": "", "lesson_title": ""}, 0.0, 0.0, now=5.0), now=5.0)
    assert (none["lesson"], none["step"], none["tasks"], none["on_step"]) == ("", "—", "—", "—")


@pytest.mark.parametrize("text", [
    "not json", "[]", json.dumps({"at": "yesterday"}),
    json.dumps({"at": 0.0, "lesson": "old"}),                          # an ended explorer's
    json.dumps({"at": float("nan")}), json.dumps({"at": True}),
])
def test_an_unreadable_or_stale_status_gives_no_row(text):
    assert seat_row(1, 9000, text, now=STALE + 100.0) is None


def test_every_field_of_a_status_is_bounded():
    hostile = json.dumps({"at": 100.0, "lesson": "x" * 10_000, "step": -3, "steps": True, "tasks": 2,
                          "done": 5, "idle": 1e300, "on_step": "soon"})
    row = seat_row(1, 9000, hostile, now=100.0)
    assert len(row["lesson"]) <= 120 and row["step"] == "0 of 0"
    assert row["tasks"] == "2 of 2"                                   # done never exceeds the tasks
    assert row["idle"] == "2777 h 46" and row["on_step"] == "0 s"     # at most 10⁷ s; a string: 0


def test_the_class_reads_each_seat_of_its_ports_in_order_and_skips_the_unreadable():
    files = {status_name(9001): seat_status(LESSON, 1.0, 0.0, now=50.0),
             status_name(9000): seat_status({}, 1.0, 0.0, now=50.0),
             status_name(9002): "x" * (MAX_STATUS_CHARS + 1)}

    def read(name, limit):
        text = files.get(name)
        if text is not None and len(text) > limit:
            raise ValueError(f"{name}: longer than {limit} characters")
        return text

    rows = read_seats(read, [9000, 9001, 9002, 9003], now=51.0)
    assert [(r["seat"], r["port"]) for r in rows] == [(1, 9000), (2, 9001)]


@pytest.mark.parametrize("bad", [None, "9000", 9000.0, True, 8999, 9004, [9000]])
def test_a_seat_the_page_names_must_be_one_of_the_class(bad):
    with pytest.raises(ValueError, match="no seat on port"):
        seat_port(bad, [9000, 9001, 9002, 9003])
    assert seat_port(9002, [9000, 9001, 9002, 9003]) == 9002


# --- in the browser ----------------------------------------------------------------------------------

READY = """() => { const s = window.trame && window.trame.state;
  return s && s.get('img_a') && !s.get('busy') && s.get('shown_seq') === s.get('scene_seq'); }"""
ROWS = """() => Array.from(document.querySelectorAll('#class-seats tbody tr')).map(tr =>
  Array.from(tr.querySelectorAll('td')).map(td => td.innerText.trim()))"""


def open_page(browser, url: str, role: str, size=(1366, 768)):
    context = browser.new_context(viewport={"width": size[0], "height": size[1]})
    page = context.new_page()
    page.goto(url)
    page.wait_for_function("r => document.documentElement.dataset.role === r", arg=role, timeout=120_000)
    page.wait_for_function(READY, timeout=120_000)
    return context, page


@pytest.mark.browser
@pytest.mark.slow
def test_the_teacher_sees_each_seat_live_and_sends_a_scene_to_one(browser):
    server = start_server("--sessions", "2", "--idle-timeout", "300")
    contexts = []
    try:
        for _ in range(2):
            contexts.append(open_page(browser, server.student_url, "student"))
        (_, first), (_, second) = contexts
        t_context, teacher = open_page(browser, server.teacher_url, "teacher")
        contexts.append((t_context, teacher))
        lesson = first.evaluate("window.trame.state.get('lessons_catalogue')[0]")
        first.evaluate("id => window.trame.state.set('lesson_pick', id)", lesson["value"])
        first.wait_for_function("id => window.trame.state.get('lesson').lesson_id === id",
                                arg=lesson["value"])
        steps = first.evaluate("window.trame.state.get('lesson').step_count")
        title = first.evaluate("window.trame.state.get('lesson').lesson_title")
        teacher.wait_for_function(f"() => ({ROWS})().length === 2", timeout=60_000)
        teacher.wait_for_function(f"() => ({ROWS})().some(r => r[2] === '1 of {steps}')",
                                  timeout=60_000)
        rows = teacher.evaluate(ROWS)
        assert [r[0] for r in rows] == ["1", "2"]                 # in seat order
        assert sorted(r[1] for r in rows) == sorted(["no lesson", title])
        assert any(r[2] == f"1 of {steps}" for r in rows)
        table = teacher.locator("#class-seats")
        table.scroll_into_view_if_needed()
        assert table.is_visible() and table.bounding_box()["width"] > 900    # the row below the views
        heights = [tr.bounding_box()["height"] for tr in table.locator("tbody tr").all()]
        assert max(heights) < 60, heights                                    # each seat on one line
        shot = np.asarray(Image.open(io.BytesIO(table.screenshot())).convert("L")).astype(float)
        assert shot.std() > 10                                     # text drawn, not a blank box
        # the teacher's scene, sent to the seat without the lesson only
        teacher.evaluate("window.trame.state.update({ks: 0.05})")
        teacher.wait_for_function("() => window.trame.state.get('ks') === 0.05")
        teacher.wait_for_function(READY, timeout=60_000)
        before = first.evaluate("window.trame.state.get('ks')")
        row = teacher.locator("#class-seats tbody tr", has_text="no lesson")
        seat = row.locator("td").first.inner_text().strip()
        button = row.get_by_role("button", name=f"send my scene to seat {seat}")
        assert button.is_visible()
        button.click()
        teacher.wait_for_function("s => window.trame.state.get('class_note').includes('sent to seat ' + s)",
                                  arg=seat)
        lesson_less, other = second, first                        # only the first opened a lesson
        lesson_less.wait_for_function("() => window.trame.state.get('ks') === 0.05", timeout=30_000)
        other.wait_for_timeout(3000)
        assert other.evaluate("window.trame.state.get('ks')") == before != 0.05
    finally:
        for context, _ in contexts:
            context.close()
        server.stop()
