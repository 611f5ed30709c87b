"""What a task says must stay as its step started: ``keep = ["lights", "material.ka", …]``.

A task's text often says "without changing the light" or "keep $k_s$": that is part of the
task, and the checker enforces it.  ``keep`` lists scene fields by the paths of the state
fields (:data:`explorer.lessons.taskspec.STATE_FIELDS`: ``material.ka``, ``lights[0].intensity``,
``view.display`` …) or whole tables of them (``lights`` — every light, ``lights[0]``,
``material``, ``ambient``, ``mesh``, ``camera``, ``view``).  While one of them differs from the
step's start the task stays open, and says which, in the lecture's symbols: "keep I of light 1
at 1" (:func:`explorer.lessons.tasks.kept_fields`).
"""

from __future__ import annotations

import re

#: The tables ``keep`` may name whole (besides every leaf field).
TABLES: tuple[str, ...] = ("lights", "material", "ambient", "mesh", "camera", "view")
LIGHT_TABLE = re.compile(r"lights\[(\d+)\]")

#: What the student sees a field called: the lecture's symbols (light i: "of light i+1").
SYMBOLS: dict[str, str] = {
    "material.ka": "k_a", "material.kd": "k_d", "material.ks": "k_s", "material.shininess": "h",
    "material.color": "C_d", "material.specular_color": "C_s", "material.fresnel": "W(α)",
    "material.normalized": "N(h)", "material.brdf_cos": "the BRDF·cos form",
    "material.ka+kd+ks": "k_a + k_d + k_s", "material.kd+ks": "k_d + k_s",
    "ambient.intensity": "I_a", "ambient.color": "the ambient light's colour", "ambient": "the ambient light",
    "view.display": "the display", "view.shading": "the shading", "view.models": "the models",
    "view.blinn_exponent": "Blinn's exponent", "mesh": "the mesh", "mesh.resolution": "the mesh resolution",
    "mesh.name": "the mesh", "lights": "the lights", "material": "the material", "camera": "the camera",
    "view": "the view", "viewer": "the viewer",
    "intensity": "I", "position": "the position", "direction": "the direction", "enabled": "on/off",
    "attenuation": "c_1, c_2, c_3", "color": "the colour",
}


def symbol(path: str) -> str:
    """The student's name for a kept field: ``material.ka`` → k_a, ``lights[1].intensity`` → "I of light 2".

    >>> symbol("material.ka"), symbol("lights[1].intensity"), symbol("lights[0]")
    ('k_a', 'I of light 2', 'light 1')
    """
    m = re.fullmatch(r"lights\[(\d+)\](?:\.(\w+))?", path)
    if m:
        which = f"light {int(m.group(1)) + 1}"
        return f"{SYMBOLS.get(m.group(2), m.group(2))} of {which}" if m.group(2) else which
    return SYMBOLS.get(path, path)
