"""One explorer session: the current scene, its camera, the render worker and the page's actions.

A :class:`Session` knows nothing about trame: every method takes plain values from the page and
returns a dict of page-state updates (or bytes/text for a download).  The web app
(:mod:`explorer.web.app`) only forwards events here and writes the returned updates into the
trame state, so the whole behaviour can be tested without a browser.

Rendered frames arrive on the worker thread and are handed to ``publish(updates)``; the app
moves them onto its event loop.  A colour change that a page can compose from the views' weights
it holds (:mod:`explorer.web.tint`) goes out as colours only, and the frame is made afterwards.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, replace
from typing import Any

from ..core.lights import PointLight
from ..core.limits import RESOLUTION_RANGES
from ..core.scene import BUILTIN_MESHES, MeshSpec, Scene
from ..core.validation import shown
from . import files, present
from .coupling import blinn_factor_text, couple, h_to_slider
from .fit import MAX_SIDES, REFINE_DELAY, check_fit, check_max_side, fitted_size, interactive_size
from .orbit import drag, zoom
from .plots import AttenuationPlots
from .probing import VIEW_SLOTS, pixel_at, probe_spot, probe_view, view_keys
from .state import (
    LIGHT_SLOTS,
    StateError,
    new_light,
    options_from_state,
    scene_from_state,
    size_items,
    state_from_scene,
)
from .tint import Composer, tint
from .worker import Worker

#: Page keys the session listens to besides the scene's own (see :data:`state.SCENE_KEYS`).
OPTION_KEYS = ("h_log", "lock", "show_clipped", "show_diff")
#: Seconds without a new frame before the insight cards (lobe, formula) are brought up to date:
#: longer than the gap between two slider steps, so that dragging never waits for them.
INSIGHT_DELAY = 0.3
#: Seconds after a colour change composed in the page before the server makes its own frame of it
#: (for the probe, saving, followers): started at once, its work would delay the tint's sending.
COMPOSED_DELAY = 0.05


def default_scene() -> Scene:
    """What the explorer opens with: the default material on a sphere, one point light."""
    return Scene(lights=(PointLight(position=(3.0, 3.0, 3.0)),))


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


class Session:
    """The state of one explorer: scene, camera, options, last frames, and the actions on them."""

    def __init__(self, scene: Scene | None = None, *, publish: Callable[[dict[str, Any]], None],
                 renderer: Any = None, send_weights: Callable[[dict[str, Any]], None] | None = None) -> None:
        self.scene = scene if scene is not None else default_scene()
        state_from_scene(self.scene)                      # refuse what the page cannot show
        self.home_camera = self.scene.camera
        self.options = {"show_clipped": False, "show_diff": False}
        self.lock = "off"
        self.lock_total = 1.0
        self.probe_at: tuple[str, float, float] | None = None   # (model, row, column) in [0, 1)
        self.frames: dict[str, Any] | None = None
        self._publish = publish
        self._renderer = renderer
        self._owns_renderer = renderer is None            # made here: closed by close()
        self._plots = AttenuationPlots()
        self.fit: tuple[int, int] | None = None          #: the teacher's view box (device px)
        self.max_side = MAX_SIDES[-1]                    #: the "largest view size" menu
        self._insight_key: Any = None
        self.composer = Composer(send_weights)            #: colour changes composed in the page
        self.followers = 0                                #: pages following (they need images)
        self.seq = 0                                      #: scene changes so far
        self.worker: Worker[FrameJob, tuple[FrameJob, dict[str, Any], dict[str, Any]]] = Worker(
            self._render, self._rendered, self._failed)

    # --- state for the page -------------------------------------------------------------------

    def state(self) -> dict[str, Any]:
        """Every page key the scene and options decide."""
        out = state_from_scene(self.scene)
        out.update(self.derived(self.scene))
        out.update(self.options, lock=self.lock, view_max=self.max_side)
        return out

    def derived(self, scene: Scene) -> dict[str, Any]:
        """Read-only values shown next to the controls: slider positions, factors, the link."""
        h = scene.material.shininess
        name = scene.mesh.name
        low, high = RESOLUTION_RANGES.get(name, (1, 1))
        file_name = ""
        items = [{"title": n, "value": n} for n in BUILTIN_MESHES]
        if scene.mesh.path is not None:
            file_name = files.mesh_file_name(scene.mesh.path)
            items.append({"title": f"file: {file_name}", "value": "file"})
        return {"h_log": h_to_slider(h), "blinn_factor": blinn_factor_text(h),
                "res_min": low, "res_max": high, "res_used": name in RESOLUTION_RANGES,
                "mesh_file_name": file_name, "mesh_items": items, "size_items": size_items(scene.view.size),
                "share_param": files.link_param(scene), "lock_total": round(self.lock_total, 4)}

    # --- changes from the page ----------------------------------------------------------------

    def on_change(self, values: Mapping[str, Any], modified: Collection[str]) -> dict[str, Any]:
        """The page changed some controls: validate, couple (h slider, lock), maybe re-render.

        Refused (any bad value of any type): the scene, options and lock stay as they were, and the
        updates set every control back to them, with the message in ``error``.
        """
        try:
            if not isinstance(values, Mapping) or not isinstance(modified, Collection):
                raise StateError(f"a page change must be a mapping of values and the keys it "
                                 f"changed, got {shown(values)} and {shown(modified)}")
            coupled = couple(values, {k for k in modified if isinstance(k, str)}, self.lock,
                             self.lock_total)
            options = options_from_state(coupled.values, self.options)
            scene = scene_from_state(coupled.values, self.scene)
        except StateError as exc:
            return self.refused(exc)
        updates = coupled.updates
        self.lock, self.lock_total = coupled.lock, coupled.lock_total
        updates["lock_total"] = round(self.lock_total, 4)
        changed = scene != self.scene or options != self.options
        before, self.options = self.options, options
        if scene != self.scene:
            updates.update(self.derived(scene))
        self.scene = scene
        if changed:
            updates["error"] = ""
            if options == before and self.composer.can_tint(scene, self.render_size()):
                self.seq += 1                             # only colours changed: the page has W
                updates["tint"] = tint(scene, view_keys(scene.view.models), self.composer.wid, self.seq,
                                       **options)
                self.request_render(composed=True)        # the server's own frame, a little later
            else:
                self.request_render(interactive=True)
        return updates

    def refused(self, exc: StateError) -> dict[str, Any]:
        """The updates for a refused action: every control as the current scene has it, and why."""
        return {**self.state(), "error": str(exc)}

    def apply_scene(self, scene: Scene) -> dict[str, Any]:
        """Show ``scene`` (a lesson step, a loaded file, a link): every control is set from it."""
        if not isinstance(scene, Scene):
            raise StateError(f"apply_scene needs an explorer.Scene, got {type(scene).__name__}")
        state_from_scene(scene)                           # refuse what the page cannot show
        self.scene = scene
        self.home_camera = scene.camera
        self.request_render()
        return {**self.state(), "error": ""}

    def use_mesh(self, spec: MeshSpec, name: str) -> dict[str, Any]:
        """Show an uploaded (already validated) mesh file."""
        if not isinstance(spec, MeshSpec) or spec.path is None or not isinstance(name, str):
            raise StateError(f"use_mesh needs a mesh file's MeshSpec and its name, got {shown(spec)}")
        self.scene = self.scene.with_(mesh=spec)
        self.request_render()
        return {**state_from_scene(self.scene), **self.derived(self.scene), "error": ""}

    # --- camera ---------------------------------------------------------------------------------

    @staticmethod
    def _delta(name: str, value: Any, limit: float = 1.0e4) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(value) <= limit:
            raise StateError(f"{name} must be a finite number of pixels (|{name}| ≤ {limit:g}), "
                             f"got {shown(value)}")               # (NaN fails the comparison too)
        return float(value)

    def orbit(self, dx: Any, dy: Any) -> dict[str, Any]:
        """Turn the camera for a drag of (dx, dy) pixels on a view."""
        try:
            dx, dy = self._delta("dx", dx), self._delta("dy", dy)
            return self._camera(lambda camera: drag(camera, dx, dy))
        except StateError as exc:
            return self.refused(exc)

    def zoom(self, delta: Any) -> dict[str, Any]:
        """Zoom for a wheel delta (100 per notch, negative = closer)."""
        try:
            delta = self._delta("wheel delta", delta)
            return self._camera(lambda camera: zoom(camera, delta))
        except StateError as exc:
            return self.refused(exc)

    def reset_camera(self) -> dict[str, Any]:
        """Back to the camera the scene came with (projection kept as the viewer asks)."""
        def home(_: Any) -> Any:
            return self.home_camera.for_viewer(self.scene.viewer)

        try:
            return self._camera(home)
        except StateError as exc:
            return self.refused(exc)

    def _camera(self, move: Callable[[Any], Any]) -> dict[str, Any]:
        """Move the camera with ``move(camera)``; a camera the scene refuses raises StateError."""
        try:
            self.scene = self.scene.with_(camera=move(self.scene.camera))
        except ValueError as exc:       # e.g. past the scene's coordinate limit
            raise StateError(f"the camera cannot go there: {exc}") from exc
        self.request_render(interactive=True)
        return {"share_param": self.derived(self.scene)["share_param"]}

    # --- lights ---------------------------------------------------------------------------------

    def add_light(self) -> dict[str, Any]:
        """One more point light (up to four), placed where the others are not."""
        n = len(self.scene.lights)
        if n >= LIGHT_SLOTS:
            return self.refused(StateError(f"a scene has at most {LIGHT_SLOTS} lights"))
        return self._lights(self.scene.lights + (new_light(n),))

    def remove_light(self, index: Any) -> dict[str, Any]:
        """Remove light ``index`` (0-based); the lights after it move up."""
        n = len(self.scene.lights)
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < n:
            return self.refused(StateError(f"light index must be a whole number in [0, {n - 1}], "
                                           f"got {shown(index)}"))
        return self._lights(self.scene.lights[:index] + self.scene.lights[index + 1:])

    def _lights(self, lights: tuple[Any, ...]) -> dict[str, Any]:
        self.scene = self.scene.with_(lights=lights)
        self.request_render()
        return {**state_from_scene(self.scene), **self.derived(self.scene), "error": ""}

    # --- rendering (worker thread) ----------------------------------------------------------------

    def request_render(self, *, interactive: bool = False, composed: bool = False) -> None:
        """Ask for frames of the current scene; a newer request replaces a waiting one.

        ``interactive`` (a slider or the camera moves): at most 512² (:func:`fit.interactive_size`),
        rendered again at full size once the changes pause (:data:`fit.REFINE_DELAY`).
        ``composed``: the page shows it from the weights it holds (:mod:`explorer.web.tint`), so
        the frame is made for the server's own use and for followers.
        """
        full = self.render_size()
        size = interactive_size(full) if interactive else full
        if not composed:                                  # a composed frame shows the tint's seq
            self.seq += 1
        self._publish({"busy": True})
        self.worker.submit(FrameJob(self.scene, self.options["show_clipped"], self.options["show_diff"],
                                    self.probe_at, size=size, final=size == full, seq=self.seq,
                                    composed=composed), delay=COMPOSED_DELAY if composed else 0.0)

    def render_size(self) -> tuple[int, int]:
        """The size of a full frame: fitted to the teacher's view box, else the scene's own."""
        return self.scene.view.size if self.fit is None else fitted_size(self.fit, self.max_side)

    def set_fit(self, fit: Any, max_side: Any) -> dict[str, Any]:
        """The teacher's page measured its view box ``fit`` (device pixels) or picked ``max_side``:
        render at the new size (nothing happens if it is the same)."""
        try:
            fit, max_side = check_fit(fit), check_max_side(max_side)
        except StateError as exc:
            return {"error": str(exc), "view_max": self.max_side}
        before = self.render_size()
        self.fit, self.max_side = fit, max_side
        if self.render_size() != before:
            self.request_render()
            return {}
        return {"view_fit_shown": "x".join(map(str, fit))}    # the views already have that size

    def warm_up(self) -> None:
        """Compile and warm the renderer (numba's loops, VTK's context) with small frames of every
        shading, so that the first visitor's first frame is as fast as any other (worker thread)."""
        scene = self.scene
        for shading in ("flat", "vertex", "pixel"):
            small = scene.with_(view=replace(scene.view, size=(64, 64), shading=shading))
            self._render(FrameJob(small, True, True, None))

    def _render(self, job: FrameJob) -> tuple[FrameJob, dict[str, Any], dict[str, Any]]:
        if self._renderer is None:
            from ..renderer.render import Renderer
            self._renderer = Renderer()
        scene = job.scene                 # drawn at the job's size: the frames carry that size
        drawn = scene if job.size in (None, scene.view.size) else scene.with_(
            view=replace(scene.view, size=job.size))
        frames = self._renderer.render_models(drawn, models=scene.view.models,
                                              shading=scene.view.shading, window_size=drawn.view.size)
        images = not job.composed or self.followers > 0
        updates = present.present(frames, display=scene.view.display, mark_clipped=job.show_clipped,
                                  show_diff=job.show_diff, keys=view_keys(scene.view.models),
                                  slots=VIEW_SLOTS, images=images)
        if images:
            updates["img_seq"] = job.seq
        updates.update(self._plots.updates(scene))
        updates["shown_param"] = files.link_param(scene)   # which scene the views show (= share_param)
        updates["refining"] = not job.final                # a smaller frame: the full one follows
        updates["view_full"] = self.render_size()[0]
        updates["view_fit_shown"] = None if self.fit is None else "x".join(map(str, self.fit))
        if job.probe_at is not None:
            updates["probe"] = probe_view(frames, *pixel_at(frames, job.probe_at))
        return job, frames, updates

    def _rendered(self, job: FrameJob, result: tuple[FrameJob, dict[str, Any], dict[str, Any]]) -> None:
        _, frames, updates = result
        self.frames = frames
        updates["busy"] = self.worker.frame_pending
        updates["frame_count"] = self.worker.completed
        self._publish(updates)
        if not job.final:                 # the full size once the motion pauses
            self.worker.when_idle(self.request_render, REFINE_DELAY)
            return
        # the insight cards (a mathtext formula: ~0.1 s) once the user pauses: never before a frame
        at = None if job.probe_at is None else pixel_at(frames, job.probe_at)

        def settled() -> None:          # the page's weights first: the next colour change is instant
            self.composer.push(job.scene, frames, view_keys(job.scene.view.models))
            self._publish_insight(job.scene, frames, at)
        self.worker.when_idle(settled, INSIGHT_DELAY)

    def _publish_insight(self, scene: Scene, frames: Mapping[str, Any], probe_at: Any) -> None:
        from .cards import insight_updates

        key = (scene, probe_at)
        if key != self._insight_key:
            self._insight_key = key
            try:
                self._publish(insight_updates(scene, frames, probe_at))
            except Exception as exc:  # noqa: BLE001 - an insight card must never stop the views
                self._publish({"formula_note": f"insight unavailable: {exc}"})

    def _failed(self, job: FrameJob, exc: BaseException) -> None:
        self._publish({"error": f"could not render this scene: {files.public_message(str(exc))}",
                       "busy": self.worker.frame_pending})

    # --- the pixel probe ------------------------------------------------------------------------

    def probe(self, view: Any, row: Any, col: Any) -> dict[str, Any]:
        """Probe pixel (row, col) of a view ("phong" or "blinn") as the page shows it now: every
        term, computed by the core.  Later frames (another size) probe the same spot."""
        try:
            self.probe_at = probe_spot(self.scene.view.models, self._shown_size(), view, row, col)
        except StateError as exc:
            return self.refused(exc)
        if self.frames is None:
            return {}
        frames, scene = self.frames, self.scene
        at = pixel_at(frames, self.probe_at)
        self.worker.call(lambda: self._publish_insight(scene, frames, at))   # formula with its numbers
        return {"probe": probe_view(frames, *at), "error": ""}

    def _shown_size(self) -> tuple[int, int]:
        """(width, height) of the frames the page shows (before any: the size they will have)."""
        if self.frames:
            rows, cols = next(iter(self.frames.values())).rgb.shape[:2]
            return cols, rows
        return self.render_size()

    def weights_missing(self) -> dict[str, Any]:
        """A page lacks the weights (a new tab, a reconnect, colours for weights it does not hold):
        a frame as images, and its weights once the controls pause."""
        self.composer.forget()
        self.request_render()
        return {}

    def clear_probe(self) -> dict[str, Any]:
        """Forget the probed pixel (the formula goes back to symbols)."""
        self.probe_at = None
        if self.frames is not None:
            frames, scene = self.frames, self.scene
            self.worker.call(lambda: self._publish_insight(scene, frames, None))
        return {"probe": None}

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
