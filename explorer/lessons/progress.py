"""The lesson side of the web UI, without any widget: which lesson and step are open, the text to
show, and the live status of the step's tasks.

The web UI keeps one :class:`LessonSession` and binds its :meth:`~LessonSession.state` to widgets::

    lessons = LessonSession(extra_dirs=args.lessons)        # the course (+ a teacher's folders)
    lessons.catalogue()                                      # for the lesson picker
    app.apply_scene(lessons.open("03-specular"))             # picker → the lesson's start
    app.apply_scene(lessons.next())                          # next / previous step
    app.apply_scene(lessons.reset())                         # "reset to lesson start"
    statuses = lessons.check(app.scene)                      # after every change (render thread:
    state.update(lessons.state(statuses))                    #  image tasks render 128² frames)

Nothing here draws or shades: text comes from :mod:`explorer.lessons.text`, checks from
:mod:`explorer.lessons.checker`.  Every value in :meth:`state` is JSON-ready (str, int, bool,
lists and dicts of them).  Not thread-safe: call it from one thread (the UI's render worker).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from typing import Any

from ..core.scene import Scene
from .checker import CHECK_SIZE, TaskChecker
from .loader import course_dirs, load_lessons
from .markdown import inline_to_html, markdown_to_text
from .model import Lesson, LessonSet, Step, TaskStatus
from .tables import apply_changes
from .text import lesson_html, step_html


class LessonSession:
    """One open lesson (or none) and its current step.

    ``course``: a loaded :class:`LessonSet` (default: :func:`load_lessons` of the built-in folder
    and ``extra_dirs``).  ``check_size`` and ``renderer`` go to the :class:`TaskChecker`.
    """

    def __init__(self, course: LessonSet | None = None, *,
                 extra_dirs: Iterable[str | os.PathLike[str]] = (),
                 check_size: tuple[int, int] = CHECK_SIZE, renderer: Any = None) -> None:
        self.course = course if course is not None else load_lessons(course_dirs(extra_dirs))
        self.check_size, self.renderer = check_size, renderer
        self.lesson: Lesson | None = None
        self.step_index = 0
        self._checker: TaskChecker | None = None
        self.statuses: list[TaskStatus] = []

    # --- navigation -----------------------------------------------------------------------------

    @property
    def step(self) -> Step | None:
        """The open step (None when no lesson is open)."""
        return None if self.lesson is None else self.lesson.steps[self.step_index]

    def catalogue(self) -> list[dict[str, Any]]:
        """The lessons for a picker: id, title (plain and HTML), goal, number of steps and tasks."""
        return [{"id": s.id, "title": markdown_to_text(s.title), "title_html": inline_to_html(s.title),
                 "goal": markdown_to_text(s.goal), "steps": len(s.steps), "tasks": len(s.tasks)}
                for s in self.course.lessons]

    def open(self, lesson_id: str) -> Scene:
        """Open a lesson at its first step; returns the scene to show (ValueError: unknown id)."""
        self.lesson = self.course.get(lesson_id)
        return self.go(0)

    def go(self, step_index: int) -> Scene:
        """Go to a step of the open lesson; returns its starting scene."""
        if self.lesson is None:
            raise ValueError("no lesson is open; open one first")
        n = len(self.lesson.steps)
        if isinstance(step_index, bool) or not isinstance(step_index, int) or not 0 <= step_index < n:
            raise ValueError(f"step must be a whole number in [0, {n - 1}], got {step_index!r}")
        self.step_index = step_index
        step = self.lesson.steps[step_index]
        self._checker = TaskChecker(step, size=self.check_size, renderer=self.renderer)
        self.statuses = []
        return step.scene

    def next(self) -> Scene:
        """The next step's starting scene (stays on the last step)."""
        return self.go(min(self.step_index + 1, self._steps() - 1))

    def previous(self) -> Scene:
        """The previous step's starting scene (stays on the first step)."""
        return self.go(max(self.step_index - 1, 0))

    def reset(self) -> Scene:
        """Back to the lesson's start (its first step)."""
        return self.go(0)

    def restart_step(self) -> Scene:
        """Back to the current step's start."""
        return self.go(self.step_index)

    def close(self) -> None:
        """Close the lesson (the explorer stays at whatever scene it shows)."""
        self.lesson, self.step_index, self._checker, self.statuses = None, 0, None, []

    def _steps(self) -> int:
        if self.lesson is None:
            raise ValueError("no lesson is open; open one first")
        return len(self.lesson.steps)

    # --- tasks ----------------------------------------------------------------------------------

    @property
    def needs_frames(self) -> bool:
        """True if checking the current step renders (it has image tasks): call :meth:`check` off
        the event loop then."""
        return self._checker is not None and self._checker.needs_frames

    def check(self, scene: Scene) -> list[TaskStatus]:
        """The current step's task statuses for ``scene`` (also kept in :attr:`statuses`)."""
        self.statuses = [] if self._checker is None else self._checker.evaluate(scene)
        return self.statuses

    def solution(self, task_id: str, scene: Scene) -> Scene:
        """``scene`` with the task's solution applied (a "show me" button)."""
        step = self.step
        for task in step.tasks if step else ():
            if task.id == task_id:
                return apply_changes(scene, task.solution, f"solution of task {task_id}")
        raise ValueError(f"no task {task_id!r} in the current step")

    # --- what the page shows ----------------------------------------------------------------------

    def state(self, statuses: list[TaskStatus] | None = None) -> dict[str, Any]:
        """Everything the lesson panel shows, JSON-ready (see the module docstring).

        Keys: ``lesson_id`` ("" when none is open), ``lesson_title``, ``step_index``, ``step_count``,
        ``step_title``, ``has_previous``, ``has_next``, ``intro_html`` (title, goal, introduction),
        ``step_html`` (the step's text and its task list with ☐/☑), ``tasks`` (a list of
        ``{id, text, text_html, hint, state: "open"|"done", detail}``), ``all_done``, and
        ``errors`` / ``notes`` of loading the course.
        """
        statuses = self.statuses if statuses is None else statuses
        base: dict[str, Any] = {"errors": [str(e) for e in self.course.errors],
                                "notes": list(self.course.notes)}
        lesson, step = self.lesson, self.step
        if lesson is None or step is None:
            return {**base, "lesson_id": "", "lesson_title": "", "step_index": 0, "step_count": 0,
                    "step_title": "", "has_previous": False, "has_next": False, "intro_html": "",
                    "step_html": "", "tasks": [], "all_done": False}
        by_id = {s.task.id: s for s in statuses}
        tasks = []
        for task in step.tasks:
            status = by_id.get(task.id)
            tasks.append({"id": task.id, "text": markdown_to_text(task.text),
                          "text_html": inline_to_html(task.text), "hint": markdown_to_text(task.hint),
                          "state": status.state if status else "open",
                          "detail": status.detail if status else ""})
        return {**base, "lesson_id": lesson.id, "lesson_title": markdown_to_text(lesson.title),
                "step_index": self.step_index, "step_count": len(lesson.steps),
                "step_title": markdown_to_text(step.title), "has_previous": self.step_index > 0,
                "has_next": self.step_index < len(lesson.steps) - 1,
                "intro_html": lesson_html(lesson, heading_level=2),
                "step_html": step_html(step, list(by_id.values()), heading_level=3),
                "tasks": tasks, "all_done": bool(tasks) and all(t["state"] == "done" for t in tasks)}
