"""Sending to one websocket peer, bounded in bytes and in time: a slow reader costs only itself.

wslink sends every message, to every peer, under one ``asyncio.Lock`` and awaits aiohttp's
``send_bytes`` while it holds it (``WslinkHandler.sendWrappedMessage`` and ``sendWrappedError``
in ``wslink/protocol.py``, 2.x: the lock ``attachment_atomic``).  aiohttp's send waits for the
peer's TCP window once about 64 KiB are buffered, so a peer that stops reading holds that lock
and every other peer's messages — the teacher's answers, the followers' frames — wait behind it.

:class:`Outbox` is what :class:`~explorer.web.server.guard.GuardedHandler` sends through instead: one
queue and one writer task per connection (so aiohttp never sees two sends on one socket, the
reason wslink took the lock), and

- **bounded in bytes**: a peer whose unsent messages exceed its role's bound is dropped;
- **bounded in time**: a chunk the peer has not taken within :data:`SEND_TIMEOUT` drops it;
- **latest wins** for trame's state: a state publication queued behind unsent ones is merged
  into the last of them (later values replace earlier ones, as the page would apply them in
  order), so a follower that falls behind skips frames instead of collecting them.

"Dropped" is ``transport.abort()``: no closing handshake, which would wait on the same peer.

>>> import asyncio
>>> async def demo():            # no await: the writer has not taken anything yet
...     box = Outbox(None, None, max_bytes=10_000)
...     box.put("publish:trame.state.topic:0", {"ks": 0.1, "img": "a"})
...     box.put("publish:trame.state.topic:0", {"ks": 0.2})     # merged into the unsent one
...     queued = [entry.content for entry in box.queue]
...     box.close()                 # the writer stops before it would send to no socket
...     return queued
>>> from concurrent.futures import ThreadPoolExecutor
>>> with ThreadPoolExecutor(1) as pool:     # a loop of its own, whatever loop this thread runs
...     pool.submit(asyncio.run, demo()).result()
[{'ks': 0.2, 'img': 'a'}]
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections import deque
from dataclasses import dataclass
from typing import Any

import msgpack
from wslink.chunking import generate_chunks

log = logging.getLogger("explorer.web")

#: Seconds a peer may take to accept one chunk before it is dropped.
SEND_TIMEOUT = 20.0
#: Seconds a peer has to answer the closing handshake before it is dropped.
CLOSE_TIMEOUT = 2.0
#: wslink's chunk size (``WSLINK_MAX_MSG_SIZE``, as ``wslink/protocol.py`` reads it).
CHUNK_BYTES = 4 * 1024 * 1024
#: The topic trame publishes its state changes on (``trame_server/protocol.py``).
STATE_TOPIC = "publish:trame.state.topic:"


def pack(rpcid: str, content: Any, *, error: bool = False) -> bytes:
    """A wslink message as wslink packs it: ``{"wslink": "1.0", "id", "result" | "error"}``."""
    return msgpack.packb({"wslink": "1.0", "id": rpcid, ("error" if error else "result"): content})


@dataclass
class Entry:
    """One message waiting for its peer: its packed bytes, and trame's state dict if it is one."""

    rpcid: str
    packed: bytes
    content: dict[str, Any] | None = None      # a state publication (may still be merged)


class Outbox:
    """The unsent messages of one connection and the task that sends them (module docstring)."""

    def __init__(self, ws: Any, transport: Any, *, max_bytes: int, name: str = "a connection",
                 note: Any = log.warning) -> None:
        self.ws, self.transport, self.max_bytes, self.name = ws, transport, max_bytes, name
        self.note = note                 # ``note(fmt, *args)``: the guard's is rate-limited
        self.queue: deque[Entry] = deque()
        self.queued_bytes = 0
        self.dropped = False
        self._closing: tuple[int, str] | None = None    # (code, reason) once :meth:`finish` is called
        self._wake = asyncio.Event()
        self._task = asyncio.ensure_future(self._run())

    def put(self, rpcid: str, content: Any, packed: bytes | None = None, *, error: bool = False) -> None:
        """Queue a message (never waits).  Raises ``TypeError`` if ``content`` cannot be packed."""
        if self.dropped or self._closing is not None:
            return
        state = rpcid.startswith(STATE_TOPIC) and isinstance(content, dict) and not error
        last = self.queue[-1] if self.queue else None
        if state and last is not None and last.content is not None:
            merged = {**last.content, **content}                  # latest wins
            self.queued_bytes -= len(last.packed)
            self.queue[-1] = last = Entry(rpcid, pack(rpcid, merged), merged)
            self.queued_bytes += len(last.packed)
        else:
            entry = Entry(rpcid, packed if packed is not None else pack(rpcid, content, error=error),
                          dict(content) if state else None)
            self.queue.append(entry)
            self.queued_bytes += len(entry.packed)
        if self.queued_bytes > self.max_bytes:
            self.drop(f"{self.queued_bytes / 2**20:.1f} MB unsent (the bound is "
                      f"{self.max_bytes / 2**20:.0f} MB)")
            return
        self._wake.set()

    def finish(self, code: int, reason: str) -> None:
        """Close the connection with ``code`` and ``reason`` once what is queued has been sent."""
        if self._closing is None and not self.dropped:
            self._closing = (code, reason)
            self._wake.set()

    def drop(self, why: str) -> None:
        """Abort the connection (the server's reading loop then ends it) and forget its messages."""
        if self.dropped:
            return
        self.dropped = True
        self.note("dropping %s: %s", self.name, why)
        self.queue.clear()
        self.queued_bytes = 0
        with contextlib.suppress(Exception):
            self.transport.abort()
        self._task.cancel()

    def close(self) -> None:
        """The connection has ended: stop the writer."""
        self.dropped = True
        self.queue.clear()
        self._task.cancel()

    async def _run(self) -> None:
        while not self.dropped:
            await self._wake.wait()
            self._wake.clear()
            while self.queue and not self.dropped:
                entry = self.queue.popleft()        # taken: later state no longer merges into it
                self.queued_bytes -= len(entry.packed)
                try:
                    for chunk in generate_chunks(entry.packed, CHUNK_BYTES):
                        await asyncio.wait_for(self.ws.send_bytes(chunk), SEND_TIMEOUT)
                except TimeoutError:
                    self.drop(f"a message waited more than {SEND_TIMEOUT:.0f} s for it")
                except (ConnectionError, RuntimeError):     # closed meanwhile: the reader ends it
                    self.close()
            if self._closing is not None and not self.dropped:
                await self._close(*self._closing)

    async def _close(self, code: int, reason: str) -> None:
        try:
            await asyncio.wait_for(self.ws.close(code=code, message=reason.encode()[:120]), CLOSE_TIMEOUT)
        except (TimeoutError, ConnectionError, RuntimeError):
            self.drop(f"it did not take the closing frame ({reason})")
        self.close()

