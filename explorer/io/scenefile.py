"""Scene files: a whole :class:`~explorer.core.scene.Scene` as human-editable TOML, text or a link.

``load_scene(path)`` / ``save_scene(scene, path)`` read and write files; ``scene_to_string``
(:mod:`explorer.io.scenewriter`) / ``scene_from_string`` do the same with text (the payload of a
PNG text chunk), and :mod:`explorer.io.scenelink` packs that text into a short link (zlib +
URL-safe base64).  Saving and loading round-trip exactly.

Reading only parses TOML (:mod:`tomllib`): nothing in a file is executed.  Before the parser
sees the text, :func:`explorer.io.textlimits.check_toml` refuses text longer than
:data:`MAX_SCENE_CHARS`, a key of more than 8 dotted parts and arrays or tables nested more
than 8 deep (tomllib is quadratic in a key's parts, and even flat TOML costs it 0.7 s per MiB:
this is what keeps a short link from taking seconds).  Only a regular file is read
(:mod:`explorer.io.userfiles`).  Every mistake is one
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
    normalized = false                # true: lobe x N(h), (h+2)/2 Phong, (h+8)/8 Blinn
    brdf_cos = false                  # true: E_s x cos(a); with fresnel E_d x (1 - W(a))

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
    size = [512, 512]                 # [width, height] of each image in pixels, 16 ... 1024
    display = "clamp"                 # "clamp" | "tonemap" | "srgb" | "exposure" | "tonemap-srgb"
    blinn_exponent = "same"           # "same" h for Blinn-Phong | "matched" to Phong's highlight

    [[lights]]                        # one [[lights]] table per light, at most 4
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

import difflib
import os
import re
import tomllib
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

from ..core.lights import MAX_LIGHTS, DirectionalLight, PointLight
from ..core.limits import check_scene_point
from ..core.scene import (
    BUILTIN_MESHES,
    DISPLAYS,
    MODELS,
    SHADINGS,
    VIEWERS,
    Camera,
    MeshSpec,
    Scene,
)
from ..core.validation import check_choice, check_vector
from .sceneformat import FORMAT_VERSION, MAX_SCENE_BYTES, MAX_SCENE_CHARS, TABLES, SceneFileError
from .scenewriter import scene_to_string
from .textlimits import TextLimitError, check_toml
from .userfiles import UserFileError, read_user_file, write_atomic

__all__ = ["FORMAT_VERSION", "MAX_SCENE_BYTES", "MAX_SCENE_CHARS", "SCENES_DIR",
           "SceneFileError", "example_path", "load_scene", "save_scene", "scene_from_bytes",
           "scene_from_string", "scene_to_string"]

SCENES_DIR = Path(__file__).resolve().parents[1] / "scenes"

_TABLES = TABLES
_LIGHT_KINDS: dict[str, type] = {"point": PointLight, "directional": DirectionalLight}
_TOP_KEYS = ("version", "viewer", "mesh", "material", "ambient", "camera", "view", "lights")
_CHOICES: dict[str, Sequence[str]] = {   # MODELS: read live, at each check
    "mesh.name": BUILTIN_MESHES, "view.shading": SHADINGS, "view.display": DISPLAYS,
    "view.models": MODELS, "view.blinn_exponent": ("same", "matched"), "viewer": VIEWERS,
    "kind": tuple(_LIGHT_KINDS)}


# ---------------------------------------------------------------------------------------- reading

def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read a scene file; a relative mesh path is taken relative to the file's folder.

    >>> load_scene(example_path("sphere")).mesh
    MeshSpec(name='sphere', resolution=64, path=None)
    """
    source = os.fspath(path)
    try:
        data = read_user_file(source, limit=MAX_SCENE_BYTES, what="a scene file")
    except UserFileError as exc:
        raise SceneFileError(source, None, exc.reason) from None
    return scene_from_bytes(data, source, base_dir=os.path.dirname(os.path.abspath(source)))


def scene_from_bytes(data: bytes, source: str = "<bytes>", *,
                     base_dir: str | os.PathLike[str] | None = None) -> Scene:
    """Read a scene from the bytes of a scene file (UTF-8 TOML; see :func:`scene_from_string`).

    >>> scene_from_bytes(b'viewer = "infinite"').viewer
    'infinite'
    """
    if len(data) > MAX_SCENE_BYTES:
        raise SceneFileError(source, None, f"larger than {MAX_SCENE_BYTES >> 20} MiB; a scene file is a "
                                           "few kilobytes of TOML text")
    if data.startswith(b"\x89PNG"):
        raise SceneFileError(source, None, "is a PNG image, not a TOML scene file (a PNG saved by the "
                                           "explorer carries its scene: `explorer render` reads it)")
    return scene_from_string(_decode(data, source), source=source, base_dir=base_dir)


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
    text = text.removeprefix("\ufeff")
    try:
        check_toml(text, source, what="a scene file", max_chars=MAX_SCENE_CHARS)
    except TextLimitError as exc:       # before tomllib: it is quadratic in a key's dotted parts
        raise SceneFileError(source, None, exc.reason) from None
    try:
        data = tomllib.loads(text)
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
        for key, value in sorted(data.items(), key=lambda item: item[0] == "resolution"):   # it last
            field = f"{where}.{key}"
            if cls is Camera and key in ("position", "focal_point"):       # alone: no cross-checks
                self.checked(field, value, check_scene_point, f"camera {key}", value)
            elif cls is Camera and key == "view_up":
                self.checked(field, value, check_vector, "camera view_up", value, nonzero=True)
            elif cls is MeshSpec and key == "resolution":     # its range depends on the mesh
                mesh = {k: data[k] for k in ("name", "path") if k in data}
                self.checked(field, value, cls, **mesh, resolution=value)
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


def _suggestion(value: Any, allowed: Sequence[str]) -> str:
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
    try:
        write_atomic(target, text.encode("utf-8"))
    except OSError as exc:
        raise SceneFileError(target, None, f"cannot write the file ({exc.strerror or exc})") from None


# ------------------------------------------------------------------------------------- examples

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
