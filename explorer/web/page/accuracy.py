"""The "what accuracy costs" card: a button, the progress bar and the table of time and error
per shading mode (the measurement: :mod:`explorer.web.session.accuracy`)."""

from __future__ import annotations

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from ..session.accuracy import COLUMNS
from .controls import tip


def accuracy_card() -> None:
    """Button, progress bar and the table of time and error per shading mode."""
    note_text = ("Each shading mode at the current mesh resolution, against the reference "
                 "(analytic where it exists, else a supersampled per-pixel render)")
    html.Div(note_text, classes="note")
    with html.Div(classes="d-flex ga-2 align-center"):
        with v3.VBtn("measure", prepend_icon="mdi-timer-outline", size="small", id="accuracy-run",
                     disabled=("acc_running",), click="trigger('accuracy_run')"):
            tip("Time and error of flat, per-vertex and per-pixel shading for this scene")
        v3.VBtn("stop", size="small", variant="text", v_if="acc_running", click="trigger('accuracy_stop')",
                id="accuracy-stop")
        html.Span("{{ acc_message }}", classes="note")
    v3.VProgressLinear(model_value=("acc_progress",), v_if="acc_running", color="primary", height=6,
                       id="accuracy-progress")
    html.Div("{{ acc_error }}", v_if="acc_error", classes="note text-error")
    # a region that may scroll sideways on a narrow screen: reachable by keyboard, and named
    with html.Div(v_if="acc_rows.length", classes="table-scroll", tabindex="0",
                  raw_attrs=['role="region"', 'aria-label="accuracy: time and error per shading mode"']), \
            html.Table(classes="probe-table", id="accuracy-table"):
        with html.Tr():
            for _, title in COLUMNS:
                html.Th(title)
        with html.Tr(v_for="row in acc_rows"):
            for key, _ in COLUMNS:
                html.Td(f"{{{{ row.{key} }}}}")
    html.Div("{{ acc_ranking }}", v_if="acc_ranking", classes="note", id="accuracy-ranking",
             raw_attrs=['title="< : faster in at least 6 of 7 rounds; ≈ : too close to tell apart here"'])
    html.Div("{{ acc_load }}", v_if="acc_load", classes="note", id="accuracy-load")
    html.Div("{{ acc_note }}", classes="note")
