"""Tasks: declarative checks on the scene, on its shading plan, or on rendered values.

A task in a lesson file is a TOML table, never code::

    {kind = "state", field = "material.ks", op = "==", value = 0.0}
    {kind = "state", field = "material.ka+kd+ks", op = "within", value = 1.0, tolerance = 0.01}
    {kind = "plan",  field = "halfway_constant", model = "blinn-phong", value = true}
    {kind = "image", measure = "highlight_radius", compare = "ratio", to = "start", op = "<=", value = 0.5}
    {kind = "image", measure = "mean_brightness", region = "left_half",
     compare = "relative_to", region_b = "right_half", tolerance = 0.05}

(each also has ``text`` for the student and a ``solution``).  Everything is checked when the
lesson loads (:func:`parse_task`): an unknown kind, field, op, measure or region, or a value of
the wrong type, is an error naming the key and listing what is allowed.

:func:`evaluate_tasks` checks tasks against a scene (and, for image tasks, frames rendered from
it): it never raises for a state the student can reach — a missing light or an empty region just
leaves the task open, with the reason in :attr:`TaskStatus.detail`.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..lights import DirectionalLight
from ..plan import plan as make_plan
from ..scene import BUILTIN_MESHES, DISPLAYS, MODELS, SHADINGS, VIEWERS, Scene
from ..shading import attenuation
from .measures import MEASURES, REGIONS, measure
from .model import Lesson, Step, Task, TaskStatus

KINDS: tuple[str, ...] = ("state", "plan", "image")
OPS: tuple[str, ...] = ("==", "!=", "<", "<=", ">", ">=", "within")
COMPARES: tuple[str, ...] = ("value", "ratio", "relative_to")
HIGHLIGHT_MEASURES = ("highlight_area", "highlight_radius")

# field type: "number" | "bool" | "vector" | "list" | ("text", choices or None)
_LIGHT_STATE: dict[str, Any] = {
    "kind": ("text", ("point", "directional")), "position": "vector", "direction": "vector",
    "color": "vector", "intensity": "number", "attenuation": "vector", "enabled": "bool",
    "distance": "number", "f_att": "number", "l_dot_v": "number"}
STATE_FIELDS: dict[str, Any] = {
    "viewer": ("text", VIEWERS), "light_count": "number", "enabled_lights": "number",
    "mesh": {"name": ("text", (*BUILTIN_MESHES, "file")), "resolution": "number", "path": ("text", None)},
    "material": {"color": "vector", "ka": "number", "kd": "number", "ks": "number",
                 "shininess": "number", "specular_color": "vector", "fresnel": "bool",
                 "ka+kd+ks": "number", "kd+ks": "number"},
    "ambient": {"color": "vector", "intensity": "number"},
    "camera": {"position": "vector", "focal_point": "vector", "view_up": "vector",
               "view_angle": "number", "parallel_projection": "bool", "parallel_scale": "number"},
    "view": {"shading": ("text", SHADINGS), "models": "list", "size": "vector",
             "display": ("text", DISPLAYS), "blinn_exponent": ("text", ("same", "matched"))},
    "lights[]": _LIGHT_STATE,
}
#: Derived state fields, in the lecture's terms (everything else is a field of the scene file).
DERIVED = {
    "material.ka+kd+ks": "k_a + k_d + k_s (the consistency rule)",
    "material.kd+ks": "k_d + k_s (kept constant for HDR)",
    "light_count": "number of lights", "enabled_lights": "number of lights switched on",
    "lights[i].distance": "d from the light to the camera's focal point (point lights; ∞ else)",
    "lights[i].f_att": "1/(c1 + c2·d + c3·d²) at that distance (1 for directional lights)",
    "lights[i].l_dot_v": "l·v at the focal point (−1: light exactly opposite the viewer)",
}
PLAN_FIELDS: dict[str, Any] = {
    "model": ("text", MODELS), "viewer": ("text", VIEWERS), "ambient": "bool", "specular": "bool",
    "fresnel": "bool", "halfway_constant": "bool", "active_lights": "number",
    "lights[]": {"kind": ("text", ("point", "directional")), "active": "bool",
                 "skipped_because": ("text", None), "diffuse": "bool", "specular": "bool",
                 "attenuation": ("text", ("none", "constant", "distance")),
                 "light_vector": ("text", ("constant", "per point")),
                 "halfway": ("text", ("none", "constant", "per point")), "scale": "number"},
}

_COMMON_KEYS = ("text", "kind", "solution", "hint")
_KEYS = {"state": ("field", "op", "value", "tolerance"),
         "plan": ("field", "op", "value", "tolerance", "model"),
         "image": ("measure", "region", "threshold", "compare", "to", "region_b", "model_b", "model",
                   "op", "value", "tolerance")}
_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_+]*)(?:\[(\d+)\])?$")


class TaskSpecError(ValueError):
    """A mistake in one task table: ``key`` is the key at fault (``op``, ``field`` …)."""

    def __init__(self, key: str | None, reason: str) -> None:
        self.key, self.reason = key, reason
        super().__init__(f"{key}: {reason}" if key else reason)


# ---------------------------------------------------------------------------------- parsing

def _allowed(values: Sequence[str]) -> str:
    return ", ".join(repr(v) for v in values)


def _close(value: Any, allowed: Sequence[str]) -> str:
    if isinstance(value, str):
        m = difflib.get_close_matches(value, list(allowed), n=1, cutoff=0.6)
        if m:
            return f" (did you mean {m[0]!r}?)"
    return ""


def _choice(data: Mapping[str, Any], key: str, allowed: Sequence[str], default: Any = None) -> Any:
    value = data.get(key, default)
    if value is None:
        raise TaskSpecError(key, f"missing; allowed: {_allowed(allowed)}")
    if not isinstance(value, str) or value not in allowed:
        raise TaskSpecError(key, f"unknown {key} {value!r}{_close(value, allowed)}; "
                                 f"allowed: {_allowed(allowed)}")
    return value


def field_type(schema: Mapping[str, Any], path: str) -> Any:
    """The type of a dotted field path (``lights[0].position[2]``) in ``schema``; ValueError if none.

    >>> field_type(STATE_FIELDS, "material.ks"), field_type(STATE_FIELDS, "lights[1].position[2]")
    ('number', 'number')
    """
    if not isinstance(path, str) or not path:
        raise ValueError(f"must be a field name such as 'material.ks', got {path!r}")
    node: Any = schema
    parts = path.split(".")
    for i, part in enumerate(parts):
        m = _SEGMENT.match(part)
        if not m or not isinstance(node, dict):
            raise ValueError(f"{path!r} is not a field{_where_text(schema, parts[:i])}")
        name, index = m.group(1), m.group(2)
        if name == "lights" and "lights[]" in node:
            if index is None:
                raise ValueError(f"{path!r}: say which light, e.g. 'lights[0]' (numbered from 0); "
                                 "for how many lights there are use 'light_count' or 'enabled_lights'")
            node = node["lights[]"]
            continue
        if name not in node:
            names = [k.replace("[]", "[i]") for k in node]
            raise ValueError(f"{path!r}: unknown field {name!r}{_close(name, names)}; "
                             f"allowed here: {', '.join(names)}")
        node = node[name]
        if index is not None:
            if node != "vector":
                raise ValueError(f"{path!r}: {name!r} is not a vector; [{index}] is not allowed")
            node = "number"
    if isinstance(node, dict):
        raise ValueError(f"{path!r} is a table; name one of its fields: "
                         f"{', '.join(k.replace('[]', '[i]') for k in node)}")
    return node


def _where_text(schema: Mapping[str, Any], parts: list[str]) -> str:
    return f" (after {'.'.join(parts)!r})" if parts else ""


def _number(data: Mapping[str, Any], key: str, *, low: float | None = None,
            high: float | None = None) -> float:
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or (low is not None and value < low) or (high is not None and value > high):
        rng = "" if low is None else f" in [{low:g}, {'∞' if high is None else f'{high:g}'}]"
        raise TaskSpecError(key, f"must be a number{rng}, got {value!r}")
    return float(value)


def _check_value(kind_of_field: Any, op: str, value: Any, field: str) -> None:
    """Does ``value`` fit the field's type, and does ``op`` make sense for it?"""
    if isinstance(kind_of_field, tuple):
        ftype, choices = "text", kind_of_field[1]
    else:
        ftype, choices = kind_of_field, None
    ordering = op not in ("==", "!=")
    if ftype == "number":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise TaskSpecError("value", f"{field} is a number; value must be a number, got {value!r}")
        return
    if ordering and not (ftype == "vector" and op == "within"):
        raise TaskSpecError("op", f"{field} is {'a ' + ftype if ftype != 'text' else 'text'}; "
                                  f"op must be '==' or '!=', got {op!r}")
    if ftype == "bool" and not isinstance(value, bool):
        raise TaskSpecError("value", f"{field} is true or false; value must be true or false, got {value!r}")
    if ftype == "text":
        if not isinstance(value, str):
            raise TaskSpecError("value", f"{field} is text; value must be a string, got {value!r}")
        if choices is not None and value not in choices:
            raise TaskSpecError("value", f"{field} is one of {_allowed(choices)}, got {value!r}"
                                         + _close(value, choices))
    if ftype == "vector" and (not isinstance(value, list) or not value or any(
            isinstance(x, bool) or not isinstance(x, (int, float)) for x in value)):
        raise TaskSpecError("value", f"{field} is a vector; value must be a list of numbers, got {value!r}")
    if ftype == "list" and (not isinstance(value, list) or any(v not in MODELS for v in value)):
        raise TaskSpecError("value", f"{field} is a list of models ({_allowed(MODELS)}), got {value!r}")


def parse_task(data: Any, task_id: str, default_model: str) -> Task:
    """Check one task table and build the :class:`Task`; TaskSpecError names the key at fault."""
    if not isinstance(data, dict):
        raise TaskSpecError(None, f"must be a table ([[steps.tasks]] or {{kind = ...}}), got {data!r}")
    kind = _choice(data, "kind", KINDS)
    allowed = (*_COMMON_KEYS, *_KEYS[kind])
    for key in data:
        if key not in allowed:
            raise TaskSpecError(key, f"unknown key for a {kind} task{_close(key, allowed)}; "
                                     f"allowed: {', '.join(allowed)}")
    text = data.get("text")
    if not isinstance(text, str) or not text.strip():
        raise TaskSpecError("text", "missing; every task needs text = \"...\" telling the student what to do")
    solution = data.get("solution")
    if not isinstance(solution, dict):
        raise TaskSpecError("solution", "missing; every task needs solution = {...}: the scene change "
                                        "that completes it (e.g. {material = {ks = 0.0}})"
                            if solution is None else f"must be a table, got {solution!r}")
    hint = data.get("hint", "")
    if not isinstance(hint, str):
        raise TaskSpecError("hint", f"must be a string, got {hint!r}")
    kw: dict[str, Any] = {"id": task_id, "text": text.strip(), "kind": kind, "solution": solution,
                          "hint": hint.strip()}
    if kind in ("state", "plan"):
        if "field" not in data:
            raise TaskSpecError("field", "missing; name what to check, e.g. field = \"material.ks\"")
        try:
            ftype = field_type(STATE_FIELDS if kind == "state" else PLAN_FIELDS, data["field"])
        except ValueError as exc:
            raise TaskSpecError("field", str(exc)) from None
        op = _choice(data, "op", OPS, "==")
        if "value" not in data:
            raise TaskSpecError("value", "missing; the value to compare the field with")
        _check_value(ftype, op, data["value"], data["field"])
        kw.update(field=data["field"], op=op, value=data["value"])
        if kind == "plan":
            kw["model"] = _choice(data, "model", MODELS, default_model)
    else:
        kw["measure"] = _choice(data, "measure", tuple(MEASURES))
        kw["region"] = _choice(data, "region", tuple(REGIONS), "all")
        kw["model"] = _choice(data, "model", MODELS, default_model)
        compare = kw["compare"] = _choice(data, "compare", COMPARES, "value")
        if "threshold" in data:
            if kw["measure"] not in HIGHLIGHT_MEASURES:
                raise TaskSpecError("threshold", f"only {' and '.join(HIGHLIGHT_MEASURES)} use a threshold")
            kw["threshold"] = _number(data, "threshold", low=0.0, high=1.0)
        if "to" in data:
            if compare != "ratio":
                raise TaskSpecError("to", "only compare = \"ratio\" compares to something (to = \"start\")")
            _choice(data, "to", ("start",))
        for key in ("region_b", "model_b"):
            if key in data and compare != "relative_to":
                raise TaskSpecError(key, "only compare = \"relative_to\" uses region_b and model_b")
        if compare == "relative_to":
            if "region_b" not in data and "model_b" not in data:
                raise TaskSpecError("compare", "compare = \"relative_to\" needs region_b (another region) "
                                               "or model_b (another model), or both")
            kw["region_b"] = _choice(data, "region_b", tuple(REGIONS), kw["region"])
            kw["model_b"] = _choice(data, "model_b", MODELS, kw["model"])
        default_op = "within" if compare == "relative_to" else None
        kw["op"] = _choice(data, "op", OPS, default_op)
        if "value" in data:
            kw["value"] = _number(data, "value")
        elif compare == "relative_to":
            kw["value"] = 1.0
        else:
            raise TaskSpecError("value", "missing; the number to compare the measure with")
    if kw["op"] == "within":
        if "tolerance" not in data:
            raise TaskSpecError("tolerance", "op = \"within\" needs tolerance = ... "
                                             "(done when |x − value| ≤ tolerance)")
        kw["tolerance"] = _number(data, "tolerance", low=0.0)
    elif "tolerance" in data:
        raise TaskSpecError("tolerance", "only op = \"within\" uses a tolerance")
    return Task(**kw)


# ---------------------------------------------------------------------------------- reading values

class _Missing(Exception):
    """The field does not exist in this state (e.g. light 3 of a scene with two lights)."""


def _walk(obj: Any, path: str, derived: Any) -> Any:
    for part in path.split("."):
        m = _SEGMENT.match(part)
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
    """The :class:`~explorer.plan.ShadingPlan` for ``scene`` and ``model`` (the material the
    renderer uses: with ``blinn_exponent = "matched"`` Blinn-Phong gets the matched h)."""
    material = scene.material
    if model == "blinn-phong" and scene.view.blinn_exponent == "matched":
        from ..shading import matched_blinn_exponent
        material = material.with_(shininess=matched_blinn_exponent(material.shininess))
    return make_plan(material, scene.lights, ambient=scene.ambient, model=model, **scene.view_kwargs())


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
    """The check in short symbols (for lists and logs)."""
    if task.kind == "state":
        return f"{task.field} {_need(task)}"
    if task.kind == "plan":
        return f"plan ({task.model}): {task.field} {_need(task)}"
    left = f"{task.measure} [{task.region}, {task.model}]"
    if task.compare == "ratio":
        left += " / (same at the step's start)"
    elif task.compare == "relative_to":
        left += f" / {task.measure} [{task.region_b}, {task.model_b}]"
    return f"{left} {_need(task)}"


# ---------------------------------------------------------------------------------- evaluating

Frames = Mapping[str, Any]


def _image_value(task: Task, frames: Frames | None, start_frames: Frames | None) -> tuple[Any, str]:
    """(x, what x is) for an image task; raises _Missing with the reason if it cannot be measured."""
    def get(source: Frames | None, model: str, what: str) -> Any:
        if source is None or model not in source:
            raise _Missing(f"needs {what} frames of {model}")
        return source[model]

    def m(frame: Any, region: str) -> float:
        return measure(frame, task.measure, region, task.threshold)  # type: ignore[arg-type]

    a = m(get(frames, task.model, "rendered"), task.region)  # type: ignore[arg-type]
    name = task.measure.replace("_", " ")  # type: ignore[union-attr]
    if math.isnan(a):
        raise _Missing(f"no object pixels in {REGIONS[task.region]}")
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
    if b == 0:
        if a == 0:
            raise _Missing(f"{name} is 0 in both: the ratio is undefined")
        x = math.inf
    else:
        x = a / b
    return x, label.format(x=_fmt(x))


def evaluate_task(task: Task, scene: Scene, frames: Frames | None = None,
                  start_frames: Frames | None = None) -> TaskStatus:
    """Check one task against ``scene`` (and its frames, for image tasks)."""
    try:
        if task.kind == "state":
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
                   frames: Frames | None = None, start_frames: Frames | None = None) -> list[TaskStatus]:
    """Check the tasks of a step (or lesson) against ``scene``.

    ``frames``: dict model → :class:`explorer.render.Frame` rendered from ``scene`` — only image
    tasks need them (``task.needs_frames``, ``task.models``); ``start_frames``: the same, rendered
    from the step's start scene ``step.scene`` — only ``compare = "ratio"`` tasks need them.
    Render both the same size (small is fine: 128²).  A task whose frames are missing stays open
    with :attr:`TaskStatus.error` set.  :class:`explorer.lessons.checker.TaskChecker` does the
    rendering for you.
    """
    return [evaluate_task(t, scene, frames, start_frames) for t in tasks_of(lesson_or_step)]
