"""The lessons card beside the views: pick a lesson, read the step, do the task, see it marked done.

A plug-in panel (see :mod:`explorer.web.panels`) around :class:`explorer.lessons.progress.LessonSession`,
which knows the course, the open step and how to check its tasks; this module only binds it to
widgets.  Opening a lesson or a step sets every control from the step's scene
(:meth:`App.apply_scene`); after each new frame the step's tasks are checked again on the render
thread (some tasks render small frames), so the status updates live while a student moves sliders.
All lesson calls run on that one thread (``LessonSession`` is not thread-safe).

State: ``lessons_catalogue`` (picker items), ``lesson_pick`` (the picker), ``lesson`` (the
session's JSON-ready :meth:`~explorer.lessons.progress.LessonSession.state`).
"""

from __future__ import annotations

import asyncio
from typing import Any

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from . import Panel, attrs, icon_button, tip

DONE_ICON, OPEN_ICON = "mdi-checkbox-marked-circle", "mdi-checkbox-blank-circle-outline"


class LessonsPanel:
    """The lesson session of one explorer and the page events that drive it."""

    def __init__(self, app: Any) -> None:
        from ...lessons.progress import LessonSession

        self.app = app
        self.lessons = LessonSession(extra_dirs=getattr(app, "lessons_dirs", ()))
        self._checked: Any = None
        self._checking = False
        app.state.update({"lessons_catalogue": [{"title": c["title"], "value": c["id"]}
                                                for c in self.lessons.catalogue()],
                          "lesson_pick": None, "lesson": self.lessons.state()})
        app.state.change("lesson_pick")(self._on_pick)
        for name, fn in (("lesson_next", self.lessons.next), ("lesson_previous", self.lessons.previous),
                         ("lesson_reset", self.lessons.reset), ("lesson_restart", self.lessons.restart_step)):
            app.server.trigger(name)(self._navigator(fn))
        app.server.trigger("lesson_solution")(self._solution)
        app.server.trigger("lesson_close")(self._close)
        app.add_frame_listener(self._on_frame)

    async def _on_thread(self, fn: Any) -> Any:
        return await asyncio.wrap_future(self.app.session.worker.call(fn))

    async def _show(self, fn: Any) -> None:
        """Run a navigation ``fn() -> Scene`` on the render thread, then show its scene."""
        try:
            scene = await self._on_thread(fn)
        except ValueError as exc:
            self.app.publish({"error": f"lesson: {exc}"})
            return
        self._checked = None
        self.app.apply_scene(scene)
        self.app.publish({"lesson": await self._on_thread(self.lessons.state)})

    async def _on_pick(self, lesson_pick: Any = None, **_: Any) -> None:
        if not lesson_pick:
            return
        if not isinstance(lesson_pick, str):
            self.app.publish({"error": f"lesson: a lesson id is text, got {lesson_pick!r}"})
            return
        await self._show(lambda: self.lessons.open(lesson_pick))

    async def show_step(self, lesson_id: str, step: int, scene: Any) -> None:
        """Open ``lesson_id`` at ``step`` (unless it is open there) and show ``scene`` instead of the
        step's own (a student's explorer gets the teacher's scene this way); "" closes the lesson."""
        def go() -> Any:
            if not lesson_id:
                self.lessons.close()
                return scene
            if self.lessons.lesson is None or self.lessons.lesson.id != lesson_id:
                self.lessons.open(lesson_id)
            if self.lessons.step_index != step:
                self.lessons.go(step)
            return scene
        await self._show(go)

    def _navigator(self, fn: Any) -> Any:
        async def navigate() -> None:
            await self._show(fn)
        return navigate

    async def _solution(self, task_id: Any = "") -> None:
        scene = self.app.scene
        await self._show(lambda: self.lessons.solution(str(task_id), scene))

    async def _close(self) -> None:
        await self._on_thread(self.lessons.close)
        self.app.publish({"lesson": await self._on_thread(self.lessons.state), "lesson_pick": None})

    def _on_frame(self, scene: Any, frames: Any) -> None:
        """After a new frame: check the step's tasks for this scene (once per scene, off the loop)."""
        if self._checking or scene == self._checked or self.lessons.lesson is None:
            return
        self._checking = True

        def check() -> None:
            try:
                self.app.publish({"lesson": self.lessons.state(self.lessons.check(scene))})
                self._checked = scene
            except ValueError as exc:
                self.app.publish({"error": f"lesson check: {exc}"})
            finally:
                self._checking = False

        self.app.session.worker.call(check)


def lesson_menu(app: Any) -> None:
    """The app bar's "lessons" menu: the course's lessons; picking one opens it beside the views."""
    with v3.VMenu(location="bottom end", id="lesson-menu"):
        with v3.Template(v_slot_activator="{ props }"):
            with v3.VBtn("lessons", prepend_icon="mdi-school", v_bind="props", variant="text",
                         classes="text-none", id="lesson-picker",
                         raw_attrs=attrs(aria_label="lessons: open a lesson")):
                tip("Open a lesson: the scene and sliders jump to its starting state")
        with v3.VList(density="compact", id="lesson-list", nav=True):
            v3.VListItem(v_for="item in lessons_catalogue", key="item.value", title=("item.title",),
                         active=("lesson.lesson_id === item.value",), click="lesson_pick = item.value")
            v3.VListItem(v_for="e in lesson.errors", key="e", title=("e",), classes="text-error")


def lessons_card(app: Any) -> None:
    """The open lesson: its text, step navigation and the live task list (shown only when a lesson
    is open; the lessons menu is in the app bar)."""
    html.Div("{{ e }}", v_for="e in lesson.errors", key="e", classes="note text-error")
    with html.Div(v_if="lesson.lesson_id", classes="lesson", id="lesson"):
        html.Div(v_html="lesson.intro_html", classes="lesson-text")
        with html.Div(classes="d-flex flex-wrap align-center ga-1 my-1"):
            icon_button("mdi-chevron-left", "previous step", "Previous step", size="small", variant="text",
                        id="lesson-previous", disabled=("!lesson.has_previous",),
                        click="trigger('lesson_previous')")
            html.Span("step {{ lesson.step_index + 1 }} of {{ lesson.step_count }}",
                      classes="note step-count")
            icon_button("mdi-chevron-right", "next step", "Next step", size="small", variant="text",
                        id="lesson-next", disabled=("!lesson.has_next",), click="trigger('lesson_next')")
            v3.VSpacer()
            with v3.VBtn("restart step", size="x-small", variant="text", click="trigger('lesson_restart')",
                         id="lesson-restart"):
                tip("Back to this step's starting scene")
            with v3.VBtn("lesson start", size="x-small", variant="text", click="trigger('lesson_reset')",
                         id="lesson-reset"):
                tip("Back to the lesson's first step")
        html.Div(v_html="lesson.step_html", classes="lesson-text")
        with html.Div(v_for="task in lesson.tasks", key="task.id", classes="lesson-task",
                      raw_attrs=[':data-state="task.state"', ':data-task="task.id"']):
            v3.VIcon((f"task.state === 'done' ? '{DONE_ICON}' : '{OPEN_ICON}'",),
                     color=("task.state === 'done' ? 'success' : 'grey'",), size="small")
            html.Span(v_html="task.text_html")
            html.Div("{{ task.detail }}", classes="note")
            with v3.VBtn("show me", size="x-small", variant="text", v_if="task.state !== 'done'",
                         click="trigger('lesson_solution', [task.id])"):
                v3.VTooltip(activator="parent", text=("task.hint || 'apply the solution'",), location="end",
                            raw_attrs=[":aria-label=\"task.hint || 'apply the solution'\""])
        v3.VAlert(v_if="lesson.all_done", text="Every task of this step is done.", type="success",
                  density="compact", variant="tonal", id="lesson-done")
        v3.VBtn("close lesson", size="x-small", variant="text", click="trigger('lesson_close')",
                id="lesson-close")


def panels(app: Any) -> list[Panel]:
    """The lessons card, with its state and triggers registered on ``app``.

    A course that cannot be loaded (a missing or unreadable lessons folder) gives a card that says
    so; the explorer itself still starts.
    """
    try:
        app.lessons_panel = LessonsPanel(app)
    except ValueError as exc:
        message = f"lessons unavailable: {exc}"
        return [Panel("lessons", "Lessons", lambda app: html.Div(message, classes="note text-error"),
                      "mdi-school", where="drawer", order=5)]
    return [Panel("lessons", "Lesson", lessons_card, "mdi-school", where="side", order=5,
                  show="lesson.lesson_id"),
            Panel("lesson-menu", "Lessons", lesson_menu, "mdi-school", where="toolbar", order=5)]
