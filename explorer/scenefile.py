"""Scene files: a whole :class:`~explorer.scene.Scene` as human-editable TOML, text or a link.

``load_scene(path)`` / ``save_scene(scene, path)`` read and write files; ``scene_to_string`` /
``scene_from_string`` do the same with text (the payload of a PNG text chunk), and
``scene_to_url_param`` / ``scene_from_url_param`` pack that text into a short link
(zlib + URL-safe base64).  Saving and loading round-trip exactly.

Reading only parses TOML (:mod:`tomllib`): nothing in a file is executed.  Every mistake is one
:class:`SceneFileError` naming the file, the field (``lights[1].attenuation``) and what is
allowed.  An unknown field is an error (with the closest valid name: typos must not pass
silently); a missing field takes its default.  Every field with its default -- an empty file
is this scene without the two lights (``lights`` defaults to none: ambient light only)::

    version = 1                       # scene file format
    viewer = "local"                  # "local": v points to the camera; "infinite": v = -view direction

    [mesh]                            # a built-in mesh by name (centred at the origin) ...
    name = "sphere"                   # sphere icosphere torus plane cube cylinder airplane nut ant hills
    # resolution = 64                 # optional; omitted: the built-in mesh's own default
    # path = "bunny.stl"              # ... or a mesh file instead of a name (STL PLY OBJ VTK VTP ...);
                                      # a relative path is relative to the scene file's folder

    [material]
    color = [0.8, 0.4, 0.2]           # C_d diffuse colour, RGB in [0, 1]
    ka = 0.1                          # k_a ambient coefficient, 0 ... 1
    kd = 0.6                          # k_d diffuse coefficient, 0 ... 1
    ks = 0.3                          # k_s specular coefficient, 0 ... 1
    shininess = 50.0                  # h specular exponent >= 0 (lecture: 5 ... 500)
    specular_color = [1.0, 1.0, 1.0]  # C_s highlight colour, RGB in [0, 1]
    fresnel = false                   # true: Schlick's W(a) instead of the constant k_s

    [ambient]
    color = [1.0, 1.0, 1.0]           # ambient light colour, RGB in [0, 1]
    intensity = 1.0                   # I_a = intensity * color, >= 0

    [camera]
    position = [0.0, 0.0, 5.0]
    focal_point = [0.0, 0.0, 0.0]
    view_up = [0.0, 1.0, 0.0]
    view_angle = 30.0                 # vertical field of view in degrees, (0, 179]
    parallel_projection = false
    parallel_scale = 1.0              # half the visible height with parallel_projection, > 0

    [view]
    shading = "pixel"                 # "flat" | "vertex" (Gouraud) | "pixel" (Phong shading)
    models = ["phong", "blinn-phong"] # one or two reflection models, side by side
    size = [512, 512]                 # [width, height] of each image in pixels, 16 ... 4096
    display = "clamp"                 # "clamp" | "tonemap"
    blinn_exponent = "same"           # "same" h for Blinn-Phong | "matched" to Phong's highlight

    [[lights]]                        # one [[lights]] table per light, at most 8
    kind = "point"                    # required: "point" | "directional"
    position = [3.0, 3.0, 3.0]
    color = [1.0, 1.0, 1.0]           # RGB in [0, 1]; I = intensity * color
    intensity = 1.0                   # >= 0
    attenuation = [1.0, 0.0, 0.0]     # (c1, c2, c3): divide by c1 + c2*d + c3*d^2
    enabled = true

    [[lights]]
    kind = "directional"
    direction = [-1.0, -1.0, -1.0]    # the way the light travels (l = -direction)
    color = [1.0, 1.0, 1.0]
    intensity = 1.0
    enabled = true

Example scenes ship in ``explorer/scenes/`` (:func:`example_path`).
"""

from __future__ import annotations

import base64
import binascii
import difflib
import os
import re
import tempfile
import tomllib
import zlib
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

from .lights import MAX_LIGHTS, AmbientLight, DirectionalLight, PointLight
from .material import Material
from .scene import BUILTIN_MESHES, DISPLAYS, MODELS, SHADINGS, VIEWERS, Camera, MeshSpec, Scene, ViewOptions
from .validation import check_choice, check_vector

FORMAT_VERSION = 1
#: Largest scene file (and decompressed link) accepted; a real scene is a few kilobytes.
MAX_SCENE_BYTES = 1 << 20
#: Longest link parameter accepted by :func:`scene_from_url_param`.
MAX_URL_PARAM_CHARS = 64 * 1024
SCENES_DIR = Path(__file__).with_name("scenes")

_TABLES: dict[str, type] = {"mesh": MeshSpec, "material": Material, "ambient": AmbientLight,
                            "camera": Camera, "view": ViewOptions}
_LIGHT_KINDS: dict[str, type] = {"point": PointLight, "directional": DirectionalLight}
_TOP_KEYS = ("version", "viewer", "mesh", "material", "ambient", "camera", "view", "lights")
_CHOICES: dict[str, tuple[str, ...]] = {
    "mesh.name": BUILTIN_MESHES, "view.shading": SHADINGS, "view.display": DISPLAYS,
    "view.models": MODELS, "view.blinn_exponent": ("same", "matched"), "viewer": VIEWERS,
    "kind": tuple(_LIGHT_KINDS)}
_NOTES = {  # the comment written after each field by scene_to_string
    "viewer": '"local": v points to the camera; "infinite": v = -view direction',
    "mesh.path": "a relative path is relative to this file's folder",
    "material.color": "C_d diffuse colour, RGB in [0, 1]",
    "material.ka": "k_a ambient coefficient, 0 ... 1", "material.kd": "k_d diffuse coefficient, 0 ... 1",
    "material.ks": "k_s specular coefficient, 0 ... 1",
    "material.shininess": "h specular exponent >= 0 (lecture: 5 ... 500)",
    "material.specular_color": "C_s highlight colour, RGB in [0, 1]",
    "material.fresnel": "true: Schlick's W(a) instead of the constant k_s",
    "ambient.intensity": "I_a = intensity * color", "camera.view_angle": "vertical field of view, degrees",
    "view.shading": '"flat" | "vertex" (Gouraud) | "pixel" (Phong shading)',
    "view.size": "[width, height] of each image", "view.display": '"clamp" | "tonemap"',
    "view.blinn_exponent": '"same" h for Blinn-Phong | "matched" to Phong\'s highlight',
    "point.attenuation": "(c1, c2, c3): divide by c1 + c2*d + c3*d^2",
    "directional.direction": "the way the light travels (l = -direction)",
}
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


class SceneFileError(ValueError):
    """A scene file, text or link that cannot be read (or a scene that cannot be saved).

    ``source`` names the file (or ``"<string>"``, ``"<url>"``), ``field`` the dotted path of the
    field (``"lights[1].attenuation"``, None for the file as a whole), ``reason`` what is wrong
    and what is allowed; ``line``/``column`` are set for TOML syntax errors.
    """

    def __init__(self, source: str, field: str | None, reason: str, *, line: int | None = None,
                 column: int | None = None) -> None:
        self.source, self.field, self.reason, self.line, self.column = source, field, reason, line, column
        super().__init__(f"{source}: {field}: {reason}" if field else f"{source}: {reason}")


# ---------------------------------------------------------------------------------------- reading

def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read a scene file; a relative mesh path is taken relative to the file's folder.

    >>> load_scene(example_path("sphere")).mesh
    MeshSpec(name='sphere', resolution=64, path=None)
    """
    source = os.fspath(path)
    try:
        with open(source, "rb") as f:
            data = f.read(MAX_SCENE_BYTES + 1)
    except FileNotFoundError:
        raise SceneFileError(source, None, "file not found") from None
    except IsADirectoryError:
        raise SceneFileError(source, None, "is a folder, not a scene file") from None
    except OSError as exc:
        raise SceneFileError(source, None, f"cannot read the file ({exc.strerror or exc})") from None
    if len(data) > MAX_SCENE_BYTES:
        raise SceneFileError(source, None, f"file is larger than {MAX_SCENE_BYTES >> 20} MiB; "
                                           "a scene file is a few kilobytes of TOML text")
    if data.startswith(b"\x89PNG"):
        raise SceneFileError(source, None, "is a PNG image, not a TOML scene file (a PNG saved by the "
                                           "explorer carries its scene: `explorer render` reads it)")
    text = _decode(data, source)
    return scene_from_string(text, source=source, base_dir=os.path.dirname(os.path.abspath(source)))


def scene_from_string(text: str, source: str = "<string>", *,
                      base_dir: str | os.PathLike[str] | None = None) -> Scene:
    """Read a scene from TOML text; ``source`` names it in error messages.

    A relative mesh path stays as written unless ``base_dir`` is given (then it is resolved
    against that folder, as :func:`load_scene` does with the file's folder).

    >>> scene_from_string('viewer = "infinite"\\n[material]\\nks = 0.5').material.ks
    0.5
    >>> try:
    ...     scene_from_string('[material]\\nshinyness = 80', source="my.toml")
    ... except SceneFileError as exc:
    ...     print(exc)
    my.toml: material.shinyness: unknown field; did you mean 'shininess'? ([material] allows ...)
    """
    if not isinstance(text, str):
        raise SceneFileError(source, None, f"scene text must be a str, got {type(text).__name__}")
    if len(text) > MAX_SCENE_BYTES:
        raise SceneFileError(source, None, f"scene text is longer than {MAX_SCENE_BYTES} characters")
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+), column (\d+)", str(exc))
        raise SceneFileError(source, None, f"TOML syntax error: {exc}",
                             line=int(m[1]) if m else None, column=int(m[2]) if m else None) from None
    except RecursionError:
        raise SceneFileError(source, None, "TOML syntax error: arrays or tables nested too deeply") from None
    except ValueError as exc:    # e.g. an integer with more than 4300 digits
        raise SceneFileError(source, None, f"TOML value error: {_short(str(exc))}") from None
    return _Reader(source, base_dir).scene(data)


def _decode(data: bytes, source: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise SceneFileError(source, None, f"not UTF-8 text (byte 0x{data[exc.start]:02x} on line {line}); "
                                           "save the file as UTF-8") from None


class _Reader:
    """Turns the dict from tomllib into a Scene, naming the field of every mistake."""

    def __init__(self, source: str, base_dir: str | os.PathLike[str] | None) -> None:
        self.source = source
        self.base_dir = None if base_dir is None else os.fspath(base_dir)

    def error(self, field: str | None, reason: str) -> SceneFileError:
        return SceneFileError(self.source, field, reason)

    def scene(self, data: dict[str, Any]) -> Scene:
        self.check_keys(data, _TOP_KEYS, "", "the top level")
        version = data.get("version", FORMAT_VERSION)
        if isinstance(version, bool) or not isinstance(version, int):
            raise self.error("version", f"must be a whole number ({FORMAT_VERSION}), got {version!r}")
        if version != FORMAT_VERSION:
            raise self.error("version", f"this explorer reads version {FORMAT_VERSION} scene files, "
                                        f"got version {version}")
        viewer = data.get("viewer", "local")
        self.checked("viewer", viewer, check_choice, "viewer", viewer, VIEWERS)
        parts = {name: self.table(cls, data.get(name, {}), name) for name, cls in _TABLES.items()}
        parts["mesh"] = self.resolve(parts["mesh"])
        lights = [self.light(item, f"lights[{i}]") for i, item in enumerate(self.light_list(data))]
        return Scene(lights=lights, viewer=viewer, **parts)

    def checked(self, where: str, value: Any, check: Any, *args: Any, **kwargs: Any) -> Any:
        """``check(*args, **kwargs)``; a ValueError becomes a SceneFileError at ``where``."""
        try:
            return check(*args, **kwargs)
        except OverflowError:    # float() of a TOML integer beyond 1.8e308
            raise self.error(where, "number too large for a float (at most ~1.8e308), "
                                    f"got {_short(repr(value))}") from None
        except ValueError as exc:
            allowed = _CHOICES.get(where.split(".", 1)[-1] if where.startswith("lights[") else where)
            raise self.error(where, _short(str(exc)) + _suggestion(value, allowed or ())) from None

    def table(self, cls: type, data: Any, where: str, what: str | None = None) -> Any:
        """Build ``cls`` from one table: unknown keys, then each field alone, then all together."""
        what = what or f"[{where}]"
        if not isinstance(data, dict):
            raise self.error(where, f"must be a table ({what} followed by its fields), "
                                    f"got {_short(repr(data))}")
        names = _field_names(cls)
        self.check_keys(data, names, f"{where}.", what)
        if cls is MeshSpec and "path" in data and "name" in data:
            raise self.error(where, "give either name (a built-in mesh) or path (a mesh file), not both")
        for key, value in data.items():
            field = f"{where}.{key}"
            if cls is Camera and key in ("position", "focal_point", "view_up"):   # alone: no cross-checks
                self.checked(field, value, check_vector, f"camera {key}", value, nonzero=key == "view_up")
            else:
                self.checked(field, value, cls, **{key: value})
        return self.checked(where, None, cls, **data)

    def check_keys(self, data: dict[str, Any], allowed: tuple[str, ...], prefix: str, what: str) -> None:
        for key in data:
            if key not in allowed:
                raise self.error(prefix + key, _unknown_field(key, allowed, what))

    def light_list(self, data: dict[str, Any]) -> list[Any]:
        lights = data.get("lights", [])
        if isinstance(lights, dict):
            raise self.error("lights", "write each light as its own [[lights]] table (double brackets: "
                                       "an array of tables), not [lights]")
        if not isinstance(lights, list):
            raise self.error("lights", f"must be [[lights]] tables, got {_short(repr(lights))}")
        if len(lights) > MAX_LIGHTS:
            raise self.error("lights", f"a scene holds at most {MAX_LIGHTS} lights, got {len(lights)}")
        return lights

    def light(self, item: Any, where: str) -> PointLight | DirectionalLight:
        if not isinstance(item, dict):
            raise self.error(where, f"must be a [[lights]] table, got {_short(repr(item))}")
        if "kind" not in item:
            raise self.error(f"{where}.kind", "missing; every light needs kind = \"point\" or "
                                              "kind = \"directional\"")
        kind = item["kind"]
        if not isinstance(kind, str) or kind not in _LIGHT_KINDS:
            hint = _suggestion(kind, tuple(_LIGHT_KINDS))
            raise self.error(f"{where}.kind",
                             f"must be \"point\" or \"directional\", got {_short(repr(kind))}{hint}")
        rest = {k: v for k, v in item.items() if k != "kind"}
        return self.table(_LIGHT_KINDS[kind], rest, where, f"a {kind} light")

    def resolve(self, mesh: MeshSpec) -> MeshSpec:
        """A relative (or ~) mesh path made absolute against the scene file's folder."""
        if mesh.path is None or self.base_dir is None:
            return mesh
        path = os.path.expanduser(mesh.path)
        if not os.path.isabs(path):
            path = os.path.normpath(os.path.join(os.path.abspath(self.base_dir), path))
        return MeshSpec(path=path, resolution=mesh.resolution)


def _field_names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls) if f.name != "kind")


def _short(text: str, limit: int = 300) -> str:
    """``text`` cut to ``limit`` characters (a value quoted in a message may be huge)."""
    return text if len(text) <= limit else text[:limit] + " ..."


def _suggestion(value: Any, allowed: tuple[str, ...]) -> str:
    values = value if isinstance(value, list) else [value]
    for v in values:
        if isinstance(v, str) and v not in allowed:
            close = difflib.get_close_matches(v, allowed, n=1, cutoff=0.6)
            if close:
                return f" (did you mean {close[0]!r}?)"
    return ""


def _unknown_field(key: str, allowed: tuple[str, ...], what: str) -> str:
    if what != "the top level" and key in ("version", "viewer"):
        return (f"unknown field in {what}: {key!r} belongs at the top of the file, before the first "
                "[table] (in TOML every key after a [table] header belongs to that table)")
    close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    homes = [f"[{t}]" for t, cls in _TABLES.items() if key in _field_names(cls)]
    homes += [f"a {k} light" for k, cls in _LIGHT_KINDS.items() if key in _field_names(cls)]
    if not close and homes:
        hint = f"; {key!r} is a field of {' and '.join(homes)}"
    return f"unknown field{hint} ({what} allows {', '.join(allowed)})"


# ---------------------------------------------------------------------------------------- writing

def scene_to_string(scene: Scene, *, compact: bool = False) -> str:
    """The scene as TOML text (every field, with a comment); ``compact`` leaves out defaults.

    >>> print(scene_to_string(Scene(viewer="infinite"), compact=True))
    version = 1
    viewer = "infinite"
    <BLANKLINE>
    """
    if not isinstance(scene, Scene):
        raise SceneFileError("<scene>", None, f"expected an explorer.Scene, got {scene!r}")
    if not isinstance(scene.mesh, MeshSpec):
        raise SceneFileError("<scene>", "mesh", "a scene with an in-memory mesh cannot be saved; use a "
                                                "built-in name or a file path (MeshSpec)")
    out = [] if compact else ["# Lighting Explorer scene (TOML); every field and its default is "
                              "documented in explorer/scenefile.py"]
    out.append(f"version = {FORMAT_VERSION}")
    _put(out, "viewer", scene.viewer, "local", compact, "viewer")
    for name in _TABLES:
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
            raise SceneFileError("<scene>", None, f"cannot store {text!r}: it holds a lone surrogate "
                                                  "(not a Unicode character)")
        elif not ch.isprintable():
            parts.append(f"\\u{ord(ch):04X}" if ord(ch) <= 0xFFFF else f"\\U{ord(ch):08X}")
        else:
            parts.append(ch)
    return '"' + "".join(parts) + '"'


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write the scene as a TOML file (atomically: a failed save leaves the old file untouched).

    The mesh path is written as it is in the scene (a relative path will be read relative to
    the file's folder).
    """
    target = os.fspath(path)
    try:
        text = scene_to_string(scene)
    except SceneFileError as exc:
        raise SceneFileError(target, exc.field, exc.reason) from None
    folder = os.path.dirname(os.path.abspath(target))
    try:
        mode = os.stat(target).st_mode & 0o777 if os.path.isfile(target) else 0o644
        fd, tmp = tempfile.mkstemp(prefix=".scene-", suffix=".toml", dir=folder)
        try:
            with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
                f.write(text)
            os.chmod(tmp, mode)
            os.replace(tmp, target)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError as exc:
        raise SceneFileError(target, None, f"cannot write the file ({exc.strerror or exc})") from None


# ------------------------------------------------------------------------------------------ links

def scene_to_url_param(scene: Scene) -> str:
    """The scene packed for a link: compact TOML, zlib-compressed, URL-safe base64 without padding.

    >>> s = Scene(viewer="infinite"); scene_from_url_param(scene_to_url_param(s)) == s
    True
    """
    raw = scene_to_string(scene, compact=True).encode("utf-8")
    return base64.urlsafe_b64encode(zlib.compress(raw, 9)).rstrip(b"=").decode("ascii")


def scene_from_url_param(param: str) -> Scene:
    """Unpack :func:`scene_to_url_param`; refuses anything longer than a scene could be."""
    source = "<url>"
    if not isinstance(param, str):
        raise SceneFileError(source, None, f"a scene link parameter is a str, got {type(param).__name__}")
    if len(param) > MAX_URL_PARAM_CHARS:
        raise SceneFileError(source, None, f"scene link parameter longer than {MAX_URL_PARAM_CHARS} "
                                           "characters")
    if not re.fullmatch(r"[A-Za-z0-9_-]*", param):
        raise SceneFileError(source, None, "not a scene link: allowed characters are A-Z a-z 0-9 - _")
    try:
        packed = base64.urlsafe_b64decode(param + "=" * (-len(param) % 4))
        unpacker = zlib.decompressobj()
        raw = unpacker.decompress(packed, MAX_SCENE_BYTES + 1)
    except (binascii.Error, zlib.error):
        raise SceneFileError(source, None, "not a scene link (damaged or cut short)") from None
    if len(raw) > MAX_SCENE_BYTES or unpacker.unconsumed_tail:
        raise SceneFileError(source, None, f"scene link unpacks to more than {MAX_SCENE_BYTES} bytes")
    if not unpacker.eof or unpacker.unused_data:
        raise SceneFileError(source, None, "not a scene link (damaged or cut short)")
    return scene_from_string(_decode(raw, source), source=source)


def example_path(name: str) -> Path:
    """The path of a shipped example scene (``"sphere"`` → ``.../explorer/scenes/sphere.toml``).

    >>> sorted(p.stem for p in SCENES_DIR.glob("*.toml"))[:2]
    ['attenuation', 'blinn_infinite']
    """
    path = SCENES_DIR / f"{name.removesuffix('.toml')}.toml"
    if not path.is_file():
        names = sorted(p.stem for p in SCENES_DIR.glob("*.toml"))
        raise ValueError(f"no example scene {name!r}; the examples are {', '.join(names)}")
    return path
