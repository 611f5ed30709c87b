"""Writing scene files: a :class:`~explorer.core.scene.Scene` as TOML text, every field commented.

:func:`scene_to_string` (importable from :mod:`explorer.io.scenefile` too, which documents the
format and reads it back) writes every field with a comment for people, or with ``compact=True`` only
the fields that differ from their defaults (what a link carries).  Floats are written with
``repr``, so a scene read back is equal to the one written.

Why not tomli-w (the usual TOML writer): it writes no comments -- ``tomli_w.dumps`` has no way to
attach one, its only options are ``multiline_strings`` and ``indent`` (1.2.0) -- and the comments
are this format's documentation for the teacher who edits a scene file; and it sets every array one
number per line, so the default scene becomes 65 lines without a single comment instead of the 36
commented lines here (measured on ``Scene()``).  What is written by hand is only TOML's values
(bool, int, float through ``repr``, basic strings with their escapes, arrays); ``tomllib`` reads them
back and tests/io/test_scenefile.py checks that every scene round-trips exactly.
"""

from __future__ import annotations

from dataclasses import MISSING, fields
from typing import Any

from ..core.scene import DISPLAYS, MeshSpec, Scene
from .sceneformat import FORMAT_VERSION, TABLES, SceneFileError

_NOTES = {  # the comment written after each field by scene_to_string
    "viewer": '"local": v points to the camera; "infinite": v = -view direction',
    "mesh.path": "a relative path is relative to this file's folder",
    "material.color": "C_d diffuse colour, RGB in [0, 1]",
    "material.ka": "k_a ambient coefficient, 0 ... 1", "material.kd": "k_d diffuse coefficient, 0 ... 1",
    "material.ks": "k_s specular coefficient, 0 ... 1",
    "material.shininess": "h specular exponent >= 0 (lecture: 5 ... 500)",
    "material.specular_color": "C_s highlight colour, RGB in [0, 1]",
    "material.fresnel": "true: Schlick's W(a) instead of the constant k_s",
    "material.normalized": "true: lobe x N(h), (h+2)/2 Phong, (h+8)/8 Blinn",
    "material.brdf_cos": "true: E_s x cos(a); with fresnel E_d x (1 - W(a))",
    "ambient.intensity": "I_a = intensity * color", "camera.view_angle": "vertical field of view, degrees",
    "view.shading": '"flat" | "vertex" (Gouraud) | "pixel" (Phong shading)',
    "view.size": "[width, height] of each image", "view.display": " | ".join(f'"{d}"' for d in DISPLAYS),
    "view.blinn_exponent": '"same" h for Blinn-Phong | "matched" to Phong\'s highlight',
    "point.attenuation": "(c1, c2, c3): divide by c1 + c2*d + c3*d^2",
    "directional.direction": "the way the light travels (l = -direction)",
}
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def scene_to_string(scene: Scene, *, compact: bool = False) -> str:
    """The scene as TOML text (every field, with a comment); ``compact`` leaves out defaults.

    >>> print(scene_to_string(Scene(viewer="infinite"), compact=True))
    version = 1
    viewer = "infinite"
    <BLANKLINE>
    """
    if not isinstance(scene, Scene):
        raise _error(None, f"expected an explorer.Scene, got {_type_name(scene)}")
    if not isinstance(scene.mesh, MeshSpec):
        raise _error("mesh", "a scene with an in-memory mesh cannot be saved; use a built-in name or "
                             "a file path (MeshSpec)")
    out = [] if compact else ["# Lighting Explorer scene (TOML); every field and its default is "
                              "documented in explorer/io/scenefile.py"]
    out.append(f"version = {FORMAT_VERSION}")
    _put(out, "viewer", scene.viewer, "local", compact, "viewer")
    for name in TABLES:
        _put_table(out, f"[{name}]", getattr(scene, name), compact, name)
    for light in scene.lights:
        _put_table(out, "[[lights]]", light, compact, light.kind)
    return "\n".join(out) + "\n"


def _put_table(out: list[str], header: str, obj: Any, compact: bool, note: str) -> None:
    rows: list[str] = [] if header != "[[lights]]" else [f"kind = {_value(obj.kind)}"]
    for f in fields(obj):
        value = getattr(obj, f.name)
        if f.name == "kind" or value is None or (obj.__class__ is MeshSpec and f.name == "name"
                                                 and obj.path is not None):
            continue
        default = f.default_factory() if f.default_factory is not MISSING else f.default
        _put(rows, f.name, value, default, compact, f"{note}.{f.name}")
    if rows or not compact:
        out.extend(["", header, *rows])


def _put(out: list[str], key: str, value: Any, default: Any, compact: bool, note: str) -> None:
    if compact and value == default:
        return
    line = f"{key} = {_value(value)}"
    if not compact and note in _NOTES:
        line = f"{line:<33} # {_NOTES[note]}"
    out.append(line)


def _value(value: Any) -> str:
    """One TOML value: bool, int, float (repr: round-trips exactly), string or array."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return _string(value)
    return "[" + ", ".join(_value(v) for v in value) + "]"


def _string(text: str) -> str:
    """A TOML basic string: quotes, backslashes and unprintable characters escaped."""
    parts = []
    for ch in text:
        if ch in _ESCAPES:
            parts.append(_ESCAPES[ch])
        elif 0xD800 <= ord(ch) <= 0xDFFF:
            raise _error(None, f"cannot store {text!r}: it holds a lone surrogate (not a Unicode "
                               "character)")
        elif not ch.isprintable():
            parts.append(f"\\u{ord(ch):04X}" if ord(ch) <= 0xFFFF else f"\\U{ord(ch):08X}")
        else:
            parts.append(ch)
    return '"' + "".join(parts) + '"'


def _error(field: str | None, reason: str) -> SceneFileError:
    return SceneFileError("<scene>", field, reason)


def _type_name(value: Any) -> str:
    """``"a BytesIO"`` -- never a repr with a memory address."""
    return f"a {type(value).__qualname__}" if value is not None else "None"
