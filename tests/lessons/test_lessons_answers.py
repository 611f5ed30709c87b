"""Every task of the course tests its idea: its stated solution passes, and the tempting wrong
answers fail.  One row per task (a new task without a row fails the first test), checked through
the live checker at the size tasks are measured on (128²), as a student's state would be.

Also the pieces the tasks rely on: the error measures against the exact render and
``compare = "toggle"``."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import explorer as ex
from explorer.lessons import TaskChecker, apply_changes, load_lessons
from explorer.lessons.loader import lesson_from_string
from explorer.lessons.measures import measure
from explorer.lessons.model import LessonError
from explorer.lessons.tasks import describe_task, evaluate_task

COURSE = load_lessons()


def _light(i, **fields):
    return {"lights": {str(i): fields}}


#: task id → wrong answers (changes onto the step's start), each with the mistake it stands for.
WRONG: dict[str, list[tuple[dict, str]]] = {
    "01-ambient:1.1": [(_light(0, intensity=2.0), "a brighter light does not raise E_a"),
                       ({"material": {"ka": 0.45}}, "half as much again is not twice")],
    "01-ambient:2.1": [({"material": {"ka": 0.5}}, "a constant added to both halves")],
    "01-ambient:3.1": [({"material": {"kd": 1.0}}, "more diffuse light does not reach the unlit side")],
    "02-diffuse:1.1": [(_light(0, direction=[-1.0, 0.0, 0.0]), "the direction is the way it travels")],
    "02-diffuse:2.1": [(_light(0, direction=[0.5, 0.0, -1.0]), "negative z comes from the camera")],
    "02-diffuse:3.1": [({"material": {"kd": 0.6}}, "lowered, not halved")],
    "02-diffuse:3.2": [(_light(0, direction=[1.0, -1.0, 1.0]), "turning the light changes the shape")],
    "03-specular:1.1": [({"material": {"shininess": 20.0}}, "doubling h does not halve the radius"),
                        ({"material": {"shininess": 100.0}}, "10× h is about a third, not a half")],
    "03-specular:2.1": [({"material": {"shininess": 500.0}}, "a larger h keeps the peak")],
    "03-specular:2.2": [({"material": {"shininess": 500.0}}, "the plan still computes E_s")],
    "04-consistency:1.1": [({"view": {"display": "tonemap"}}, "tone mapping hides the overflow"),
                           ({"material": {"ka": 0.1}}, "k_a alone is not enough")],
    "04-consistency:1.2": [({"material": {"ka": 0.2, "kd": 0.5, "ks": 0.5}}, "1.2, not 1")],
    "04-consistency:2.1": [({"material": {"shininess": 100.0}}, "glossier by h, not by k_s")],
    "04-consistency:2.2": [({"material": {"kd": 0.0, "ks": 0.5}}, "k_d dropped to 0: the sum is 0.5")],
    "04-consistency:2.3": [({"material": {"ks": 0.5}}, "k_s raised without the lock: the sum is 1.1")],
    "05-multiple-lights:1.1": [(_light(0, intensity=1.5), "the first light does not reach the lower right")],
    "05-multiple-lights:2.1": [({"lights": {"0": {"enabled": False}, "1": {"enabled": False}}},
                                "switching the lights off leaves E_a")],
    "05-multiple-lights:3.1": [(_light(1, intensity=1.2), "not enough to overflow")],
    "06-light-distance:1.1": [(_light(0, attenuation=[1.0, 0.0, 1.0]), "1/(1 + d²) is not 1/d²")],
    "06-light-distance:1.2": [(_light(0, attenuation=[1.0, 0.0, 1.0]), "1/(1 + d²) compresses the range"),
                              (_light(0, attenuation=[0.0, 1.0, 0.0]), "1/d is not the physical fall-off")],
    "06-light-distance:2.1": [(_light(0, attenuation=[0.0, 0.5, 1.0]), "no constant term")],
    "06-light-distance:2.2": [(_light(0, attenuation=[0.1, 0.0, 1.0]), "too small a constant term")],
    "06-light-distance:2.3": [(_light(0, attenuation=[0.5, 0.0, 1.0]), "still the steep d² fall-off")],
    "07-blinn-phong:1.1": [({"material": {"shininess": 200.0}}, "changes Phong as well")],
    "07-blinn-phong:2.1": [({"view": {"blinn_exponent": "same"}}, "the same h widens Blinn's highlight"),
                           (_light(0, position=[0.0, 0.0, 5.0]), "head-on the matched highlights agree")],
    "08-blinn-simplification:1.1": [({"camera": {"parallel_projection": True, "parallel_scale": 1.3}},
                                     "a parallel camera alone keeps the local viewer")],
    "08-blinn-simplification:2.1": [(_light(0, position=[300.0, 300.0, 500.0]),
                                     "a far point light still has an l per point")],
    "09-shading-frequency:1.1": [({"view": {"shading": "flat"}}, "flat shading misses it too")],
    "09-shading-frequency:2.1": [({"mesh": {"resolution": 4}}, "too coarse to catch the highlight")],
    "09-shading-frequency:2.2": [({"mesh": {"resolution": 8}}, "fewer than 16 cells")],
    "09-shading-frequency:3.1": [({"mesh": {"resolution": 48}}, "refining keeps the facets of flat shading")],
    "10-accuracy-cost:1.1": [({"view": {"shading": "flat"}}, "flat shading is worse still"),
                             ({"mesh": {"resolution": 16}}, "refined, per vertex: still far off")],
    "10-accuracy-cost:2.1": [({"mesh": {"resolution": 32}}, "not fine enough"),
                             ({"view": {"shading": "pixel"}}, "per pixel on 8 × 8 has polygonal normals")],
    "11-fresnel:1.1": [({"material": {"ks": 0.08}}, "twice the constant k_s is not W(α)")],
    "11-fresnel:2.1": [({"material": {"fresnel": False}}, "switching W(α) off does not make it matter less"),
                       ({"material": {"ks": 0.5}}, "a larger k_s only narrows the gap")],
    "12-hard-cases:1.1": [(_light(0, position=[3.0, 3.0, 1.5]), "to the side, still in front")],
    "12-hard-cases:2.1": [(_light(0, position=[-4.0, 0.0, 3.0]), "far to the left but high above the plane")],
    "12-hard-cases:3.1": [({"material": {"shininess": 1.0}}, "(cos β)^1 still falls off")],
    "12-hard-cases:3.2": [({"material": {"shininess": 1.0}}, "(cos β)^1 still falls off")],
    "12-hard-cases:4.1": [(_light(0, direction=[0.0, 0.0, -1.0]), "travelling −z comes from the camera")],
    "12-hard-cases:4.2": [(_light(0, direction=[0.3, 0.0, 1.0]), "nearly opposite: a lit crescent is left")],
    "13-energy-and-normalisation:1.1": [({"material": {"ks": 0.25}}, "a smaller k_s halves it, no more"),
                                        ({"material": {"shininess": 20.0}}, "twice h keeps 12/22")],
    "13-energy-and-normalisation:2.1": [({"material": {"ks": 1.0}}, "a larger k_s only doubles it"),
                                        ({"material": {"shininess": 10.0}}, "a wider lobe: 42/12, not 21")],
    "13-energy-and-normalisation:3.1": [({"material": {"ks": 1.0}}, "k_s is not to change: only 2×"),
                                        ({"material": {"normalized": False, "shininess": 100.0}},
                                         "without N(h) the peak stays k_s")],
    "15-brdf-cos:1.1": [({"material": {"ks": 0.4}}, "a dimmer highlight keeps its step"),
                        ({"material": {"shininess": 20.0}}, "a sharper lobe still stops at the edge")],
    "15-brdf-cos:2.1": [({"material": {"kd": 0.3}}, "a darker E_d keeps the ratio"),
                        (_light(0, position=[4.0, 4.0, 10.0]), "farther, same direction: same α")],
    "15-brdf-cos:3.1": [({"material": {"kd": 0.0}}, "no diffuse term, but F0 still 0.04 and white"),
                        ({"material": {"ks": 0.9}}, "a high F0 with a white C_s has no tint to fade")],
    "15-brdf-cos:3.2": [({"material": {"ka": 0.0}}, "no ambient term, but E_d is still there"),
                        ({"material": {"kd": 0.1}}, "less diffuse light is not none")],
    "16-grazing-highlights:1.1": [(_light(0, position=[0.0, 2.0, 0.6]), "lower, not grazing: a third"),
                                  (_light(0, position=[0.0, 3.0, 1.5]), "farther and higher: 43 %")],
    "16-grazing-highlights:3.1": [({"material": {"shininess": 120.0}}, "a larger h keeps the shapes")],
    "13-energy-and-normalisation:3.2": [({"material": {"shininess": 30.0}}, "h × 3: radius 1/√3 ≈ 0.58"),
                                        ({"material": {"ks": 0.1}}, "a dimmer highlight is not smaller")],
    "14-linear-light-and-the-display:1.1": [({"material": {"kd": 0.25}}, "E = 0.25 shows as 5 %")],
    "14-linear-light-and-the-display:2.1": [({"material": {"kd": 0.5}}, "at E = 0.5 sRGB sends 1.5×"),
                                            ({"material": {"kd": 0.1}}, "at E = 0.1 sRGB sends 3.4×")],
    "14-linear-light-and-the-display:2.2": [({"material": {"kd": 0.28}}, "raw 0.28 is code 71: 6 %"),
                                            ({"view": {"display": "srgb"}}, "sRGB shows E, still 0.8")],
    "14-linear-light-and-the-display:3.1": [({"view": {"display": "tonemap"}}, "tone mapping: no encoding"),
                                            ({"material": {"kd": 0.5}}, "scaling E keeps the ratio^2.2")],
    "14-linear-light-and-the-display:3.2": [({"view": {"display": "tonemap"}}, "raw codes are E itself")],
    "14-linear-light-and-the-display:4.1": [({"view": {"display": "tonemap"}}, "nothing clips: as raw"),
                                            ({"material": {"kd": 0.4}}, "dimmer keeps the ratio^2.2"),
                                            (_light(0, attenuation=[1.0, 0.5, 0.0]), "softer f_att, raw")],
}

CASES = [(lesson, step, task) for lesson in COURSE for step in lesson.steps for task in step.tasks]


def test_every_task_of_the_course_has_a_wrong_answer():
    assert sorted(WRONG) == sorted(task.id for _, _, task in CASES)
    assert all(WRONG.values())


@pytest.fixture(scope="module")
def checkers():
    return {}


@pytest.mark.parametrize("lesson, step, task", CASES, ids=[t.id for _, _, t in CASES])
def test_the_solution_passes_and_the_wrong_answers_fail(lesson, step, task, checkers):
    checker = checkers.setdefault((lesson.id, step.index), TaskChecker(step))

    def status(scene):
        return next(s for s in checker.evaluate(scene) if s.task.id == task.id)

    assert not status(step.scene).done, f"{task.id} is done before anything changed"
    solved = status(step.solution_scene(task))
    assert solved.done, f"{task.id}: the solution does not pass: {solved.detail}"
    for changes, mistake in WRONG[task.id]:
        wrong = status(apply_changes(step.scene, changes))
        assert wrong.error is None, wrong.error
        assert not wrong.done, f"{task.id}: the wrong answer {changes} ({mistake}) passes: {wrong.detail}"


# --- the measures and comparisons the tasks use ---------------------------------------------------

SPHERE = ex.Scene(mesh=ex.MeshSpec(name="sphere", resolution=64), lights=(ex.PointLight(position=(2, 2, 5)),),
                  view=ex.ViewOptions(models=("phong",), size=(64, 64)))


@pytest.fixture(scope="module")
def exact():
    from explorer.renderer.reference import reference

    return reference(SPHERE, "phong", (64, 64))


def _frame_like(frame, rgb, scene=SPHERE):
    return SimpleNamespace(rgb=rgb, mask=frame.mask, clipped=frame.mask & (rgb > 1).any(-1), scene=scene,
                           model="phong", window_size=(64, 64))


def test_error_measures_count_8_bit_levels_against_the_exact_render(exact):
    assert measure(_frame_like(exact, exact.rgb), "max_error") == pytest.approx(0.0, abs=1e-9)
    off = exact.rgb + np.where(exact.mask[..., None], [3 / 255, 0.0, 6 / 255], 0.0)   # mean over RGB: 3
    frame = _frame_like(exact, off)
    assert measure(frame, "max_error") == pytest.approx(3.0)
    assert measure(frame, "mean_error") == pytest.approx(3.0)
    left = off.copy()
    left[:, 32:] = exact.rgb[:, 32:]                            # the right half exact again
    assert measure(_frame_like(exact, left), "mean_error", "right_half") == pytest.approx(0.0, abs=1e-9)
    assert measure(_frame_like(exact, left), "mean_error") == pytest.approx(1.5, rel=0.05)


def test_error_measures_need_an_analytic_surface(exact):
    plane = SPHERE.with_(mesh=ex.MeshSpec(name="plane", resolution=4))
    assert np.isnan(measure(_frame_like(exact, exact.rgb, plane), "max_error"))


def test_a_coarse_gouraud_sphere_is_measured_far_from_exact_and_a_fine_one_close():
    coarse = ex.render(SPHERE.with_(mesh=ex.MeshSpec(name="sphere", resolution=8)), "vertex",
                       window_size=(64, 64))
    fine = ex.render(SPHERE.with_(mesh=ex.MeshSpec(name="sphere", resolution=128)), "pixel",
                     window_size=(64, 64))
    assert measure(coarse, "max_error") > 30 > 5 > measure(fine, "max_error")


def test_an_error_task_on_a_plane_stays_open_and_says_why():
    text = ("+++\ntitle = \"T\"\ngoal = \"G\"\n[scene]\nmesh = {name = \"plane\"}\n"
            "lights = [{kind = \"point\"}]\n[[steps]]\n[[steps.tasks]]\ntext = \"exact\"\nkind = \"image\"\n"
            "measure = \"max_error\"\nop = \"<=\"\nvalue = 1.0\nsolution = {material = {ks = 0.0}}\n"
            "+++\nIntro\n\n## Step\nText\n")
    step = lesson_from_string(text, "t.md").steps[0]
    [status] = TaskChecker(step, size=(32, 32)).evaluate(step.scene)
    assert not status.done and "sphere and torus" in status.detail


TOGGLE = ("+++\ntitle = \"T\"\ngoal = \"G\"\n[scene]\nmaterial = {ks = 0.04, kd = 0.0}\n"
          "lights = [{kind = \"point\", position = [-3.0, 0.5, -3.0]}]\nview = {models = [\"phong\"]}\n"
          "[[steps]]\n[[steps.tasks]]\ntext = \"W matters little\"\nkind = \"image\"\n"
          "measure = \"max_brightness\"\ncompare = \"toggle\"\n"
          "on = {material = {fresnel = true}}\noff = {material = {fresnel = false}}\n"
          "op = \"<=\"\nvalue = 1.05\nsolution = {lights = {0 = {position = [2.0, 2.0, 5.0]}}}\n"
          "+++\nIntro\n\n## Step\nText\n")


def test_toggle_measures_the_state_both_ways_whatever_the_switch_says():
    step = lesson_from_string(TOGGLE, "t.md").steps[0]
    [task] = step.tasks
    assert task.needs_variants and "with on" in describe_task(task)
    checker = TaskChecker(step, size=(48, 48))
    [start] = checker.evaluate(step.scene)
    [switched] = checker.evaluate(apply_changes(step.scene, {"material": {"fresnel": True}}))
    assert not start.done and start.value == pytest.approx(switched.value) and start.value > 1.5
    [front] = checker.evaluate(step.solution_scene(task))
    assert front.done and front.value == pytest.approx(1.0, abs=0.05)
    # by hand: the same two renders, divided
    on = ex.render(apply_changes(step.scene, task.on), window_size=(48, 48))
    off = ex.render(apply_changes(step.scene, task.off), window_size=(48, 48))
    assert start.value == pytest.approx(measure(on, "max_brightness") / measure(off, "max_brightness"))


def test_toggle_without_a_renderer_stays_open_and_says_what_it_needs():
    step = lesson_from_string(TOGGLE, "t.md").steps[0]
    status = evaluate_task(step.tasks[0], step.scene)
    assert not status.done and status.error and "with and without" in status.error


@pytest.mark.parametrize("change, field, words", [
    (("off = {material = {fresnel = false}}\n", ""), "steps[0].tasks[0].off", ["missing", "toggle"]),
    (('compare = "toggle"', 'compare = "value"'), "steps[0].tasks[0].on", ["only compare"]),
    (("off = {material = {fresnel = false}}", "off = 3"), "steps[0].tasks[0].off", ["table"]),
    (("off = {material = {fresnel = false}}", "off = {material = {ks = 2.0}}"),
     "steps[0].tasks[0].off.material.ks", ["[0, 1]"]),
])
def test_a_malformed_toggle_names_its_key(change, field, words):
    old, new = change
    assert old in TOGGLE
    with pytest.raises(LessonError) as info:
        lesson_from_string(TOGGLE.replace(old, new, 1), "t.md")
    assert info.value.field == field, info.value
    for word in words:
        assert word in info.value.reason
