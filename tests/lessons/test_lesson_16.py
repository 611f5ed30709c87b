"""Lesson 16, Phong against Blinn-Phong at grazing light: the numbers its text states, measured on
the explorer's renders (E_s at half maximum, extents in a 256² frame), and the lesson in a real
browser — opened from the picker, its step and task read from the page, the task completed with
the Blinn exponent toggle."""

from __future__ import annotations

import re

import numpy as np
import pytest
from helpers.browser import settle, state

from explorer.lessons import apply_changes, load_lessons
from explorer.lessons.checker import render_check_frames
from explorer.lessons.measures import measure, term_brightness

LESSON = load_lessons().get("16-grazing-highlights")


def _text():
    return re.sub(r"\s+", " ", "\n".join([LESSON.intro, *(s.text for s in LESSON.steps)]))


def _extent(frame):
    """(columns, rows) spanned by the pixels whose E_s is at least half its largest value."""
    y = term_brightness(frame, "E_s")
    rows, cols = np.nonzero(y >= 0.5 * y.max())
    return cols.max() - cols.min() + 1, rows.max() - rows.min() + 1


def _frames(scene, size=256):
    return render_check_frames(scene, ("phong", "blinn-phong"), (size, size))


def _area_ratio(frames):
    a = {m: measure(f, "highlight_area", threshold=0.5) for m, f in frames.items()}
    return a["blinn-phong"] / a["phong"]


def test_from_low_down_blinns_is_narrower_grazing_phong_is_round_blinn_a_streak():
    start = _frames(LESSON.steps[0].scene)
    assert _area_ratio(start) == pytest.approx(0.38, abs=0.02)             # "about 38 %"
    grazing = _frames(LESSON.steps[1].scene)
    phong, blinn = _extent(grazing["phong"]), _extent(grazing["blinn-phong"])
    assert phong == pytest.approx((52, 54), abs=2) and blinn == pytest.approx((12, 54), abs=2)
    assert abs(phong[0] - phong[1]) <= 3 and blinn[1] > 4 * blinn[0]     # a blob and a streak
    for frame in grazing.values():                                       # both inside the frame
        rows = np.nonzero(term_brightness(frame, "E_s").max(axis=1) > 0.05)[0]
        assert 0 < rows.min() and rows.max() < 255
    text = _text()
    assert "about 38 % of Phong's area" in text
    assert "about 52 × 54 pixels" in text and "about 12 × 54 pixels" in text


def test_with_the_same_h_the_streak_is_a_smear_1_8_times_phongs_area():
    same = _frames(apply_changes(LESSON.steps[2].scene, {"view": {"blinn_exponent": "same"}}))
    assert _area_ratio(same) == pytest.approx(1.8, abs=0.05)
    assert "1.8 times Phong's area here" in _text()


@pytest.mark.browser
def test_the_lesson_opens_in_the_page_and_the_same_h_completes_its_last_task(page):
    page.evaluate("window.trame.trigger('lesson_close')")
    page.click("#lesson-picker")
    page.locator("#lesson-list .v-list-item", has_text="grazing light").click()
    page.wait_for_selector(".lesson-task[data-state=open]")
    assert "round blob or a streak" in page.inner_text("#lesson")
    settle(page, lambda scene: scene.lights[0].position == (0.0, 2.5, 1.0))
    for step in (1, 2):
        page.click("#lesson-next")
        page.wait_for_function("n => window.trame.state.get('lesson').step_index === n", arg=step)
    scene = settle(page, lambda s: s.lights[0].position == (0.0, 1.5, 0.15))
    assert scene.view.blinn_exponent == "matched"
    assert "same exponent for both" in page.inner_text("#lesson")
    page.wait_for_selector(".lesson-task[data-state=open]")
    page.locator("#ctl-blinn_exponent button", has_text="same h").click()
    settle(page, lambda s: s.view.blinn_exponent == "same")
    page.wait_for_selector(".lesson-task[data-state=done]", timeout=30_000)
    assert state(page, "lesson")["step_index"] == 2
    page.click("#lesson-close")
    page.wait_for_selector("#lesson", state="detached")
