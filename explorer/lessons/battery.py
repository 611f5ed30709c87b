"""The standard off-idea moves: slider tricks no task should be passed by.

A task tests its idea when the moves that do *not* carry the idea leave it open.  The battery
tries each of :data:`MOVES` from its step's start — the lights off or at zero, I × 5, k_a = 1 and
0.3, k_d = 0 and 1, k_s = 0 and 1, C_s = 0, h = 0, I_a × 3, every other display, the mesh
resolution at 16 and 200, each energy switch (W(α), N(h), the BRDF·cos form) flipped — through
the live checker (:class:`explorer.lessons.checker.TaskChecker`), and reports every task a move
completes, unless the task lists the move as a legitimate answer with a reason::

    allow = {"kd=0" = "a metal has no diffuse term: that is the answer"}

``explorer lessons check`` runs it for every lesson (:func:`battery_problems`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..core.scene import DISPLAYS

Table = dict[str, Any]


def _lights(scene: Any, **fields: Callable[[Any], Any]) -> Table:
    return {"lights": {str(i): {k: f(light) for k, f in fields.items()}
                       for i, light in enumerate(scene.lights)}}


def _material(**fields: Any) -> Callable[[Any], Table]:
    return lambda scene: {"material": fields}


def _flip(name: str) -> Callable[[Any], Table]:
    return lambda scene: {"material": {name: not getattr(scene.material, name)}}


def _resolution(n: int) -> Callable[[Any], Table | None]:
    return lambda scene: ({"mesh": {"resolution": n}} if scene.mesh.resolution is not None else None)


def _display(name: str) -> Callable[[Any], Table | None]:
    return lambda scene: None if scene.view.display == name else {"view": {"display": name}}


#: Move name → (what it does, scene → the partial scene table, None where it cannot apply).
MOVES: dict[str, tuple[str, Callable[[Any], Table | None]]] = {
    "lights-off": ("every light switched off", lambda s: _lights(s, enabled=lambda _: False)),
    "lights-zero": ("every light at I = 0", lambda s: _lights(s, intensity=lambda _: 0.0)),
    "I*5": ("every light five times as bright", lambda s: _lights(s, intensity=lambda li: 5 * li.intensity)),
    "ka=1": ("k_a = 1", _material(ka=1.0)),
    "ka=0.3": ("k_a = 0.3", _material(ka=0.3)),
    "kd=0": ("k_d = 0", _material(kd=0.0)),
    "kd=1": ("k_d = 1", _material(kd=1.0)),
    "ks=0": ("k_s = 0", _material(ks=0.0)),
    "ks=1": ("k_s = 1", _material(ks=1.0)),
    "Cs=0": ("C_s = 0 (no highlight colour)", _material(specular_color=[0.0, 0.0, 0.0])),
    "h=0": ("h = 0", _material(shininess=0.0)),
    "Ia*3": ("the ambient light three times as bright",
             lambda s: {"ambient": {"intensity": 3 * s.ambient.intensity}}),
    **{f"display={d}": (f"the {d} display", _display(d)) for d in DISPLAYS},
    "resolution=16": ("mesh resolution 16", _resolution(16)),
    "resolution=200": ("mesh resolution 200", _resolution(200)),
    "fresnel": ("W(α) switched over", _flip("fresnel")),
    "normalized": ("N(h) switched over", _flip("normalized")),
    "brdf_cos": ("the BRDF·cos form switched over", _flip("brdf_cos")),
}


def move_changes(name: str, scene: Any) -> Table | None:
    """The partial scene table of move ``name`` from ``scene`` (None: it does not apply there)."""
    return MOVES[name][1](scene)


def step_failures(step: Any, checker: Any) -> list[tuple[Any, str, str]]:
    """(task, move, what it did) for every move of the battery that completes a task of ``step``
    the task does not allow."""
    from .tables import apply_changes

    out = []
    for name, (what, _) in MOVES.items():
        changes = move_changes(name, step.scene)
        if changes is None:
            continue
        try:
            scene = apply_changes(step.scene, changes, f"move {name}")
        except ValueError:
            continue
        if scene == step.scene:
            continue
        for status in checker.evaluate(scene):
            if status.done and name not in status.task.allow:
                out.append((status.task, name, what))
    return out


def battery_problems(lesson: Any, checker_for: Callable[[Any], Any]) -> list[str]:
    """One line per task a move of the battery completes (empty: the lesson's tasks hold);
    ``checker_for(step)`` makes the live checker (:class:`explorer.lessons.checker.TaskChecker`)."""
    problems = []
    for step in lesson.steps:
        if not step.tasks:
            continue
        for task, name, what in step_failures(step, checker_for(step)):
            problems.append(f"{lesson.path}: task {task.id} ({task.text!r}) passes the off-idea move "
                            f"{name!r} ({what}); make it fail, or allow it with a reason")
    return problems
