"""The trame app: initial state, the page layout built once, and handlers that only delegate.

Everything the page does is a method of :class:`explorer.web.session.Session` (no trame there);
``App`` turns page events into those calls and writes the returned updates into the shared trame
state.  One server process has one state: every browser tab shows the same scene.  With an
:class:`~explorer.web.access.Access` (``explorer serve`` always gives one) only the teacher's page
can change it; the others follow (:mod:`explorer.web.guard` enforces it on the server).

Hooks for other parts of the explorer (lessons, the accuracy panel):
- :attr:`App.scene` the current scene; :meth:`App.apply_scene` sets every control from a Scene;
- :meth:`App.add_frame_listener` ``fn(scene, frames)`` after each frame is shown;
- :meth:`App.run_in_worker` long work off the event loop with the page's progress bar;
- :meth:`App.publish` page-state updates from any thread (e.g. a plug-in's own worker);
- panels: :mod:`explorer.web.panels` (``panels(app)`` in a plug-in module, or ``App(panels=…)``).
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from trame.app import TrameApp
from trame.decorators import change, trigger
from trame.ui.vuetify3 import VAppLayout
from trame.widgets import client, html
from trame.widgets import vuetify3 as v3

from ..core.scene import Scene
from . import files, views
from .access import FOLLOWER, Access
from .fit import MAX_SIDE_ITEMS
from .panels import Panel, attrs, icon_button, plugin_panels
from .panels.lights import ambient_card, lights_card
from .panels.material import material_card
from .panels.view import display_card, files_card, mesh_card, mesh_items, model_items, viewer_card
from .session import OPTION_KEYS, Session
from .state import LIGHT_SLOTS, SCENE_KEYS, StateError

STATIC = Path(__file__).with_name("static")
TITLE = "Lighting Explorer"

INITIAL_STATE: dict[str, Any] = {
    "error": "", "busy": False, "busy_message": "", "projector": False, "drawer": True,
    "img_a": "", "img_b": "", "img_diff": "", "img_seq": 0, "tint": None, "diff_bar": "", "diff_scale": 0,
    "diff_max": 0,
    "time_a": "", "time_b": "", "plan_a": [], "plan_b": [],
    "clipped_a": "", "clipped_b": "", "frame_count": 0, "shown_param": "",
    "view_w": 512, "view_h": 512, "view_full": 512, "view_fit": None, "view_fit_shown": None,
    "refining": False,
    "max_side_items": MAX_SIDE_ITEMS, "trame__title": TITLE,
    "probe": None, "lobe_plot": "", "lobe_text": "", "albedo_plot": "", "albedo_text": "",
    "formula_img": "", "formula_text": "", "formula_note": "", "mesh_upload": None, "scene_upload": None,
    "upload_note": "", "mesh_items": mesh_items(), "model_items": model_items(),
    "model_b_items": model_items(second=True),
    "open_panels": ["material", "lights"], "follower_count": 0,
    **{f"l{i}_att_plot": "" for i in range(LIGHT_SLOTS)},
    **{f"l{i}_att_text": "" for i in range(LIGHT_SLOTS)},
}

VIEW_KEYS = {"ArrowLeft": (-15, 0), "ArrowRight": (15, 0), "ArrowUp": (0, -15), "ArrowDown": (0, 15)}


def builtin_panels() -> list[Panel]:
    """The drawer's own cards, in order."""
    return [Panel("material", "Material  C_d, k_a, k_d, k_s, h", lambda app: material_card(),
                  "mdi-palette", order=10, open=True),
            Panel("lights", "Lights  I, d, 1/(c1+c2·d+c3·d²)", lambda app: lights_card(), "mdi-lightbulb",
                  order=20, open=True),
            Panel("ambient", "Ambient light  I_a", lambda app: ambient_card(), "mdi-weather-sunny", order=30),
            Panel("mesh", "Shading & mesh", lambda app: mesh_card(), "mdi-triangle-outline", order=40),
            Panel("viewer", "Viewer & camera", lambda app: viewer_card(), "mdi-eye", order=50),
            Panel("display", "Views & display", lambda app: display_card(), "mdi-monitor", order=60),
            Panel("files", "Screenshot, scene files, link", lambda app: files_card(), "mdi-share-variant",
                  order=70)]


class App(TrameApp):
    """The web explorer (``explorer serve``)."""

    def __init__(self, server: Any = None, *, scene: Scene | None = None,
                 panels: Sequence[Panel] = (), lessons_dirs: Sequence[str] = (),
                 access: Access | None = None) -> None:
        super().__init__(server)
        self.access = access                            #: who may change what (None: anyone)
        self.lessons_dirs = tuple(lessons_dirs)       #: a teacher's lesson folders (``--lessons``)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._early: list[dict[str, Any]] = []
        self._early_lock = threading.Lock()
        self._listeners: list[Callable[[Scene, dict[str, Any]], None]] = []
        self.session = Session(scene, publish=self.publish, send_weights=self._send_weights)
        self.state.update({**INITIAL_STATE, **self.session.state()})
        self.state.client_only("orbit_drag")
        self.panels = sorted([*builtin_panels(), *plugin_panels(self), *panels], key=lambda p: p.order)
        self.state.open_panels = [p.key for p in self.panels if p.open]
        self._build_ui()
        self.ctrl.on_server_ready.add(self._on_ready)
        if access is not None:
            from .guard import install

            install(self.server, access, current_values=self._values,
                    on_followers=self._on_followers)

    # --- hooks for lessons and other panels --------------------------------------------------------

    @property
    def scene(self) -> Scene:
        """The scene the page shows now."""
        return self.session.scene

    def apply_scene(self, scene: Scene) -> None:
        """Set every control from ``scene`` and render it (refused scenes show a message)."""
        try:
            self._set(self.session.apply_scene(scene))
        except StateError as exc:
            self._set({"error": str(exc)})

    def add_frame_listener(self, fn: Callable[[Scene, dict[str, Any]], None]) -> None:
        """Call ``fn(scene, frames)`` on the event loop after each new frame is shown."""
        self._listeners.append(fn)

    async def run_in_worker(self, fn: Callable[[], Any], message: str = "working …") -> Any:
        """Run ``fn()`` on the render thread (never blocking the page), with the progress bar on."""
        self._set({"busy": True, "busy_message": message})
        try:
            return await asyncio.wrap_future(self.session.worker.call(fn))
        finally:
            self._set({"busy": self.session.worker.frame_pending, "busy_message": ""})

    # --- state plumbing ----------------------------------------------------------------------------

    def _set(self, updates: dict[str, Any]) -> None:
        with self.state:
            self.state.update(updates)

    def publish(self, updates: dict[str, Any]) -> None:
        """From any thread: apply ``updates`` on the event loop."""
        with self._early_lock:
            if self._loop is None:
                self._early.append(updates)
                return
        self._loop.call_soon_threadsafe(self._deliver, updates)

    def _deliver(self, updates: dict[str, Any]) -> None:
        self._set(updates)
        if "frame_count" in updates and self._listeners and self.session.frames is not None:
            for fn in self._listeners:
                fn(self.session.scene, self.session.frames)

    def _on_followers(self, n: int) -> None:
        joined = n > self.session.followers
        self.session.followers = n                      # followers need images of every change
        self._set({"follower_count": n})
        if joined:          # the last colour changes may have been composed in the page: no image
            self.session.request_render()

    def _send_weights(self, message: dict[str, Any]) -> None:
        """From the render thread: the views' weights, binary, to the pages that change the scene
        (every page without an Access; with one, not the followers: they keep their JPEGs)."""
        from .tint import WEIGHTS_TOPIC

        def send() -> None:
            roles = None if self.access is None else self.access.roles
            targets = [None] if roles is None else [c for c, r in roles.items() if r != FOLLOWER]
            for client_id in targets:
                self.server.protocol.publish(WEIGHTS_TOPIC, message, client_id=client_id)
        if self._loop is not None:
            self._loop.call_soon_threadsafe(send)

    def _values(self, keys: list[str]) -> dict[str, Any]:
        """The state's current values of ``keys`` (those it has), to put a follower's page right."""
        return {key: self.state[key] for key in keys if self.state.has(key)}

    def _on_ready(self, **_: Any) -> None:
        with self._early_lock:
            self._loop = asyncio.get_event_loop()
            early, self._early = self._early, []
        for updates in early:
            self._deliver(updates)
        self._warm_up()
        self.session.request_render()
        self.announce()

    def announce(self) -> None:
        """Say where the page is, once serving: ``explorer serve`` prints :meth:`addresses`
        (:mod:`explorer.web.notebook` shows an iframe instead)."""
        print("\n".join(self.addresses()), flush=True)

    def _warm_up(self) -> None:
        """Compile the renderer's loops before the first visitor's frame (which waits behind it),
        saying so on the page meanwhile."""
        self._set({"busy": True, "busy_message": "warming up …"})
        future = self.session.worker.call(self.session.warm_up)
        future.add_done_callback(lambda f: self.publish(
            {"busy_message": "" if f.exception() is None else f"warm-up failed: {f.exception()}"}))

    def addresses(self) -> list[str]:
        """What ``explorer serve`` prints: the teacher's URL first (exactly that line), then the rest."""
        host = self.server.server_options.host
        if host in ("0.0.0.0", "::", ""):
            import socket

            host = socket.gethostname()
        base = f"http://{'[' + host + ']' if ':' in host else host}:{self.server.port}/"
        if self.access is None:
            return [base, f"{TITLE} serving on {base} (no token: every page can change the scene)"]
        if getattr(self, "classroom", None) is not None:       # explorer serve --sessions
            return [f"{base}?token={self.access.token}", self.classroom.addresses(base)]
        return [f"{base}?token={self.access.token}",
                f"{TITLE} serving on {base} — open the line above (the teacher's page, with the token); "
                f"students open {base} and follow (view only)"]

    # --- page events: all delegate ----------------------------------------------------------------

    @change(*SCENE_KEYS, *OPTION_KEYS)
    def _on_controls(self, **values: Any) -> None:
        self.state.update(self.session.on_change(values, set(self.state.modified_keys)))

    @change("view_fit", "view_max")
    def _on_fit(self, view_fit: Any = None, view_max: Any = None, **_: Any) -> None:
        if view_fit is not None:              # None: no page has measured its views yet
            self.state.update(self.session.set_fit(view_fit, view_max))

    @change("projector")
    def _on_projector(self, projector: Any, **_: Any) -> None:
        self.state.drawer = not bool(projector)

    @change("mesh_upload")
    async def _on_mesh_upload(self, mesh_upload: Any, **_: Any) -> None:
        if not mesh_upload:
            return
        try:
            (path, name), evicted = files.save_mesh_upload(mesh_upload), []
            spec = await self.run_in_worker(lambda: files.check_mesh_file(path, name, evicted),
                                            f"loading {name} …")
            self._set({**self.session.use_mesh(spec, name), "mesh_upload": None,
                       "upload_note": files.evicted_note(evicted)})
        except StateError as exc:
            self._set({"error": str(exc), "mesh_upload": None})

    @change("scene_upload")
    def _on_scene_upload(self, scene_upload: Any, **_: Any) -> None:
        if not scene_upload:
            return
        try:
            self.apply_scene(files.scene_from_upload(scene_upload))
        except StateError as exc:
            self.state.error = str(exc)
        self.state.scene_upload = None

    @trigger("open_link")
    def _open_link(self, search: Any = "") -> None:
        try:
            scene = files.scene_from_link(search)
        except StateError as exc:
            self.state.error = str(exc)
            return
        if scene is not None:
            self.apply_scene(scene)

    @trigger("orbit")
    def _orbit(self, dx: Any = 0, dy: Any = 0) -> None:
        self.state.update(self.session.orbit(dx, dy))

    @trigger("zoom")
    def _zoom(self, delta: Any = 0) -> None:
        self.state.update(self.session.zoom(delta))

    @trigger("view_key")
    def _view_key(self, key: Any = "") -> None:
        if key in VIEW_KEYS:
            self.state.update(self.session.orbit(*VIEW_KEYS[key]))
        elif key in ("+", "=", "-"):
            self.state.update(self.session.zoom(-100 if key != "-" else 100))
        elif key == "0":
            self.state.update(self.session.reset_camera())

    @trigger("reset_camera")
    def _reset_camera(self) -> None:
        self.state.update(self.session.reset_camera())

    @trigger("add_light")
    def _add_light(self) -> None:
        self.state.update(self.session.add_light())

    @trigger("remove_light")
    def _remove_light(self, index: Any = -1) -> None:
        self.state.update(self.session.remove_light(index))

    @trigger("probe")
    def _probe(self, view: Any = "", row: Any = -1, col: Any = -1) -> None:
        self.state.update(self.session.probe(view, row, col))

    @trigger("weights_held")
    def _weights_held(self, wid: Any = 0) -> None:
        self.session.composer.held(wid)

    @trigger("weights_missing")
    def _weights_missing(self) -> None:
        self.state.update(self.session.weights_missing())

    @trigger("clear_probe")
    def _clear_probe(self) -> None:
        self.state.update(self.session.clear_probe())

    @trigger("screenshot")
    async def _screenshot(self) -> bytes | None:
        frames, options = self.session.frames, dict(self.session.options)
        if not frames:
            self._set({"error": "nothing rendered yet"})
            return None
        return await self.run_in_worker(lambda: files.screenshot_png(frames, **options), "composing PNG …")

    @trigger("scene_link")
    def _scene_link(self) -> str:
        """The current scene as a link parameter (what the views will show once they settle)."""
        return self.session.derived(self.session.scene)["share_param"]

    @trigger("scene_toml")
    def _scene_toml(self) -> str:
        return files.scene_toml(self.session.scene)

    # --- the page ----------------------------------------------------------------------------------

    def _build_ui(self) -> None:
        self.server.enable_module({"serve": {"__explorer": str(STATIC)},
                                   "styles": ["__explorer/explorer.css"],
                                   "scripts": ["__explorer/explorer.js", "__explorer/tint.js"]})
        with VAppLayout(self.server, full_height=True) as layout:
            self.ui = layout
            self._toolbar()
            with v3.VNavigationDrawer(v_model=("drawer",), width=390, permanent=True, id="drawer"):
                self._panels("drawer")
            with v3.VMain(classes=("{'explorer-projector': projector}",), id="main"):
                html.Div("Following the teacher's screen — view only: the controls here change nothing.",
                         classes="follower-banner follower-only", id="follower-banner", role="status")
                views.error_banner()
                with html.Div(classes="content-row"):
                    with html.Div(classes="content-main"):
                        views.views_row()
                        with html.Div(classes="insights"):
                            for card in views.INSIGHT_CARDS:
                                card()
                        self._panels("below")
                    side = [p.show or "true" for p in self.panels if p.where == "side"]
                    if side:
                        # beside the views (in projector mode too) only while there is something:
                        # an open lesson
                        with html.Div(classes="content-side", id="content-side",
                                      v_if=" || ".join(f"({s})" for s in side)):
                            self._panels("side")
            client.ClientTriggers(mounted="trigger('open_link', [window.location.search])")

    def _toolbar(self) -> None:
        with v3.VAppBar(density="compact", color="primary", id="toolbar"):
            icon_button("mdi-menu", "controls", "Show or hide the controls", click="drawer = !drawer",
                        id="toolbar-drawer", variant="text")
            v3.VToolbarTitle(TITLE, classes="toolbar-title")
            html.Span("the Phong reflection model", classes="toolbar-subtitle")
            v3.VProgressLinear(indeterminate=True, absolute=True, location="bottom", color="amber",
                               classes=("{'busy-bar': true, active: busy}",), id="busy",
                               raw_attrs=attrs(aria_label="rendering"))
            html.Span("{{ busy_message }}", classes="busy-message mx-2", id="busy-message", role="status")
            with v3.VChip(v_show="follower_count > 0", classes="teacher-only mx-2", id="follower-count",
                          prepend_icon="mdi-account-multiple", variant="elevated", color="white"):
                html.Span("{{ follower_count }} following")
            for panel in (p for p in self.panels if p.where == "toolbar"):
                panel.build(self)
            icon_button("mdi-camera", "screenshot", "Screenshot: the views side by side with a caption, "
                        "scene embedded (PNG)", id="toolbar-screenshot", variant="text",
                        click="utils.download('lighting-explorer.png', trigger('screenshot'), 'image/png')")
            icon_button("mdi-camera-retake-outline", "reset camera", "Reset the camera (key 0 on a view)",
                        id="toolbar-reset-camera", variant="text", click="trigger('reset_camera')")
            icon_button(("projector ? 'mdi-projector-off' : 'mdi-projector'",), "projector mode",
                        "Projector mode: the views fill the screen, large labels; the controls one click "
                        "away (the menu button)", id="projector-toggle", variant="text",
                        click="projector = !projector",
                        raw_attrs=[':aria-pressed="projector ? \'true\' : \'false\'"'])

    def _panels(self, where: str) -> None:
        mine = [p for p in self.panels if p.where == where]
        if not mine:
            return
        if where != "drawer":
            for panel in mine:
                with v3.VCard(variant="outlined", classes="insight", id=f"panel-{panel.key}",
                              v_if=panel.show or "true"):
                    v3.VCardTitle(panel.title, classes="text-subtitle-1 py-1")
                    with v3.VCardText():
                        panel.build(self)
            return
        with v3.VExpansionPanels(v_model=("open_panels",), multiple=True, variant="accordion", id="panels"):
            for panel in mine:
                with v3.VExpansionPanel(value=panel.key, id=f"panel-{panel.key}"):
                    v3.VExpansionPanelTitle(panel.title, classes="panel-title")
                    with v3.VExpansionPanelText():
                        panel.build(self)
