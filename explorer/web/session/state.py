"""Browser state ⇄ :class:`explorer.Scene`: every value from the page is checked before it reaches the core.

The page keeps flat, JSON-friendly keys (``ks``, ``h``, ``l0_azimuth`` …).  :func:`state_from_scene`
turns a scene into those keys; :func:`scene_from_state` turns them back, validating the type and
range of every value and raising :class:`StateError` (a ``ValueError``) that names the control,
what it got and what is allowed.  Nothing is half-changed: either a whole new scene comes out or
the error does.  The ranges are the core's own (:mod:`explorer.core.limits`), so every scene the core
accepts has every control in range; the view size is the scene's (a side, or ``"WIDTHxHEIGHT"``).

Controls the user did not touch keep the *exact* values of the ``base`` scene (a colour picker
only knows 8-bit hex, azimuth/elevation are rounded for display): when a group of keys still reads
what :func:`state_from_scene` made of ``base``, the base value is kept.

Light positions are given in spherical coordinates about the world origin:
u = (cos el · sin az, sin el, cos el · cos az) (az = el = 0 points at the default camera on +z);
a point light sits at distance·u, a directional light shines *from* u (direction = −u).
"""

from __future__ import annotations

import math
import re
from collections.abc import Collection, Mapping
from typing import Any

from ...core.lights import AmbientLight, DirectionalLight, PointLight
from ...core.limits import (
    MAX_LIGHT_DISTANCE,
    MAX_LIGHTS,
    VIEW_SIDE_RANGE,
    check_view_size,
    resolution_range,
)
from ...core.material import Material
from ...core.models import MODELS
from ...core.scene import BUILTIN_MESHES, DISPLAYS, SHADINGS, VIEWERS, MeshSpec, Scene, ViewOptions
from ...core.validation import shown
from ...renderer.meshes import DEFAULT_RESOLUTION
from .controls import CONTROLS

#: Lights the page offers: as many as a scene may hold (:data:`explorer.core.limits.MAX_LIGHTS`).
LIGHT_SLOTS = MAX_LIGHTS
#: Consistency locks: off, k_a + k_d + k_s = 1, k_d + k_s constant (see :func:`explorer.core.balance`).
LOCKS: tuple[str, ...] = ("off", "sum-to-one", "kd+ks-constant")
#: Square view sizes the menu offers (pixels per side); the page accepts any size the core does.
SIZES: tuple[int, ...] = (256, 384, 512, 640, 768)
LIGHT_KINDS = ("point", "directional")
#: The second view's model may be "none": one view only.
NO_MODEL = "none"
BLINN_EXPONENTS = ("same", "matched")
#: Largest distance of a point light from the origin (the core's limit).
MAX_DISTANCE = MAX_LIGHT_DISTANCE

#: What each key means, in the lecture's symbols (used in messages and tooltips): the control table's.
LABELS: dict[str, str] = {key: control.label for key, control in CONTROLS.items()}


#: Every key that changes the scene (one change handler listens to all of them).
SCENE_KEYS: tuple[str, ...] = tuple(LABELS)
#: The page's other controls (options of the view, the couplings).
OPTION_LABELS: dict[str, str] = {"lock": "consistency lock", "h_log": "h slider (log10 h)",
                                 "show_clipped": "mark clipped pixels",
                                 "show_diff": "difference view |first − second|"}


class StateError(ValueError):
    """A value from the page that the explorer refuses (message names control, value, allowed)."""


# --- checks on single values ---------------------------------------------------------------------

def _label(key: str) -> str:
    return LABELS.get(key) or OPTION_LABELS.get(key, key)


def _is_number(value: Any) -> bool:
    """A real number (not a bool), finite; a huge int counts (it fails a range check instead)."""
    return not isinstance(value, bool) and (isinstance(value, int) or
                                            (isinstance(value, float) and math.isfinite(value)))


def _number(values: Mapping[str, Any], key: str, limit: tuple[float, float] | None = None) -> float:
    """The number at ``key``, in its control's limit (:data:`explorer.web.session.controls.CONTROLS`)
    or, for a key no control of the scene has (``h_log``), in ``limit``."""
    low, high = limit or CONTROLS[key].limit or (-math.inf, math.inf)
    value = values.get(key)
    if not _is_number(value) or not low <= value <= high:
        raise StateError(f"{_label(key)} must be a number in [{low:g}, {high:g}], got {shown(value)}")
    return float(value)


def _whole(values: Mapping[str, Any], key: str, low: int, high: int, label: str | None = None) -> int:
    value = values.get(key)
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise StateError(f"{label or _label(key)} must be a whole number in [{low}, {high}], "
                         f"got {shown(values.get(key))}")
    return value


def _choice(values: Mapping[str, Any], key: str, allowed: tuple[Any, ...]) -> Any:
    value = values.get(key)
    if isinstance(value, bool) or value not in allowed:      # tuple: compared, never hashed
        raise StateError(f"{_label(key)} must be one of {', '.join(map(repr, allowed))}, "
                         f"got {shown(value)}")
    return value


def _flag(values: Mapping[str, Any], key: str) -> bool:
    value = values.get(key)
    if not isinstance(value, bool):
        raise StateError(f"{_label(key)} must be true or false, got {shown(value)}")
    return value


def hex_to_rgb(text: Any, label: str = "colour") -> tuple[float, float, float]:
    """'#rrggbb' → (r, g, b) in [0, 1].

    >>> hex_to_rgb("#ff8000")
    (1.0, 0.5019607843137255, 0.0)
    """
    if not isinstance(text, str) or len(text) != 7 or text[0] != "#" \
            or any(c not in "0123456789abcdefABCDEF" for c in text[1:]):
        raise StateError(f"{label} must be a colour '#rrggbb', got {shown(text)}")
    return tuple(int(text[i:i + 2], 16) / 255.0 for i in (1, 3, 5))  # type: ignore[return-value]


def rgb_to_hex(rgb: tuple[float, float, float]) -> str:
    """(r, g, b) in [0, 1] → '#rrggbb' (nearest 8-bit value).

    >>> rgb_to_hex((1.0, 0.5, 0.0))
    '#ff8000'
    """
    return "#" + "".join(f"{round(max(0.0, min(1.0, c)) * 255):02x}" for c in rgb)


def _color(values: Mapping[str, Any], key: str) -> tuple[float, float, float]:
    return hex_to_rgb(values.get(key), LABELS[key])


# --- spherical light placement --------------------------------------------------------------------

def unit_from_angles(azimuth: float, elevation: float) -> tuple[float, float, float]:
    """u = (cos el · sin az, sin el, cos el · cos az), angles in degrees.

    >>> [round(x, 12) for x in unit_from_angles(90.0, 0.0)]
    [1.0, 0.0, 0.0]
    """
    az, el = math.radians(azimuth), math.radians(elevation)
    return (math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az))


def angles_from_vector(v: tuple[float, float, float]) -> tuple[float, float, float]:
    """(azimuth°, elevation°, length) of v, inverse of :func:`unit_from_angles` (rounded for display)."""
    x, y, z = v
    r = math.sqrt(x * x + y * y + z * z)
    if r == 0.0:
        return 0.0, 0.0, 0.0
    el = math.degrees(math.asin(max(-1.0, min(1.0, y / r))))
    az = math.degrees(math.atan2(x, z)) if abs(el) < 90.0 else 0.0
    return round(az, 1), round(el, 1), round(r, 3)


def default_resolution(mesh: MeshSpec) -> int:
    """The resolution the slider shows for ``mesh`` (its own, or the mesh's default)."""
    if mesh.resolution is not None:
        return mesh.resolution
    return DEFAULT_RESOLUTION.get(mesh.name, 32)


def size_value(size: tuple[int, int]) -> int | str:
    """The page's value for a view size: the side of a square, else ``"WIDTHxHEIGHT"``.

    >>> size_value((512, 512)), size_value((1000, 300))
    (512, '1000x300')
    """
    return size[0] if size[0] == size[1] else f"{size[0]}x{size[1]}"


def size_items(size: tuple[int, int]) -> list[dict[str, Any]]:
    """The size menu: the squares of :data:`SIZES`, and the scene's own size if it is not one of them."""
    sizes = [(s, s) for s in SIZES]
    if tuple(size) not in sizes:
        sizes.append(tuple(size))
    return [{"title": f"{w} × {h}", "value": size_value((w, h))} for w, h in sizes]


def _size(values: Mapping[str, Any], ref: Mapping[str, Any], base: Scene) -> tuple[int, int]:
    """The view size: the base's when untouched, else a side (square) or "WIDTHxHEIGHT"."""
    if _same(values, ref, "size"):
        return base.view.size
    value = values.get("size")
    size: Any = None
    if _is_number(value) and abs(value) < 2**31 and float(value).is_integer():
        size = (int(value), int(value))
    elif isinstance(value, str) and (m := re.fullmatch(r"(\d{1,6})x(\d{1,6})", value)):
        size = (int(m[1]), int(m[2]))
    try:
        return check_view_size(size)
    except ValueError:
        low, high = VIEW_SIDE_RANGE
        raise StateError(f"{LABELS['size']} must be a side in pixels or 'WIDTHxHEIGHT', each whole and "
                         f"in [{low}, {high}], got {shown(value)}") from None


# --- scene → state -------------------------------------------------------------------------------

def _light_state(i: int, light: PointLight | DirectionalLight | None) -> dict[str, Any]:
    p = f"l{i}_"
    if light is None:
        light = PointLight()
        present = {"on": True}
    else:
        present = {"on": light.enabled}
    if isinstance(light, PointLight):
        az, el, d = angles_from_vector(light.position)
        c1, c2, c3 = light.attenuation
    else:
        u = tuple(-x for x in light.direction)
        az, el, _ = angles_from_vector(u)  # type: ignore[arg-type]
        d, (c1, c2, c3) = 5.0, (1.0, 0.0, 0.0)
    return {p + "kind": light.kind, p + "on": present["on"], p + "color": rgb_to_hex(light.color),
            p + "intensity": light.intensity, p + "azimuth": az, p + "elevation": el,
            p + "distance": d, p + "c1": c1, p + "c2": c2, p + "c3": c3}


def state_from_scene(scene: Scene) -> dict[str, Any]:
    """The page's keys for ``scene`` (raises :class:`StateError` for what the page cannot show)."""
    if not isinstance(scene.mesh, MeshSpec):
        raise StateError("the web explorer shows built-in meshes and uploaded mesh files only")
    if len(scene.lights) > LIGHT_SLOTS:
        raise StateError(f"the web explorer shows at most {LIGHT_SLOTS} lights; "
                         f"this scene has {len(scene.lights)}")
    m, view = scene.material, scene.view
    out: dict[str, Any] = {
        "mesh_name": scene.mesh.name,
        "mesh_resolution": default_resolution(scene.mesh),
        "shading": view.shading, "display": view.display, "blinn_exponent": view.blinn_exponent,
        "model_a": view.models[0], "model_b": view.models[1] if len(view.models) == 2 else NO_MODEL,
        "size": size_value(view.size),
        "color": rgb_to_hex(m.color), "ka": m.ka, "kd": m.kd, "ks": m.ks, "h": m.shininess,
        "spec_color": rgb_to_hex(m.specular_color), "fresnel": m.fresnel,
        "normalized": m.normalized, "brdf_cos": m.brdf_cos,
        "viewer": scene.viewer, "ambient_color": rgb_to_hex(scene.ambient.color),
        "ambient_intensity": scene.ambient.intensity, "n_lights": len(scene.lights),
    }
    for i in range(LIGHT_SLOTS):
        out.update(_light_state(i, scene.lights[i] if i < len(scene.lights) else None))
    return out


# --- state → scene -------------------------------------------------------------------------------

def _same(values: Mapping[str, Any], ref: Mapping[str, Any], *keys: str) -> bool:
    return all(values.get(k) == ref.get(k) for k in keys)


def _material(values: Mapping[str, Any], ref: Mapping[str, Any], base: Material) -> Material:
    color = base.color if _same(values, ref, "color") else _color(values, "color")
    spec = base.specular_color if _same(values, ref, "spec_color") else _color(values, "spec_color")
    return Material(color=color, ka=_number(values, "ka"), kd=_number(values, "kd"),
                    ks=_number(values, "ks"), shininess=_number(values, "h"),
                    specular_color=spec, fresnel=_flag(values, "fresnel"),
                    normalized=_flag(values, "normalized"), brdf_cos=_flag(values, "brdf_cos"))


def _light(i: int, values: Mapping[str, Any], ref: Mapping[str, Any],
           base: PointLight | DirectionalLight | None) -> PointLight | DirectionalLight:
    p = f"l{i}_"
    kind = _choice(values, p + "kind", LIGHT_KINDS)
    same_kind = base is not None and base.kind == kind and _same(values, ref, p + "kind")
    color = base.color if same_kind and _same(values, ref, p + "color") else _color(values, p + "color")
    intensity = _number(values, p + "intensity")
    enabled = _flag(values, p + "on")
    az = _number(values, p + "azimuth")
    el = _number(values, p + "elevation")
    keep_place = same_kind and _same(values, ref, p + "azimuth", p + "elevation", p + "distance")
    u = unit_from_angles(az, el)
    if kind == "directional":
        direction = base.direction if keep_place else tuple(-x for x in u)  # type: ignore[union-attr]
        return DirectionalLight(direction=direction, color=color, intensity=intensity, enabled=enabled)
    d = _number(values, p + "distance")
    c = tuple(_number(values, p + f"c{j}") for j in (1, 2, 3))
    if sum(c) == 0.0:
        raise StateError(f"light {i + 1}: c1, c2, c3 must not all be zero "
                         "(1/(c1 + c2·d + c3·d²) is undefined)")
    position = base.position if keep_place else tuple(d * x for x in u)  # type: ignore[union-attr]
    return PointLight(position=position, color=color, intensity=intensity, attenuation=c, enabled=enabled)


def _mesh(values: Mapping[str, Any], ref: Mapping[str, Any], base: Any) -> MeshSpec:
    name = _choice(values, "mesh_name", (*BUILTIN_MESHES, "file"))
    low, high = resolution_range(name)
    resolution = _whole(values, "mesh_resolution", low, high, label=f"mesh resolution ({name})")
    if name == "file":
        if not isinstance(base, MeshSpec) or base.path is None:
            raise StateError("mesh 'file' needs an uploaded mesh file; upload one first")
        return base
    if isinstance(base, MeshSpec) and _same(values, ref, "mesh_name", "mesh_resolution"):
        return base
    return MeshSpec(name, resolution=resolution)


def scene_from_state(values: Mapping[str, Any], base: Scene) -> Scene:
    """Build the scene the page shows; every value is checked (type, range) first.

    ``base`` supplies what the page does not hold (the camera, an uploaded mesh's path) and the
    exact values of untouched controls.

    >>> from explorer import Scene
    >>> s = Scene()
    >>> values = state_from_scene(s) | {"ks": 0.0}
    >>> scene_from_state(values, s).material.ks
    0.0
    >>> scene_from_state(values | {"ks": "lots"}, s)
    Traceback (most recent call last):
    ...
    explorer.web.session.state.StateError: k_s (specular coefficient) must be a number in [0, 1], got 'lots'
    """
    if not isinstance(values, Mapping):
        raise StateError(f"the page state must be a mapping, got {type(values).__name__}")
    ref = state_from_scene(base)
    try:
        n = _whole(values, "n_lights", 0, LIGHT_SLOTS)
        lights = tuple(_light(i, values, ref, base.lights[i] if i < len(base.lights) else None)
                       for i in range(n))
        ambient = AmbientLight(
            color=base.ambient.color if _same(values, ref, "ambient_color")
            else _color(values, "ambient_color"),
            intensity=_number(values, "ambient_intensity"))
        models = base.view.models if _same(values, ref, "model_a", "model_b") else _models(values)
        view = ViewOptions(shading=_choice(values, "shading", SHADINGS), models=models,
                           size=_size(values, ref, base),
                           display=_choice(values, "display", DISPLAYS),
                           blinn_exponent=_choice(values, "blinn_exponent", BLINN_EXPONENTS))
        viewer = _choice(values, "viewer", VIEWERS)
        camera = base.camera.for_viewer(viewer)
        return Scene(mesh=_mesh(values, ref, base.mesh), material=_material(values, ref, base.material),
                     lights=lights, ambient=ambient, camera=camera, viewer=viewer, view=view)
    except StateError:
        raise
    except ValueError as exc:          # a check in the core itself: same message, our type
        raise StateError(str(exc)) from exc


def _models(values: Mapping[str, Any]) -> tuple[str, ...]:
    """(model_a,) or (model_a, model_b): registered models, different from each other."""
    first = _choice(values, "model_a", MODELS)
    second = _choice(values, "model_b", (*MODELS, NO_MODEL))
    if second == first:
        raise StateError(f"the two views must show different reflection models; both are {first!r}")
    return (first,) if second == NO_MODEL else (first, second)


def options_from_state(values: Mapping[str, Any], keys: Collection[str]) -> dict[str, bool]:
    """The view options (``show_clipped``, ``show_diff``): each true or false."""
    return {key: _flag(values, key) for key in keys}


#: Colours and places (azimuth °, elevation °, distance) given to new lights, one per slot.
NEW_LIGHT_COLORS = ((1.0, 1.0, 1.0), (1.0, 0.85, 0.7), (0.7, 0.85, 1.0), (0.85, 1.0, 0.75))
NEW_LIGHT_PLACES = ((40.0, 35.0, 5.0), (-50.0, 20.0, 4.0), (150.0, 40.0, 5.0), (-140.0, -20.0, 5.0))


def new_light(n: int) -> PointLight:
    """The point light added as light number ``n`` (0-based), placed where the others are not."""
    az, el, d = NEW_LIGHT_PLACES[n]
    return PointLight(position=tuple(d * x for x in unit_from_angles(az, el)),
                      color=NEW_LIGHT_COLORS[n], intensity=0.8)
