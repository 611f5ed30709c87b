"""A class of simulated students on one machine: ``python -m explorer.benchmarks.classroom``.

    python -m explorer.benchmarks.classroom --sessions 8 --duration 60     # the README's figures
    python -m explorer.benchmarks.classroom --sessions 1 --duration 180    # one student, minutes of use

Starts ``explorer serve --sessions N`` (a subprocess, 127.0.0.1, a free port) and N simulated
students: each asks the class's server for its explorer as a page does (``POST /paraview/``, so
wslink's launcher starts that student's process), connects to it with the secret it got (raw
wslink, :mod:`explorer.benchmarks.wsclient`, no browser) and, for ``--duration`` seconds, moves a
control (k_s, k_d, h, a light's azimuth, or orbits the camera), waits until the views show the
new scene (a pushed frame whose ``shown_seq`` is new), then moves the next one.  Per student:
frames per second (closed loop: one change at a time) and the median / p95 of change → frame;
for the class, frames per second in total.  Each student's page measures its views as a laptop's
does (``view_fit``, ``--view`` device pixels a side; 468: a 1366×768 laptop without a lesson), so
the frames are rendered at the size a student's page shows.

Resident memory (``VmRSS`` from ``/proc``) of every student's process: idle (its first frames
shown, then 5 s without a message) and after the run, and the total of the server and all its
students.  Then the server is stopped (SIGTERM) and every process it started is checked to be
gone.  Never run as a test: timings on a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import asyncio
import signal
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import aiohttp
import numpy as np

from .ui_latency import start_server, stop_server
from .wsclient import Client, class_session, take_class_code

#: The changes a simulated student makes, in turn: each control alternates between two values,
#: neither the default one, so that every change is a new scene; the camera orbits on by 12°
#: (a new camera each time, as a student turning the object round: the renderer rasterizes again).
VALUES: dict[str, tuple[Any, Any]] = {"ks": (0.55, 0.35), "kd": (0.45, 0.65), "h": (35.0, 70.0),
                                      "l0_azimuth": (25.0, 65.0), "orbit": (12, 12)}
MOVES = tuple(VALUES)
#: Seconds to wait for the frame of one change before giving up on the run.
FRAME_TIMEOUT = 60.0
#: The class code the simulated students take before asking for a seat.
CLASS_CODE = "benchmark-class"


def rss_kib(pid: int, field: str = "VmRSS:") -> int:
    """Resident memory of ``pid`` in KiB (0 if it is gone); ``VmHWM:`` its peak."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(field):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def private_kib(pid: int, fields: tuple[str, ...] = ("Private_Clean:", "Private_Dirty:")) -> int:
    """Memory only ``pid`` uses (``Private_Clean`` + ``Private_Dirty`` of ``smaps_rollup``), KiB;
    ``("Pss:",)``: its proportional share (shared pages divided among the processes sharing them)."""
    try:
        lines = Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines()
    except OSError:
        return 0
    return sum(int(line.split()[1]) for line in lines if line.startswith(fields))


def children(pid: int) -> list[int]:
    """Living processes whose parent is ``pid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry.name))
    return out


class Student:
    """One simulated student: their own explorer, a closed loop of changes."""

    def __init__(self, index: int, view: int = 468) -> None:
        self.index, self.view = index, view
        self.client: Client | None = None
        self.pid = 0
        self.latencies: list[float] = []
        self.frames = 0
        self.rss_idle = self.rss_used = self.rss_peak = self.private = 0
        self.frames_per_s = 0.0
        self.last_shown: Any = None
        self.drawn = 0                                 #: the side of the last frame, pixels
        self._moved = dict.fromkeys(MOVES, 0)

    async def join(self, base: str, server_pid: int) -> None:
        """Ask for a seat as a page does, connect to the student's own process, say hello."""
        before = set(children(server_pid))
        origin = base.rstrip("/")
        session = class_session()
        await take_class_code(session, base, CLASS_CODE)
        async with session.post(f"{base}paraview/", json={}, headers={"Origin": origin},
                                timeout=aiohttp.ClientTimeout(total=300)) as r:
            answer = await r.json(content_type=None)
            if r.status != 200:
                raise RuntimeError(f"student {self.index}: {r.status} {answer}")
        url = answer["sessionURL"].lower().replace("use_hostname", urlsplit(base).hostname or "127.0.0.1")
        ws = await session.ws_connect(url, headers={"Origin": origin}, max_msg_size=0)
        self.client = Client(session, ws)
        await self.client.hello(answer["secret"])
        await self.client.update({"view_fit": [self.view, self.view]})   # what the page measured
        state = (await self.client.call("trame.state.get")).get("state", {})
        self.last_shown = state.get("shown_seq") or None     # the first frame may be there already
        self.pid = next(iter(set(children(server_pid)) - before), 0)

    async def settle(self, timeout: float = 300.0) -> None:
        """Until the first frame is shown."""
        deadline = time.monotonic() + timeout
        while not self.last_shown and not self.client.pushed("shown_seq"):
            if time.monotonic() > deadline:
                raise RuntimeError(f"student {self.index}: no frame in {timeout} s")
            await asyncio.sleep(0.05)
        self.last_shown = ([self.last_shown] + self.client.pushed("shown_seq"))[-1]

    async def change(self, step: int) -> None:
        """One change, and the wait for the frame of it."""
        client = self.client
        client.published.clear()              # the frames seen so far (images: do not keep them)
        move = MOVES[step % len(MOVES)]
        value = VALUES[move][self._moved[move] % 2]
        self._moved[move] += 1
        t0 = time.perf_counter()
        if move == "orbit":
            await client.trigger("orbit", value, 0)
        else:
            await client.update({move: value})
        while not any(s != self.last_shown for s in client.pushed("shown_seq")):
            if time.perf_counter() - t0 > FRAME_TIMEOUT:
                raise RuntimeError(f"student {self.index}: no frame of {move} = {value} in {FRAME_TIMEOUT} s")
            await asyncio.sleep(0.002)
        self.last_shown = next(s for s in client.pushed("shown_seq") if s != self.last_shown)
        self.latencies.append((time.perf_counter() - t0) * 1000)
        self.frames += 1
        self.drawn = (client.pushed("view_w") or [self.drawn])[-1]   # the side the frame has

    async def run(self, until: float) -> None:
        step = self.index          # students start on different controls
        while time.monotonic() < until:
            await self.change(step)
            step += 1


async def run_class(base: str, server_pid: int, n: int, duration: float,
                    view: int = 468) -> tuple[list[Student], float]:
    students = [Student(i, view) for i in range(n)]
    for s in students:                        # one after another, as a class logs in
        await s.join(base, server_pid)
    await asyncio.gather(*(s.settle() for s in students))
    await asyncio.sleep(5.0)                   # idle: first frames shown, no messages
    for s in students:
        s.rss_idle = rss_kib(s.pid)
        s.drawn = (s.client.pushed("view_w") or [0])[-1]    # the frames' side, once fitted
    t0 = time.monotonic()
    await asyncio.gather(*(s.run(t0 + duration) for s in students))
    elapsed = time.monotonic() - t0
    await asyncio.sleep(5.0)                   # after use: 5 s after the last change
    for s in students:
        s.rss_used, s.rss_peak, s.private = rss_kib(s.pid), rss_kib(s.pid, "VmHWM:"), private_kib(s.pid)
        s.frames_per_s = s.frames / elapsed
    return students, elapsed


def report(students: Sequence[Student], total_kib: int, pss_kib: int, left: list[int],
           duration: float, elapsed: float) -> dict[str, Any]:
    from .shade import machine

    side = max(s.drawn for s in students)
    print(f"Lighting Explorer, a class of {len(students)} simulated students for {duration:.0f} s: "
          f"{side}² views (as drawn), Phong | Blinn-Phong, per-pixel, sphere, 1 light; "
          "one change at a time each")
    print(f"{'student':>8} {'frames/s':>9} {'median ms':>10} {'p95 ms':>8} {'RSS idle':>9} {'RSS used':>9} "
          f"{'peak':>7} {'private':>8}")
    for s in students:
        lat = np.asarray(s.latencies)
        print(f"{s.index + 1:>8} {s.frames_per_s:>9.1f} {np.median(lat):>10.0f} "
              f"{np.percentile(lat, 95):>8.0f} {s.rss_idle / 1024:>7.0f}MB {s.rss_used / 1024:>7.0f}MB "
              f"{s.rss_peak / 1024:>5.0f}MB {s.private / 1024:>6.0f}MB")
    summary = {
        "students": len(students),
        "frames_per_s_total": sum(s.frames for s in students) / elapsed,
        "frames_per_s_median": statistics.median(s.frames_per_s for s in students),
        "p95_ms_median": statistics.median(float(np.percentile(s.latencies, 95)) for s in students),
        "latency_ms_median": statistics.median(float(np.median(s.latencies)) for s in students),
        "rss_idle_mb_median": statistics.median(s.rss_idle for s in students) / 1024,
        "rss_used_mb_median": statistics.median(s.rss_used for s in students) / 1024,
        "rss_peak_mb_median": statistics.median(s.rss_peak for s in students) / 1024,
        "private_mb_median": statistics.median(s.private for s in students) / 1024,
        "rss_total_mb": total_kib / 1024,
        "pss_total_mb": pss_kib / 1024,
        "processes_left": len(left),
    }
    print(f"the class: {summary['frames_per_s_total']:.0f} frames/s in total")
    print(f"medians over the students: {summary['frames_per_s_median']:.1f} frames/s, change → frame "
          f"median {summary['latency_ms_median']:.0f} ms, p95 {summary['p95_ms_median']:.0f} ms; "
          f"RSS per student idle {summary['rss_idle_mb_median']:.0f} MB, after use "
          f"{summary['rss_used_mb_median']:.0f} MB (peak {summary['rss_peak_mb_median']:.0f} MB), of which "
          f"private {summary['private_mb_median']:.0f} MB (the rest: library pages the students share)")
    print(f"the class's server and every student: RSS summed {summary['rss_total_mb']:.0f} MB, "
          f"PSS (shared pages counted once) {summary['pss_total_mb']:.0f} MB")
    print(f"processes left after the server stopped: {len(left)}" + (f" {left}" if left else ""))
    print(f"machine: {machine()}")
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.classroom", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sessions", type=int, default=8, help="simulated students (default 8)")
    parser.add_argument("--duration", type=float, default=60.0, help="seconds of slider moves (default 60)")
    parser.add_argument("--view", type=int, default=468,
                        help="device pixels a side each student's page measures (default 468)")
    args = parser.parse_args(argv)
    if not 1 <= args.sessions <= 64 or not 1 <= args.duration <= 3600 or not 64 <= args.view <= 2048:
        parser.error("--sessions in 1…64, --duration in 1…3600 s, --view in 64…2048 px")
    # a SIGTERM (a time limit) still stops the server and its students (the finally below)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    proc, url = start_server(["--sessions", str(args.sessions), "--idle-timeout", "3600",
                              "--class-code", CLASS_CODE])
    base = url.split("?", 1)[0]
    pids: list[int] = []
    try:
        students, elapsed = asyncio.run(run_class(base, proc.pid, args.sessions, args.duration, args.view))
        pids = children(proc.pid)
        total = rss_kib(proc.pid) + sum(rss_kib(p) for p in pids)
        pss = sum(private_kib(p, ("Pss:",)) for p in [proc.pid, *pids])
        asyncio.run(_close(students))
    finally:
        stop_server(proc)
    deadline = time.monotonic() + 15
    while any(rss_kib(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [p for p in pids if Path(f"/proc/{p}").exists() and rss_kib(p)]
    report(students, total, pss, left, args.duration, elapsed)
    return 0 if not left else 1


async def _close(students: Sequence[Student]) -> None:
    for s in students:
        if s.client is not None:
            await s.client.close()


if __name__ == "__main__":
    sys.exit(main())
