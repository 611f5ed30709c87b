"""The classroom rules of :mod:`explorer.web.access`, applied to the web server wslink runs for trame.

:func:`install` hooks into trame's ``on_server_bind`` (the aiohttp application exists, nothing
is served yet) and adds:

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

wslink's handler is extended in place (its class is swapped for the subclass) because wslink
registered its bound ``handleWsRequest`` as the ``/ws`` route before trame lets us in.
"""

from __future__ import annotations

import inspect
import logging
import time
from collections.abc import Callable
from typing import Any
from urllib.parse import urlencode

import msgpack
from aiohttp import WSCloseCode, web
from wslink.backends.aiohttp import AioHttpWsHandler
from wslink.chunking import HEADER_LENGTH, UnChunker, _decode_header

from .access import FOLLOWER, MAX_MESSAGE_BYTES, TEACHER, Access, changed_keys, forwarded_prefix, malformed

log = logging.getLogger("explorer.web")

#: Partial (chunked) messages one connection may have in flight: wslink's un-chunker allocates
#: each message's announced size when its first chunk arrives.
MAX_PENDING_MESSAGES = 2
#: Largest message before hello (wslink's own default for unauthenticated clients).
MAX_HELLO_BYTES = 512
#: Websocket connections at once besides the followers (the teacher's tabs, reconnecting pages).
EXTRA_CONNECTIONS = 20
VIEW_ONLY = "view only: this page follows the teacher's screen and cannot change it"

FORBIDDEN_PAGE = """<!doctype html><meta charset="utf-8"><title>Lighting Explorer: wrong token</title>
<body style="font: 18px sans-serif; margin: 3em"><h1>This token is not this server's</h1>
<p>The address carries a token that this explorer server did not issue (it makes a new one each time
it starts). Ask the teacher for the current address, or open <a href="/">the page without a token</a>
to follow the teacher's screen.</p></body>"""


class BoundedUnChunker(UnChunker):
    """wslink's un-chunker with a bound on partial messages and on malformed chunk headers."""

    def process_chunk(self, chunk: bytes) -> Any:
        if len(chunk) < HEADER_LENGTH:
            raise ValueError(f"a message chunk of {len(chunk)} bytes is shorter than its header")
        msg_id, offset, total = _decode_header(chunk[:HEADER_LENGTH])
        pending = self.pending_messages.get(msg_id)
        if pending is None and len(self.pending_messages) >= MAX_PENDING_MESSAGES:
            raise ValueError(f"more than {MAX_PENDING_MESSAGES} partial messages at once")
        if offset + len(chunk) - HEADER_LENGTH > total:
            raise ValueError("a message chunk reaches past the message's announced size")
        return super().process_chunk(chunk)


class GuardedHandler(AioHttpWsHandler):
    """wslink's aiohttp websocket handler with the classroom's roles (see the module docstring)."""

    guard: Guard

    async def onConnect(self, request: Any, client_id: str) -> None:
        await super().onConnect(request, client_id)
        self.unchunkers[client_id] = BoundedUnChunker()
        self.unchunkers[client_id].set_max_message_size(MAX_HELLO_BYTES)

    async def onClose(self, client_id: str) -> None:
        was_follower = self.guard.access.roles.get(client_id) == FOLLOWER
        self.guard.access.forget(client_id)
        if was_follower:
            self.guard.followers_changed()
        await super().onClose(client_id)

    async def validateToken(self, token: Any, client_id: str) -> bool:
        role = self.guard.access.role_of_secret(token)
        if role is None or not self.guard.access.admit(client_id, role):
            return False
        if role == FOLLOWER:
            self.guard.followers_changed()
        return True

    async def onMessage(self, is_binary: bool, msg: Any, client_id: str) -> None:
        self.guard.access.last_message = time.monotonic()     # a student's idle timeout counts from here
        try:
            await super().onMessage(is_binary, msg, client_id)
        except (ValueError, TypeError, KeyError, AttributeError, msgpack.UnpackException) as exc:
            # a malformed or oversized message is not a server error: one line, and that
            # connection (only) is closed
            log.warning("closing a connection that sent a bad message: %s", str(exc).split("\n", 1)[0])
            await self._close(client_id, "bad message")

    async def onCompleteMessage(self, rpc: Any, client_id: str) -> None:
        if not isinstance(rpc, dict) or not isinstance(rpc.get("id"), str) \
                or not isinstance(rpc.get("method"), str):
            raise ValueError("a message that is not a wslink call")
        access = self.guard.access
        role = access.roles.get(client_id)
        if role is None:                              # only hello passes (wslink refuses the rest)
            await super().onCompleteMessage(rpc, client_id)
            role = access.roles.get(client_id)
            if role is not None:
                self.unchunkers[client_id].set_max_message_size(MAX_MESSAGE_BYTES[role])
            elif rpc["method"] == "wslink.hello":
                full = access.role_of_secret(_hello_secret(rpc)) == FOLLOWER
                await self._close(client_id, "the class is full" if full else "authentication failed")
            return
        wrong = malformed(rpc)
        if wrong is None and rpc["method"] == "trame.trigger" and not self.guard.trigger_ok(*rpc["args"]):
            wrong = f"no trigger {rpc['args'][0][:80]!r} takes these arguments"
        if wrong is not None:
            log.warning("refused a call: %s", wrong)
            await self.sendWrappedError(rpc["id"], -32602, wrong, client_id=client_id)
            return
        if role == FOLLOWER:
            if not access.within_rate(client_id):
                log.warning("closing a follower's connection that sent too many messages")
                await self._close(client_id, "too many messages")
                return
            if not access.follower_may(rpc):
                await self._refuse(rpc, client_id)
                return
        await super().onCompleteMessage(rpc, client_id)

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
        ws = self.connections.get(client_id)
        if ws is not None and not ws.closed:
            await ws.close(code=WSCloseCode.POLICY_VIOLATION, message=reason.encode())


def _hello_secret(rpc: dict[str, Any]) -> Any:
    args = rpc.get("args")
    first = args[0] if isinstance(args, list) and args else None
    return first.get("secret") if isinstance(first, dict) else None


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

    # --- HTTP ------------------------------------------------------------------------------------

    def _is_teacher(self, request: web.Request) -> bool:
        name = self.access.cookie_name(self._get_port())
        return self.access.is_teacher_cookie(request.cookies.get(name))

    def _connections(self) -> int:
        return sum(len(h.connections) for h in self._handlers)

    @web.middleware
    async def _middleware(self, request: web.Request, handler: Any) -> web.StreamResponse:
        if request.headers.get("Upgrade", "").lower() == "websocket":
            if not self.access.origin_allowed(request.headers.get("Origin"), request.host):
                log.warning("refused a websocket from another origin: %.200s", request.headers.get("Origin"))
                return web.Response(status=403, text="websocket from another origin refused")
            if self._connections() >= self.access.max_followers + EXTRA_CONNECTIONS:
                return web.Response(status=503, text="the class is full")
        elif request.method == "GET" and "token" in request.query:
            return self._take_token(request)
        return await handler(request)

    def _take_token(self, request: web.Request) -> web.Response:
        """``?token=`` → the teacher's cookie, and the same address without the token."""
        if not self.access.is_token(request.query.get("token")):
            return web.Response(status=403, text=FORBIDDEN_PAGE, content_type="text/html")
        rest = [(k, v) for k, v in request.query.items() if k != "token"]
        # relative ("./?…"): right behind a proxy that serves us under a path of its own too
        location = (request.path.rsplit("/", 1)[-1] or "./") + ("?" + urlencode(rest) if rest else "")
        response = web.HTTPFound(location)
        response.set_cookie(self.access.cookie_name(self._get_port()), self.access.cookie_value(),
                            path="/", httponly=True, samesite="Strict", secure=request.secure)
        response.headers["Cache-Control"] = "no-store"
        return response

    async def _session_manager(self, request: web.Request) -> web.Response:
        """The connection for trame's client: websocket URL and the secret of this page's role."""
        if not self.access.origin_allowed(request.headers.get("Origin"), request.host):
            return web.json_response({"error": "request from another origin refused"}, status=403)
        teacher = self._is_teacher(request)
        prefix = forwarded_prefix(request.headers.get("X-Forwarded-Prefix"))
        # trame's client puts the page's host (and ws/wss) in place of use_host, and lower-cases it
        return web.json_response({"sessionURL": f"ws://use_host{prefix}/ws",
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
