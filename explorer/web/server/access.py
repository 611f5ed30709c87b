"""Who may do what on an explorer server: the teacher with the token, and view-only followers.

A classroom server is reachable by every student, so it assumes nothing about the browsers that
connect to it.  The rules, as Jupyter's token and a lecture hall's projector suggest them:

- **The teacher** opens ``http://HOST:PORT/?token=TOKEN`` (the first line ``explorer serve``
  prints).  The server answers with an HttpOnly, SameSite=Strict cookie that proves the token
  (an HMAC of it, never the token itself) and sends the browser to the same address *without*
  the token, so the token is not on the projected address bar nor in a share link.
- **A follower** opens the address without a token.  It sees everything the teacher's page
  shows (views, lesson, probe, cards: one shared state) and can change nothing.
- Each page asks the server for its websocket secret (trame's client POSTs to its session
  manager, ``/paraview/``): the teacher's secret to a request with the teacher's cookie, the
  followers' to any other.  Both are random per server; wslink's public default secret
  (``wslink-secret``) is never accepted.  The secret a connection said hello with is its role.
- A follower's connection may only read (:meth:`Access.follower_may`): every other message is
  refused on the server, whatever the page shows or a console sends.
- Websocket openings and secret requests from a page of another origin are refused (a page
  open in the teacher's browser must not drive the projector); ``allowed_origins`` names the
  extra origins of a reverse proxy.  Clients without an ``Origin`` header are not browser pages
  and get no more than a follower's rights without the token.

This module is the policy only (no web framework); :mod:`explorer.web.server.guard` applies it to the
aiohttp server that wslink runs.

>>> access = Access("s3cret-token-value")
>>> access.role_of_secret(access.secret_for(teacher=True)), access.role_of_secret("wslink-secret")
('teacher', None)
>>> access.follower_may({"method": "trame.state.update", "args": [[{"key": "ks", "value": 0}]]})
False
"""

from __future__ import annotations

import hashlib
import hmac
import re
import secrets
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlsplit

from ...io.meshheader import MAX_MESH_BYTES

TEACHER, FOLLOWER = "teacher", "follower"
#: What a token may look like: printed in a URL, so URL-safe characters only.
TOKEN_PATTERN = re.compile(r"[A-Za-z0-9._~-]{8,256}")
#: Remote calls any page may make: what trame's client sends.  Nothing else (wslink's
#: ``application.exit`` would let a page stop the classroom's server).
PAGE_METHODS = frozenset({"trame.state.get", "trame.state.update", "trame.trigger", "trame.lifecycle.update",
                          "trame.error.client"})
#: Remote calls a follower's page makes to show the shared state (and nothing else).
FOLLOWER_METHODS = frozenset({"trame.state.get", "trame.lifecycle.update"})
#: Page life-cycle events a follower may report (trame's client sends them; they change nothing).
FOLLOWER_LIFECYCLE = frozenset({"client_connected", "client_exited", "client_unmounted"})
#: Triggers that only read: the share link and the scene file of what is shown, and a preview of
#: the share link the page was opened with (drawn once, for that page alone, rationed).
FOLLOWER_TRIGGERS = frozenset({"scene_link", "shown_link", "scene_toml", "preview_link"})
#: State keys a follower is never sent: the teacher's uploads (a 20 MB mesh file is the teacher's
#: page's own business; a follower's page shows the mesh once it is rendered).
FOLLOWER_HIDDEN_KEYS = frozenset({"mesh_upload", "scene_upload"})
#: Largest message a connection may announce: a follower only reads; the teacher uploads meshes
#: (at most MAX_MESH_BYTES) with a little msgpack around them.
MAX_MESSAGE_BYTES = {TEACHER: MAX_MESH_BYTES + 2 * 1024 * 1024, FOLLOWER: 64 * 1024}
#: Followers at once; one more is refused (its page says the class is full).
DEFAULT_MAX_FOLLOWERS = 100
#: A follower's messages: a burst of ``FOLLOWER_BURST``, then ``FOLLOWER_RATE`` per second.
FOLLOWER_BURST, FOLLOWER_RATE = 20.0, 5.0

#: What a wrong token, and a private server without the token, answer.
FORBIDDEN_PAGE = """<!doctype html><meta charset="utf-8"><title>Lighting Explorer: wrong token</title>
<body style="font: 18px sans-serif; margin: 3em"><h1>This token is not this server's</h1>
<p>The address carries a token that this explorer server did not issue (it makes a new one each time
it starts). Ask the teacher for the current address, or open <a href="./">the page without a token</a>
to follow the teacher's screen.</p></body>"""

TOKEN_NEEDED_PAGE = """<!doctype html><meta charset="utf-8"><title>Lighting Explorer: token needed</title>
<body style="font: 18px sans-serif; margin: 3em"><h1>This explorer is private</h1>
<p>This explorer belongs to a notebook and shows nothing without its token. Open it from the
notebook that started it (its cell shows the explorer with the token in its address).</p></body>"""

_COOKIE_LABEL = b"lighting-explorer-teacher"


def new_token() -> str:
    """A random token for the teacher's URL (as Jupyter makes one: 192 bits, URL-safe)."""
    return secrets.token_urlsafe(24)


def check_token(token: Any) -> str:
    """``token`` if it can be a token (8–256 URL-safe characters), else a clear ``ValueError``.

    >>> check_token("short")
    Traceback (most recent call last):
    ...
    ValueError: a token must be 8 to 256 characters of A-Z a-z 0-9 . _ ~ -, got 5 characters
    """
    if not isinstance(token, str) or not TOKEN_PATTERN.fullmatch(token):
        got = f"{len(token)} characters" if isinstance(token, str) else type(token).__name__
        raise ValueError(f"a token must be 8 to 256 characters of A-Z a-z 0-9 . _ ~ -, got {got}")
    return token


def _same(a: Any, b: str) -> bool:
    return isinstance(a, str) and hmac.compare_digest(a.encode(), b.encode())


#: What a proxy's ``X-Forwarded-Prefix`` may be: up to 16 path segments of URL-safe characters.
FORWARDED_PREFIX = re.compile(r"(/[A-Za-z0-9._~%@+-]+){1,16}")


def forwarded_prefix(value: Any) -> str:
    """The path a reverse proxy serves the explorer under, from its ``X-Forwarded-Prefix`` header
    (jupyter-server-proxy sends ``/user/NAME/proxy/PORT``), or ``""``: no header, or not a plain path.

    Only a page's own redirect and websocket address are built from it, so a forged one misleads
    only the client that sent it; ``//host`` and ``..`` never pass.

    >>> forwarded_prefix("/user/ada/proxy/8123/"), forwarded_prefix("//evil.example"), forwarded_prefix(None)
    ('/user/ada/proxy/8123', '', '')
    """
    if not isinstance(value, str) or len(value) > 512:
        return ""
    value = value.rstrip("/")
    if not FORWARDED_PREFIX.fullmatch(value) or any(part in (".", "..") for part in value.split("/")):
        return ""
    return value


def normalize_origin(origin: str) -> str:
    """``scheme://host[:port]`` in lower case, for comparing origins (``ValueError`` if it is none)."""
    parts = urlsplit(origin.strip().rstrip("/").lower())
    if parts.scheme not in ("http", "https") or not parts.netloc or parts.path:
        raise ValueError(f"an origin is scheme://host[:port] (http or https), got {origin!r}")
    return f"{parts.scheme}://{parts.netloc}"


@dataclass
class _Bucket:
    """A token bucket: ``take()`` is False once a client sends faster than the rate allows."""

    level: float = FOLLOWER_BURST
    stamp: float = field(default_factory=time.monotonic)

    def take(self) -> bool:
        now = time.monotonic()
        self.level = min(FOLLOWER_BURST, self.level + (now - self.stamp) * FOLLOWER_RATE)
        self.stamp = now
        if self.level < 1.0:
            return False
        self.level -= 1.0
        return True


@dataclass
class Access:
    """The token, the two websocket secrets, the allowed origins and the connections' roles."""

    token: str
    allowed_origins: tuple[str, ...] = ()
    max_followers: int = DEFAULT_MAX_FOLLOWERS
    #: Other ports of the same host whose pages may connect (a student's own explorer process
    #: serves the websocket of a page that the class's server served: see ``explorer.web.server.classroom``).
    sibling_ports: tuple[int, ...] = ()
    #: A private server (a notebook's) has no followers: nothing is served without the token.
    private: bool = False
    teacher_secret: str = field(default_factory=lambda: secrets.token_urlsafe(32))
    follower_secret: str = field(default_factory=lambda: secrets.token_urlsafe(32))
    roles: dict[str, str] = field(default_factory=dict)
    _buckets: dict[str, _Bucket] = field(default_factory=dict)
    #: ``time.monotonic()`` of the last message any connection sent (a student's idle timeout).
    last_message: float = field(default_factory=time.monotonic)

    def __post_init__(self) -> None:
        check_token(self.token)
        if self.private:
            self.max_followers = 0
        self.allowed_origins = tuple(normalize_origin(o) for o in self.allowed_origins)
        if isinstance(self.max_followers, bool) or not isinstance(self.max_followers, int) \
                or not 0 <= self.max_followers <= 10_000:
            raise ValueError("max followers must be a whole number in [0, 10000], "
                             f"got {self.max_followers!r}")

    # --- the teacher's token and cookie --------------------------------------------------------

    def is_token(self, value: Any) -> bool:
        """Whether ``value`` is the teacher's token (compared in constant time)."""
        return _same(value, self.token)

    def cookie_value(self) -> str:
        """What the teacher's cookie holds: an HMAC of the token (a leaked cookie is not the token)."""
        return hmac.new(self.token.encode(), _COOKIE_LABEL, hashlib.sha256).hexdigest()

    def is_teacher_cookie(self, value: Any) -> bool:
        return _same(value, self.cookie_value())

    @staticmethod
    def cookie_name(port: int) -> str:
        """One cookie per port: browsers send a host's cookies to all its ports."""
        return f"explorer-teacher-{int(port)}"

    # --- websocket secrets and roles -------------------------------------------------------------

    def secret_for(self, *, teacher: bool) -> str:
        """The websocket secret a page gets from the session manager."""
        return self.teacher_secret if teacher else self.follower_secret

    def role_of_secret(self, secret: Any) -> str | None:
        """The role a hello with ``secret`` gives, or None (refused: wslink's default among others)."""
        if _same(secret, self.teacher_secret):
            return TEACHER
        if _same(secret, self.follower_secret) and not self.private:
            return FOLLOWER
        return None

    def admit(self, client_id: str, role: str) -> bool:
        """Record the role of a connection that said hello; False when the class is full."""
        if role == FOLLOWER and self.followers >= self.max_followers:
            return False
        self.roles[client_id] = role
        if role == FOLLOWER:
            self._buckets[client_id] = _Bucket()
        return True

    def forget(self, client_id: str) -> None:
        self.roles.pop(client_id, None)
        self._buckets.pop(client_id, None)

    @property
    def followers(self) -> int:
        return sum(1 for role in self.roles.values() if role == FOLLOWER)

    def within_rate(self, client_id: str) -> bool:
        """False once a follower sends faster than :data:`FOLLOWER_RATE` (after a burst)."""
        bucket = self._buckets.get(client_id)
        return bucket is None or bucket.take()

    # --- origins -----------------------------------------------------------------------------

    def origin_allowed(self, origin: str | None, host: str | None) -> bool:
        """Whether a request with this ``Origin`` header to this ``Host`` comes from our own pages.

        No ``Origin``: not a browser page (a script, a test client): allowed, and it holds no
        cookie.  ``null`` (sandboxed frames, ``file://``) is never allowed.

        >>> a = Access("s3cret-token-value", allowed_origins=("https://proxy.example",))
        >>> a.origin_allowed("http://127.0.0.1:8080", "127.0.0.1:8080"), a.origin_allowed(
        ...     "http://evil.example", "127.0.0.1:8080"), a.origin_allowed("https://proxy.example/", "x")
        (True, False, True)
        """
        if origin is None:
            return True
        try:
            normalized = normalize_origin(origin)
        except ValueError:
            return False
        if normalized in self.allowed_origins:
            return True
        if not host:
            return False
        if urlsplit(normalized).netloc == str(host).lower():
            return True
        return bool(self.sibling_ports) and _sibling(normalized, str(host).lower(), self.sibling_ports)

    # --- what a follower may send ------------------------------------------------------------

    @staticmethod
    def follower_may(rpc: Mapping[str, Any]) -> bool:
        """Whether a follower's remote call only reads: the state, life-cycle notes, read-only triggers."""
        method, args = rpc.get("method"), rpc.get("args")
        first = args[0] if isinstance(args, list) and args else None
        if method == "trame.trigger":
            return isinstance(first, str) and first in FOLLOWER_TRIGGERS
        if method == "trame.lifecycle.update":
            return isinstance(first, str) and first in FOLLOWER_LIFECYCLE
        return method in FOLLOWER_METHODS


def _sibling(origin: str, host: str, ports: tuple[int, ...]) -> bool:
    """Whether ``origin`` is this ``host``'s name with one of ``ports`` (e.g. the class's server).

    >>> ours = "10.0.0.5:9001"
    >>> _sibling("http://10.0.0.5:8080", ours, (8080,)), _sibling("http://evil:8080", ours, (8080,))
    (True, False)
    """
    try:
        theirs, ours = urlsplit(origin), urlsplit("//" + host)
        return theirs.hostname is not None and theirs.hostname == ours.hostname and theirs.port in ports
    except ValueError:
        return False


def malformed(rpc: Mapping[str, Any]) -> str | None:
    """Why a page's call is not the shape trame's client sends (None if it is).

    wslink hands a call's ``args`` to its method as they come; checking their shape here keeps
    a forged call from ending in a traceback inside trame.

    >>> malformed({"method": "trame.trigger", "args": ["orbit", [1, 2], {}]}) is None
    True
    >>> malformed({"method": "application.exit", "args": []})
    "'application.exit' is not a call a page makes"
    """
    method, args = rpc.get("method"), rpc.get("args", [])
    kwargs = rpc.get("kwargs", {})
    if method not in PAGE_METHODS:
        return f"{str(method)[:80]!r} is not a call a page makes"
    if not isinstance(args, list) or kwargs not in (None, {}):
        return f"{method}: arguments must be a list, and no keyword arguments"
    if method == "trame.state.get":
        return None if not args else f"{method} takes no arguments"
    if method == "trame.state.update":
        ok = len(args) == 1 and isinstance(args[0], list) and len(args[0]) <= 500 and all(
            isinstance(c, dict) and isinstance(c.get("key"), str) and len(c["key"]) <= 200 for c in args[0])
        return None if ok else f"{method} takes one list of {{key, value}} changes"
    if method == "trame.trigger":
        ok = len(args) == 3 and isinstance(args[0], str) and isinstance(args[1], list) \
            and len(args[1]) <= 16 and isinstance(args[2], dict) and not args[2]
        return None if ok else f"{method} takes [name, [arguments], {{}}]"
    ok = len(args) == 1 and isinstance(args[0], str) and len(args[0]) <= 4000
    return None if ok else f"{method} takes one short text"


def follower_view(content: Any) -> Any:
    """What a follower is sent of a state publication: ``content`` itself, or a copy without
    :data:`FOLLOWER_HIDDEN_KEYS` (empty when nothing else is left).

    >>> follower_view({"ks": 0.5, "mesh_upload": {"name": "a.stl", "content": b"..."}})
    {'ks': 0.5}
    """
    if not isinstance(content, dict) or not FOLLOWER_HIDDEN_KEYS & content.keys():
        return content
    return {k: v for k, v in content.items() if k not in FOLLOWER_HIDDEN_KEYS}


def changed_keys(rpc: Mapping[str, Any], limit: int = 200) -> list[str]:
    """The state keys a ``trame.state.update`` call names (at most ``limit``; odd entries skipped).

    >>> changed_keys({"args": [[{"key": "ks", "value": 1}, {"value": 2}, "junk"]]})
    ['ks']
    """
    args = rpc.get("args")
    changes: Iterable[Any] = args[0] if isinstance(args, list) and args and isinstance(args[0], list) else ()
    keys = [c["key"] for c in changes if isinstance(c, dict) and isinstance(c.get("key"), str)]
    return keys[:limit]
