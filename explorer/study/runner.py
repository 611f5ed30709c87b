"""The fixed study behind ``explorer bench``: which scenes, which meshes, how each frame is timed.

Sections (each a list of rows in :attr:`StudyResult.records`, columns in
:data:`explorer.study.report.COLUMNS`):

1. ``frontier`` — a UV sphere and a torus from a few dozen to ~300k triangles, each drawn flat,
   per-vertex and per-pixel (Phong, two point lights, local viewer); error against the analytic
   reference (:func:`~explorer.renderer.reference.reference`, statistics from
   :func:`~explorer.renderer.compare.compare`)
   and time per frame;
2. ``models`` — Phong vs Blinn-Phong per pixel, with point lights and a local viewer (h per
   pixel) and with directional lights and the viewer at infinity (Blinn's constant h);
3. ``savings`` — per-pixel Blinn-Phong with one simplification at a time (k_s = 0, attenuation
   (1, 0, 0), a zero-intensity light, constant h) against the full computation;
4. ``growth`` — per-vertex and per-pixel shading time as the window (and so the number of covered
   pixels) grows, at a fixed mesh; together with section 1 it shows the crossover;
5. ``vtk`` — the same scene lit by VTK itself (:mod:`explorer.study.baseline`).

**How frames are timed**: see :mod:`explorer.study.timing` — a *frame* after a camera move
(fresh camera each time), its *shade* stage, and a *re-shade* after a slider move; medians with
min and max; the cases of one comparison (the three shadings of one mesh, the variants of
sections 2–4) are timed round-robin and compared by the median of their paired per-round ratios.
Before timing, one untimed frame builds the mesh, its tables and its VTK actor (a resolution
change is not what is measured); that frame's error is the one reported.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.scene import Scene
from .baseline import vtk_section
from .scenes import directional_lights, point_lights, study_scene
from .timing import CaseTimes, time_cases


@dataclass(frozen=True)
class StudyConfig:
    """What the study measures; :data:`FULL` and :data:`QUICK` are the two fixed studies.

    ``repeats`` frames per figure are taken in ``passes`` sweeps over all cases (``repeats /
    passes`` frames each time), so that every figure's frames are spread over the whole run and
    a burst of load from another process spoils at most one sweep of them.
    """

    size: tuple[int, int] = (512, 512)
    repeats: int = 12
    passes: int = 3
    sphere_resolutions: tuple[int, ...] = (6, 12, 24, 48, 96, 192, 288, 384)    # 48 … 294k triangles
    torus_resolutions: tuple[int, ...] = (8, 16, 32, 64, 128, 256, 400, 548)   # 42 … 299k triangles
    mid_resolution: int = 96            # the sphere of sections 2–4 (~18k triangles)
    growth_sizes: tuple[int, ...] = (128, 256, 384, 512, 768, 1024)
    vtk_resolutions: tuple[int, ...] = (24, 96, 384)
    quick: bool = False

    def __post_init__(self) -> None:
        if not 1 <= self.passes <= self.repeats:
            raise ValueError(f"passes must be in [1, repeats={self.repeats}], got {self.passes}")

    def frontier_meshes(self) -> list[tuple[str, int]]:
        return [("sphere", r) for r in self.sphere_resolutions] + \
            [("torus", r) for r in self.torus_resolutions]

    def steps(self) -> int:
        """How many progress-bar steps the study takes."""
        groups = len(self.frontier_meshes()) + 2 + len(self.growth_sizes)
        return self.passes * groups + len(self.frontier_meshes()) + len(self.vtk_resolutions)


FULL = StudyConfig()
QUICK = StudyConfig(size=(160, 160), repeats=3, passes=1, sphere_resolutions=(8, 24, 64),
                    torus_resolutions=(8, 24, 64), mid_resolution=32, growth_sizes=(96, 160),
                    vtk_resolutions=(32,), quick=True)


@dataclass
class StudyResult:
    """The rows of every section, the facts about the run, and the images of the VTK comparison."""

    config: StudyConfig
    records: list[dict[str, Any]] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)
    images: dict[str, np.ndarray] = field(default_factory=dict)


# --- the study ------------------------------------------------------------------------------

def mesh_counts(scene: Scene, frame: Any) -> dict[str, int]:
    """Triangles and vertices of the mesh; covered pixels and the points a shading mode shades."""
    from ..renderer.meshes import build_mesh

    mesh = build_mesh(scene.mesh)
    corners = np.asarray(mesh.faces).reshape(-1, 4)[:, 1:]
    seen = np.unique(frame.ids[frame.mask])
    shaded = {"flat": seen.size, "vertex": np.unique(corners[seen]).size,
              "pixel": int(frame.mask.sum())}[frame.shading]
    return {"triangles": int(mesh.n_cells), "vertices": int(mesh.n_points),
            "covered_pixels": int(frame.mask.sum()), "shaded_points": int(shaded)}


def error_columns(frame: Any, ref: Any) -> dict[str, float]:
    """Mean, p99 and max error in 8-bit levels over the pixels both images cover."""
    from ..renderer.compare import compare

    stats = compare(frame, ref)
    return {"err_mean": float(stats.mean_levels), "err_p99": float(stats.p99_levels),
            "err_max": float(stats.max_levels)}


@dataclass
class Group:
    """Cases timed together (round-robin); each compared with the case ``base(name)`` names."""

    section: str
    cases: dict[Any, tuple[Scene, str, str]]
    size: tuple[int, int]
    base: Callable[[Any], Any]
    reshade: bool = True
    times: dict[Any, CaseTimes] = field(default_factory=dict)

    def label(self) -> str:
        scene = next(iter(self.cases.values()))[0]
        mesh = scene.mesh
        return f"{self.section} {mesh.name} r={mesh.resolution} {self.size[0]}²"


class Study:
    """Runs the sections of a :class:`StudyConfig` on one :class:`~explorer.renderer.render.Renderer`."""

    def __init__(self, config: StudyConfig, progress: Callable[[str], None] = lambda label: None) -> None:
        from ..renderer.render import Renderer

        self.config = config
        self.renderer = Renderer()
        self.progress = progress
        self.result = StudyResult(config=config)

    def run(self) -> StudyResult:
        try:
            groups = self.frontier_groups() + [self.models_group(), self.savings_group()] \
                + self.growth_groups()
            self.time_groups(groups)
            self.frontier_rows([g for g in groups if g.section == "frontier"])
            for g in groups:
                if g.section != "frontier":
                    self.rows(g)
            vtk_section(self)
        finally:
            self.renderer.close()
        return self.result

    def add(self, **row: Any) -> None:
        self.result.records.append(row)

    def time_groups(self, groups: Sequence[Group]) -> None:
        """``passes`` sweeps over every group, ``repeats / passes`` rounds per group each time."""
        cfg = self.config
        per_pass = -(-cfg.repeats // cfg.passes)
        loads = []
        for sweep in range(cfg.passes):
            loads.append(_load())
            for g in groups:
                rounds = min(per_pass, cfg.repeats - sweep * per_pass)
                if rounds > 0:
                    for name, t in time_cases(self.renderer, g.cases, g.size, rounds,
                                              reshade=g.reshade).items():
                        g.times.setdefault(name, CaseTimes()).extend(t)
                self.progress(f"pass {sweep + 1}/{cfg.passes}: {g.label()}")
        self.result.meta["load_per_pass"] = loads

    # --- the groups -----------------------------------------------------------------------------

    def frontier_groups(self) -> list[Group]:
        """Section 1: the three shadings of each mesh, compared with per-pixel."""
        return [Group("frontier", {s: (study_scene(surface, res), s, "phong")
                                   for s in ("flat", "vertex", "pixel")}, self.config.size,
                      lambda name: "pixel")
                for surface, res in self.config.frontier_meshes()]

    def models_group(self) -> Group:
        """Section 2: Phong vs Blinn-Phong, per pixel, with h per pixel and with Blinn's constant h."""
        base = study_scene("sphere", self.config.mid_resolution)
        conditions = {
            "point lights, local viewer": base,
            "directional lights, local viewer": base.with_(lights=directional_lights("sphere")),
            "directional lights, viewer at infinity": base.with_(
                lights=directional_lights("sphere"), viewer="infinite"),
        }
        return Group("models", {(cond, model): (scene, "pixel", model)
                                for cond, scene in conditions.items()
                                for model in ("phong", "blinn-phong")},
                     self.config.size, lambda name: (name[0], "phong"))

    def savings_group(self) -> Group:
        """Section 3: what each of the plan's shortcuts saves against the full computation."""
        full = study_scene("sphere", self.config.mid_resolution).with_(
            lights=point_lights("sphere", attenuation=(1.0, 0.1, 0.02)))
        key, fill = full.lights
        variants = {
            "full computation": full,
            "k_s = 0": full.with_(material=full.material.with_(ks=0.0)),
            "attenuation (1, 0, 0)": full.with_(lights=point_lights("sphere")),
            "light 2 at zero intensity": full.with_(lights=(key, fill.with_(intensity=0.0))),
            "directional lights, local viewer (h per pixel)": full.with_(
                lights=directional_lights("sphere")),
            "directional lights, viewer at infinity (h constant)": full.with_(
                lights=directional_lights("sphere"), viewer="infinite"),
        }
        return Group("savings", {name: (scene, "pixel", "blinn-phong") for name, scene in variants.items()},
                     self.config.size, lambda name: "full computation")

    def growth_groups(self) -> list[Group]:
        """Section 4: per-vertex and per-pixel as the covered pixels grow (window sizes), fixed mesh."""
        scene = study_scene("sphere", self.config.mid_resolution)
        return [Group("growth", {s: (scene, s, "phong") for s in ("vertex", "pixel")}, (side, side),
                      lambda name: "pixel", reshade=False) for side in self.config.growth_sizes]

    # --- the rows -------------------------------------------------------------------------------

    def frontier_rows(self, groups: Sequence[Group]) -> None:
        """Rows of section 1, with each frame's error against the analytic reference."""
        from ..renderer.reference import reference

        refs: dict[str, Any] = {}
        for g in groups:
            scene = g.cases["flat"][0]
            surface = scene.mesh.name
            if surface not in refs:
                refs[surface] = reference(scene, model="phong", window_size=g.size)
            for shading in g.cases:
                frame = self.renderer.render(scene, shading=shading, model="phong", window_size=g.size)
                self.add(section="frontier", surface=surface, shading=shading, model="phong",
                         resolution=scene.mesh.resolution, **self._common(g, scene, frame),
                         **self._timing(g, shading), **error_columns(frame, refs[surface]))
            self.progress(f"error {g.label()}")

    def rows(self, g: Group) -> None:
        """Rows of sections 2–4."""
        for key, (scene, shading, model) in g.cases.items():
            frame = self.renderer.render(scene, shading=shading, model=model, window_size=g.size)
            labels = ({"variant": key[0]} if g.section == "models" else
                      {"variant": key} if g.section == "savings" else {})
            self.add(section=g.section, surface="sphere", shading=shading, model=model,
                     resolution=scene.mesh.resolution, **labels, **self._common(g, scene, frame),
                     **self._timing(g, key))

    def _common(self, g: Group, scene: Scene, frame: Any) -> dict[str, Any]:
        return {"width": g.size[0], "height": g.size[1], "repeats": self.config.repeats,
                **mesh_counts(scene, frame)}

    @staticmethod
    def _timing(g: Group, name: Any) -> dict[str, Any]:
        """Timing columns of case ``name`` and its paired ratios against the group's base case."""
        base = g.base(name)
        label = base[-1] if isinstance(base, tuple) else str(base)
        return {**g.times[name].columns(), **g.times[name].ratios(g.times[base], label)}


def run_study(config: StudyConfig, progress: Callable[[str], None] = lambda label: None) -> StudyResult:
    """Run the whole study; ``progress(label)`` is called after each step (:meth:`StudyConfig.steps`)."""
    from .machine import machine_facts

    load_before = _load()
    t0 = time.perf_counter()
    result = Study(config, progress).run()
    result.meta.update(machine_facts())
    result.meta.update(width=config.size[0], height=config.size[1], repeats=config.repeats,
                       passes=config.passes, quick=config.quick, seconds=time.perf_counter() - t0,
                       scene=SCENE_TEXT, load=(load_before, _load()))
    return result


SCENE_TEXT = ("material C_d = (0.9, 0.45, 0.25), k_a = 0.1, k_d = 0.6, k_s = 0.3, h = 40, white "
              "specular colour; two white point lights (intensity 1 and 0.4, no attenuation unless "
              "a section says otherwise); ambient light white, intensity 1; viewer local unless "
              "said otherwise; unit sphere (UV) and torus R = 1, r = 0.35 from `explorer.renderer.meshes`.")


def _load() -> float | None:
    """The 1-minute load average (other processes competing for the cores), if the OS says."""
    try:
        return round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):
        return None
