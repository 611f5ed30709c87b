"""A class of students: ``explorer serve --sessions N``, every student their own explorer process.

The class's server is the teacher's explorer (the token URL, as without sessions).  Every other
page it serves gets an explorer of its own: trame's client asks its session manager
(``POST /paraview/``) for a connection, and for a student's page wslink's launcher answers — its
:class:`~wslink.backends.aiohttp.launcher.LauncherResource` (aiohttp backend), with its
``SessionManager``, ``ResourceManager`` (a port per seat: at most N at once) and
``ProcessManager``, mounted on the class's own web server.  It starts ``explorer serve`` for that
student on a port of its range, waits for the process's ready line and hands the page the
websocket URL and secret; the page then talks to its own process only.  The teacher's page keeps
the class's server process.

What the launcher is given is the server's own, never the browser's: the request body (trame's
client sends its URL's query there, which wslink would substitute into the command line) is not
read; the secret is made here with :mod:`secrets` (the launcher's own generator uses
:mod:`random`) and passed to the student's process in a file of the class's private folder (mode
0700), named by a random ticket, so it is not on a command line either.

The class's private folder (:class:`ClassDir`) also carries the teacher's scene to the students:
``sent.json`` ("send my scene to the class": every student loads it once and carries on) and
``live.json`` (the teacher's current scene, for a student who follows the teacher), each the
scene in the scene file format with the lesson and step, bounded, written atomically.

A student's process ends when its page has been closed (wslink's own timeout) or sent nothing
for the idle timeout (:mod:`explorer.web.server.student`), when its parent ends (the kernel's parent
death signal), and with the class's server (:meth:`Classroom.close` stops every one).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import os
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from aiohttp import web

from ...core.scene import BUILTIN_MESHES, MeshSpec, Scene
from ..page.classbar import class_list, teacher_bar
from ..page.panel import Panel
from .access import Access
from .classcode import NO_CODE, ClassCode, new_class_code
from .prefix import local_path
from .seats import read_seats, seat_port, sent_name

log = logging.getLogger("explorer.web")

#: Seats at most (each is a process of a few hundred MB).
MAX_SESSIONS = 64
DEFAULT_IDLE_TIMEOUT = 600
#: The line a student's process prints once it serves (what the launcher waits for).
READY_LINE = "Lighting Explorer serving on"
#: Seconds the launcher waits for a student's process to be ready.
START_TIMEOUT = 120
#: Largest scene message in the class folder (a scene file is far smaller).
MAX_MESSAGE_CHARS = 256 * 1024
STUDENT_APP = "student"

CLASS_FULL_PAGE = """<!doctype html><meta charset="utf-8"><title>Lighting Explorer: the class is full</title>
<body style="font: 18px sans-serif; margin: 3em"><h1>The class is full</h1>
<p>Every seat of this explorer server ({seats}) has a student's explorer running. A seat is free
again when a student closes their page, or after {idle} of no use. Try again in a minute,
or ask the teacher.</p><p><a href="./">Try again</a></p></body>"""


def _duration(seconds: int) -> str:
    return f"{seconds // 60} minutes" if seconds >= 120 and seconds % 60 == 0 else f"{seconds} seconds"


# --- the class's private folder ---------------------------------------------------------------

class ClassDir:
    """A private folder (mode 0700) the class's server owns: tickets, scene messages, logs."""

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None:
        self.owned = path is None
        self.path = Path(tempfile.mkdtemp(prefix="explorer-class-") if path is None else path)
        if self.owned:
            for sub in ("tickets", "logs", "uploads"):
                (self.path / sub).mkdir(mode=0o700)

    def write(self, name: str, text: str) -> None:
        """Write ``name`` atomically (a reader sees the old text or the new, never half)."""
        fd, tmp = tempfile.mkstemp(dir=self.path, prefix=".tmp-")     # mode 0600
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            os.replace(tmp, self.path / name)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise

    def read(self, name: str, limit: int = MAX_MESSAGE_CHARS) -> str | None:
        """The text of ``name`` (None if there is none); ``ValueError`` beyond ``limit``."""
        try:
            fd = os.open(self.path / name, os.O_RDONLY | os.O_NOFOLLOW)
        except FileNotFoundError:
            return None
        with os.fdopen(fd, "r", encoding="utf-8") as f:
            text = f.read(limit + 1)
        if len(text) > limit:
            raise ValueError(f"{name}: longer than {limit} characters")
        return text

    def close(self) -> None:
        if self.owned:
            shutil.rmtree(self.path, ignore_errors=True)


def scene_message(version: int, scene: Scene, lesson: str = "", step: int = 0) -> str:
    """The teacher's scene as the students read it: JSON with the scene file's text inside."""
    from ...io.scenewriter import scene_to_string

    return json.dumps({"version": version, "lesson": lesson, "step": step, "scene": scene_to_string(scene)})


def read_scene_message(text: str) -> tuple[int, Scene, str, int]:
    """``(version, scene, lesson id, step)`` from :func:`scene_message`'s text (``ValueError`` if it
    is anything else)."""
    from ...io.scenefile import scene_from_string

    data = json.loads(text)
    if not isinstance(data, dict) or not isinstance(data.get("version"), int) \
            or not isinstance(data.get("lesson"), str) or len(data["lesson"]) > 200 \
            or not isinstance(data.get("step"), int) or not isinstance(data.get("scene"), str):
        raise ValueError("a class scene message is {version, lesson, step, scene}")
    scene = scene_from_string(data["scene"], "the teacher's scene")
    return data["version"], scene, data["lesson"], data["step"]


def shareable(scene: Scene) -> tuple[Scene, str]:
    """The scene a student's process can load, and a note if something stayed behind: a mesh file
    of the teacher's own (an upload) is not passed on, the students get the built-in default."""
    mesh = scene.mesh
    if isinstance(mesh, MeshSpec) and mesh.path is None and mesh.name in BUILTIN_MESHES:
        return scene, ""
    from dataclasses import replace

    return replace(scene, mesh=MeshSpec()), "your own mesh stays on your page: the students got the default"


# --- ports ------------------------------------------------------------------------------------

def free_port_range(host: str, n: int, attempts: int = 200) -> tuple[int, int]:
    """``n`` consecutive ports that are free on ``host`` now (the launcher's ``port_range``)."""
    rng = secrets.SystemRandom()
    for _ in range(attempts):
        low = rng.randrange(20000, 60000 - n)
        if all(_free(host, port) for port in range(low, low + n)):
            return low, low + n - 1
    raise OSError(f"found no {n} consecutive free ports on {host}")


def _free(host: str, port: int) -> bool:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


class _LaunchRequest:
    """What the launcher's ``handle_post`` reads from a request: only ``json()``, and ours."""

    def __init__(self, payload: dict[str, Any]) -> None:
        self._payload = payload

    async def json(self) -> dict[str, Any]:
        return self._payload


# --- the teacher's side -----------------------------------------------------------------------

class Classroom:
    """The class's server side of sessions mode: the launcher, the students' routes, the teacher's
    "send my scene to the class" and the live scene."""

    def __init__(self, app: Any, access: Access, *, sessions: int, idle_timeout: int = DEFAULT_IDLE_TIMEOUT,
                 host: str = "127.0.0.1", lessons_dirs: Sequence[str] = (), extra_args: Sequence[str] = (),
                 class_code: str | None = None) -> None:
        from wslink.backends.aiohttp.launcher import LauncherResource

        self.app, self.access, self.sessions, self.idle_timeout = app, access, sessions, idle_timeout
        self.code = ClassCode(class_code or new_class_code(), lambda: app.server.port)
        self.dir = ClassDir()
        self.version = 0
        self._live: Scene | None = None
        self._live_version = 0
        self._tick: asyncio.Task[None] | None = None
        self.ports = free_port_range(host, sessions)
        self.seat_ports = list(range(self.ports[0], self.ports[1] + 1))   #: seat n has port n - 1
        self._extra = [arg for d in lessons_dirs for arg in ("--lessons", os.path.abspath(d))]
        self._extra += [arg for o in access.allowed_origins for arg in ("--allow-origin", o)]
        self._extra += list(extra_args)             # the server's own (--certfile, --keyfile)
        self.launcher = LauncherResource(None, self._config(host))
        self._write_sent(app.scene)
        app.update({"classroom": "teacher", "class_students": 0, "class_note": "", "class_seats": []})
        app.server.trigger("class_send")(self.send)
        app.ctrl.on_server_bind.add(self._bind)
        app.ctrl.on_server_ready.add(self._ready)

    def _config(self, host: str) -> dict[str, Any]:
        """The launcher's configuration (what ``wslink.launcher`` reads from its JSON file)."""
        cmd = [sys.executable, "-m", "explorer", "serve", "--host", host, "--port", "${port}",
               "--student-of", str(self.dir.path), "--ticket", "${ticket}", "--class-port", "${class_port}",
               "--idle-timeout", str(self.idle_timeout), *self._extra]
        return {"configuration": {"host": host, "port": 0, "endpoint": "paraview", "content": "",
                                  "proxy_file": str(self.dir.path / "proxy.txt"),
                                  # the page puts its own host name in (students reach us by it)
                                  "sessionURL": "ws://USE_HOSTNAME:${port}/ws", "timeout": START_TIMEOUT,
                                  "log_dir": str(self.dir.path / "logs"), "fields": ["secret"],
                                  "sanitize": {}},
                "sessionData": {}, "properties": {},
                "resources": [{"host": host, "port_range": list(self.ports)}],
                "apps": {STUDENT_APP: {"cmd": cmd, "ready_line": READY_LINE}}}

    # --- seats ---------------------------------------------------------------------------------

    def release_ended(self) -> None:
        """Give the seats of ended processes back (the launcher does it on its next launch too)."""
        manager, processes = self.launcher.session_manager, self.launcher.process_manager
        for sid in processes.listEndedProcess():
            session = manager.getSession(sid) or {}
            with contextlib.suppress(OSError):
                (self.dir.path / "tickets" / str(session.get("ticket", "-"))).unlink(missing_ok=True)
            manager.deleteSession(sid)
            processes.stopProcess(sid)

    @property
    def students(self) -> int:
        return len(self.launcher.session_manager.sessions)

    def pids(self) -> list[int]:
        return [proc.pid for proc in self.launcher.process_manager.processes.values()]

    # --- the web server ------------------------------------------------------------------------

    def _bind(self, ws_server: Any) -> None:
        ws_server.app.middlewares.append(self._middleware)

    def _is_teacher(self, request: web.Request) -> bool:
        """The teacher's cookie — or the token in the address, which the guard turns into that
        cookie next: the teacher's own explorer is never one of the students' seats."""
        name = self.access.cookie_name(self.app.server.port)
        return (self.access.is_teacher_cookie(request.cookies.get(name))
                or self.access.is_token(request.query.get("token")))

    @web.middleware
    async def _middleware(self, request: web.Request, handler: Any) -> web.StreamResponse:
        if request.method not in ("GET", "POST") or self._is_teacher(request) \
                or request.headers.get("Upgrade", "").lower() == "websocket":
            return await handler(request)
        path = local_path(request)                   # below --base-url
        if request.method == "POST" and path == "/paraview/":
            return await self._launch(request)
        if path == "/explorer-role":
            return web.json_response({"role": "student"}, headers={"Cache-Control": "no-store"})
        if request.method == "GET" and path in ("/", "/index.html"):
            refused = self.code.gate(request)               # the form, a wrong code, or its cookie
            if refused is not None:
                return refused
            self.release_ended()
            if self.students >= self.sessions:
                return web.Response(status=503, content_type="text/html", headers={"Retry-After": "60"},
                                    text=CLASS_FULL_PAGE.format(seats=self.sessions,
                                                                idle=_duration(self.idle_timeout)))
        return await handler(request)

    async def _launch(self, request: web.Request) -> web.StreamResponse:
        """A student's page asks for its connection: the launcher starts their explorer."""
        headers = {"Cache-Control": "no-store"}
        if not self.access.origin_allowed(request.headers.get("Origin"), request.host):
            return web.json_response({"error": "request from another origin refused"}, status=403,
                                     headers=headers)
        if not self.code.admitted(request):                 # no seat, no process without the class code
            return web.json_response({"error": NO_CODE}, status=403, headers=headers)
        self.release_ended()
        if self.students >= self.sessions:
            return web.json_response({"error": f"The class is full: all {self.sessions} seats are taken."},
                                     status=503, headers=headers)
        secret, ticket = secrets.token_urlsafe(32), secrets.token_hex(16)
        self.dir.write(f"tickets/{ticket}", secret)
        payload = {"application": STUDENT_APP, "secret": secret, "ticket": ticket,
                   "class_port": str(self.app.server.port)}
        response = await self.launcher.handle_post(_LaunchRequest(payload))
        response.headers.update(headers)
        if response.status != 200:
            log.warning("a student's explorer did not start (logs in %s)", self.dir.path / "logs")
        return response

    # --- the teacher's scene -------------------------------------------------------------------

    def _lesson(self) -> tuple[str, int]:
        lesson = self.app.state["lesson"] if self.app.state.has("lesson") else None
        if not isinstance(lesson, dict):
            return "", 0
        return str(lesson.get("lesson_id") or ""), int(lesson.get("step_index") or 0)

    def _write_sent(self, scene: Scene, name: str = "sent.json") -> str:
        scene, note = shareable(scene)
        self.version += 1                          # one count for the class's and each seat's
        self.dir.write(name, scene_message(self.version, scene, *self._lesson()))
        return note

    def send(self, port: Any = None) -> None:
        """"Send my scene to the class": every student's explorer loads it (and carries on); with
        a seat's ``port`` (the list of the class, :mod:`explorer.web.server.seats`) only that seat's."""
        try:
            seat = None if port is None else seat_port(port, self.seat_ports)
            note = self._write_sent(self.app.scene, "sent.json" if seat is None else sent_name(seat))
        except (ValueError, OSError) as exc:
            self.app.update({"error": f"send to the class: {exc}"})
            return
        whom = "the class" if seat is None else f"seat {self.seat_ports.index(seat) + 1}"
        self.app.update({"class_note": f"scene sent to {whom} at {time.strftime('%H:%M:%S')}"
                         + (f" ({note})" if note else "")})

    def _write_live(self) -> None:
        scene = self.app.scene
        if scene is self._live:
            return
        self._live = scene
        self._live_version += 1
        shared, _ = shareable(scene)
        self.dir.write("live.json", scene_message(self._live_version, shared, *self._lesson()))

    def _ready(self, **_: Any) -> None:
        self._tick = asyncio.ensure_future(self._every_second())

    async def _every_second(self) -> None:
        while True:
            try:
                self.release_ended()
                self._write_live()
                if self.app.state.class_students != self.students:
                    self.app.update({"class_students": self.students})
                seats = read_seats(self.dir.read, self.seat_ports)
                if seats != self.app.state.class_seats:
                    self.app.update({"class_seats": seats})
            except (ValueError, OSError) as exc:
                log.warning("class: %s", exc)
            await asyncio.sleep(1.0)

    # --- the end -------------------------------------------------------------------------------

    def close(self, wait: float = 10.0) -> None:
        """Stop every student's process (SIGTERM, then SIGKILL after ``wait`` s) and the folder."""
        if self._tick is not None:
            self._tick.cancel()
        processes = list(self.launcher.process_manager.processes.values())
        for proc in processes:
            with contextlib.suppress(OSError):
                proc.terminate()
        deadline = time.monotonic() + wait
        for proc in processes:
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5)
        self.launcher.process_manager.processes.clear()
        self.dir.close()

    def addresses(self, base: str) -> str:
        """The line ``explorer serve`` prints after the teacher's URL."""
        code = self.code.code
        return (f"students open {base} with the class code {code} (or {base}?class={code})"
                f" — each their own explorer, at most {self.sessions} at once "
                f"(idle timeout {_duration(self.idle_timeout)})")


def teacher_panels() -> list[Panel]:
    """The teacher's app bar in sessions mode ("send my scene to the class", the seats taken) and the
    list of the class below the views."""
    return [Panel("class-send", "Send to the class", teacher_bar, "mdi-cast-education", where="toolbar",
                  order=90),
            Panel("class-seats", "The class", class_list, "mdi-account-group", where="below", order=5)]
