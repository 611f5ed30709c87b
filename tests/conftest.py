"""Fixtures every test folder shares: the ``explorer serve`` subprocess, headless Chromium
(Debian's, via Playwright) and a page of the shared server.

``explorer_server`` is one :class:`helpers.server.Server` for the whole test session (start one
with other options with :func:`helpers.server.start_server`); ``browser`` is one Chromium for
the session; ``page`` opens the shared server's teacher page on :data:`helpers.browser.BASE`'s
scene, with the page state back to its defaults, and waits until the views show it.  Every test
fails if a server it talked to wrote page state outside the bridge (``one_writer``), and every
test that takes Chromium is marked ``browser``.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from helpers.browser import ALL_PANELS, BASE, set_state, settle
from helpers.server import CHROMIUM, CHROMIUM_ARGS, Server
from hypothesis import Phase, settings

from explorer.io.scenelink import scene_to_url_param

#: For tests/mutations.py: a failing example is enough there, and shrinking one can take minutes.
settings.register_profile("mutation", phases=[Phase.explicit, Phase.reuse, Phase.generate], deadline=None)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """A test that takes Chromium (the ``browser`` fixture, directly or through ``page``) is a
    ``browser`` test, whether or not its file says so: ``-m "not browser"`` leaves out all of them."""
    for item in items:
        if "browser" in getattr(item, "fixturenames", ()) and item.get_closest_marker("browser") is None:
            item.add_marker(pytest.mark.browser)


@pytest.fixture(autouse=True)
def one_writer() -> Iterator[None]:
    """Fail a test during which a server it talks to wrote page state outside the bridge."""
    seen = {id(server): len(server.lines) for server in Server.running}
    yield
    from explorer.web.server.onewriter import MARK

    wrong = [line for server in Server.running for line in server.lines[seen.get(id(server), 0):]
             if MARK in line]
    assert wrong == [], "".join(wrong)


@pytest.fixture(scope="session")
def explorer_server() -> Iterator[Server]:
    server = Server()
    yield server
    server.stop()


@pytest.fixture(scope="session")
def browser() -> Iterator[object]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def page(browser, explorer_server):
    """A new browser context on the shared server's teacher page, showing :data:`BASE`."""
    context = browser.new_context(viewport={"width": 1500, "height": 1100}, accept_downloads=True)
    pg = context.new_page()
    pg.goto(explorer_server.teacher_url + "&scene=" + scene_to_url_param(BASE))
    pg.wait_for_function("() => window.trame && window.trame.state && window.trame.state.get('scene_seq')")
    # setup, not under test: the shared server's page state back to its defaults
    set_state(pg, lock="off", show_diff=False, show_clipped=False, open_panels=None, view_max=1024)
    pg.evaluate(f"window.trame.state.set('open_panels', {ALL_PANELS})")
    pg.evaluate("window.trame.trigger('clear_probe')")
    settle(pg, lambda scene: scene == BASE)
    yield pg
    context.close()
