"""The live "what accuracy costs" panel: time and error of each shading mode for the current scene.

:func:`accuracy_panel` renders the scene flat, per vertex and per pixel at the scene's own mesh
resolution, times them — after two untimed rounds of every mode, round-robin, one frame of each
mode per round, the median of seven with the fastest and slowest, the camera nudged between
frames exactly as in ``explorer bench``, the machine's load noted — and measures each one's
error against a reference:

- **analytic** where :mod:`explorer.renderer.reference` has one (sphere, icosphere, torus): exact
  ray–surface intersection and exact normals per pixel centre, the same shading code;
- otherwise **supersampled**: a per-pixel render of the finest version of the mesh (a built-in's
  resolution raised, see :func:`reference_mesh`) at twice the window size, averaged 2×2 down to
  the window; only pixels whose four sub-pixels are all covered are compared.

It runs on its own :class:`~explorer.renderer.render.Renderer` (so it does not evict the UI's cached
visibility buffers) and reports progress through a callback, which can also stop it: the web UI
runs it off its event loop and shows a progress bar.

>>> import explorer as ex
>>> rows = accuracy_panel(ex.Scene(mesh=ex.MeshSpec("sphere", resolution=16),
...                                lights=[ex.PointLight()]), window_size=(64, 64), repeats=1)
>>> [(r["shading"], r["model"], r["reference"]) for r in rows][:2]
[('flat', 'phong', 'analytic'), ('flat', 'blinn-phong', 'analytic')]
>>> rows[-1]["err_mean"] < rows[0]["err_mean"]      # per-pixel is closer to the exact sphere
True
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

from ..core.scene import SHADINGS, MeshSpec, Scene
from .rows import SHADING_NAMES

#: progress(fraction in [0, 1], what is being done) → return False to stop the computation.
Progress = Callable[[float, str], "bool | None"]

#: Mesh resolution of the supersampled reference, per built-in (see :mod:`explorer.renderer.meshes`).
REFERENCE_RESOLUTION = {"sphere": 384, "icosphere": 7, "torus": 548, "plane": 256, "cylinder": 1024}

#: Largest side of the supersampled reference render (the renderer accepts up to 4096).
MAX_REFERENCE_SIDE = 4096

#: Frames timed per case (rounds of one frame each) unless the caller asks for another number.
REPEATS = 7
#: Untimed rounds of every case before the timed ones: the first frames of a fresh server pay for
#: compiled loops, new caches and a CPU clock still rising, and would rank the modes wrongly.
WARM_UP_ROUNDS = 2
#: One mode is ranked faster than another when its frame was faster in at least this share of the
#: rounds (6 of 7): two modes that cost the same do that by chance in 1 measurement of 16.
SURE_SHARE = 0.85



class PanelCancelled(Exception):
    """Raised by :func:`accuracy_panel` when the progress callback returned ``False``."""


def accuracy_panel(scene: Scene, *, window_size: Sequence[int] | None = None,
                   models: Sequence[str] | None = None, repeats: int = REPEATS,
                   progress: Progress | None = None, renderer: Any = None) -> list[dict[str, Any]]:
    """One row per shading mode (flat, per-vertex, per-pixel) × model: time per frame and error.

    Every case's error first (one frame each, against its model's reference), then
    :data:`WARM_UP_ROUNDS` untimed rounds of every case, then the timing: one frame of each case
    per round, ``repeats`` rounds (:func:`~explorer.study.timing.time_cases`), so that a burst of
    load or a cold start slows every mode alike and the ranking by median holds from the first
    measurement on.

    Parameters
    ----------
    scene : Scene
        The current scene (mesh at its current resolution, material, lights, camera, viewer).
    window_size : (W, H), default: ``scene.view.size``
    models : default: ``scene.view.models``
    repeats : frames timed per row (median, min, max), 1…20; default: :data:`REPEATS`
    progress : ``progress(fraction, message)``, called after every step; returning ``False``
        stops the work and raises :class:`PanelCancelled`.
    renderer : a :class:`~explorer.renderer.render.Renderer`; default: the panel's own, kept between calls

    Returns
    -------
    list of dict, each with ``shading`` ("flat" | "vertex" | "pixel"), ``shading_name``,
    ``model``, ``frame_ms`` / ``frame_ms_min`` / ``frame_ms_max`` (a whole frame after a camera
    move), ``shade_ms`` (… its shading stage), ``reshade_ms`` (… a frame after a slider move),
    ``err_mean`` / ``err_p99`` / ``err_max`` (8-bit levels), ``reference`` ("analytic" or
    "supersampled"), ``reference_note`` (one line for people), ``triangles``, ``covered_pixels``,
    ``width``, ``height``, ``repeats``, ``warm_up_rounds``, ``faster_than`` (the model's shading
    modes this one beat, see :func:`faster_than`), ``load_before`` / ``load_after`` (the machine's
    load: runnable processes per core, 1-minute average) and ``cores``.
    """
    size, models = _checked(scene, window_size, models, repeats)
    if renderer is None:
        from ..renderer.render import default_renderer
        renderer = default_renderer("study")        # its own caches, apart from the UI's

    cases = [(s, m) for s in SHADINGS for m in models]
    steps = _Steps(len(models) + len(cases) + WARM_UP_ROUNDS + 2 * repeats, progress)
    load_before = machine_load()
    references = {}
    for m in models:
        steps.check(f"reference for {m}")
        references[m] = reference_frame(scene, m, size, renderer)
        steps.done(f"reference for {m}: {references[m][1]}")
    triangles = _triangles(scene.mesh)
    rows = []
    for shading, model in cases:
        frame = renderer.render(scene, shading=shading, model=model, window_size=size)
        rows.append({"shading": shading, "shading_name": SHADING_NAMES[shading], "model": model,
                     **error_row(frame, references[model]), "triangles": triangles, "width": size[0],
                     "height": size[1], "repeats": repeats, "warm_up_rounds": WARM_UP_ROUNDS})
        steps.done(f"{SHADING_NAMES[shading]} {model}: error")
    times = timed_round_robin(renderer, scene, models, size, repeats, steps)
    load = {"load_before": load_before, "load_after": machine_load(), "cores": _cores()}
    return [{**row, **times[case].columns(), "faster_than": faster_than(times, case), **load}
            for row, case in zip(rows, cases, strict=True)]


def timed_round_robin(renderer: Any, scene: Scene, models: Sequence[str], size: tuple[int, int],
                      repeats: int, steps: _Steps) -> dict[tuple[str, str], Any]:
    """(shading, model) → its :class:`~explorer.study.timing.CaseTimes`: :data:`WARM_UP_ROUNDS`
    untimed rounds of every case (compiled loops, caches, the CPU's clock), then ``repeats`` timed
    rounds, one frame of each case per round — a model's three modes always in the same rounds."""
    from .timing import MAX_CASES, frame_sample, time_cases

    for k in range(WARM_UP_ROUNDS):
        for shading in SHADINGS:
            for model in models:
                frame_sample(renderer, scene, shading, model, size)
        steps.done(f"warming up, round {k + 1} of {WARM_UP_ROUNDS}")
    out: dict[tuple[str, str], Any] = {}
    per_group = MAX_CASES // len(SHADINGS)
    for first in range(0, len(models), per_group):
        group = {(s, m): (scene, s, m) for s in SHADINGS for m in models[first:first + per_group]}
        out.update(time_cases(renderer, group, size, repeats,
                              tick=lambda: steps.done("timing: one frame of every mode a round")))
    return out


def faster_than(times: dict[tuple[str, str], Any], case: tuple[str, str]) -> list[str]:
    """The shading modes of ``case``'s model that ``case`` beat: a whole frame faster in at least
    :data:`SURE_SHARE` of the rounds (both frames of a round timed one after the other, so a burst
    of load slows both).  Modes closer than that are not ranked: on a loaded machine they swap.

    >>> from explorer.study.timing import CaseTimes
    >>> t = {("flat", "phong"): CaseTimes(frame=[1, 1, 1, 1, 1, 1, 1]),     # 6 rounds of 7 faster
    ...      ("pixel", "phong"): CaseTimes(frame=[2, 2, 2, 2, 2, 2, 0.5])}
    >>> faster_than(t, ("flat", "phong")), faster_than(t, ("pixel", "phong"))
    (['pixel'], [])
    """
    shading, model = case
    mine = times[case].frame
    out = []
    for other in SHADINGS:
        theirs = times.get((other, model))
        if other != shading and theirs is not None:
            wins = sum(a < b for a, b in zip(mine, theirs.frame, strict=True))
            if wins >= SURE_SHARE * len(mine):
                out.append(other)
    return out


def machine_load() -> float | None:
    """Runnable processes per core, averaged over the last minute (None where the system does not
    say): above 1, the cores are shared and every time is slower and noisier."""
    try:
        return round(os.getloadavg()[0] / _cores(), 2)
    except (AttributeError, OSError):
        return None


def _cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _checked(scene: Any, window_size: Sequence[int] | None, models: Sequence[str] | str | None,
             repeats: Any) -> tuple[tuple[int, int], tuple[str, ...]]:
    """The panel's arguments checked: (window size, models)."""
    from ..renderer.render import check_window_size, checked_models

    models = checked_models(scene, models)
    size = check_window_size(scene.view.size if window_size is None else tuple(window_size))
    if isinstance(repeats, bool) or not isinstance(repeats, int) or not 1 <= repeats <= 20:
        raise ValueError(f"repeats must be a whole number in [1, 20], got {repeats!r}")
    return size, models


# --- the reference ----------------------------------------------------------------------------

def reference_frame(scene: Scene, model: str, size: tuple[int, int],
                    renderer: Any) -> tuple[Any, str, str]:
    """(reference frame, "analytic" | "supersampled", a note for people)."""
    from ..renderer.reference import analytic_surface, reference

    try:
        surface = analytic_surface(scene.mesh)
    except ValueError:           # no exact surface for this mesh
        return supersampled_reference(scene, model, size, renderer)
    return (reference(scene, model=model, window_size=size), "analytic",
            f"analytic: the exact {surface}, exact normals per pixel")


def reference_mesh(mesh: Any) -> tuple[Any, str]:
    """The finest version of ``mesh`` for the supersampled reference, and how it was made finer."""
    if isinstance(mesh, MeshSpec) and mesh.path is None and mesh.name in REFERENCE_RESOLUTION:
        finest = REFERENCE_RESOLUTION[mesh.name]
        if mesh.resolution is None or mesh.resolution < finest:
            return MeshSpec(mesh.name, resolution=finest), f"{mesh.name} at resolution {finest}"
    return mesh, "the same mesh (no finer version exists)"


def supersampled_reference(scene: Scene, model: str, size: tuple[int, int],
                           renderer: Any) -> tuple[Any, str, str]:
    """Per-pixel render of the finest mesh at 2× the window, averaged 2×2 (box filter)."""
    from ..renderer.frame import Frame

    mesh, how = reference_mesh(scene.mesh)
    factor = 2 if 2 * max(size) <= MAX_REFERENCE_SIDE else 1
    big = renderer.render(scene.with_(mesh=mesh), shading="pixel", model=model,
                          window_size=(size[0] * factor, size[1] * factor))
    w, h = size
    rgb = big.rgb.reshape(h, factor, w, factor, 3).mean(axis=(1, 3))
    mask = big.mask.reshape(h, factor, w, factor).all(axis=(1, 3))
    frame = Frame(rgb=rgb, mask=mask, timings=dict(big.timings), plan=big.plan, scene=scene,
                  shading="reference", model=model, window_size=size)
    return frame, "supersampled", f"supersampled: per-pixel, {how}, {factor}×{factor} samples per pixel"


def error_row(frame: Any, reference: tuple[Any, str, str]) -> dict[str, Any]:
    """A row's error columns against ``reference`` = :func:`reference_frame`'s (frame, kind, note)."""
    ref, kind, note = reference
    return {**error_levels(frame, ref), "reference": kind, "reference_note": note,
            "covered_pixels": int(frame.mask.sum())}


def error_levels(frame: Any, ref: Any) -> dict[str, float]:
    """Mean, p99 and max error in 8-bit levels over the pixels both frames cover."""
    from ..renderer.compare import compare

    stats = compare(frame, ref)
    return {"err_mean": float(stats.mean_levels), "err_p99": float(stats.p99_levels),
            "err_max": float(stats.max_levels)}


# --- plumbing -----------------------------------------------------------------------------------

class _Steps:
    """Counts finished steps for the progress callback; :meth:`check` raises when told to stop."""

    def __init__(self, total: int, progress: Progress | None) -> None:
        self.total, self.count, self.progress = total, 0, progress

    def check(self, message: str) -> None:
        if self.progress is not None and self.progress(self.count / self.total, message) is False:
            raise PanelCancelled(f"accuracy panel stopped before: {message}")

    def done(self, message: str) -> None:
        self.count = min(self.count + 1, self.total)
        self.check(message)


def _triangles(mesh: Any) -> int:
    """Triangles the renderer draws for ``mesh`` (built-ins and files are cached by build_mesh)."""
    from ..renderer.meshes import build_mesh

    if isinstance(mesh, MeshSpec):
        return int(build_mesh(mesh).n_cells)
    return int(mesh.triangulate().n_cells) if hasattr(mesh, "triangulate") else 0
