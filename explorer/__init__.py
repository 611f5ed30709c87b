"""Lighting Explorer: the Phong reflectance model as a tested numpy core, a renderer and a web UI.

``import explorer`` loads only the numpy core (no VTK, no trame); the renderer, the scene files
and the web UI load on first use.

>>> import explorer as ex
>>> ex.Material().ks
0.3
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import Any

# Headless Linux (no X display): let VTK open its off-screen window through EGL directly instead of
# trying X first, which fails with a "bad X server connection" warning on every render.  Set before
# VTK is ever imported; an explicit setting by the user wins.
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

from .balance import balance
from .lights import AmbientLight, DirectionalLight, PointLight
from .material import Material
from .plan import LightPlan, ShadingPlan, plan
from .scene import Camera, MeshSpec, Scene, ViewOptions
from .shading import (
    ambient,
    attenuation,
    blinn_specular,
    diffuse,
    fresnel,
    halfway,
    matched_blinn_exponent,
    phong_specular,
    reflect,
    shade,
)

__version__ = "0.1.0"

# name -> module that defines it; imported on first attribute access (PEP 562)
_LAZY = {
    "load_scene": "explorer.scenefile",
    "save_scene": "explorer.scenefile",
    "scene_to_string": "explorer.scenefile",
    "scene_from_string": "explorer.scenefile",
    "SceneFileError": "explorer.scenefile",
    "scene_to_url_param": "explorer.scenefile",
    "scene_from_url_param": "explorer.scenefile",
    "render": "explorer.render",
    "Renderer": "explorer.render",
    "Frame": "explorer.render",
    "PixelSample": "explorer.render",
    "effective_material": "explorer.render",
    "reference": "explorer.reference",
    "compare": "explorer.compare",
    "ErrorStats": "explorer.compare",
    "build_mesh": "explorer.meshes",
}

__all__ = [
    "AmbientLight", "Camera", "DirectionalLight", "LightPlan", "Material", "MeshSpec",
    "PointLight", "Scene", "ShadingPlan", "ViewOptions", "ambient", "attenuation", "balance",
    "blinn_specular", "diffuse", "fresnel", "halfway", "matched_blinn_exponent",
    "phong_specular", "plan", "reflect", "shade", *_LAZY,
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'explorer' has no attribute {name!r}")
