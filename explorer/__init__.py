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

from .core.balance import balance
from .core.integrated import shade
from .core.lights import AmbientLight, DirectionalLight, PointLight
from .core.material import Material
from .core.plan import LightPlan, ShadingPlan, plan
from .core.scene import Camera, MeshSpec, Scene, ViewOptions
from .core.shading import (
    ambient,
    attenuation,
    blinn_specular,
    diffuse,
    fresnel,
    halfway,
    matched_blinn_exponent,
    phong_specular,
    reflect,
)

__version__ = "0.1.0"

# name -> module that defines it; imported on first attribute access (PEP 562)
_LAZY = {
    "load_scene": "explorer.io.scenefile",
    "save_scene": "explorer.io.scenefile",
    "scene_to_string": "explorer.io.scenefile",
    "scene_from_string": "explorer.io.scenefile",
    "SceneFileError": "explorer.io.scenefile",
    "scene_to_url_param": "explorer.io.scenelink",
    "scene_from_url_param": "explorer.io.scenelink",
    "render": "explorer.renderer.render",
    "Renderer": "explorer.renderer.render",
    "Frame": "explorer.renderer.render",
    "PixelSample": "explorer.renderer.render",
    "effective_material": "explorer.renderer.render",
    "reference": "explorer.renderer.reference",
    "compare": "explorer.renderer.compare",
    "ErrorStats": "explorer.renderer.compare",
    "build_mesh": "explorer.renderer.meshes",
    "show": "explorer.web.server.notebook",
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
