"""Timing frames honestly: fresh cameras, medians with min and max, paired ratios.

One frame is never enough on a shared machine — another process can steal a core for tens of
milliseconds.  So:

- every figure is the median of ``repeats`` frames, with the fastest and slowest (:class:`Timing`);
- cases that are compared are timed **round-robin** — one frame of each case per round — and a
  comparison is the median over rounds of the *paired* ratio case/base (:func:`paired_ratio`):
  a burst of load slows both frames of a round, so the ratio survives it far better than a ratio
  of two medians taken minutes apart.

What a "frame" is (the renderer caches per mesh, camera and window size):

- *frame* (:func:`frame_sample`): one ``Renderer.render`` call after the camera moved to an orbit
  position no recent frame used — it rasterizes, reconstructs and shades anew, as while the user
  drags the view (checked: a frame that hit the cache raises);
- *re-shade* (:func:`reshade_sample`): one ``render`` call with the camera unchanged and h
  nudged, as after a move of the h slider (visibility buffer and reconstruction reused, the
  lighting evaluated again; both checked).  A colour slider (k_d, C_d, …) costs less: the
  renderer then re-uses the terms' weights and only re-colours;
- *shade*: the renderer's own ``frame.timings["shade"]`` inside the timed frames.

Times are kept in seconds and written in milliseconds.
"""

from __future__ import annotations

import statistics
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..core.scene import Camera, Scene

#: Degrees the camera orbits per step between two timed frames (the image barely changes).
ORBIT_STEP_DEGREES = 0.1

#: How many distinct orbit positions the timed frames cycle through (≫ the renderer's cache).
ORBIT_POSITIONS = 97

#: h changes by this relative amount between two re-shade frames.
RESHADE_STEP = 1.0e-4

#: Cases timed together at most (the renderer keeps 6 visibility buffers; re-shades need theirs).
MAX_CASES = 6


@dataclass(frozen=True)
class Timing:
    """Median, min and max of repeated measurements, in seconds.

    >>> t = Timing.of([0.012, 0.010, 0.030])
    >>> t.median, t.min, t.max, t.n
    (0.012, 0.01, 0.03, 3)
    >>> Timing.of([0.012, 0.010, 0.030]).as_columns("frame")["frame_ms"]
    12.0
    """

    median: float
    min: float
    max: float
    n: int

    @classmethod
    def of(cls, samples: Iterable[float]) -> Timing:
        values = [float(s) for s in samples]
        if not values:
            raise ValueError("a timing needs at least one measurement, got none")
        return cls(median=statistics.median(values), min=min(values), max=max(values), n=len(values))

    def as_columns(self, name: str) -> dict[str, float]:
        """``{name_ms, name_ms_min, name_ms_max}`` in milliseconds, for a table row."""
        return {f"{name}_ms": round(1e3 * self.median, 4), f"{name}_ms_min": round(1e3 * self.min, 4),
                f"{name}_ms_max": round(1e3 * self.max, 4)}


def paired_ratio(case: Sequence[float], base: Sequence[float]) -> float:
    """Median over rounds of case[i]/base[i] (both measured in round i).

    >>> paired_ratio([2.0, 9.0, 3.0], [1.0, 10.0, 2.0])    # round 2 was slowed for both
    1.5
    """
    if len(case) != len(base) or not case:
        raise ValueError(f"paired samples must be equally many and not none, got {len(case)} "
                         f"and {len(base)}")
    return statistics.median(a / b for a, b in zip(case, base, strict=True))


@dataclass
class CaseTimes:
    """The samples of one case, one per round: frame wall time, its shade stage, re-shade time."""

    frame: list[float] = field(default_factory=list)
    shade: list[float] = field(default_factory=list)
    reshade: list[float] = field(default_factory=list)

    def extend(self, other: CaseTimes) -> None:
        """Append the rounds of ``other`` (another sweep over the same case)."""
        self.frame += other.frame
        self.shade += other.shade
        self.reshade += other.reshade

    def columns(self) -> dict[str, float]:
        """``frame_ms…``, ``shade_ms…`` and (if measured) ``reshade_ms…`` columns."""
        cols = {**Timing.of(self.frame).as_columns("frame"), **Timing.of(self.shade).as_columns("shade")}
        if self.reshade:
            cols.update(Timing.of(self.reshade).as_columns("reshade"))
        return cols

    def ratios(self, base: CaseTimes, name: str) -> dict[str, Any]:
        """``vs`` = ``name`` and the paired ratios ``frame_ratio``, ``shade_ratio``, ``reshade_ratio``."""
        out: dict[str, Any] = {"vs": name,
                               "frame_ratio": round(paired_ratio(self.frame, base.frame), 4),
                               "shade_ratio": round(paired_ratio(self.shade, base.shade), 4)}
        if self.reshade and base.reshade:
            out["reshade_ratio"] = round(paired_ratio(self.reshade, base.reshade), 4)
        return out


class _OrbitSteps:
    """1, 2, …, :data:`ORBIT_POSITIONS`, 1, 2, … — one per timed frame, so two timed frames never
    share a camera within the renderer's cache of recent visibility buffers."""

    def __init__(self) -> None:
        self._next = 0
        self._lock = threading.Lock()

    def __call__(self) -> int:
        with self._lock:
            self._next = self._next % ORBIT_POSITIONS + 1
            return self._next


next_orbit_step = _OrbitSteps()


def moved_camera(camera: Camera) -> Camera:
    """``camera`` at the next orbit position (see :data:`ORBIT_POSITIONS`)."""
    return camera.orbit(ORBIT_STEP_DEGREES * next_orbit_step(), 0.0)


def frame_sample(renderer: Any, scene: Scene, shading: str, model: str,
                 size: tuple[int, int]) -> tuple[float, float]:
    """(wall seconds, shade seconds) of one frame after the camera moved to a new orbit position."""
    moved = scene.with_(camera=moved_camera(scene.camera))
    t0 = time.perf_counter()
    frame = renderer.render(moved, shading=shading, model=model, window_size=size)
    wall = time.perf_counter() - t0
    if frame.timings["raster"] <= 0.0:
        raise RuntimeError("a frame after a camera move reused a cached visibility buffer; "
                           "its time would not be a full frame")
    return wall, frame.timings["shade"]


def reshade_sample(renderer: Any, scene: Scene, shading: str, model: str, size: tuple[int, int],
                   step: int) -> float:
    """Wall seconds of one ``render`` with the camera unchanged and h nudged (a slider move)."""
    m = scene.material
    h = m.shininess + RESHADE_STEP * (step % 7 + 1) * max(m.shininess, 1.0)
    t0 = time.perf_counter()
    frame = renderer.render(scene.with_(material=m.with_(shininess=h)), shading=shading, model=model,
                            window_size=size)
    wall = time.perf_counter() - t0
    if frame.timings["raster"] > 0.0:
        raise RuntimeError("a re-shade frame rasterized again; its time would not be a re-shade")
    if frame.timings.get("weights", 1.0) <= 0.0:
        raise RuntimeError("a re-shade frame re-used the last frame's lighting; "
                           "its time would not be a re-shade")
    return wall


def time_cases(renderer: Any, cases: dict[Any, tuple[Scene, str, str]], size: tuple[int, int],
               repeats: int, *, reshade: bool = True,
               tick: Callable[[], None] = lambda: None) -> dict[Any, CaseTimes]:
    """Time each case ``name → (scene, shading, model)`` round-robin; ``name → CaseTimes``.

    One untimed frame per case first (mesh tables, VTK actor), and again before the re-shade
    rounds (their visibility buffers).  ``tick`` runs after every round (the live panel reports
    progress and may stop there).
    """
    if not 1 <= len(cases) <= MAX_CASES:
        raise ValueError(f"time 1 to {MAX_CASES} cases together, got {len(cases)}")
    for scene, shading, model in cases.values():
        renderer.render(scene, shading=shading, model=model, window_size=size)
    out = {name: CaseTimes() for name in cases}
    for _ in range(repeats):
        for name, (scene, shading, model) in cases.items():
            wall, shade = frame_sample(renderer, scene, shading, model, size)
            out[name].frame.append(wall)
            out[name].shade.append(shade)
        tick()
    if reshade:
        for scene, shading, model in cases.values():
            renderer.render(scene, shading=shading, model=model, window_size=size)
        for k in range(repeats):
            for name, (scene, shading, model) in cases.items():
                out[name].reshade.append(reshade_sample(renderer, scene, shading, model, size, k))
            tick()
    return out
