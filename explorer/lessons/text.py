"""A lesson's text as HTML fragments, shared by the web UI's lesson panel and the handouts.

The fragments carry class names only (``lesson-goal``, ``lesson-look``, ``formula`` …);
:data:`LESSON_CSS` styles them.  All text comes through :func:`markdown_to_html`, which escapes
everything it does not convert: a lesson file cannot put HTML or script into the page.
"""

from __future__ import annotations

import html

from .markdown import inline_to_html, markdown_to_html
from .model import Lesson, Step, TaskStatus

LESSON_CSS = """
.lesson-goal { border-left: 4px solid #3a7bd5; padding: .3em .8em; background: #eef4fc; }
.lesson-look { border-left: 4px solid #e0a030; padding: .3em .8em; background: #fdf6e8; }
.lesson-look::before { content: "On screen: "; font-weight: bold; }
.lesson-tasks { list-style: none; padding-left: 0; }
.lesson-tasks li { margin: .35em 0; padding-left: 1.6em; text-indent: -1.6em; }
.lesson-tasks li::before { content: "\\2610\\00a0\\00a0"; }
.lesson-tasks li.done::before { content: "\\2611\\00a0\\00a0"; color: #2a8a3a; }
.lesson-hint { color: #666; font-size: .9em; }
.lesson-detail { color: #666; font-size: .85em; display: block; }
.formula { font-family: "DejaVu Serif", Georgia, "Times New Roman", serif; font-style: italic;
           white-space: nowrap; }
.formula.display { display: block; text-align: center; margin: .8em 0; font-size: 1.15em; }
"""


def lesson_html(lesson: Lesson, *, heading_level: int = 1) -> str:
    """The lesson's title, goal and introduction."""
    h = heading_level
    return "\n".join([
        f"<h{h}>{inline_to_html(lesson.title)}</h{h}>",
        f'<p class="lesson-goal"><strong>Goal:</strong> {inline_to_html(lesson.goal)}</p>',
        markdown_to_html(lesson.intro, heading_offset=h - 1),
    ])


def tasks_html(step: Step, statuses: list[TaskStatus] | None = None) -> str:
    """The step's tasks as a list (☐ open / ☑ done when ``statuses`` are given), with hints."""
    if not step.tasks:
        return ""
    done = {s.task.id: s for s in statuses or []}
    items = []
    for task in step.tasks:
        status = done.get(task.id)
        cls = ' class="done"' if status is not None and status.done else ""
        hint = f' <span class="lesson-hint">Hint: {inline_to_html(task.hint)}</span>' if task.hint else ""
        detail = f'<span class="lesson-detail">{html.escape(status.detail)}</span>' if status else ""
        items.append(f'<li{cls} data-task="{html.escape(task.id)}">{inline_to_html(task.text)}{hint}'
                     f"{detail}</li>")
    return '<ul class="lesson-tasks">\n' + "\n".join(items) + "\n</ul>"


def step_html(step: Step, statuses: list[TaskStatus] | None = None, *, heading_level: int = 2,
              number: bool = True) -> str:
    """One step: its title, "on screen" note, text and tasks."""
    h = heading_level
    title = f"{step.index + 1}. {step.title}" if number else step.title
    parts = [f"<h{h}>{inline_to_html(title)}</h{h}>"]
    if step.look:
        parts.append(f'<p class="lesson-look">{inline_to_html(step.look)}</p>')
    parts.append(markdown_to_html(step.text, heading_offset=h - 2))
    parts.append(tasks_html(step, statuses))
    return "\n".join(p for p in parts if p)
