"""``ex.show()``: the explorer inline in a Jupyter notebook, live, driven from the kernel too.

``show(scene)`` starts the explorer's trame server inside the kernel, on a thread with its own
event loop (so the page stays live while a cell computes), bound to 127.0.0.1 on a free port,
and displays an iframe of the teacher's page (the URL with its token).  The server is the one
``explorer serve`` runs, with the same :class:`~explorer.web.server.access.Access` and guard: token →
HttpOnly SameSite=Strict cookie, websocket secrets, Origin checks — and it is **private**: no
followers, and without the token or its cookie every request gets a page saying a token is
needed (on a JupyterHub node every user shares 127.0.0.1, so a port is no secret).

Where the iframe points:

- **Local Jupyter** (notebook at ``http://127.0.0.1:8888`` or ``http://localhost:8888``):
  ``http://127.0.0.1:PORT/?token=…``; a line of script in the output uses ``localhost`` instead
  when the notebook itself is open on ``localhost``, so the page and the notebook are the same
  *site* (ports do not count) and the browser keeps the SameSite=Strict cookie of the iframe.
- **JupyterHub** (``JUPYTERHUB_SERVICE_PREFIX`` set): through jupyter-server-proxy,
  ``{prefix}proxy/{port}/?token=…``, the notebook's own origin.  The proxy forwards ``Host`` and
  ``Origin`` unchanged (so the Origin check holds) and sends ``X-Forwarded-Prefix``, from which
  the guard builds the redirect and the websocket address.

>>> import explorer as ex
>>> ex.show(height=True)
Traceback (most recent call last):
...
ValueError: height must be a whole number of pixels in [120, 4000], got True
"""

from __future__ import annotations

import asyncio
import atexit
import concurrent.futures
import html
import itertools
import operator
import os
import threading
import weakref
from typing import Any

from ...core.scene import Scene

#: The iframe's height in CSS pixels: the default and the range accepted.
DEFAULT_HEIGHT = 640
HEIGHT_RANGE = (120, 4000)
#: Seconds to wait for the server to start, and for it (or a scene change) to finish.
START_TIMEOUT, CALL_TIMEOUT = 60.0, 30.0

_numbers = itertools.count(1)
_start_lock = threading.Lock()         # trame binds a starting server to a class attribute
_open: weakref.WeakSet[NotebookExplorer] = weakref.WeakSet()

LOCALHOST_JS = """<script>(() => {{ const f = document.getElementById({id!r});
  if (f && window.location.hostname === "localhost") {{
    const u = new URL(f.src); u.hostname = "localhost"; f.src = u.href; }} }})();</script>"""


def check_height(height: Any) -> int:
    """``height`` as an int if it is a whole number of pixels in :data:`HEIGHT_RANGE`."""
    low, high = HEIGHT_RANGE
    wrong = f"height must be a whole number of pixels in [{low}, {high}], got {height!r}"
    if isinstance(height, bool):
        raise ValueError(wrong)
    try:
        value = operator.index(height)
    except TypeError:
        raise ValueError(wrong) from None
    if not low <= value <= high:
        raise ValueError(wrong)
    return value


def check_scene(scene: Any, *, none: bool = True) -> Scene | None:
    """``scene`` if it is a Scene the page can show, or None when ``none`` (else a ``ValueError``)."""
    if scene is None and none:
        return None
    if not isinstance(scene, Scene):
        hint = " (read a file with ex.load_scene(path))" if isinstance(scene, (str, os.PathLike)) else ""
        allowed = "an explorer.Scene or None" if none else "an explorer.Scene"
        raise ValueError(f"scene must be {allowed}, got {type(scene).__name__}{hint}")
    from ..session.state import state_from_scene

    state_from_scene(scene)              # a StateError (a ValueError) names what the page cannot show
    return scene


def frame_url(port: int, token: str) -> str:
    """The iframe's address: through jupyter-server-proxy on JupyterHub, else the loopback port.

    >>> frame_url(8123, "tok-en-value")
    'http://127.0.0.1:8123/?token=tok-en-value'
    """
    prefix = os.environ.get("JUPYTERHUB_SERVICE_PREFIX")
    if prefix:
        return f"{prefix.rstrip('/')}/proxy/{port}/?token={token}"
    return f"http://127.0.0.1:{port}/?token={token}"


class NotebookExplorer:
    """The explorer shown in a notebook (what :func:`show` returns).

    ``.scene`` is the page's current scene; assigning a Scene shows it on the page.  ``.url`` is
    the iframe's address (with the token), ``.close()`` stops the server.
    """

    def __init__(self, scene: Scene | None = None, *, height: int = DEFAULT_HEIGHT) -> None:
        self.height = check_height(height)
        scene = check_scene(scene)
        from .access import new_token

        self.token = new_token()
        self.port = 0
        self._app: Any = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._shown_in: object = None
        self._closed = False
        self._ready: concurrent.futures.Future[int] = concurrent.futures.Future()
        self._thread = threading.Thread(target=self._serve, args=(scene,), daemon=True,
                                        name=f"explorer-notebook-{next(_numbers)}")
        self._thread.start()
        try:
            self.port = self._ready.result(START_TIMEOUT)
        except BaseException:
            self.close()
            raise
        _open.add(self)

    # --- the server thread -------------------------------------------------------------------------

    def _serve(self, scene: Scene | None) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        self._loop = loop
        try:
            with _start_lock:
                running = self._start(scene)
            loop.run_until_complete(running)
        except BaseException as exc:  # noqa: BLE001 - handed to the kernel's thread
            if not self._ready.done():
                self._ready.set_exception(exc)
        finally:
            if self._app is not None:
                self._app.session.close()
            pending = asyncio.all_tasks(loop)
            for task in pending:
                task.cancel()
            loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
            loop.run_until_complete(loop.shutdown_asyncgens())
            loop.close()
            if not self._ready.done():
                self._ready.set_exception(RuntimeError("the explorer's server stopped before it started"))

    def _start(self, scene: Scene | None) -> Any:
        """Build the app (on this thread) and return the coroutine that serves it until stopped."""
        os.environ.setdefault("TRAME_ARGS", "")           # not the kernel's own command line
        os.environ["WSLINK_READY_MSG"] = ""               # a note for wslink's launcher, not for us
        from trame.app import get_server

        from .access import Access
        from .app import App
        from .httpguard import raise_open_files_limit

        ready = self._ready

        class _NotebookApp(App):
            def announce(self) -> None:           # no printing: the iframe is the address
                if not ready.done():
                    ready.set_result(self.server.port)

        raise_open_files_limit()
        server = get_server(self._thread.name, client_type="vue3")
        # private: no followers, nothing served without the token (every user of a JupyterHub
        # node shares this loopback address)
        self._app = _NotebookApp(server, scene=scene, access=Access(self.token, private=True))
        return server.start(host="127.0.0.1", port=0, exec_mode="coroutine", thread=True,
                            open_browser=False, show_connection_info=False, timeout=0,
                            disable_logging=True)

    def _call(self, fn: Any) -> Any:
        """Run ``fn()`` on the server's event loop and return its result (or raise its error)."""
        if self._closed or self._loop is None:
            raise RuntimeError("this explorer is closed; ex.show() starts a new one")

        async def run() -> Any:
            result = fn()
            return await result if asyncio.iscoroutine(result) else result

        return asyncio.run_coroutine_threadsafe(run(), self._loop).result(CALL_TIMEOUT)

    # --- the scene ---------------------------------------------------------------------------------

    @property
    def scene(self) -> Scene:
        """The scene the page shows now (its controls, camera and lesson step included)."""
        return self._app.scene

    @scene.setter
    def scene(self, scene: Scene) -> None:
        scene = check_scene(scene, none=False)
        self._call(lambda: self._app.apply_scene(scene))

    @property
    def url(self) -> str:
        """The iframe's address, with the token: whoever opens it can change the scene."""
        return frame_url(self.port, self.token)

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """Stop the server (its pages lose their connection) and free its renderer."""
        if self._closed:
            return
        if self._app is not None and self._loop is not None and self._thread.is_alive():
            try:
                self._call(self._app.server.stop)
            except (RuntimeError, concurrent.futures.TimeoutError):
                pass
        self._closed = True
        self._thread.join(CALL_TIMEOUT)
        _open.discard(self)

    def __enter__(self) -> NotebookExplorer:
        return self

    def __exit__(self, *_: Any) -> None:
        self.close()

    # --- display -----------------------------------------------------------------------------------

    def __repr__(self) -> str:
        where = "closed" if self._closed else f"serving on 127.0.0.1:{self.port}"
        return f"<Lighting Explorer in a notebook, {where}>"

    def _repr_html_(self) -> str:
        if self._closed:
            return "<p><b>Lighting Explorer</b>: closed (<code>ex.show()</code> starts a new one).</p>"
        frame_id = f"lighting-explorer-{self.port}"
        src = html.escape(self.url, quote=True)
        frame = (f'<iframe id="{frame_id}" src="{src}" title="Lighting Explorer" '
                 f'style="width: 100%; height: {self.height}px; border: 0" allow="fullscreen"></iframe>')
        local = "" if os.environ.get("JUPYTERHUB_SERVICE_PREFIX") else LOCALHOST_JS.format(id=frame_id)
        return frame + local

    def _ipython_display_(self) -> None:
        """Show the iframe, once per cell: ``ex.show()`` displays it, and its value would again."""
        from IPython import get_ipython
        from IPython.display import display

        shell = get_ipython()
        cell = getattr(shell, "execution_count", None)
        if cell is not None and cell == self._shown_in:
            return
        self._shown_in = cell
        display({"text/html": self._repr_html_(), "text/plain": repr(self)}, raw=True)


def show(scene: Scene | None = None, *, height: int = DEFAULT_HEIGHT) -> NotebookExplorer:
    """Show the explorer inline in a Jupyter notebook (or print its address outside one).

    ``scene`` (default: the explorer's own) is shown first; ``height`` is the iframe's in CSS
    pixels.  Returns a :class:`NotebookExplorer`: read or assign ``.scene``, ``.close()`` it.
    For figures without a server use ``ex.render(scene)``.
    """
    viewer = NotebookExplorer(scene, height=height)
    try:
        from IPython import get_ipython
    except ImportError:
        get_ipython = None  # noqa: N806
    if get_ipython is not None and get_ipython() is not None:
        viewer._ipython_display_()
    else:
        print(f"Lighting Explorer: open {viewer.url}", flush=True)
    return viewer


@atexit.register
def _close_all() -> None:
    for viewer in list(_open):
        viewer.close()
