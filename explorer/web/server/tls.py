"""TLS without a proxy: ``explorer serve --certfile FILE [--keyfile FILE]`` (Jupyter's names).

:func:`tls_context` reads the certificate (chain) and its private key, both PEM, into a server
``ssl.SSLContext`` (TLS 1.2 at least) and says clearly what is wrong with them: a file that is
missing or unreadable, one that is not PEM, a key that is not the certificate's, a key with a
passphrase.  :func:`serve_tls` hands the context to the aiohttp site wslink starts (wslink's
``ssl`` setting, which its own ``--ssl cert,key`` option fills).  The page is then
``https://…`` and trame's client opens its websocket with ``wss://`` (it takes the scheme from
the page's address).  In sessions mode every student's process is given the same files.
"""

from __future__ import annotations

import os
import ssl
from typing import Any


def _readable(option: str, path: str) -> str:
    """``path`` (absolute) if it is a file this process can read, else a ``ValueError`` saying why."""
    if not os.path.exists(path):
        raise ValueError(f"{option} {path!r}: no such file")
    if not os.path.isfile(path):
        raise ValueError(f"{option} {path!r}: not a file")
    try:
        with open(path, "rb") as f:
            f.read(1)
    except OSError as exc:
        raise ValueError(f"{option} {path!r}: cannot be read ({exc.strerror})") from None
    return os.path.abspath(path)


def _no_passphrase() -> str:
    raise ValueError("the private key is encrypted: give the explorer a key without a passphrase "
                     "(e.g. `openssl pkey -in KEY -out KEY.plain`)")


def tls_context(certfile: str, keyfile: str | None = None) -> ssl.SSLContext:
    """A server context for the PEM ``certfile`` and ``keyfile`` (None: the key is in ``certfile``).

    >>> tls_context("/no/such/cert.pem")
    Traceback (most recent call last):
    ...
    ValueError: --certfile '/no/such/cert.pem': no such file
    """
    certfile = _readable("--certfile", certfile)
    keyfile = None if keyfile is None else _readable("--keyfile", keyfile)
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.minimum_version = ssl.TLSVersion.TLSv1_2
    try:
        context.load_cert_chain(certfile, keyfile, password=_no_passphrase)
    except ssl.SSLError as exc:
        key = keyfile or certfile
        if exc.reason == "KEY_VALUES_MISMATCH":
            raise ValueError(f"--keyfile {key!r} is not the private key of --certfile {certfile!r}") from None
        raise ValueError(f"--certfile {certfile!r} and --keyfile {key!r} must be a PEM certificate and its "
                         f"PEM private key ({exc.reason or exc})") from None
    return context


def tls_arguments(certfile: str | None, keyfile: str | None) -> list[str]:
    """The options that give a student's process the same files (absolute paths, the server's own).

    >>> tls_arguments(None, None)
    []
    """
    if not certfile:
        return []
    args = ["--certfile", os.path.abspath(certfile)]
    return args + (["--keyfile", os.path.abspath(keyfile)] if keyfile else [])


def serve_tls(ws_server: Any, context: ssl.SSLContext | None) -> None:
    """Let wslink's aiohttp site speak TLS with ``context`` (trame's ``on_server_bind``; None: plain)."""
    if context is not None:
        ws_server.config["ssl"] = context
