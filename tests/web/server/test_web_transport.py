"""No connection can stall the class: raw sockets that stop reading, never say hello, send text
frames or half a request, against a running ``explorer serve`` (explorer.web.server.outbox, .admission,
.httpguard, .guard).  Each case runs a few seconds; every socket is on 127.0.0.1."""

from __future__ import annotations

import asyncio
import json
import time
import urllib.request

import pytest
from helpers.server import run_async

from explorer.benchmarks.rawsocket import TEXT, RawSocket
from explorer.benchmarks.wsclient import Client
from explorer.web.server.admission import HELLO_TIMEOUT, PENDING_PER_ADDRESS
from explorer.web.server.httpguard import HALF_OPEN_PER_ADDRESS, HEADER_TIMEOUT

pytestmark = pytest.mark.slow          # each case runs a few seconds against a server

HOST = "127.0.0.1"


run = run_async       # its own loop in a thread: Playwright's sync API may own this thread's


def port_of(server) -> int:
    return int(server.url.rsplit(":", 1)[1].strip("/"))


def follower_secret(server) -> str:
    request = urllib.request.Request(server.url + "paraview/", data=b"{}", method="POST")
    with urllib.request.urlopen(request, timeout=10) as answer:
        return json.loads(answer.read())["secret"]


async def timed(coro) -> float:
    start = time.monotonic()
    await coro
    return time.monotonic() - start


def test_a_follower_that_stops_reading_stalls_nobody(explorer_server):
    """A follower says hello and never reads again (4 kB receive buffer) while the teacher orbits
    with large views (the stuck socket's buffers fill within seconds): the teacher's calls keep
    answering within a second, and a follower that joins then gets frames."""
    stuck = RawSocket.websocket(HOST, port_of(explorer_server), rcvbuf=4096)
    stuck.send_call("system:c0:0", "wslink.hello", [{"secret": follower_secret(explorer_server)}])

    async def orbit(teacher: Client, seconds: float) -> list[float]:
        latencies, start = [], time.monotonic()
        while time.monotonic() - start < seconds:
            latencies.append(await timed(teacher.trigger("orbit", 7, 0, timeout=5)))
            await asyncio.sleep(0.02)
        return latencies

    async def go() -> tuple[list[float], int]:
        async with await Client.open(explorer_server.url, token=explorer_server.token) as teacher:
            await teacher.update({"view_fit": [1400, 1400]})
            latencies = await orbit(teacher, 8)
            async with await Client.open(explorer_server.url) as follower:
                latencies += await orbit(teacher, 3)
                frames = len(follower.pushed("frame_count"))
            await teacher.update({"view_fit": [600, 600]})
            return latencies, frames

    try:
        latencies, frames = run(go())
    finally:
        stuck.close()
    assert len(latencies) > 30 and max(latencies) < 1.0, f"slowest teacher call {max(latencies):.2f} s"
    assert frames >= 5, "a follower that reads got no frames"


def test_a_socket_that_calls_before_hello_is_closed_unanswered(explorer_server):
    raw = RawSocket.websocket(HOST, port_of(explorer_server))
    try:
        raw.send_call("rpc:c0:1", "trame.state.get")
        raw.sock.settimeout(5)
        data = b""
        while chunk := raw.sock.recv(65536):
            data += chunk
        assert data[:1] == b"\x88", "the server answered instead of closing"      # a close frame only
        assert b"Unauthorized" not in data and len(data) < 200
    finally:
        raw.close()


def test_sockets_that_never_say_hello_cost_only_their_own_address(explorer_server):
    port = port_of(explorer_server)
    silent = [RawSocket.websocket(HOST, port) for _ in range(PENDING_PER_ADDRESS)]
    try:
        with pytest.raises(ConnectionError, match="503"):
            RawSocket.websocket(HOST, port).close()

        async def teacher_gets_in() -> None:           # the token's page takes no pending slot
            async with await Client.open(explorer_server.url, token=explorer_server.token) as teacher:
                assert "state" in await teacher.call("trame.state.get", timeout=5)
        run(teacher_gets_in())
        started = time.monotonic()
        assert all(s.closed_by_server(timeout=HELLO_TIMEOUT + 5) for s in silent)
        assert time.monotonic() - started < HELLO_TIMEOUT + 5

        async def follower_gets_in() -> None:
            async with await Client.open(explorer_server.url) as follower:
                assert "state" in await follower.call("trame.state.get", timeout=5)
        run(follower_gets_in())
    finally:
        for s in silent:
            s.close()


def test_a_text_frame_closes_the_connection_and_is_not_logged(explorer_server):
    marker = "TEXT-FRAME-MARKER-" * 4000                     # 72 kB
    lines = len(explorer_server.lines)
    before = sum(map(len, explorer_server.lines))
    raw = RawSocket.websocket(HOST, port_of(explorer_server))
    try:
        raw.send_call("system:c0:0", "wslink.hello", [{"secret": follower_secret(explorer_server)}])
        raw.send_frame(marker.encode(), opcode=TEXT)
        assert raw.closed_by_server(timeout=5)
    finally:
        raw.close()
    deadline = time.monotonic() + 5
    while not any("text frame" in line for line in explorer_server.lines[lines:]) \
            and time.monotonic() < deadline:
        time.sleep(0.05)
    new = "".join(explorer_server.lines[lines:])
    assert "text frame" in new and "TEXT-FRAME-MARKER" not in new
    assert sum(map(len, explorer_server.lines)) - before < 2000


def test_a_request_header_that_never_ends_is_cut_and_half_open_connections_are_bounded(explorer_server):
    port = port_of(explorer_server)
    slow = [RawSocket(HOST, port) for _ in range(HALF_OPEN_PER_ADDRESS)]
    try:
        for s in slow:
            s.send(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")      # and never the rest
        extra = RawSocket(HOST, port)
        assert extra.closed_by_server(timeout=3), "one half-open connection too many was kept"
        extra.close()
        started = time.monotonic()
        assert all(s.closed_by_server(timeout=HEADER_TIMEOUT + 5) for s in slow)
        assert time.monotonic() - started < HEADER_TIMEOUT + 5
        with urllib.request.urlopen(explorer_server.url, timeout=10) as page:       # still serving
            assert page.status == 200
    finally:
        for s in slow:
            s.close()


def test_followers_are_not_sent_the_teachers_uploads(explorer_server, tmp_path):
    """A 20 MB mesh the teacher uploads is the teacher's page's own: followers get the rendered
    mesh, not the file (a follower's bounded outbox would otherwise drop it)."""
    import pyvista as pv

    source = tmp_path / "ball.stl"
    pv.Icosphere(nsub=2).save(source)

    async def go() -> list:
        async with await Client.open(explorer_server.url, token=explorer_server.token) as teacher, \
                await Client.open(explorer_server.url) as follower:
            await teacher.update({"mesh_upload": {"name": "ball.stl", "content": source.read_bytes()}})
            deadline = time.monotonic() + 60
            while "ball.stl" not in str(follower.pushed("mesh_file_name")) and time.monotonic() < deadline:
                await asyncio.sleep(0.05)
            assert "ball.stl" in str(follower.pushed("mesh_file_name"))
            await teacher.update({"mesh_name": "sphere"})
            return follower.pushed("mesh_upload")

    assert all(value is None for value in run(go()))


def test_a_students_output_is_capped_in_its_log(tmp_path):
    """Whatever a page makes a student's process print — Python's or a C library's writes to fd 2
    — its log file in the class folder holds at most the cap, then one line saying so."""
    import subprocess
    import sys

    code = ("import os, sys\n"
            "from explorer.web.server.process import cap_output\n"
            "cap_output(limit=5000)\n"
            "print('ready line', flush=True)\n"
            "for i in range(300):\n"
            "    os.write(2, b'C-level write %d ' % i + b'x' * 60 + b'\\n')\n"
            "    print('python line', i, 'y' * 60)\n"
            "raise SystemExit(3)\n")
    log = tmp_path / "student.txt"
    with log.open("w") as out:
        done = subprocess.run([sys.executable, "-c", code], stdout=out, stderr=out, timeout=60)
    text = log.read_text()
    assert done.returncode == 3
    assert text.startswith("ready line") and "reached its cap of 5000 bytes" in text
    assert len(text.encode()) < 5000 + 200 and "C-level write 0 " in text


def test_in_sessions_mode_a_students_port_and_the_class_server_keep_their_bounds():
    """Sockets that never say hello, or call before it, against one student's own port and the
    class's server: the student's explorer and the teacher's keep answering, and the seats stay
    free for students (sockets before hello take none)."""
    from helpers.server import start_server

    from explorer.benchmarks.hostile_transport import join_as_student

    server = start_server("--sessions", "1", "--idle-timeout", "120")
    class_port = port_of(server)
    try:
        async def go() -> list[float]:
            student, student_port, _ = await join_as_student(server.url, server.class_code)
            silent = [RawSocket.websocket(HOST, p) for p in (student_port, class_port) for _ in range(8)]
            callers = [RawSocket.websocket(HOST, p) for p in (student_port, class_port)]
            try:
                for c in callers:
                    c.send_call("rpc:c0:1", "trame.state.get")
                assert all(c.closed_by_server(timeout=5) for c in callers)
                async with await Client.open(server.url, token=server.token) as teacher:
                    latencies = [await timed(who.trigger("orbit", 5, 0, timeout=5))
                                 for _ in range(10) for who in (student, teacher)]
                assert all(s.closed_by_server(timeout=HELLO_TIMEOUT + 5) for s in silent)
            finally:
                for s in silent + callers:
                    s.close()
                await student.close()
            return latencies

        latencies = run(go())
    finally:
        server.stop()
    assert max(latencies) < 1.0, f"slowest call {max(latencies):.2f} s"


def test_log_lines_are_bounded_per_connection_and_in_all():
    from explorer.web.server.admission import Notes

    notes, lines = Notes(per_interval=3, interval=10, total=5), []
    notes.emit = lines.append
    for connection in range(20):                      # 20 connections, 4 refusals each
        for i in range(4):
            notes.note(f"c{connection}", "refused a call %d from %d", i, connection, now=100.0)
    assert len(lines) == 5 and lines[:3] == [f"refused a call {i} from 0" for i in range(3)]
    notes.note("c0", "refused a call %d from %d", 9, 0, now=111.0)            # the next interval
    assert lines[-1] == "refused a call 9 from 0 (1 more like it suppressed)"


def test_a_full_upload_folder_sends_the_oldest_out_and_the_page_is_told(tmp_path):
    """Six meshes of ~18 MB through the page's upload on a server of its own: the explorer keeps
    at most 100 MB on disk, and its page is told which upload went."""
    import glob
    import os
    import tempfile

    import pyvista as pv
    from helpers.server import start_server

    from explorer.web.session.files import MAX_UPLOAD_BYTES

    source = tmp_path / "big.stl"
    pv.Sphere(theta_resolution=420, phi_resolution=420).triangulate().save(source, binary=True)
    content = source.read_bytes()
    assert 15 * 2**20 < len(content) < 20 * 2**20
    before = set(glob.glob(os.path.join(tempfile.gettempdir(), "explorer-uploads-*")))
    server = start_server()
    try:
        async def go() -> list[str]:
            async with await Client.open(server.url, token=server.token) as teacher:
                for i in range(6):
                    seen = len(teacher.pushed("mesh_upload"))
                    await teacher.update({"mesh_upload": {"name": f"big{i}.stl", "content": content}},
                                         timeout=120)
                    deadline = time.monotonic() + 120
                    while len(teacher.pushed("mesh_upload")) <= seen and time.monotonic() < deadline:
                        await asyncio.sleep(0.05)
                return teacher.pushed("upload_note")

        notes = run(go())
        (folder,) = set(glob.glob(os.path.join(tempfile.gettempdir(), "explorer-uploads-*"))) - before
        on_disk = sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder))
    finally:
        server.stop()
    assert on_disk <= MAX_UPLOAD_BYTES and not os.path.exists(folder)      # and removed at the end
    assert any("big0.stl" in note and "100 MB" in note for note in notes), notes
