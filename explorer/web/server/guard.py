"""The classroom rules of :mod:`explorer.web.server.access`, applied to the web server wslink runs for trame.

:func:`install` hooks into trame's ``on_server_bind`` (the aiohttp application exists, nothing
is served yet) and adds (every path below the base URL, :mod:`explorer.web.server.prefix`):

- a middleware: a page address with ``?token=`` sets the teacher's cookie and comes back
  without the token (a wrong token gets a plain 403 page); a websocket opening from a page of
  another origin, or beyond the connection limit, is refused before the upgrade;
- ``POST /paraview/`` — the session manager trame's client asks for its connection: the
  websocket URL and the secret of the role its cookie proves.  The request body is not read;
- ``GET /explorer-role`` — ``{"role": …}`` for the page's own styling (a follower's page says
  that it follows);
- its websocket handler becomes a :class:`GuardedHandler`: the hello secret decides the role,
  messages are bounded per role, a follower's calls that would change anything are refused
  (and its page is given the real values back), and a malformed message closes that connection
  with one log line instead of a traceback.

What a connection can cost the others is bounded too:

- **a slow reader costs only itself**: every message goes through the connection's own
  :class:`~explorer.web.server.outbox.Outbox` (bounded in bytes and time; trame's state "latest wins"),
  never through wslink's one lock for all peers;
- **authenticate or leave**: a websocket without the teacher's cookie holds a pending slot
  (:mod:`explorer.web.server.admission`: a few per address, never the followers' or seats' places) until
  its hello, which must come within :data:`~explorer.web.server.admission.HELLO_TIMEOUT` seconds;
  anything but hello before hello, and any text frame, closes it unanswered;
- **HTTP that waits is cut** (:mod:`explorer.web.server.httpguard`): request headers within a deadline,
  a bound on half-open connections per address, accept errors logged once per interval;
- **logs are bounded**: client text is quoted only as a short prefix, and the lines a connection
  can cause are rate-limited (:class:`~explorer.web.server.admission.Notes`);
- a **private** server (``ex.show()``: ``Access(private=True)``) serves nothing without the
  teacher's cookie or token — no page, no secret, no websocket.

wslink's handler is extended in place (its class is swapped for the subclass) because wslink
registered its bound ``handleWsRequest`` as the ``/ws`` route before trame lets us in.
"""

from __future__ import annotations

import asyncio
import inspect
import logging
import time
from collections.abc import Callable
from typing import Any
from urllib.parse import urlencode

import msgpack
from aiohttp import WSCloseCode, web
from wslink.backends.aiohttp import AioHttpWsHandler

from .access import (
    FOLLOWER,
    FORBIDDEN_PAGE,
    MAX_MESSAGE_BYTES,
    TEACHER,
    TOKEN_NEEDED_PAGE,
    Access,
    changed_keys,
    follower_view,
    forwarded_prefix,
    malformed,
)
from .admission import HELLO_TIMEOUT, BoundedUnChunker, Notes, PendingSlots, Slot, hello_secret, quote
from .httpguard import harden_http
from .outbox import Outbox, pack
from .prefix import base_of, is_https, local_path

log = logging.getLogger("explorer.web")

#: Largest message before hello (wslink's own default for unauthenticated clients).
MAX_HELLO_BYTES = 512
#: Unsent bytes a connection may have queued before it is dropped (explorer.web.server.outbox): the
#: teacher's page is sent the views' weights (several MB at 1024²); a follower's frames merge.
MAX_QUEUED_BYTES = {TEACHER: 96 * 2**20, FOLLOWER: 16 * 2**20}
#: wslink's error code for a result msgpack cannot carry (``wslink/protocol.py``).
RESULT_SERIALIZE_ERROR = -32002
#: The request key of a websocket's pending slot (explorer.web.server.admission).
_SLOT = web.RequestKey("explorer_pending_slot", Slot)
VIEW_ONLY = "view only: this page follows the teacher's screen and cannot change it"

class GuardedHandler(AioHttpWsHandler):
    """wslink's aiohttp websocket handler with the classroom's roles (see the module docstring)."""

    guard: Guard

    async def onConnect(self, request: Any, client_id: str) -> None:
        await super().onConnect(request, client_id)
        self.unchunkers[client_id] = BoundedUnChunker()
        self.unchunkers[client_id].set_max_message_size(MAX_HELLO_BYTES)
        self.guard.connected(request, client_id, self.connections[client_id])

    async def onClose(self, client_id: str) -> None:
        was_follower = self.guard.access.roles.get(client_id) == FOLLOWER
        self.guard.disconnected(client_id)
        if was_follower:
            self.guard.followers_changed()
        await super().onClose(client_id)

    async def validateToken(self, token: Any, client_id: str) -> bool:
        role = self.guard.access.role_of_secret(token)
        if role is None or not self.guard.access.admit(client_id, role):
            return False
        self.guard.said_hello(client_id, role)
        if role == FOLLOWER:
            self.guard.followers_changed()
        return True

    # --- sending: through each connection's own bounded outbox (explorer.web.server.outbox) ------------

    async def sendWrappedMessage(self, rpcid: str, content: Any, method: str = "",
                                 client_id: str | None = None, skip_last_active_client: bool = False) -> None:
        try:
            packed = pack(rpcid, content)
        except (TypeError, ValueError, OverflowError):
            # wslink's answer to a result msgpack cannot carry (the result itself is not sent)
            await self.sendWrappedError(rpcid, RESULT_SERIALIZE_ERROR, "Method result cannot be serialized",
                                        client_id=client_id)
            return
        roles = self.guard.access.roles
        for cid in self._recipients(client_id, skip_last_active_client):
            if roles.get(cid) == FOLLOWER and (shown := follower_view(content)) is not content:
                if shown:                                       # without the teacher's uploads
                    self.guard.outbox(cid).put(rpcid, shown)
                continue
            self.guard.outbox(cid).put(rpcid, content, packed)
        self.network_monitor.network_call_completed()

    async def sendWrappedError(self, rpcid: str, code: int, message: str, data: Any = None,
                               client_id: str | None = None) -> None:
        error = {"code": code, "message": message, **({"data": data} if data else {})}
        for cid in [client_id] if client_id else list(self.connections):
            self.guard.outbox(cid).put(rpcid, error, error=True)
        self.network_monitor.network_call_completed()

    def _recipients(self, client_id: str | None, skip_last_active_client: bool) -> list[str]:
        """The authenticated connections a message goes to: ``client_id`` or all, never the page whose
        change this is when ``skip_last_active_client`` (trame does not echo a page's own changes)."""
        last = self.web_app.last_active_client_id if skip_last_active_client else None
        ids = [client_id] if client_id else list(self.connections)
        return [c for c in ids if self.isClientAuthenticated(c) and c != last]

    # --- receiving ----------------------------------------------------------------------------

    async def onMessage(self, is_binary: bool, msg: Any, client_id: str) -> None:
        if not is_binary:            # the explorer's pages send only binary (wslink would log it all)
            size = len(msg.data) if isinstance(msg.data, (str, bytes)) else 0
            self.guard.note(client_id, "closing a connection that sent a text frame (%d bytes)", size)
            await self._close(client_id, "text frames are not accepted")
            return
        if client_id in self.authentified_client_ids:
            self.guard.access.last_message = time.monotonic()   # a student's idle timeout counts from here
        try:
            await super().onMessage(is_binary, msg, client_id)
        except (ValueError, TypeError, KeyError, AttributeError, msgpack.UnpackException) as exc:
            # a malformed or oversized message is not a server error: one line, and that
            # connection (only) is closed
            self.guard.note(client_id, "closing a connection that sent a bad message: %s",
                            quote(str(exc).split("\n", 1)[0]))
            await self._close(client_id, "bad message")

    async def onCompleteMessage(self, rpc: Any, client_id: str) -> None:
        if not isinstance(rpc, dict) or not isinstance(rpc.get("id"), str) \
                or not isinstance(rpc.get("method"), str):
            raise ValueError("a message that is not a wslink call")
        access = self.guard.access
        role = access.roles.get(client_id)
        if role is None:
            await self._before_hello(rpc, client_id)
            return
        wrong = malformed(rpc)
        if wrong is None and rpc["method"] == "trame.trigger" and not self.guard.trigger_ok(*rpc["args"]):
            wrong = f"no trigger {quote(rpc['args'][0])} takes these arguments"
        if wrong is not None:
            self.guard.note(client_id, "refused a call: %s", wrong)
            await self.sendWrappedError(rpc["id"], -32602, wrong, client_id=client_id)
            return
        if role == FOLLOWER:
            if not access.within_rate(client_id):
                self.guard.note(client_id, "closing a follower's connection that sent too many messages")
                await self._close(client_id, "too many messages")
                return
            if not access.follower_may(rpc):
                await self._refuse(rpc, client_id)
                return
        await super().onCompleteMessage(rpc, client_id)

    async def _before_hello(self, rpc: dict[str, Any], client_id: str) -> None:
        """Only hello passes before hello; anything else closes the connection unanswered."""
        if rpc["method"] != "wslink.hello":
            self.guard.note("before-hello", "closing a connection that sent %s before hello",
                            quote(rpc["method"]))
            await self._close(client_id, "say hello first")
            return
        await super().onCompleteMessage(rpc, client_id)
        role = self.guard.access.roles.get(client_id)
        if role is not None:
            self.unchunkers[client_id].set_max_message_size(MAX_MESSAGE_BYTES[role])
            return
        private = self.guard.access.private
        full = not private and self.guard.access.role_of_secret(hello_secret(rpc)) == FOLLOWER
        await self._close(client_id, "the class is full" if full else "authentication failed")

    async def _refuse(self, rpc: dict[str, Any], client_id: str) -> None:
        """Answer a follower's change: its page gets the server's values back, and the reason."""
        if rpc["method"] == "trame.state.update":
            values = self.guard.current_values(changed_keys(rpc))
            if values:
                self.publish("trame.state.topic", values, client_id=client_id)
            await self.sendWrappedMessage(rpc["id"], None, client_id=client_id)
            return
        await self.sendWrappedError(rpc["id"], -32000, VIEW_ONLY, client_id=client_id)

    async def _close(self, client_id: str, reason: str) -> None:
        """Close with a reason after what is already queued (a peer that does not take it is dropped)."""
        self.guard.outbox(client_id).finish(WSCloseCode.POLICY_VIOLATION, reason)


class _Closed:
    def put(self, *_: Any, **__: Any) -> None:
        pass

    def drop(self, why: str) -> None:
        pass

    def finish(self, code: int, reason: str) -> None:
        pass


_CLOSED: Any = _Closed()


class Guard:
    """The access rules bound to one trame server: routes, middleware and the guarded handler."""

    def __init__(self, access: Access, *, current_values: Callable[[list[str]], dict[str, Any]],
                 trigger_ok: Callable[[str, list[Any], dict[str, Any]], bool],
                 on_followers: Callable[[int], None], get_port: Callable[[], int]) -> None:
        self.access = access
        self.current_values = current_values
        self.trigger_ok = trigger_ok
        self._on_followers = on_followers
        self._get_port = get_port
        self._handlers: list[GuardedHandler] = []
        self.pending = PendingSlots()
        self.notes = Notes()
        self.outboxes: dict[str, Outbox] = {}
        self._slots: dict[str, Slot] = {}

    def followers_changed(self) -> None:
        self._on_followers(self.access.followers)

    def bind(self, ws_server: Any) -> None:
        """Install into wslink's aiohttp server (trame's ``on_server_bind``)."""
        app: web.Application = ws_server.app
        app.middlewares.append(self._middleware)
        app.router.add_post("/paraview/", self._session_manager)
        app.router.add_get("/explorer-role", self._role)
        for handler in ws_server._ws_handlers:   # noqa: SLF001 - wslink keeps them nowhere else
            handler.__class__ = GuardedHandler
            handler.guard = self
            self._handlers.append(handler)
        harden_http(ws_server, self.notes)

    # --- connections ------------------------------------------------------------------------

    def connected(self, request: web.Request, client_id: str, ws: Any) -> None:
        """A websocket is open: its outbox, its pending slot, and the deadline for its hello."""
        peer = request.remote or "?"
        self.outboxes[client_id] = Outbox(ws, request.transport, max_bytes=MAX_QUEUED_BYTES[FOLLOWER],
                                           name=f"a connection from {peer}",
                                           note=lambda fmt, *args: self.notes.note("dropped", fmt, *args))
        slot = request.get(_SLOT)
        if slot is not None:
            self._slots[client_id] = slot
        loop = asyncio.get_running_loop()
        loop.call_later(HELLO_TIMEOUT, self._hello_deadline, client_id, loop.time() + HELLO_TIMEOUT)

    def said_hello(self, client_id: str, role: str) -> None:
        self._release_slot(client_id)
        self.outboxes[client_id].max_bytes = MAX_QUEUED_BYTES[role]

    def disconnected(self, client_id: str) -> None:
        self.access.forget(client_id)
        self._release_slot(client_id)
        box = self.outboxes.pop(client_id, None)
        if box is not None:
            box.close()
        self.notes.forget(client_id)

    def _release_slot(self, client_id: str) -> None:
        slot = self._slots.pop(client_id, None)
        if slot is not None:
            slot.release()

    def outbox(self, client_id: str) -> Outbox:
        """The connection's outbox (a closed one that drops everything while it is still opening
        or already gone: wslink lists a connection before its upgrade has finished)."""
        return self.outboxes.get(client_id) or _CLOSED

    def note(self, client_id: str, fmt: str, *args: object) -> None:
        """A log line about what a connection did, rate-limited per connection."""
        self.notes.note(client_id, fmt, *args)

    def _hello_deadline(self, client_id: str, due: float) -> None:
        box = self.outboxes.get(client_id)
        if box is None or client_id in self.access.roles:
            return
        loop = asyncio.get_running_loop()
        if loop.time() - due > 0.5:          # the loop itself was busy (a long compile): the hello
            loop.call_later(HELLO_TIMEOUT, self._hello_deadline, client_id, loop.time() + HELLO_TIMEOUT)
            return                           # may be waiting to be read: give it the time again
        box.drop(f"no hello within {HELLO_TIMEOUT:.0f} s")

    # --- HTTP ------------------------------------------------------------------------------------

    def _is_teacher(self, request: web.Request) -> bool:
        name = self.access.cookie_name(self._get_port())
        return self.access.is_teacher_cookie(request.cookies.get(name))

    @web.middleware
    async def _middleware(self, request: web.Request, handler: Any) -> web.StreamResponse:
        teacher = self._is_teacher(request)
        if request.method == "GET" and "token" in request.query:
            return self._take_token(request)
        if self.access.private and not teacher:
            return web.Response(status=403, text=TOKEN_NEEDED_PAGE, content_type="text/html")
        if request.headers.get("Upgrade", "").lower() != "websocket":
            if local_path(request) == "/ws":      # wslink's handler would end in a traceback
                return web.Response(status=400, text="this address takes websocket connections only")
            return await handler(request)
        if not self.access.origin_allowed(request.headers.get("Origin"), request.host):
            self.notes.note("origin", "refused a websocket from another origin: %s",
                            quote(request.headers.get("Origin")))
            return web.Response(status=403, text="websocket from another origin refused")
        if teacher:                     # the token's page always gets in
            return await handler(request)
        slot = self.pending.take(request.remote)
        if slot is None:
            self.notes.note("pending", "refused a websocket from %s: too many connections that have not "
                            "said hello", request.remote)
            return web.Response(status=503, text="too many connections from this address are waiting "
                                                 "to say hello; try again in a few seconds")
        request[_SLOT] = slot
        try:
            return await handler(request)
        finally:
            slot.release()

    def _take_token(self, request: web.Request) -> web.Response:
        """``?token=`` → the teacher's cookie, and the same address without the token."""
        if not self.access.is_token(request.query.get("token")):
            return web.Response(status=403, text=FORBIDDEN_PAGE, content_type="text/html")
        rest = [(k, v) for k, v in request.query.items() if k != "token"]
        # relative ("./?…"): right behind a proxy that serves us under a path of its own too
        location = (request.path.rsplit("/", 1)[-1] or "./") + ("?" + urlencode(rest) if rest else "")
        response = web.HTTPFound(location)
        response.set_cookie(self.access.cookie_name(self._get_port()), self.access.cookie_value(),
                            path=base_of(request), httponly=True, samesite="Strict", secure=is_https(request))
        response.headers["Cache-Control"] = "no-store"
        return response

    async def _session_manager(self, request: web.Request) -> web.Response:
        """The connection for trame's client: websocket URL and the secret of this page's role."""
        if not self.access.origin_allowed(request.headers.get("Origin"), request.host):
            return web.json_response({"error": "request from another origin refused"}, status=403)
        teacher = self._is_teacher(request)
        prefix = forwarded_prefix(request.headers.get("X-Forwarded-Prefix")) + base_of(request)
        scheme = "wss" if is_https(request) else "ws"
        # trame's client puts the page's host (and ws/wss) in place of use_host, and lower-cases it
        return web.json_response({"sessionURL": f"{scheme}://use_host{prefix}ws",
                                  "secret": self.access.secret_for(teacher=teacher)},
                                 headers={"Cache-Control": "no-store"})

    async def _role(self, request: web.Request) -> web.Response:
        role = TEACHER if self._is_teacher(request) else FOLLOWER
        return web.json_response({"role": role}, headers={"Cache-Control": "no-store"})


def install(server: Any, access: Access, *, current_values: Callable[[list[str]], dict[str, Any]],
            on_followers: Callable[[int], None]) -> Guard:
    """Apply ``access`` to the trame ``server`` when it binds its web server (before it serves)."""

    def trigger_ok(name: str, args: list[Any], kwargs: dict[str, Any]) -> bool:
        fn = server.controller.trigger_fn(name)
        if fn is None:
            return False
        try:
            inspect.signature(fn).bind(*args, **kwargs)
        except (TypeError, ValueError):
            return False
        return True

    guard = Guard(access, current_values=current_values, trigger_ok=trigger_ok, on_followers=on_followers,
                  get_port=lambda: server.port)
    server.controller.on_server_bind.add(guard.bind)
    return guard
