"""``ex.show()`` in a real Jupyter kernel (issue 14, item 4), seen in headless Chromium.

The kernel (ipykernel on this interpreter, run by nbclient: :mod:`notebook_kernel`) runs
``v = ex.show(…)``; the cell's HTML output is put into a page served from another loopback port,
as a notebook server would show it, so the explorer runs in an iframe of another origin (the same
site) through its guard: the token, the HttpOnly SameSite=Strict cookie, the Origin check.  The
page in the iframe must paint both views and follow ``v.scene = …`` from the kernel; the kernel
must read what the page changed; ``v.close()`` must stop the server.
"""

from __future__ import annotations

import http.server
import re
import socket
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest
from helpers.browser import PAINTED, views
from helpers.notebook_kernel import ROOT, Kernel, html_outputs, notebook_client

from explorer.web.server.notebook import HEIGHT_RANGE, frame_url, show

pytestmark = pytest.mark.browser

SRC = re.compile(r'<iframe id="[\w-]+" src="(http://127\.0\.0\.1:(\d+)/\?token=[\w.~-]+)"')


class HostPage:
    """A page on its own loopback port holding the notebook cell's HTML (as JupyterLab shows it)."""

    def __init__(self, body: str) -> None:
        page = f"<!doctype html><meta charset='utf-8'><title>notebook</title><body>{body}</body>".encode()

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self) -> None:  # noqa: N802 - http.server's name
                self.send_response(200)
                self.send_header("Content-Type", "text/html; charset=utf-8")
                self.send_header("Content-Length", str(len(page)))
                self.end_headers()
                self.wfile.write(page)

            def log_message(self, *_: object) -> None:
                pass

        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.port = self.server.server_address[1]
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


@pytest.fixture(scope="module")
def kernel(tmp_path_factory) -> Iterator[Kernel]:
    k = Kernel(tmp_path_factory.mktemp("kernelspec"))
    yield k
    k.close()


def change_on_the_page(frame, **values) -> None:
    """Set page values as the page's controls do, and wait until the views show the new scene."""
    before = frame.evaluate("window.trame.trigger('scene_link')")
    frame.evaluate("values => window.trame.state.update(values)", values)
    # a trigger's answer comes after the update it follows: the server's scene link changes once it
    # has the values (the first frames of a new explorer may still be arriving meanwhile)
    frame.wait_for_function(f"async before => (await window.trame.trigger('scene_link')) !== before "
                            f"&& ({PAINTED})()", arg=before, timeout=60_000)


def kernel_reads(kernel, code: str, want: str, timeout: float = 30.0) -> str:
    """What ``code`` prints in the kernel, once it is ``want`` (the page's change reaches the
    kernel's explorer through the server: a moment after the views showed it, at worst)."""
    deadline = time.monotonic() + timeout
    while (got := kernel.text(code)) != want and time.monotonic() < deadline:
        time.sleep(0.2)
    return got


def open_frame(browser, html: str, host: str = "127.0.0.1"):
    """Chromium opens the host page; returns (context, host page, the iframe's frame once painted)."""
    page_server = HostPage(html)
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    page.goto(f"http://{host}:{page_server.port}/")
    page.wait_for_selector("iframe")
    handle = page.query_selector("iframe")
    frame = handle.content_frame()
    frame.wait_for_function(PAINTED, timeout=240_000)   # a cold numba cache compiles first
    context.on("close", lambda _: page_server.close())
    return context, page, frame


@pytest.mark.slow
def test_show_in_a_kernel_paints_both_views_and_follows_the_kernel(kernel, browser, tmp_path):
    outputs = kernel.run("import explorer as ex\n"
                         "v = ex.show(ex.load_scene('explorer/scenes/sphere.toml'), height=720)")
    (html,) = html_outputs(outputs)
    src, port = SRC.search(html).groups()
    assert 'height: 720px' in html
    context, page, frame = open_frame(browser, html)
    try:
        before = views(frame)
        assert len(before) >= 2
        page.screenshot(path=str(tmp_path / "notebook-iframe.png"))
        # the kernel changes the scene: the page's pixels change
        kernel.run("s = ex.load_scene('explorer/scenes/torus_two_lights.toml')\nv.scene = s")
        frame.wait_for_function(f"() => ({PAINTED})() && window.trame.state.get('mesh_name') === 'torus'",
                                timeout=120_000)
        after = views(frame)
        page.screenshot(path=str(tmp_path / "notebook-iframe-torus.png"))
        for a, b in zip(before, after, strict=True):
            assert a.shape != b.shape or np.abs(a - b).mean() > 5
        assert kernel.text("print(v.scene == s)") == "True"
        assert "scene must be an explorer.Scene, got str" in kernel.text(
            "try:\n    v.scene = 'torus'\nexcept ValueError as e:\n    print(e)")
        # the page changes the scene: the kernel reads it
        change_on_the_page(frame, ks=0.05)
        assert kernel_reads(kernel, "print(v.scene.material.ks)", "0.05") == "0.05"
    finally:
        context.close()
    assert kernel.text("v.close(); print(v.closed, v._thread.is_alive())") == "True False"
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", int(port)), timeout=5).close()
    assert "closed" in html_outputs(kernel.run("v"))[0]
    assert src


def test_a_notebook_on_localhost_gets_a_frame_on_localhost_that_can_change_the_scene(kernel, browser):
    (html,) = html_outputs(kernel.run("import explorer as ex\nw = ex.show()"))
    context, page, frame = open_frame(browser, html, host="localhost")
    try:
        assert frame.url.startswith("http://localhost:")            # the same site as the notebook
        change_on_the_page(frame, ks=0.07)                          # a teacher's page, not a follower's
        assert kernel_reads(kernel, "print(w.scene.material.ks)", "0.07") == "0.07"
    finally:
        context.close()
        kernel.run("w.close()")


def test_a_notebook_explorer_serves_nothing_without_its_token(kernel):
    """Every user of a JupyterHub node shares 127.0.0.1: a visitor without the token gets a page
    saying so — no explorer page, no websocket secret, no websocket — and the token still works."""
    import json
    import urllib.error
    import urllib.request

    kernel.run("import explorer as ex\nw = ex.show()")
    port = int(kernel.text("print(w.port)"))
    token = kernel.text("print(w.token)")
    base = f"http://127.0.0.1:{port}/"
    try:
        for request in (urllib.request.Request(base), urllib.request.Request(base + "index.html"),
                        urllib.request.Request(base + "paraview/", data=b"{}", method="POST"),
                        urllib.request.Request(base + "ws", headers={
                            "Upgrade": "websocket", "Connection": "Upgrade", "Sec-WebSocket-Version": "13",
                            "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ=="})):
            with pytest.raises(urllib.error.HTTPError) as refused:
                urllib.request.urlopen(request, timeout=10)
            body = refused.value.read().decode()
            assert refused.value.code == 403 and "private" in body and "secret" not in body
            with pytest.raises(json.JSONDecodeError):
                json.loads(body)

        class NoRedirect(urllib.request.HTTPRedirectHandler):
            def redirect_request(self, *args, **kwargs):
                return None

        opener = urllib.request.build_opener(NoRedirect)
        with pytest.raises(urllib.error.HTTPError) as redirected:
            opener.open(f"{base}?token={token}", timeout=10)
        assert redirected.value.code == 302 and "explorer-teacher" in redirected.value.headers["Set-Cookie"]
    finally:
        kernel.run("w.close()")


def test_show_names_bad_arguments():
    low, high = HEIGHT_RANGE
    for height in (0, -5, 12.5, True, "600", high + 1, low - 1):
        with pytest.raises(ValueError, match=r"height must be a whole number of pixels in \[120, 4000\]"):
            show(height=height)
    with pytest.raises(ValueError, match="scene must be an explorer.Scene or None, got str .*load_scene"):
        show("explorer/scenes/sphere.toml")


def test_on_jupyterhub_the_frame_goes_through_the_server_proxy(monkeypatch):
    monkeypatch.setenv("JUPYTERHUB_SERVICE_PREFIX", "/user/ada/")
    assert frame_url(8123, "tok-en-value") == "/user/ada/proxy/8123/?token=tok-en-value"


# --- the classroom notebook (issue 14, item 5) ----------------------------------------------------

CLASSROOM = ROOT / "lessons" / "classroom.ipynb"
ROW = re.compile(r"\| per (face|vertex|pixel) \([^)]*\) \| ([\d.]+) \| (\d+) \| ([\d.]+) \|")


@pytest.mark.slow
def test_the_classroom_notebook_runs_in_a_kernel(tmp_path):
    import nbformat

    nb = nbformat.read(CLASSROOM, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(not c.outputs and c.execution_count is None for c in code)   # shipped clean: no old token
    assert any("ex.show(" in c.source for c in code) and any("ex.render(" in c.source for c in code)
    # Run All leaves a live explorer: closing is its own cell, commented out, run on purpose only
    (closing,) = [c for c in code if "v.close()" in c.source]
    assert closing is code[-1] and all(line.lstrip().startswith("#") for line in closing.source.splitlines())
    live = nbformat.v4.new_code_cell("import socket\nsocket.create_connection(('127.0.0.1', v.port), "
                                     "timeout=5).close()\nprint('live', v.closed, v._thread.is_alive())")
    closed = nbformat.v4.new_code_cell(closing.source.replace("# v.close()", "v.close()")
                                       + "\nprint('closed', v.closed, v._thread.is_alive())")
    nb.cells += [live, closed]
    notebook_client(nb, tmp_path).execute()                   # raises on the first failing cell
    assert live.outputs[0].text.strip() == "live False True"
    assert closed.outputs[0].text.strip() == "closed True False"    # the optional cell, once uncommented
    nb.cells = nb.cells[:-2]
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    frames = [h for h in html_outputs(outputs) if "<iframe" in h]
    assert len(frames) == 1 and SRC.search(frames[0])
    tables = [o.data["text/markdown"] for o in outputs if "text/markdown" in o.get("data", {})]
    assert len(tables) == 2
    coarse, fine = ({shading: (float(mean), int(top), float(ms)) for shading, mean, top, ms in ROW.findall(t)}
                    for t in tables)
    assert set(coarse) == set(fine) == {"face", "vertex", "pixel"}
    assert all(ms > 0 for _, _, ms in [*coarse.values(), *fine.values()])
    # the lesson's point: per pixel beats per vertex on the same coarse mesh, and a finer mesh helps
    assert coarse["pixel"][1] < coarse["vertex"][1] and fine["vertex"][1] < coarse["vertex"][1]
    assert any("image/png" in o.get("data", {}) for o in outputs)
