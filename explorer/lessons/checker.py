"""Live task checking for the UI: render small frames of the current state and check the tasks.

:class:`TaskChecker` is what the web UI calls on every state change of an open lesson step::

    checker = TaskChecker(step)            # once per step (or after "reset")
    statuses = checker.evaluate(scene)     # on every change: list of TaskStatus

It renders only what the step's tasks need: nothing for state and plan tasks; for image tasks a
small frame (:data:`CHECK_SIZE`) of each model they read, and once the frames of the step's start
for ``compare = "ratio"`` tasks; a ``compare = "toggle"`` task renders the state twice, with its
``on`` and its ``off`` change.  Image tasks are measured from the **step's camera** (only the
projection — ``parallel_projection``/``parallel_scale`` — follows the state), so orbiting the view
to look around never completes or undoes a task.  It uses its own :class:`explorer.renderer.render.Renderer`
so the UI's big frames stay in the shared renderer's cache.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from ..core.scene import Scene
from .model import Step, Task, TaskStatus
from .tasks import evaluate_tasks

#: Size of the frames image tasks are measured on (width, height).
CHECK_SIZE: tuple[int, int] = (128, 128)

_RENDERER: Any = None


def check_renderer() -> Any:
    """The Renderer used for task checks (one per process, created on first use)."""
    global _RENDERER
    if _RENDERER is None:
        from ..renderer.render import Renderer

        _RENDERER = Renderer(max_meshes=2, max_rasters=4)
    return _RENDERER


def check_scene(scene: Scene, camera_from: Scene) -> Scene:
    """``scene`` seen through ``camera_from``'s camera (projection kept from ``scene``)."""
    camera = replace(camera_from.camera, parallel_projection=scene.camera.parallel_projection,
                     parallel_scale=scene.camera.parallel_scale)
    return scene if camera == scene.camera else scene.with_(camera=camera)


def render_check_frames(scene: Scene, models: Sequence[str], size: tuple[int, int] = CHECK_SIZE,
                        renderer: Any = None) -> dict[str, Any]:
    """Frames of ``scene`` for ``models`` (its own shading), ``size`` pixels: dict model → Frame."""
    if not models:
        return {}
    renderer = renderer or check_renderer()
    return renderer.render_models(scene, models=tuple(models), shading=scene.view.shading,
                                  window_size=size)


def models_needed(tasks: Sequence[Task]) -> tuple[str, ...]:
    """The models whose frames the image tasks among ``tasks`` read."""
    return tuple(dict.fromkeys(m for t in tasks for m in t.models))


class TaskChecker:
    """Checks one step's tasks against changing states, rendering what image tasks need.

    ``size``: frame size for image tasks; ``renderer``: an :class:`explorer.renderer.render.Renderer`
    (default: one shared by every checker, separate from the UI's).
    """

    def __init__(self, step: Step, *, size: tuple[int, int] = CHECK_SIZE, renderer: Any = None) -> None:
        self.step = step
        self.size = size
        self.renderer = renderer
        self.models = models_needed(step.tasks)
        self.ratio_models = models_needed([t for t in step.tasks if t.needs_start_frames])
        self._start_frames: dict[str, Any] | None = None

    @property
    def needs_frames(self) -> bool:
        """True if some task is an image task (evaluate renders then)."""
        return bool(self.models)

    def start_frames(self) -> dict[str, Any]:
        """Frames of the step's start (rendered once)."""
        if self._start_frames is None:
            self._start_frames = render_check_frames(self.step.scene, self.ratio_models, self.size,
                                                     self.renderer)
        return self._start_frames

    def frames(self, scene: Scene) -> dict[str, Any]:
        """Frames of ``scene`` (through the step's camera) for the image tasks."""
        return render_check_frames(check_scene(scene, self.step.scene), self.models, self.size,
                                   self.renderer)

    def evaluate(self, scene: Scene) -> list[TaskStatus]:
        """The status of every task of the step in state ``scene``."""
        plain = [t for t in self.step.tasks if not t.needs_variants]
        frames = self.frames(scene) if models_needed(plain) else None
        start = self.start_frames() if self.ratio_models else None
        render = self.frames if any(t.needs_variants for t in self.step.tasks) else None
        return evaluate_tasks(self.step, scene, frames, start, render, self.step.scene)


def verify_lesson(lesson: Any, *, size: tuple[int, int] = CHECK_SIZE, renderer: Any = None) -> list[str]:
    """Problems with a lesson's tasks: each must be open at its step's start and done at its
    solution.  Returns one line per problem (empty: all good).  Renders only for image tasks."""
    problems = []
    for step in lesson.steps:
        checker = TaskChecker(step, size=size, renderer=renderer)
        at_start = {s.task.id: s for s in checker.evaluate(step.scene)}
        for task in step.tasks:
            start = at_start[task.id]
            if start.done:
                problems.append(f"{lesson.path}: task {task.id} ({task.text!r}) is already done at the "
                                f"start of step {step.index + 1}: {start.detail}")
            solved = {s.task.id: s for s in checker.evaluate(step.solution_scene(task))}[task.id]
            if not solved.done:
                problems.append(f"{lesson.path}: task {task.id} ({task.text!r}) is not done at its "
                                f"solution: {solved.detail}")
    return problems
