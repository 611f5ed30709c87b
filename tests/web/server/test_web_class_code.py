"""Sessions mode's class code: no seat (no process) without it, a seat with it, guesses rate-limited.

The code's rules (:mod:`explorer.web.server.classcode`) alone, then a real ``explorer serve
--sessions 1 --class-code …``: what a script gets without the code, with a wrong one and after
too many, and in Chromium the form that asks for it and the seat that paints once it is typed.
The processes are read from ``/proc`` (children of the server).
"""

from __future__ import annotations

import http.client
import json
import re
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path

import pytest
from helpers.browser import on_screen, settle
from helpers.server import start_server

from explorer.web.server.classcode import (
    CODE_ALPHABET,
    GUESS_BURST,
    MAX_ADDRESSES,
    Guesses,
    check_class_code,
    new_class_code,
)

CODE = "Phong-1975"


def children(pid: int) -> list[int]:
    """The live processes whose parent is ``pid``."""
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


# --- the rules ------------------------------------------------------------------------------------

def test_generated_codes_are_two_readable_groups_of_four():
    codes = {new_class_code() for _ in range(50)}
    assert len(codes) == 50
    for code in codes:
        assert re.fullmatch(rf"[{CODE_ALPHABET}]{{4}}-[{CODE_ALPHABET}]{{4}}", code)
        assert not set(code) & set("0o1li")                  # no look-alikes to misread from a projector
        assert check_class_code(code) == code


@pytest.mark.parametrize("bad", ["abc", "a" * 65, "two words", "ünï-code", "a/b/c/d", "", None, 1234])
def test_bad_class_codes_are_refused_saying_what_is_allowed(bad):
    with pytest.raises(ValueError, match=r"a class code must be 4 to 64 characters of A-Z a-z 0-9 \. _ ~ -"):
        check_class_code(bad)


def test_wrong_guesses_are_limited_per_address_and_the_table_is_bounded():
    guesses = Guesses()
    for _ in range(GUESS_BURST):
        assert guesses.may_guess("10.0.0.7")
        guesses.wrong("10.0.0.7")
    assert not guesses.may_guess("10.0.0.7") and guesses.may_guess("10.0.0.8")
    for i in range(MAX_ADDRESSES + 50):
        guesses.wrong(f"addr-{i}")
    assert len(guesses.buckets) == MAX_ADDRESSES


@pytest.mark.parametrize("options, message", [
    (["--class-code", "phong-1975"], "explorer serve: --class-code needs --sessions"),
    (["--sessions", "1", "--class-code", "abc"], "a class code must be 4 to 64 characters"),
])
def test_the_command_line_refuses_a_class_code_it_cannot_use(options, message):
    result = subprocess.run([sys.executable, "-m", "explorer", "serve", "--port", "0", *options],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and message in result.stderr and result.stdout == ""


# --- a class with a code ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def server():
    srv = start_server("--sessions", "1", "--class-code", CODE, "--idle-timeout", "60")
    yield srv
    srv.stop()


def get(server, path: str, *, method: str = "GET", source: str = "127.0.0.1",
        headers: dict[str, str] | None = None) -> tuple[int, dict[str, str], str]:
    """One request from ``source`` (a loopback address of its own): status, headers, body."""
    port = int(server.url.rsplit(":", 1)[1].strip("/"))
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=150, source_address=(source, 0))
    try:
        connection.request(method, path, body=b"{}" if method == "POST" else None, headers=headers or {})
        response = connection.getresponse()
        return response.status, dict(response.getheaders()), response.read().decode()
    finally:
        connection.close()


def test_the_server_prints_the_class_code_apart_from_the_token(server):
    assert server.class_code == CODE and CODE not in server.first_line
    assert f"students open {server.url} with the class code {CODE} (or {server.url}?class={CODE})" \
        in server.lines[1]


def test_without_the_code_a_page_asks_for_it_and_no_process_starts(server):
    status, _, body = get(server, "/")
    assert status == 401 and "Ask for the class code" in body and '<input name="class"' in body
    status, _, body = get(server, "/index.html")
    assert status == 401
    # a script asking the launcher directly: refused, nothing started
    status, _, body = get(server, "/paraview/", method="POST", headers={"Origin": server.url.rstrip("/")})
    assert status == 403 and "no class code" in json.loads(body)["error"]
    assert children(server.proc.pid) == []


def test_a_wrong_code_says_so_and_the_teachers_token_is_not_a_class_code(server):
    for wrong in ("Blinn-1977", server.token):
        status, headers, body = get(server, f"/?class={wrong}", source="127.0.0.3")
        assert status == 403 and "This class code is not right" in body and "Set-Cookie" not in headers
    assert children(server.proc.pid) == []
    # and the teacher's page never needs the class code
    status, headers, _ = get(server, f"/?token={server.token}")
    assert status == 302 and "explorer-teacher-" in headers["Set-Cookie"]


def test_the_right_code_gives_its_cookie_and_the_address_without_it(server):
    status, headers, _ = get(server, f"/?class={CODE.lower()}&scene=x")      # typed in lower case
    assert status == 302 and headers["Location"] == "./?scene=x"
    cookie = headers["Set-Cookie"]
    assert "HttpOnly" in cookie and "SameSite=Lax" in cookie and CODE.lower() not in cookie.lower()
    status, _, body = get(server, "/index.html", headers={"Cookie": cookie.split(";", 1)[0]})
    assert status == 200 and "Ask for the class code" not in body
    assert children(server.proc.pid) == []                  # the page alone starts nothing


def test_too_many_wrong_guesses_are_answered_unchecked(server):
    source = "127.0.0.2"                                      # one address guessing
    for i in range(GUESS_BURST):
        assert get(server, f"/?class=guess-{i}", source=source)[0] == 403
    status, headers, body = get(server, f"/?class={CODE}", source=source)   # even the right one waits
    assert status == 429 and "Too many wrong class codes" in body and "Set-Cookie" not in headers
    assert get(server, f"/?class={CODE}", source="127.0.0.4")[0] == 302      # other addresses are not held up


@pytest.mark.browser
@pytest.mark.slow
def test_in_chromium_the_form_asks_for_the_code_and_the_seat_paints(browser, server):
    """A share link opened without the code: the form (and the wrong code's page) keep the link,
    and the seat opens on the link's scene."""
    import explorer as ex
    from explorer.io.scenelink import scene_from_url_param, scene_to_url_param

    linked = ex.Scene(mesh=ex.MeshSpec("torus", resolution=32), material=ex.Material(ks=0.15))
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    try:
        page = context.new_page()
        response = page.goto(server.url + "?scene=" + scene_to_url_param(linked))
        assert response is not None and response.status == 401
        page.fill("input[name=class]", "not-the-code")
        page.click("button[type=submit]")
        page.wait_for_selector("h1:has-text('This class code is not right')")
        page.wait_for_timeout(2000)                       # time enough for a process to have started
        assert children(server.proc.pid) == []
        page.fill("input[name=class]", CODE)
        page.click("button[type=submit]")
        page.wait_for_function("() => document.documentElement.dataset.role === 'student'", timeout=60_000)
        settle(page)
        assert on_screen(page).std() > 5 and "class=" not in page.url     # painted; the code left the address
        shown = page.evaluate("window.trame.trigger('scene_link')")
        assert scene_from_url_param(shown) == linked                      # the link's scene, kept
        assert len(children(server.proc.pid)) == 1
    finally:
        context.close()


def test_a_generated_code_is_printed_and_works():
    srv = start_server("--sessions", "1")
    try:
        code = srv.class_code
        assert re.fullmatch(rf"[{CODE_ALPHABET}]{{4}}-[{CODE_ALPHABET}]{{4}}", code)
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(srv.url, timeout=30)
        assert info.value.code == 401
        with srv.seat_opener().open(srv.url, timeout=30) as response:    # the cookie of the printed code
            assert response.status == 200
    finally:
        srv.stop()
