"""``ex.show()`` on a real JupyterHub with two users (issue 25, item 7), seen in headless Chromium.

The hub (:mod:`jupyterhub_harness`: JupyterHub, configurable-http-proxy, DummyAuthenticator,
SimpleLocalProcessSpawner, all on 127.0.0.1) runs a server for ada and one for bob; each user's
kernel runs ``v = ex.show(…)``.  Each user, logged in to the hub in a browser of their own, opens
the cell's HTML on the notebook's origin (where JupyterLab shows it): the iframe goes through the
hub's proxy and the user's jupyter-server-proxy (``/user/NAME/proxy/PORT/``) and must paint, and
follow ``v.scene = …``.  The other user gets nothing of it: the hub refuses them ada's
``/user/ada/…`` (even with the token), and their own ``/user/bob/proxy/ADA'S PORT/`` — which
reaches ada's loopback port, every server on the node sharing 127.0.0.1 — gets the explorer's
"private" page, no secret and no websocket.  At the end every process of the hub is gone.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from helpers.browser import PAINTED, views
from helpers.jupyterhub_harness import PASSWORD, ROOT, Hub, HubKernel, alive

pytestmark = [pytest.mark.browser, pytest.mark.slow]

USERS = ("ada", "bob")
SCENES = ROOT / "explorer" / "scenes"
SPHERE, TORUS = str(SCENES / "sphere.toml"), str(SCENES / "torus_two_lights.toml")
SRC = re.compile(r'<iframe id="[\w-]+" src="(/user/(\w+)/proxy/(\d+)/)\?token=([\w.~-]+)"')
#: What a websocket opened from a page got within 3 s: "message", "closed" (by the far end, with no
#: message) or "open".  jupyter-server-proxy accepts the browser's websocket first and only then
#: connects to the port; when that is refused, it closes the browser's at once.  (An explorer that
#: took the socket would keep it open for its hello deadline, 5 s.)
WEBSOCKET = """url => new Promise(done => { const ws = new WebSocket(url);
  ws.onmessage = () => { done('message'); ws.close(); }; ws.onclose = () => done('closed');
  setTimeout(() => { done('open'); ws.close(); }, 3000); })"""


@dataclass
class Shown:
    """A user's ``v = ex.show()``: the kernel, the cell's HTML, the iframe's path, port and token."""

    kernel: HubKernel
    html: str
    path: str
    port: int
    token: str


@dataclass
class Browser:
    """A user's browser logged in to the hub, the notebook page, its iframe, its websockets' URLs."""

    context: Any
    page: Any
    frame: Any
    websockets: list[str]


@pytest.fixture(scope="module")
def hub(tmp_path_factory) -> Iterator[Hub]:
    running = Hub(tmp_path_factory.mktemp("jupyterhub"), USERS)
    yield running
    running.stop()


@pytest.fixture(scope="module")
def shown(hub) -> dict[str, Shown]:
    result = {}
    for user in USERS:
        kernel = hub.kernel(user)
        (html,) = kernel.html(kernel.run(f"import explorer as ex\nv = ex.show(ex.load_scene({SPHERE!r}))"))
        path, owner, port, token = SRC.search(html).groups()
        assert owner == user
        result[user] = Shown(kernel, html, path, int(port), token)
    return result


def log_in(browser, hub: Hub, user: str | None) -> Any:
    """A browser context logged in to the hub as ``user`` (None: nobody)."""
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    if user is not None:
        page = context.new_page()
        page.goto(f"{hub.url}hub/login")
        page.fill("#username_input", user)
        page.fill("#password_input", PASSWORD)
        with page.expect_navigation():
            page.click("#login_submit")
        page.close()
    return context


def open_notebook(browser, hub: Hub, user: str, shown: Shown) -> Browser:
    """``user`` opens the cell's HTML on their server's origin, as JupyterLab shows it, until painted."""
    context = log_in(browser, hub, user)
    notebook = f"{hub.url}user/{user}/lab"
    context.route(notebook, lambda route: route.fulfill(
        status=200, content_type="text/html",
        body=f"<!doctype html><meta charset='utf-8'><title>notebook</title><body>{shown.html}</body>"))
    page = context.new_page()
    websockets: list[str] = []
    page.on("websocket", lambda ws: websockets.append(ws.url))
    page.goto(notebook)
    frame = page.wait_for_selector("iframe").content_frame()
    frame.wait_for_function(PAINTED, timeout=240_000)    # a cold numba cache compiles first
    return Browser(context, page, frame, websockets)


@pytest.fixture(scope="module")
def browsers(browser, hub, shown) -> Iterator[dict[str, Browser]]:
    opened = {user: open_notebook(browser, hub, user, shown[user]) for user in USERS}
    yield opened
    for each in opened.values():
        each.context.close()


def test_each_user_s_explorer_paints_through_the_hub_s_proxy(hub, shown, browsers, tmp_path):
    for user in USERS:
        seen = browsers[user]
        origin = hub.url.rstrip("/")
        # the iframe (token gone into the cookie) and every websocket go through the hub's port
        assert seen.frame.url in (f"{origin}{shown[user].path}", f"{origin}{shown[user].path}index.html")
        assert seen.websockets and all(url.startswith(f"ws{origin[4:]}{shown[user].path}")
                                       for url in seen.websockets), seen.websockets
        assert len(views(seen.frame)) >= 2
        assert seen.frame.evaluate("window.trame.state.get('mesh_name')") == "sphere"
        seen.page.screenshot(path=str(tmp_path / f"hub-{user}.png"))


def test_v_scene_changes_what_its_user_sees_and_nothing_of_the_other_s(shown, browsers):
    ada, bob = browsers["ada"], browsers["bob"]
    before = {user: views(browsers[user].frame) for user in USERS}
    shown["ada"].kernel.run(f"v.scene = ex.load_scene({TORUS!r})")
    ada.frame.wait_for_function(f"() => ({PAINTED})() && window.trame.state.get('mesh_name') === 'torus'",
                                timeout=60_000)
    after = views(ada.frame)
    for a, b in zip(before["ada"], after, strict=True):
        assert a.shape != b.shape or np.abs(a - b).mean() > 5
    bob.frame.wait_for_function(PAINTED, timeout=30_000)
    assert bob.frame.evaluate("window.trame.state.get('mesh_name')") == "sphere"
    for a, b in zip(before["bob"], views(bob.frame), strict=True):
        assert a.shape == b.shape and np.abs(a - b).mean() < 1
    assert shown["bob"].kernel.text("print(v.scene.mesh.name)") == "sphere"


def test_the_hub_refuses_another_user_ada_s_server_even_with_the_token(browser, hub, shown):
    ada = shown["ada"]
    context = log_in(browser, hub, "bob")
    try:
        page = context.new_page()
        response = page.goto(f"{hub.url.rstrip('/')}{ada.path}?token={ada.token}")
        assert response.status == 403, (response.status, page.url)
        assert "Lighting Explorer" not in page.content() and "trame" not in page.content()
    finally:
        context.close()


def test_nobody_logged_in_is_sent_to_the_hub_s_login(browser, hub, shown):
    ada = shown["ada"]
    context = log_in(browser, hub, None)
    try:
        page = context.new_page()
        page.goto(f"{hub.url.rstrip('/')}{ada.path}?token={ada.token}")
        assert page.url.startswith(f"{hub.url}hub/login"), page.url
        assert page.locator("#login_submit").count() == 1
    finally:
        context.close()


def test_another_user_s_own_server_proxy_reaches_only_the_private_page(browser, hub, shown):
    """bob's jupyter-server-proxy reaches ada's loopback port: the explorer serves him nothing."""
    ada = shown["ada"]
    mine = f"{hub.url}user/bob/proxy/{ada.port}/"
    context = log_in(browser, hub, "bob")
    try:
        page = context.new_page()
        for path in ("", "index.html"):
            response = page.goto(mine + path)
            assert response.status == 403, (path, response.status)
            assert "This explorer is private" in page.content()
        posted = context.request.post(mine + "paraview/", data="{}")
        assert posted.status == 403 and "secret" not in posted.text()
        assert page.evaluate(WEBSOCKET, f"ws{mine[4:]}ws") == "closed"
        # the same path of bob's own proxy to bob's own explorer's port does reach it: the proxy works
        own = context.request.get(f"{hub.url}user/bob/proxy/{shown['bob'].port}/?token={shown['bob'].token}")
        assert own.status == 200 and "<html" in own.text().lower()
    finally:
        context.close()


def test_stopping_the_hub_ends_every_process_it_started(hub, shown, browsers):
    pids = set(hub.pids)
    assert {s.kernel.pid for s in shown.values()} <= pids and len(pids) >= 2 + 2 * len(USERS)
    assert all(alive(pid) for pid in pids)
    assert hub.stop() == []                        # none had to be killed
    assert not any(alive(pid) for pid in pids)
