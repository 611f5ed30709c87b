"""Connections that have not said who they are, and log lines a client can cause: both bounded.

A websocket that has not completed wslink's hello holds a *pending slot*: at most
:data:`PENDING_PER_ADDRESS` per client address and :data:`MAX_PENDING` in all.  Slots are taken
before the upgrade and given back at hello (or when the connection ends), so sockets that never
say hello cost only their own address's slots — never the followers' or the seats' limits, and
never the teacher's page, which proves itself with its cookie and takes no slot.

:class:`Notes` rate-limits what a client can make the server log: a few lines per key and
interval, then one line saying how many were suppressed.  :class:`BoundedUnChunker` is wslink's
un-chunker with bounds on partial messages (it allocates a message's announced size at its first
chunk) and on malformed chunk headers.

>>> slots = PendingSlots(per_address=2, total=10)
>>> a, b = slots.take("10.0.0.7"), slots.take("10.0.0.7")
>>> slots.take("10.0.0.7") is None, slots.take("10.0.0.8") is not None
(True, True)
>>> a.release(); a.release(); slots.take("10.0.0.7") is not None      # release is idempotent
True
"""

from __future__ import annotations

import logging
import math
import time
from collections import Counter
from dataclasses import dataclass
from typing import Any

from wslink.chunking import HEADER_LENGTH, UnChunker, _decode_header

log = logging.getLogger("explorer.web")

#: Partial (chunked) messages one connection may have in flight: wslink's un-chunker allocates
#: each message's announced size when its first chunk arrives.
MAX_PENDING_MESSAGES = 2
#: Seconds a websocket has to complete hello before it is closed.
HELLO_TIMEOUT = 5.0
#: Websockets before hello from one address (a classroom behind one NAT opens a few at once), and
#: in all.
PENDING_PER_ADDRESS, MAX_PENDING = 16, 256
#: Lines of one kind a client can cause per :data:`NOTE_INTERVAL` seconds, and of all kinds.
NOTES_PER_INTERVAL, NOTE_INTERVAL, ALL_NOTES_PER_INTERVAL = 3, 10.0, 30
#: How much of anything a client sent a log line may quote.
QUOTE_CHARS = 120


def quote(text: object) -> str:
    """A short, printable prefix of client-sent text for a log line.

    >>> quote("x" * 500)[-14:], quote("a\\nb")
    ("xxx'… (500 ch)", "'a\\\\nb'")
    """
    text = str(text)
    shown = repr(text[:QUOTE_CHARS])
    return shown + f"… ({len(text)} ch)" if len(text) > QUOTE_CHARS else shown


@dataclass
class Slot:
    """One pending connection's place; :meth:`release` gives it back (once)."""

    owner: PendingSlots
    address: str
    held: bool = True

    def release(self) -> None:
        if self.held:
            self.held = False
            self.owner.counts[self.address] -= 1
            if self.owner.counts[self.address] <= 0:
                del self.owner.counts[self.address]


class PendingSlots:
    """The pending websockets per client address (module docstring)."""

    def __init__(self, per_address: int = PENDING_PER_ADDRESS, total: int = MAX_PENDING) -> None:
        self.per_address, self.total = per_address, total
        self.counts: Counter[str] = Counter()

    def take(self, address: str | None) -> Slot | None:
        """A slot for a connection from ``address``, or None when its address (or all) are full."""
        address = address or "?"
        if self.counts[address] >= self.per_address or sum(self.counts.values()) >= self.total:
            return None
        self.counts[address] += 1
        return Slot(self, address)


class Notes:
    """Rate-limited warnings: ``note(key, fmt, *args)`` logs at most ``per_interval`` lines per key
    and interval, and ``total`` lines of all keys; the next line after a quiet interval says how
    many were dropped.

    >>> notes, lines = Notes(per_interval=1, interval=60), []
    >>> notes.emit = lambda line: lines.append(line)
    >>> for i in range(4):
    ...     notes.note("refused:c1", "refused a call %d", i)
    >>> notes.note("refused:c1", "refused a call %d", 9, now=time.monotonic() + 61)
    >>> lines
    ['refused a call 0', 'refused a call 9 (3 more like it suppressed)']
    """

    def __init__(self, per_interval: int = NOTES_PER_INTERVAL, interval: float = NOTE_INTERVAL,
                 total: int = ALL_NOTES_PER_INTERVAL) -> None:
        self.per_interval, self.interval, self.total = per_interval, interval, total
        self._window: dict[str, tuple[float, int, int]] = {}     # key → (start, shown, suppressed)
        self._all = (-math.inf, 0)                                # (start, shown) of every key

    def emit(self, line: str) -> None:
        log.warning("%s", line)

    def note(self, key: str, fmt: str, *args: object, now: float | None = None) -> None:
        now = time.monotonic() if now is None else now
        start, shown, suppressed = self._window.get(key, (now, 0, 0))
        if now - start >= self.interval:
            start, shown = now, 0
        if now - self._all[0] >= self.interval:
            self._all = (now, 0)
        if shown >= self.per_interval or self._all[1] >= self.total:
            self._window[key] = (start, shown, suppressed + 1)
            return
        line = fmt % args
        if suppressed:
            line += f" ({suppressed} more like it suppressed)"
        self._window[key] = (start, shown + 1, 0)
        self._all = (self._all[0], self._all[1] + 1)
        if len(self._window) > 10_000:                 # keys of long-gone connections
            self._window = {k: v for k, v in self._window.items() if now - v[0] < self.interval}
        self.emit(line)

    def forget(self, key: str) -> None:
        self._window.pop(key, None)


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


def hello_secret(rpc: dict[str, Any]) -> Any:
    """The secret a ``wslink.hello`` call carries (None if it carries none)."""
    args = rpc.get("args")
    first = args[0] if isinstance(args, list) and args else None
    return first.get("secret") if isinstance(first, dict) else None
