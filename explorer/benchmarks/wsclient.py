"""A raw wslink client for the explorer server: what a script (or a hostile student) can send.

It speaks the protocol trame's page speaks — msgpack messages in wslink's chunks over the
``/ws`` websocket, ``wslink.hello`` with a secret first — without a browser, so tests and the
soak benchmark (:mod:`explorer.benchmarks.soak`) can send exactly the bytes they mean to.

    async with await Client.open(base_url, token=token) as c:      # the teacher
        await c.update({"ks": 0.5})
        state = await c.call("trame.state.get")

Only for this machine's loopback server: it is a test tool, not an API.
"""

from __future__ import annotations

import asyncio
import itertools
from typing import Any

import aiohttp
import msgpack
from wslink.chunking import UnChunker, generate_chunks

#: wslink's well-known default secret (which the explorer must refuse).
DEFAULT_SECRET = "wslink-secret"
#: Chunk size used to send (the server's hello answer allows far more).
CHUNK = 64 * 1024


def class_session() -> aiohttp.ClientSession:
    """A client session that keeps cookies of a numeric host (127.0.0.1), as a browser does."""
    return aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True))


async def take_class_code(session: aiohttp.ClientSession, base_url: str, code: str) -> None:
    """Open ``base_url?class=CODE`` as a student's page does: ``session`` then holds the class code's
    cookie, which sessions mode's launcher asks for (:mod:`explorer.web.server.classcode`)."""
    async with session.get(f"{base_url}?class={code}", allow_redirects=False) as r:
        if r.status != 302:
            raise RemoteError(r.status, "the class code was not taken")


class RemoteError(Exception):
    """The server answered a call with an error (``.code``, ``.message``)."""

    def __init__(self, code: Any, message: Any) -> None:
        super().__init__(f"{code}: {message}")
        self.code, self.message = code, message


class Client:
    """One websocket connection: ``call`` waits for the answer, ``published`` collects pushes."""

    def __init__(self, session: aiohttp.ClientSession, ws: aiohttp.ClientWebSocketResponse) -> None:
        self.session, self.ws = session, ws
        self.published: list[tuple[str, Any]] = []
        self._ids = itertools.count(1)
        self._waiting: dict[str, asyncio.Future[Any]] = {}
        self._reader = asyncio.ensure_future(self._read())

    # --- opening -----------------------------------------------------------------------------

    @classmethod
    async def open(cls, base_url: str, *, token: str | None = None, secret: str | None = None,
                   origin: str | None = None, hello: bool = True) -> Client:
        """Connect as a page would: the token's cookie (if any), the session manager's secret, hello.

        ``secret`` skips the session manager and says hello with that secret instead;
        ``origin`` sends that ``Origin`` header (none by default, like a script).
        """
        session = aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True))
        try:
            headers = {"Origin": origin} if origin else {}
            if token is not None:
                async with session.get(f"{base_url}?token={token}", allow_redirects=False) as r:
                    if r.status != 302:
                        raise RemoteError(r.status, await r.text())
            if secret is None:
                async with session.post(f"{base_url}paraview/", headers=headers, json={}) as r:
                    answer = await r.json(content_type=None)
                    if r.status != 200:
                        raise RemoteError(r.status, answer.get("error"))
                    secret = answer["secret"]
            ws = await session.ws_connect(f"{base_url.replace('http', 'ws', 1)}ws", headers=headers,
                                          max_msg_size=0)
        except BaseException:
            await session.close()
            raise
        client = cls(session, ws)
        if hello:
            await client.hello(secret)
        return client

    async def hello(self, secret: Any) -> Any:
        return await self._send_call("system:c0:0", "wslink.hello", [{"secret": secret}])

    # --- calls -------------------------------------------------------------------------------

    async def call(self, method: str, args: list[Any] | None = None, kwargs: dict[str, Any] | None = None,
                   timeout: float = 30.0) -> Any:
        """Call ``method`` and wait for its answer (:class:`RemoteError` for an error answer)."""
        return await self._send_call(f"rpc:c0:{next(self._ids)}", method, args or [], kwargs, timeout)

    async def update(self, values: dict[str, Any], timeout: float = 30.0) -> Any:
        """A page's state change: ``trame.state.update`` with ``[{key, value}, …]``."""
        return await self.call("trame.state.update", [[{"key": k, "value": v} for k, v in values.items()]],
                               timeout=timeout)

    async def trigger(self, name: str, *args: Any, timeout: float = 30.0) -> Any:
        return await self.call("trame.trigger", [name, list(args), {}], timeout=timeout)

    async def send_raw(self, data: bytes) -> None:
        """Send ``data`` as one websocket frame, exactly as given (chunk header and all)."""
        await self.ws.send_bytes(data)

    async def send_message(self, message: Any) -> None:
        """Pack ``message`` with msgpack and send it in wslink's chunks, without waiting."""
        for chunk in generate_chunks(msgpack.packb(message), CHUNK):
            await self.ws.send_bytes(chunk)

    async def _send_call(self, rpcid: str, method: str, args: list[Any], kwargs: dict[str, Any] | None = None,
                         timeout: float = 30.0) -> Any:
        future: asyncio.Future[Any] = asyncio.get_running_loop().create_future()
        self._waiting[rpcid] = future
        try:
            await self.send_message({"wslink": "1.0", "id": rpcid, "method": method, "args": args,
                                     "kwargs": kwargs or {}})
            return await asyncio.wait_for(future, timeout)
        finally:
            self._waiting.pop(rpcid, None)

    # --- receiving ---------------------------------------------------------------------------

    async def _read(self) -> None:
        unchunker = UnChunker()
        unchunker.set_max_message_size(1 << 30)
        try:
            async for msg in self.ws:
                if msg.type != aiohttp.WSMsgType.BINARY:
                    continue
                message = unchunker.process_chunk(msg.data)
                if message is not None:
                    self._dispatch(message)
        finally:
            for future in self._waiting.values():
                if not future.done():
                    future.set_exception(ConnectionError(f"connection closed ({self.ws.close_code})"))

    def _dispatch(self, message: dict[str, Any]) -> None:
        rpcid = str(message.get("id", ""))
        if rpcid.startswith("publish:"):
            self.published.append((rpcid.split(":")[1], message.get("result")))
            return
        future = self._waiting.get(rpcid)
        if future is None or future.done():
            return
        if "error" in message:
            error = message["error"] or {}
            future.set_exception(RemoteError(error.get("code"), error.get("message")))
        else:
            future.set_result(message.get("result"))

    def pushed(self, key: str) -> list[Any]:
        """Every value of ``key`` the server pushed to this connection so far."""
        return [data[key] for topic, data in self.published
                if topic == "trame.state.topic" and isinstance(data, dict) and key in data]

    @property
    def closed(self) -> bool:
        return self.ws.closed

    async def wait_closed(self, timeout: float = 10.0) -> bool:
        """True once the server has closed this connection (within ``timeout`` seconds)."""
        try:
            await asyncio.wait_for(asyncio.shield(self._reader), timeout)
        except TimeoutError:
            return False
        return True

    async def close(self) -> None:
        await self.ws.close()
        self._reader.cancel()
        await self.session.close()

    async def __aenter__(self) -> Client:
        return self

    async def __aexit__(self, *_: Any) -> None:
        await self.close()
