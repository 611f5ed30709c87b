"""Lessons with rendering: every step renders, every task fails at its start and passes at its
solution, the live checker, the export (figures + offline handouts) and ``explorer lessons``."""

from __future__ import annotations

import base64
import io
import re
from dataclasses import replace

import numpy as np
import pytest
from PIL import Image

from explorer.cli import main
from explorer.export.compose import layout
from explorer.export.pngmeta import read_scene
from explorer.lessons import TaskChecker, apply_changes, inline_html, load_lessons, verify_lesson
from explorer.lessons.checker import render_check_frames
from explorer.lessons.loader import lesson_from_string

COURSE = load_lessons()
SMALL = (64, 64)


@pytest.mark.parametrize("lesson", COURSE.lessons, ids=COURSE.ids)
def test_every_task_fails_at_its_start_and_passes_at_its_solution(lesson):
    assert verify_lesson(lesson) == []


@pytest.mark.parametrize("lesson", COURSE.lessons, ids=COURSE.ids)
def test_every_step_renders_a_lit_object(lesson):
    for step in lesson.steps:
        frames = render_check_frames(step.scene, step.scene.view.models, SMALL)
        assert set(frames) == set(step.scene.view.models)
        for frame in frames.values():
            assert frame.mask.mean() > 0.2, (lesson.id, step.index)
            assert np.isfinite(frame.rgb).all()
            covered = frame.rgb[frame.mask]
            assert covered.max() > 0.02, (lesson.id, step.index)       # not black


def test_verify_reports_a_task_that_is_done_before_anything_changed():
    text = ("+++\ntitle = \"T\"\ngoal = \"G\"\n[scene]\nmaterial = {ks = 0.3}\n"
            "lights = [{kind = \"point\"}]\n[[steps]]\n[[steps.tasks]]\ntext = \"bright\"\nkind = \"image\"\n"
            "measure = \"max_brightness\"\nop = \">\"\nvalue = 0.01\nsolution = {material = {ks = 0.0}}\n"
            "+++\nIntro\n\n## Step\nText\n")
    problems = verify_lesson(lesson_from_string(text, "t.md"), size=SMALL)
    assert len(problems) == 1 and "already done at the start" in problems[0] and "t.md" in problems[0]


def test_the_live_checker_follows_the_students_changes():
    step = COURSE.get("03-specular").steps[0]           # "shrink the highlight to half its radius"
    checker = TaskChecker(step)
    assert checker.needs_frames
    [start] = checker.evaluate(step.scene)
    assert start.state == "open" and start.value == pytest.approx(1.0)
    [too_far] = checker.evaluate(apply_changes(step.scene, {"material": {"shininess": 200.0}}))
    assert too_far.state == "open" and too_far.value < 0.4               # a quarter, not a half
    glossy = apply_changes(step.scene, {"material": {"shininess": 40.0}})  # 4× h: half the radius
    [done] = checker.evaluate(glossy)
    assert done.state == "done" and abs(done.value - 0.5) <= 0.06 and "done" in done.detail
    # orbiting the view does not complete or undo a task: images are measured from the step's camera
    orbit = replace(glossy.camera, position=(4.0, 1.0, 3.0))
    [still] = checker.evaluate(glossy.with_(camera=orbit))
    assert still.done and still.value == pytest.approx(done.value)


def test_state_tasks_do_not_render():
    step = COURSE.get("08-blinn-simplification").steps[0]
    checker = TaskChecker(step)
    assert not checker.needs_frames
    [status] = checker.evaluate(apply_changes(step.scene, {"viewer": "infinite"}))
    assert status.done


# --- export and the command line ---------------------------------------------------------------

@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("handouts")
    assert main(["lessons", "export", "--out", str(out), "--size", "96x96"]) == 0
    return out


def _image(path):
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)


def _panels(path, scene):
    """Only the rendered panels of an exported figure (labels and caption cut away)."""
    image = _image(path)
    lay = layout(len(scene.view.models), (96, 96))
    boxes = [lay.panel_box(i) for i in range(len(scene.view.models))]
    return np.concatenate([image[top:bottom, left:right] for left, top, right, bottom in boxes], axis=1)


def test_export_writes_an_index_a_handout_and_figures_per_lesson(exported):
    assert (exported / "index.html").is_file()
    for lesson in COURSE:
        assert (exported / f"{lesson.id}.html").is_file()
        names = sorted(p.name for p in (exported / lesson.id).glob("*.png"))
        expected = sorted([f"step-{s.index + 1}.png" for s in lesson.steps]
                          + [f"step-{s.index + 1}-solved.png" for s in lesson.steps if s.tasks])
        assert names == expected, lesson.id


def test_exported_figures_are_not_blank_and_change_where_the_step_changes(exported):
    for lesson in COURSE:
        folder = exported / lesson.id
        for step in lesson.steps:
            start = _panels(folder / f"step-{step.index + 1}.png", step.scene)
            assert start.std() > 3 and np.ptp(start) > 40, (lesson.id, step.index)    # not blank
            if step.tasks and any(t.kind == "image" for t in step.tasks):     # the image shows the change
                solved = _panels(folder / f"step-{step.index + 1}-solved.png", step.scene)
                assert np.abs(solved - start).max() > 20, (lesson.id, step.index)
            before = lesson.steps[step.index - 1]
            if step.index and step.scene.with_(camera=before.scene.camera) != before.scene:
                previous = _panels(folder / f"step-{step.index}.png", before.scene)
                assert previous.shape != start.shape or np.abs(previous - start).max() >= 10, \
                    (lesson.id, step.index)


def test_exported_figures_carry_their_scene(exported):
    lesson = COURSE.get("04-consistency")
    scene = read_scene(exported / lesson.id / "step-2.png")
    assert scene.material == lesson.steps[1].scene.material
    assert scene.lights == lesson.steps[1].scene.lights and scene.view.size == (96, 96)


def test_handouts_are_self_contained(exported):
    index = (exported / "index.html").read_text(encoding="utf-8")
    for lesson in COURSE:
        assert f'href="{lesson.id}.html"' in index
        page = (exported / f"{lesson.id}.html").read_text(encoding="utf-8")
        assert "<script" not in page.lower()
        assert not re.search(r'(src|href)\s*=\s*"(https?:)?//', page), lesson.id       # nothing online
        images = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
        assert len(images) == len(list((exported / lesson.id).glob("*.png"))), lesson.id
        Image.open(io.BytesIO(base64.b64decode(images[0]))).verify()
        assert inline_html(lesson.steps[0].title) in page, lesson.id            # formulas set
        assert 'href="index.html"' in page
    ambient = (exported / "01-ambient.html").read_text(encoding="utf-8")
    assert '<div class="formula display">E<sub>a</sub> = C<sub>d</sub>·k<sub>a</sub></div>' in ambient
    assert "Make the object twice as bright" in ambient


def test_cli_list_shows_the_course(capsys):
    assert main(["lessons", "list"]) == 0
    out = capsys.readouterr().out
    for lesson in COURSE:
        assert f"[{lesson.id}]" in out
    assert f"{len(COURSE)} lesson(s), {sum(len(s.tasks) for s in COURSE)} task(s)" in out


def test_cli_reports_a_broken_teachers_lesson_and_lists_the_rest(tmp_path, capsys):
    (tmp_path / "20-broken.md").write_text("+++\ntitle = \"x\"\n+++\n", encoding="utf-8")
    assert main(["lessons", "list", "--lessons", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert "[12-hard-cases]" in captured.out
    assert f"{tmp_path / '20-broken.md'}: goal: missing" in captured.err


def test_cli_errors_for_a_missing_folder_and_an_unknown_lesson(tmp_path, capsys):
    assert main(["lessons", "list", "--lessons", str(tmp_path / "nope")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["lessons", "export", "--out", str(tmp_path / "o"), "--only", "99-nope"]) == 2
    assert "no lesson '99-nope'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_cli_check_and_export_of_one_lesson(tmp_path, capsys):
    assert main(["lessons", "check", "--only", "08-blinn-simplification"]) == 0
    assert "ok   08-blinn-simplification: 2 task(s)" in capsys.readouterr().out
    assert main(["lessons", "export", "--out", str(tmp_path), "--only", "01-ambient", "--size", "48x32"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["01-ambient", "01-ambient.html", "index.html"]
    assert Image.open(tmp_path / "01-ambient" / "step-1.png").size[0] > 48


# --- the UI's session ---------------------------------------------------------------------------

def test_lesson_session_walks_a_lesson_and_checks_its_tasks_live():
    import json

    from explorer.lessons import LessonSession

    session = LessonSession(COURSE, check_size=SMALL)
    assert [c["id"] for c in session.catalogue()] == list(COURSE.ids)
    assert session.state()["lesson_id"] == "" and session.state()["tasks"] == []
    scene = session.open("03-specular")
    assert scene == COURSE.get("03-specular").scene and session.needs_frames
    state = session.state(session.check(scene))
    json.dumps(state)                                                  # JSON-ready for trame
    assert state["step_index"] == 0 and state["step_count"] == 2 and state["has_next"]
    assert [t["state"] for t in state["tasks"]] == ["open"] and not state["all_done"]
    assert "<h2>Specular highlights" in state["intro_html"] and "lesson-tasks" in state["step_html"]
    solved = session.solution("03-specular:1.1", scene)
    state = session.state(session.check(solved))
    assert state["all_done"] and state["tasks"][0]["state"] == "done"
    assert 'class="done"' in state["step_html"]
    second = session.next()
    assert second == COURSE.get("03-specular").steps[1].scene
    assert [t["state"] for t in session.state()["tasks"]] == ["open", "open"]
    assert session.needs_frames                                        # an image and a plan task
    assert session.next() == second                                    # stays on the last step
    assert session.reset() == scene and session.step_index == 0
    with pytest.raises(ValueError, match="no lesson '99'"):
        session.open("99")
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        session.go(2)
    with pytest.raises(ValueError, match="no task"):
        session.solution("nope", scene)
