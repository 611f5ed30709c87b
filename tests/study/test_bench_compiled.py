"""The benchmark's compiled reference pipeline (:mod:`explorer.benchmarks.compiled`) draws the
renderer's image: a ratio of their times means something only if they do the same work.

Small frames (96²) so the test is quick; no times are asserted.
"""

from __future__ import annotations

import numpy as np
import pytest

import explorer as ex
from explorer.benchmarks import compiled
from explorer.benchmarks.render import orbit, scene
from explorer.renderer.render import Renderer

SIZE = (96, 96)


@pytest.fixture(scope="module")
def renderer():
    r = Renderer(workers=1)
    yield r
    r.close()


def torus_scene() -> ex.Scene:
    """A torus seen obliquely (it hides part of itself), a directional and a point light, a
    viewer at infinity (parallel projection)."""
    lights = (ex.DirectionalLight((-1.0, -2.0, -1.0)),
              ex.PointLight((2.0, 1.0, 3.0), intensity=0.7, attenuation=(1.0, 0.1, 0.02)))
    camera = ex.Camera(position=(0.3, 3.0, 2.0)).for_viewer("infinite")
    return ex.Scene(mesh=ex.MeshSpec("torus", 48), lights=lights, camera=camera, viewer="infinite",
                    material=ex.Material(color=(0.2, 0.5, 0.9), shininess=20.0))


def differences(s: ex.Scene, model: str, renderer: Renderer, reference_model: str | None = None):
    """(mask agreement, id agreement and |ΔE| on pixels both cover, |ΔE| where the ids agree)."""
    frame = renderer.render_models(s, (model,), "pixel", SIZE)[model]
    rgb, mask, ids = compiled.render(s, compiled.mesh_of(s),
                                     compiled.lighting_of(s, reference_model or model), SIZE)
    both = mask & frame.mask
    delta = np.abs(rgb - frame.rgb).max(axis=-1)
    same = both & (ids == frame.ids)
    return (float((mask == frame.mask).mean()), float(same.sum() / both.sum()), delta[both],
            delta[same], frame)


CASES = [("sphere, Blinn-Phong", lambda: scene(100), "blinn-phong"),
         ("sphere, Phong, camera moved", lambda: orbit(scene(100), 40), "phong"),
         ("torus, Phong, viewer at infinity", torus_scene, "phong"),
         ("torus, Blinn-Phong, viewer at infinity", torus_scene, "blinn-phong")]


@pytest.mark.parametrize(("make", "model"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_reference_draws_the_renderers_frame(renderer, make, model):
    mask_agree, id_agree, delta, delta_same, frame = differences(make(), model, renderer)
    assert frame.mask.mean() > 0.2                    # the mesh fills a good part of the frame
    assert mask_agree >= 0.99                         # coverage
    assert id_agree >= 0.99                           # the same triangle seen
    assert delta_same.max() <= 1e-9                   # same triangle: the same numbers, bar rounding
    assert delta.max() <= 1e-3                        # a shared edge's neighbour: nearly the same


def test_the_comparison_tells_the_models_apart(renderer):
    """Lit with the other model, the reference is far off: the tolerances above discriminate."""
    *_, delta_same, _ = differences(scene(100), "blinn-phong", renderer, reference_model="phong")
    assert delta_same.max() > 1e-2


def test_back_faces_are_culled_from_outside_only(renderer):
    """Inside the closed sphere (its bounding box) nothing is culled, as in the renderer."""
    s = scene(100).with_(camera=ex.Camera(position=(0.0, 0.0, 0.3), focal_point=(0.0, 0.0, -1.0)))
    mask_agree, id_agree, _, delta_same, frame = differences(s, "phong", renderer)
    assert frame.mask.all() and mask_agree == 1.0
    assert id_agree >= 0.99 and delta_same.max() <= 1e-9


def test_refuses_what_it_does_not_shade():
    with pytest.raises(ValueError, match="Fresnel"):
        compiled.lighting_of(scene(24).with_(material=ex.Material(fresnel=True)), "phong")
    with pytest.raises(ValueError, match="phong or blinn-phong"):
        compiled.lighting_of(scene(24), "phong-fresnel")
