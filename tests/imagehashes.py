"""Hashes of rendered frames, to show a refactoring changed no image (run it before and after).

    python tests/imagehashes.py before.json      # on the old tree (e.g. a `git archive` of it,
    python tests/imagehashes.py after.json       #  with PYTHONPATH pointing at it), then the new
    cmp before.json after.json

40 scenes — the example scenes in ``explorer/scenes`` and scenes built from six meshes with a
local and an infinite viewer and h ∈ {0, 50, 10⁴} (Fresnel at h = 50) — × 3 shadings × the two
lecture models, 96² each: the sha256 of every frame's float RGB (``Frame.rgb``).
"""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import replace

import numpy as np

import explorer as ex
from explorer.io.scenefile import SCENES_DIR, load_scene
from explorer.renderer.render import render_models

MESHES = [("sphere", 24), ("torus", 32), ("plane", 4), ("cube", None), ("icosphere", 2), ("cylinder", 16)]


def scenes() -> dict[str, ex.Scene]:
    """The example scenes, then built ones, 40 in all."""
    out = {p.stem: load_scene(p) for p in sorted(SCENES_DIR.glob("*.toml"))}
    base = ex.Scene(lights=(ex.PointLight(position=(3, 3, 3)),
                            ex.DirectionalLight(direction=(-1, -0.5, -1), intensity=0.5)))
    for mesh, resolution in MESHES:
        for viewer in ("local", "infinite"):
            for h in (0.0, 50.0, 1e4):
                if len(out) < 40:
                    out[f"{mesh}-{viewer}-{h}"] = base.with_(
                        mesh=ex.MeshSpec(mesh, resolution=resolution), viewer=viewer,
                        material=ex.Material(shininess=h, fresnel=(h == 50.0)))
    return out


def hashes() -> dict[str, str]:
    """scene|shading|model → sha256 of the frame's float RGB."""
    out = {}
    for name, scene in scenes().items():
        scene = scene.with_(view=replace(scene.view, size=(96, 96)))
        for shading in ("flat", "vertex", "pixel"):
            frames = render_models(scene, models=("phong", "blinn-phong"), shading=shading)
            for model, frame in frames.items():
                digest = hashlib.sha256(np.ascontiguousarray(frame.rgb).tobytes()).hexdigest()
                out[f"{name}|{shading}|{model}"] = digest
    return out


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    result = hashes()
    with open(sys.argv[1], "w", encoding="utf-8") as f:
        json.dump(result, f, indent=0, sort_keys=True)
    print(f"{len(result)} frames hashed into {sys.argv[1]}", file=sys.stderr)
