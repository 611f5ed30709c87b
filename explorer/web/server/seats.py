"""The teacher's list of the class (sessions mode): each seat's lesson, step, tasks done, idle time.

Every student's explorer writes its seat's status into the class's private folder every
:data:`STATUS_EVERY` seconds (``seat-<port>.json``, atomically:
:class:`~explorer.web.server.classroom.ClassDir`); the class's server reads them and shows one row
per seat on the teacher's page, where a scene can be sent to one seat (``sent-<port>.json``,
numbered like the class's ``sent.json``: the student's explorer loads whichever is newer).  A
status older than :data:`STALE` seconds belongs to an explorer that has ended; it is not shown.
The files come from our own processes, but they cross a process boundary: every field is checked
and bounded before it reaches the page.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

#: Seconds between two statuses of a seat.
STATUS_EVERY = 2.0
#: Seconds after which a seat's status is an ended explorer's.
STALE = 10.0
#: Largest status file (a status is ~200 characters).
MAX_STATUS_CHARS = 2000


def status_name(port: int) -> str:
    return f"seat-{int(port)}.json"


def sent_name(port: int) -> str:
    return f"sent-{int(port)}.json"


def seat_status(lesson: Any, idle: float, on_step_since: float, now: float | None = None) -> str:
    """A seat's status from its page's ``lesson`` state: ``{"at", "lesson", "step", "steps",
    "done", "tasks", "idle", "on_step"}`` as JSON (seconds; step counted from 1; no lesson: "").

    >>> text = seat_status({"lesson_title": "Lambert", "step_index": 1, "step_count": 4,
    ...                     "tasks": [{"state": "done"}, {"state": "open"}]}, 12.5, 100.0, now=160.0)
    >>> {k: v for k, v in json.loads(text).items() if k != "at"}
    {'lesson': 'Lambert', 'step': 2, 'steps': 4, 'tasks': 2, 'done': 1, 'idle': 12.5, 'on_step': 60.0}
    """
    now = time.time() if now is None else now
    lesson = lesson if isinstance(lesson, Mapping) and lesson.get("lesson_title") else {}
    tasks = [t for t in lesson.get("tasks") or [] if isinstance(t, Mapping)]
    return json.dumps({"at": now, "lesson": str(lesson.get("lesson_title") or ""),
                       "step": int(lesson.get("step_index") or 0) + 1 if lesson else 0,
                       "steps": int(lesson.get("step_count") or 0), "tasks": len(tasks),
                       "done": sum(t.get("state") == "done" for t in tasks),
                       "idle": round(max(0.0, idle), 1), "on_step": round(max(0.0, now - on_step_since), 1)})


class SeatReport:
    """A student's explorer's side: its seat's status, written every :data:`STATUS_EVERY` seconds
    with how long the page has been on its lesson step."""

    def __init__(self, write: Any, port: Any) -> None:
        self._write, self._port = write, port          # port(): this explorer's, once it serves
        self._step: Any = None
        self._since = self._written = 0.0

    def tick(self, lesson: Any, idle: float, now: float | None = None) -> None:
        """Once a second: note a new step; write the status when it is due (``write(name, text)``)."""
        now = time.time() if now is None else now
        step = (lesson.get("lesson_id"), lesson.get("step_index")) if isinstance(lesson, Mapping) else None
        if step != self._step:
            self._step, self._since = step, now
        if now - self._written >= STATUS_EVERY:
            self._written = now
            self._write(status_name(self._port()), seat_status(lesson, idle, self._since, now))


def _count(value: Any, top: int = 10_000) -> int:
    return value if isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= top else 0


def _seconds(value: Any) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    return min(max(float(value), 0.0), 1e7) if ok else 0.0


def duration(seconds: float) -> str:
    """``42 s``, ``3 min``, ``2 h 05``.

    >>> duration(42.4), duration(185), duration(7500)
    ('42 s', '3 min', '2 h 05')
    """
    s = int(seconds)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min"
    return f"{s // 3600} h {s % 3600 // 60:02d}"


def seat_row(seat: int, port: int, text: str, now: float) -> dict[str, Any] | None:
    """The page's row of seat number ``seat`` from its status ``text`` (None: unreadable or stale).

    >>> row = seat_row(3, 9003, seat_status({}, 75, 0.0, now=100.0), now=101.0)
    >>> row["seat"], row["lesson"], row["step"], row["tasks"], row["idle"]
    (3, '', '—', '—', '1 min')
    """
    try:
        data = json.loads(text)
    except ValueError:
        return None
    at = data.get("at") if isinstance(data, dict) else None
    if not isinstance(at, (int, float)) or isinstance(at, bool) or not abs(now - at) <= STALE:
        return None                       # not a status, or an ended explorer's (NaN: neither)
    lesson = str(data.get("lesson") or "")[:120]
    step, steps = _count(data.get("step")), _count(data.get("steps"))
    tasks = _count(data.get("tasks"))
    done = min(_count(data.get("done")), tasks)
    idle, on_step = _seconds(data.get("idle")), _seconds(data.get("on_step"))
    return {"seat": seat, "port": port, "lesson": lesson, "step": f"{step} of {steps}" if lesson else "—",
            "tasks": f"{done} of {tasks}" if tasks else "—", "all_done": bool(tasks) and done == tasks,
            "idle": duration(idle), "on_step": duration(on_step) if lesson else "—",
            "quiet": idle >= 120}


def read_seats(read: Any, ports: Sequence[int], now: float | None = None) -> list[dict[str, Any]]:
    """The rows of every seat with a fresh status, in seat order; ``read(name)`` is the class
    folder's bounded read (an unreadable or too long file is skipped)."""
    now = time.time() if now is None else now
    rows = []
    for seat, port in enumerate(ports, start=1):
        try:
            text = read(status_name(port), MAX_STATUS_CHARS)
        except (ValueError, OSError):
            continue
        row = None if text is None else seat_row(seat, port, text, now)
        if row is not None:
            rows.append(row)
    return rows


def seat_port(value: Any, ports: Sequence[int]) -> int:
    """A seat's port from the page (a ``ValueError`` unless it is one of the class's ports)."""
    if isinstance(value, bool) or not isinstance(value, int) or value not in ports:
        raise ValueError(f"no seat on port {str(value)[:20]!r}: a seat is one of the class's ports "
                         f"{ports[0]}…{ports[-1]}")
    return value
