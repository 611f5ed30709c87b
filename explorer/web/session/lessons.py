"""The open lesson of one explorer: pick a lesson, move between steps, check the tasks live.

Around :class:`explorer.lessons.progress.LessonSession`, which knows the course, the open step and
how to check its tasks.  Opening a lesson or a step shows the step's scene (``show_scene``, the
bridge's :meth:`~explorer.web.server.app.App.apply_scene`); after each new frame the step's tasks
are checked again on the render thread (some tasks render small frames), so the status updates
live while a student moves sliders.  All lesson calls run on that one thread (``LessonSession`` is
not thread-safe); what the page should show goes to ``publish`` as updates.

Page keys: ``lessons_catalogue`` (picker items), ``lesson_pick`` (the picker), ``lesson`` (the
session's JSON-ready :meth:`~explorer.lessons.progress.LessonSession.state`).
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Sequence
from typing import Any

from ...core.scene import Scene
from .worker import Worker

#: The navigation triggers and the :class:`~explorer.lessons.progress.LessonSession` method each calls.
NAVIGATION = {"lesson_next": "next", "lesson_previous": "previous", "lesson_reset": "reset",
              "lesson_restart": "restart_step"}


class LessonsController:
    """The lesson session of one explorer and the page events that drive it."""

    def __init__(self, worker: Worker[Any, Any], *, scene: Callable[[], Scene],
                 show_scene: Callable[[Scene], None], publish: Callable[[dict[str, Any]], None],
                 extra_dirs: Sequence[str] = ()) -> None:
        from ...lessons.progress import LessonSession

        self.lessons = LessonSession(extra_dirs=extra_dirs)     # ValueError: the course is unreadable
        self._worker, self._scene, self._show_scene, self._publish = worker, scene, show_scene, publish
        self._checked: Scene | None = None
        self._checking = False

    def initial_state(self) -> dict[str, Any]:
        """The page keys of the lessons card before anything is opened."""
        return {"lessons_catalogue": [{"title": c["title"], "value": c["id"]}
                                      for c in self.lessons.catalogue()],
                "lesson_pick": None, "lesson": self.lessons.state()}

    async def _on_thread(self, fn: Callable[[], Any]) -> Any:
        return await asyncio.wrap_future(self._worker.call(fn))

    async def _show(self, fn: Callable[[], Scene | None]) -> None:
        """Run a navigation ``fn() -> Scene`` on the render thread, then show its scene (None: the
        scene the page shows stays, and the step's tasks are checked on it)."""
        try:
            scene = await self._on_thread(fn)
        except ValueError as exc:
            self._publish({"error": f"lesson: {exc}"})
            return
        self._checked = None
        if scene is not None:
            self._show_scene(scene)
        self._publish({"lesson": await self._on_thread(self.lessons.state)})
        if scene is None:               # no new scene, so no new frame: check the tasks now
            self.on_frame(self._scene(), {})

    async def pick(self, lesson_pick: Any = None) -> None:
        """The picker chose ``lesson_pick`` (a lesson id): open it at its first step."""
        if not lesson_pick:
            return
        if not isinstance(lesson_pick, str):
            self._publish({"error": f"lesson: a lesson id is text, got {lesson_pick!r}"})
            return
        await self._show(lambda: self.lessons.open(lesson_pick))

    async def navigate(self, trigger: str) -> None:
        """One of :data:`NAVIGATION`'s triggers: next, previous, the lesson's start, the step's start."""
        await self._show(getattr(self.lessons, NAVIGATION[trigger]))

    async def show_step(self, lesson_id: str, step: int, scene: Scene | None) -> None:
        """Open ``lesson_id`` at ``step`` (unless it is open there) and show ``scene`` instead of the
        step's own (a student's explorer gets the teacher's scene this way; None: the scene shown
        now stays); "" closes the lesson."""
        def go() -> Scene | None:
            if not lesson_id:
                self.lessons.close()
                return scene
            if self.lessons.lesson is None or self.lessons.lesson.id != lesson_id:
                self.lessons.open(lesson_id)
            if self.lessons.step_index != step:
                self.lessons.go(step)
            return scene
        await self._show(go)

    async def solution(self, task_id: Any = "") -> None:
        """"Show me": the task's solution applied to the current scene."""
        scene = self._scene()
        await self._show(lambda: self.lessons.solution(str(task_id), scene))

    async def close(self) -> None:
        """Close the lesson (the card goes away)."""
        await self._on_thread(self.lessons.close)
        self._publish({"lesson": await self._on_thread(self.lessons.state), "lesson_pick": None})

    def on_frame(self, scene: Scene, frames: Any) -> None:
        """After a new frame: check the step's tasks for this scene (once per scene, off the loop)."""
        if self._checking or scene == self._checked or self.lessons.lesson is None:
            return
        self._checking = True

        def check() -> None:
            try:
                self._publish({"lesson": self.lessons.state(self.lessons.check(scene))})
                self._checked = scene
            except ValueError as exc:
                self._publish({"error": f"lesson check: {exc}"})
            finally:
                self._checking = False

        self._worker.call(check)
