"""The explorer's own plug-ins, bound to the bridge: the lessons and the "what accuracy costs" card.

Each plug-in is three pieces, one per room: a controller in plain Python
(:mod:`explorer.web.session.lessons`, :mod:`explorer.web.session.accuracy`), its widgets
(:mod:`explorer.web.page.lessons`, :mod:`explorer.web.page.accuracy`), and here the binding — its
page keys' first values, its triggers and change handlers — which returns the panels to place.
The controllers write nothing themselves: their updates go through the bridge's ``publish``.
"""

from __future__ import annotations

from typing import Any

from ..page.accuracy import accuracy_card
from ..page.lessons import lesson_menu, lessons_card, lessons_unavailable
from ..page.panel import Panel
from ..session.accuracy import INITIAL_STATE as ACCURACY_STATE
from ..session.accuracy import AccuracyRun
from ..session.lessons import NAVIGATION, LessonsController


def lessons_plugin(app: Any) -> list[Panel]:
    """The lessons card beside the views and the app bar's lessons menu, bound to ``app``.

    A course that cannot be loaded (a missing or unreadable lessons folder) gives a card that says
    so; the explorer itself still starts.
    """
    try:
        lessons = LessonsController(app.session.worker, scene=lambda: app.scene, show_scene=app.apply_scene,
                                    publish=app.publish, extra_dirs=app.lessons_dirs)
    except ValueError as exc:
        message = f"lessons unavailable: {exc}"
        return [Panel("lessons", "Lessons", lambda: lessons_unavailable(message), "mdi-school",
                      where="drawer", order=5)]
    app.lessons = lessons
    app.update(lessons.initial_state())
    app.state.change("lesson_pick")(lambda lesson_pick=None, **_: lessons.pick(lesson_pick))
    for name in NAVIGATION:
        app.server.trigger(name)(lambda name=name: lessons.navigate(name))
    app.server.trigger("lesson_solution")(lessons.solution)
    app.server.trigger("lesson_close")(lessons.close)
    app.add_frame_listener(lessons.on_frame)
    return [Panel("lessons", "Lesson", lessons_card, "mdi-school", where="side", order=5,
                  show="lesson.lesson_id"),
            Panel("lesson-menu", "Lessons", lesson_menu, "mdi-school", where="toolbar", order=5)]


def accuracy_plugin(app: Any) -> list[Panel]:
    """The "what accuracy costs" card under the views, bound to ``app``."""
    run = AccuracyRun(lambda: app.scene, app.publish)
    app.update(ACCURACY_STATE)
    app.server.trigger("accuracy_run")(run.start)
    app.server.trigger("accuracy_stop")(run.stop.set)
    return [Panel("accuracy", "What accuracy costs", accuracy_card, "mdi-timer-outline", where="below",
                  order=90)]


#: The plug-ins every explorer has, in order.
PLUGINS = (lessons_plugin, accuracy_plugin)
