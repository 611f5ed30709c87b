"""Light sources: point lights (with distance compensation), directional lights, ambient light.

The light's intensity is I = ``intensity`` · ``color`` (component-wise), as in the lecture's
E_d = I·C_d·k_d·cos α.  The ambient light is "a contribution from a specific (omnidirectional and
constant) source" (the seed's *Multiple Lights* slide): E_a = I_a·C_d·k_a.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from .limits import MAX_LIGHTS, check_light_distance
from .validation import MAX_COORDINATE, Vector3, check_color, check_real, check_vector, shown
from .vectors import unit_vector

#: Largest light intensity accepted (keeps every sum finite in float64).
MAX_INTENSITY = 1.0e6
#: Largest coefficient c1, c2, c3 of the distance compensation 1/(c1 + c2·d + c3·d²).
MAX_ATTENUATION = 1.0e6

#: The attenuation denominator c1 + c2·d + c3·d² is floored here, so 1/att stays finite (at most
#: 10¹²) when a light without constant term (c1 = 0) sits almost on the surface, or c1 is tiny.
MIN_ATTENUATION_DENOMINATOR = 1.0e-12


def _check_intensity(value: float) -> float:
    return check_real("intensity", value, low=0.0, high=MAX_INTENSITY)


@dataclass(frozen=True)
class PointLight:
    """A light at ``position`` shining in every direction, dimmed by 1/(c1 + c2·d + c3·d²).

    ``attenuation`` = (c1, c2, c3), every term >= 0 and not all zero.  (1, 0, 0) is "no
    attenuation"; (0, 0, 1) is the physical 1/d², which the lecture calls too harsh for a monitor.

    >>> from explorer import PointLight
    >>> PointLight(position=(3, 3, 3)).attenuation
    (1.0, 0.0, 0.0)
    >>> PointLight(attenuation=(0, 0, 0))
    Traceback (most recent call last):
    ...
    ValueError: attenuation (c1, c2, c3) must not be all zero (1/(c1 + c2·d + c3·d²) is undefined)
    """

    position: Vector3 = (3.0, 3.0, 3.0)
    color: Vector3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    attenuation: Vector3 = (1.0, 0.0, 0.0)
    enabled: bool = True

    kind: Literal["point"] = "point"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "position", check_vector("position", self.position, max_abs=MAX_COORDINATE))
        set_(self, "color", check_color("color", self.color))
        set_(self, "intensity", _check_intensity(self.intensity))
        att = self.attenuation
        if isinstance(att, (str, bytes)) or not hasattr(att, "__len__") or len(att) != 3:
            raise ValueError(f"attenuation must be three numbers (c1, c2, c3) >= 0, got {shown(att)}")
        att = tuple(check_real(f"attenuation c{i + 1}", v, low=0.0, high=MAX_ATTENUATION)
                    for i, v in enumerate(att))
        if sum(att) == 0.0:
            raise ValueError("attenuation (c1, c2, c3) must not be all zero "
                             "(1/(c1 + c2·d + c3·d²) is undefined)")
        set_(self, "attenuation", att)
        _check_enabled(self.enabled)
        if self.kind != "point":
            raise ValueError(f"kind of a PointLight must be 'point', got {shown(self.kind)}")

    @property
    def radiance(self) -> np.ndarray:
        """I = intensity · color, shape (3,)."""
        return self.intensity * np.asarray(self.color)

    def with_(self, **changes: object) -> PointLight:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class DirectionalLight:
    """A light at infinity: parallel rays travelling along ``direction`` (so l = −direction/|direction|).

    Directional lights have no distance compensation.

    >>> from explorer import DirectionalLight
    >>> DirectionalLight(direction=(0, 0, -2)).to_light
    (0.0, 0.0, 1.0)
    """

    direction: Vector3 = (-1.0, -1.0, -1.0)
    color: Vector3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    enabled: bool = True

    kind: Literal["directional"] = "directional"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "direction", check_vector("direction", self.direction, nonzero=True))
        set_(self, "color", check_color("color", self.color))
        set_(self, "intensity", _check_intensity(self.intensity))
        _check_enabled(self.enabled)
        if self.kind != "directional":
            raise ValueError(f"kind of a DirectionalLight must be 'directional', got {shown(self.kind)}")

    @property
    def radiance(self) -> np.ndarray:
        """I = intensity · color, shape (3,)."""
        return self.intensity * np.asarray(self.color)

    @property
    def to_light(self) -> Vector3:
        """The unit vector l from a surface point towards the light: −direction/|direction|."""
        x, y, z = self.direction
        return unit_vector((-x, -y, -z))

    def with_(self, **changes: object) -> DirectionalLight:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class AmbientLight:
    """The omnidirectional, constant source of the ambient term E_a = I_a·C_d·k_a.

    >>> from explorer import AmbientLight
    >>> AmbientLight().radiance.tolist()
    [1.0, 1.0, 1.0]
    """

    color: Vector3 = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "color", check_color("ambient color", self.color))
        object.__setattr__(self, "intensity", check_real("ambient intensity", self.intensity,
                                                         low=0.0, high=MAX_INTENSITY))

    @property
    def radiance(self) -> np.ndarray:
        """I_a = intensity · color, shape (3,)."""
        return self.intensity * np.asarray(self.color)

    def with_(self, **changes: object) -> AmbientLight:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


Light = PointLight | DirectionalLight

# MAX_LIGHTS (imported above from :mod:`explorer.core.limits`) is the most lights a scene, the page
# and one call of shade() take.


def _check_enabled(value: object) -> None:
    if not isinstance(value, bool):
        raise ValueError(f"enabled must be true or false, got {shown(value)}")


def check_lights(lights: object) -> tuple[Light, ...]:
    """Return ``lights`` as a tuple, checking each is a PointLight or DirectionalLight and that
    there are at most :data:`~explorer.core.limits.MAX_LIGHTS` (positions: anything finite)."""
    if isinstance(lights, (PointLight, DirectionalLight)):
        lights = (lights,)
    if not isinstance(lights, (list, tuple)):
        raise ValueError(f"lights must be a list of PointLight/DirectionalLight, got {shown(lights)}")
    if len(lights) > MAX_LIGHTS:
        raise ValueError(f"lights may hold at most {MAX_LIGHTS} lights, got {len(lights)}")
    for i, light in enumerate(lights):
        if not isinstance(light, (PointLight, DirectionalLight)):
            raise ValueError(f"lights[{i}] must be a PointLight or DirectionalLight, got {shown(light)}")
    return tuple(lights)


def check_scene_lights(lights: object) -> tuple[Light, ...]:
    """:func:`check_lights`, and every point light of a *scene* within
    :data:`~explorer.core.limits.MAX_LIGHT_DISTANCE` of the origin (``shade()`` takes farther ones).

    >>> check_scene_lights([PointLight(position=(0, 0, 2e4))])
    Traceback (most recent call last):
    ...
    ValueError: lights[0] (a point light) must be at most 10000 from the origin, got distance 20000
    """
    out = check_lights(lights)
    for i, light in enumerate(out):
        if isinstance(light, PointLight):
            check_light_distance(f"lights[{i}]", light.position)
    return out
