"""``explorer serve --base-url /class/``: everything under the prefix, nothing outside it, and the class
behind a real configurable-http-proxy that keeps the path (JupyterHub's proxy).

The routes are read with plain HTTP and the raw wslink client; the proxy tests open the teacher's
page, a follower's and (sessions mode) a student's in Chromium through the proxy's port only.
"""

from __future__ import annotations

import re
import subprocess
import sys
import urllib.error
import urllib.request

import aiohttp
import pytest
from helpers.browser import on_screen, settle, shown_scene, slide, state
from helpers.proxy import Proxy
from helpers.server import run_async, start_server

from explorer.benchmarks.wsclient import Client
from explorer.web.server.prefix import check_base_url

BASE_URL = "/class/"


# --- the option ---------------------------------------------------------------------------------

@pytest.mark.parametrize("given, base", [("/", "/"), ("", "/"), ("class", "/class/"), ("/class", "/class/"),
                                         ("/course/2026/", "/course/2026/"), ("a.b_c~d-e", "/a.b_c~d-e/")])
def test_base_urls_start_and_end_with_a_slash(given, base):
    assert check_base_url(given) == base


@pytest.mark.parametrize("bad", ["/Class/", "/a b/", "/a//b/", "/../x/", "/./", "/ä/", "/a?b/", "/%2e%2e/",
                                 "/" + "a/" * 17, None, 5])
def test_other_base_urls_are_refused_saying_what_is_allowed(bad):
    with pytest.raises(ValueError, match=r"a base URL is / or /PATH/: up to 16 segments of lower-case "
                                         r"letters, digits and \. _ ~ -"):
        check_base_url(bad)


def test_the_command_line_refuses_a_bad_base_url():
    result = subprocess.run([sys.executable, "-m", "explorer", "serve", "--base-url", "/My Class/"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "a base URL is / or /PATH/" in result.stderr


# --- one server under /class/, without a proxy --------------------------------------------------

@pytest.fixture(scope="module")
def server():
    srv = start_server("--base-url", BASE_URL)
    yield srv
    srv.stop()


def status(url: str, method: str = "GET", headers: dict[str, str] | None = None) -> int:
    """The status of one request (redirects not followed)."""
    class NoRedirect(urllib.request.HTTPRedirectHandler):
        def redirect_request(self, *_: object, **__: object) -> None:
            return None

    request = urllib.request.Request(url, method=method, headers=headers or {},
                                     data=b"{}" if method == "POST" else None)
    try:
        with urllib.request.build_opener(NoRedirect).open(request, timeout=20) as response:
            return response.status
    except urllib.error.HTTPError as exc:
        return exc.code


def test_the_printed_urls_carry_the_base_url(server):
    assert re.fullmatch(r"http://127\.0\.0\.1:\d+/class/", server.url)
    assert server.first_line == server.teacher_url
    assert f"students open {server.url} and follow" in server.lines[1]


def test_every_route_is_under_the_base_url_and_nothing_answers_outside_it(server):
    root = server.url[: -len(BASE_URL)]                  # http://127.0.0.1:PORT
    inside = {"": 302, "index.html": 200, "__explorer/explorer.js": 200, "explorer-role": 200,
              "logo.png": 200}
    for path, code in inside.items():
        assert status(f"{root}{BASE_URL}{path}") == code, path
    assert status(f"{root}{BASE_URL}paraview/", "POST") == 200
    assert status(f"{root}{BASE_URL}ws") == 400          # the websocket's address, asked without an upgrade
    assert status(f"{root}/class") == 302                # the base URL without its last slash
    for path in ("/", "/index.html", "/__explorer/explorer.js", "/explorer-role", "/logo.png", "/ws",
                 f"/?token={server.token}", "/other/", "/classes/", "/class-x/index.html"):
        assert status(root + path) == 404, path
    assert status(f"{root}/paraview/", "POST") == 404
    assert not [line for line in server.lines if "Traceback" in line], "".join(server.lines)


def test_the_websocket_is_under_the_base_url_only(server):
    root = server.url[: -len(BASE_URL)] + "/"

    async def run() -> tuple[object, int]:
        async with await Client.open(server.url) as client:        # a follower, at /class/ws
            ks = (await client.call("trame.state.get"))
        async with aiohttp.ClientSession() as session:
            try:
                await session.ws_connect(root.replace("http", "ws", 1) + "ws")
            except aiohttp.WSServerHandshakeError as exc:
                return ks, exc.status
        return ks, 101

    got, outside = run_async(run())
    assert isinstance(got, dict) and outside == 404


def test_the_session_manager_names_the_websocket_under_the_base_url(server):
    async def ask(headers: dict[str, str]) -> str:
        async with aiohttp.ClientSession() as session, \
                session.post(server.url + "paraview/", json={}, headers=headers) as r:
            return (await r.json())["sessionURL"]

    assert run_async(ask({})) == "ws://use_host/class/ws"
    # behind an HTTPS proxy (X-Forwarded-Proto), and under a proxy's own further prefix
    assert run_async(ask({"X-Forwarded-Proto": "https"})) == "wss://use_host/class/ws"
    assert run_async(ask({"X-Forwarded-Prefix": "/hub/x"})) == "ws://use_host/hub/x/class/ws"


def test_the_teachers_cookie_is_for_the_base_url_and_secure_behind_https(server):
    async def cookie(headers: dict[str, str]) -> str:
        async with aiohttp.ClientSession() as session, \
                session.get(server.teacher_url, headers=headers, allow_redirects=False) as r:
            assert r.status == 302 and r.headers["Location"] == "./"
            return r.headers["Set-Cookie"]

    plain, behind_https = run_async(cookie({})), run_async(cookie({"X-Forwarded-Proto": "https"}))
    assert "Path=/class/" in plain and "Secure" not in plain
    assert "Path=/class/" in behind_https and "Secure" in behind_https


# --- behind configurable-http-proxy, the path kept -----------------------------------------------

@pytest.fixture(scope="module")
def proxy():
    chp = Proxy()
    yield chp
    chp.stop()


def open_through(browser, url: str, role: str):
    """A browser of its own at ``url``; every websocket it opens is listed in ``sockets``."""
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    page = context.new_page()
    sockets: list[str] = []
    page.on("websocket", lambda ws: sockets.append(ws.url))
    response = page.goto(url)
    assert response is not None and response.status == 200
    page.wait_for_function("r => document.documentElement.dataset.role === r", arg=role, timeout=60_000)
    return context, page, sockets


@pytest.mark.browser
@pytest.mark.slow
def test_the_teachers_page_and_a_follower_through_the_proxy(browser, server, proxy):
    proxy.route(BASE_URL, server.url[: -len(BASE_URL)])       # the explorer's address, path kept
    teacher_ctx, teacher, teacher_ws = open_through(browser, f"{proxy.url}class/?token={server.token}",
                                                    "teacher")
    follower_ctx, follower, follower_ws = open_through(browser, f"{proxy.url}class/", "follower")
    try:
        settle(teacher)
        before = on_screen(teacher)
        assert before.std() > 5                                  # the views painted
        ks = state(teacher, "ks")
        slide(teacher, "ks", "End")                              # the specular slider, by the keyboard
        settle(teacher, lambda scene: scene.material.ks == 1.0 != ks)
        assert on_screen(teacher).sum() > before.sum() * 1.02     # more specular light on the screen
        scene = shown_scene(teacher)
        settle(follower, lambda shown: shown == scene)            # the follower's page follows
        assert on_screen(follower).std() > 5
        for url in teacher_ws + follower_ws:                     # every websocket: the proxy's port, /class/
            assert url.startswith(f"ws://127.0.0.1:{proxy.port}/class/"), url
        assert teacher_ws and follower_ws
    finally:
        teacher_ctx.close()
        follower_ctx.close()


@pytest.mark.browser
@pytest.mark.slow
def test_sessions_mode_under_the_base_url_through_the_proxy(browser, proxy):
    """The class's page and its launcher under /class/ through the proxy; the student's websocket
    goes to its own process's port (not through the proxy), so its origin is allowed by name."""
    origin = proxy.url.rstrip("/")
    srv = start_server("--sessions", "1", "--base-url", "/course/", "--allow-origin", origin)
    contexts = []
    try:
        proxy.route("/course/", srv.url[: -len("/course/")])
        student_url = f"{proxy.url}course/?class={srv.class_code}"     # the code the teacher gives out
        ctx, student, student_ws = open_through(browser, student_url, "student")
        contexts.append(ctx)
        settle(student)
        assert on_screen(student).std() > 5
        assert student_ws and not any(url.startswith(f"ws://127.0.0.1:{proxy.port}/") for url in student_ws)
        ctx, teacher, teacher_ws = open_through(browser, f"{proxy.url}course/?token={srv.token}", "teacher")
        contexts.append(ctx)
        settle(teacher)
        through = f"ws://127.0.0.1:{proxy.port}/course/"
        assert teacher_ws and all(url.startswith(through) for url in teacher_ws)
    finally:
        for ctx in contexts:
            ctx.close()
        srv.stop()
