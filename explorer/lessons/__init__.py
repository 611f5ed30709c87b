"""Lessons: a guided course through the lecture, in the explorer and exported for slides.

One human-editable file per lesson (Markdown with a TOML front matter, see ``lessons/README.md``
in the repository) gives a title, a learning goal, an explanation, a starting scene, steps that
change it, and **tasks**: declarative checks on the scene, on its shading plan or on rendered
values, each with the solution that completes it.

- :class:`LessonSession`: what the web UI's lesson panel needs (open, next/previous, reset,
  live task checks, the HTML and JSON-ready state to show), no widgets;
- :func:`load_lessons` → :class:`LessonSet` (``.lessons`` in course order, ``.errors`` for the
  files that could not be used, ``.notes``); :func:`course_dirs` = built-in folder + extra ones;
- :class:`Lesson` → ``.steps`` (:class:`Step`: ``.title``, ``.text``, ``.look``, ``.scene``,
  ``.tasks``), ``.scene`` (the lesson's start);
- :func:`evaluate_tasks` (step, scene, frames, start_frames) → [:class:`TaskStatus`];
  :class:`TaskChecker` renders the small frames image tasks need and calls it;
- :func:`lesson_html`, :func:`step_html`, :func:`tasks_html` (HTML fragments, styled by
  :data:`LESSON_CSS`), :func:`inline_html` / :func:`plain_text` for one-line fields (titles,
  goals, task texts may hold ``$formulas$``);
  :func:`apply_changes` (scene, table) for "show me the solution";
- :mod:`explorer.lessons.export` writes figures and offline HTML handouts;
  :mod:`explorer.lessons.cli` is ``explorer lessons list | check | export``.

Importing this package loads no VTK: rendering starts only in the checker and the exporter.
"""

from __future__ import annotations

from .checker import CHECK_SIZE, TaskChecker, verify_lesson
from .loader import course_dirs, default_lessons_dir, load_lesson, load_lessons
from .markdown import inline_to_html as inline_html
from .markdown import markdown_to_html
from .markdown import markdown_to_text as plain_text
from .model import Lesson, LessonError, LessonSet, Step, Task, TaskStatus
from .progress import LessonSession
from .tables import apply_changes, merge
from .tasks import evaluate_task, evaluate_tasks
from .text import LESSON_CSS, lesson_html, step_html, tasks_html

__all__ = ["CHECK_SIZE", "LESSON_CSS", "Lesson", "LessonError", "LessonSession", "LessonSet", "Step",
           "Task", "TaskChecker", "TaskStatus", "apply_changes", "course_dirs", "default_lessons_dir",
           "evaluate_task", "evaluate_tasks", "inline_html", "lesson_html", "load_lesson", "load_lessons",
           "markdown_to_html", "merge", "plain_text", "step_html", "tasks_html", "verify_lesson"]
