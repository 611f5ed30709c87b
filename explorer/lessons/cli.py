"""``explorer lessons list | check | export``: the course on the terminal and as handouts.

- ``list``: every lesson in course order with its goal, steps and tasks; broken lesson files
  (file and field) and replaced lessons at the end.  Exit status 1 if a file could not be used.
- ``check``: every task must be open at its step's start and done at its solution, and no move
  of the off-idea battery (:mod:`.battery`: lights off, I × 5, k_a = 1 …) may complete it unless
  the task allows that move with a reason (renders small frames for image tasks).  Exit status 1
  on any problem.
- ``export --out DIR [--size WxH]``: figures and offline HTML handouts (:mod:`.export`).

``--lessons DIR`` (repeatable) adds a teacher's folder after the built-in course; a lesson there
with the same id replaces the built-in one.  ``--only ID`` (repeatable) restricts check/export.
VTK loads only when something is rendered.
"""

from __future__ import annotations

import argparse
import re
import sys
from typing import Any


def _size(text: str) -> tuple[int, int]:
    from ..core.limits import VIEW_SIDE_RANGE

    low, high = VIEW_SIDE_RANGE
    m = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", text)
    if not m or not all(low <= int(v) <= high for v in m.groups()):
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT, each {low} … {high} (e.g. 384x384), "
                                         f"got {text!r}")
    return int(m.group(1)), int(m.group(2))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="lessons_command", metavar="ACTION")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--lessons", action="append", default=[], metavar="DIR",
                        help="a folder of extra lesson files (repeatable); same-id lessons replace "
                             "the built-in ones")
    only = argparse.ArgumentParser(add_help=False)
    only.add_argument("--only", action="append", default=[], metavar="ID",
                      help="only this lesson (repeatable)")
    sub.add_parser("list", parents=[common], help="list the lessons, their steps and tasks")
    sub.add_parser("check", parents=[common, only],
                   help="check that every task fails at its start, passes at its solution and "
                        "at no off-idea move of the battery")
    p = sub.add_parser("export", parents=[common, only],
                       help="render every lesson's figures and write offline HTML handouts")
    p.add_argument("--out", required=True, metavar="DIR", help="folder to write into (created if needed)")
    p.add_argument("--size", type=_size, default=None, metavar="WxH",
                   help="size of each image panel in pixels (default: 384x384)")


def _load(args: argparse.Namespace) -> Any:
    from .loader import course_dirs, load_lessons

    return load_lessons(course_dirs(args.lessons))


def _report_problems(course: Any) -> None:
    for note in course.notes:
        print(f"note: {note}", file=sys.stderr)
    for error in course.errors:
        print(f"error: {error}", file=sys.stderr)


def _selected(course: Any, only: list[str]) -> list[Any]:
    if not only:
        return list(course.lessons)
    return [course.get(i) for i in only]


def _list(course: Any) -> int:
    from .markdown import markdown_to_text
    from .tasks import describe_task

    for n, lesson in enumerate(course.lessons, 1):
        print(f"{n:2d}. {lesson.title}  [{lesson.id}]")
        print(f"    goal: {markdown_to_text(lesson.goal)}")
        for step in lesson.steps:
            print(f"    step {step.index + 1}: {markdown_to_text(step.title)}")
            for task in step.tasks:
                print(f"      [ ] {markdown_to_text(task.text)}")
                print(f"          check: {describe_task(task)}")
                if task.keep:
                    print(f"          keeps: {', '.join(task.keep)}")
                for move, why in task.allow.items():
                    print(f"          allows {move}: {why}")
    print(f"{len(course.lessons)} lesson(s), {sum(len(s.tasks) for s in course.lessons)} task(s)")
    return 0


def _check(lessons: list[Any]) -> int:
    from .battery import battery_problems
    from .checker import TaskChecker, verify_lesson

    problems = []
    for lesson in lessons:
        found = verify_lesson(lesson) + battery_problems(lesson, TaskChecker)
        print(f"{'ok  ' if not found else 'FAIL'} {lesson.id}: {len(lesson.tasks)} task(s)")
        problems += found
    for p in problems:
        print(f"problem: {p}", file=sys.stderr)
    return 1 if problems else 0


def _export(lessons: list[Any], args: argparse.Namespace) -> int:
    from .export import EXPORT_SIZE, export_course

    def progress(what: str) -> None:
        print(f"rendering {what}", file=sys.stderr)

    written = export_course(lessons, args.out, size=args.size or EXPORT_SIZE, progress=progress)
    pages = sum(1 for p in written if p.suffix == ".html")
    print(f"wrote {len(written) - pages} figure(s) and {pages} page(s) to {args.out} "
          f"(open {args.out.rstrip('/')}/index.html)")
    return 0


def run(args: argparse.Namespace) -> int:
    action = getattr(args, "lessons_command", None)
    if action is None:
        print("explorer lessons: choose an action: list, check or export (see --help)", file=sys.stderr)
        return 2
    try:
        course = _load(args)
        lessons = _selected(course, getattr(args, "only", []))
    except ValueError as exc:           # a folder that does not exist, an unknown --only id
        print(f"explorer lessons: {exc}", file=sys.stderr)
        return 2
    if action == "list":
        status = _list(course)
    elif action == "check":
        status = _check(lessons)
    else:
        try:
            status = _export(lessons, args)
        except OSError as exc:
            print(f"explorer lessons export: cannot write to {args.out!r} ({exc.strerror or exc})",
                  file=sys.stderr)
            return 1
    _report_problems(course)
    return 1 if course.errors and status == 0 else status
