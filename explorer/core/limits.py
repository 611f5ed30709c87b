"""What the explorer accepts, from any route: one table of limits.

A scene reaches the explorer through a scene file, a link, an upload, a lesson, the command line
or the page's controls.  Every route ends in the core's value types (:class:`~explorer.MeshSpec`,
:class:`~explorer.ViewOptions`, :class:`~explorer.Camera`, the scene's lights), and those check
the numbers below; the page's controls (:mod:`explorer.web.session.state`, the sliders of
:mod:`explorer.web.page.controls`) use the same numbers, so a scene that loads never has a control out
of range.

========================= ============================ ============================================
what                      allowed                      why this bound
========================= ============================ ============================================
sphere resolution         1 … 512   (522k triangles)   the study renders 384 (293k triangles)
torus resolution          3 … 600   (358k)             the study and its reference use 548 (299k)
plane resolution          1 … 512   (524k)             the accuracy reference uses 256
cylinder resolution       3 … 1024  (4k)               the accuracy reference uses 1024
icosphere subdivisions    1 … 7     (328k)             8 would be 1.3M triangles
other meshes' resolution  1 … 1024                     ignored by them (cube, examples, files)
view size (each side)     16 … 2048 (non-square ok)    a 4K or HiDPI screen; 4096² took GBs
lights                    at most 4                    the page's four slots; nothing uses more
camera coordinates        |x| ≤ 10⁴                    scenes are a few units across
point-light distance      |position| ≤ 10⁴             the page's distance d
triangles (mesh files)    at most 1 000 000            the built-ins at their limits stay below
========================= ============================ ============================================

These are limits for *scenes*.  :func:`explorer.shade` takes raw arrays and light objects and
keeps accepting coordinates up to :data:`explorer.core.validation.MAX_COORDINATE` (10¹⁵⁰): the hard
cases of the shading core are tested there.

A sphere of resolution 1 or 2 is drawn as 3 (as always); its range starts at 1 because scene
files and lessons check ``resolution`` on its own before the mesh's name, i.e. against the default
mesh, the sphere — and lessons use a plane of resolution 1.

>>> resolution_range("sphere")
(1, 512)
>>> check_resolution("sphere", 2048)
Traceback (most recent call last):
...
ValueError: sphere resolution (θ = φ resolution) must be a whole number in [1, 512], got 2048
"""

from __future__ import annotations

import math
from typing import Any

from .validation import Vector3, check_vector, shown

#: Resolution range per built-in mesh that uses it (meaning: :data:`RESOLUTION_MEANING`).
RESOLUTION_RANGES: dict[str, tuple[int, int]] = {"sphere": (1, 512), "icosphere": (1, 7),
                                                 "torus": (3, 600), "plane": (1, 512),
                                                 "cylinder": (3, 1024)}
#: What the resolution counts, per mesh (see :mod:`explorer.renderer.meshes`).
RESOLUTION_MEANING: dict[str, str] = {"sphere": "θ = φ resolution", "icosphere": "subdivisions",
                                      "torus": "segments around the ring",
                                      "plane": "cells along each side", "cylinder": "facets"}
#: The resolution of a mesh that ignores it (cube, PyVista's examples, mesh files).
OTHER_RESOLUTION_RANGE: tuple[int, int] = (1, 1024)
#: Pixels per side of each view (width and height alike; they may differ).
VIEW_SIDE_RANGE: tuple[int, int] = (16, 2048)
#: Lights in a scene (and in one call of :func:`explorer.shade`).
MAX_LIGHTS = 4
#: Largest |coordinate| of the camera's position and focal point in a scene.
MAX_SCENE_COORDINATE = 1.0e4
#: Largest distance of a point light from the origin in a scene.
MAX_LIGHT_DISTANCE = 1.0e4
#: Most triangles of a mesh file (the built-ins at their largest resolution have fewer).
MAX_TRIANGLES = 1_000_000

#: Relative slack of the distance check: d·u with a unit u computed from angles can come out
#: an ulp longer than d, and the page places lights that way.
_ROUNDING = 1e-12


def resolution_range(name: str) -> tuple[int, int]:
    """The allowed resolution of mesh ``name`` ("file" and meshes that ignore it: the wide range).

    >>> resolution_range("icosphere"), resolution_range("cube")
    ((1, 7), (1, 1024))
    """
    return RESOLUTION_RANGES.get(name, OTHER_RESOLUTION_RANGE) if isinstance(name, str) \
        else OTHER_RESOLUTION_RANGE


def check_resolution(name: str, value: Any) -> int:
    """Return ``value`` if it is a whole number in the range of mesh ``name``, else raise ValueError.

    >>> check_resolution("torus", 548)
    548
    """
    low, high = resolution_range(name)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        meaning = RESOLUTION_MEANING.get(name, "ignored by this mesh")
        raise ValueError(f"{name} resolution ({meaning}) must be a whole number in [{low}, {high}], "
                         f"got {shown(value)}")
    return value


def check_view_size(value: Any) -> tuple[int, int]:
    """Return ``value`` as (width, height), each a whole number in :data:`VIEW_SIDE_RANGE`.

    >>> check_view_size([1000, 300])
    (1000, 300)
    >>> check_view_size((4096, 4096))
    Traceback (most recent call last):
    ...
    ValueError: size must be (width, height), whole numbers in [16, 2048], got (4096, 4096)
    """
    low, high = VIEW_SIDE_RANGE
    if not isinstance(value, (list, tuple)) or len(value) != 2 or any(
            isinstance(s, bool) or not isinstance(s, int) or not low <= s <= high for s in value):
        raise ValueError(f"size must be (width, height), whole numbers in [{low}, {high}], "
                         f"got {shown(value)}")
    return int(value[0]), int(value[1])


def check_scene_point(name: str, value: Any) -> Vector3:
    """A camera position or focal point: three finite numbers, each |x| ≤ :data:`MAX_SCENE_COORDINATE`.

    >>> check_scene_point("camera position", (0, 0, 1e308))
    Traceback (most recent call last):
    ...
    ValueError: camera position[2] must be a number in [-10000, 10000], got 1e+308
    """
    return check_vector(name, value, max_abs=MAX_SCENE_COORDINATE)


def check_light_distance(name: str, position: Vector3) -> Vector3:
    """Refuse a point light farther than :data:`MAX_LIGHT_DISTANCE` from the origin.

    >>> check_light_distance("lights[0]", (2.0e4, 0.0, 0.0))
    Traceback (most recent call last):
    ...
    ValueError: lights[0] (a point light) must be at most 10000 from the origin, got distance 20000
    """
    distance = math.hypot(*position)
    if distance > MAX_LIGHT_DISTANCE * (1.0 + _ROUNDING):
        raise ValueError(f"{name} (a point light) must be at most {MAX_LIGHT_DISTANCE:g} from the "
                         f"origin, got distance {distance:g}")
    return position


def builtin_triangles(name: str, resolution: int) -> int | None:
    """Triangles of built-in mesh ``name`` at ``resolution`` (None: it does not depend on it).

    >>> builtin_triangles("sphere", 384), builtin_triangles("torus", 548)
    (293376, 298662)
    """
    counts = {"sphere": lambda r: 2 * r * (r - 2), "icosphere": lambda r: 20 * 4 ** r,
              "torus": lambda r: 2 * (r - 1) * (max(3, r // 2) - 1), "plane": lambda r: 2 * r * r,
              "cylinder": lambda r: 4 * r - 4}
    count = counts.get(name)
    return None if count is None else count(resolution)
