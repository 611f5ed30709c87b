"""The caption of an exported picture: the scene's key parameters in the lecture's symbols.

>>> import explorer as ex
>>> scene = ex.Scene(lights=(ex.PointLight(position=(3, 3, 3)),))
>>> print(caption_for(scene).splitlines()[0])
material: k_a = 0.1   k_d = 0.6   k_s = 0.3   h = 50   k_a + k_d + k_s = 1   C_d = (0.8, 0.4, 0.2)
"""

from __future__ import annotations

from typing import Any

from ..core.lights import DirectionalLight, PointLight
from ..core.models import REFLECTION_MODELS
from ..core.scene import MeshSpec, Scene

#: The three shading frequencies as the lecture names them (the panels' second line).
SHADING_NAMES: dict[str, str] = {"pixel": "per-pixel (Phong shading)",
                                 "vertex": "per-vertex (Gouraud)", "flat": "flat"}

DISPLAY_NAMES: dict[str, str] = {"clamp": "clamp (values > 1 cut to 1)",
                                 "tonemap": "tone-mapped (Reinhard, one white point)",
                                 "srgb": "sRGB (values > 1 cut to 1, then sRGB-encoded)",
                                 "exposure": "exposure (Reinhard, fixed white point E = 4)",
                                 "tonemap-srgb": "tone-mapped (one white point), then sRGB-encoded"}

_SEP = "   "


def _num(x: float) -> str:
    return f"{float(x):.3g}"


def _vec(v: Any) -> str:
    return "(" + ", ".join(_num(c) for c in v) + ")"


def _material_line(scene: Scene) -> str:
    m = scene.material
    parts = [f"k_a = {_num(m.ka)}", f"k_d = {_num(m.kd)}", f"k_s = {_num(m.ks)}",
             f"h = {_num(m.shininess)}", f"k_a + k_d + k_s = {_num(m.ka + m.kd + m.ks)}",
             f"C_d = {_vec(m.color)}"]
    if tuple(m.specular_color) != (1.0, 1.0, 1.0):
        parts.append(f"C_s = {_vec(m.specular_color)}")
    if m.fresnel:
        parts.append("Fresnel W(α) instead of k_s")
    if m.normalized:
        parts.append("lobe normalised N(h)")
    if m.brdf_cos:
        parts.append("BRDF·cos form")
    return "material: " + _SEP.join(parts)


def _intensity(light: Any) -> str:
    text = f"I = {_num(light.intensity)}"
    if tuple(light.color) != (1.0, 1.0, 1.0):
        text += f"·{_vec(light.color)}"
    return text


def _light_text(i: int, light: PointLight | DirectionalLight) -> str:
    if isinstance(light, PointLight):
        c1, c2, c3 = light.attenuation
        text = f"L{i}: point at {_vec(light.position)}, {_intensity(light)}"
        if (c1, c2, c3) != (1.0, 0.0, 0.0):
            text += f", 1/({_num(c1)} + {_num(c2)}·d + {_num(c3)}·d²)"
    else:
        text = f"L{i}: directional along {_vec(light.direction)}, {_intensity(light)}"
    return text + ("" if light.enabled else " (off)")


def _lights_line(scene: Scene) -> str:
    lights = "; ".join(_light_text(i + 1, light) for i, light in enumerate(scene.lights)) or "none"
    amb = scene.ambient
    ambient = f"ambient I_a = {_num(amb.intensity)}"
    if tuple(amb.color) != (1.0, 1.0, 1.0):
        ambient += f"·{_vec(amb.color)}"
    return f"lights: {lights}; {ambient}"


def _mesh_text(mesh: Any) -> str:
    if isinstance(mesh, MeshSpec):
        if mesh.path is not None:
            return f"mesh: {mesh.path.replace(chr(92), '/').rsplit('/', 1)[-1]}"
        return f"mesh: {mesh.name}" + (f" ({mesh.resolution})" if mesh.resolution else "")
    cells = getattr(mesh, "n_cells", None)
    return f"mesh: custom ({cells} cells)" if cells is not None else "mesh: custom"


def _view_line(scene: Scene) -> str:
    cam = scene.camera
    viewer = (f"viewer: local, eye at {_vec(cam.position)}" if scene.viewer == "local"
              else f"viewer: at infinity, looking along {_vec(cam.direction)}")
    view = scene.view
    parts = [viewer, f"shading: {SHADING_NAMES[view.shading]}",
             f"display: {DISPLAY_NAMES[view.display]}"]
    fitted = [m for m in view.models if REFLECTION_MODELS[m].matched_exponent is not None]
    if fitted:                                     # Blinn-Phong: its own h′, or the same h
        h = scene.material.shininess
        if view.blinn_exponent == "matched":
            hb = REFLECTION_MODELS[fitted[0]].matched_exponent(h)  # type: ignore[misc]
            ratio = f", {hb / h:.2f} × h" if h > 0 else ""
            parts.append(f"Blinn exponent: matched, h′ = {_num(hb)}{ratio}")
        else:
            parts.append("Blinn exponent: same h")
    parts.append(_mesh_text(scene.mesh))
    return _SEP.join(parts)


def caption_for(scene: Scene) -> str:
    """Three lines: material (k_a, k_d, k_s, h, C_d…), lights (and ambient), viewer/shading/display."""
    return "\n".join((_material_line(scene), _lights_line(scene), _view_line(scene)))
