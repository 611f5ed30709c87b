"""Hypothesis scenes for the property tests (tests/core/test_properties.py, test_compiled.py).

:func:`scenes` gives anything valid (tiny, huge and subnormal numbers, points at a light or the
eye, zero normals, grazing light); :func:`hard_scenes` gives scenes in which every example holds
every edge of the model on purpose and exactly (:data:`EDGES`), with :class:`HardScene` shading
them through ``ex.shade`` (strictly: any floating-point event raises) and through the
independent :class:`helpers.numerics.Reference`.  :data:`MANY`, :data:`SOME` and :data:`HARD` are the
example counts.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import explorer as ex
from explorer.core.models import MODELS  # every registered reflection model

from .numerics import Reference, strict

MANY = settings(max_examples=300, deadline=None)
SOME = settings(max_examples=150, deadline=None)
#: hard scenes hold every edge in every example, so fewer examples reach them all many times
HARD = settings(max_examples=150, deadline=None)


# --- strategies -------------------------------------------------------------------------------

unit = st.floats(0.0, 1.0)
colors = st.tuples(unit, unit, unit) | st.sampled_from([(1.0, 1.0, 1.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.5)])
shininess = st.sampled_from([0.0, 1.0, 2.0, 50.0, 500.0, 1e4, 1e6]) | st.floats(0.0, 1e4)
coordinate = st.floats(-10.0, 10.0) | st.sampled_from([0.0, 1.0, -1.0, 1e-300, 2.0**-1074])
vec3 = st.tuples(coordinate, coordinate, coordinate)
direction = vec3.filter(lambda d: math.hypot(*d) > 0)
attenuation = (st.tuples(st.floats(0, 10), st.floats(0, 10), st.floats(0, 10)).filter(lambda c: sum(c) > 0)
               | st.sampled_from([(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (2.0, 0.0, 0.0), (0.0, 1e6, 0.0),
                                  (1e-300, 0.0, 0.0)]))
intensity = st.floats(0.0, 10.0) | st.sampled_from([0.0, 1.0, 1e6])
materials = st.builds(ex.Material, color=colors, ka=unit, kd=unit, ks=unit, shininess=shininess,
                      specular_color=colors, fresnel=st.booleans(), normalized=st.booleans(),
                      brdf_cos=st.booleans())
point_lights = st.builds(ex.PointLight, position=vec3, color=colors, intensity=intensity,
                         attenuation=attenuation, enabled=st.booleans())
directional_lights = st.builds(ex.DirectionalLight, direction=direction, color=colors, intensity=intensity,
                               enabled=st.booleans())
light_lists = st.lists(point_lights | directional_lights, max_size=4)
viewers = (st.builds(lambda e: {"eye": e}, vec3) | st.builds(lambda d: {"view_direction": d}, direction))
ambients = st.builds(ex.AmbientLight, color=colors, intensity=st.floats(0.0, 2.0))
unit_signed = st.floats(-1.0, 1.0)
normal_entries = (st.floats(-1e3, 1e3) | st.sampled_from([0.0, 1e-200, -1e-200, 1e200, -1e300, 5e-324]))


@st.composite
def scenes(draw, n_max: int = 24):
    """A random scene whose points include the edges: points at a light or at the eye, zero,
    tiny and huge normals, normals at right angles to a light."""
    mat, lights, viewer = draw(materials), draw(light_lists), draw(viewers)
    model = draw(st.sampled_from(MODELS))
    n = draw(st.integers(1, n_max))         # always points (none: test_any_number_of_points)
    points = draw(hnp.arrays(np.float64, (n, 3), elements=coordinate))
    normals = draw(hnp.arrays(np.float64, (n, 3), elements=normal_entries))
    for i in range(n):
        edge = draw(st.sampled_from(["none"] * 4 + ["at light", "at eye", "zero normal", "grazing"]))
        if edge == "at light" and any(lt.kind == "point" for lt in lights):
            points[i] = next(lt.position for lt in lights if lt.kind == "point")
        elif edge == "at eye" and "eye" in viewer:
            points[i] = viewer["eye"]
        elif edge == "zero normal":
            normals[i] = 0.0
        elif edge == "grazing" and lights:
            l = np.array(lights[0].to_light if lights[0].kind == "directional" else
                         np.subtract(lights[0].position, points[i]))
            t = np.cross(l, [0.3, -0.7, 0.2])
            if np.any(t):
                normals[i] = t                                # n·l = 0 (up to rounding)
    return points, normals, mat, lights, viewer, model, draw(ambients)


# --- hard scenes: every edge of the model, exactly, in every scene ------------------------------

#: Row kinds of :func:`hard_scenes`; every scene has each of them at least once.
EDGES = ("generic", "axis normal", "terminator", "terminator ± tiny", "at light", "near light",
         "very near light", "at eye", "zero normal", "subnormal normal", "huge normal", "mirror", "r·v = 0",
         "opposite")
#: Kinds whose point is on the binary grid, so translating the scene by an integer moves it exactly.
ON_GRID = ("generic", "axis normal", "terminator", "terminator ± tiny", "at light", "near light", "at eye",
           "zero normal", "subnormal normal", "huge normal", "mirror", "r·v = 0")

grid = st.integers(-64, 64).map(lambda k: k / 16.0)          # multiples of 1/16 in [−4, 4]: exact
grid3 = st.tuples(grid, grid, grid)
small_ints = st.tuples(*[st.integers(-3, 3)] * 3).filter(any)
hard_shininess = st.sampled_from([0.0, 0.5, 1.0, 2.0, 50.0, 1e4, 1e5, 1e6]) | st.floats(0.0, 1e6)
bright = st.tuples(*[st.floats(0.25, 1.0)] * 3) | st.just((1.0, 1.0, 1.0))


class HardScene(NamedTuple):
    points: np.ndarray
    normals: np.ndarray
    material: ex.Material
    lights: list
    viewer: dict
    model: str
    ambient: ex.AmbientLight
    sharp: np.ndarray          #: rows whose n·l is computed exactly (axis-aligned, ± tiny or zero n)
    kinds: list                #: the EDGES kind of each row

    def shade(self, points=None, normals=None, **changes):
        kw = dict(material=self.material, lights=self.lights, model=self.model, ambient=self.ambient,
                  **self.viewer)
        kw.update(changes)
        viewer = {k: kw.pop(k) for k in ("eye", "view_direction") if k in kw}
        with strict():
            return ex.shade(self.points if points is None else points,
                            self.normals if normals is None else normals,
                            kw.pop("material"), kw.pop("lights"), **viewer, **kw)

    def reference(self, points=None, normals=None, **changes):
        kw = dict(material=self.material, lights=self.lights, model=self.model, ambient=self.ambient,
                  **self.viewer)
        kw.update(changes)
        return Reference(self.points if points is None else points,
                         self.normals if normals is None else normals, kw.pop("material"), kw.pop("lights"),
                         sharp=self.sharp, **kw)


def _unit(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    return a / np.linalg.norm(a)


@st.composite
def hard_scenes(draw, materials=None):
    """A scene whose rows put each edge of the model on purpose (:data:`EDGES`), exactly where
    it can be exact: points, lights and eye on multiples of 1/16, so every L − p and E − p is
    computed without rounding and n·l = 0 *is* 0 for an axis-aligned normal.

    Light 0 is the edge light (on, with a colour): the terminator rows have n·l = 0 exactly for
    it, the "± tiny" rows n·l = ±2^-q·(…) (q up to 1000: just either side), "mirror" rows
    n ∝ l + v (r·v and n·h⃗ at 1, rounding may put them above), "r·v = 0" rows l = n ⟂ v, and
    "opposite" rows |l + v| between 0 and ~1e-6 with n·l > 0 and n·h⃗ > 0 (where Blinn's h⃗ is
    undefined).  "at light" / "at eye" rows sit exactly on a point light (d = 0) or the eye (v
    undefined); "near light" rows 2^-8…2^-32 from a light (exact on the grid), "very near light"
    rows 2^-500 or 2^-1000 (d → 0).  With a directional light 0 and a viewer at infinity, the
    whole view may be opposite the light instead (|l + v| = 0, 1e-9 or 1e-7).  ``kinds`` says
    what each row became: one that cannot be built in this scene (no point light, no eye, l = −v
    for a mirror) is "generic"."""
    edge_light_is_point = draw(st.booleans())
    if edge_light_is_point:
        light0 = ex.PointLight(position=draw(grid3), color=draw(bright), intensity=draw(st.floats(0.25, 2.0)),
                               attenuation=draw(attenuation))
    else:
        zero_axes = draw(st.sets(st.integers(0, 2), min_size=1, max_size=2))
        d = list(draw(small_ints.filter(lambda u: sum(1 for c in u if c) >= 2)))
        for j in zero_axes:
            d[j] = 0
        if not any(d):
            d[min({0, 1, 2} - zero_axes)] = 1
        light0 = ex.DirectionalLight(direction=tuple(float(c) for c in d), color=draw(bright),
                                     intensity=draw(st.floats(0.25, 2.0)))
    others = draw(st.lists(st.builds(ex.PointLight, position=grid3, color=colors, intensity=intensity,
                                     attenuation=attenuation, enabled=st.booleans())
                           | st.builds(ex.DirectionalLight, direction=grid3.filter(any), color=colors,
                                       intensity=intensity, enabled=st.booleans()), max_size=2))
    lights = [light0, *others]
    if draw(st.booleans()):
        viewer = {"eye": draw(grid3)}
    elif not edge_light_is_point and draw(st.booleans()):      # the whole view opposite light 0
        tau = draw(st.sampled_from([0.0, 1e-9, 1e-7]))
        viewer = {"view_direction": tuple(np.asarray(light0.to_light) - tau * np.asarray(draw(small_ints)))}
    else:
        viewer = {"view_direction": draw(grid3.filter(any))}
    mat = draw(materials if materials is not None else st.builds(
        ex.Material, color=colors, ka=unit, kd=unit, ks=unit | st.just(0.5), shininess=hard_shininess,
        specular_color=bright | colors, fresnel=st.booleans(), normalized=st.booleans(),
        brdf_cos=st.booleans()))
    model = draw(st.sampled_from(MODELS))
    kinds = list(EDGES) + draw(st.lists(st.sampled_from(EDGES), max_size=10))
    eye = np.asarray(viewer["eye"]) if "eye" in viewer else None
    v_inf = None if eye is not None else -_unit(viewer["view_direction"])
    points, normals, sharp, built = [], [], [], []   # built: the kind each row became

    def to_light(light, p):                                   # unit l at p (None where undefined)
        if light.kind == "directional":
            return np.asarray(light.to_light)
        t = np.subtract(light.position, p)
        return _unit(t) if t.any() else None

    def to_eye(p):
        if eye is None:
            return v_inf
        t = eye - p
        return _unit(t) if t.any() else None

    for kind in kinds:
        p = np.array(draw(grid3))
        n = np.array(draw(st.tuples(unit_signed, unit_signed, unit_signed)))
        is_sharp = False
        j = draw(st.integers(0, 2))
        if kind == "axis normal":
            n = np.zeros(3)
            n[j] = draw(st.sampled_from([1.0, -1.0, 3.0, -1e-300, 5e-324, 1e300]))
            is_sharp = True
        elif kind in ("terminator", "terminator ± tiny"):
            if light0.kind == "point":
                p[j] = light0.position[j]                     # (L − p)_j = 0 exactly
            else:
                j = draw(st.sampled_from([a for a in range(3) if light0.direction[a] == 0]))
            n = np.zeros(3)
            n[j] = draw(st.sampled_from([1.0, -1.0, 1e-300, 5e-324, 1e300]))
            if kind == "terminator ± tiny":
                n[j] = math.copysign(1.0, n[j])
                n[(j + draw(st.integers(1, 2))) % 3] = draw(st.sampled_from([1.0, -1.0])) * 2.0 ** -draw(
                    st.sampled_from([30, 60, 200, 1000]))
            is_sharp = True
        elif kind == "at light":
            point_lights = [lt for lt in lights if lt.kind == "point"]
            if point_lights:
                p = np.array(draw(st.sampled_from(point_lights)).position)
            else:
                kind = "generic"
        elif kind in ("near light", "very near light"):
            point_lights = [lt for lt in lights if lt.kind == "point"]
            if point_lights:
                # 2^-q·u: exact on the grid for q <= 32; q = 500, 1000 survive only beside a zero
                # coordinate of the light (elsewhere p rounds onto the light: d = 0)
                u = np.array(draw(small_ints), dtype=float)
                p = np.array(draw(st.sampled_from(point_lights)).position) + 2.0 ** -draw(
                    st.sampled_from([8, 20, 32] if kind == "near light" else [500, 1000])) * u
                if draw(st.booleans()):
                    n = -u                                    # facing the light
            else:
                kind = "generic"
        elif kind == "at eye" and eye is not None:
            p = eye.copy()
            l0 = to_light(light0, p)
            n = np.zeros(3) if l0 is None else (np.subtract(light0.position, p) if light0.kind == "point"
                                                else np.asarray(light0.to_light))
        elif kind == "at eye":
            kind = "generic"
        elif kind == "zero normal":
            n = np.zeros(3)
            is_sharp = True
        elif kind == "subnormal normal":
            n = np.array(draw(small_ints), dtype=float) * 5e-324
        elif kind == "huge normal":
            n = n * 1e300
        elif kind == "mirror":
            l0, v = to_light(light0, p), to_eye(p)
            if l0 is not None and v is not None and l0 @ v > -0.99:
                n = l0 + v                                    # n ∝ h⃗: r·v = n·h⃗ = 1
            else:
                kind = "generic"
        elif kind == "r·v = 0" and light0.kind == "point" and eye is not None:
            j = draw(st.integers(0, 2))
            p = np.array(light0.position)
            p[j] = eye[j]                                     # l ∥ e_j, v ⟂ e_j: r·v = 0 exactly
            if p[j] != light0.position[j]:
                n = np.zeros(3)
                n[j] = math.copysign(1.0, light0.position[j] - p[j])
                is_sharp = True
            else:
                kind = "generic"
        elif kind == "r·v = 0":
            kind = "generic"
        elif kind == "opposite":
            w = np.array(draw(small_ints), dtype=float) * 2.0 ** -draw(st.sampled_from([24, 27, 30]))
            if light0.kind == "point" and eye is not None:
                p = (np.asarray(light0.position) + eye) / 2 + w   # l ≈ −v, on a finer grid: exact
            elif light0.kind == "point":
                p = np.asarray(light0.position) + 2 * v_inf + w
            elif eye is not None:
                p = eye + 2 * np.asarray(light0.to_light) + w
            else:
                w = None
            l0, v = (None, None) if w is None else (to_light(light0, p), to_eye(p))
            if l0 is not None and v is not None:
                s = l0 + v
                n = l0 + 0.5 * s / np.linalg.norm(s) if s.any() else l0   # n·l > 0 and n·h⃗ > 0
            else:
                kind = "generic"
        points.append(p)
        normals.append(n)
        sharp.append(is_sharp)
        built.append(kind)
    amb = draw(ambients)
    return HardScene(np.array(points), np.array(normals), mat, lights, viewer, model, amb,
                     np.array(sharp), built)


