"""The lessons card beside the views and the app bar's lessons menu: pick a lesson, read the step,
do the task, see it marked done (what drives them: :mod:`explorer.web.session.lessons`)."""

from __future__ import annotations

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from .controls import attrs, icon_button, tip

DONE_ICON, OPEN_ICON = "mdi-checkbox-marked-circle", "mdi-checkbox-blank-circle-outline"
PICKER_TIP = "Open a lesson: the scene and sliders jump to its starting state"


def lesson_menu() -> None:
    """The app bar's "lessons" menu: the course's lessons; picking one opens it beside the views."""
    with v3.VMenu(location="bottom end", id="lesson-menu"):
        with v3.Template(v_slot_activator="{ props, isActive }"):
            with v3.VBtn("lessons", prepend_icon="mdi-school", v_bind="props", variant="text",
                         classes="text-none", id="lesson-picker",
                         raw_attrs=attrs(aria_label="lessons: open a lesson")):
                # not while the list is open: it would lie over the first lessons
                v3.VTooltip(activator="parent", text=PICKER_TIP, location="start", max_width=340,
                            open_delay=350, disabled=("isActive",), raw_attrs=attrs(aria_label=PICKER_TIP))
        with v3.VList(density="compact", id="lesson-list", nav=True):
            v3.VListItem(v_for="(item, n) in lessons_catalogue", key="item.value",
                         title=("(n + 1) + '. ' + item.title",),
                         active=("lesson.lesson_id === item.value",), click="lesson_pick = item.value")
            v3.VListItem(v_for="e in lesson.errors", key="e", title=("e",), classes="text-error")


def lessons_card() -> None:
    """The open lesson (shown only when a lesson is open; the lessons menu is in the app bar): its
    text and the step's text scroll in their own column (``.lesson-read``), the step's live tasks
    and the step navigation stay below them in sight (``.lesson-now``), beside the views."""
    html.Div("{{ e }}", v_for="e in lesson.errors", key="e", classes="note text-error")
    with html.Div(v_if="lesson.lesson_id", classes="lesson", id="lesson"):
        with html.Div(classes="lesson-read", id="lesson-read", tabindex="0",
                      raw_attrs=attrs(role="region", aria_label="lesson text")):
            html.Div(v_html="lesson.intro_html", classes="lesson-text")
            html.Div(v_html="lesson.step_html", classes="lesson-text", id="lesson-step")
        with html.Div(classes="lesson-now", id="lesson-now"):
            lesson_tasks()
            lesson_navigation()


def lesson_tasks() -> None:
    """The step's tasks, each marked open or done as the explorer checks them, with "show me"."""
    with html.Div(v_for="task in lesson.tasks", key="task.id", classes="lesson-task",
                  raw_attrs=[':data-state="task.state"', ':data-task="task.id"']):
        with html.Div(classes="lesson-task-line"):
            # icon= binds the expression (a positional tuple would be the literal class name)
            v3.VIcon(icon=(f"task.state === 'done' ? '{DONE_ICON}' : '{OPEN_ICON}'",),
                     color=("task.state === 'done' ? 'success' : 'grey'",), size="small",
                     classes="lesson-task-icon")
            html.Span(v_html="task.text_html")
        html.Div("{{ task.detail }}", classes="note")
        with v3.VBtn("show me", size="x-small", variant="text", v_if="task.state !== 'done'",
                     click="trigger('lesson_solution', [task.id])"):
            v3.VTooltip(activator="parent", text=("task.hint || 'apply the solution'",), location="end",
                        raw_attrs=[":aria-label=\"task.hint || 'apply the solution'\""])
    v3.VAlert(v_if="lesson.all_done", text="Every task of this step is done.", type="success",
              density="compact", variant="tonal", id="lesson-done")


def lesson_navigation() -> None:
    """Previous / next step, restart the step, back to the lesson's start, close."""
    with html.Div(classes="d-flex flex-wrap align-center ga-1 my-1 lesson-nav"):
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
        v3.VBtn("close lesson", size="x-small", variant="text", click="trigger('lesson_close')",
                id="lesson-close")


def lessons_unavailable(message: str) -> None:
    """Instead of the lessons: why the course could not be loaded."""
    html.Div(message, classes="note text-error")
