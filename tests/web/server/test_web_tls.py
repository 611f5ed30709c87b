"""``explorer serve --certfile/--keyfile``: TLS without a proxy, for one server and a class.

A certificate for 127.0.0.1 is made in the test (self-signed, with ``cryptography``); Chromium
opens the pages with ``ignore_https_errors`` and the test checks that they paint over https and
that every websocket is ``wss://``.
"""

from __future__ import annotations

import datetime
import ipaddress
import ssl
import subprocess
import sys
from pathlib import Path

import pytest
from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import NameOID
from helpers.browser import on_screen, settle
from helpers.server import start_server

from explorer.web.server.tls import tls_context


def _key_pem(key: ec.EllipticCurvePrivateKey, passphrase: bytes | None = None) -> bytes:
    encryption = (serialization.BestAvailableEncryption(passphrase) if passphrase
                  else serialization.NoEncryption())
    return key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, encryption)


@pytest.fixture(scope="module")
def pem(tmp_path_factory) -> dict[str, Path]:
    """A self-signed certificate for 127.0.0.1, its key, another key, its key with a passphrase."""
    folder = tmp_path_factory.mktemp("tls")
    key, other = ec.generate_private_key(ec.SECP256R1()), ec.generate_private_key(ec.SECP256R1())
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "127.0.0.1")])
    now = datetime.datetime.now(datetime.UTC)
    cert = (x509.CertificateBuilder().subject_name(name).issuer_name(name).public_key(key.public_key())
            .serial_number(x509.random_serial_number()).not_valid_before(now - datetime.timedelta(days=1))
            .not_valid_after(now + datetime.timedelta(days=2))
            .add_extension(x509.SubjectAlternativeName([x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]),
                           critical=False)
            .sign(key, hashes.SHA256()))
    files = {"cert": cert.public_bytes(serialization.Encoding.PEM), "key": _key_pem(key),
             "other": _key_pem(other), "locked": _key_pem(key, b"a passphrase"),
             "junk": b"this is not a certificate\n"}
    paths = {}
    for label, data in files.items():
        paths[label] = folder / f"{label}.pem"
        paths[label].write_bytes(data)
    paths["both"] = folder / "both.pem"                   # certificate and key in one file
    paths["both"].write_bytes(files["cert"] + files["key"])
    return paths


# --- the files ----------------------------------------------------------------------------------

def test_a_certificate_and_its_key_make_a_server_context(pem):
    for context in (tls_context(str(pem["cert"]), str(pem["key"])), tls_context(str(pem["both"]))):
        assert isinstance(context, ssl.SSLContext) and context.minimum_version >= ssl.TLSVersion.TLSv1_2


def test_wrong_files_are_refused_saying_what_is_wrong(pem, tmp_path):
    cases = [((str(tmp_path / "none.pem"), str(pem["key"])), r"--certfile .*none\.pem': no such file"),
             ((str(pem["cert"]), str(tmp_path / "none.pem")), r"--keyfile .*none\.pem': no such file"),
             ((str(tmp_path), str(pem["key"])), r"--certfile .*: not a file"),
             ((str(pem["cert"]), str(pem["other"])), r"--keyfile .*other\.pem' is not the private key of "
                                                     r"--certfile .*cert\.pem'"),
             ((str(pem["junk"]), str(pem["key"])), r"must be a PEM certificate and its PEM private key"),
             ((str(pem["cert"]), str(pem["junk"])), r"must be a PEM certificate and its PEM private key"),
             ((str(pem["cert"]), str(pem["locked"])), r"the private key is encrypted"),
             ((str(pem["cert"]), None), r"must be a PEM certificate and its PEM private key")]
    for (certfile, keyfile), message in cases:
        with pytest.raises(ValueError, match=message):
            tls_context(certfile, keyfile)


def test_an_unreadable_file_is_refused(pem, tmp_path, monkeypatch):
    """A key file the server may not read (mode 0 for another user; the tests run as root, who reads
    any mode, so the refusal of the read itself is what the test makes)."""
    import explorer.web.server.tls as tls

    secret = tmp_path / "key.pem"
    secret.write_bytes(pem["key"].read_bytes())
    secret.chmod(0)

    def refused(path, *args, **kwargs):
        if str(path) == str(secret):
            raise PermissionError(13, "Permission denied", str(path))
        return open(path, *args, **kwargs)

    monkeypatch.setattr(tls, "open", refused, raising=False)
    with pytest.raises(ValueError, match=r"--keyfile .*: cannot be read \(Permission denied\)"):
        tls_context(str(pem["cert"]), str(secret))


@pytest.mark.parametrize("options, message", [
    (["--certfile", "/no/such/cert.pem"], "explorer serve: --certfile '/no/such/cert.pem': no such file"),
    (["--keyfile", "k.pem"], "explorer serve: --keyfile needs --certfile"),
])
def test_the_command_line_says_what_is_wrong_and_serves_nothing(options, message):
    result = subprocess.run([sys.executable, "-m", "explorer", "serve", "--port", "0", *options],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and message in result.stderr and result.stdout == ""


def test_a_mismatched_key_on_the_command_line(pem):
    result = subprocess.run([sys.executable, "-m", "explorer", "serve", "--port", "0", "--certfile",
                             str(pem["cert"]), "--keyfile", str(pem["other"])],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "is not the private key of --certfile" in result.stderr


# --- in Chromium --------------------------------------------------------------------------------

def open_https(browser, url: str, role: str):
    context = browser.new_context(viewport={"width": 1366, "height": 768}, ignore_https_errors=True)
    page = context.new_page()
    sockets: list[str] = []
    page.on("websocket", lambda ws: sockets.append(ws.url))
    response = page.goto(url)
    assert response is not None and response.status == 200 and page.url.startswith("https://")
    page.wait_for_function("r => document.documentElement.dataset.role === r", arg=role, timeout=60_000)
    settle(page)
    assert on_screen(page).std() > 5                     # the views painted
    return context, sockets


@pytest.mark.browser
@pytest.mark.slow
def test_the_teachers_page_paints_over_https_and_wss(browser, pem):
    srv = start_server("--certfile", str(pem["cert"]), "--keyfile", str(pem["key"]), "--base-url", "/tls/")
    try:
        assert srv.first_line.startswith("https://127.0.0.1:") and srv.url.endswith("/tls/")
        assert f"students open {srv.url} " in srv.lines[1]
        context, sockets = open_https(browser, srv.teacher_url, "teacher")
        context.close()
        assert sockets and all(url.startswith(f"wss://{srv.url[len('https://'):]}") for url in sockets)
    finally:
        srv.stop()


@pytest.mark.browser
@pytest.mark.slow
def test_a_students_explorer_paints_over_wss_to_its_own_port(browser, pem):
    srv = start_server("--sessions", "1", "--certfile", str(pem["both"]))
    try:
        assert srv.first_line.startswith("https://")
        context, sockets = open_https(browser, srv.student_url, "student")
        context.close()
        port = srv.url.rsplit(":", 1)[1].rstrip("/")
        own = [url.startswith("wss://127.0.0.1:") and f":{port}/" not in url for url in sockets]
        # its own process's port, not the class's
        assert sockets and all(own)
    finally:
        srv.stop()
