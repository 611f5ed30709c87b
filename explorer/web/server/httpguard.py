"""HTTP that waits is cut: header deadlines, half-open connections per address, open files, accept errors.

aiohttp, as wslink runs it, reads request headers without a deadline and accepts any number of
connections that never finish a request; with the usual limit of 1,024 open files a script that
opens a thousand half-sent requests locks everyone out, and asyncio then logs every failed
``accept()`` with a traceback.  :func:`harden_http` sets, on the web server wslink made:

- **a header deadline**: aiohttp closes a connection with no request in progress once its
  keep-alive timeout has passed since it connected (or since its last response), however much of
  the next request's headers it has sent (``RequestHandler._process_keepalive``,
  ``aiohttp/web_protocol.py``).  That timeout is set to :data:`HEADER_TIMEOUT` through the
  application's ``handler_args``, which wslink creates it without.  Request bodies need no
  deadline of their own: no route of the explorer reads one (the session manager answers from
  the cookie; files come over the websocket);
- **half-open connections per address**: the aiohttp ``Server`` (the protocol factory asyncio
  holds) counts, per client address, the connections that have not yet sent a whole request
  header; past :data:`HALF_OPEN_PER_ADDRESS` a new one is closed at once;
- **accept errors** counted and logged once per :data:`ACCEPT_NOTE_INTERVAL` seconds, with the
  loop's exception handler (asyncio's own pauses accepting for a second after each).

:func:`raise_open_files_limit` (called at start) raises the soft limit of open files to the
hard one.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections import Counter
from typing import Any

from .admission import Notes

log = logging.getLogger("explorer.web")

#: Seconds a connection has to send a whole request header (after connecting, or after its
#: last response).  Websockets are not affected once upgraded.
HEADER_TIMEOUT = 10.0
#: Connections from one address that have not sent a whole request header yet.
HALF_OPEN_PER_ADDRESS = 32
#: Seconds between two log lines about failed ``accept()`` calls.
ACCEPT_NOTE_INTERVAL = 10.0


def raise_open_files_limit() -> tuple[int, int] | None:
    """Raise ``RLIMIT_NOFILE``'s soft limit to its hard limit; the limits after (None off POSIX)."""
    try:
        import resource
    except ImportError:              # Windows
        return None
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard != resource.RLIM_INFINITY and soft < hard:
        with contextlib.suppress(ValueError, OSError):
            resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))
    return resource.getrlimit(resource.RLIMIT_NOFILE)


def harden_http(ws_server: Any, notes: Notes) -> None:
    """Apply this module's bounds to wslink's aiohttp server (before it starts)."""
    app = ws_server.app
    # aiohttp's Application keeps handler_args for the Server it makes at start (web_app.py)
    app._handler_args = {**(app._handler_args or {}), "keepalive_timeout": HEADER_TIMEOUT}  # noqa: SLF001

    async def on_startup(_: Any) -> None:
        loop = asyncio.get_running_loop()
        loop.set_exception_handler(AcceptErrors())
        _when_server_made(ws_server, notes, loop, tries=1000)

    app.on_startup.append(on_startup)


def _when_server_made(ws_server: Any, notes: Notes, loop: asyncio.AbstractEventLoop, tries: int) -> None:
    """aiohttp makes its ``Server`` right after the start-up signals and before it listens: count
    its half-open connections from the next turn of the loop on."""
    runner = getattr(ws_server, "runner", None)
    server = getattr(runner, "server", None)
    if server is not None:
        HalfOpen(server, notes)
    elif tries > 0:
        loop.call_soon(_when_server_made, ws_server, notes, loop, tries - 1)
    else:
        log.warning("could not bound half-open connections: the web server was not made")


class HalfOpen:
    """Counts the connections per address that have not sent a whole request header yet, on
    aiohttp's ``Server`` (its ``connection_made``, ``connection_lost`` and ``request_factory``)."""

    def __init__(self, server: Any, notes: Notes, per_address: int = HALF_OPEN_PER_ADDRESS) -> None:
        self.per_address, self.notes = per_address, notes
        self.counts: Counter[str] = Counter()
        self._waiting: dict[Any, str] = {}          # handler → address, until its first request
        made, lost, factory = server.connection_made, server.connection_lost, server.request_factory

        def connection_made(handler: Any, transport: Any) -> None:
            made(handler, transport)
            peer = transport.get_extra_info("peername")
            address = str(peer[0]) if isinstance(peer, tuple) and peer else "?"
            if self.counts[address] >= self.per_address:
                notes.note("half-open", "closed a connection from %s: %d others from there have not sent a "
                           "request yet", address, self.per_address)
                # not at once: aiohttp starts this connection's task after this call, and that
                # task must still find the connection open (it ends cleanly when it is lost)
                asyncio.get_running_loop().call_soon(transport.abort)
                return
            self.counts[address] += 1
            self._waiting[handler] = address

        def connection_lost(handler: Any, exc: BaseException | None = None) -> None:
            self._done(handler)
            lost(handler, exc)

        def request_factory(message: Any, payload: Any, protocol: Any, writer: Any, task: Any) -> Any:
            self._done(protocol)
            return factory(message, payload, protocol, writer, task)

        server.connection_made, server.connection_lost = connection_made, connection_lost
        server.request_factory = request_factory

    def _done(self, handler: Any) -> None:
        address = self._waiting.pop(handler, None)
        if address is not None:
            self.counts[address] -= 1
            if self.counts[address] <= 0:
                del self.counts[address]


class AcceptErrors:
    """The loop's exception handler: failed ``accept()`` calls counted, one line per interval;
    everything else as asyncio's default handler has it."""

    def __init__(self) -> None:
        self.notes = Notes(per_interval=1, interval=ACCEPT_NOTE_INTERVAL)
        self.failed = 0

    def __call__(self, loop: asyncio.AbstractEventLoop, context: dict[str, Any]) -> None:
        message = str(context.get("message", ""))
        if "accept" in message:
            self.failed += 1
            exc = context.get("exception")
            self.notes.note("accept", "accept() failed %d times so far (%s): is the open-file limit too low?",
                            self.failed, getattr(exc, "strerror", None) or type(exc).__name__)
            return
        loop.default_exception_handler(context)
