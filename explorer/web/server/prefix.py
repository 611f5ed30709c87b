"""The path the explorer is served under: ``explorer serve --base-url /PATH/`` (Jupyter's name and meaning).

Behind a reverse proxy that keeps the path (configurable-http-proxy, nginx's ``proxy_pass`` without
a URI, Caddy's ``handle``), the explorer answers only under its base URL: the page, its assets, the
session manager (``BASE/paraview/``), ``BASE/explorer-role``, the launcher of sessions mode and the
websocket (``BASE/ws``).  Everything else gets a 404 (``BASE`` without its last ``/`` is sent to
``BASE``).

:func:`serve_under` does it with aiohttp's own means: when the server starts, the application
wslink made (with every route, middleware and start-up hook the explorer added to it) becomes a
sub-application of a new, empty one at the base URL — so its middlewares, the guard's included,
see only requests under it.  The handlers read the base URL back with :func:`base_of`.

trame's client lower-cases the websocket address it is given (``sessionURL``), so a base URL is
lower-case: segments of ``a-z 0-9 . _ ~ -``.

>>> check_base_url("class"), check_base_url("/course/2026/"), check_base_url("/")
('/class/', '/course/2026/', '/')
"""

from __future__ import annotations

import re
from typing import Any

from aiohttp import web

#: A base URL after normalisation: ``/``, or up to 16 segments of lower-case URL-safe characters.
BASE_URL_PATTERN = re.compile(r"/(?:[a-z0-9._~-]+/){0,16}")
#: Where the sub-application keeps its base URL (read by :func:`base_of`).
BASE_KEY = web.AppKey("explorer_base_url", str)


def check_base_url(text: Any) -> str:
    """``text`` as a base URL that starts and ends with ``/``, or a ``ValueError`` naming what is allowed.

    >>> check_base_url("/Class/")
    Traceback (most recent call last):
    ...
    ValueError: a base URL is / or /PATH/: up to 16 segments of lower-case letters, digits and . _ ~ - \
(trame's client lower-cases the websocket's address), got '/Class/'
    """
    wrong = ("a base URL is / or /PATH/: up to 16 segments of lower-case letters, digits and . _ ~ - "
             f"(trame's client lower-cases the websocket's address), got {text!r}")
    if not isinstance(text, str) or len(text) > 512:
        raise ValueError(wrong)
    base = "/" + text.strip("/") + "/" if text.strip("/") else "/"
    if not BASE_URL_PATTERN.fullmatch(base) or any(part in (".", "..") for part in base.split("/")):
        raise ValueError(wrong)
    return base


def base_of(request: web.Request) -> str:
    """The base URL of the application that answers ``request`` (``/`` without ``--base-url``)."""
    return request.app.get(BASE_KEY, "/")


def local_path(request: web.Request) -> str:
    """``request``'s path below its base URL, starting with ``/`` (``/class/paraview/`` → ``/paraview/``)."""
    base = base_of(request)
    return "/" + request.path[len(base):] if request.path.startswith(base) else request.path


def is_https(request: web.Request) -> bool:
    """Whether the browser reached the page over HTTPS: this server's own TLS, or a proxy's
    ``X-Forwarded-Proto: https`` (the first value, as a chain of proxies lists them).  It only
    decides the teacher cookie's ``Secure`` flag and the websocket's scheme for that same page.

    >>> from aiohttp.test_utils import make_mocked_request
    >>> is_https(make_mocked_request("GET", "/", headers={"X-Forwarded-Proto": "https, http"}))
    True
    """
    proto = request.headers.get("X-Forwarded-Proto", "").split(",", 1)[0].strip().lower()
    return request.secure or proto == "https"


def serve_under(ws_server: Any, base_url: str) -> None:
    """Serve wslink's aiohttp application under ``base_url`` once it starts (trame's ``on_server_bind``;
    nothing changes for ``/``)."""
    if base_url == "/":
        return
    start = ws_server.start

    async def start_under_base(*args: Any, **kwargs: Any) -> Any:
        _nest(ws_server, base_url)
        return await start(*args, **kwargs)

    ws_server.start = start_under_base


def _nest(ws_server: Any, base_url: str) -> None:
    """Make wslink's application (its static routes included, which it adds only at start) a
    sub-application at ``base_url`` of an empty one with the same server settings."""
    inner: web.Application = ws_server.app
    inner.add_routes(ws_server._default_routes)         # noqa: SLF001 - the page's files and "/"
    ws_server._default_routes = []                      # noqa: SLF001
    inner[BASE_KEY] = base_url
    # the Server is made with the outer application's handler_args (explorer.web.server.httpguard's
    # header deadline) and its requests' body limit
    outer = web.Application(handler_args=inner._handler_args,        # noqa: SLF001
                            client_max_size=inner._client_max_size)  # noqa: SLF001
    bare = base_url.rstrip("/")

    async def to_base(request: web.Request) -> web.StreamResponse:
        raise web.HTTPFound(base_url + (f"?{request.query_string}" if request.query_string else ""))

    outer.router.add_get(bare, to_base)
    outer.add_subapp(bare, inner)
    ws_server.set_app(outer)
