"""Task tables as the lesson files write them: the registry of kinds, ops, fields, and the checks.

:func:`parse_task` turns one TOML table into a :class:`~explorer.lessons.model.Task`, or raises
:class:`TaskSpecError` naming the key at fault and listing what is allowed.  The registries:

- :data:`STATE_FIELDS` — the scene's fields by path (``material.ks``, ``lights[0].position[2]``),
  plus the derived ones in :data:`DERIVED` (``material.ka+kd+ks`` …);
- :data:`PLAN_FIELDS` — the fields of :class:`explorer.core.plan.ShadingPlan` (``halfway_constant`` …);
- :data:`OPS`, :data:`COMPARES`, and the measures and regions of :mod:`explorer.lessons.measures`.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from ..core.scene import BUILTIN_MESHES, DISPLAYS, MODELS, SHADINGS, VIEWERS
from .keep import LIGHT_TABLE, TABLES
from .measures import MEASURES, REGIONS, TERM_MEASURES
from .model import Task

KINDS: tuple[str, ...] = ("state", "plan", "image")
OPS: tuple[str, ...] = ("==", "!=", "<", "<=", ">", ">=", "within")
COMPARES: tuple[str, ...] = ("value", "ratio", "relative_to", "toggle")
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
                 "normalized": "bool", "brdf_cos": "bool", "ka+kd+ks": "number", "kd+ks": "number"},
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
    "lights[i].f_att": "1/(c_1 + c_2·d + c_3·d²) at that distance (1 for directional lights)",
    "lights[i].l_dot_v": "l·v at the focal point (−1: light exactly opposite the viewer)",
}
PLAN_FIELDS: dict[str, Any] = {
    "model": ("text", MODELS), "viewer": ("text", VIEWERS), "ambient": "bool", "specular": "bool",
    "fresnel": "bool", "halfway_constant": "bool", "active_lights": "number",
    "normalization": "number", "brdf_cos": "bool",
    "lights[]": {"kind": ("text", ("point", "directional")), "active": "bool",
                 "skipped_because": ("text", None), "diffuse": "bool", "specular": "bool",
                 "attenuation": ("text", ("none", "constant", "distance")),
                 "light_vector": ("text", ("constant", "per point")),
                 "halfway": ("text", ("none", "constant", "per point")), "scale": "number"},
}

_COMMON_KEYS = ("text", "kind", "solution", "hint", "keep", "allow")
_KEYS = {"state": ("field", "op", "value", "tolerance"),
         "plan": ("field", "op", "value", "tolerance", "model"),
         "image": ("measure", "region", "threshold", "compare", "to", "region_b", "model_b", "model",
                   "on", "off", "op", "value", "tolerance", "light")}
_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_+]*)(?:\[(\d+)\])?")   # fullmatch, not "$" ("ks\n")


def field_segment(part: str) -> re.Match[str] | None:
    """One segment of a field path: ``name`` or ``name[index]``."""
    return _SEGMENT.fullmatch(part)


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
        m = _SEGMENT.fullmatch(part)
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
    kw: dict[str, Any] = {"id": task_id, "kind": kind, **_common(data)}
    if kind in ("state", "plan"):
        kw.update(_field_check(data, kind, default_model))
    else:
        kw.update(_image_check(data, default_model))
    if kw["op"] == "within":
        if "tolerance" not in data:
            raise TaskSpecError("tolerance", "op = \"within\" needs tolerance = ... "
                                             "(done when |x − value| ≤ tolerance)")
        kw["tolerance"] = _number(data, "tolerance", low=0.0)
    elif "tolerance" in data:
        raise TaskSpecError("tolerance", "only op = \"within\" uses a tolerance")
    return Task(**kw)


def _common(data: dict[str, Any]) -> dict[str, Any]:
    """What every task has: the student's text, the solution (a scene change), a hint."""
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
    return {"text": text.strip(), "solution": solution, "hint": hint.strip(),
            "keep": _keep(data.get("keep", [])), "allow": _allow(data.get("allow", {}))}


def _keep(keep: Any) -> tuple[str, ...]:
    """``keep``: a list of field paths or tables that must stay as the step started."""
    if not isinstance(keep, list):
        raise TaskSpecError("keep", f"must be a list of fields, e.g. [\"lights\", \"material.ka\"], "
                                    f"got {keep!r}")
    try:
        return tuple(check_keep_path(path) for path in keep)
    except ValueError as exc:
        raise TaskSpecError("keep", str(exc)) from None


def check_keep_path(path: Any) -> str:
    """``path`` if ``keep`` may name it (a state field or one of :data:`~.keep.TABLES`, or
    ``lights[i]``); ValueError saying what is allowed otherwise.

    >>> check_keep_path("lights"), check_keep_path("lights[0].intensity")
    ('lights', 'lights[0].intensity')
    """
    if isinstance(path, str) and (path in TABLES or LIGHT_TABLE.fullmatch(path)):
        return path
    try:
        field_type(STATE_FIELDS, path)
    except ValueError as exc:
        raise ValueError(f"{exc}; or one of the tables {', '.join(TABLES)}, lights[i]") from None
    return path


def _allow(allow: Any) -> dict[str, str]:
    """``allow``: battery moves that answer the task, each with the reason why."""
    from .battery import MOVES

    if not isinstance(allow, dict):
        raise TaskSpecError("allow", f"must be a table move = \"reason\", got {allow!r}")
    for move, why in allow.items():
        if move not in MOVES:
            raise TaskSpecError("allow", f"unknown move {move!r}{_close(move, list(MOVES))}; "
                                         f"allowed: {_allowed(list(MOVES))}")
        if not isinstance(why, str) or not why.strip():
            raise TaskSpecError("allow", f"{move!r} needs its reason as text, got {why!r}")
    return dict(allow)


def _field_check(data: dict[str, Any], kind: str, default_model: str) -> dict[str, Any]:
    """A state or plan task: the field, the comparison and the value (and a plan's model)."""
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
    kw: dict[str, Any] = {"field": data["field"], "op": op, "value": data["value"]}
    if kind == "plan":
        kw["model"] = _choice(data, "model", MODELS, default_model)
    return kw


def _image_check(data: dict[str, Any], default_model: str) -> dict[str, Any]:
    """An image task: the measure, its region and model, and how it is compared."""
    kw: dict[str, Any] = {"measure": _choice(data, "measure", tuple(MEASURES)),
                          "region": _choice(data, "region", tuple(REGIONS), "all"),
                          "model": _choice(data, "model", MODELS, default_model)}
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
    kw.update(_toggle(data, compare))
    if "light" in data:
        if kw["measure"] not in TERM_MEASURES:
            raise TaskSpecError("light", f"only the term measures ({', '.join(TERM_MEASURES)}) "
                                         "measure one light")
        index = data["light"]
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < 64:
            raise TaskSpecError("light", f"must be a light number from 0, got {index!r}")
        kw["light"] = index
    if compare == "relative_to":
        if "region_b" not in data and "model_b" not in data:
            raise TaskSpecError("compare", "compare = \"relative_to\" needs region_b (another region) "
                                           "or model_b (another model), or both")
        kw["region_b"] = _choice(data, "region_b", tuple(REGIONS), kw["region"])
        kw["model_b"] = _choice(data, "model_b", MODELS, kw["model"])
    kw["op"] = _choice(data, "op", OPS, "within" if compare == "relative_to" else None)
    if "value" in data:
        kw["value"] = _number(data, "value")
    elif compare == "relative_to":
        kw["value"] = 1.0
    else:
        raise TaskSpecError("value", "missing; the number to compare the measure with")
    return kw


def _toggle(data: dict[str, Any], compare: str) -> dict[str, Any]:
    """``on`` and ``off`` of a toggle comparison (both required there, refused elsewhere)."""
    kw: dict[str, Any] = {}
    for key in ("on", "off"):
        if key in data and compare != "toggle":
            raise TaskSpecError(key, "only compare = \"toggle\" uses on and off")
        if compare == "toggle":
            if key not in data:
                raise TaskSpecError(key, "missing; compare = \"toggle\" divides the measure with the "
                                         "change 'on' by the measure with the change 'off', e.g. "
                                         "on = {material = {fresnel = true}}, "
                                         "off = {material = {fresnel = false}}")
            if not isinstance(data[key], dict) or not data[key]:
                raise TaskSpecError(key, f"must be a table of scene changes, e.g. "
                                         f"{{material = {{fresnel = true}}}}, got {data[key]!r}")
            kw[key] = data[key]
    return kw
