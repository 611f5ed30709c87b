"""Headless export of the course: side-by-side figures per step and offline HTML handouts.

``export_course(lessons, out)`` writes, for every lesson::

    out/index.html                      the course: every lesson with its goal, linked
    out/<id>.html                       the handout: text, formulas, figures (embedded), tasks
    out/<id>/step-<n>.png               step n's starting state, the scene's models side by side
    out/<id>/step-<n>-solved.png        the same step with its tasks' solutions (steps with tasks)

The PNGs are composed by :func:`explorer.export.compose.side_by_side` (labelled panels, clipped
pixels marked in the clamp and srgb displays, the parameters in a caption strip) and carry their scene
(:func:`explorer.export.pngmeta.png_bytes`): ``explorer render out/<id>/step-1.png`` renders it
again.  The handouts embed the same PNGs as ``data:`` URLs and contain no script and no link to
the network: they open offline, from a USB stick or an e-mail.
"""

from __future__ import annotations

import base64
import html
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ..core.scene import Scene
from ..io.userfiles import write_atomic
from .markdown import inline_to_html, markdown_to_text
from .model import Lesson, Step, is_lesson_id
from .tables import merge, scene_from_table
from .text import LESSON_CSS, lesson_html, step_html

#: Default size of each panel of the exported figures (width, height).
EXPORT_SIZE: tuple[int, int] = (384, 384)

PAGE_CSS = """
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; max-width: 60em; margin: 2em auto;
       padding: 0 1.2em; line-height: 1.5; color: #222; }
h1 { font-size: 1.8em; margin-bottom: .3em; } h2 { margin-top: 2em; border-bottom: 1px solid #ddd; }
.figures { display: flex; flex-wrap: wrap; gap: 1em; justify-content: center; }
figure { margin: 1em 0; text-align: center; flex: 0 1 auto; } figure img { max-width: 100%; height: auto; }
figcaption { color: #555; font-size: .9em; }
code, pre { background: #f4f4f4; border-radius: 3px; } pre { padding: .6em; overflow-x: auto; }
nav { font-size: .9em; margin-bottom: 1.5em; } nav a { margin-right: 1em; }
.course li { margin: .6em 0; }
@media print { nav { display: none; } h2 { page-break-before: auto; } figure { page-break-inside: avoid; } }
""" + LESSON_CSS


@dataclass(frozen=True)
class Figure:
    """One exported picture: where it is, which step and state it shows."""

    path: Path
    lesson: str
    step: int          #: 0-based step index
    solved: bool       #: the step's tasks' solutions applied
    png: bytes


def solved_scene(step: Step) -> Scene:
    """The step's start with the solutions of all its tasks merged in, in order."""
    table = step.table
    for task in step.tasks:
        table = merge(table, task.solution)
    return scene_from_table(table, f"solutions of step {step.index + 1}")


def figure_png(scene: Scene, size: tuple[int, int], renderer: Any = None) -> bytes:
    """The scene's models side by side at ``size`` per panel, as PNG bytes with the scene inside."""
    from ..export.compose import caption_for, side_by_side
    from ..export.pngmeta import png_bytes
    from ..renderer.frame import CLIPPING_DISPLAYS
    from ..renderer.render import default_renderer

    scene = scene.with_(view=replace(scene.view, size=tuple(size)))
    frames = (renderer or default_renderer()).render_models(scene)
    display = scene.view.display
    clips = display in CLIPPING_DISPLAYS
    image = side_by_side(frames, display=display, mark_clipped=clips, caption=caption_for(scene))
    return png_bytes(image, scene, options={"mark_clipped": clips})


def export_lesson(lesson: Lesson, out: str | os.PathLike[str], *, size: tuple[int, int] = EXPORT_SIZE,
                  renderer: Any = None, progress: Callable[[str], None] | None = None) -> list[Figure]:
    """Write the lesson's figures and handout into ``out``; returns the figures.

    The lesson's id names a folder and a file, so it must be a lesson id (letters, digits, '-'
    and '_'; the loader checks it, a Lesson built by hand is checked here): never ``..``, a
    ``/`` or a newline.
    """
    if not is_lesson_id(lesson.id):
        raise ValueError(f"lesson id {lesson.id!r} cannot name a file: use letters, digits, '-' and '_'")
    out = Path(out)
    folder = out / lesson.id
    folder.mkdir(parents=True, exist_ok=True)
    figures = []
    for step in lesson.steps:
        states = [(False, step.scene)] + ([(True, solved_scene(step))] if step.tasks else [])
        for solved, scene in states:
            name = f"step-{step.index + 1}{'-solved' if solved else ''}.png"
            if progress:
                progress(f"{lesson.id}/{name}")
            png = figure_png(scene, size, renderer)
            _write(folder / name, png)
            figures.append(Figure(folder / name, lesson.id, step.index, solved, png))
    _write(out / f"{lesson.id}.html", handout_html(lesson, figures).encode("utf-8"))
    return figures


def export_course(lessons: Sequence[Lesson], out: str | os.PathLike[str], *,
                  size: tuple[int, int] = EXPORT_SIZE, renderer: Any = None,
                  progress: Callable[[str], None] | None = None) -> list[Path]:
    """Export every lesson and the index page; returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for lesson in lessons:
        figures = export_lesson(lesson, out, size=size, renderer=renderer, progress=progress)
        written += [f.path for f in figures] + [out / f"{lesson.id}.html"]
    _write(out / "index.html", index_html(lessons).encode("utf-8"))
    written.append(out / "index.html")
    return written


def _write(path: Path, data: bytes) -> None:
    write_atomic(path, data)        # whole or not at all; the usual mode, an existing file's kept


def data_url(png: bytes) -> str:
    """A PNG as a ``data:`` URL (for an offline page)."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _page(title: str, body: str) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{PAGE_CSS}</style>\n</head>\n<body>\n"
            f"{body}\n</body>\n</html>\n")


def _figure(fig: Figure, step: Step) -> str:
    what = "after the tasks (their solutions applied)" if fig.solved else "at the start of the step"
    alt = f"Step {step.index + 1}, {markdown_to_text(step.title)}: {what}"
    return (f'<figure><img src="{data_url(fig.png)}" alt="{html.escape(alt)}">'
            f"<figcaption>{html.escape(what.capitalize())}</figcaption></figure>")


def handout_html(lesson: Lesson, figures: Sequence[Figure]) -> str:
    """The self-contained handout page of one lesson."""
    parts = ['<nav><a href="index.html">← All lessons</a></nav>', lesson_html(lesson)]
    for step in lesson.steps:
        parts.append(step_html(step))
        shown = [_figure(f, step) for f in figures if f.step == step.index]
        if shown:
            parts.append('<div class="figures">' + "".join(shown) + "</div>")
    return _page(markdown_to_text(lesson.title), "\n".join(parts))


def index_html(lessons: Sequence[Lesson]) -> str:
    """The course overview page, linking every handout."""
    items = "\n".join(
        f'<li><a href="{html.escape(lesson.id)}.html"><strong>{inline_to_html(lesson.title)}</strong></a>'
        f"<br>{inline_to_html(lesson.goal)}</li>" for lesson in lessons)
    body = ("<h1>Lighting Explorer — the course</h1>\n<p>The Phong reflectance model, one idea per "
            "lesson. Each handout has the text, the formulas and the figures of every step.</p>\n"
            f'<ol class="course">\n{items}\n</ol>')
    return _page("Lighting Explorer — lessons", body)
