"""One explorer session: the current scene, its camera, the render worker and the page's actions.

A :class:`Session` knows nothing about trame: every method takes plain values from the page and
returns a dict of page-state updates (or bytes/text for a download).  The bridge
(:mod:`explorer.web.server.app`) only forwards events here and writes the returned updates into the
trame state, so the whole behaviour can be tested without a browser.

Frames are the business of :class:`~explorer.web.session.rendering.Rendering`: they are drawn on
the render thread and handed to ``publish(updates)``, which the bridge moves onto its event loop.
A colour change that a page can compose from the views' weights it holds
(:mod:`explorer.web.session.tint`) goes out as colours only, and the frame is made afterwards.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from typing import Any

from ...core.lights import PointLight
from ...core.limits import RESOLUTION_RANGES
from ...core.scene import MeshSpec, Scene
from ...core.validation import shown
from . import files
from .coupling import blinn_factor_text, couple, h_to_slider
from .fit import MAX_SIDES, check_fit, check_max_side, fitted_size, interactive_size
from .orbit import drag, zoom
from .pagekeys import mesh_items
from .probing import pixel_at, probe_spot, probe_view
from .rendering import Rendering
from .state import (
    LIGHT_SLOTS,
    StateError,
    new_light,
    options_from_state,
    scene_from_state,
    size_items,
    state_from_scene,
)

#: Page keys the session listens to besides the scene's own (see :data:`state.SCENE_KEYS`).
OPTION_KEYS = ("h_log", "lock", "show_clipped", "show_diff")
#: Keys on a focused view: the arrows orbit (pixels of a drag), + / − zoom, 0 resets the camera.
VIEW_KEYS = {"ArrowLeft": (-15, 0), "ArrowRight": (15, 0), "ArrowUp": (0, -15), "ArrowDown": (0, 15)}
ZOOM_KEYS = {"+": -100, "=": -100, "-": 100}
def default_scene() -> Scene:
    """What the explorer opens with: the default material on a sphere, one point light."""
    return Scene(lights=(PointLight(position=(3.0, 3.0, 3.0)),))


class Session:
    """The state of one explorer: scene, camera, options, last frames, and the actions on them."""

    def __init__(self, scene: Scene | None = None, *, publish: Callable[[dict[str, Any]], None],
                 renderer: Any = None, send_weights: Callable[[dict[str, Any]], None] | None = None,
                 frame_shown: Callable[[Scene, dict[str, Any]], None] | None = None) -> None:
        self.scene = scene if scene is not None else default_scene()
        state_from_scene(self.scene)                      # refuse what the page cannot show
        self.home_camera = self.scene.camera
        self.options = {"show_clipped": False, "show_diff": False}
        self.lock = "off"
        self.lock_total = 1.0
        self.probe_at: tuple[str, float, float] | None = None   # (model, row, column) in [0, 1)
        self.link_shown = False                          #: the page shows the share link
        self.fit: tuple[int, int] | None = None          #: the teacher's view box (device px)
        self.max_side = MAX_SIDES[-1]                    #: the "largest view size" menu
        self.rendering = Rendering(publish=publish, frame_shown=frame_shown, send_weights=send_weights,
                                   renderer=renderer, full_size=self.render_size, frame_keys=self._frame_keys,
                                   current=lambda: (self.scene, self.options, self.probe_at))
        self.worker = self.rendering.worker               #: the render thread
        self.composer = self.rendering.composer           #: colour changes composed in the page

    @property
    def frames(self) -> dict[str, Any] | None:
        """The last frames shown (None before the first)."""
        return self.rendering.shown()

    @property
    def followers(self) -> int:
        """Pages following this one (they need images of every change)."""
        return self.rendering.followers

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
        file_name = "" if scene.mesh.path is None else files.mesh_file_name(scene.mesh.path)
        return {"h_log": h_to_slider(h), "blinn_factor": blinn_factor_text(h),
                "res_min": low, "res_max": high, "res_used": name in RESOLUTION_RANGES,
                "mesh_file_name": file_name, "mesh_items": mesh_items(file_name),
                "size_items": size_items(scene.view.size),
                "lock_total": round(self.lock_total, 4), **self._link(scene)}

    def _link(self, scene: Scene) -> dict[str, Any]:
        """The share link's parameter, while the page shows the link (the files card is open):
        TOML, zlib and base64 of the whole scene is work no slider step should pay for otherwise."""
        return {"share_param": files.link_param(scene)} if self.link_shown else {}

    def show_link(self, open_panels: Any) -> dict[str, Any]:
        """The page's open cards changed: the link is kept up to date while the files card is open."""
        self.link_shown = isinstance(open_panels, list) and "files" in open_panels
        return self._link(self.scene)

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
            message = self.rendering.tint(scene, options) if options == before else None
            if message is not None:                       # only colours changed: the page has W
                updates["tint"] = message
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

    def use_mesh(self, spec: MeshSpec, name: str, evicted: Collection[str] = ()) -> dict[str, Any]:
        """Show an uploaded (already validated) mesh file; the page names the uploads ``evicted``
        for it."""
        if not isinstance(spec, MeshSpec) or spec.path is None or not isinstance(name, str):
            raise StateError(f"use_mesh needs a mesh file's MeshSpec and its name, got {shown(spec)}")
        self.scene = self.scene.with_(mesh=spec)
        self.request_render()
        return {**state_from_scene(self.scene), **self.derived(self.scene), "error": "", "mesh_upload": None,
                "upload_note": files.evicted_note(list(evicted))}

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

    def view_key(self, key: Any) -> dict[str, Any]:
        """A key pressed on a focused view (:data:`VIEW_KEYS`, :data:`ZOOM_KEYS`, 0); others do nothing."""
        if not isinstance(key, str):
            return {}
        if key in VIEW_KEYS:
            return self.orbit(*VIEW_KEYS[key])
        if key in ZOOM_KEYS:
            return self.zoom(ZOOM_KEYS[key])
        return self.reset_camera() if key == "0" else {}

    def _camera(self, move: Callable[[Any], Any]) -> dict[str, Any]:
        """Move the camera with ``move(camera)``; a camera the scene refuses raises StateError."""
        try:
            self.scene = self.scene.with_(camera=move(self.scene.camera))
        except ValueError as exc:       # e.g. past the scene's coordinate limit
            raise StateError(f"the camera cannot go there: {exc}") from exc
        self.request_render(interactive=True)
        return self._link(self.scene)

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
        ``composed``: the page shows it from the weights it holds (:mod:`explorer.web.session.tint`), so
        the frame is made for the server's own use and for followers.
        """
        full = self.render_size()
        self.rendering.request(self.scene, self.options, self.probe_at,
                               size=interactive_size(full) if interactive else full, composed=composed)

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

    def set_card_fit(self, fit: Any) -> dict[str, Any]:
        """The teacher's page measured the formula card: draw the formula again for it."""
        return self.rendering.set_card_fit(fit, self.scene, self.probe_at)

    def warm_up(self) -> None:
        """Compile and warm the renderer before the first visitor's frame (worker thread)."""
        self.rendering.warm_up(self.scene)

    def _frame_keys(self) -> dict[str, Any]:
        """What each frame tells the page about its size: the full side, the view box it fills."""
        return {"view_full": self.render_size()[0],
                "view_fit_shown": None if self.fit is None else "x".join(map(str, self.fit))}

    # --- files, links, followers ------------------------------------------------------------------

    def save_mesh_upload(self, upload: Any) -> tuple[str, str]:
        """Store an uploaded mesh file (checked for size and name; not yet parsed): (path, name)."""
        return files.save_mesh_upload(upload)

    @staticmethod
    def check_mesh_file(path: str, name: str) -> tuple[MeshSpec, list[str]]:
        """Parse a stored upload (on the render thread: a child process reads it): its MeshSpec and
        the uploads the quota evicted for it."""
        evicted: list[str] = []
        return files.check_mesh_file(path, name, evicted), evicted

    def load_scene_upload(self, upload: Any) -> dict[str, Any]:
        """Show an uploaded scene file (refused: the message, nothing changed)."""
        try:
            return self.apply_scene(files.scene_from_upload(upload))
        except StateError as exc:
            return {"error": str(exc)}

    def open_link(self, search: Any) -> dict[str, Any]:
        """The page opened with ``?scene=…``: show that scene (none: nothing happens)."""
        try:
            scene = files.scene_from_link(search)
            return {} if scene is None else self.apply_scene(scene)
        except StateError as exc:
            return {"error": str(exc)}

    def share_param(self) -> str:
        """The current scene as a link parameter (what the views show once they settle)."""
        return files.link_param(self.scene)

    def shown_param(self) -> dict[str, Any]:
        """The last frames' sequence number and their scene's link parameter (``shown_seq`` on the
        page says whether the page has those frames yet); seq 0 and "" before the first frame."""
        shown = self.rendering.shown_scene()
        if shown is None:
            return {"seq": 0, "link": ""}
        return {"seq": shown[0], "link": files.link_param(shown[1])}

    def scene_toml(self) -> str:
        """The current scene as a scene file."""
        return files.scene_toml(self.scene)

    def screenshot_job(self, width: Any = None) -> tuple[Callable[[], bytes], int] | None:
        """(the job rendering the scene's screenshot ``width`` pixels wide, its panels' side): see
        :mod:`explorer.web.session.screenshot` (None: nothing is rendered yet)."""
        from .screenshot import screenshot_job

        frames, render = self.frames, self.rendering.export_frames
        return screenshot_job(self.scene, dict(self.options), width, render) if frames else None

    def set_followers(self, n: int) -> dict[str, Any]:
        """``n`` pages follow now: they need images of every change, so one who joins gets a frame
        (the last colour changes may have been composed in the page: no image of them yet)."""
        joined = n > self.rendering.followers
        self.rendering.followers = n
        if joined:
            self.request_render()
        return {"follower_count": n}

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
        self.worker.call(lambda: self.rendering.insight(scene, frames, at))   # formula with its numbers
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
            self.worker.call(lambda: self.rendering.insight(scene, frames, None))
        return {"probe": None}

    def trim(self, keep: int = 0) -> None:
        """Let the renderer keep only its ``keep`` most recent visibility buffers."""
        self.rendering.trim(keep)

    def close(self) -> None:
        """Stop the worker and free the renderer's VTK window (if this session made it)."""
        self.rendering.close()
