"""The bridge between trame and the session: the only writer of page state; handlers that only delegate.

Everything the page does is a method of :class:`explorer.web.session.session.Session` (no trame
there), which returns page-state updates; :class:`App` turns page events into those calls and
writes the updates into the shared trame state — :meth:`App.update` on the event loop,
:meth:`App.publish` from any thread.  Nothing else writes page state (``tests/web`` checks it
with a guarded state).  One server process has one state: every browser tab shows the same
scene.  With an :class:`~explorer.web.server.access.Access` (``explorer serve`` always gives one)
only the teacher's page can change it; the others follow (:mod:`explorer.web.server.guard`
enforces it on the server).

Hooks for other parts of the explorer (lessons, the accuracy card, the class):
- :attr:`App.scene` the current scene; :meth:`App.apply_scene` sets every control from a Scene;
- :meth:`App.add_frame_listener` ``fn(scene, frames)`` after each frame is shown;
- :meth:`App.run_in_worker` long work off the event loop with the page's progress bar;
- panels: :mod:`explorer.web.page.panel`, the plug-ins of :mod:`explorer.web.server.plugins`, or
  ``App(panels=…)``.
"""

from __future__ import annotations

import asyncio
import os
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from trame.app import TrameApp
from trame.decorators import change, trigger

from ...core.scene import Scene
from ..page.layout import build_page, builtin_panels
from ..page.panel import Panel
from ..session.pagekeys import TITLE, initial_state
from ..session.preview import Previews
from ..session.session import OPTION_KEYS, Session
from ..session.state import SCENE_KEYS, StateError
from .access import FOLLOWER, Access
from .plugins import PLUGINS


class App(TrameApp):
    """The web explorer (``explorer serve``)."""

    #: Where the page is served and over what (``explorer serve --base-url``, ``--certfile``).
    base_url, scheme = "/", "http"

    def __init__(self, server: Any = None, *, scene: Scene | None = None,
                 panels: Sequence[Panel] = (), lessons_dirs: Sequence[str] = (),
                 access: Access | None = None) -> None:
        super().__init__(server)
        if os.environ.get("EXPLORER_ONE_WRITER"):           # a developer's check: the tests set it
            from .onewriter import guard_writes

            guard_writes(self.state)
        self.access = access                            #: who may change what (None: anyone)
        self.lessons_dirs = tuple(lessons_dirs)       #: a teacher's lesson folders (``--lessons``)
        self.lessons: Any = None                      #: the lessons' controller (None: no course)
        self.classroom: Any = None                    #: sessions mode, the teacher's side
        self.student: Any = None                      #: sessions mode, a student's link to the class
        self._loop: asyncio.AbstractEventLoop | None = None
        self._early: list[Callable[[], None]] = []
        self._early_lock = threading.Lock()
        self._listeners: list[Callable[[Scene, dict[str, Any]], None]] = []
        self.previews = Previews()                    #: followers' previews of share links
        self.session = Session(scene, publish=self.publish, send_weights=self._send_weights,
                               frame_shown=self._frame_shown)
        self.update({**initial_state(), **self.session.state()})
        self.state.client_only("orbit_drag")
        plugged = [p for plugin in PLUGINS for p in plugin(self)]
        self.panels = sorted([*builtin_panels(), *plugged, *panels], key=lambda p: p.order)
        self.update({"open_panels": [p.key for p in self.panels if p.open]})
        self.ui = build_page(self.server, self.panels)
        self.ctrl.on_server_ready.add(self._on_ready)
        self.guard: Any = None                          #: the connections' guard (with an Access)
        if access is not None:
            from .guard import install

            self.guard = install(self.server, access, current_values=self._values,
                                 on_followers=lambda n: self.update(self.session.set_followers(n)))

    # --- hooks for lessons and other panels --------------------------------------------------------

    @property
    def scene(self) -> Scene:
        """The scene the page shows now."""
        return self.session.scene

    def apply_scene(self, scene: Scene) -> None:
        """Set every control from ``scene`` and render it (refused scenes show a message)."""
        try:
            self.update(self.session.apply_scene(scene))
        except StateError as exc:
            self.update({"error": str(exc)})

    def add_frame_listener(self, fn: Callable[[Scene, dict[str, Any]], None]) -> None:
        """Call ``fn(scene, frames)`` on the event loop after each new frame is shown."""
        self._listeners.append(fn)

    async def run_in_worker(self, fn: Callable[[], Any], message: str = "working …") -> Any:
        """Run ``fn()`` on the render thread (never blocking the page), with the progress bar on."""
        self.update({"busy": True, "busy_message": message})
        try:
            return await asyncio.wrap_future(self.session.worker.call(fn))
        finally:
            self.update({"busy": self.session.worker.frame_pending, "busy_message": ""})

    # --- the one writer of page state --------------------------------------------------------------

    def update(self, updates: dict[str, Any]) -> None:
        """On the event loop: write ``updates`` into the page state (and send them), with the
        sequence number of the scene now (``scene_seq``: the views show it once ``shown_seq`` is it)."""
        with self.state:
            self.state.update({**updates, "scene_seq": self.session.rendering.seq})

    def publish(self, updates: dict[str, Any]) -> None:
        """From any thread: :meth:`update` on the event loop."""
        self._on_loop(lambda: self.update(updates))

    def _on_loop(self, fn: Callable[[], None]) -> None:
        """Run ``fn`` on the event loop, in order (before the server is ready: once it is)."""
        with self._early_lock:
            if self._loop is None:
                self._early.append(fn)
                return
        self._loop.call_soon_threadsafe(fn)

    def _frame_shown(self, scene: Scene, frames: dict[str, Any]) -> None:
        """From the render thread, after the frame's updates were published: the frame listeners."""
        self._on_loop(lambda: [fn(scene, frames) for fn in self._listeners])

    def _send_weights(self, message: dict[str, Any]) -> None:
        """From the render thread: the views' weights, binary, to the pages that change the scene
        (every page without an Access; with one, not the followers: they keep their JPEGs)."""
        from ..session.tint import WEIGHTS_TOPIC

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
        for fn in early:
            fn()
        self._warm_up()
        self.session.request_render()
        self.announce()

    def announce(self) -> None:
        """Say where the page is, once serving: ``explorer serve`` prints :meth:`addresses`
        (:mod:`explorer.web.server.notebook` shows an iframe instead)."""
        print("\n".join(self.addresses()), flush=True)

    def _warm_up(self) -> None:
        """Compile the renderer's loops before the first visitor's frame (which waits behind it),
        saying so on the page meanwhile."""
        self.update({"busy": True, "busy_message": "warming up …"})
        future = self.session.worker.call(self.session.warm_up)
        future.add_done_callback(lambda f: self.publish(
            {"busy_message": "" if f.exception() is None else f"warm-up failed: {f.exception()}"}))

    def addresses(self) -> list[str]:
        """What ``explorer serve`` prints: the teacher's URL first (exactly that line), then the rest."""
        host = self.server.server_options.host
        if host in ("0.0.0.0", "::", ""):
            import socket

            host = socket.gethostname()
        host = f"[{host}]" if ":" in host else host
        base = f"{self.scheme}://{host}:{self.server.port}{self.base_url}"
        if self.access is None:
            return [base, f"{TITLE} serving on {base} (no token: every page can change the scene)"]
        if self.classroom is not None:                  # explorer serve --sessions
            return [f"{base}?token={self.access.token}", self.classroom.addresses(base)]
        return [f"{base}?token={self.access.token}",
                f"{TITLE} serving on {base} — open the line above (the teacher's page, with the token); "
                f"students open {base} and follow (view only)"]

    # --- page events: all delegate ----------------------------------------------------------------

    @change(*SCENE_KEYS, *OPTION_KEYS)
    def _on_controls(self, **values: Any) -> None:
        self.session.rendering.received = time.time()      # the change's server stage starts
        try:
            self.update(self.session.on_change(values, set(self.state.modified_keys)))
        finally:
            self.session.rendering.received = 0.0

    @change("view_fit", "view_max")
    def _on_fit(self, view_fit: Any = None, view_max: Any = None, **_: Any) -> None:
        if view_fit is not None:              # None: no page has measured its views yet
            self.update(self.session.set_fit(view_fit, view_max))

    @change("card_fit")
    def _on_card_fit(self, card_fit: Any = None, **_: Any) -> None:
        if card_fit is not None:              # None: no page has measured its formula card yet
            self.update(self.session.set_card_fit(card_fit))

    @change("open_panels")
    def _on_open_panels(self, open_panels: Any = None, **_: Any) -> None:
        self.update(self.session.show_link(open_panels))

    @change("projector")
    def _on_projector(self, projector: Any, **_: Any) -> None:
        self.update({"drawer": not bool(projector)})

    @change("mesh_upload")
    async def _on_mesh_upload(self, mesh_upload: Any, **_: Any) -> None:
        if mesh_upload:
            try:
                path, name = self.session.save_mesh_upload(mesh_upload)
                spec, evicted = await self.run_in_worker(lambda: self.session.check_mesh_file(path, name),
                                                         f"loading {name} …")
                self.update(self.session.use_mesh(spec, name, evicted))
            except StateError as exc:
                self.update({"error": str(exc), "mesh_upload": None})

    @change("scene_upload")
    def _on_scene_upload(self, scene_upload: Any, **_: Any) -> None:
        if scene_upload:
            self.update({**self.session.load_scene_upload(scene_upload), "scene_upload": None})

    @trigger("open_link")
    def _open_link(self, search: Any = "") -> None:
        self.update(self.session.open_link(search))

    @trigger("orbit")
    def _orbit(self, dx: Any = 0, dy: Any = 0) -> None:
        self.update(self.session.orbit(dx, dy))

    @trigger("zoom")
    def _zoom(self, delta: Any = 0) -> None:
        self.update(self.session.zoom(delta))

    @trigger("view_key")
    def _view_key(self, key: Any = "") -> None:
        self.update(self.session.view_key(key))

    @trigger("reset_camera")
    def _reset_camera(self) -> None:
        self.update(self.session.reset_camera())

    @trigger("add_light")
    def _add_light(self) -> None:
        self.update(self.session.add_light())

    @trigger("remove_light")
    def _remove_light(self, index: Any = -1) -> None:
        self.update(self.session.remove_light(index))

    @trigger("probe")
    def _probe(self, view: Any = "", row: Any = -1, col: Any = -1) -> None:
        self.update(self.session.probe(view, row, col))

    @trigger("weights_held")
    def _weights_held(self, wid: Any = 0) -> None:
        self.session.composer.held(wid)

    @trigger("weights_missing")
    def _weights_missing(self) -> None:
        self.update(self.session.weights_missing())

    @trigger("clear_probe")
    def _clear_probe(self) -> None:
        self.update(self.session.clear_probe())

    @trigger("screenshot")
    async def _screenshot(self, width: Any = None) -> bytes | None:
        from ..session.screenshot import export_note

        try:
            job = self.session.screenshot_job(width)
        except StateError as exc:
            self.update({"error": str(exc)})
            return None
        if job is None:
            self.update({"error": "nothing rendered yet"})
            return None
        png = await self.run_in_worker(job[0], "rendering the screenshot …")
        self.update({"export_note": export_note(png, job[1])})
        return png

    @trigger("scene_link")
    def _scene_link(self) -> str:
        """The current scene as a link parameter (what the views will show once they settle)."""
        return self.session.share_param()

    @trigger("shown_link")
    def _shown_link(self) -> dict[str, Any]:
        """The last frames' number and scene (link parameter): tests and benchmarks compare them."""
        return self.session.shown_param()

    @trigger("preview_link")
    async def _preview_link(self, search: Any = "") -> dict[str, Any]:
        """A follower's page opened a share link: the link's scene drawn once, answered to that page
        alone (:mod:`explorer.web.session.preview`; rationed, the render thread is the teacher's)."""
        from ..session import preview

        try:
            scene = preview.preview_scene(search)
        except StateError as exc:
            return {"error": str(exc)}
        if not self.previews.take():
            return {"error": preview.BUSY}
        rendering = self.session.rendering
        try:
            return await asyncio.wrap_future(self.session.worker.call(
                lambda: preview.preview(scene, lambda s: rendering.export_frames(s, s.view.size))))
        finally:
            self.previews.done()

    @trigger("still_here")
    def _still_here(self) -> None:
        """A visible student's page (sessions mode): the message itself counts for the idle timeout
        (the transport's guard notes every message's time); nothing to do."""

    @trigger("scene_toml")
    def _scene_toml(self) -> str:
        return self.session.scene_toml()
