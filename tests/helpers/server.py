"""``explorer serve`` in a subprocess, for the tests that talk to a server (raw clients or Chromium).

:class:`Server` starts ``python -m explorer serve --host 127.0.0.1 --port 0``, reads the teacher's
URL from the first line it prints (``http://HOST:PORT/?token=…``), waits until the page is served
and stops the server with SIGTERM (killing only that process if it does not stop).
:func:`start_server` starts one with extra options (e.g. ``--sessions``: its ``class_code``,
``student_url`` and ``seat_opener`` are the students' way in); the shared one is the
``explorer_server`` fixture of tests/conftest.py.  :func:`run_async` runs a coroutine on an event
loop of its own (Playwright's sync API may own the test thread's).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import http.cookiejar
import os
import re
import signal
import ssl
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from collections.abc import Sequence
from pathlib import Path

#: The browser: $EXPLORER_CHROMIUM, else Debian's chromium, else Playwright's own (``playwright install
#: chromium``, e.g. on macOS or Ubuntu, whose chromium is a snap).
CHROMIUM = os.environ.get("EXPLORER_CHROMIUM") or (
    "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
#: WebGL2 here is SwiftShader's, drawn on the CPU: ``--use-angle=swiftshader --enable-unsafe-swiftshader``
#: ask for it rather than leave it to Chromium's fallback for a machine without a GPU.  The page composes
#: on its 2D path there; tests/helpers/compose.py's AS_IF_GPU runs its WebGL2 path (static/tint_gl.js) on it.
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
#: The first line ``explorer serve`` prints: the teacher's URL (https: --certfile; a path: --base-url).
TEACHER_URL = re.compile(r"(https?://[\w.\-]+:(\d+)/(?:[a-z0-9._~-]+/)*)\?token=([A-Za-z0-9._~-]+)")
ROOT = Path(__file__).resolve().parents[2]
#: Sessions mode's second line: "students open URL with the class code CODE (or …)".
CLASS_CODE = re.compile(r"with the class code ([A-Za-z0-9._~-]+) ")
#: For a server with a test's self-signed certificate (``--certfile``): TLS without checking who it is.
UNVERIFIED = ssl._create_unverified_context()  # noqa: SLF001 - the standard library's own helper


class Server:
    """A running ``explorer serve`` process: its ``url`` (a follower's), ``teacher_url``, ``token``
    and its output so far.  It runs with ``EXPLORER_ONE_WRITER=1`` (:mod:`explorer.web.server.onewriter`):
    a test whose server logged page state written outside the bridge fails (tests/conftest.py's
    ``one_writer``)."""

    running: list[Server] = []

    def __init__(self, extra: Sequence[str] = (), timeout: float = 90.0,
                 explorer: Sequence[str] = (sys.executable, "-m", "explorer"), cwd: Path = ROOT) -> None:
        cmd = [*explorer, "serve", "--host", "127.0.0.1", "--port", "0", *extra]
        self.proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, bufsize=1,
                                     env={**os.environ, "PYTHONUNBUFFERED": "1", "EXPLORER_ONE_WRITER": "1"})
        Server.running.append(self)
        self.lines: list[str] = []
        found = threading.Event()
        self.url = self.token = self.teacher_url = self.first_line = ""

        def read() -> None:
            assert self.proc.stdout is not None
            for line in self.proc.stdout:
                self.lines.append(line)
                if len(self.lines) == 1:
                    self.first_line = line.rstrip("\n")
                match = TEACHER_URL.fullmatch(line.strip())
                if match and not found.is_set():
                    self.url, self.token = match[1], match[3]
                    self.teacher_url = f"{self.url}?token={self.token}"
                    found.set()

        threading.Thread(target=read, daemon=True).start()
        if not found.wait(timeout):
            self.stop()
            raise RuntimeError("explorer serve did not print its address:\n" + "".join(self.lines))
        deadline = time.monotonic() + timeout
        while True:
            try:
                with urllib.request.urlopen(self.url, timeout=5, context=UNVERIFIED) as response:
                    if response.status == 200:
                        break
            except urllib.error.HTTPError as exc:
                if exc.code == 401:             # sessions mode's page asking for the class code: served
                    break
                if time.monotonic() > deadline:
                    self.stop()
                    raise
                time.sleep(0.2)
            except OSError:
                if time.monotonic() > deadline:
                    self.stop()
                    raise
                time.sleep(0.2)

    @property
    def class_code(self) -> str:
        """Sessions mode: the class code the second line names (students need it for a seat)."""
        deadline = time.monotonic() + 30
        while not (found := [m for line in self.lines[1:3] if (m := CLASS_CODE.search(line))]):
            if time.monotonic() > deadline:
                raise AssertionError("no class code printed:\n" + "".join(self.lines))
            time.sleep(0.1)
        return found[0][1]

    @property
    def student_url(self) -> str:
        """Sessions mode: the students' address with the class code (what the teacher hands out)."""
        return f"{self.url}?class={self.class_code}"

    def seat_opener(self) -> urllib.request.OpenerDirector:
        """An HTTP client holding the class code's cookie, as a student's browser after the code."""
        opener = urllib.request.build_opener(urllib.request.HTTPCookieProcessor(http.cookiejar.CookieJar()),
                                             urllib.request.HTTPSHandler(context=UNVERIFIED))
        try:
            opener.open(self.student_url, timeout=30).close()
        except urllib.error.HTTPError as exc:      # the class is full: the cookie came before that
            if exc.code != 503:
                raise
        return opener

    def stop(self) -> int | None:
        """SIGTERM, then (only if needed) kill this process; returns its exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        return self.proc.returncode


def run_async(coro):  # noqa: ANN001, ANN201 - a coroutine and its result
    """Run ``coro`` on its own event loop, in a thread (Playwright's sync API may own this one's)."""
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, coro).result()


def start_server(*extra: str) -> Server:
    """Start ``explorer serve`` with extra command-line options (stop it with ``.stop()``)."""
    return Server(extra)
