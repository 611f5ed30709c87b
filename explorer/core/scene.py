"""A scene: what to shade (mesh), how it reflects (material), what lights it, and who looks.

``Scene`` is an immutable value: the web UI and the lessons make a new one with
:meth:`Scene.with_` for every change, and the renderer caches what does not change between two
scenes (the VTK pipeline for the mesh, per-triangle tables, the visibility buffer).

The same fields are stored in scene files (TOML), see :mod:`explorer.io.scenefile`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any, Literal

import numpy as np

from .lights import AmbientLight, Light, check_scene_lights
from .limits import check_resolution, check_scene_point, check_view_size
from .material import Material
from .models import MODELS, reflection_model
from .plan import ShadingPlan, plan
from .validation import Vector3, check_choice, check_real, check_vector, shown

Viewer = Literal["local", "infinite"]
Shading = Literal["flat", "vertex", "pixel"]
Display = Literal["clamp", "tonemap", "srgb", "exposure", "tonemap-srgb"]

VIEWERS: tuple[str, ...] = ("local", "infinite")
SHADINGS: tuple[str, ...] = ("flat", "vertex", "pixel")
#: How linear E becomes 8-bit codes (:mod:`explorer.renderer.frame`): cut at 1; tone-mapped to the
#: frame's own white point; cut and sRGB-encoded; tone-mapped to a fixed white point (an exposure:
#: a brighter scene looks brighter, for comparing); tone-mapped to the frame's white, then encoded.
DISPLAYS: tuple[str, ...] = ("clamp", "tonemap", "srgb", "exposure", "tonemap-srgb")

#: Built-in meshes by name (see :mod:`explorer.renderer.meshes`); ``resolution`` means, per mesh:
#: sphere → theta = phi resolution; icosphere → subdivisions; torus → segments around the ring;
#: plane → cells along each side; cylinder → facets; the PyVista example meshes ignore it.
#: Closest and farthest camera distance from the focal point when zooming or switching projection.
DISTANCE_RANGE = (0.05, 1.0e3)

BUILTIN_MESHES: tuple[str, ...] = ("sphere", "icosphere", "torus", "plane", "cube", "cylinder",
                                   "airplane", "nut", "ant", "hills")


@dataclass(frozen=True)
class MeshSpec:
    """A mesh by name (a built-in, with its resolution) or by file path (any format PyVista reads).

    The resolution's range depends on the mesh (:data:`explorer.core.limits.RESOLUTION_RANGES`).

    >>> MeshSpec("sphere", resolution=32)
    MeshSpec(name='sphere', resolution=32, path=None)
    >>> MeshSpec("sphere", resolution=2048)
    Traceback (most recent call last):
    ...
    ValueError: sphere resolution (θ = φ resolution) must be a whole number in [1, 512], got 2048
    """

    name: str = "sphere"
    resolution: int | None = None
    path: str | None = None

    def __post_init__(self) -> None:
        if self.path is not None:
            path = os.fspath(self.path) if isinstance(self.path, os.PathLike) else self.path
            if not isinstance(path, str) or not path:
                raise ValueError(f"mesh path must be a non-empty string, got {shown(self.path)}")
            object.__setattr__(self, "path", path)
            object.__setattr__(self, "name", "file")
        else:
            check_choice("mesh name", self.name, BUILTIN_MESHES)
        if self.resolution is not None:
            check_resolution(self.name, self.resolution)


@dataclass(frozen=True)
class Camera:
    """A pinhole (or parallel) camera with PyVista's fields.

    ``view_angle`` is the vertical field of view in degrees (VTK's convention); with
    ``parallel_projection`` the visible height is 2·``parallel_scale``.  Position and focal point
    stay within ±:data:`explorer.core.limits.MAX_SCENE_COORDINATE`.

    >>> Camera(position=(0, 0, 5)).direction
    (0.0, 0.0, -1.0)
    """

    position: Vector3 = (0.0, 0.0, 5.0)
    focal_point: Vector3 = (0.0, 0.0, 0.0)
    view_up: Vector3 = (0.0, 1.0, 0.0)
    view_angle: float = 30.0
    parallel_projection: bool = False
    parallel_scale: float = 1.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "position", check_scene_point("camera position", self.position))
        set_(self, "focal_point", check_scene_point("camera focal_point", self.focal_point))
        set_(self, "view_up", check_vector("camera view_up", self.view_up, nonzero=True))
        set_(self, "view_angle", check_real("camera view_angle", self.view_angle, low=0.0,
                                            high=179.0, low_open=True))
        set_(self, "parallel_scale", check_real("camera parallel_scale", self.parallel_scale,
                                                low=0.0, low_open=True))
        if not isinstance(self.parallel_projection, bool):
            raise ValueError("camera parallel_projection must be true or false, "
                             f"got {shown(self.parallel_projection)}")
        d = [f - p for f, p in zip(self.focal_point, self.position, strict=True)]
        if math.hypot(*d) == 0.0:
            raise ValueError("camera position and focal_point must differ")
        cross = (d[1] * self.view_up[2] - d[2] * self.view_up[1],
                 d[2] * self.view_up[0] - d[0] * self.view_up[2],
                 d[0] * self.view_up[1] - d[1] * self.view_up[0])
        if math.hypot(*cross) == 0.0:
            raise ValueError("camera view_up must not be parallel to the viewing direction")

    @property
    def direction(self) -> Vector3:
        """Unit direction of projection (from position towards focal point)."""
        d = [f - p for f, p in zip(self.focal_point, self.position, strict=True)]
        n = math.hypot(*d)
        return tuple(x / n for x in d)  # type: ignore[return-value]

    @classmethod
    def from_pyvista(cls, camera: Any) -> Camera:
        """Copy the fields of a ``pyvista.Camera`` (or any object with the same attributes)."""
        return cls(position=tuple(camera.position), focal_point=tuple(camera.focal_point),
                   view_up=tuple(camera.up), view_angle=float(camera.view_angle),
                   parallel_projection=bool(camera.parallel_projection),
                   parallel_scale=float(camera.parallel_scale))

    def with_(self, **changes: object) -> Camera:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    # --- moves: every orbit, zoom and projection switch of the explorer is one of these ---------

    def orbit(self, azimuth: float, elevation: float) -> Camera:
        """Turned about the focal point by ``azimuth`` and ``elevation`` degrees (VTK's sense):
        azimuth about view-up, elevation about the camera's right axis (view-up turns with it,
        so the camera can go over the top without a flip).

        >>> c = Camera(position=(0, 0, 5)).orbit(90.0, 0.0)
        >>> [round(x, 9) + 0.0 for x in c.position]
        [5.0, 0.0, 0.0]
        """
        focal = np.asarray(self.focal_point)
        offset = np.asarray(self.position) - focal
        right = _unit(np.cross(-offset, _unit(np.asarray(self.view_up))))
        up = _unit(np.cross(right, -offset))            # orthogonal view-up
        offset = _rotate(offset, up, azimuth)            # VTK's Azimuth: right-handed about view-up
        right = _rotate(right, up, azimuth)
        offset = _rotate(offset, right, -elevation)      # VTK's Elevation: positive moves the camera up
        up = _rotate(up, right, -elevation)
        return self.with_(position=tuple(float(x) for x in focal + offset),
                          view_up=tuple(float(x) for x in up))

    def dolly(self, factor: float) -> Camera:
        """``factor`` times closer (perspective: the distance to the focal point within
        :data:`DISTANCE_RANGE`; parallel: the visible height, down to 10⁻³).

        >>> Camera(position=(0, 0, 5)).dolly(2.0).position
        (0.0, 0.0, 2.5)
        """
        if self.parallel_projection:
            return self.with_(parallel_scale=max(self.parallel_scale / factor, 1e-3))
        focal = np.asarray(self.focal_point)
        offset = np.asarray(self.position) - focal
        distance = float(np.linalg.norm(offset))
        new = min(max(distance / factor, DISTANCE_RANGE[0]), DISTANCE_RANGE[1])
        return self.with_(position=tuple(float(x) for x in focal + offset * (new / distance)))

    def with_projection(self, *, parallel: bool) -> Camera:
        """Perspective ⇄ parallel projection, keeping the object's size on screen: the parallel
        scale is half the visible height at the focal point, d·tan(view_angle/2), and back."""
        focal = np.asarray(self.focal_point)
        offset = np.asarray(self.position) - focal
        distance = float(np.linalg.norm(offset))
        half = math.tan(math.radians(self.view_angle) / 2.0)
        if parallel:
            return self.with_(parallel_projection=True, parallel_scale=distance * half)
        new = min(max(self.parallel_scale / half, DISTANCE_RANGE[0]), DISTANCE_RANGE[1])
        return self.with_(parallel_projection=False,
                          position=tuple(float(x) for x in focal + offset * (new / distance)))

    def for_viewer(self, viewer: str) -> Camera:
        """The camera a ``viewer`` calls for: a viewer at infinity sees in parallel projection (v
        is the same everywhere), a local one in perspective.  Unchanged if it already does."""
        parallel = check_choice("viewer", viewer, VIEWERS) == "infinite"
        return self if self.parallel_projection == parallel else self.with_projection(parallel=parallel)


def _rotate(v: np.ndarray, axis: np.ndarray, degrees: float) -> np.ndarray:
    """Rodrigues' rotation of v about the unit ``axis``."""
    t = math.radians(degrees)
    c, s = math.cos(t), math.sin(t)
    return v * c + np.cross(axis, v) * s + axis * (axis @ v) * (1.0 - c)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class ViewOptions:
    """How a scene is shown: shading frequency, the reflection models side by side, size, display.

    ``blinn_exponent``: "same" uses the material's h for Blinn-Phong too; "matched" fits the
    Blinn exponent so that the highlight has Phong's size
    (see :func:`explorer.core.shading.matched_blinn_exponent`).  ``size`` = (width, height) of each
    view, each side in :data:`explorer.core.limits.VIEW_SIDE_RANGE`.
    """

    shading: Shading = "pixel"
    models: tuple[str, ...] = ("phong", "blinn-phong")
    size: tuple[int, int] = (512, 512)
    display: Display = "clamp"
    blinn_exponent: Literal["same", "matched"] = "same"

    def __post_init__(self) -> None:
        check_choice("shading", self.shading, SHADINGS)
        check_choice("display", self.display, DISPLAYS)
        check_choice("blinn_exponent", self.blinn_exponent, ("same", "matched"))
        models = self.models
        if isinstance(models, str) or not isinstance(models, (list, tuple)) \
                or not 1 <= len(models) <= 2:
            raise ValueError(f"models must list one or two of {MODELS!r}, got {shown(models)}")
        for m in models:
            check_choice("models entry", m, MODELS)
        if len(set(models)) < len(models):
            raise ValueError(f"models must list different models (each is shown once), got {shown(models)}")
        object.__setattr__(self, "models", tuple(models))
        object.__setattr__(self, "size", check_view_size(self.size))


@dataclass(frozen=True)
class Scene:
    """Everything needed to render: mesh, material, lights, ambient light, camera and viewer.

    ``mesh`` is a :class:`MeshSpec` (kept in scene files) or a PyVista mesh (in code only: such a
    scene renders but cannot be saved); a string is a built-in name (``"torus"``) or, if it
    looks like one (``"bunny.stl"``), a file path.
    ``viewer="local"``: v points from each surface point to the camera position;
    ``viewer="infinite"``: v = −(direction of projection) everywhere (Blinn's observer at infinity).
    """

    mesh: Any = field(default_factory=MeshSpec)
    material: Material = field(default_factory=Material)
    lights: tuple[Light, ...] = ()
    ambient: AmbientLight = field(default_factory=AmbientLight)
    camera: Camera = field(default_factory=Camera)
    viewer: Viewer = "local"
    view: ViewOptions = field(default_factory=ViewOptions)

    def __post_init__(self) -> None:
        if not isinstance(self.material, Material):
            raise ValueError(f"material must be an explorer.Material, got {shown(self.material)}")
        if not isinstance(self.ambient, AmbientLight):
            raise ValueError(f"ambient must be an explorer.AmbientLight, got {shown(self.ambient)}")
        object.__setattr__(self, "lights", check_scene_lights(self.lights))
        if not isinstance(self.camera, Camera):
            if all(hasattr(self.camera, a) for a in ("position", "focal_point", "up")):
                object.__setattr__(self, "camera", Camera.from_pyvista(self.camera))
            else:
                raise ValueError(f"camera must be an explorer.Camera or pyvista.Camera, "
                                 f"got {shown(self.camera)}")
        check_choice("viewer", self.viewer, VIEWERS)
        if not isinstance(self.view, ViewOptions):
            raise ValueError(f"view must be an explorer.ViewOptions, got {shown(self.view)}")
        object.__setattr__(self, "mesh", _check_mesh(self.mesh))

    def with_(self, **changes: object) -> Scene:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def view_kwargs(self) -> dict[str, Any]:
        """The viewer as keyword arguments for :func:`explorer.shade`: ``eye=`` or ``view_direction=``."""
        if self.viewer == "local":
            return {"eye": self.camera.position}
        return {"view_direction": self.camera.direction}

    def material_for(self, model: str) -> Material:
        """The material shaded with ``model``: with ``view.blinn_exponent == "matched"`` a model
        that has a :attr:`~explorer.core.models.ReflectionModel.matched_exponent` (Blinn-Phong:
        :func:`~explorer.core.shading.matched_blinn_exponent`) uses h' instead of h (the highlight
        as large as Phong's); a Fresnel model has W(α) (:meth:`ReflectionModel.material
        <explorer.core.models.ReflectionModel.material>`).

        >>> s = Scene(material=Material(shininess=50.0), view=ViewOptions(blinn_exponent="matched"))
        >>> s.material_for("phong").shininess, round(s.material_for("blinn-phong").shininess)
        (50.0, 201)
        """
        entry = reflection_model(model)
        material = entry.material(self.material)
        if entry.matched_exponent is not None and self.view.blinn_exponent == "matched":
            return material.with_(shininess=entry.matched_exponent(material.shininess))
        return material

    def plan(self, model: str = "phong") -> ShadingPlan:
        """What shading this scene with ``model`` computes (:func:`explorer.plan` with the scene's
        material for that model, lights, ambient light and viewer) — the renderer, the probe, the
        formula card and the lessons all read this one plan.

        >>> print(Scene(lights=()).plan().summary()[0])
        model: phong; terms: E_a
        >>> s = Scene()
        >>> s.plan("blinn-phong") is s.with_(mesh="cube").plan("blinn-phong")   # the same inputs
        True
        """
        return _plan(self.material_for(model), self.lights, self.ambient, model,
                     tuple(self.view_kwargs().items()))


@lru_cache(maxsize=64)
def _plan(material: Material, lights: tuple[Any, ...], ambient: AmbientLight, model: str,
          viewer: tuple[tuple[str, Any], ...]) -> ShadingPlan:
    """:func:`explorer.plan` of these inputs, kept for the next caller: the renderer, the page's
    tint, the probe and the cards of one change all ask for the same plan (value types, hashable)."""
    return plan(material, lights, ambient=ambient, model=model, **dict(viewer))


def _check_mesh(mesh: Any) -> Any:
    """A MeshSpec; a built-in name or a file path becomes one; a PyVista/VTK mesh stays as it is."""
    if isinstance(mesh, MeshSpec):
        return mesh
    if isinstance(mesh, os.PathLike):
        return MeshSpec(path=mesh)
    if isinstance(mesh, str):
        if mesh in BUILTIN_MESHES or not ("/" in mesh or os.sep in mesh or os.path.splitext(mesh)[1]):
            return MeshSpec(mesh)
        return MeshSpec(path=mesh)
    if hasattr(mesh, "n_points") or hasattr(mesh, "GetNumberOfPoints"):
        return mesh
    raise ValueError("mesh must be a MeshSpec, a built-in name (" + ", ".join(BUILTIN_MESHES)
                     + f"), a mesh file path or a PyVista mesh, got {shown(mesh)}")
