"""Tasks that measure their idea: the off-idea battery, ``keep`` and the term measures.

The battery (explorer/lessons/battery.py) is tried here the way a student's state is checked —
``TaskChecker(step).evaluate(apply_changes(step.scene, move))`` — on every task of the course:
no move completes a task unless the task allows it with a reason.  ``explorer lessons check``
runs the same (tests/lessons/test_lessons_render.py runs the command).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import explorer as ex
from explorer.lessons import TaskChecker, apply_changes, load_lessons
from explorer.lessons.battery import MOVES, battery_problems, move_changes
from explorer.lessons.loader import lesson_from_string
from explorer.lessons.measures import LUMINANCE, measure
from explorer.lessons.model import LessonError

COURSE = list(load_lessons())


@pytest.mark.parametrize("lesson", COURSE, ids=[lesson.id for lesson in COURSE])
def test_no_move_of_the_battery_passes_a_task_it_does_not_allow(lesson):
    failures = []
    for step in lesson.steps:
        if not step.tasks:
            continue
        checker = TaskChecker(step)
        for name in MOVES:
            changes = move_changes(name, step.scene)
            if changes is None:
                continue
            for status in checker.evaluate(apply_changes(step.scene, changes)):
                if status.done and name not in status.task.allow:
                    failures.append(f"{status.task.id} passes {name}: {status.detail}")
    assert failures == []


def test_the_battery_has_the_issues_moves():
    assert set(MOVES) >= {"lights-off", "lights-zero", "I*5", "ka=1", "ka=0.3", "kd=0", "kd=1",
                          "ks=0", "ks=1", "Cs=0", "h=0", "Ia*3", "display=clamp", "display=tonemap",
                          "display=srgb", "resolution=16", "resolution=200", "fresnel", "normalized",
                          "brdf_cos"}
    scene = ex.Scene(lights=(ex.PointLight((1, 2, 3), intensity=0.5), ex.DirectionalLight((0, 0, -1))))
    moved = apply_changes(scene, move_changes("I*5", scene))
    assert [light.intensity for light in moved.lights] == [2.5, 5.0]
    assert not any(light.enabled for light in apply_changes(scene, move_changes("lights-off", scene)).lights)
    assert move_changes("display=clamp", scene) is None                  # already the display
    assert apply_changes(scene, move_changes("brdf_cos", scene)).material.brdf_cos


#: Task texts that say what must not change; each such task must keep something.
WITHOUT = re.compile(r"without|alone|keep|only the coefficients|stay with|same coarse mesh", re.I)


def test_every_without_in_a_task_text_is_enforced_by_keep():
    said = [t for lesson in COURSE for t in lesson.tasks if WITHOUT.search(t.text)]
    assert len(said) >= 10
    assert [t.id for t in said if not t.keep] == []


LESSON = """+++
title = "t"
goal = "g"
[scene]
mesh = {name = "sphere", resolution = 24}
material = {ka = 0.1, kd = 0.6, ks = 0.3, shininess = 20.0}
lights = [{kind = "point", position = [2.0, 2.0, 5.0]}]
view = {models = ["phong"]}
[[steps]]
[[steps.tasks]]
text = "Brighter, without changing the light"
kind = "image"
KEEP
measure = "mean_brightness"
compare = "ratio"
to = "start"
op = ">="
value = 1.3
solution = {material = {kd = 1.0}}
+++
Intro

## Step
Text
"""


def _lesson(keep: str = "", extra: str = ""):
    return lesson_from_string(LESSON.replace("KEEP", "\n".join(x for x in (keep, extra) if x)), "t.md")


def test_keep_leaves_the_task_open_and_names_what_to_keep():
    step = _lesson('keep = ["lights", "lights[0].intensity", "material.ka"]').steps[0]
    checker = TaskChecker(step, size=(48, 48))
    [brighter] = checker.evaluate(apply_changes(step.scene, {"lights": {"0": {"intensity": 5.0}}}))
    assert not brighter.done
    assert "keep the lights as the step started" in brighter.detail
    assert "keep I of light 1 at 1 (now 5)" in brighter.detail
    [ka] = checker.evaluate(apply_changes(step.scene, {"material": {"ka": 1.0, "kd": 1.0}}))
    assert not ka.done and ka.detail == "keep k_a at 0.1 (now 1)"
    [solved] = checker.evaluate(step.solution_scene(step.tasks[0]))
    assert solved.done


def test_the_battery_reports_a_slider_trick_and_allow_silences_it():
    problems = battery_problems(_lesson(), TaskChecker)
    moves = {re.search(r"move '([^']+)'", p).group(1) for p in problems}
    assert {"I*5", "ka=1", "kd=1", "h=0"} <= moves
    kept = ["lights", "ambient", "material.ka", "material.ks", "material.shininess", "material.normalized"]
    allowed = _lesson(f"keep = {kept}".replace("'", '"'),
                      'allow = {"kd=1" = "more diffuse light is the answer"}')
    assert battery_problems(allowed, TaskChecker) == []


@pytest.mark.parametrize("line, words", [
    ('keep = ["material.kx"]', ["kx", "tables"]),
    ('keep = "lights"', ["list"]),
    ('allow = {"ks=2" = "x"}', ["unknown move", "ks=2"]),
    ('allow = {"ks=0" = ""}', ["reason"]),
    ("light = 0", ["term measures"]),
])
def test_a_malformed_keep_allow_or_light_names_its_key(line, words):
    with pytest.raises(LessonError) as info:
        _lesson(line)
    assert info.value.field.split(".")[-1] in ("keep", "allow", "light"), info.value
    for word in words:
        assert word in info.value.reason


# ------------------------------------------------------------------ the term measures

def _frame(**material):
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", 32),
                     material=ex.Material(color=(0.8, 0.4, 0.2), **material),
                     lights=(ex.PointLight((2, 2, 5)), ex.PointLight((-3, 0, 2), intensity=0.5)),
                     ambient=ex.AmbientLight(intensity=0.7))
    return ex.render(scene, window_size=(64, 64))


def test_e_a_is_i_a_k_a_c_d_on_every_pixel_whatever_the_lights():
    frame = _frame(ka=0.2, kd=0.5, ks=0.3)
    expected = 0.7 * 0.2 * float(np.array([0.8, 0.4, 0.2]) @ LUMINANCE)
    assert measure(frame, "mean_ambient") == pytest.approx(expected, rel=1e-6)
    assert measure(frame, "mean_ambient") < measure(frame, "mean_brightness")


def test_the_terms_add_up_to_the_image_and_a_light_can_be_measured_alone():
    frame = _frame(ka=0.2, kd=0.5, ks=0.3)
    total = sum(measure(frame, m) for m in ("mean_ambient", "mean_diffuse", "mean_specular"))
    assert total == pytest.approx(measure(frame, "mean_brightness"), rel=1e-5)
    both = measure(frame, "mean_diffuse")
    assert measure(frame, "mean_diffuse", light=0) + measure(frame, "mean_diffuse", light=1) == \
        pytest.approx(both, rel=1e-6)
    assert 0 < measure(frame, "mean_diffuse", light=1) < measure(frame, "mean_diffuse", light=0)
    # k_a does not move E_d, k_d does not move E_s
    assert measure(_frame(ka=1.0, kd=0.5, ks=0.3), "mean_diffuse") == pytest.approx(both, rel=1e-6)
    assert measure(_frame(ka=0.2, kd=1.0, ks=0.3), "max_specular") == \
        pytest.approx(measure(frame, "max_specular"), rel=1e-6)


def test_without_a_highlight_there_is_no_highlight_radius():
    assert measure(_frame(ka=0.2, kd=0.5, ks=0.3), "highlight_radius") > 0
    assert math.isnan(measure(_frame(ka=0.2, kd=0.5, ks=0.0), "highlight_radius"))
    assert math.isnan(measure(_frame(ka=0.2, kd=0.5, ks=0.3, specular_color=(0, 0, 0)), "highlight_area"))
