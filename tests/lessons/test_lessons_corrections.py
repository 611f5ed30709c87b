"""The numbers behind the corrections of lessons 7, 10, 13, 14 and 15, computed independently
(numpy quadrature over the hemisphere, not the core's code) or measured on the explorer's renders,
and each checked to be what the lesson now says (tests/lessons/test_lessons_numbers.py's style)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from helpers.numerics import phong_albedo

from explorer.lessons import apply_changes, load_lessons
from explorer.lessons.checker import render_check_frames
from explorer.lessons.measures import measure, term_brightness

COURSE = load_lessons()


def _text(lesson_id):
    lesson = COURSE.get(lesson_id)
    return "\n".join([lesson.goal, lesson.intro, *(s.text for s in lesson.steps),
                      *(s.look for s in lesson.steps), *(t.text for t in lesson.tasks),
                      *(t.hint for t in lesson.tasks)])


def _flat(text):
    return re.sub(r"\s+", " ", text)


def _blinn_integral(h):
    """∫ (n·h⃗)^h cos θ dω with l = n: h⃗ halfway between n and v, n·h⃗ = cos(θ/2)."""
    theta = np.linspace(0.0, np.pi / 2, 400_001)
    return np.trapezoid(2 * np.pi * np.cos(theta / 2) ** h * np.cos(theta) * np.sin(theta), theta)


@pytest.mark.parametrize("h", [0.0, 1.0, 10.0, 30.0, 100.0, 500.0])
def test_blinns_lobe_has_a_closed_form(h):
    closed = 8 * np.pi * (2 ** (-h / 2) + h) / ((h + 2) * (h + 4))
    assert _blinn_integral(h) == pytest.approx(closed, rel=1e-8)
    assert "8π(2^{−h/2} + h)/((h + 2)(h + 4))" in _text("13-energy-and-normalisation")
    assert "no simple closed form" not in _text("13-energy-and-normalisation")


def test_h_plus_8_over_8_always_overestimates_blinns_normalisation():
    h = np.concatenate([np.linspace(0.1, 20, 200), np.geomspace(20, 2000, 100)])
    exact = (h + 2) * (h + 4) / (8 * (2 ** (-h / 2) + h))            # π / the integral above
    assert np.all((h + 8) / 8 > exact)
    over = {x: (x + 8) / 8 / (np.pi / _blinn_integral(x)) - 1 for x in (10.0, 100.0)}
    assert over[10.0] == pytest.approx(0.075, abs=0.001) and over[100.0] == pytest.approx(0.018, abs=0.001)
    text = _flat(_text("13-energy-and-normalisation"))
    assert "always overestimates it: by 7.5 % at $h = 10$, 1.8 % at $h = 100$" in text
    assert "within a few per cent" not in text


@pytest.mark.slow
def test_the_lectures_normalised_lobe_reflects_more_than_k_s_at_grazing_light():
    lecture = {a: phong_albedo(a, 10.0, False) for a in (0, 45, 75, 85, 89)}
    assert lecture[0] == pytest.approx(1.0, abs=1e-3) and lecture[45] == pytest.approx(1.0, abs=2e-3)
    assert lecture[75] == pytest.approx(1.13, abs=0.01)
    assert lecture[85] == pytest.approx(1.97, abs=0.02)
    assert lecture[89] == pytest.approx(7.6, abs=0.1)
    brdf_cos = {a: phong_albedo(a, 10.0, True) for a in (45, 75)}
    assert brdf_cos[45] == pytest.approx(np.cos(np.radians(45)), abs=0.01)
    assert np.cos(np.radians(75)) < brdf_cos[75] < 1.2 * np.cos(np.radians(75))
    text = _flat(_text("13-energy-and-normalisation"))
    assert "$1.13·k_s$ at 75°, $1.97·k_s$ at 85°, $7.6·k_s$ at 89°" in text
    assert "to about $k_s·cos α$" in text
    assert "(at normal incidence; at grazing light the lobe is cut" not in text


def _frame(scene, model="phong", size=128):
    return render_check_frames(scene, (model,), (size, size))[model]


def test_the_normalised_highlight_loses_7_5_percent_from_h_10_to_400():
    start = COURSE.get("13-energy-and-normalisation").steps[2].scene
    assert start.material.normalized
    mean = {h: measure(_frame(apply_changes(start, {"material": {"shininess": h}})), "mean_brightness")
            for h in (10.0, 400.0)}
    assert mean[400.0] / mean[10.0] - 1 == pytest.approx(-0.075, abs=0.005)
    text = _flat(_text("13-energy-and-normalisation"))
    assert "falls by 7.5 % between $h = 10$ and $h = 400$" in text and "four times the solid angle" in text
    assert "\\qquad" not in "".join(lesson.intro + "".join(s.text for s in lesson.steps) for lesson in COURSE)


def test_clipping_changes_the_screen_ratio_of_lesson_14():
    start = COURSE.get("14-linear-light-and-the-display").steps[2].scene
    assert start.view.display == "clamp"
    frame = _frame(apply_changes(start, {"lights": {"0": {"intensity": 1.75}}}))
    ratio = measure(frame, "mean_displayed", "left_half") / measure(frame, "mean_displayed", "right_half")
    assert ratio == pytest.approx(0.38, abs=0.01)
    assert measure(frame, "clipped_fraction", "right_half") > 0.2
    assert "at $I = 1.75$ the lit half is cut to white and the ratio lands on 0.38" in _flat(
        _text("14-linear-light-and-the-display"))


def test_w_changes_lesson_15_step_3s_brightest_pixel_by_11_percent():
    start = COURSE.get("15-brdf-cos").steps[2].scene
    on = _frame(apply_changes(start, {"material": {"fresnel": True}}))
    off = _frame(apply_changes(start, {"material": {"fresnel": False}}))
    assert measure(on, "max_brightness") / measure(off, "max_brightness") == pytest.approx(1.11, abs=0.01)
    assert "changes the brightest pixel by about 11 % here" in _text("15-brdf-cos")
    assert "changes the rim a lot" not in _text("15-brdf-cos")


def _extent(frame):
    """Rows × columns spanned by the pixels whose E_s is at least half its maximum."""
    y = term_brightness(frame, "E_s")
    rows, cols = np.nonzero(y >= 0.5 * y.max())
    return rows.max() - rows.min() + 1, cols.max() - cols.min() + 1


def test_in_lesson_7_step_2_phongs_highlight_is_the_stretched_one():
    step = COURSE.get("07-blinn-phong").steps[1]
    scene = step.solution_scene(step.tasks[0])
    phong, blinn = (_extent(_frame(scene, m, 256)) for m in ("phong", "blinn-phong"))
    assert phong == pytest.approx((58, 17), abs=2) and blinn == pytest.approx((22, 14), abs=2)
    assert phong[0] / phong[1] > 2 * blinn[0] / blinn[1]
    assert "Phong's is the stretched one" in _flat(_text("07-blinn-phong"))
    assert "smaller and stretched" not in _text("07-blinn-phong")


def test_lesson_10_the_mean_error_falls_with_the_square_the_largest_unevenly():
    start = COURSE.get("10-accuracy-cost").steps[1].scene
    errors = {r: _frame(apply_changes(start, {"mesh": {"resolution": r}})) for r in (8, 16, 32, 64)}
    mean = {r: measure(f, "mean_error") for r, f in errors.items()}
    largest = {r: measure(f, "max_error") for r, f in errors.items()}
    assert all(3.0 < mean[r] / mean[2 * r] < 4.5 for r in (16, 32))
    assert largest[8] / largest[16] < 1.3                                  # hardly
    assert largest[16] / largest[32] == pytest.approx(3.7, abs=0.2)
    assert largest[32] / largest[64] == pytest.approx(2.5, abs=0.2)
    text = _flat(_text("10-accuracy-cost"))
    assert "hardly from 8 to 16, ÷ 3.7 from 16 to 32, ÷ 2.5 from 32 to 64" in text


def test_the_notebook_per_pixel_coarse_against_per_vertex_fine():
    import dataclasses
    import json
    from pathlib import Path

    import explorer as ex

    scene = COURSE.get("10-accuracy-cost").scene
    fine = dataclasses.replace(scene, mesh=dataclasses.replace(scene.mesh, resolution=64))
    coarse_pixel = ex.compare(ex.render(scene, shading="pixel"), ex.reference(scene))
    fine_vertex = ex.compare(ex.render(fine, shading="vertex"), ex.reference(fine))
    assert coarse_pixel.max * 255 == pytest.approx(15, abs=1)
    assert fine_vertex.max * 255 == pytest.approx(12, abs=1)
    assert coarse_pixel.mean / fine_vertex.mean == pytest.approx(14, abs=1)
    notebook = Path(ex.__file__).parent / "course" / "classroom.ipynb"
    cells = json.loads(notebook.read_text("utf-8"))["cells"]
    text = _flat(" ".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown"))
    assert "(15 against 12 levels at 512²)" in text and "error is 14 times larger" in text
    assert "about as accurate" not in text
