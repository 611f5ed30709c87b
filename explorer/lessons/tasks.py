"""Tasks: declarative checks on the scene, on its shading plan, or on rendered values.

A task in a lesson file is a TOML table, never code::

    {kind = "state", field = "material.ks", op = "==", value = 0.0}
    {kind = "state", field = "material.ka+kd+ks", op = "within", value = 1.0, tolerance = 0.01}
    {kind = "plan",  field = "halfway_constant", model = "blinn-phong", value = true}
    {kind = "image", measure = "highlight_radius", compare = "ratio", to = "start", op = "<=", value = 0.5}
    {kind = "image", measure = "mean_brightness", region = "left_half",
     compare = "relative_to", region_b = "right_half", tolerance = 0.05}

(each also has ``text`` for the student and a ``solution``).  Everything is checked when the
lesson loads (:func:`~explorer.lessons.taskspec.parse_task`): an unknown kind, field, op, measure
or region, or a value of the wrong type, is an error naming the key and listing what is allowed.

:func:`evaluate_tasks` checks tasks against a scene (and, for image tasks, frames rendered from
it): it never raises for a state the student can reach — a missing light or an empty region just
leaves the task open, with the reason in :attr:`TaskStatus.detail`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..core.lights import DirectionalLight
from ..core.scene import Scene
from ..core.shading import attenuation
from .keep import LIGHT_TABLE, TABLES, symbol
from .measures import REFERENCE_MEASURES, REGIONS, has_reference, measure
from .model import Lesson, Step, Task, TaskStatus
from .taskspec import (  # noqa: F401  (re-exported: the task format lives in taskspec)
    COMPARES,
    DERIVED,
    HIGHLIGHT_MEASURES,
    KINDS,
    OPS,
    PLAN_FIELDS,
    STATE_FIELDS,
    TaskSpecError,
    field_segment,
    field_type,
    parse_task,
)

# ---------------------------------------------------------------------------------- reading values

class _Missing(Exception):
    """The field does not exist in this state (e.g. light 3 of a scene with two lights)."""


def _walk(obj: Any, path: str, derived: Any) -> Any:
    for part in path.split("."):
        m = field_segment(part)
        assert m is not None               # checked at load time
        name, index = m.group(1), m.group(2)
        if name == "lights":
            lights = obj.lights
            i = int(index)
            if i >= len(lights):
                raise _Missing(f"there is no light {i + 1} (the scene has {len(lights)})")
            obj = lights[i]
            continue
        value = derived(obj, name)
        if value is _NOTHING:
            if not hasattr(obj, name):
                what = getattr(obj, "kind", type(obj).__name__)
                raise _Missing(f"a {what} light has no {name}")
            value = getattr(obj, name)
        if index is not None:
            value = value[int(index)]
        obj = value
    return obj


_NOTHING = object()


def _scene_derived(scene: Scene) -> Any:
    def derived(obj: Any, name: str) -> Any:
        if obj is scene and name == "light_count":
            return len(scene.lights)
        if obj is scene and name == "enabled_lights":
            return sum(1 for light in scene.lights if light.enabled)
        if obj is scene.material and name == "ka+kd+ks":
            return obj.ka + obj.kd + obj.ks
        if obj is scene.material and name == "kd+ks":
            return obj.kd + obj.ks
        if obj in scene.lights and name in ("distance", "f_att", "l_dot_v"):
            return _light_derived(scene, obj, name)
        return _NOTHING
    return derived


def _light_derived(scene: Scene, light: Any, name: str) -> float:
    focus = np.asarray(scene.camera.focal_point, dtype=np.float64)
    if isinstance(light, DirectionalLight):
        d, l = math.inf, np.asarray(light.to_light)
    else:
        to_light = np.asarray(light.position) - focus
        d = float(np.linalg.norm(to_light))
        l = to_light / d if d > 0 else np.zeros(3)
    if name == "distance":
        return d
    if name == "f_att":
        return 1.0 if isinstance(light, DirectionalLight) else float(attenuation(d, light.attenuation))
    if scene.viewer == "infinite":
        v = -np.asarray(scene.camera.direction)
    else:
        to_eye = np.asarray(scene.camera.position) - focus
        v = to_eye / np.linalg.norm(to_eye)
    return float(l @ v)


def state_value(scene: Scene, field: str) -> Any:
    """The value of a state field (see :data:`STATE_FIELDS`, :data:`DERIVED`) in ``scene``.

    >>> import explorer as ex
    >>> state_value(ex.Scene(material=ex.Material(ka=0.1, kd=0.6, ks=0.3)), "material.ka+kd+ks")
    1.0
    """
    field_type(STATE_FIELDS, field)
    value = _walk(scene, field, _scene_derived(scene))
    return list(value) if isinstance(value, tuple) else value


def scene_plan(scene: Scene, model: str) -> Any:
    """The :class:`~explorer.core.plan.ShadingPlan` the renderer uses: :meth:`Scene.plan
    <explorer.core.scene.Scene.plan>` (with Blinn's matched h where the view asks for it)."""
    return scene.plan(model)


def plan_value(scene: Scene, field: str, model: str) -> Any:
    """The value of a plan field (see :data:`PLAN_FIELDS`) for ``scene`` shaded with ``model``."""
    field_type(PLAN_FIELDS, field)
    p = scene_plan(scene, model)

    def derived(obj: Any, name: str) -> Any:
        if obj is p and name == "active_lights":
            return len(p.active_lights)
        return _NOTHING

    return _walk(p, field, derived)


# ---------------------------------------------------------------------------------- comparing

def compare(x: Any, op: str, value: Any, tolerance: float | None = None) -> bool:
    """``x op value``; numbers compare == with a tiny tolerance (slider values are not exact).

    >>> compare(0.1 + 0.2, "==", 0.3), compare(0.52, "within", 0.5, 0.05), compare(3, "<", 2)
    (True, True, False)
    """
    if isinstance(x, (list, tuple)):
        if not isinstance(value, (list, tuple)) or len(x) != len(value):
            return op == "!="
        if op == "within":
            return all(abs(a - b) <= tolerance for a, b in zip(x, value, strict=True))  # type: ignore[operator]
        same = all(_equal(a, b) for a, b in zip(x, value, strict=True))
        return same if op == "==" else not same
    if op in ("==", "!="):
        same = _equal(x, value)
        return same if op == "==" else not same
    if x is None or isinstance(x, (str, bool)) or not math.isfinite(x) and not math.isinf(x):
        return False
    if op == "within":
        return abs(x - value) <= tolerance  # type: ignore[operator]
    return {"<": x < value, "<=": x <= value, ">": x > value, ">=": x >= value}[op]


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return type(a) is type(b) and a == b
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)


def _fmt(x: Any) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        return "∞" if math.isinf(x) else f"{x:.3g}"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    if isinstance(x, str):
        return repr(x)
    return str(x)


def _need(task: Task) -> str:
    if task.op == "within":
        return f"within {_fmt(task.value)} ± {_fmt(task.tolerance)}"
    return f"{task.op} {_fmt(task.value)}"


def describe_task(task: Task) -> str:
    """The check in short symbols (for lists and logs), e.g. ``material.ks == 0`` or
    ``highlight_radius (phong) / start <= 0.5``."""
    if task.kind == "state":
        return f"{task.field} {_need(task)}"
    if task.kind == "plan":
        return f"plan ({task.model}): {task.field} {_need(task)}"
    left = f"{task.measure} [{task.region}, {task.model}]"
    if task.compare == "ratio":
        left += " / (same at the step's start)"
    elif task.compare == "relative_to":
        left += f" / {task.measure} [{task.region_b}, {task.model_b}]"
    elif task.compare == "toggle":
        left += " with on / (same with off)"
    return f"{left} {_need(task)}"


# ---------------------------------------------------------------------------------- keep

_PLAIN = (bool, int, float, str, list)


def _kept_value(scene: Scene, path: str) -> Any:
    """The value ``keep`` compares in ``scene``: a whole table, a light, or a state field (None
    where it does not exist)."""
    if path in TABLES:
        return getattr(scene, path)
    m = LIGHT_TABLE.fullmatch(path)
    if m:
        i = int(m.group(1))
        return scene.lights[i] if i < len(scene.lights) else None
    try:
        return state_value(scene, path)
    except _Missing:
        return None


def kept_fields(keep: Sequence[str], scene: Scene, start: Scene) -> list[str]:
    """The messages for the fields of ``keep`` that differ between ``scene`` and the step's
    ``start``, in the lecture's symbols: "keep k_a at 0.1 (now 1)", "keep the lights as the step
    started"; empty when all are kept."""
    broken = []
    for path in keep:
        now, then = _kept_value(scene, path), _kept_value(start, path)
        if isinstance(then, _PLAIN):
            if not compare(now, "==", then):
                shown = "missing" if now is None else _fmt(now)
                broken.append(f"keep {symbol(path)} at {_fmt(then)} (now {shown})")
        elif now != then:
            broken.append(f"keep {symbol(path)} as the step started")
    return broken


# ---------------------------------------------------------------------------------- evaluating

Frames = Mapping[str, Any]
#: Renders the frames image tasks need of a scene: scene → dict model → Frame.
Render = Callable[[Scene], Frames]


def _toggle_value(task: Task, scene: Scene, render: Render | None) -> tuple[Any, str]:
    """(x, what x is) for ``compare = "toggle"``: the measure with ``on`` over the measure with ``off``."""
    from .tables import apply_changes

    if render is None:
        raise _Missing(f"needs rendered frames of {task.model} with and without the change")
    values = []
    for changes in (task.on, task.off):
        try:
            variant = apply_changes(scene, changes or {}, f"task {task.id}")
        except ValueError as exc:
            raise _Missing(f"the change cannot be made here: {exc}") from None
        frame = render(variant)[task.model]
        value = measure(frame, task.measure, task.region, task.threshold, task.light)  # type: ignore[arg-type]
        if math.isnan(value):
            raise _Missing(_nothing_there(task))
        values.append(value)
    a, b = values
    name = task.measure.replace("_", " ")  # type: ignore[union-attr]
    x = _ratio(a, b, f"{name} is 0 both ways")
    return x, f"{name} {_fmt(a)} with the change = {_fmt(x)}× without it ({_fmt(b)})"


def _image_value(task: Task, frames: Frames | None, start_frames: Frames | None) -> tuple[Any, str]:
    """(x, what x is) for an image task; raises _Missing with the reason if it cannot be measured."""
    def get(source: Frames | None, model: str, what: str) -> Any:
        if source is None or model not in source:
            raise _Missing(f"needs {what} frames of {model}")
        return source[model]

    def m(frame: Any, region: str) -> float:
        return measure(frame, task.measure, region, task.threshold, task.light)  # type: ignore[arg-type]

    frame = get(frames, task.model, "rendered")
    if task.measure in REFERENCE_MEASURES and not has_reference(frame.scene):
        raise _Missing(f"{task.measure.replace('_', ' ')} needs the exact render, which exists only "
                       "for the built-in sphere and torus")
    a = m(frame, task.region)  # type: ignore[arg-type]
    name = task.measure.replace("_", " ")  # type: ignore[union-attr]
    if math.isnan(a):
        raise _Missing(_nothing_there(task))
    if task.compare == "value":
        return a, f"{name} {_fmt(a)}"
    if task.compare == "ratio":
        b = m(get(start_frames, task.model, "start"), task.region)  # type: ignore[arg-type]
        label = f"{name} {_fmt(a)} = {{x}}× the start ({_fmt(b)})"
    else:
        b = m(get(frames, task.model_b, "rendered"), task.region_b)  # type: ignore[arg-type]
        other = [x for x, same in ((task.region_b, task.region_b == task.region),
                                   (task.model_b, task.model_b == task.model)) if not same]
        label = f"{name} {_fmt(a)} = {{x}}× that of {', '.join(str(o) for o in other)} ({_fmt(b)})"
    if math.isnan(b):
        raise _Missing("nothing to compare with: no object pixels there")
    x = _ratio(a, b, f"{name} is 0 in both")
    return x, label.format(x=_fmt(x))


def _nothing_there(task: Task) -> str:
    """Why a measure is NaN: no object pixels in the region, or no highlight (E_s = 0) there."""
    where = REGIONS[task.region]
    if task.measure in HIGHLIGHT_MEASURES:
        return f"no highlight in {where} (E_s = 0 there)"
    return f"no object pixels in {where}"


def _ratio(a: float, b: float, both_zero: str) -> float:
    """a/b, infinite for b = 0 < a; 0/0 cannot be measured (``both_zero`` says so)."""
    if b == 0:
        if a == 0:
            raise _Missing(f"{both_zero}: the ratio is undefined")
        return math.inf
    return a / b


def evaluate_task(task: Task, scene: Scene, frames: Frames | None = None,
                  start_frames: Frames | None = None, render: Render | None = None,
                  start: Scene | None = None) -> TaskStatus:
    """Check one task against ``scene`` (and its frames, for image tasks; ``render`` makes the
    frames of the changed scenes a ``compare = "toggle"`` task measures).  ``start``: the step's
    start, which the fields the task keeps (``task.keep``) must still match; a change there leaves
    the task open with a message ("keep I of light 1 at 1 (now 5)")."""
    if task.keep and start is not None:
        broken = kept_fields(task.keep, scene, start)
        if broken:
            return TaskStatus(task, False, None, "; ".join(broken))
    try:
        if task.needs_variants:
            x, what = _toggle_value(task, scene, render)
        elif task.kind == "state":
            x = state_value(scene, task.field)  # type: ignore[arg-type]
            what = f"{task.field} = {_fmt(x)}"
        elif task.kind == "plan":
            x = plan_value(scene, task.field, task.model)  # type: ignore[arg-type]
            what = f"plan: {task.field} = {_fmt(x)}"
        else:
            x, what = _image_value(task, frames, start_frames)
    except _Missing as exc:
        error = str(exc) if str(exc).startswith("needs ") else None
        return TaskStatus(task, False, None, f"{exc} — needs {_need(task)}", error=error)
    done = compare(x, task.op, task.value, task.tolerance)
    return TaskStatus(task, done, x, f"{what} — {'done' if done else 'needs ' + _need(task)}")


def tasks_of(lesson_or_step: Lesson | Step | Task | Sequence[Task]) -> tuple[Task, ...]:
    """The tasks of a lesson (all steps), a step, one task, or a list of tasks."""
    if isinstance(lesson_or_step, Lesson):
        return lesson_or_step.tasks
    if isinstance(lesson_or_step, Step):
        return lesson_or_step.tasks
    if isinstance(lesson_or_step, Task):
        return (lesson_or_step,)
    return tuple(lesson_or_step)


def evaluate_tasks(lesson_or_step: Lesson | Step | Task | Sequence[Task], scene: Scene,
                   frames: Frames | None = None, start_frames: Frames | None = None,
                   render: Render | None = None, start: Scene | None = None) -> list[TaskStatus]:
    """Check the tasks of a step (or lesson) against ``scene``.

    ``frames``: dict model → :class:`explorer.renderer.render.Frame` rendered from ``scene`` — only image
    tasks need them (``task.needs_frames``, ``task.models``); ``start_frames``: the same, rendered
    from the step's start scene ``step.scene`` — only ``compare = "ratio"`` tasks need them;
    ``render``: scene → frames, for ``compare = "toggle"`` tasks, which render the state twice;
    ``start``: the step's start scene, for the fields tasks keep (``task.keep``).
    Render both the same size (small is fine: 128²).  A task whose frames are missing stays open
    with :attr:`TaskStatus.error` set.  :class:`explorer.lessons.checker.TaskChecker` does the
    rendering for you.
    """
    return [evaluate_task(t, scene, frames, start_frames, render, start) for t in tasks_of(lesson_or_step)]
