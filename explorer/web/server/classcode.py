"""The class code of sessions mode: a seat only for a page that knows it.

``explorer serve --sessions N --class-code WORD`` (or a code made at start and printed): the
class's page, opened without the code, is a small form asking for it.  The right code —
``BASE/?class=CODE``, from the form or the printed address — gets an HttpOnly cookie proving it
(an HMAC of the code, never the code itself) and comes back to the same address without it;
only a request with that cookie is given a seat by the launcher (``POST BASE/paraview/``).  A
wrong code gets a page saying so and starts nothing.  Wrong guesses are rate-limited per client
address (:data:`GUESS_BURST`, then :data:`GUESSES_PER_MINUTE`): past it every guess from there
is answered "wait" unchecked.  The teacher's token is separate: the teacher's page never needs
the code, and the code never opens the teacher's explorer.

The cookie is ``SameSite=Lax`` (the teacher's is Strict): a student who follows a link with the
code from a course page (another site) still gets their seat; the launcher refuses other
origins itself.

>>> code = ClassCode("phong-1975")
>>> code.is_code("PHONG-1975"), code.is_code("blinn"), code.is_cookie(code.cookie_value())
(True, False, True)
"""

from __future__ import annotations

import hashlib
import hmac
import html
import re
import secrets
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlencode

from aiohttp import web

from .prefix import base_of, is_https

#: What a class code may be: 4–64 URL-safe characters (it travels in ``?class=``); compared
#: without regard to case, as a class types it from the projector.
CODE_PATTERN = re.compile(r"[A-Za-z0-9._~-]{4,64}")
#: The letters of a generated code: lower case and digits without look-alikes (0/o, 1/l/i).
CODE_ALPHABET = "abcdefghjkmnpqrstuvwxyz23456789"
#: Wrong guesses one address may make at once, and per minute after that.
GUESS_BURST, GUESSES_PER_MINUTE = 10, 10
#: Addresses whose wrong guesses are remembered (the oldest is forgotten first).
MAX_ADDRESSES = 10_000
QUERY_KEY = "class"
#: The address's other parameters the code's form carries on (a share link's ``scene``), and
#: their largest value (a scene link is far shorter).
MAX_KEPT, MAX_KEPT_CHARS = 4, 70_000
_COOKIE_LABEL = b"lighting-explorer-class"

PAGE = """<!doctype html><html lang="en"><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1"><title>Lighting Explorer: {title}</title>
<body style="font: 18px sans-serif; margin: 3em; max-width: 40em"><h1>{title}</h1><p>{text}</p>
<form method="get" action="./">{keep}<label>Class code <input name="class" autocomplete="off" autofocus
 required minlength="4" maxlength="64" style="font: inherit"></label>
<button type="submit" style="font: inherit">Join the class</button></form></body>"""
ASK = ("Ask for the class code", "This class's explorer gives a seat to students who know its code: the "
       "teacher shows it (it is in the address the teacher gives out, too).")
WRONG = ("This class code is not right", "No explorer was started. Check the code with the teacher "
         "and try again.")
WAIT = ("Too many wrong class codes", "This address has tried too many wrong codes: wait a minute, "
        "then try again. No explorer was started.")
NO_CODE = "no class code: open the class's address with its code (the teacher has it)"


def check_class_code(code: Any) -> str:
    """``code`` if it can be a class code (4–64 URL-safe characters), else a clear ``ValueError``.

    >>> check_class_code("abc")
    Traceback (most recent call last):
    ...
    ValueError: a class code must be 4 to 64 characters of A-Z a-z 0-9 . _ ~ -, got 3 characters
    """
    if not isinstance(code, str) or not CODE_PATTERN.fullmatch(code):
        got = f"{len(code)} characters" if isinstance(code, str) else type(code).__name__
        raise ValueError(f"a class code must be 4 to 64 characters of A-Z a-z 0-9 . _ ~ -, got {got}")
    return code


def new_class_code() -> str:
    """A code to read out and type: two groups of four (31⁸ ≈ 8.5·10¹¹ codes), e.g. ``k7mq-2xpa``."""
    letters = "".join(secrets.choice(CODE_ALPHABET) for _ in range(8))
    return f"{letters[:4]}-{letters[4:]}"


@dataclass
class Guesses:
    """Wrong guesses per client address: a token bucket each (:data:`GUESS_BURST` at once, then
    :data:`GUESSES_PER_MINUTE`), for at most :data:`MAX_ADDRESSES` addresses."""

    burst: float = GUESS_BURST
    per_second: float = GUESSES_PER_MINUTE / 60
    buckets: OrderedDict[str, tuple[float, float]] = field(default_factory=OrderedDict)

    def _level(self, address: str, now: float) -> float:
        level, stamp = self.buckets.get(address, (self.burst, now))
        return min(self.burst, level + (now - stamp) * self.per_second)

    def may_guess(self, address: str) -> bool:
        return self._level(address, time.monotonic()) >= 1.0

    def wrong(self, address: str) -> None:
        now = time.monotonic()
        self.buckets[address] = (self._level(address, now) - 1.0, now)
        self.buckets.move_to_end(address)
        while len(self.buckets) > MAX_ADDRESSES:
            self.buckets.popitem(last=False)


class ClassCode:
    """The code, its cookie, and the answers to a student's page request (module docstring)."""

    def __init__(self, code: str, get_port: Callable[[], int] = lambda: 0) -> None:
        self.code = check_class_code(code)
        self._get_port = get_port                 # the class server's (one cookie per port)
        self.guesses = Guesses()

    def is_code(self, value: Any) -> bool:
        return isinstance(value, str) and hmac.compare_digest(value.lower().encode(),
                                                              self.code.lower().encode())

    def cookie_value(self) -> str:
        return hmac.new(self.code.lower().encode(), _COOKIE_LABEL, hashlib.sha256).hexdigest()

    def is_cookie(self, value: Any) -> bool:
        return isinstance(value, str) and hmac.compare_digest(value.encode(), self.cookie_value().encode())

    @property
    def cookie_name(self) -> str:
        return f"explorer-class-{int(self._get_port())}"

    def admitted(self, request: web.Request) -> bool:
        """Whether ``request`` carries the cookie of the right code."""
        return self.is_cookie(request.cookies.get(self.cookie_name))

    def gate(self, request: web.Request) -> web.StreamResponse | None:
        """For a student's request of the page: None to serve it (the cookie is there), else the
        form, the wrong-code or wait page, or the right code's cookie and the address without it."""
        given = request.query.get(QUERY_KEY)
        if given is None:       # the form keeps the rest of the address (a share link's ?scene=…)
            return None if self.admitted(request) else _page(ASK, 401, keep=list(request.query.items()))
        address = request.remote or "?"
        if not self.guesses.may_guess(address):
            return _page(WAIT, 429, {"Retry-After": "60"})
        if not self.is_code(given):
            self.guesses.wrong(address)
            return _page(WRONG, 403, keep=[(k, v) for k, v in request.query.items() if k != QUERY_KEY])
        rest = [(k, v) for k, v in request.query.items() if k != QUERY_KEY]
        location = (request.path.rsplit("/", 1)[-1] or "./") + ("?" + urlencode(rest) if rest else "")
        response = web.HTTPFound(location)
        response.set_cookie(self.cookie_name, self.cookie_value(), path=base_of(request), httponly=True,
                            samesite="Lax", secure=is_https(request))
        response.headers["Cache-Control"] = "no-store"
        return response


def _page(words: tuple[str, str], status: int, headers: dict[str, str] | None = None,
          keep: list[tuple[str, str]] = ()) -> web.Response:
    """One of the class code's pages; ``keep``: the address's other parameters, carried by the form
    as hidden fields (at most :data:`MAX_KEPT`, each at most :data:`MAX_KEPT_CHARS`)."""
    title, text = (html.escape(w) for w in words)
    fields = "".join(f'<input type="hidden" name="{html.escape(k)}" value="{html.escape(v)}">'
                     for k, v in keep[:MAX_KEPT] if len(k) <= 40 and len(v) <= MAX_KEPT_CHARS)
    return web.Response(status=status, text=PAGE.format(title=title, text=text, keep=fields),
                        content_type="text/html",
                        headers={"Cache-Control": "no-store", **(headers or {})})
