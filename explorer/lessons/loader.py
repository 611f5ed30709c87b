"""Read lesson files: Markdown with a TOML front matter between ``+++`` lines.

A lesson file (see ``lessons/README.md`` for the whole format)::

    +++
    title = "Ambient light"
    goal = "E_a = C_d·k_a is globally constant: see why it flattens the object."

    [scene]                                  # the starting scene: the fields of a scene file
    material = {ka = 0.3, kd = 0.0, ks = 0.0}

    [[steps]]                                # one [[steps]] table per "## " section below
    look = "The sphere is a flat disc."
    [[steps.tasks]]
    text = "Double the ambient term."
    kind = "state"
    field = "material.ka"
    op = ">="
    value = 0.6
    solution = {material = {ka = 0.6}}
    +++
    Introduction (Markdown) ...

    ## The first step's title
    Its text ...

:func:`load_lessons` reads every ``*.md`` file of the given folders (not ``README.md``, nor names
starting with ``_`` or ``.``).  A file that cannot be used becomes one :class:`LessonError`
naming the file and the field, in ``LessonSet.errors``; the other lessons still load.  A lesson
whose ``id`` (default: the file name without ``.md``) appeared in an earlier folder **replaces**
it — that is how a teacher's folder (``--lessons DIR``) overrides a built-in lesson — and
``LessonSet.notes`` says so; two files with the same id in one folder are an error.

Only regular files are read (:mod:`explorer.io.userfiles`), and the front matter passes
:func:`explorer.io.textlimits.check_toml` (keys of at most 8 dotted parts, tables and arrays
nested at most 8 deep) before :mod:`tomllib` parses it.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ..io.scenefile import SceneFileError
from ..io.textlimits import TextLimitError, check_toml
from ..io.userfiles import UserFileError, read_user_file
from .model import Lesson, LessonError, LessonSet, Step, Table, Task, is_lesson_id
from .tables import merge, scene_from_table
from .taskspec import TaskSpecError, parse_task

#: Largest lesson file read (a lesson is a few kilobytes).
MAX_LESSON_BYTES = 1 << 20
_TOP_KEYS = ("id", "title", "goal", "order", "scene", "steps")
_STEP_KEYS = ("look", "changes", "tasks")
_FENCE = "+++"


def default_lessons_dir() -> Path:
    """The course shipped with the explorer: ``explorer/course``, in a checkout a link to the
    repository's top-level ``lessons/`` folder (resolved to it), in a wheel a copy of its files."""
    import explorer

    return (Path(explorer.__file__).resolve().parent / "course").resolve()


def course_dirs(extra: Iterable[str | os.PathLike[str]] = ()) -> list[Path]:
    """The built-in folder followed by a teacher's folders (later ones override earlier ones)."""
    return [default_lessons_dir(), *(Path(d) for d in extra)]


def lesson_files(folder: str | os.PathLike[str]) -> list[Path]:
    """The lesson files of a folder, sorted by name; ValueError if the folder does not exist."""
    path = Path(folder)
    if not path.is_dir():
        where = " (the built-in course: explorer/course, a link to the repository's lessons/ " \
                "folder, is missing)" if path == default_lessons_dir() else ""
        raise ValueError(f"lessons folder {os.fspath(path)!r} does not exist{where}")
    return sorted(p for p in path.iterdir() if p.suffix == ".md" and p.is_file()
                  and p.name.lower() != "readme.md" and not p.name.startswith(("_", ".")))


def load_lessons(dirs: Iterable[str | os.PathLike[str]] | str | os.PathLike[str] | None = None
                 ) -> LessonSet:
    """Load the lessons of ``dirs`` (default: :func:`default_lessons_dir`), in course order.

    >>> course = load_lessons()
    >>> course.errors, course.lessons[0].title.startswith("Ambient")
    ((), True)
    """
    if dirs is None:
        dirs = [default_lessons_dir()]
    elif isinstance(dirs, (str, os.PathLike)):
        dirs = [dirs]
    by_id: dict[str, Lesson] = {}
    errors: list[LessonError] = []
    notes: list[str] = []
    for folder in dirs:
        seen: dict[str, str] = {}
        for path in lesson_files(folder):
            try:
                lesson = load_lesson(path)
            except LessonError as exc:
                errors.append(exc)
                continue
            if lesson.id in seen:
                errors.append(LessonError(lesson.path, "id", f"lesson id {lesson.id!r} is already used by "
                                                            f"{seen[lesson.id]}; ids must be unique"))
                continue
            seen[lesson.id] = lesson.path
            if lesson.id in by_id:
                notes.append(f"lesson {lesson.id!r}: {lesson.path} replaces {by_id[lesson.id].path}")
            by_id[lesson.id] = lesson
    lessons = sorted(by_id.values(), key=lambda s: (s.order, s.id))
    return LessonSet(tuple(lessons), tuple(errors), tuple(notes))


def load_lesson(path: str | os.PathLike[str]) -> Lesson:
    """Read one lesson file; any mistake raises one :class:`LessonError` (file + field)."""
    source = os.fspath(path)
    try:                                # only a regular file: a named pipe would block
        data = read_user_file(source, limit=MAX_LESSON_BYTES, what="a lesson file")
    except UserFileError as exc:
        raise LessonError(source, None, exc.reason) from None
    try:
        text = data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError:
        raise LessonError(source, None, "not UTF-8 text; save the file as UTF-8") from None
    return lesson_from_string(text, source)


def split_front_matter(text: str, source: str) -> tuple[str, str, int]:
    """(front matter, Markdown body, line number where the body starts)."""
    lines = text.replace("\r\n", "\n").split("\n")
    if not lines or lines[0].strip() != _FENCE:
        raise LessonError(source, None, "a lesson file starts with a line '+++', then the TOML front "
                                        "matter (title, goal, [scene], [[steps]]), then '+++', then "
                                        "the Markdown text")
    for i in range(1, len(lines)):
        if lines[i].strip() == _FENCE:
            return "\n".join(lines[1:i]), "\n".join(lines[i + 1:]), i + 2
    raise LessonError(source, None, "the front matter has no closing '+++' line")


def split_sections(body: str) -> tuple[str, list[tuple[str, str]]]:
    """(introduction, [(step title, step text), ...]): a step section starts at each ``## `` line
    (outside fenced code blocks)."""
    intro: list[str] = []
    sections: list[tuple[str, list[str]]] = []
    fenced = False
    for line in body.split("\n"):
        if line.strip().startswith("```"):
            fenced = not fenced
        if not fenced and re.match(r"^##\s+\S", line) and not line.startswith("###"):
            sections.append((line[2:].strip().rstrip("#").strip(), []))
        elif sections:
            sections[-1][1].append(line)
        else:
            intro.append(line)
    return "\n".join(intro).strip(), [(t, "\n".join(b).strip()) for t, b in sections]


def _unknown(key: str, allowed: tuple[str, ...], what: str) -> str:
    close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown field{hint}; {what} allows {', '.join(allowed)}"


def lesson_from_string(text: str, source: str = "<lesson>") -> Lesson:
    """Parse and check a lesson from its text; ``source`` names it in errors."""
    front, body, body_line = split_front_matter(text, source)
    try:                                # before tomllib: it is quadratic in a key's dotted parts
        check_toml(front, source, what="a lesson's front matter", max_chars=MAX_LESSON_BYTES)
    except TextLimitError as exc:
        raise LessonError(source, None, exc.reason) from None
    try:
        meta = tomllib.loads(front)
    except tomllib.TOMLDecodeError as exc:
        msg = re.sub(r"line (\d+)", lambda m: f"line {int(m[1]) + 1}", str(exc))   # + the '+++' line
        raise LessonError(source, None, f"TOML syntax error in the front matter: {msg}") from None
    except ValueError as exc:           # e.g. an integer of more than 4300 digits
        raise LessonError(source, None, f"TOML value error in the front matter: {str(exc)[:200]}") from None
    for key in meta:
        if key not in _TOP_KEYS:
            raise LessonError(source, key, _unknown(key, _TOP_KEYS, "the front matter"))
    lesson_id = meta.get("id", Path(source).stem)
    if not is_lesson_id(lesson_id):
        raise LessonError(source, "id", "must be letters, digits, '-' and '_' (e.g. \"03-specular\"), "
                                        f"got {lesson_id!r}")
    for key in ("title", "goal"):
        if not isinstance(meta.get(key), str) or not meta[key].strip():
            raise LessonError(source, key, f"missing; every lesson needs {key} = \"...\""
                              if key not in meta else f"must be a non-empty string, got {meta[key]!r}")
    order = meta.get("order", _order_from_name(Path(source).stem))
    if isinstance(order, bool) or not isinstance(order, (int, float)) or not math.isfinite(order):
        raise LessonError(source, "order", "must be a number (the lesson's place in the course), "
                                           f"got {order!r}")
    scene_table = meta.get("scene")
    if not isinstance(scene_table, dict):
        raise LessonError(source, "scene", "missing; every lesson needs a [scene] table (the fields of a "
                                           "scene file)" if scene_table is None
                          else f"must be a table, got {scene_table!r}")
    _scene(scene_table, source, "scene")
    steps_data = meta.get("steps")
    if not isinstance(steps_data, list) or not steps_data or not all(isinstance(s, dict) for s in steps_data):
        raise LessonError(source, "steps", "missing; every lesson needs at least one [[steps]] table "
                                           "(one per '## ' section of the text)" if steps_data is None
                          else f"must be [[steps]] tables, got {steps_data!r}")
    intro, sections = split_sections(body)
    if len(sections) != len(steps_data):
        raise LessonError(source, "steps", f"{len(steps_data)} [[steps]] table(s) in the front matter but "
                                           f"{len(sections)} '## ' step heading(s) in the text (from line "
                                           f"{body_line}); each step needs one")
    steps: list[Step] = []
    table = scene_table
    for i, (data, (title, step_text)) in enumerate(zip(steps_data, sections, strict=True)):
        step = _step(data, i, title, step_text, table, source, lesson_id)
        steps.append(step)
        table = step.table
    return Lesson(id=lesson_id, title=meta["title"].strip(), goal=meta["goal"].strip(), intro=intro,
                  steps=tuple(steps), path=source, order=float(order))


def _order_from_name(stem: str) -> float:
    m = re.match(r"^(\d+)", stem)
    return float(m.group(1)) if m else 1.0e9


def _scene(table: Table, source: str, where: str, changes: Table | None = None) -> Any:
    """Build the Scene of a table; a SceneFileError becomes a LessonError at ``where``."""
    try:
        return scene_from_table(table, source)
    except SceneFileError as exc:
        field = exc.field
        prefix = where
        if changes is not None and field is not None and field.split(".")[0].split("[")[0] not in changes:
            prefix = f"{where} (merged onto the scene before it)"
        raise LessonError(source, f"{prefix}.{field}" if field else prefix, exc.reason) from None
    except ValueError as exc:
        raise LessonError(source, where, str(exc)) from None


def _step(data: Table, i: int, title: str, text: str, before: Table, source: str,
          lesson_id: str) -> Step:
    where = f"steps[{i}]"
    for key in data:
        if key not in _STEP_KEYS:
            raise LessonError(source, f"{where}.{key}", _unknown(key, _STEP_KEYS, "a [[steps]] table"))
    look = data.get("look", "")
    if not isinstance(look, str):
        raise LessonError(source, f"{where}.look", f"must be a string, got {look!r}")
    changes = data.get("changes", {})
    if not isinstance(changes, dict):
        raise LessonError(source, f"{where}.changes", f"must be a table of scene changes, e.g. "
                                                      f"{{material = {{ks = 0.0}}}}, got {changes!r}")
    try:
        table = merge(before, changes, f"{where}.changes")
    except ValueError as exc:
        raise LessonError(source, f"{where}.changes", str(exc)) from None
    scene = _scene(table, source, f"{where}.changes", changes)
    tasks_data = data.get("tasks", [])
    if not isinstance(tasks_data, list):
        raise LessonError(source, f"{where}.tasks", f"must be [[steps.tasks]] tables, got {tasks_data!r}")
    tasks: list[Task] = []
    for j, item in enumerate(tasks_data):
        twhere = f"{where}.tasks[{j}]"
        try:
            task = parse_task(item, f"{lesson_id}:{i + 1}.{j + 1}", scene.view.models[0])
        except TaskSpecError as exc:
            raise LessonError(source, f"{twhere}.{exc.key}" if exc.key else twhere, exc.reason) from None
        try:
            solved = merge(table, task.solution, f"{twhere}.solution")
        except ValueError as exc:
            raise LessonError(source, f"{twhere}.solution", str(exc)) from None
        _scene(solved, source, f"{twhere}.solution", task.solution)
        for key, variant in (("on", task.on), ("off", task.off)):
            if variant is not None:
                try:
                    changed = merge(table, variant, f"{twhere}.{key}")
                except ValueError as exc:
                    raise LessonError(source, f"{twhere}.{key}", str(exc)) from None
                _scene(changed, source, f"{twhere}.{key}", variant)
        tasks.append(task)
    return Step(index=i, title=title, text=text, look=look.strip(), changes=changes, tasks=tuple(tasks),
                table=table, scene=scene)
