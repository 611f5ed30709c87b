"""The fixed study behind ``explorer bench``: which scenes, which meshes, how each frame is timed.

Sections (each a list of rows in :attr:`StudyResult.records`, columns in
:data:`explorer.study.report.COLUMNS`):

1. ``frontier`` — a UV sphere and a torus from a few dozen to ~300k triangles, each drawn flat,
   per-vertex and per-pixel (Phong, two point lights, local viewer); error against the analytic
   reference (:func:`explorer.reference.reference`, statistics from :func:`explorer.compare.compare`)
   and time per frame;
2. ``models`` — Phong vs Blinn-Phong per pixel, with point lights and a local viewer (h per
   pixel) and with directional lights and the viewer at infinity (Blinn's constant h);
3. ``savings`` — per-pixel Blinn-Phong with one simplification at a time (k_s = 0, attenuation
   (1, 0, 0), a zero-intensity light, constant h) against the full computation;
4. ``growth`` — per-vertex and per-pixel shading time as the window (and so the number of covered
   pixels) grows, at a fixed mesh; together with section 1 it shows the crossover;
5. ``vtk`` — the same scene lit by VTK itself (:mod:`explorer.study.baseline`).

**How a frame is timed** (the renderer caches per mesh, camera and window size):

- *frame*: the wall-clock time of one ``Renderer.render`` call after the camera moved — every
  timed frame uses a camera orbited to a position no recent frame used (steps of
  :data:`ORBIT_STEP_DEGREES`), so it rasterizes, reconstructs and shades anew (what dragging the
  view costs; checked: a frame that hit the cache raises); ``shade`` is the renderer's own
  ``frame.timings["shade"]`` in those calls;
- *re-shade*: the wall-clock time of a ``render`` call with the same camera and a slightly
  different k_d (what a slider move costs: the visibility buffer and reconstruction are reused);
- before timing, one untimed frame builds the mesh, its tables and its VTK actor (a resolution
  change is not what is measured), and that frame's error is the one reported;
- cases compared with each other (sections 2–3) are interleaved round-robin, so that load from
  other processes on a shared machine spreads evenly over them.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..lights import DirectionalLight, PointLight
from ..material import Material
from ..scene import Camera, MeshSpec, Scene
from .timing import Timing

#: Degrees the camera orbits between two timed frames (small: the image barely changes).
ORBIT_STEP_DEGREES = 0.1

#: k_d changes by this relative amount between two re-shade frames.
RESHADE_STEP = 1.0e-4


@dataclass(frozen=True)
class StudyConfig:
    """What the study measures; :data:`FULL` and :data:`QUICK` are the two fixed studies."""

    size: tuple[int, int] = (512, 512)
    repeats: int = 11
    sphere_resolutions: tuple[int, ...] = (6, 12, 24, 48, 96, 192, 288, 384)    # 48 … 294k triangles
    torus_resolutions: tuple[int, ...] = (8, 16, 32, 64, 128, 256, 400, 548)   # 64 … 300k triangles
    mid_resolution: int = 96            # the sphere of sections 2–4 (~18k triangles)
    growth_sizes: tuple[int, ...] = (128, 256, 384, 512, 768, 1024)
    vtk_resolutions: tuple[int, ...] = (24, 96, 384)
    quick: bool = False

    def steps(self) -> int:
        """How many progress-bar steps the study takes."""
        frontier = 3 * (len(self.sphere_resolutions) + len(self.torus_resolutions))
        return frontier + 4 + 5 + 2 * len(self.growth_sizes) + len(self.vtk_resolutions)


FULL = StudyConfig()
QUICK = StudyConfig(size=(160, 160), repeats=3, sphere_resolutions=(8, 24, 64),
                    torus_resolutions=(8, 24, 64), mid_resolution=32, growth_sizes=(96, 160),
                    vtk_resolutions=(32,), quick=True)


@dataclass
class StudyResult:
    """The rows of every section, the facts about the run, and the images of the VTK comparison."""

    config: StudyConfig
    records: list[dict[str, Any]] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)
    images: dict[str, np.ndarray] = field(default_factory=dict)


# --- the scenes -----------------------------------------------------------------------------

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


def orbit(camera: Camera, degrees: float) -> Camera:
    """``camera`` turned by ``degrees`` about the view-up axis through its focal point."""
    f = np.asarray(camera.focal_point)
    axis = np.asarray(camera.view_up) / np.linalg.norm(camera.view_up)
    p = np.asarray(camera.position) - f
    a = math.radians(degrees)
    p = p * math.cos(a) + np.cross(axis, p) * math.sin(a) + axis * (axis @ p) * (1.0 - math.cos(a))
    return camera.with_(position=tuple(float(x) for x in f + p))


# --- timing frames --------------------------------------------------------------------------

class _OrbitSteps:
    """Orbit positions 1, 2, …, :data:`ORBIT_POSITIONS`, 1, 2, … — one per timed frame, so two
    timed frames never share a camera within the renderer's cache of recent visibility buffers."""

    def __init__(self) -> None:
        self._next = 0
        self._lock = threading.Lock()

    def __call__(self) -> int:
        with self._lock:
            self._next = self._next % ORBIT_POSITIONS + 1
            return self._next


#: How many distinct orbit positions the timed frames cycle through (≫ the renderer's cache).
ORBIT_POSITIONS = 97

next_orbit_step = _OrbitSteps()


def frame_sample(renderer: Any, scene: Scene, shading: str, model: str,
                 size: tuple[int, int]) -> tuple[float, float]:
    """(wall seconds, shade seconds) of one frame after the camera moved to a new orbit position."""
    moved = scene.with_(camera=orbit(scene.camera, ORBIT_STEP_DEGREES * next_orbit_step()))
    t0 = time.perf_counter()
    frame = renderer.render(moved, shading=shading, model=model, window_size=size)
    wall = time.perf_counter() - t0
    if frame.timings["raster"] <= 0.0:
        raise RuntimeError("a frame after a camera move reused a cached visibility buffer; "
                           "its time would not be a full frame")
    return wall, frame.timings["shade"]


def reshade_sample(renderer: Any, scene: Scene, shading: str, model: str, size: tuple[int, int],
                   step: int) -> float:
    """Wall seconds of one ``render`` with the camera unchanged and k_d nudged (a slider move)."""
    m = scene.material
    nudged = scene.with_(material=m.with_(kd=m.kd * (1.0 - RESHADE_STEP * (step % 7 + 1))))
    t0 = time.perf_counter()
    frame = renderer.render(nudged, shading=shading, model=model, window_size=size)
    wall = time.perf_counter() - t0
    if frame.timings["raster"] > 0.0:
        raise RuntimeError("a re-shade frame rasterized again; its time would not be a re-shade")
    return wall


def time_cases(renderer: Any, cases: dict[Any, tuple[Scene, str, str]], size: tuple[int, int],
               repeats: int, *, reshade: bool = True,
               tick: Callable[[], None] = lambda: None) -> dict[Any, dict[str, float]]:
    """Time each case ``name → (scene, shading, model)``, interleaved round-robin.

    Returns ``name → {frame_ms…, shade_ms…, reshade_ms…}`` (median, min, max over ``repeats``).
    One untimed frame per case first (mesh tables, VTK actor), and again before the re-shade
    rounds (their visibility buffer).  ``tick`` runs after every round (the live panel reports
    progress and may stop there).  At most 6 cases (the renderer keeps 6 visibility buffers).
    """
    if len(cases) > 6:
        raise ValueError(f"time at most 6 cases together, got {len(cases)}")
    for scene, shading, model in cases.values():
        renderer.render(scene, shading=shading, model=model, window_size=size)
    frames: dict[Any, list[tuple[float, float]]] = {name: [] for name in cases}
    for _ in range(repeats):
        for name, (scene, shading, model) in cases.items():
            frames[name].append(frame_sample(renderer, scene, shading, model, size))
        tick()
    reshades: dict[Any, list[float]] = {name: [] for name in cases}
    if reshade:
        for scene, shading, model in cases.values():
            renderer.render(scene, shading=shading, model=model, window_size=size)
        for k in range(repeats):
            for name, (scene, shading, model) in cases.items():
                reshades[name].append(reshade_sample(renderer, scene, shading, model, size, k))
            tick()
    out = {}
    for name in cases:
        cols = {**Timing.of(w for w, _ in frames[name]).as_columns("frame"),
                **Timing.of(s for _, s in frames[name]).as_columns("shade")}
        if reshade:
            cols.update(Timing.of(reshades[name]).as_columns("reshade"))
        out[name] = cols
    return out


# --- the study ------------------------------------------------------------------------------

def mesh_counts(scene: Scene, frame: Any) -> dict[str, int]:
    """Triangles and vertices of the mesh; covered pixels and the points a shading mode shades."""
    from ..meshes import build_mesh

    mesh = build_mesh(scene.mesh)
    corners = np.asarray(mesh.faces).reshape(-1, 4)[:, 1:]
    seen = np.unique(frame.ids[frame.mask])
    shaded = {"flat": seen.size, "vertex": np.unique(corners[seen]).size,
              "pixel": int(frame.mask.sum())}[frame.shading]
    return {"triangles": int(mesh.n_cells), "vertices": int(mesh.n_points),
            "covered_pixels": int(frame.mask.sum()), "shaded_points": int(shaded)}


def error_columns(frame: Any, ref: Any) -> dict[str, float]:
    """Mean, p99 and max error in 8-bit levels over the pixels both images cover."""
    from ..compare import compare

    stats = compare(frame, ref)
    return {"err_mean": float(stats.mean_levels), "err_p99": float(stats.p99_levels),
            "err_max": float(stats.max_levels)}


class Study:
    """Runs the sections of a :class:`StudyConfig` on one :class:`~explorer.render.Renderer`."""

    def __init__(self, config: StudyConfig, progress: Callable[[str], None] = lambda label: None) -> None:
        from ..render import Renderer

        self.config = config
        self.renderer = Renderer()
        self.progress = progress
        self.result = StudyResult(config=config)

    def run(self) -> StudyResult:
        try:
            for surface, resolutions in (("sphere", self.config.sphere_resolutions),
                                         ("torus", self.config.torus_resolutions)):
                self.frontier(surface, resolutions)
            self.models()
            self.savings()
            self.growth()
            from .baseline import vtk_section

            vtk_section(self)
        finally:
            self.renderer.close()
        return self.result

    def add(self, **row: Any) -> None:
        self.result.records.append(row)

    def frontier(self, surface: str, resolutions: Sequence[int]) -> None:
        """Error vs time for each shading mode over ``resolutions`` (one reference per surface)."""
        from ..reference import reference

        size, repeats = self.config.size, self.config.repeats
        ref = None
        for res in resolutions:
            scene = study_scene(surface, res)
            if ref is None:
                ref = reference(scene, model="phong", window_size=size)
            for shading in ("flat", "vertex", "pixel"):
                frame = self.renderer.render(scene, shading=shading, model="phong", window_size=size)
                timing = time_cases(self.renderer, {"case": (scene, shading, "phong")}, size,
                                    repeats)["case"]
                self.add(section="frontier", surface=surface, shading=shading, model="phong",
                         resolution=res, width=size[0], height=size[1], repeats=repeats,
                         **mesh_counts(scene, frame), **timing, **error_columns(frame, ref))
                self.progress(f"frontier {surface} r={res} {shading}")

    def models(self) -> None:
        """Phong vs Blinn-Phong, per pixel, with h per pixel and with Blinn's constant h."""
        base = study_scene("sphere", self.config.mid_resolution)
        conditions = {
            "point lights, local viewer": base,
            "directional lights, viewer at infinity": base.with_(
                lights=directional_lights("sphere"), viewer="infinite"),
        }
        cases = {(cond, model): (scene, "pixel", model) for cond, scene in conditions.items()
                 for model in ("phong", "blinn-phong")}
        self._compare_cases("models", cases, lambda key: {"variant": key[0], "model": key[1]})

    def savings(self) -> None:
        """What each of the plan's shortcuts saves against the full computation."""
        full = study_scene("sphere", self.config.mid_resolution).with_(
            lights=point_lights("sphere", attenuation=(1.0, 0.1, 0.02)))
        key, fill = full.lights
        variants = {
            "full computation": full,
            "k_s = 0": full.with_(material=full.material.with_(ks=0.0)),
            "attenuation (1, 0, 0)": full.with_(lights=point_lights("sphere")),
            "light 2 at zero intensity": full.with_(lights=(key, fill.with_(intensity=0.0))),
            "constant h (directional lights, viewer at infinity)": full.with_(
                lights=directional_lights("sphere"), viewer="infinite"),
        }
        cases = {name: (scene, "pixel", "blinn-phong") for name, scene in variants.items()}
        self._compare_cases("savings", cases, lambda name: {"variant": name, "model": "blinn-phong"})

    def _compare_cases(self, section: str, cases: dict[Any, tuple[Scene, str, str]],
                       labels: Callable[[Any], dict[str, str]]) -> None:
        size, repeats = self.config.size, self.config.repeats
        timings = time_cases(self.renderer, cases, size, repeats)
        for key, (scene, shading, model) in cases.items():
            frame = self.renderer.render(scene, shading=shading, model=model, window_size=size)
            self.add(section=section, surface="sphere", shading=shading,
                     resolution=self.config.mid_resolution, width=size[0], height=size[1],
                     repeats=repeats, **labels(key), **mesh_counts(scene, frame), **timings[key])
            self.progress(f"{section}: {labels(key)['variant']} {model}")

    def growth(self) -> None:
        """Per-vertex and per-pixel time as the covered pixels grow (window sizes), fixed mesh."""
        scene = study_scene("sphere", self.config.mid_resolution)
        repeats = self.config.repeats
        for side in self.config.growth_sizes:
            size = (side, side)
            cases = {s: (scene, s, "phong") for s in ("vertex", "pixel")}
            timings = time_cases(self.renderer, cases, size, repeats, reshade=False)
            for shading in cases:
                frame = self.renderer.render(scene, shading=shading, model="phong", window_size=size)
                self.add(section="growth", surface="sphere", shading=shading, model="phong",
                         resolution=self.config.mid_resolution, width=side, height=side,
                         repeats=repeats, **mesh_counts(scene, frame), **timings[shading])
                self.progress(f"growth {side}² {shading}")


def run_study(config: StudyConfig, progress: Callable[[str], None] = lambda label: None) -> StudyResult:
    """Run the whole study; ``progress(label)`` is called after each step (:meth:`StudyConfig.steps`)."""
    from .machine import machine_facts

    t0 = time.perf_counter()
    result = Study(config, progress).run()
    result.meta.update(machine_facts())
    result.meta.update(width=config.size[0], height=config.size[1], repeats=config.repeats,
                       quick=config.quick, seconds=time.perf_counter() - t0,
                       scene=SCENE_TEXT)
    return result


SCENE_TEXT = ("material C_d = (0.9, 0.45, 0.25), k_a = 0.1, k_d = 0.6, k_s = 0.3, h = 40, white "
              "specular colour; two white point lights (intensity 1 and 0.4, no attenuation unless "
              "a section says otherwise); ambient light white, intensity 1; viewer local unless "
              "said otherwise; unit sphere (UV) and torus R = 1, r = 0.35 from `explorer.meshes`.")
