"""A student's own explorer process in sessions mode (started by wslink's launcher, see
:mod:`explorer.web.server.classroom`).

It is an ``explorer serve`` on a port of the launcher's range with three differences:

- **one page, its own**: the websocket secret comes from a ticket file in the class's private
  folder (read once, then deleted); a page holding it may change everything in this process (it
  is that student's explorer), and pages of the class's server (another port of the same host)
  may connect;
- **the teacher's scene**: it starts from the scene the teacher last sent, loads each new one the
  teacher sends (lesson step included) and carries on; "follow the teacher" loads the teacher's
  current scene and keeps following it until the student changes something;
- **it ends by itself**: when its page has been closed (wslink's timeout,
  :data:`CLOSED_GRACE` seconds), when the page sent nothing for the idle timeout, and when its
  parent (the class's server) is gone.
"""

from __future__ import annotations

import asyncio
import atexit
import contextlib
import logging
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

from ...core.scene import Scene
from ..page.classbar import student_bar
from ..page.panel import Panel
from .access import Access
from .classroom import ClassDir, read_scene_message
from .seats import SeatReport, sent_name

log = logging.getLogger("explorer.web")

#: Seconds a student's process waits for its page (at the start, and after it was closed).
CLOSED_GRACE = 15
#: Visibility buffers a student's renderer keeps (the view's, and the one before: the interactive
#: and the full size, or the last two cameras); the teacher's keeps more.
KEEP_RASTERS = 2
#: Seconds without a message after which a student's explorer drops its renderer's caches.
IDLE_TRIM = 60
_PR_SET_PDEATHSIG = 1
#: glibc's mallopt parameter M_ARENA_MAX (malloc.h): a student's process uses two malloc arenas
#: (not 8 per core), so that fewer freed pages stay behind in per-thread arenas.
_M_ARENA_MAX = -8
#: Seconds without a new frame after which a student's process gives freed memory back (glibc
#: keeps freed frame buffers in its heap otherwise: ``malloc_trim``).
QUIET_TRIM = 2


#: Bytes of output a student's process writes into its log in the class's folder; then it stops.
MAX_LOG_BYTES = 2**20


def cap_output(limit: int = MAX_LOG_BYTES) -> None:
    """Send this process's stdout and stderr (file descriptors 1 and 2, so C libraries' writes
    too) through a pipe that copies at most ``limit`` bytes into the log file they were, then one
    line saying that the rest is dropped.  Whatever a page makes the process print, the class's
    disk holds at most ``limit`` per student."""
    log_fd = os.dup(1)
    read_end, write_end = os.pipe()
    os.dup2(write_end, 1)
    os.dup2(write_end, 2)
    os.close(write_end)

    def copy() -> None:
        written = 0
        while chunk := os.read(read_end, 65536):
            if written < limit:
                part = chunk[: limit - written]
                os.write(log_fd, part)
                written += len(part)
                if written >= limit:
                    os.write(log_fd, f"\n[this log reached its cap of {limit} bytes: the rest of this "
                                     "student's output is dropped]\n".encode())

    thread = threading.Thread(target=copy, daemon=True, name="explorer-log-cap")
    thread.start()

    def flush_at_exit() -> None:        # the last lines (a traceback) reach the log before the end
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
        for fd in (1, 2):
            with contextlib.suppress(OSError):
                os.close(fd)
        thread.join(1.0)

    atexit.register(flush_at_exit)


def closed_grace(idle_timeout: int) -> int:
    """wslink's timeout for a student's process: the page is gone (or never came)."""
    return max(3, min(CLOSED_GRACE, idle_timeout))


def die_with_parent() -> None:
    """Ask the kernel for SIGTERM when the class's server ends, even by SIGKILL (Linux only)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)


def _libc() -> Any:
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    try:
        return ctypes.CDLL(None)
    except OSError:
        return None


def few_arenas() -> None:
    """Two malloc arenas for this process (glibc; before its threads start)."""
    libc = _libc()
    with contextlib.suppress(AttributeError):
        if libc is not None:
            libc.mallopt(_M_ARENA_MAX, 2)


def give_back() -> None:
    """Return the heap's free pages to the system (glibc's ``malloc_trim``; elsewhere nothing)."""
    libc = _libc()
    with contextlib.suppress(AttributeError):
        if libc is not None:
            libc.malloc_trim(0)


def take_ticket(class_dir: ClassDir, ticket: str) -> str:
    """The websocket secret the launcher left for this process (the file is removed)."""
    if not ticket.isalnum() or len(ticket) > 64:
        raise ValueError("a ticket is a short hex name")
    path = Path("tickets") / ticket
    secret = class_dir.read(str(path), limit=256)
    with contextlib.suppress(OSError):
        os.unlink(class_dir.path / path)
    if not secret:
        raise ValueError(f"no ticket {ticket} in {class_dir.path}")
    return secret


def student_access(secret: str, class_port: int, allowed_origins: tuple[str, ...] = ()) -> Access:
    """The rules of a student's process: the ticket's secret is the only way in (no followers)."""
    from .access import new_token

    return Access(new_token(), allowed_origins=allowed_origins, max_followers=0, sibling_ports=(class_port,),
                  teacher_secret=secret)


def initial(class_dir: ClassDir) -> tuple[Scene | None, str, int, int]:
    """The teacher's last sent scene, lesson and step, and its version (None, "", 0, 0 if none)."""
    try:
        text = class_dir.read("sent.json")
        if text is None:
            return None, "", 0, 0
        version, scene, lesson, step = read_scene_message(text)
    except ValueError as exc:
        log.warning("the teacher's scene: %s", exc)
        return None, "", 0, 0
    return scene, lesson, step, version


def heartbeat_ms(idle_timeout: float) -> int:
    """How often a visible student's page says it is still there: a third of the idle timeout (at
    most 20 s, at least 1 s), so two beats may be lost before the seat is.

    >>> heartbeat_ms(600), heartbeat_ms(30), heartbeat_ms(2)
    (20000, 10000, 1000)
    """
    return int(1000 * max(1.0, min(20.0, idle_timeout / 3)))


class StudentLink:
    """Binds a student's :class:`~explorer.web.server.app.App` to the class: the teacher's scenes, follow,
    the idle timeout and the parent's end."""

    def __init__(self, app: Any, class_dir: ClassDir, *, idle_timeout: int,
                 start: tuple[str, int, int]) -> None:
        self.app, self.dir, self.idle_timeout = app, class_dir, idle_timeout
        self.parent = os.getppid()
        self._lesson, self._step, self.sent_version = start
        self.live_version = 0
        self.applied: Scene | None = None          # the teacher's scene as this page got it
        self._frames, self._quiet, self._trimmed = -1, 0, False
        self.report = SeatReport(class_dir.write, app.server.port)   # the teacher's list of the class
        app.update({"classroom": "student", "following": False, "class_note": "",
                    "heartbeat_ms": heartbeat_ms(idle_timeout)})
        app.server.trigger("follow_teacher")(self.follow)
        app.ctrl.on_server_ready.add(self._ready)

    def _ready(self, **_: Any) -> None:
        if self._lesson:
            asyncio.ensure_future(self._show(self.app.scene, self._lesson, self._step))
        asyncio.ensure_future(self._every_second())

    async def _show(self, scene: Scene, lesson: str, step: int) -> None:
        """Show the teacher's ``scene`` at their lesson step (the lesson card follows)."""
        if self.app.lessons is not None and lesson:
            await self.app.lessons.show_step(lesson, step, scene)
        else:
            self.app.apply_scene(scene)
        self.applied = self.app.scene
        self.app.access.last_message = time.monotonic()   # the teacher's scene arriving is use too

    def follow(self) -> None:
        """"Follow the teacher": their current scene now, and each change of it until the student
        changes something."""
        self.app.update({"following": True})
        self.applied, self.live_version = None, 0       # load the current one even if seen before

    async def _every_second(self) -> None:
        while True:
            await asyncio.sleep(1.0)
            if self._should_end():
                await self.app.server.stop()
                return
            self._trim()
            try:
                self.report.tick(self.app.state["lesson"] if self.app.state.has("lesson") else None,
                                 time.monotonic() - self.app.access.last_message)
                await self._teacher()
            except (ValueError, OSError) as exc:
                log.warning("the teacher's scene: %s", exc)

    def _should_end(self) -> bool:
        if os.getppid() != self.parent:
            log.warning("the class's server is gone: this student's explorer ends")
            return True
        if time.monotonic() - self.app.access.last_message > self.idle_timeout:
            log.warning("idle for %d s: this student's explorer ends", self.idle_timeout)
            return True
        return False

    def _trim(self) -> None:
        """Caches sized to the view: :data:`QUIET_TRIM` s after the last frame the renderer keeps
        :data:`KEEP_RASTERS` visibility buffers, after :data:`IDLE_TRIM` s without a message none;
        each time the freed memory goes back to the system (on the render thread, between frames)."""
        session = self.app.session
        frames = self.app.state.frame_count
        if frames != self._frames:
            self._frames, self._quiet, self._trimmed = frames, 0, False
            return
        self._quiet += 1
        if self._quiet == QUIET_TRIM:
            session.trim(KEEP_RASTERS)
            session.worker.call(give_back)
        elif not self._trimmed and time.monotonic() - self.app.access.last_message > IDLE_TRIM:
            self._trimmed = True
            session.trim(0)
            session.worker.call(give_back)

    async def _teacher(self) -> None:
        state = self.app.state
        if state.following and self.applied is not None and self.app.scene != self.applied:
            self.app.update({"following": False})     # the student moved something: on their own now
        texts = [self.dir.read(name) for name in ("sent.json", sent_name(self.app.server.port))]
        sent = max((read_scene_message(t) for t in texts if t is not None), default=None,
                   key=lambda message: message[0])        # the newer of the class's and this seat's
        if sent is not None and sent[0] > self.sent_version:
            version, scene, lesson, step = sent
            self.sent_version = version
            self.app.update({"following": False,
                             "class_note": f"the teacher sent a scene ({time.strftime('%H:%M')})"})
            await self._show(scene, lesson, step)
            return
        if state.following:
            live = self.dir.read("live.json")
            if live is not None:
                version, scene, lesson, step = read_scene_message(live)
                if version != self.live_version:
                    self.live_version = version
                    await self._show(scene, lesson, step)


def student_panels() -> list[Panel]:
    """A student's app bar: "follow the teacher"."""
    return [Panel("class-follow", "Follow the teacher", student_bar, "mdi-human-male-board", where="toolbar",
                  order=90)]


def run_student(args: Any) -> int:
    """``explorer serve --student-of DIR --ticket T --class-port P --port N``: one student's explorer
    (the command line the launcher runs; nothing on it comes from a browser)."""
    from trame.app import get_server

    from ..session import files
    from .app import App

    die_with_parent()
    few_arenas()
    cap_output()
    class_dir = ClassDir(args.student_of)
    files.share_uploads_in(str(class_dir.path / "uploads"))     # the class's quota holds across seats
    try:
        access = student_access(take_ticket(class_dir, args.ticket or ""), args.class_port,
                                tuple(args.allow_origin))
    except (ValueError, OSError) as exc:
        print(f"explorer serve: {exc}", file=sys.stderr)
        return 2
    scene, lesson, step, version = initial(class_dir)
    server = get_server("lighting-explorer", client_type="vue3")
    app = App(server, scene=scene, lessons_dirs=args.lessons, access=access, panels=student_panels())
    app.student = StudentLink(app, class_dir, idle_timeout=args.idle_timeout, start=(lesson, step, version))
    try:
        server.start(host=args.host, port=args.port, open_browser=False, show_connection_info=False,
                     timeout=closed_grace(args.idle_timeout), disable_logging=True)
    finally:
        app.session.close()
    return 0
