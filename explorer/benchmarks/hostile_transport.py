"""Hostile connections against a real server: ``python -m explorer.benchmarks.hostile_transport``.

Starts ``explorer serve`` on a loopback port — alone (``single``), and with ``--sessions 2`` (the
class's server, ``class``, and one student's own explorer, ``student``) — and runs, one case at
a time, while the teacher (or the student, on their own port) keeps orbiting the camera and a
follower keeps reading frames:

- ``slow readers``: 3 followers say hello with 4 kB receive buffers and never read again;
- ``never hello``: 120 websockets (19 in sessions mode) that never say hello, reopened when closed;
- ``pre-hello calls``: 10 sockets that send calls before hello as fast as they can, never reading;
- ``half-open HTTP``: 1,100 connections that send half a request header, with the server's
  soft limit of open files at 1,024 (it raises it to the hard limit);
- ``text frames``: 10 text frames of 4 MiB before hello;
- ``upload fill``: the page uploads 8 meshes of ~19 MiB: on the single and the class server the
  teacher's own page (its calls then wait for its own uploads: reported, not counted as an
  attack), on the student's port the student (the latency then is the class teacher's).

Per case it prints the worst latency of the teacher's calls, whether a new teacher page (a new
connection with the token) connects while the attack goes on, the frames a reading follower got,
the growth of the server's log and the disk its uploads use.  Every socket goes to 127.0.0.1;
every loop is bounded in count and time.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import glob
import os
import re
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlsplit

import aiohttp

from .rawsocket import TEXT, RawSocket
from .ui_latency import stop_server
from .wsclient import Client, class_session, take_class_code

HOST = "127.0.0.1"
#: The class code of the ``class`` server (students take it before asking for a seat).
CLASS_CODE = "hostile-transport"
#: The attacker's address: another loopback address, as a student's laptop is another machine (the
#: bounds per address then show; the teacher and the reading follower stay on 127.0.0.1).
ATTACKER = "127.0.0.2"
CASES = ("slow readers", "never hello", "pre-hello calls", "half-open HTTP", "text frames", "upload fill")


# --- the server -------------------------------------------------------------------------------------

@dataclass
class Served:
    """A running ``explorer serve``: its process, addresses and how much it has logged."""

    proc: subprocess.Popen[bytes]
    base: str
    token: str
    started: float
    logged: list[int] = field(default_factory=lambda: [0])

    @property
    def port(self) -> int:
        return int(urlsplit(self.base).port or 0)


def start(extra: list[str]) -> Served:
    def low_files() -> None:                  # a desktop's default soft limit; the hard one stays
        soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        resource.setrlimit(resource.RLIMIT_NOFILE, (min(1024, hard), hard))

    command = [sys.executable, "-m", "explorer", "serve", "--host", HOST, "--port", "0", *extra]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, preexec_fn=low_files,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    found: list[str] = []
    ready = threading.Event()
    served = Served(proc, "", "", time.time())

    def read() -> None:
        assert proc.stdout is not None
        while chunk := proc.stdout.read1(65536):
            served.logged[0] += len(chunk)
            match = re.search(rb"(http://127\.0\.0\.1:\d+/)\?token=([A-Za-z0-9._~-]+)", chunk)
            if match and not found:
                found.append(match[0].decode())
                served.base, served.token = match[1].decode(), match[2].decode()
                ready.set()

    threading.Thread(target=read, daemon=True).start()
    if not ready.wait(180):
        stop(served)
        raise RuntimeError("explorer serve did not print its address")
    return served


def stop(served: Served) -> None:
    stop_server(served.proc)


def uploads_bytes(since: float) -> int:
    """Bytes in the upload folders made since ``since`` (a server's own, or a class's)."""
    tmp = tempfile.gettempdir()
    folders = glob.glob(os.path.join(tmp, "explorer-uploads-*")) + \
        glob.glob(os.path.join(tmp, "explorer-class-*", "uploads", "explorer-uploads-*"))
    total = 0
    for folder in folders:
        with contextlib.suppress(OSError):
            if os.stat(folder).st_mtime >= since - 1:
                total += sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder))
    return total


def student_log_bytes(since: float) -> int:
    tmp = tempfile.gettempdir()
    return sum(os.path.getsize(f) for f in glob.glob(os.path.join(tmp, "explorer-class-*", "logs", "*"))
               if os.stat(f).st_mtime >= since - 1)


# --- who is attacked, and who must not notice --------------------------------------------------------

@dataclass
class Target:
    """The port under attack, the page that must keep working there, and how to open another."""

    mode: str
    port: int
    page: Client
    reopen: Any                       # async () -> Client: a new page with the same right
    follower_secret: str | None       # None where there are no followers
    base: str
    log_bytes: Any                    # () -> int
    watch_uploads: Client | None = None   # whose calls must not notice the page's uploads


async def follower_secret(base: str) -> str:
    async with aiohttp.ClientSession() as session, session.post(base + "paraview/", json={}) as r:
        return (await r.json(content_type=None))["secret"]


async def join_as_student(base: str, class_code: str = CLASS_CODE) -> tuple[Client, int, str]:
    """A seat, as a student's page asks for one: (their own explorer's client, its port, secret)."""
    session = class_session()
    await take_class_code(session, base, class_code)
    async with session.post(f"{base}paraview/", json={}, headers={"Origin": base.rstrip("/")},
                            timeout=aiohttp.ClientTimeout(total=300)) as r:
        answer = await r.json(content_type=None)
    url = answer["sessionURL"].lower().replace("use_hostname", HOST)
    ws = await session.ws_connect(url, headers={"Origin": base.rstrip("/")}, max_msg_size=0)
    client = Client(session, ws)
    await client.hello(answer["secret"])
    return client, int(urlsplit(url).port or 0), answer["secret"]


async def open_with_secret(port: int, secret: str, origin: str) -> Client:
    session = aiohttp.ClientSession()
    ws = await session.ws_connect(f"ws://{HOST}:{port}/ws", headers={"Origin": origin}, max_msg_size=0)
    client = Client(session, ws)
    await client.hello(secret)
    return client


# --- the attacks (blocking sockets, each on its own thread) --------------------------------------------

def _hold(stop: threading.Event, n: int, make: Any, after: Any = None) -> None:
    """Keep ``n`` connections made by ``make()`` open until ``stop``; reopen those the server closed."""
    socks: list[RawSocket] = []
    try:
        while not stop.is_set():
            while len(socks) < n and not stop.is_set():
                try:
                    socks.append(make())
                except OSError:
                    break
            for s in socks:
                if after is not None:
                    with contextlib.suppress(OSError):
                        after(s)
            socks = [s for s in socks if _alive(s) or s.close()]
            stop.wait(0.2)
    finally:
        for s in socks:
            s.close()


def _alive(s: RawSocket) -> bool:
    s.sock.setblocking(False)
    try:
        return s.sock.recv(1, 0x2) != b""                 # MSG_PEEK: b"" once the server closed it
    except BlockingIOError:
        return True
    except OSError:
        return False
    finally:
        s.sock.setblocking(True)


def attack(case: str, target: Target, stop: threading.Event) -> None:
    port = target.port
    if case == "slow readers" and target.follower_secret:
        def slow() -> RawSocket:
            s = RawSocket.websocket(HOST, port, rcvbuf=4096, source=ATTACKER)
            s.send_call("system:c0:0", "wslink.hello", [{"secret": target.follower_secret}])
            return s
        # they are never read: _alive only peeks, so their buffers stay full
        _hold(stop, 3, slow)
    elif case == "never hello":
        n = 19 if target.mode != "single" else 120
        _hold(stop, n, lambda: RawSocket.websocket(HOST, port, source=ATTACKER))
    elif case == "pre-hello calls":
        _hold(stop, 10, lambda: RawSocket.websocket(HOST, port, source=ATTACKER),
              after=lambda s: [s.send_call(f"rpc:c0:{i}", "trame.state.get") for i in range(50)])
    elif case == "half-open HTTP":
        def half() -> RawSocket:
            s = RawSocket(HOST, port, timeout=2, source=ATTACKER)
            s.send(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
            return s
        _hold(stop, 1100, half)
    elif case == "text frames":
        for _ in range(10):
            if stop.is_set():
                break
            with contextlib.suppress(OSError):
                s = RawSocket.websocket(HOST, port, source=ATTACKER)
                s.send_frame(b"x" * (4 * 2**20 - 64), opcode=TEXT)
                s.close()


async def upload_fill(page: Client, stop: threading.Event) -> None:
    import pyvista as pv

    mesh = pv.Sphere(theta_resolution=445, phi_resolution=445).triangulate()
    path = os.path.join(tempfile.mkdtemp(prefix="explorer-bench-"), "big.stl")
    mesh.save(path, binary=True)
    content = open(path, "rb").read()
    for i in range(8):
        if stop.is_set():
            break
        seen = len(page.pushed("mesh_upload"))
        await page.update({"mesh_upload": {"name": f"big{i}.stl", "content": content}}, timeout=120)
        deadline = time.monotonic() + 120
        while len(page.pushed("mesh_upload")) <= seen and time.monotonic() < deadline:
            await asyncio.sleep(0.05)
    os.unlink(path)


# --- one case ------------------------------------------------------------------------------------------

async def run_case(case: str, target: Target, seconds: float, since: float) -> dict[str, Any]:
    reader = await Client.open(target.base) if target.follower_secret else None
    stop = threading.Event()
    log_before = target.log_bytes()
    thread = threading.Thread(target=attack, args=(case, target, stop), daemon=True)
    thread.start()
    uploads = asyncio.ensure_future(upload_fill(target.page, stop)) if case == "upload fill" else None
    watched = target.watch_uploads if uploads is not None and target.watch_uploads else target.page
    latencies: list[float] = []
    started = time.monotonic()
    frames_before = len(reader.pushed("frame_count")) if reader else 0
    connects = "—"
    while time.monotonic() - started < seconds or (uploads is not None and not uploads.done()):
        t0 = time.monotonic()
        try:
            await watched.trigger("orbit", 4, 0, timeout=30)
            latencies.append(time.monotonic() - t0)
        except Exception:          # noqa: BLE001 - a call that never came back is the worst latency
            latencies.append(time.monotonic() - t0)
        if connects == "—" and time.monotonic() - started > seconds / 2:
            connects = await _new_page_connects(target)
        await asyncio.sleep(0.1)
        if time.monotonic() - started > 300:
            break
    frames = (len(reader.pushed("frame_count")) - frames_before) if reader else None
    stop.set()
    if uploads is not None:
        await uploads
    await asyncio.to_thread(thread.join, 30)
    if reader is not None:
        await reader.close()
    own = uploads is not None and watched is target.page       # the uploader's own calls wait for it
    return {"mode": target.mode, "case": case + (" (the page's own)" if own else ""), "own": own,
            "worst_ms": max(latencies) * 1000, "calls": len(latencies),
            "new_page": connects, "frames": frames, "log_bytes": target.log_bytes() - log_before,
            "disk_mb": uploads_bytes(since) / 2**20}


async def _new_page_connects(target: Target) -> str:
    t0 = time.monotonic()
    try:
        client = await asyncio.wait_for(target.reopen(), 10)
        await client.call("trame.state.get", timeout=10)
        await client.close()
    except Exception as exc:      # noqa: BLE001 - reported, not raised
        return f"no ({type(exc).__name__})"
    return f"yes ({(time.monotonic() - t0) * 1000:.0f} ms)"


# --- modes -------------------------------------------------------------------------------------------------

async def run_mode(mode: str, served: Served, cases: list[str], seconds: float) -> list[dict[str, Any]]:
    base, token = served.base, served.token
    teacher = await Client.open(base, token=token)
    await teacher.update({"view_fit": [1024, 1024]})
    if mode == "single":
        target = Target(mode, served.port, teacher, lambda: Client.open(base, token=token),
                        await follower_secret(base), base, lambda: served.logged[0])
    elif mode == "class":
        target = Target(mode, served.port, teacher, lambda: Client.open(base, token=token), None, base,
                        lambda: served.logged[0])
    else:
        student, port, secret = await join_as_student(base)
        target = Target(mode, port, student, lambda: open_with_secret(port, secret, base.rstrip("/")), None,
                        base, lambda: served.logged[0] + student_log_bytes(served.started), teacher)
    rows = []
    for case in cases:
        if case == "slow readers" and target.follower_secret is None:
            continue                         # no followers in sessions mode
        rows.append(await run_case(case, target, seconds, served.started))
        print(_row(rows[-1]), flush=True)
    await teacher.close()
    if target.page is not teacher:
        await target.page.close()
    return rows


def _row(r: dict[str, Any]) -> str:
    frames = "—" if r["frames"] is None else str(r["frames"])
    return (f"| {r['mode']} | {r['case']} | {r['worst_ms']:.0f} ({r['calls']} calls) | {r['new_page']} | "
            f"{frames} | {r['log_bytes'] / 1024:.1f} kB | {r['disk_mb']:.0f} MB |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.hostile_transport",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=12.0, help="seconds per case (default 12)")
    parser.add_argument("--modes", default="single,class,student", help="single, class, student")
    parser.add_argument("--cases", default=",".join(CASES), help="which cases, comma-separated")
    args = parser.parse_args(argv)
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    if not 2 <= args.seconds <= 120 or set(cases) - set(CASES) or set(modes) - {"single", "class", "student"}:
        parser.error(f"--seconds in 2…120; cases from {', '.join(CASES)}; modes single, class, student")
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)      # this side opens 1,100 sockets too
    resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    print("| server | case | worst call of the page not attacking, ms | new teacher page | follower frames "
          "| log growth | uploads on disk |\n|---|---|---:|---|---:|---:|---:|", flush=True)
    rows: list[dict[str, Any]] = []
    for group in (["single"], ["class", "student"]):
        wanted = [m for m in group if m in modes]
        if not wanted:
            continue
        served = start(["--sessions", "2", "--idle-timeout", "3600", "--class-code", CLASS_CODE]
                       if group[0] == "class" else [])
        try:
            for mode in wanted:
                rows += asyncio.run(run_mode(mode, served, cases, args.seconds))
        finally:
            stop(served)
        clean = served.proc.returncode in (0, -signal.SIGTERM)
        print(f"\n{group[0]} server: exit {served.proc.returncode} ({'clean' if clean else 'CRASHED'})")
    worst = max((r["worst_ms"] for r in rows if not r["own"]), default=0)
    print(f"\nworst call of a page not attacking over all cases: {worst:.0f} ms; "
          f"largest log growth: {max((r['log_bytes'] for r in rows), default=0) / 1024:.1f} kB")
    return 0 if worst < 1000 else 1


if __name__ == "__main__":
    sys.exit(main())
