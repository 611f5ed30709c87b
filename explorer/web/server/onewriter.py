"""A developer's check that the bridge is the only writer of page state.

With ``EXPLORER_ONE_WRITER=1`` in the environment (the test suite sets it for every server it
starts) :class:`~explorer.web.server.app.App` guards its trame state: each write — ``state.x = v``,
``state["x"] = v``, ``state.update(…)``, ``state.setdefault(…)`` — looks at who made it. The first
caller outside trame and wslink must be the bridge (``explorer/web/server/app.py``) or code outside
the explorer (the page's own changes arrive through trame's protocol and the transport's guard, from
the event loop); any other module of the explorer writing page state is refused with
:class:`StateWriteError` and logged as ``page state written outside the bridge``, which the tests
look for in the server's output.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path
from typing import Any

log = logging.getLogger("explorer.web")

#: The explorer's package folder and the bridge's file.
PACKAGE = Path(__file__).resolve().parents[2]
BRIDGE = Path(__file__).with_name("app.py")
#: Packages whose frames are the plumbing between a writer and the state, not the writer.
PLUMBING = ("trame", "trame_server", "trame_client", "trame_vuetify", "wslink")
#: The transport's guard: the page's own changes reach trame through its handler.
TRANSPORT = Path(__file__).with_name("guard.py")
MARK = "page state written outside the bridge"


class StateWriteError(RuntimeError):
    """Page state was written by a module other than the bridge."""


def _plumbing(filename: str) -> bool:
    parts = Path(filename).parts
    return filename in (__file__, str(TRANSPORT)) or any(part in PLUMBING for part in parts[-4:-1])


def writer() -> str:
    """The file of the first caller outside trame, wslink, the transport's guard and this module —
    "" when the write came through the transport (wslink or the guard): the page's own change."""
    frame = sys._getframe(1)
    while frame is not None and _plumbing(frame.f_code.co_filename):
        name = frame.f_code.co_filename
        if name == str(TRANSPORT) or "wslink" in Path(name).parts:
            return ""
        frame = frame.f_back
    return "" if frame is None else frame.f_code.co_filename


def check(keys: Any) -> None:
    """Refuse the write of ``keys`` unless the bridge (or code outside the explorer) makes it;
    trame's own bookkeeping (``trame__*``: the page's scripts, template, title) is trame's."""
    keys = [k for k in keys if not str(k).startswith("trame__")]
    if not keys:
        return
    name = writer()
    path = Path(name).resolve() if name and not name.startswith("<") else None
    if path is None or path == BRIDGE or PACKAGE not in path.parents:
        return
    where = path.relative_to(PACKAGE.parent)
    log.error("%s: %s wrote %s", MARK, where, ", ".join(map(str, keys)))
    raise StateWriteError(f"{MARK}: {where} wrote {', '.join(map(str, keys))}; page state is written "
                          f"only by explorer/web/server/app.py (return updates to it instead)")


def guard_writes(state: Any) -> Any:
    """Make ``state`` (a trame ``State``) refuse writes from anywhere but the bridge; returns it."""
    base = type(state)

    class OneWriter(base):  # type: ignore[misc, valid-type]
        def __setitem__(self, key: str, value: Any) -> None:
            check([key])
            super().__setitem__(key, value)

        def setdefault(self, key: str, value: Any) -> Any:
            check([key])
            return super().setdefault(key, value)

        def update(self, *args: Any, **kwargs: Any) -> None:
            check([k for d in args if isinstance(d, dict) for k in d] + list(kwargs))
            super().update(*args, **kwargs)

    OneWriter.__name__ = OneWriter.__qualname__ = f"OneWriter{base.__name__}"
    object.__setattr__(state, "__class__", OneWriter)   # State.__setattr__ would keep it in __dict__
    return state
