"""What a lesson is: a :class:`Lesson` of :class:`Step` s, each with :class:`Task` s to check.

These are plain frozen values built by :mod:`explorer.lessons.loader` from one lesson file; the
web UI and the exporter only read them.  Every step knows its starting :class:`~explorer.Scene`
(``step.scene``: the lesson's scene with the changes of this and every earlier step merged in),
so "reset to lesson start" is ``lesson.scene`` and "next step" is ``lesson.steps[i + 1].scene``.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

from ..core.scene import Scene

Table = dict[str, Any]
TaskKind = Literal["state", "plan", "image"]
Compare = Literal["value", "ratio", "relative_to", "toggle"]

#: A lesson id: letters, digits, '-' and '_', starting with a letter or digit.  It names the
#: handout's files and folder, so the whole text must match (``fullmatch``: ``$`` would let a
#: trailing newline through).
LESSON_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")


def is_lesson_id(text: object) -> bool:
    """Whether ``text`` is a valid lesson id.

    >>> is_lesson_id("03-specular"), is_lesson_id("nl\\n"), is_lesson_id("../x")
    (True, False, False)
    """
    return isinstance(text, str) and LESSON_ID.fullmatch(text) is not None


class LessonError(ValueError):
    """A lesson file that cannot be used: ``path`` names the file, ``field`` the field
    (``steps[1].tasks[0].op``; None for the file as a whole), ``reason`` what is wrong and what
    is allowed."""

    def __init__(self, path: str, field: str | None, reason: str) -> None:
        self.path, self.field, self.reason = path, field, reason
        super().__init__(f"{path}: {field}: {reason}" if field else f"{path}: {reason}")


@dataclass(frozen=True)
class Task:
    """A declarative check — never code.  ``kind``:

    - ``"state"``: ``field`` of the scene (``material.ks``, ``lights[0].enabled``,
      ``material.ka+kd+ks`` …) compared with ``value`` by ``op``;
    - ``"plan"``: ``field`` of the shading plan :func:`explorer.core.plan` makes for ``model``
      (``halfway_constant``, ``lights[0].attenuation`` …);
    - ``"image"``: ``measure`` of the rendered frame of ``model`` in ``region``
      (:mod:`explorer.lessons.measures`); with ``compare = "ratio"`` divided by the same measure
      at the step's start, with ``compare = "relative_to"`` by the measure in ``region_b`` of
      ``model_b``; with ``compare = "toggle"`` the measure of the current state with the partial
      scene table ``on`` merged in, divided by the same with ``off`` merged in (what a switch does
      *now*: ``on = {material = {fresnel = true}}``, ``off = {material = {fresnel = false}}``);
      the number is then compared with ``value`` by ``op``.

    ``op`` ``"within"`` means |x − value| ≤ ``tolerance``.  ``solution`` is a partial scene table
    that completes the task from the step's start (the tests check both).  ``keep``: fields that
    must stay as the step started (:mod:`explorer.lessons.keep`); ``allow``: moves of the off-idea
    battery (:mod:`explorer.lessons.battery`) that are legitimate answers, each with its reason.
    """

    id: str
    text: str
    kind: TaskKind
    op: str
    value: Any
    solution: Table
    field: str | None = None
    model: str | None = None
    measure: str | None = None
    region: str = "all"
    threshold: float = 0.9
    compare: Compare = "value"
    region_b: str | None = None
    model_b: str | None = None
    tolerance: float | None = None
    hint: str = ""
    on: Table | None = None              #: compare = "toggle": the change measured ...
    off: Table | None = None             #: ... against this one, both on the current state
    light: int | None = None             #: a term measure (E_d, E_s) of this light only (from 0)
    keep: tuple[str, ...] = ()           #: fields that must stay as the step started (keep.py)
    allow: dict[str, str] = dataclasses.field(default_factory=dict)   #: battery move → its reason

    @property
    def needs_frames(self) -> bool:
        """True for image tasks: they need rendered frames of the current state."""
        return self.kind == "image"

    @property
    def needs_start_frames(self) -> bool:
        """True when the task compares with the step's start (``compare = "ratio"``)."""
        return self.kind == "image" and self.compare == "ratio"

    @property
    def needs_variants(self) -> bool:
        """True when the task renders the current state twice, with ``on`` and with ``off``
        (``compare = "toggle"``)."""
        return self.kind == "image" and self.compare == "toggle"

    @property
    def models(self) -> tuple[str, ...]:
        """The reflection models whose frames an image task reads."""
        if self.kind != "image":
            return ()
        names = [self.model, self.model_b]
        return tuple(dict.fromkeys(m for m in names if m))


@dataclass(frozen=True)
class TaskStatus:
    """The result of checking one task against a state.

    ``done``: the task is complete.  ``value``: the quantity that was compared (a number, a
    string or a bool; None if it could not be measured).  ``detail``: one line for people,
    e.g. ``"now 0.3 — needs == 0"``.  ``error``: why the task could not be checked at all
    (e.g. frames were needed but not given), else None.
    """

    task: Task
    done: bool
    value: Any
    detail: str
    error: str | None = None

    @property
    def state(self) -> Literal["done", "open"]:
        """``"done"`` or ``"open"`` — what the UI shows next to the task."""
        return "done" if self.done else "open"


@dataclass(frozen=True)
class Step:
    """One step: its text (Markdown), what to look at, the scene at its start, and its tasks."""

    index: int
    title: str
    text: str
    look: str
    changes: Table
    tasks: tuple[Task, ...]
    table: Table = field(repr=False)     #: the full scene table at the step's start
    scene: Scene = field(repr=False)     #: the scene at the step's start

    def solution_scene(self, task: Task) -> Scene:
        """The step's start with ``task.solution`` merged in (where the task must pass)."""
        from .tables import merge, scene_from_table

        return scene_from_table(merge(self.table, task.solution), f"solution of task {task.id}")


@dataclass(frozen=True)
class Lesson:
    """One lesson file: title, learning goal, introduction (Markdown) and its steps."""

    id: str
    title: str
    goal: str
    intro: str
    steps: tuple[Step, ...]
    path: str
    order: float

    @property
    def scene(self) -> Scene:
        """The lesson's starting scene (the first step's start)."""
        return self.steps[0].scene

    @property
    def tasks(self) -> tuple[Task, ...]:
        """Every task of every step, in order."""
        return tuple(t for s in self.steps for t in s.tasks)

    def step_of(self, task: Task) -> Step:
        """The step a task belongs to."""
        for s in self.steps:
            if any(t is task or t.id == task.id for t in s.tasks):
                return s
        raise ValueError(f"task {task.id!r} is not part of lesson {self.id!r}")


@dataclass(frozen=True)
class LessonSet:
    """Lessons that loaded (in course order), the files that did not (``errors``), and
    ``notes`` (e.g. a teacher's lesson replacing a built-in one with the same id)."""

    lessons: tuple[Lesson, ...]
    errors: tuple[LessonError, ...] = ()
    notes: tuple[str, ...] = ()

    def __iter__(self) -> Iterator[Lesson]:
        return iter(self.lessons)

    def __len__(self) -> int:
        return len(self.lessons)

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(lesson.id for lesson in self.lessons)

    def get(self, lesson_id: str) -> Lesson:
        """The lesson with this id; ValueError naming the ids there are."""
        for lesson in self.lessons:
            if lesson.id == lesson_id:
                return lesson
        raise ValueError(f"no lesson {lesson_id!r}; the lessons are {', '.join(self.ids) or 'none'}")
