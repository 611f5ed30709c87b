"""A session's frames: requested on the event loop, drawn on the render thread, published as updates.

:class:`Rendering` owns what both threads touch — the sequence number, the last frames, the
composer of the page's colour changes — behind one lock, so the event loop (a slider) and the
render thread (a refined frame asking for itself) never race on them.

**One sequence number** (:attr:`Rendering.seq`) orders everything a page shows: each scene change
gets the next number; a frame's images carry the number of the scene they show (``img_seq``), a
colour change composed in the page carries its own (``tint.seq``), and the page shows whichever is
newer (``static/tint.js``).  A composed change's own server frame (for the probe, saving, followers)
carries the tint's number, so it never covers a newer tint.  The bridge sends the number of the
scene now with every update (``scene_seq``), each frame the number of the scene it shows
(``shown_seq``): the views are up to date when the two are equal.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

from ...core.scene import Scene
from . import files, present
from .fit import REFINE_DELAY
from .plots import AttenuationPlots
from .probing import VIEW_SLOTS, pixel_at, probe_view, view_keys
from .tint import Composer, tint
from .worker import Worker

#: Seconds without a new frame before the insight cards (lobe, formula) are brought up to date:
#: longer than the gap between two slider steps, so that dragging never waits for them.
INSIGHT_DELAY = 0.3
#: Seconds after a colour change composed in the page before the server makes its own frame of it
#: (for the probe, saving, followers): started at once, its work would delay the tint's sending.
COMPOSED_DELAY = 0.05


@dataclass(frozen=True)
class FrameJob:
    """One frame request for the worker."""

    scene: Scene
    show_clipped: bool
    show_diff: bool
    probe_at: tuple[str, float, float] | None     #: (model, row, column) as fractions of the view
    size: tuple[int, int] | None = None           #: frame size; None: the scene's own
    final: bool = True                            #: False: a smaller frame while something moves
    seq: int = 0                                  #: orders its images against the page's tints
    composed: bool = False                        #: the page composes it from weights (no images)
    received: float = 0.0                         #: when the change reached the server (epoch s)


def served(received: float) -> list[float]:
    """[when a change reached the server, now] in epoch milliseconds: the server's stage of it
    (the page compares them with its own clock, the same machine's in a benchmark)."""
    return [round(received * 1e3, 2), round(time.time() * 1e3, 2)]


class Rendering:
    """The render thread's side of a session: frame requests, the frames, the insight cards."""

    def __init__(self, *, publish: Callable[[dict[str, Any]], None],
                 frame_shown: Callable[[Scene, dict[str, Any]], None] | None = None,
                 send_weights: Callable[[dict[str, Any]], None] | None = None,
                 renderer: Any = None, full_size: Callable[[], tuple[int, int]],
                 current: Callable[[], tuple[Scene, Mapping[str, bool], Any]],
                 frame_keys: Callable[[], dict[str, Any]]) -> None:
        self._publish, self._frame_shown = publish, frame_shown
        self._renderer = renderer
        self._owns_renderer = renderer is None            # made here: closed by close()
        self._full_size, self._current, self._frame_keys = full_size, current, frame_keys
        self._lock = threading.Lock()
        self._plots = AttenuationPlots()
        self._insight_key: Any = None
        self.composer = Composer(send_weights)            #: colour changes composed in the page
        self.followers = 0                                #: pages following (they need images)
        self.seq = 0                                      #: scene changes so far
        self.frames: dict[str, Any] | None = None         #: the last frames shown
        self.card_fit: tuple[int, float] | None = None    #: the formula card's width and pixel ratio
        self._shown: tuple[int, Scene] | None = None      #: the number and scene they show
        #: When the page change being handled reached the server (epoch s; the bridge sets it, 0:
        #: none, e.g. a refine): each frame and tint says ``served`` [received, sent] in epoch ms,
        #: the server's stage of a change for the latency benchmark.
        self.received = 0.0
        self.worker: Worker[FrameJob, tuple[FrameJob, dict[str, Any], dict[str, Any]]] = Worker(
            self._render, self._rendered, self._failed)

    def request(self, scene: Scene, options: Mapping[str, bool], probe_at: Any, *,
                size: tuple[int, int], composed: bool = False, refine_of: int | None = None) -> None:
        """Frames of ``scene`` at ``size``; a newer request replaces a waiting one.  ``composed``:
        the page shows this change from the weights it holds, so the frame keeps the tint's number.
        ``refine_of``: the full size of change number ``refine_of`` — nothing if a newer change came
        (it asked for its own frames)."""
        with self._lock:
            if refine_of is not None and refine_of != self.seq:
                return
            if not composed:
                self.seq += 1
            job = FrameJob(scene, options["show_clipped"], options["show_diff"], probe_at, size=size,
                           final=size == self._full_size(), seq=self.seq, composed=composed,
                           received=self.received or time.time())
            # submitted under the lock, so the waiting request is always the newest number: the
            # render thread (a refine) and the event loop (a slider) never replace a newer one
            self.worker.submit(job, delay=COMPOSED_DELAY if composed else 0.0)
        self._publish({"busy": True, "scene_seq": job.seq})

    def refine(self, seq: int) -> None:
        """Once the motion pauses after the smaller frame of change ``seq``: its full size (render
        thread; the scene, options and probe are read as they are now)."""
        scene, options, probe_at = self._current()
        self.request(scene, options, probe_at, size=self._full_size(), refine_of=seq)

    def tint(self, scene: Scene, options: Mapping[str, bool]) -> dict[str, Any] | None:
        """A colour change the page can compose from the weights it holds: the tint message with
        the next sequence number (None: it holds none for this geometry; render instead)."""
        with self._lock:
            if not self.composer.can_tint(scene, self._full_size()):
                return None
            self.seq += 1
            message = tint(scene, view_keys(scene.view.models), self.composer.wid, self.seq, **options)
        return {**message, "served": served(self.received or time.time())}

    def shown(self) -> dict[str, Any] | None:
        """The last frames (read on the event loop while the render thread may replace them)."""
        with self._lock:
            return self.frames

    def export_frames(self, scene: Scene, size: tuple[int, int]) -> dict[str, Any]:
        """Frames of ``scene`` drawn at ``size`` for a file, never shown (on the render thread)."""
        drawn = scene.with_(view=replace(scene.view, size=size))
        return self._ensure_renderer().render_models(drawn, models=scene.view.models,
                                                     shading=scene.view.shading, window_size=size)

    def _ensure_renderer(self) -> Any:
        if self._renderer is None:
            from ...renderer.render import Renderer
            self._renderer = Renderer()
        return self._renderer

    def set_card_fit(self, fit: Any, scene: Scene, probe_at: Any) -> dict[str, Any]:
        """The formula card's [width in CSS px, devicePixelRatio] from the page, checked: the
        formula of ``scene`` drawn again for it (:func:`explorer.web.session.cards.formula_picture`)."""
        from .cards import check_card_fit
        from .state import StateError

        try:
            self.card_fit = check_card_fit(fit)
        except StateError as exc:
            return {"error": str(exc)}
        frames = self.shown()
        if frames is not None:
            at = None if probe_at is None else pixel_at(frames, probe_at)
            self.worker.call(lambda: self.insight(scene, frames, at))
        return {}

    def shown_scene(self) -> tuple[int, Scene] | None:
        """The sequence number and the scene of the last frames (None before the first)."""
        with self._lock:
            return self._shown

    def warm_up(self, scene: Scene) -> None:
        """Compile and warm the renderer (numba's loops, VTK's context) with small frames of every
        shading, so that the first visitor's first frame is as fast as any other (worker thread)."""
        for shading in ("flat", "vertex", "pixel"):
            small = scene.with_(view=replace(scene.view, size=(64, 64), shading=shading))
            self._render(FrameJob(small, True, True, None))

    # --- on the render thread -------------------------------------------------------------------

    def _render(self, job: FrameJob) -> tuple[FrameJob, dict[str, Any], dict[str, Any]]:
        scene = job.scene                 # drawn at the job's size: the frames carry that size
        drawn = scene if job.size in (None, scene.view.size) else scene.with_(
            view=replace(scene.view, size=job.size))
        frames = self._ensure_renderer().render_models(drawn, models=scene.view.models,
                                              shading=scene.view.shading, window_size=drawn.view.size)
        images = not job.composed or self.followers > 0
        updates = present.present(frames, display=scene.view.display, mark_clipped=job.show_clipped,
                                  show_diff=job.show_diff, keys=view_keys(scene.view.models),
                                  slots=VIEW_SLOTS, images=images)
        if images:
            updates["img_seq"] = job.seq
        updates["shown_seq"] = job.seq                     # which change the views show (= scene_seq)
        updates["served"] = served(job.received)
        updates["refining"] = not job.final                # a smaller frame: the full one follows
        updates.update(self._frame_keys())                 # the size the views are drawn at
        if job.probe_at is not None:
            updates["probe"] = probe_view(frames, *pixel_at(frames, job.probe_at))
        return job, frames, updates

    def _rendered(self, job: FrameJob, result: tuple[FrameJob, dict[str, Any], dict[str, Any]]) -> None:
        _, frames, updates = result
        with self._lock:
            self.frames, self._shown = frames, (job.seq, job.scene)
        updates.update(self._plots.updates(job.scene))     # published frames only (not the warm-up's)
        updates["busy"] = self.worker.frame_pending
        updates["frame_count"] = self.worker.completed
        self._publish(updates)
        if self._frame_shown is not None:
            self._frame_shown(job.scene, frames)
        if not job.final:                 # the full size once the motion pauses
            self.worker.when_idle(lambda: self.refine(job.seq), REFINE_DELAY)
            return
        # the insight cards (a mathtext formula: ~0.1 s) once the user pauses: never before a frame
        at = None if job.probe_at is None else pixel_at(frames, job.probe_at)

        def settled() -> None:          # the page's weights first: the next colour change is instant
            with self._lock:
                self.composer.push(job.scene, frames, view_keys(job.scene.view.models))
            self.insight(job.scene, frames, at)
        self.worker.when_idle(settled, INSIGHT_DELAY)

    def insight(self, scene: Scene, frames: Mapping[str, Any], probe_at: Any) -> None:
        """The insight cards for ``scene`` (on the render thread; again only when they change)."""
        from .cards import DEFAULT_CARD_FIT, insight_updates

        fit = self.card_fit or DEFAULT_CARD_FIT
        key = (scene, probe_at, fit)
        if key != self._insight_key:
            self._insight_key = key
            try:
                self._publish(insight_updates(scene, frames, probe_at, fit))
            except Exception as exc:  # noqa: BLE001 - an insight card must never stop the views
                self._publish({"formula_note": f"insight unavailable: {exc}"})

    def _failed(self, job: FrameJob, exc: BaseException) -> None:
        self._publish({"error": f"could not render this scene: {files.public_message(str(exc))}",
                       "busy": self.worker.frame_pending})

    def trim(self, keep: int = 0) -> None:
        """Let the renderer keep only its ``keep`` most recent visibility buffers (on the render
        thread, after the frame it may be drawing)."""
        renderer = self._renderer
        if renderer is not None:
            self.worker.call(lambda: renderer.trim(keep))

    def close(self) -> None:
        """Stop the worker and free the renderer's VTK window (if this session made it)."""
        self.worker.close()
        if self._owns_renderer and self._renderer is not None:
            self._renderer.close()
            self._renderer = None
