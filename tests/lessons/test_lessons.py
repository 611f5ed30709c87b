"""Lessons without rendering: the course loads, the format is checked field by field, tasks on the
state and the plan, scene-table merging, the Markdown converter and the image measures."""

from __future__ import annotations

import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import explorer as ex
from explorer.lessons import (
    LessonError,
    apply_changes,
    course_dirs,
    default_lessons_dir,
    evaluate_tasks,
    load_lesson,
    load_lessons,
    markdown_to_html,
    merge,
)
from explorer.lessons.loader import lesson_from_string
from explorer.lessons.measures import measure, region_mask
from explorer.lessons.tasks import compare, evaluate_task, state_value

COURSE_ORDER = [  # (id, a word its title must contain) — the course, in order
    ("01-ambient", "Ambient"), ("02-diffuse", "Lambert"), ("03-specular", "Specular"),
    ("04-consistency", "consistency"), ("05-multiple-lights", "Multiple lights"),
    ("06-light-distance", "distance"), ("07-blinn-phong", "Blinn-Phong"),
    ("08-blinn-simplification", "Blinn's simplification"), ("09-shading-frequency", "Shading frequency"),
    ("10-accuracy-cost", "accuracy"), ("11-fresnel", "Fresnel"), ("12-hard-cases", "Hard cases"),
    ("13-energy-and-normalisation", "Energy"),
    ("14-linear-light-and-the-display", "display"), ("15-brdf-cos", "BRDF·cos"),
    ("16-grazing-highlights", "grazing")]


@pytest.fixture(scope="module")
def course():
    return load_lessons()


def test_the_course_loads_in_the_lectures_order(course):
    assert course.errors == () and course.notes == ()
    assert [lesson.id for lesson in course] == [i for i, _ in COURSE_ORDER]
    for lesson, (_, word) in zip(course, COURSE_ORDER, strict=True):
        assert word in lesson.title


def test_every_lesson_has_goal_text_look_and_a_task(course):
    for lesson in course:
        assert lesson.goal and len(lesson.intro) > 200, lesson.id
        assert lesson.tasks, f"{lesson.id} has no task"
        for step in lesson.steps:
            assert step.title and step.text and step.look, (lesson.id, step.index)
        for task in lesson.tasks:
            assert task.text and isinstance(task.solution, dict) and task.solution, task.id


@pytest.mark.parametrize("lesson_id, formula", [
    ("01-ambient", "E_a = C_d·k_a"), ("02-diffuse", "E_d = I·C_d·k_d·cos α"),
    ("02-diffuse", "cos α = n·l"), ("03-specular", "r = 2n(n·l) − l"), ("03-specular", "(r·v)^h"),
    ("04-consistency", "k_a + k_d + k_s = 1"), ("04-consistency", "k_d + k_s"),
    ("05-multiple-lights", "E = E_a + Σ_i (E_{d,i} + E_{s,i})"),
    ("06-light-distance", "1/(c_1 + c_2·d + c_3·d²)"), ("07-blinn-phong", "h⃗ = (l + v)/|l + v|"),
    ("08-blinn-simplification", "h⃗_i = (l_i + v)/|l_i + v|"), ("11-fresnel", "W(α)"),
    ("12-hard-cases", "l + v = 0")])
def test_texts_use_the_lectures_formulas(course, lesson_id, formula):
    lesson = course.get(lesson_id)
    text = "\n".join([lesson.goal, lesson.intro, *(s.text for s in lesson.steps)])
    assert formula in text


def test_state_and_plan_tasks_fail_at_the_start_and_pass_at_their_solution(course):
    checked = 0
    for lesson in course:
        for step in lesson.steps:
            for task in step.tasks:
                if task.needs_frames:
                    continue
                assert not evaluate_task(task, step.scene).done, task.id
                assert evaluate_task(task, step.solution_scene(task)).done, task.id
                checked += 1
    assert checked >= 10


def test_steps_accumulate_their_changes(course):
    lesson = course.get("01-ambient")
    s0, s1, s2 = (s.scene for s in lesson.steps)
    assert (s0.material.ka, s0.material.kd) == (0.3, 0.0)
    assert (s1.material.ka, s1.material.kd) == (0.1, 0.6)
    assert (s2.material.ka, s2.material.kd) == (0.0, 0.7)
    assert s2.lights == s0.lights and lesson.scene == s0


def test_default_folder_is_the_repositorys_lessons_folder():
    assert default_lessons_dir() == Path(__file__).resolve().parents[2] / "lessons"
    assert course_dirs(["/x"])[1] == Path("/x")


# --- malformed lessons: one clear error naming file and field; the others still load -----------

GOOD = (default_lessons_dir() / "03-specular.md").read_text(encoding="utf-8")

BROKEN = {  # name -> (change to the good lesson, expected field, words the reason must contain)
    "bad-op": (('op = "<="', 'op = "=<"'), "steps[1].tasks[0].op", ["'=<'", "'<='"]),
    "bad-kind": (('kind = "image"', 'kind = "picture"'), "steps[0].tasks[0].kind", ["'picture'", "state"]),
    "bad-field": (('field = "specular"', 'field = "specualr"'), "steps[1].tasks[1].field",
                  ["specualr", "'specular'"]),
    "bad-measure": (('measure = "highlight_radius"', 'measure = "highlight_size"'),
                    "steps[0].tasks[0].measure", ["highlight_radius"]),
    "bad-region": (('to = "start"', 'to = "start"\nregion = "left"'), "steps[0].tasks[0].region",
                   ["left_half"]),
    "bad-scene": (("ks = 0.3, shininess", "ks = 1.5, shininess"), "scene.material.ks", ["[0, 1]"]),
    "bad-solution": (("solution = {material = {shininess = 40.0}}", "solution = {material = {ks = 2.0}}"),
                     "steps[0].tasks[0].solution.material.ks", ["[0, 1]"]),
    "bad-changes": (("changes = {material = {shininess = 100.0}}",
                     "changes = {lights = {3 = {enabled = false}}}"), "steps[1].changes", ["next one"]),
    "bad-value-type": (("value = 0.6", "value = \"zero\""), "steps[1].tasks[0].value", ["number"]),
    "bad-op-for-bool": (('field = "specular"\nvalue = false', 'field = "specular"\nop = "<"\nvalue = false'),
                        "steps[1].tasks[1].op", ["'=='"]),
    "no-tolerance": (("tolerance = 0.06\n", ""), "steps[0].tasks[0].tolerance", ["tolerance"]),
    "no-solution": (("solution = {material = {shininess = 40.0}}\n", ""), "steps[0].tasks[0].solution",
                    ["missing"]),
    "no-title": (('title = "Specular highlights: Phong\'s $(r·v)^h$"\n', ""), "title", ["missing"]),
    "unknown-key": (("goal =", "gaol = \"x\"\ngoal ="), "gaol", ["goal"]),
    "step-count": (("## Highlight on, highlight off", "### Highlight on, highlight off"), "steps",
                   ["2 [[steps]]", "1 '## '"]),
    "toml-syntax": (('title = "Specular', 'title = Specular'), None, ["TOML", "line 2"]),
}


def _broken_text(change):
    old, new = change
    assert old in GOOD, old
    return GOOD.replace(old, new, 1)


@pytest.mark.parametrize("name", sorted(BROKEN))
def test_a_malformed_lesson_names_file_and_field(tmp_path, name):
    change, field, words = BROKEN[name]
    path = tmp_path / f"{name}.md"
    path.write_text(_broken_text(change), encoding="utf-8")
    with pytest.raises(LessonError) as info:
        load_lesson(path)
    err = info.value
    assert err.path == str(path) and err.field == field, str(err)
    for word in words:
        assert word in err.reason, (word, str(err))
    assert str(err).startswith(f"{path}: ")


def test_other_lessons_still_load_next_to_broken_ones(tmp_path):
    (tmp_path / "50-good.md").write_text(GOOD, encoding="utf-8")
    for name, (change, _, _) in BROKEN.items():
        (tmp_path / f"60-{name}.md").write_text(_broken_text(change), encoding="utf-8")
    (tmp_path / "61-no-front-matter.md").write_text("# Just Markdown\n", encoding="utf-8")
    (tmp_path / "README.md").write_text("not a lesson", encoding="utf-8")
    (tmp_path / "_draft.md").write_text("not a lesson either", encoding="utf-8")
    course = load_lessons([tmp_path])
    assert course.ids == ("50-good",)
    assert len(course.errors) == len(BROKEN) + 1
    assert {Path(e.path).name for e in course.errors} == \
        {f"60-{n}.md" for n in BROKEN} | {"61-no-front-matter.md"}
    front = next(e for e in course.errors if e.path.endswith("61-no-front-matter.md"))
    assert "+++" in front.reason


def test_a_teachers_lesson_replaces_the_built_in_one_with_the_same_id(tmp_path):
    (tmp_path / "03-specular.md").write_text(GOOD.replace("Specular highlights", "My highlights"),
                                             encoding="utf-8")
    (tmp_path / "99-extra.md").write_text(GOOD.replace("Specular highlights", "Extra"), encoding="utf-8")
    course = load_lessons(course_dirs([tmp_path]))
    assert course.errors == ()
    assert course.get("03-specular").title.startswith("My highlights")
    assert course.ids[2] == "03-specular" and course.ids[-1] == "99-extra"
    assert len(course) == len(load_lessons()) + 1             # one added, one replaced
    assert len(course.notes) == 1 and "03-specular" in course.notes[0] and str(tmp_path) in course.notes[0]


def test_two_files_with_one_id_in_a_folder_is_an_error(tmp_path):
    (tmp_path / "a.md").write_text(GOOD.replace("+++\n", '+++\nid = "same"\n', 1), encoding="utf-8")
    (tmp_path / "b.md").write_text(GOOD.replace("+++\n", '+++\nid = "same"\n', 1), encoding="utf-8")
    course = load_lessons(tmp_path)
    assert course.ids == ("same",)
    assert len(course.errors) == 1 and course.errors[0].field == "id" and "a.md" in course.errors[0].reason


def test_a_missing_folder_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_lessons([tmp_path / "nope"])


def test_copied_course_folder_loads_the_same(tmp_path):
    shutil.copytree(default_lessons_dir(), tmp_path / "copy")
    assert load_lessons(tmp_path / "copy").ids == load_lessons().ids


# --- tasks -----------------------------------------------------------------------------------

def _lesson(tasks_toml: str, scene_toml: str = "material = {ks = 0.3}\nlights = [{kind = \"point\"}]"):
    text = (f"+++\ntitle = \"T\"\ngoal = \"G\"\n[scene]\n{scene_toml}\n[[steps]]\n{tasks_toml}\n+++\n"
            "Intro\n\n## Step\n\nText\n")
    return lesson_from_string(text, "test.md")


def test_state_fields_read_the_scene_and_its_derived_quantities():
    scene = ex.Scene(material=ex.Material(ka=0.2, kd=0.5, ks=0.3),
                     lights=[ex.PointLight(position=(0, 0, 4), attenuation=(1.0, 0.5, 0.0)),
                             ex.DirectionalLight(direction=(0, 0, 1), enabled=False)],
                     camera=ex.Camera(position=(0, 0, 5)))
    assert state_value(scene, "material.ka+kd+ks") == pytest.approx(1.0)
    assert state_value(scene, "material.kd+ks") == pytest.approx(0.8)
    assert state_value(scene, "light_count") == 2 and state_value(scene, "enabled_lights") == 1
    assert state_value(scene, "lights[0].distance") == pytest.approx(4.0)
    assert state_value(scene, "lights[0].f_att") == pytest.approx(1 / (1 + 0.5 * 4))
    assert state_value(scene, "lights[0].l_dot_v") == pytest.approx(1.0)     # light at the eye's side
    assert state_value(scene, "lights[1].l_dot_v") == pytest.approx(-1.0)    # opposite the viewer
    assert state_value(scene, "lights[0].position[2]") == 4.0
    assert state_value(scene, "view.shading") == "pixel"


def test_a_task_on_a_light_that_is_not_there_stays_open():
    lesson = _lesson('[[steps.tasks]]\ntext = "x"\nkind = "state"\nfield = "lights[1].enabled"\n'
                     'value = true\nsolution = {lights = {1 = {kind = "point"}}}')
    step = lesson.steps[0]
    [status] = evaluate_tasks(step, step.scene)
    assert not status.done and "no light 2" in status.detail and status.error is None
    [status] = evaluate_tasks(step, step.solution_scene(step.tasks[0]))
    assert status.done


def test_an_image_task_without_frames_stays_open_and_says_why():
    lesson = _lesson('[[steps.tasks]]\ntext = "x"\nkind = "image"\nmeasure = "max_brightness"\n'
                     'op = ">"\nvalue = 0.5\nsolution = {material = {ks = 1.0}}')
    [status] = evaluate_tasks(lesson, lesson.scene)
    assert not status.done and status.error == "needs rendered frames of phong"


def test_plan_tasks_follow_the_plans_decisions():
    lesson = _lesson('[[steps.tasks]]\ntext = "x"\nkind = "plan"\nfield = "lights[0].attenuation"\n'
                     'value = "distance"\nsolution = {lights = {0 = {attenuation = [0.0, 0.0, 1.0]}}}')
    step = lesson.steps[0]
    assert evaluate_tasks(step, step.scene)[0].value == "none"
    assert evaluate_tasks(step, step.solution_scene(step.tasks[0]))[0].done


@pytest.mark.parametrize("x, op, value, tol, expected", [
    (0.1 + 0.2, "==", 0.3, None, True), (0.3, "!=", 0.3, None, False), (1, "<", 2, None, True),
    (2, "<=", 2, None, True), (2, ">", 2, None, False), (3, ">=", 2, None, True),
    (0.94, "within", 1.0, 0.05, False), (0.96, "within", 1.0, 0.05, True),
    (float("nan"), ">=", 0, None, False), (float("inf"), ">=", 3, None, True),
    ("pixel", "==", "pixel", None, True), (True, "==", 1, None, False),
    ([0, 0, 1], "==", [0, 0, 1.0], None, True), ([0, 0, 1], "!=", [0, 0, 2], None, True)])
def test_compare(x, op, value, tol, expected):
    assert compare(x, op, value, tol) is expected


# --- scene tables ------------------------------------------------------------------------------

def test_merge_tables_lists_and_numbered_lights():
    base = {"material": {"ka": 0.1, "ks": 0.3}, "lights": [{"kind": "point"}, {"kind": "point"}]}
    assert merge(base, {"material": {"ks": 0.0}})["material"] == {"ka": 0.1, "ks": 0.0}
    assert merge(base, {"lights": [{"kind": "directional"}]})["lights"] == [{"kind": "directional"}]
    merged = merge(base, {"lights": {"1": {"enabled": False}, "2": {"kind": "directional"}}})
    assert merged["lights"] == [{"kind": "point"}, {"kind": "point", "enabled": False},
                                {"kind": "directional"}]
    assert base["lights"] == [{"kind": "point"}, {"kind": "point"}]          # inputs unchanged
    with pytest.raises(ValueError, match="next one to add is 2"):
        merge(base, {"lights": {"5": {"kind": "point"}}})
    with pytest.raises(ValueError, match="item numbers"):
        merge(base, {"lights": {"first": {"kind": "point"}}})


def test_apply_changes_to_a_scene():
    scene = ex.Scene(lights=[ex.PointLight()], material=ex.Material(ks=0.3))
    changed = apply_changes(scene, {"material": {"ks": 0.0}, "lights": {"0": {"intensity": 2.0}}})
    assert changed.material.ks == 0.0 and changed.lights[0].intensity == 2.0
    assert changed.material.kd == scene.material.kd and changed.camera == scene.camera


# --- Markdown ----------------------------------------------------------------------------------

def test_markdown_escapes_html_and_sets_formulas():
    out = markdown_to_html("# T\n\n<script>alert(1)</script> $E_{s,i} = (n·h)^h$ [x](javascript:alert(1))")
    assert "<script>" not in out and "&lt;script&gt;" in out
    assert '<span class="formula">E<sub>s,i</sub> = (n·h)<sup>h</sup></span>' in out
    assert "href" not in out
    assert markdown_to_html("1. a\n2. b") == "<ol>\n<li>a</li>\n<li>b</li>\n</ol>"
    assert markdown_to_html("```\n<b>*x*</b>\n```") == "<pre><code>&lt;b&gt;*x*&lt;/b&gt;\n</code></pre>"
    assert markdown_to_html("**k_d** and *k_s*") == "<p><strong>k_d</strong> and <em>k_s</em></p>"


def test_formulas_are_read_before_emphasis_and_tex_spaces_become_spaces():
    from explorer.lessons.markdown import inline_to_html, markdown_to_text

    assert inline_to_html("$a*b$ and $c*d$") == \
        '<span class="formula">a*b</span> and <span class="formula">c*d</span>'
    display = markdown_to_html("text\n\n$$∫ cos θ dω = π \\qquad N(h) = (h + 2)/2$$")
    assert display.endswith('<div class="formula display">∫ cos θ dω = π \u2003\u2003 N(h) = (h + 2)/2</div>')
    assert markdown_to_text("raise $k_d$, *then* `look`") == "raise k_d, then look"


# --- measures on a hand-made frame ---------------------------------------------------------------

def _frame(rgb, mask):
    rgb = np.asarray(rgb, dtype=np.float64)
    mask = np.asarray(mask, bool)
    return SimpleNamespace(rgb=rgb, mask=mask, clipped=mask & (rgb > 1).any(-1))


def test_measures_on_a_known_image():
    rgb = np.zeros((4, 4, 3))
    rgb[:, :2] = 0.5                 # left half grey
    rgb[1, 1] = 2.0                  # one overflowing pixel
    rgb[2, 2:] = 1.0                 # two white pixels on the right
    mask = np.ones((4, 4), bool)
    mask[3, 3] = False
    f = _frame(rgb, mask)
    assert measure(f, "max_brightness") == pytest.approx(2.0)
    assert measure(f, "mean_brightness", "left_half") == pytest.approx((7 * 0.5 + 2.0) / 8)
    assert measure(f, "mean_brightness", "right_half") == pytest.approx(2.0 / 7)
    assert measure(f, "highlight_area") == 1.0
    assert measure(f, "highlight_area", "right_half") == 2.0
    assert measure(f, "highlight_radius", "right_half") == pytest.approx(np.sqrt(2 / np.pi))
    assert measure(f, "highlight_area", "left_half", threshold=0.2) == 8.0
    assert measure(f, "clipped_fraction") == pytest.approx(1 / 15)
    assert measure(f, "coverage") == pytest.approx(15 / 16)
    assert measure(f, "coverage", "bottom_half") == pytest.approx(7 / 8)
    assert np.isnan(measure(_frame(rgb, np.zeros((4, 4))), "mean_brightness"))
    assert region_mask("center", (4, 4)).sum() == 4


# --- hostile lesson files: refused before the parser, ids that name files ---------------------

def _front_matter_with(line: str) -> str:
    """The good lesson with ``line`` at the end of its front matter."""
    end = GOOD.index("\n+++\n", 4)
    return f"{GOOD[:end]}\n{line}{GOOD[end:]}"


@pytest.fixture
def no_parser(monkeypatch):
    import tomllib

    monkeypatch.setattr(tomllib, "loads", lambda *a, **k: pytest.fail("tomllib.loads was called"))


def test_a_deep_dotted_key_in_the_front_matter_is_refused_before_tomllib(tmp_path, no_parser):
    path = tmp_path / "deep.md"
    path.write_text(_front_matter_with("a" + ".a" * 49_999 + " = 1"), encoding="utf-8")
    with pytest.raises(LessonError) as info:
        load_lesson(path)
    assert str(info.value) == (f"{path}: a key 50000 levels deep (a.a.a…); a lesson's front matter "
                               "allows at most 8")
    assert info.value.field is None


def test_deep_nesting_in_the_front_matter_is_refused_before_tomllib(no_parser):
    with pytest.raises(LessonError, match=r"^n\.md: arrays or tables nested 100000 deep; a lesson's front "
                                          r"matter allows at most 8$"):
        lesson_from_string(_front_matter_with("x = " + "[" * 100_000), "n.md")


def test_a_huge_integer_in_the_front_matter_is_a_lesson_error():
    with pytest.raises(LessonError, match="TOML value error in the front matter"):
        lesson_from_string(_front_matter_with("x = 1" + "0" * 5000), "big.md")


def test_a_named_pipe_is_refused_without_blocking(tmp_path):
    import os
    import signal

    fifo = tmp_path / "20-pipe.md"
    os.mkfifo(fifo)
    signal.signal(signal.SIGALRM, lambda *a: pytest.fail("reading the named pipe blocked"))
    signal.alarm(5)
    try:
        with pytest.raises(LessonError, match=r"20-pipe\.md: is a named pipe \(FIFO\), not a lesson file"):
            load_lesson(fifo)
        assert load_lessons(tmp_path).ids == ()                    # and the folder skips it
    finally:
        signal.alarm(0)


@pytest.mark.parametrize("bad_id", ["nl\n", "x\n", "../x", "a/b", "", "-x", "a b", "é"])
def test_an_id_must_be_letters_digits_dash_underscore_to_the_end(bad_id):
    import json

    with pytest.raises(LessonError) as info:
        lesson_from_string(GOOD.replace("+++\n", f"+++\nid = {json.dumps(bad_id)}\n", 1), "x.md")
    assert info.value.field == "id" and repr(bad_id) in info.value.reason


def test_export_refuses_an_id_that_cannot_name_a_file(tmp_path, course):
    from dataclasses import replace

    from explorer.lessons.export import export_lesson

    lesson = replace(course.get("03-specular"), id="nl\n")
    with pytest.raises(ValueError, match="cannot name a file"):
        export_lesson(lesson, tmp_path, renderer=object())         # refused before anything renders
    assert list(tmp_path.iterdir()) == []


def test_field_paths_and_bare_keys_match_to_the_end():
    from explorer.lessons.tables import to_toml
    from explorer.lessons.taskspec import STATE_FIELDS, field_type

    assert field_type(STATE_FIELDS, "material.ks") == "number"
    with pytest.raises(ValueError, match="is not a field"):
        field_type(STATE_FIELDS, "material.ks\n")
    assert to_toml({"ks\n": 1}) == '"ks\\n" = 1\n'                    # quoted, not written bare
    with pytest.raises(ex.SceneFileError, match="unknown field"):
        apply_changes(ex.Scene(), {"material": {"ks\n": 0.5}})


# --- links in the Markdown: only inside the course -------------------------------------------

ALLOWED_TAGS = {"p", "em", "strong", "code", "pre", "a", "span", "sub", "sup", "ul", "ol", "li",
                "blockquote", "div", "h1", "h2", "h3", "h4", "h5", "h6"}
ALLOWED_ATTRIBUTES = {("a", "href"), ("span", "class"), ("div", "class")}


def assert_safe(out: str) -> None:
    """Only the converter's own tags and attributes, and every href stays inside the course."""
    import re
    from html.parser import HTMLParser

    class Check(HTMLParser):
        def handle_starttag(self, tag, attrs):
            assert tag in ALLOWED_TAGS, (tag, out)
            for name, value in attrs:
                assert (tag, name) in ALLOWED_ATTRIBUTES, (tag, name, out)
                if name == "href":
                    assert re.fullmatch(r"#[\w.-]*|[\w.-][\w./-]*(#[\w.-]*)?", value, re.ASCII), (value, out)
                    assert not value.startswith("/") and ":" not in value

    Check().feed(out)


INJECTIONS = [
    "<script>alert(1)</script>", "<img src=x onerror=alert(1)>", "[x](javascript:alert(1))",
    "[x](JaVaScRiPt:alert(1))", "[x](data:text/html;base64,PHNjcmlwdD4=)", "[x](//evil.example/x)",
    "[x](https://evil.example/)", "[x](http://evil.example/)", "[x](/etc/passwd)",
    "[x](\\\\evil.example\\x)", "[x](vbscript:msgbox)", "[x](file:///etc/passwd)",
    '[x](02.html"onmouseover="alert(1))', "[<b>x</b>](02.html)", "`<script>`", "$<script>$",
    "**<i>x</i>**", "# <h1>x", "> <iframe src=//evil>", "- <svg onload=alert(1)>",
    "```\n</pre><script>x</script>\n```", "$$<img src=x onerror=1>$$", '[x](#"><script>)',
    "&lt;script&gt;", "[x](%2F%2Fevil.example)", "[x]( //evil)", "[*x*](//evil.example)",
]


@pytest.mark.parametrize("text", INJECTIONS)
def test_lesson_markdown_cannot_inject_html_or_leave_the_course(text):
    out = markdown_to_html(text)
    assert_safe(out)
    assert "<script" not in out and "//evil" not in out.split("href=")[-1].split(">")[0]


def test_links_to_other_hosts_are_plain_text_and_course_links_stay_links():
    from explorer.lessons.markdown import inline_to_html

    assert inline_to_html("[x](//evil.example/x)") == "x (//evil.example/x)"
    assert inline_to_html("see [the paper](https://example.org/p.pdf)") == \
        "see the paper (https://example.org/p.pdf)"
    assert inline_to_html("[next](02-diffuse.html)") == '<a href="02-diffuse.html">next</a>'
    assert inline_to_html("[goal](#goal)") == '<a href="#goal">goal</a>'
    assert inline_to_html("[step](02-diffuse.html#step-2)") == '<a href="02-diffuse.html#step-2">step</a>'


def test_the_offline_handout_has_no_link_to_another_host():
    import re

    from explorer.lessons.export import handout_html

    links = "Read [more](//evil.example/x) or [this](https://evil.example/)."
    text = GOOD.replace("\n## ", f"\n{links}\n\n## ", 1)
    lesson = lesson_from_string(text, "03-specular.md")
    page = handout_html(lesson, [])
    assert not re.search(r'(src|href)\s*=\s*"(https?:)?//', page)
    assert "more (//evil.example/x)" in page and "this (https://evil.example/)" in page
