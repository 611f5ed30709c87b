"""The study's scenes: one material, camera and pair of lights per surface (sphere, torus).

Every section of the study (:mod:`explorer.study.runner`, :mod:`explorer.study.baseline`) renders
these, so their numbers compare.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..core.lights import DirectionalLight, PointLight
from ..core.material import Material
from ..core.scene import Camera, MeshSpec, Scene


def study_material() -> Material:
    """A warm plastic: k_a + k_d + k_s = 1 (the lecture's consistency rule), h = 40."""
    return Material(color=(0.9, 0.45, 0.25), ka=0.1, kd=0.6, ks=0.3, shininess=40.0)


def study_camera(surface: str) -> Camera:
    """The sphere seen from the front; the torus (axis z) from 40° above its plane."""
    if surface == "torus":
        return Camera(position=(0.0, -4.6, 3.9), focal_point=(0.0, 0.0, 0.0), view_up=(0.0, 0.0, 1.0))
    return Camera(position=(0.0, 0.0, 4.2))


def point_lights(surface: str, attenuation: Sequence[float] = (1.0, 0.0, 0.0)) -> tuple[PointLight, ...]:
    """A key light up and to the right of the camera, a dimmer fill light to the left."""
    if surface == "torus":
        positions = ((2.5, -3.0, 4.0), (-4.0, -2.0, 1.5))
    else:
        positions = ((2.5, 2.5, 4.0), (-4.0, 1.0, 2.0))
    return (PointLight(position=positions[0], intensity=1.0, attenuation=attenuation),
            PointLight(position=positions[1], intensity=0.4, attenuation=attenuation))


def directional_lights(surface: str) -> tuple[DirectionalLight, ...]:
    """The point lights moved to infinity: each shines from its position towards the origin."""
    return tuple(DirectionalLight(direction=tuple(-c for c in p.position), intensity=p.intensity)
                 for p in point_lights(surface))


def study_scene(surface: str, resolution: int) -> Scene:
    """The frontier's scene: Phong, two point lights without attenuation, local viewer."""
    return Scene(mesh=MeshSpec(surface, resolution=resolution), material=study_material(),
                 lights=point_lights(surface), camera=study_camera(surface), viewer="local")
