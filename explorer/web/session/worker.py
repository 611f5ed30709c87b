"""Shading off the event loop, "latest wins": a fast slider drag never builds a backlog.

One background thread does all rendering (VTK's off-screen context stays on that thread).  Three
kinds of work reach it:

- :meth:`Worker.submit` — a frame request.  At most one waits: a newer request *replaces* the
  waiting one (it is counted in :attr:`Worker.dropped`), so when the current frame is done the
  thread goes straight to the newest values.
- :meth:`Worker.call` — a task that must run exactly once in order (load a mesh, compose a
  screenshot); it returns a :class:`concurrent.futures.Future`.  Tasks go before frame requests.
- :meth:`Worker.when_idle` — work that can wait until the user pauses (the insight cards): it
  runs once nothing else has arrived for its delay; a newer one replaces it.  While a slider is
  dragged it never runs, so it never makes a frame wait; it runs on this same thread because in
  a second thread its pure-Python work would hold the GIL against every numpy call of a frame.

Results are handed to ``on_result(job, result)`` / ``on_error(job, exception)`` on the worker
thread; the web app hops back to its event loop from there.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any, Generic, TypeVar

J = TypeVar("J")
R = TypeVar("R")


class Worker(Generic[J, R]):
    """Run ``work(job)`` on one background thread; a newer job replaces a waiting one.

    >>> import threading
    >>> done = []
    >>> w = Worker(lambda x: x * x, lambda job, result: done.append(result))
    >>> w.call(lambda: 7).result(timeout=5)
    7
    >>> w.submit(3); w.wait_idle(timeout=5)
    True
    >>> done
    [9]
    >>> w.close()
    """

    def __init__(self, work: Callable[[J], R], on_result: Callable[[J, R], None],
                 on_error: Callable[[J, BaseException], None] | None = None, *,
                 name: str = "explorer-render") -> None:
        self._work = work
        self._on_result = on_result
        self._on_error = on_error
        self._lock = threading.Condition()
        self._pending: tuple[J, float] | None = None   # the one waiting frame request, not before
        self._tasks: deque[tuple[Callable[[], Any], Future[Any]]] = deque()
        self._idle: tuple[Callable[[], Any], float] | None = None   # (work, delay in s)
        self._quiet_since = time.monotonic()    # when the last frame or task ended
        self._busy = False
        self._closed = False
        self.submitted = 0   #: frame requests received
        self.completed = 0   #: frame requests computed
        self.dropped = 0     #: frame requests replaced by a newer one before they started
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    # --- producer side (any thread) -------------------------------------------------------------

    def submit(self, job: J, delay: float = 0.0) -> None:
        """Ask for a frame, to start no sooner than ``delay`` seconds from now; replaces a request
        that has not started yet."""
        with self._lock:
            if self._closed:
                raise RuntimeError("the render worker is closed")
            if self._pending is not None:
                self.dropped += 1
            self._pending = (job, time.monotonic() + delay)
            self.submitted += 1
            self._lock.notify()

    def call(self, fn: Callable[[], R], /) -> Future[R]:
        """Run ``fn()`` once on the worker thread (before any waiting frame request)."""
        future: Future[R] = Future()
        with self._lock:
            if self._closed:
                raise RuntimeError("the render worker is closed")
            self._tasks.append((fn, future))
            self._lock.notify()
        return future

    def when_idle(self, fn: Callable[[], Any], delay: float) -> None:
        """Run ``fn()`` on the worker thread once no frame or task has run for ``delay`` seconds;
        replaces an idle job that has not started.  After :meth:`close` it is dropped (a frame
        finishing during shutdown may still ask).  An error in ``fn`` is logged."""
        with self._lock:
            if self._closed:
                return
            self._idle = (fn, delay)
            self._lock.notify()

    @property
    def busy(self) -> bool:
        """Whether something runs or waits (an idle job included)."""
        with self._lock:
            return self._has_work()

    def _has_work(self) -> bool:
        """(Lock held.) Something runs, or a frame, a task or an idle job waits."""
        return self._busy or self._pending is not None or bool(self._tasks) or self._idle is not None

    @property
    def pending(self) -> bool:
        """Whether a frame request or a task waits (the current one excluded)."""
        with self._lock:
            return self._pending is not None or bool(self._tasks)

    @property
    def frame_pending(self) -> bool:
        """Whether a frame request waits (tasks not counted)."""
        with self._lock:
            return self._pending is not None

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until nothing runs or waits, an idle job included (for tests and scripts);
        False on timeout."""
        with self._lock:
            return self._lock.wait_for(lambda: not self._has_work(), timeout)

    def close(self, timeout: float | None = 5.0) -> None:
        """Stop after the current job; waiting frame requests are dropped, tasks are cancelled."""
        with self._lock:
            self._closed = True
            self._pending = self._idle = None
            for _, future in self._tasks:
                future.cancel()
            self._tasks.clear()
            self._lock.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    # --- the worker thread ----------------------------------------------------------------------

    def _next(self) -> tuple[str, Any] | None:
        with self._lock:
            if self._busy:                      # a frame or task just ended
                self._quiet_since = time.monotonic()
            self._busy = False
            self._lock.notify_all()
            while not (self._closed or self._tasks):
                if self._pending is not None:           # a frame: as soon as it is due
                    left = self._pending[1] - time.monotonic()
                    if left <= 0:
                        break
                    self._lock.wait(left)
                    continue
                if self._idle is None:
                    self._lock.wait()
                    continue
                fn, delay = self._idle
                left = self._quiet_since + delay - time.monotonic()
                if left <= 0:                   # quiet long enough: the idle job's turn
                    self._idle = None
                    self._busy = True
                    return "idle", fn
                self._lock.wait(left)
            if self._closed:
                return None
            self._busy = True
            if self._tasks:
                return "task", self._tasks.popleft()
            job, self._pending = self._pending, None
            return "frame", job[0]  # type: ignore[index]

    def _loop(self) -> None:
        while (item := self._next()) is not None:
            kind, payload = item
            if kind == "idle":
                try:
                    payload()
                except Exception:  # noqa: BLE001 - a bug there must not stop the frames
                    logging.getLogger(__name__).exception("idle job failed")
                continue
            if kind == "task":
                fn, future = payload
                if future.set_running_or_notify_cancel():
                    try:
                        future.set_result(fn())
                    except BaseException as exc:  # noqa: BLE001 - handed to the caller
                        future.set_exception(exc)
                continue
            try:
                result = self._work(payload)
            except Exception as exc:  # noqa: BLE001 - reported, the thread keeps serving
                if self._on_error is not None:
                    self._on_error(payload, exc)
            else:
                self.completed += 1
                self._on_result(payload, result)
        with self._lock:
            self._busy = False
            self._lock.notify_all()
