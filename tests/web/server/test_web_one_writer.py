"""The bridge (explorer/web/server/app.py) is the only writer of page state.

With ``EXPLORER_ONE_WRITER=1`` the App guards its trame state (:mod:`explorer.web.server.onewriter`);
every server the tests start has it on, and ``conftest.py`` fails a test whose server logged a
write from elsewhere.  Here, in one process: a write from another explorer module is refused, the
bridge's own writes go through, and the plug-ins (lessons, accuracy) publish only through it.
"""

from __future__ import annotations

import asyncio

import pytest
from helpers.server import run_async

from explorer.web.server.onewriter import MARK, PACKAGE, StateWriteError


@pytest.fixture
def app(monkeypatch):
    from trame.app import get_server

    from explorer.web.server.app import App

    monkeypatch.setenv("EXPLORER_ONE_WRITER", "1")
    server = get_server(f"one-writer-{id(monkeypatch)}", client_type="vue3")
    app = App(server)
    yield app
    app.session.close()


def rogue(app, module: str, code: str) -> None:
    """Run ``code`` as if it were a line of the explorer's ``module`` (its file name is that module's)."""
    exec(compile(code, str(PACKAGE / module), "exec"), {"state": app.state})


@pytest.mark.parametrize("code", ["state.error = 'x'", "state['error'] = 'x'", "state.update({'error': 'x'})",
                                  "state.setdefault('new_key', 1)"])
@pytest.mark.parametrize("module", ["web/session/lessons.py", "web/server/classroom.py",
                                    "web/page/layout.py"])
def test_a_write_from_another_module_is_refused(app, module, code, caplog):
    with pytest.raises(StateWriteError, match="written outside the bridge"):
        rogue(app, module, code)
    assert MARK in caplog.text and module in caplog.text
    assert app.state.error == ""                                    # nothing was written


def test_the_bridge_writes_and_so_does_code_outside_the_explorer(app):
    app.update({"error": "from the bridge"})
    assert app.state.error == "from the bridge"
    app.state.error = "from a test"                    # not the explorer's code: the page's side
    assert app.state.error == "from a test"


def test_the_plugins_and_the_session_write_only_through_the_bridge(app):
    lessons = app.lessons
    first = lessons.lessons.catalogue()[0]["id"]

    async def use() -> None:
        app.announce = lambda: None                    # no address: this server does not listen
        app._on_ready()                                # the loop: publish() now delivers
        await lessons.pick(first)
        await lessons.navigate("lesson_next")
        app.server.controller.trigger_fn("accuracy_run")()
        app.server.controller.trigger_fn("accuracy_stop")()
        app.update(app.session.on_change({"ks": 0.25}, {"ks"}))
        for _ in range(200):                          # the frames and the plug-ins' updates arrive
            await asyncio.sleep(0.05)
            if app.state.frame_count and not app.state.acc_running and app.state.lesson["step_index"] == 1:
                break

    run_async(use())
    assert app.state.lesson["lesson_id"] == first and app.state.lesson["step_index"] == 1
    assert app.state.frame_count >= 1 and app.state.acc_running is False
