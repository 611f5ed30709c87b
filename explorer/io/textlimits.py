"""Is this text small and flat enough to hand to a parser?  Linear checks run before tomllib/json.

:mod:`tomllib` takes time and memory quadratic in the number of parts of one dotted key
(``a.a.a…``: 10 000 parts take 2 s and 400 MB, 50 000 parts -- a 100 kB file -- run out of
memory), and both tomllib and :mod:`json` recurse once per level of nested arrays and tables
(``[[[[…`` ends in a RecursionError).  A scene, a lesson's front matter or a PNG's render
options need very little of either, so :func:`check_toml` and :func:`check_json` refuse text
that is too long, has a key of too many parts or nests too deeply *before* a parser sees it.
They take time linear in the length of the text: a few passes of :mod:`re` and ``str`` methods,
no per-character Python loop.

What is counted -- outside strings and comments, so ``# a.b.c.d.e.f.g.h.i`` or
``name = "[[[x.y.z]]]"`` count nothing:

- **key parts** (TOML): the dot-separated parts of a key or table header.  ``material.ks`` has
  2, ``[[lights]]`` 1, ``[[steps.tasks]]`` 2; a scene needs at most 3.  Counted as the dots
  between two of ``= , [ ] { }`` or a line end, so a float (``0.5``: 2 parts) counts too --
  harmless, no TOML value has more than one dot.  Allowed: :data:`MAX_KEY_PARTS` (8).
- **nesting**: how many ``[`` / ``{`` are open at once.  ``color = [1, 0, 0]`` is 1, a
  ``[[lights]]`` header 2, a lesson's ``changes = {lights = {"0" = {position = [0, 3, 3]}}}`` 4.
  Allowed: :data:`MAX_NESTING` (8).

>>> check_toml('[material]\\nks = 0.5   # a.b.c.d.e.f.g.h.i\\n', "ok.toml")
>>> try:
...     check_toml("a" + ".a" * 29_999 + " = 1", "scene.toml")
... except TextLimitError as exc:
...     print(exc)
scene.toml: a key 30000 levels deep (a.a.a…); a scene file allows at most 8
"""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np

#: Most dot-separated parts of one TOML key or table header (scenes and lessons need 2 or 3:
#: ``material.ks``, ``[[steps.tasks]]``, ``solution.material.ks``).
MAX_KEY_PARTS = 8
#: Most arrays / inline tables open at once (a scene needs 2, a lesson's front matter 4).
MAX_NESTING = 8

# Strings and comments, as tomllib reads them: a multi-line string ends at the first unescaped
# triple quote (plus up to two more quotes, part of the string); a one-line string that is not
# closed on its line ends there (tomllib stops with an error at that point anyway).
_TOML_SKIP = re.compile(r'''
      """ (?: [^"\\]++ | \\. | "(?!"") )*+ (?: "{3,5} )?    # multi-line basic string
    | \'\'\' (?: [^']++ | '(?!'') )*+ (?: '{3,5} )?          # multi-line literal string
    | " (?: [^"\\\n]++ | \\[^\n] )*+ "?                      # basic string
    | ' [^'\n]*+ '?                                          # literal string
    | \# [^\n]*+                                             # comment
''', re.VERBOSE | re.DOTALL)
_JSON_SKIP = re.compile(r'" (?: [^"\\]++ | \\. )*+ "?', re.VERBOSE | re.DOTALL)
_BREAKS = "=,[]{}\n"                      # what ends a key (or a value) in TOML
_BREAK = re.compile(r"[=,\[\]{}\n]")
_NOT_BRACKET = re.compile(r"[^\[\]{}]++")
_STEPS = np.zeros(256, np.int8)
_STEPS[[ord("["), ord("{")]], _STEPS[[ord("]"), ord("}")]] = 1, -1


class TextLimitError(ValueError):
    """Text refused before parsing: ``source`` names it, ``reason`` says what was found and what
    is allowed (``"a key 30000 levels deep (a.a.a…); a scene file allows at most 8"``)."""

    def __init__(self, source: str, reason: str) -> None:
        self.source, self.reason = source, reason
        super().__init__(f"{source}: {reason}")


def check_toml(text: str, source: str, *, what: str = "a scene file", max_chars: int | None = None,
               max_key_parts: int = MAX_KEY_PARTS, max_nesting: int = MAX_NESTING) -> None:
    """Raise :class:`TextLimitError` unless ``text`` is short and flat enough for :mod:`tomllib`.

    ``what`` names the kind of text in the message ("a scene file allows at most 8").

    >>> check_toml('name = "[[[[[[[[[[x]]]]]]]]]]"\\n[[lights]]\\ncolor = [1, 0, 0]', "s.toml")
    >>> check_toml("a = " + "[" * 9, "s")
    Traceback (most recent call last):
    ...
    explorer.io.textlimits.TextLimitError: s: arrays or tables nested 9 deep; a scene file allows at most 8
    """
    _check_str(text, source)
    check_size(text, source, max_chars, what)
    code = _TOML_SKIP.sub('"…"', text)
    deep = deep_key(code, max_key_parts)
    if deep is not None:
        parts, sample = deep
        raise TextLimitError(source, f"a key {parts} levels deep ({sample}); {what} allows at most "
                                     f"{max_key_parts}")
    _check_nesting(code, source, what, max_nesting)


def check_json(text: str, source: str, *, what: str = "this text", max_chars: int | None = None,
               max_nesting: int = MAX_NESTING) -> None:
    """Raise :class:`TextLimitError` unless ``text`` is short and flat enough for :mod:`json`.

    >>> check_json('{"name": "[[[[[[[[[["}', "options", max_nesting=1)
    >>> try:
    ...     check_json("[" * 100_000, "options", what="a render options chunk", max_nesting=1)
    ... except TextLimitError as exc:
    ...     print(exc.reason)
    arrays or objects nested 100000 deep; a render options chunk allows at most 1
    """
    _check_str(text, source)
    check_size(text, source, max_chars, what)
    _check_nesting(_JSON_SKIP.sub('"…"', text), source, what, max_nesting, kinds="arrays or objects")


def check_size(text: str | bytes, source: str, max_chars: int | None, what: str = "this text") -> None:
    """Raise :class:`TextLimitError` if ``text`` is longer than ``max_chars`` (None: no limit).

    >>> check_size("x" * 11, "note.txt", 10, "a note")
    Traceback (most recent call last):
    ...
    explorer.io.textlimits.TextLimitError: note.txt: 11 characters long; a note allows at most 10
    """
    if not isinstance(text, (str, bytes)):
        raise TextLimitError(source, f"expected text or bytes, got {type(text).__name__}")
    if max_chars is not None and len(text) > max_chars:
        unit = "characters" if isinstance(text, str) else "bytes"
        raise TextLimitError(source, f"{len(text)} {unit} long; {what} allows at most {max_chars}")


def _check_str(text: object, source: str) -> None:
    if not isinstance(text, str):
        raise TextLimitError(source, f"expected text (str), got {type(text).__name__}")


def deep_key(code: str, max_parts: int) -> tuple[int, str] | None:
    """(parts, the key's start) of the first key in ``code`` with more than ``max_parts`` parts.

    ``code`` is TOML with its strings and comments blanked (as :func:`check_toml` does first).

    >>> deep_key("[lights]\\nmaterial.ks = 0.5\\na.b.c.d = 1", 3)
    (4, 'a.b.c…')
    >>> deep_key("a.b.c = 1", 3) is None
    True
    """
    m = _deep_pattern(max_parts).search(code)
    if m is None:
        return None
    start = max(code.rfind(c, 0, m.start()) for c in _BREAKS) + 1
    end = _BREAK.search(code, m.start())
    key = code[start:end.start() if end else len(code)].strip()
    sample = ".".join(part.strip()[:20] for part in key.split(".", 3)[:3]) + "…"
    return key.count(".") + 1, sample


@lru_cache(maxsize=8)
def _deep_pattern(max_parts: int) -> re.Pattern[str]:
    """``max_parts`` dots with no break between them: a key of ``max_parts + 1`` parts or more.

    Possessive, so each character is looked at by at most ``max_parts`` attempts: linear time.
    """
    return re.compile(r"\.(?:[^.=,\[\]{}\n]*+\.)" + f"{{{max_parts - 1}}}")


def nesting_depth(code: str) -> int:
    """The most ``[`` / ``{`` open at once in ``code`` (strings already blanked); a closing
    bracket with nothing open is ignored.

    >>> nesting_depth("a = [[1, 2], {b = [3]}]"), nesting_depth("]]] [[")
    (3, 2)
    """
    brackets = np.frombuffer(_NOT_BRACKET.sub("", code).encode("ascii"), np.uint8)
    if not brackets.size:
        return 0
    walk = np.cumsum(_STEPS[brackets], dtype=np.int64)     # +1 per opening, -1 per closing bracket
    # a closing bracket with nothing open stays at 0: the walk minus its lowest point so far
    lows = np.minimum.accumulate(np.minimum(walk, 0))
    return int((walk - lows).max())


def _check_nesting(code: str, source: str, what: str, max_nesting: int,
                   kinds: str = "arrays or tables") -> None:
    depth = nesting_depth(code)
    if depth > max_nesting:
        raise TextLimitError(source, f"{kinds} nested {depth} deep; {what} allows at most {max_nesting}")


