"""A websocket spoken by hand over a plain socket: the connections a hostile script would open.

:class:`~explorer.benchmarks.wsclient.Client` reads everything the server sends, as a page does.
The transport cases need connections that do *not*: one that stops reading after hello (with a
small receive buffer, so the server's sends back up quickly), one that never says hello, one that
sends text frames, one that sends half an HTTP request.  Blocking sockets, no event loop; only for
this machine's loopback server (a test tool, not an API).

    s = RawSocket.websocket("127.0.0.1", port, rcvbuf=4096)
    s.send_call("system:c0:0", "wslink.hello", [{"secret": secret}])
    ...                                  # and never read again
"""

from __future__ import annotations

import base64
import os
import socket
import struct
from typing import Any

import msgpack
from wslink.chunking import generate_chunks

TEXT, BINARY = 0x1, 0x2


class RawSocket:
    """One TCP connection to the server; :meth:`websocket` also completes the upgrade."""

    def __init__(self, host: str, port: int, *, rcvbuf: int | None = None, timeout: float = 10.0,
                 source: str | None = None) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if rcvbuf is not None:              # before connect, so the window is small from the start
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        if source is not None:              # another loopback address: another "machine" in the room
            self.sock.bind((source, 0))
        self.sock.settimeout(timeout)
        self.sock.connect((host, port))

    @classmethod
    def websocket(cls, host: str, port: int, path: str = "/ws", *, rcvbuf: int | None = None,
                  cookie: str | None = None, source: str | None = None) -> RawSocket:
        """Open ``path`` as a websocket (no ``Origin``: a script); ``ConnectionError`` unless 101."""
        raw = cls(host, port, rcvbuf=rcvbuf, source=source)
        key = base64.b64encode(os.urandom(16)).decode()
        lines = [f"GET {path} HTTP/1.1", f"Host: {host}:{port}", "Upgrade: websocket", "Connection: Upgrade",
                 f"Sec-WebSocket-Key: {key}", "Sec-WebSocket-Version: 13"]
        if cookie:
            lines.append(f"Cookie: {cookie}")
        raw.send(("\r\n".join(lines) + "\r\n\r\n").encode())
        head = raw.read_head()
        if not head.startswith(b"HTTP/1.1 101"):
            raw.close()
            raise ConnectionError(head.split(b"\r\n", 1)[0].decode(errors="replace"))
        return raw

    def send(self, data: bytes) -> None:
        self.sock.sendall(data)

    def read_head(self, limit: int = 65536) -> bytes:
        """Read up to the end of an HTTP response header."""
        data = b""
        while b"\r\n\r\n" not in data and len(data) < limit:
            part = self.sock.recv(4096)
            if not part:
                break
            data += part
        return data

    def send_frame(self, payload: bytes, opcode: int = BINARY) -> None:
        """One masked websocket frame, as a browser sends it."""
        header = bytes([0x80 | opcode])
        n = len(payload)
        if n < 126:
            header += bytes([0x80 | n])
        elif n < 65536:
            header += bytes([0x80 | 126]) + struct.pack("!H", n)
        else:
            header += bytes([0x80 | 127]) + struct.pack("!Q", n)
        mask = os.urandom(4)
        body = bytes(b ^ mask[i % 4] for i, b in enumerate(payload)) if n < 4096 else _mask(payload, mask)
        self.send(header + mask + body)

    def send_call(self, rpcid: str, method: str, args: list[Any] | None = None) -> None:
        """A wslink call in wslink's chunks."""
        message = msgpack.packb({"wslink": "1.0", "id": rpcid, "method": method, "args": args or [],
                                 "kwargs": {}})
        for chunk in generate_chunks(message, 64 * 1024):
            self.send_frame(chunk)

    def closed_by_server(self, timeout: float = 10.0) -> bool:
        """True once the server has closed (or reset) the connection within ``timeout``: reads and
        throws away whatever it sent until then."""
        self.sock.settimeout(timeout)
        try:
            while self.sock.recv(65536):
                pass
        except TimeoutError:
            return False
        except OSError:             # reset: dropped
            return True
        return True

    def close(self) -> None:
        try:
            self.sock.close()
        except OSError:
            pass


def _mask(payload: bytes, mask: bytes) -> bytes:
    import numpy as np

    data = np.frombuffer(payload, np.uint8)
    key = np.resize(np.frombuffer(mask, np.uint8), data.size)
    return (data ^ key).tobytes()
