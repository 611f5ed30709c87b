"""The app bar in sessions mode (``explorer serve --sessions``): the teacher's "send my scene to the
class" and the seats taken; a student's "follow the teacher" (what drives them:
:mod:`explorer.web.server.classroom`, :mod:`explorer.web.server.student`)."""

from __future__ import annotations

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from .controls import icon_button


def teacher_bar() -> None:
    """The class note, the seats taken and "send my scene to the class"."""
    html.Span("{{ class_note }}", classes="class-note mx-2", id="class-note", role="status")
    with v3.VChip(classes="mx-2", id="class-students", prepend_icon="mdi-account-group",
                  variant="elevated", color="white"):
        html.Span("{{ class_students }} {{ class_students === 1 ? 'student' : 'students' }}")
    icon_button("mdi-cast-education", "send my scene to the class",
                "Send my scene to the class: every student's explorer loads this scene (camera and "
                "lesson step included) and they carry on from there", id="class-send", variant="text",
                click="trigger('class_send')")


def class_list() -> None:
    """The teacher's list of the class (sessions mode): one row per seat — lesson and step, tasks
    done, time on the step, idle time — and "send my scene" to that seat alone
    (:mod:`explorer.web.server.seats`)."""
    html.Div("No student has taken a seat yet.", v_if="!class_seats || !class_seats.length",
             classes="text-medium-emphasis", id="class-empty")
    with v3.VTable(density="compact", v_if="class_seats && class_seats.length", id="class-seats",
                   classes="class-seats"):
        with html.Thead():
            with html.Tr():
                for head in ("seat", "lesson", "step", "tasks done", "on the step", "idle", ""):
                    html.Th(head, scope="col")
        with html.Tbody():
            with html.Tr(v_for="row in class_seats", key="row.port", id=("'seat-' + row.seat",),
                         classes=("{'seat-quiet': row.quiet, 'seat-done': row.all_done}",)):
                html.Td("{{ row.seat }}")
                html.Td("{{ row.lesson || 'no lesson' }}")
                html.Td("{{ row.step }}", classes="class-nowrap")
                html.Td("{{ row.tasks }}", classes="class-nowrap")
                html.Td("{{ row.on_step }}", classes="class-nowrap")
                html.Td("{{ row.idle }}", classes="class-nowrap")
                with html.Td():
                    v3.VBtn("send my scene", size="small", variant="tonal", prepend_icon="mdi-send",
                            click="trigger('class_send', [row.port])",
                            raw_attrs=[':aria-label="\'send my scene to seat \' + row.seat"'])


def student_bar() -> None:
    """"your own explorer" (a student's page looks like the teacher's otherwise), the class note and
    "follow the teacher" (lit while following)."""
    with v3.VChip(classes="mx-2", id="own-explorer", prepend_icon="mdi-account", variant="elevated",
                  color="white"):
        html.Span("your own explorer")
    html.Span("{{ class_note }}", classes="class-note mx-2", id="class-note", role="status")
    icon_button("mdi-human-male-board", "follow the teacher",
                "Follow the teacher: load the teacher's current scene, and keep following it until "
                "you change something", id="class-follow", variant="text",
                click="trigger('follow_teacher')",
                color=("following ? 'amber' : undefined",),
                raw_attrs=[':aria-pressed="following ? \'true\' : \'false\'"'])
