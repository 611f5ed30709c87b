"""A student's process, as a process: its output capped, its end with its parent's, its memory.

Nothing here knows the explorer: :mod:`explorer.web.server.student` calls these at its start
(:func:`cap_output`, :func:`die_with_parent`, :func:`few_arenas`) and between frames
(:func:`give_back`).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import signal
import sys
import threading
from typing import Any

_PR_SET_PDEATHSIG = 1
#: glibc's mallopt parameter M_ARENA_MAX (malloc.h): a student's process uses two malloc arenas
#: (not 8 per core), so that fewer freed pages stay behind in per-thread arenas.
_M_ARENA_MAX = -8
#: Bytes of output a student's process writes into its log in the class's folder; then it stops.
MAX_LOG_BYTES = 2**20


def cap_output(limit: int = MAX_LOG_BYTES) -> None:
    """Send this process's stdout and stderr (file descriptors 1 and 2, so C libraries' writes
    too) through a pipe that copies at most ``limit`` bytes into the log file they were, then one
    line saying that the rest is dropped.  Whatever a page makes the process print, the class's
    disk holds at most ``limit`` per student."""
    log_fd = os.dup(1)
    read_end, write_end = os.pipe()
    os.dup2(write_end, 1)
    os.dup2(write_end, 2)
    os.close(write_end)

    def copy() -> None:
        written = 0
        while chunk := os.read(read_end, 65536):
            if written < limit:
                part = chunk[: limit - written]
                os.write(log_fd, part)
                written += len(part)
                if written >= limit:
                    os.write(log_fd, f"\n[this log reached its cap of {limit} bytes: the rest of this "
                                     "student's output is dropped]\n".encode())

    thread = threading.Thread(target=copy, daemon=True, name="explorer-log-cap")
    thread.start()

    def flush_at_exit() -> None:        # the last lines (a traceback) reach the log before the end
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
        for fd in (1, 2):
            with contextlib.suppress(OSError):
                os.close(fd)
        thread.join(1.0)

    atexit.register(flush_at_exit)


def die_with_parent() -> None:
    """Ask the kernel for SIGTERM when the class's server ends, even by SIGKILL (Linux only)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)


def _libc() -> Any:
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    try:
        return ctypes.CDLL(None)
    except OSError:
        return None


def few_arenas() -> None:
    """Two malloc arenas for this process (glibc; before its threads start)."""
    libc = _libc()
    with contextlib.suppress(AttributeError):
        if libc is not None:
            libc.mallopt(_M_ARENA_MAX, 2)


def give_back() -> None:
    """Return the heap's free pages to the system (glibc's ``malloc_trim``; elsewhere nothing)."""
    libc = _libc()
    with contextlib.suppress(AttributeError):
        if libc is not None:
            libc.malloc_trim(0)
