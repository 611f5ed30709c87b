"""The live "what accuracy costs" card: time and error of flat / per-vertex / per-pixel for the scene.

A plug-in panel (see :mod:`explorer.web.panels`): ``panels(app)`` registers its triggers and
state and returns the card.  The measurement is :func:`explorer.study.live.accuracy_panel` (the
study's own code); it runs on its own thread with its own renderer, so the views stay live, and
reports progress to the card's bar; "stop" ends it at the next frame.
"""

from __future__ import annotations

import threading
from typing import Any

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from ...core.models import REFLECTION_MODELS
from . import Panel, tip

COLUMNS = (("shading", "shading"), ("model", "model"), ("ms", "ms / frame (min–max)"),
           ("reshade", "ms after a slider move"), ("err", "error mean / p99 / max (8-bit levels)"),
           ("reference", "reference"))


def _row(r: dict[str, Any]) -> dict[str, str]:
    return {"shading": r["shading_name"], "model": REFLECTION_MODELS[r["model"]].title,
            "ms": f"{r['frame_ms']:.1f} ({r['frame_ms_min']:.1f}–{r['frame_ms_max']:.1f})",
            "reshade": f"{r['reshade_ms']:.1f}",
            "err": f"{r['err_mean']:.2g} / {r['err_p99']:.2g} / {r['err_max']:.2g}",
            "reference": r["reference"]}


class AccuracyRun:
    """One measurement at a time, off the event loop, with progress and stop."""

    def __init__(self, app: Any) -> None:
        self.app = app
        self.thread: threading.Thread | None = None
        self.stop = threading.Event()

    def start(self) -> None:
        if self.thread is not None and self.thread.is_alive():
            return
        scene = self.app.scene
        self.stop.clear()
        self.app.publish({"acc_running": True, "acc_progress": 0, "acc_message": "starting …",
                          "acc_error": ""})
        self.thread = threading.Thread(target=self._run, args=(scene,), name="explorer-accuracy",
                                       daemon=True)
        self.thread.start()

    def _progress(self, fraction: float, message: str) -> bool:
        self.app.publish({"acc_progress": round(100 * fraction), "acc_message": message})
        return not self.stop.is_set()

    def _run(self, scene: Any) -> None:
        from ...study.live import PanelCancelled, accuracy_panel

        try:
            rows = accuracy_panel(scene, progress=self._progress)
            note = rows[0]["reference_note"] if rows else ""
            self.app.publish({"acc_rows": [_row(r) for r in rows], "acc_note": note,
                              "acc_message": f"{rows[0]['triangles']} triangles, "
                                             f"{rows[0]['width']}×{rows[0]['height']} pixels"
                              if rows else ""})
        except PanelCancelled:
            self.app.publish({"acc_message": "stopped"})
        except Exception as exc:  # noqa: BLE001 - shown in the card; the page keeps working
            self.app.publish({"acc_error": f"the measurement failed: {exc}"})
        finally:
            self.app.publish({"acc_running": False})


def accuracy_card(app: Any) -> None:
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
    html.Div("{{ acc_note }}", classes="note")


def panels(app: Any) -> list[Panel]:
    """The card, with its state and triggers registered on ``app``."""
    run = AccuracyRun(app)
    app.state.update({"acc_running": False, "acc_progress": 0, "acc_message": "", "acc_rows": [],
                      "acc_note": "", "acc_error": ""})
    app.server.trigger("accuracy_run")(run.start)
    app.server.trigger("accuracy_stop")(run.stop.set)
    return [Panel("accuracy", "What accuracy costs", accuracy_card, "mdi-timer-outline", where="below",
                  order=90)]
