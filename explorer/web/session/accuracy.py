"""The live "what accuracy costs" measurement: time and error of flat / per-vertex / per-pixel.

The measurement is :func:`explorer.study.live.accuracy_panel` (the study's own code).  It runs on
a thread of its own with a renderer of its own — the one exception to "one thread renders"
(:mod:`explorer.web.session.worker`): it shares nothing with the session's renderer, and the views
stay live while it measures.  It reports progress as page updates through ``publish``; "stop"
ends it at the next frame.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from ...core.models import REFLECTION_MODELS
from ...core.scene import Scene

#: The table's columns: (key, heading).
COLUMNS = (("shading", "shading"), ("model", "model"), ("ms", "ms / frame: median (min–max)"),
           ("reshade", "ms after a slider move"), ("err", "error mean / p99 / max (8-bit levels)"),
           ("reference", "reference"))
#: The card's page keys before a measurement.
INITIAL_STATE = {"acc_running": False, "acc_progress": 0, "acc_message": "", "acc_rows": [],
                 "acc_note": "", "acc_error": "", "acc_ranking": "", "acc_load": ""}


def table_row(r: dict[str, Any]) -> dict[str, str]:
    """One row of :func:`~explorer.study.live.accuracy_panel` as the card's text per column."""
    return {"shading": r["shading_name"], "model": REFLECTION_MODELS[r["model"]].title,
            "ms": f"{r['frame_ms']:.1f} ({r['frame_ms_min']:.1f}–{r['frame_ms_max']:.1f})",
            "reshade": f"{r['reshade_ms']:.1f}",
            "err": f"{r['err_mean']:.2g} / {r['err_p99']:.2g} / {r['err_max']:.2g}",
            "reference": r["reference"]}


def ranking(rows: list[dict[str, Any]]) -> str:
    """Per model, its shading modes fastest first by median, "<" where every mode left of it beat
    every mode right of it in most rounds (``faster_than``), else "≈" (too close to tell apart).

    >>> rows = [{"model": "phong", "shading": s, "shading_name": n, "frame_ms": ms, "faster_than": f}
    ...         for s, n, ms, f in [("flat", "flat", 5.1, ["pixel"]),
    ...                             ("vertex", "per-vertex", 5.0, ["pixel"]),
    ...                             ("pixel", "per-pixel", 9.0, [])]]
    >>> ranking(rows)
    'Phong: per-vertex ≈ flat < per-pixel'
    >>> rows[0]["faster_than"] = []          # flat did not beat per-pixel: no "<" before it either
    >>> ranking(rows)
    'Phong: per-vertex ≈ flat ≈ per-pixel'
    """
    out = []
    for model in dict.fromkeys(r["model"] for r in rows):
        mine = sorted((r for r in rows if r["model"] == model), key=lambda r: r["frame_ms"])
        text = mine[0]["shading_name"]
        for k in range(1, len(mine)):
            apart = all(b["shading"] in a["faster_than"] for a in mine[:k] for b in mine[k:])
            text += (" < " if apart else " ≈ ") + mine[k]["shading_name"]
        out.append(f"{REFLECTION_MODELS[model].title}: {text}")
    return "; ".join(out)


def load_text(r: dict[str, Any]) -> str:
    """The machine's load while it measured, for the card (the times depend on it)."""
    if r.get("load_before") is None:
        return ""
    busy = " — the cores are shared: times are slower and noisier" if r["load_after"] > 1 else ""
    return (f"machine load while measuring: {r['load_before']:.2f} → {r['load_after']:.2f} runnable "
            f"processes per core (1-minute average, {r['cores']} cores){busy}")


class AccuracyRun:
    """One measurement at a time, off the event loop, with progress and stop."""

    def __init__(self, scene: Callable[[], Scene], publish: Callable[[dict[str, Any]], None]) -> None:
        self._scene, self._publish = scene, publish
        self.thread: threading.Thread | None = None
        self.stop = threading.Event()

    def start(self) -> None:
        """Measure the current scene (nothing happens while a measurement runs)."""
        if self.thread is not None and self.thread.is_alive():
            return
        scene = self._scene()
        self.stop.clear()
        self._publish({"acc_running": True, "acc_progress": 0, "acc_message": "starting …",
                       "acc_error": ""})
        self.thread = threading.Thread(target=self._run, args=(scene,), name="explorer-accuracy",
                                       daemon=True)
        self.thread.start()

    def _progress(self, fraction: float, message: str) -> bool:
        self._publish({"acc_progress": round(100 * fraction), "acc_message": message})
        return not self.stop.is_set()

    def _run(self, scene: Scene) -> None:
        from ...study.live import PanelCancelled, accuracy_panel

        try:
            rows = accuracy_panel(scene, progress=self._progress)
            note = rows[0]["reference_note"] if rows else ""
            first = rows[0] if rows else {}
            self._publish({"acc_rows": [table_row(r) for r in rows], "acc_note": note,
                           "acc_message": f"{first['triangles']} triangles, {first['width']}×"
                                          f"{first['height']} pixels; every mode timed in turn, "
                                          f"{first['repeats']} frames each after "
                                          f"{first['warm_up_rounds']} untimed rounds" if rows else "",
                           "acc_ranking": f"fastest first — {ranking(rows)}" if rows else "",
                           "acc_load": load_text(first) if rows else ""})
        except PanelCancelled:
            self._publish({"acc_message": "stopped"})
        except Exception as exc:  # noqa: BLE001 - shown in the card; the page keeps working
            self._publish({"acc_error": f"the measurement failed: {exc}"})
        finally:
            self._publish({"acc_running": False})
