"""Who may change the classroom server: the token, view-only followers and hostile raw clients.

The policy (:mod:`explorer.web.server.access`) is tested alone; the rest talks to a real ``explorer serve``
through :class:`explorer.benchmarks.wsclient.Client`, sending the bytes a script would.
"""

from __future__ import annotations

import asyncio
import subprocess
import sys
import time
import urllib.error
import urllib.request

import pytest
from helpers.server import run_async

from explorer.benchmarks.wsclient import DEFAULT_SECRET, Client, RemoteError
from explorer.web.server.access import FOLLOWER, MAX_MESSAGE_BYTES, TEACHER, Access, changed_keys, check_token
from explorer.web.server.guard import VIEW_ONLY

TOKEN = "a-token-for-the-tests"


# --- the policy ---------------------------------------------------------------------------------

def test_secrets_are_random_and_give_roles():
    a, b = Access(TOKEN), Access(TOKEN)
    assert a.teacher_secret != b.teacher_secret and a.follower_secret != a.teacher_secret
    assert a.role_of_secret(a.teacher_secret) == TEACHER
    assert a.role_of_secret(a.follower_secret) == FOLLOWER
    for secret in (DEFAULT_SECRET, "", None, 5, TOKEN, b.teacher_secret, a.cookie_value()):
        assert a.role_of_secret(secret) is None


def test_the_cookie_is_not_the_token():
    access = Access(TOKEN)
    assert TOKEN not in access.cookie_value() and access.is_teacher_cookie(access.cookie_value())
    assert not access.is_teacher_cookie(TOKEN) and not access.is_teacher_cookie(None)
    assert Access("another-token-value").cookie_value() != access.cookie_value()


@pytest.mark.parametrize("rpc, allowed", [
    ({"method": "trame.state.get", "args": []}, True),
    ({"method": "trame.lifecycle.update", "args": ["client_connected"]}, True),
    ({"method": "trame.lifecycle.update", "args": ["server_ready"]}, False),   # would call on_server_ready
    ({"method": "trame.trigger", "args": ["scene_link", [], {}]}, True),
    ({"method": "trame.trigger", "args": ["add_light", [], {}]}, False),
    ({"method": "trame.trigger", "args": ["open_link", ["?scene=x"], {}]}, False),
    ({"method": "trame.trigger", "args": ["screenshot", [], {}]}, False),
    ({"method": "trame.trigger", "args": [["scene_link"], [], {}]}, False),
    ({"method": "trame.state.update", "args": [[{"key": "ks", "value": 0.5}]]}, False),
    ({"method": "trame.force.push", "args": ["img_a"]}, False),
    ({"method": "application.exit", "args": []}, False),
    ({"method": "trame.error.client", "args": ["x" * 1000]}, False),
])
def test_what_a_follower_may_send(rpc, allowed):
    assert Access.follower_may(rpc) is allowed


def test_followers_are_counted_limited_and_rate_limited():
    access = Access(TOKEN, max_followers=2)
    assert access.admit("a", FOLLOWER) and access.admit("b", FOLLOWER) and access.admit("t", TEACHER)
    assert not access.admit("c", FOLLOWER) and access.followers == 2
    access.forget("a")
    assert access.followers == 1 and access.admit("c", FOLLOWER)
    sent = [access.within_rate("c") for _ in range(100)]          # a burst, then refused
    assert all(sent[:20]) and not all(sent[20:])
    assert all(access.within_rate("t") for _ in range(100))      # the teacher is not rate-limited


def test_bad_tokens_and_origins_are_refused_with_a_message():
    for bad in ("short", "has space in it", "x" * 257, "ünïcødé-token", 12345678):
        with pytest.raises(ValueError, match="a token must be 8 to 256 characters"):
            check_token(bad)
    with pytest.raises(ValueError, match="an origin is scheme://host"):
        Access(TOKEN, allowed_origins=("ftp://proxy",))
    access = Access(TOKEN)
    assert not access.origin_allowed("null", "127.0.0.1:8080")
    assert not access.origin_allowed("http://127.0.0.1:8080.evil.example", "127.0.0.1:8080")
    assert not access.origin_allowed("http://127.0.0.1:9999", "127.0.0.1:8080")
    assert access.origin_allowed("HTTP://127.0.0.1:8080/", "127.0.0.1:8080")


def test_changed_keys_ignores_malformed_entries():
    assert changed_keys({"args": "nonsense"}) == []
    many = [{"key": str(i)} for i in range(500)]
    assert changed_keys({"args": [many]}) == [str(i) for i in range(200)]


def test_a_bad_token_option_is_refused_by_the_cli():
    out = subprocess.run([sys.executable, "-m", "explorer", "serve", "--token", "short"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "a token must be 8 to 256 characters" in out.stderr


# --- against a real server ------------------------------------------------------------------

run = run_async


def test_the_first_line_is_the_teachers_url(explorer_server):
    assert explorer_server.first_line == explorer_server.teacher_url
    line = explorer_server.first_line
    assert line.startswith("http://127.0.0.1:") and "?token=" in line
    assert len(explorer_server.token) >= 32                      # a random one: nothing was given


def test_the_token_sets_a_cookie_and_leaves_the_address(explorer_server):
    class NoRedirect(urllib.request.HTTPRedirectHandler):
        def redirect_request(self, *args, **kwargs):
            return None

    opener = urllib.request.build_opener(NoRedirect)
    with pytest.raises(urllib.error.HTTPError) as found:
        opener.open(explorer_server.teacher_url + "&scene=abc", timeout=10)
    assert found.value.code == 302
    assert found.value.headers["Location"] == "./?scene=abc"          # the token is gone
    cookie = found.value.headers["Set-Cookie"]
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie and explorer_server.token not in cookie
    with pytest.raises(urllib.error.HTTPError) as wrong:
        opener.open(explorer_server.url + "?token=not-the-token-at-all", timeout=10)
    assert wrong.value.code == 403 and "not this server's" in wrong.value.read().decode()


def test_the_default_secret_is_refused_and_the_connection_closed(explorer_server):
    async def go():
        client = await Client.open(explorer_server.url, secret=DEFAULT_SECRET, hello=False)
        try:
            with pytest.raises(RemoteError, match="Authentication failed"):
                await client.hello(DEFAULT_SECRET)
            assert await client.wait_closed()
        finally:
            await client.close()
    run(go())


def test_another_origin_cannot_connect_or_get_a_secret(explorer_server):
    async def go():
        with pytest.raises(RemoteError) as refused:
            await Client.open(explorer_server.url, origin="http://evil.example")
        assert refused.value.code == 403
        import aiohttp

        async with aiohttp.ClientSession() as session:
            with pytest.raises(aiohttp.WSServerHandshakeError) as upgrade:
                await session.ws_connect(explorer_server.url.replace("http", "ws") + "ws",
                                         headers={"Origin": "http://evil.example"})
            assert upgrade.value.status == 403
    run(go())


def test_a_raw_follower_can_read_but_not_change(explorer_server):
    async def go():
        async with await Client.open(explorer_server.url, token=explorer_server.token) as teacher, \
                await Client.open(explorer_server.url) as follower:
            await teacher.update({"ka": 0.25})
            state = (await follower.call("trame.state.get"))["state"]
            assert state["ka"] == 0.25 and state["img_a"] is not None
            upload = {"name": "x.stl", "content": b"x"}
            before = len(follower.pushed("ka"))
            assert await follower.update({"ka": 0.9, "mesh_upload": upload}) is None
            for _ in range(200):                                       # a condition, not a sleep:
                if len(follower.pushed("ka")) > before:                # the server answers its page
                    break
                await asyncio.sleep(0.05)
            assert follower.pushed("ka")[before:] and follower.pushed("ka")[-1] == 0.25   # put right
            for name, args in (("add_light", []), ("open_link", ["?scene=abc"]), ("orbit", [10, 0]),
                               ("screenshot", [])):
                with pytest.raises(RemoteError, match="view only"):
                    await follower.trigger(name, *args)
            assert isinstance(await follower.trigger("scene_link"), str)    # reading is fine
            with pytest.raises(RemoteError, match="not a call a page makes"):
                await follower.call("application.exit")
            state = (await teacher.call("trame.state.get"))["state"]
            assert state["ka"] == 0.25 and state["n_lights"] == 1 and state["mesh_upload"] is None
            assert VIEW_ONLY.startswith("view only")
    run(go())


def test_the_teacher_can_change_the_scene(explorer_server):
    async def go():
        async with await Client.open(explorer_server.url, token=explorer_server.token) as teacher:
            await teacher.update({"ks": 0.55})
            for _ in range(100):
                state = (await teacher.call("trame.state.get"))["state"]
                if state["ks"] == 0.55 and state["shown_seq"] == state["scene_seq"]:
                    break
                await asyncio.sleep(0.1)
            assert state["ks"] == 0.55 and state["follower_count"] == 0
    run(go())


def test_oversized_and_malformed_messages_close_only_that_connection(explorer_server):
    async def go():
        import struct

        async with await Client.open(explorer_server.url) as follower:
            # a chunk announcing a 100 MB message: refused before anything is allocated
            await follower.send_raw(struct.pack("<III", 7, 0, 100_000_000) + b"x" * 10)
            assert await follower.wait_closed()
        async with await Client.open(explorer_server.url, token=explorer_server.token) as teacher:
            await teacher.send_raw(struct.pack("<III", 7, 0, MAX_MESSAGE_BYTES[TEACHER] + 1))
            assert await teacher.wait_closed()
        for junk in (b"\x01\x02", msgpack_bytes([1, 2, 3]), msgpack_bytes({"id": 5, "method": None})):
            async with await Client.open(explorer_server.url) as follower:
                await follower.send_raw(junk if len(junk) < 12 else chunk(junk))
                assert await follower.wait_closed()
        async with await Client.open(explorer_server.url) as follower:   # the server is still there
            assert "state" in await follower.call("trame.state.get")
    run(go())


def msgpack_bytes(value) -> bytes:
    import msgpack

    return msgpack.packb(value)


def chunk(data: bytes) -> bytes:
    import struct

    return struct.pack("<III", 9, 0, len(data)) + data


@pytest.mark.parametrize("rpc", [
    {"method": "application.exit", "args": []},
    {"method": "application.exit.later", "args": [0]},
    {"method": "trame.force.push", "args": ["img_a"]},
    {"method": "trame.state.update", "args": ["ks"]},
    {"method": "trame.state.update", "args": [[{"value": 1}]]},
    {"method": "trame.state.update", "args": [[{"key": "ks", "value": 1}]], "kwargs": {"x": 1}},
    {"method": "trame.trigger", "args": ["orbit", {"dx": 1}, {}]},
    {"method": "trame.trigger", "args": ["orbit", [1, 2], {"dx": 1}]},
    {"method": "trame.trigger", "args": ["orbit", list(range(17)), {}]},
    {"method": "trame.state.get", "args": [1]},
    {"method": "trame.error.client", "args": ["x" * 5000]},
])
def test_calls_a_page_never_makes_are_malformed(rpc):
    from explorer.web.server.access import malformed

    assert malformed(rpc)


def test_malformed_calls_and_wrong_arguments_are_refused_without_a_traceback(explorer_server):
    async def go():
        async with await Client.open(explorer_server.url, token=explorer_server.token) as teacher:
            for method, args in (("application.exit", []), ("trame.state.update", ["ks"]),
                                 ("trame.trigger", ["orbit", [1, 2, 3, 4], {}]),
                                 ("trame.trigger", ["no_such_trigger", [], {}])):
                with pytest.raises(RemoteError) as refused:
                    await teacher.call(method, args)
                assert refused.value.code == -32602
            assert "state" in await teacher.call("trame.state.get")     # still serving, same connection
    from explorer.web.server.admission import NOTES_PER_INTERVAL

    lines = len(explorer_server.lines)
    run(go())
    # four refusals, but one connection may cause only NOTES_PER_INTERVAL lines per interval
    deadline = time.monotonic() + 10                  # the log lines: waited for, not slept for
    while "".join(explorer_server.lines[lines:]).count("refused a call") < NOTES_PER_INTERVAL \
            and time.monotonic() < deadline:
        time.sleep(0.05)
    new = "".join(explorer_server.lines[lines:])
    assert NOTES_PER_INTERVAL < 4
    assert new.count("refused a call") == NOTES_PER_INTERVAL and "Traceback" not in new


def test_a_short_link_with_a_deep_key_is_refused_and_the_server_keeps_answering(explorer_server):
    """A 1.4 kB ``?scene=`` link that unpacks to a 500,000-part dotted key (tomllib is quadratic
    in a key's parts) is refused before it is parsed; the teacher is told, a follower is served."""
    import base64
    import zlib

    raw = ("a." * 500_000 + "a = 1\n").encode()
    param = base64.urlsafe_b64encode(zlib.compress(raw, 9)).rstrip(b"=").decode()
    assert len(param) < 2000

    async def go():
        async with await Client.open(explorer_server.url, token=explorer_server.token) as teacher, \
                await Client.open(explorer_server.url) as follower:
            before = await teacher.trigger("scene_link")
            await teacher.trigger("open_link", "?scene=" + param)
            state = (await follower.call("trame.state.get"))["state"]
            assert "scene link cannot be read" in state["error"]
            assert await teacher.trigger("scene_link") == before
            await teacher.update({"error": ""})
    run(go())
