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
  parent (the class's server) is gone or stops it (SIGTERM, SIGINT).  Except for a closed page,
  it first tells the page why (``seat_end``: :func:`seat_end`, with the student's scene as a
  link) and closes the page's connection once that is sent; the page then offers to start again
  with that scene (``explorer/web/page/static/seatend.js``).

A share link opened on the class's address (``?scene=…``) opens in the student's own explorer:
the page sends it when it mounts (``open_link``), and the teacher's lesson step the explorer
starts at never replaces it (:meth:`StudentLink._ready` opens the step on the scene the page has).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

from ...core.scene import Scene
from ..page.classbar import student_bar
from ..page.panel import Panel
from .access import Access
from .classroom import ClassDir, read_scene_message
from .process import cap_output, die_with_parent, few_arenas, give_back
from .seats import SeatReport, sent_name

log = logging.getLogger("explorer.web")

#: Seconds a student's process waits for its page (at the start, and after it was closed).
CLOSED_GRACE = 15
#: Visibility buffers a student's renderer keeps (the view's, and the one before: the interactive
#: and the full size, or the last two cameras); the teacher's keeps more.
KEEP_RASTERS = 2
#: Seconds without a message after which a student's explorer drops its renderer's caches.
IDLE_TRIM = 60
#: Seconds without a new frame after which a student's process gives freed memory back (glibc
#: keeps freed frame buffers in its heap otherwise: ``malloc_trim``).
QUIET_TRIM = 2
#: Seconds at most a student's page is given to receive why its explorer ends (its connection
#: closes once that is sent), before the process stops.
GOODBYE = 5.0
#: What the page says when its explorer ends, by why (``{duration}``: the idle timeout in words).
SEAT_END_REASONS = {
    "idle": "Your explorer closed after {duration} without use, and its seat went back to the class.",
    "class-gone": "The class's server is gone: the class has ended, and your explorer with it.",
    "class-ended": "The class's server is stopping: the class has ended, and your explorer with it.",
}


def in_words(seconds: int) -> str:
    """A duration as the page says it.

    >>> in_words(600), in_words(60), in_words(90), in_words(1)
    ('10 minutes', '1 minute', '90 seconds', '1 second')
    """
    if seconds >= 60 and seconds % 60 == 0:
        minutes = seconds // 60
        return f"{minutes} minute{'s' if minutes != 1 else ''}"
    return f"{seconds} second{'s' if seconds != 1 else ''}"


def seat_end(why: str, idle_timeout: int, link: str) -> dict[str, str]:
    """The page key ``seat_end``: why the explorer ends (a key of :data:`SEAT_END_REASONS`), what
    the page says, and the student's scene as a share-link parameter (to start again with).

    >>> seat_end("idle", 600, "eNo")["reason"]
    'Your explorer closed after 10 minutes without use, and its seat went back to the class.'
    """
    if why not in SEAT_END_REASONS:
        raise ValueError(f"a seat ends for one of {sorted(SEAT_END_REASONS)}, not {why!r}")
    return {"why": why, "reason": SEAT_END_REASONS[why].format(duration=in_words(idle_timeout)),
            "link": link}


def closed_grace(idle_timeout: int) -> int:
    """wslink's timeout for a student's process: the page is gone (or never came)."""
    return max(3, min(CLOSED_GRACE, idle_timeout))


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
        self.report = SeatReport(class_dir.write, lambda: app.server.port)   # the teacher's list
        self._ending = False
        app.update({"classroom": "student", "following": False, "class_note": "",
                    "heartbeat_ms": heartbeat_ms(idle_timeout), "seat_end": None})
        app.server.trigger("follow_teacher")(self.follow)
        app.ctrl.on_server_ready.add(self._ready)

    def _ready(self, **_: Any) -> None:
        # the explorer starts with the teacher's scene (run_student): their lesson step opens on
        # the scene the page has then, which is the link the student opened if it came first
        if self._lesson and self.app.lessons is not None:
            asyncio.ensure_future(self.app.lessons.show_step(self._lesson, self._step, None))
        loop = asyncio.get_event_loop()
        for signum in (signal.SIGTERM, signal.SIGINT):     # instead of aiohttp's: say why first
            with contextlib.suppress(NotImplementedError, RuntimeError):
                loop.add_signal_handler(signum, self._stopped)
        asyncio.ensure_future(self._every_second())

    def _stopped(self) -> None:
        """SIGTERM or SIGINT: the class's server stops its students (or is gone: the parent death
        signal)."""
        gone = os.getppid() != self.parent
        asyncio.ensure_future(self.end("class-gone" if gone else "class-ended"))

    async def end(self, why: str) -> None:
        """Tell the page why its explorer ends, with the student's scene, then stop the server."""
        if self._ending:
            return
        self._ending = True
        try:
            self.app.update({"seat_end": seat_end(why, self.idle_timeout, self.app.session.share_param())})
            await asyncio.sleep(0.25)                 # trame's publication reaches each page's outbox
            await self._goodbye()
        finally:
            await self.app.server.stop()

    async def _goodbye(self) -> None:
        """Close each page's connection once what it was sent has gone (a frame on a slow network
        ahead of the reason), waiting :data:`GOODBYE` s at most."""
        from aiohttp import WSCloseCode

        outboxes = self.app.guard.outboxes if self.app.guard is not None else {}
        for box in list(outboxes.values()):
            box.finish(WSCloseCode.GOING_AWAY, "the explorer ends")
        deadline = time.monotonic() + GOODBYE
        while outboxes and time.monotonic() < deadline:
            await asyncio.sleep(0.1)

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
        while not self._ending:
            await asyncio.sleep(1.0)
            why = self._why_end()
            if why:
                await self.end(why)
                return
            self._trim()
            try:
                self.report.tick(self.app.state["lesson"] if self.app.state.has("lesson") else None,
                                 time.monotonic() - self.app.access.last_message)
                await self._teacher()
            except (ValueError, OSError) as exc:
                log.warning("the teacher's scene: %s", exc)

    def _why_end(self) -> str:
        """Why this explorer ends now (a key of :data:`SEAT_END_REASONS`), or "" if it does not."""
        if os.getppid() != self.parent:
            log.warning("the class's server is gone: this student's explorer ends")
            return "class-gone"
        if time.monotonic() - self.app.access.last_message > self.idle_timeout:
            log.warning("idle for %d s: this student's explorer ends", self.idle_timeout)
            return "idle"
        return ""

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
