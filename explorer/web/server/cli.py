"""``explorer serve``: start the web explorer.

    explorer serve                      # prints http://127.0.0.1:8080/?token=…  (open that)
    explorer serve --port 0             # a free port, named in the printed URL
    explorer serve --host 0.0.0.0       # reachable from the classroom network (an explicit choice)
    explorer serve --token my-class-token --scene explorer/scenes/sphere.toml
    explorer serve --lessons my-lessons/   # add a teacher's lessons to the picker
    explorer serve --sessions 25        # a class: every student their own explorer
    explorer serve --base-url /class/   # everything under /class/ (behind a proxy that keeps the path)
    explorer serve --certfile c.pem --keyfile k.pem   # https:// and wss://, no proxy needed

The first line printed on stdout is the teacher's URL, ``http://HOST:PORT/?token=TOKEN``
(``https://`` with ``--certfile``, the path of ``--base-url`` after the port): the page opened
with it can change the scene.  With ``--sessions`` the second line names the students' address
and the class code.  Pages opened without the token follow it, view only
(see :mod:`explorer.web.server.access`).  The server runs until it is stopped (Ctrl-C or SIGTERM); it
never opens a browser by itself and has no idle timeout.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from ...export.cli import add_raster_argument


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"port must be a whole number in [0, 65535], got {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port must be a whole number in [0, 65535], got {text!r}")
    return port


def _token(text: str) -> str:
    from .access import check_token

    try:
        return check_token(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _origin(text: str) -> str:
    from .access import normalize_origin

    try:
        return normalize_origin(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _followers(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = -1
    if not 0 <= n <= 10_000:
        raise argparse.ArgumentTypeError(f"max followers must be a whole number in [0, 10000], got {text!r}")
    return n


def _sessions(text: str) -> int:
    from .classroom import MAX_SESSIONS

    n = int(text) if text.isdigit() else -1
    if not 1 <= n <= MAX_SESSIONS:
        raise argparse.ArgumentTypeError(f"sessions must be a whole number in [1, {MAX_SESSIONS}], "
                                         f"got {text!r}")
    return n


def _seconds(text: str) -> int:
    n = int(text) if text.isdigit() else -1
    if not 1 <= n <= 86_400:
        raise argparse.ArgumentTypeError(f"idle timeout must be whole seconds in [1, 86400], got {text!r}")
    return n


def _base_url(text: str) -> str:
    from .prefix import check_base_url

    try:
        return check_base_url(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _class_code(text: str) -> str:
    from .classcode import check_class_code

    try:
        return check_class_code(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``explorer serve``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = ("The first line printed is the teacher's URL (with the token). Pages opened without\n"
                     "the token follow the teacher's page, view only. The server runs until Ctrl-C or\n"
                     "SIGTERM. Beyond a classroom network use --certfile/--keyfile (TLS), or a reverse\n"
                     "proxy in front (HTTPS there; --base-url when it serves the explorer under a path).")
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to bind (default 127.0.0.1: this machine only; 0.0.0.0 opens it "
                             "to the network)")
    parser.add_argument("--port", type=_port, default=8080,
                        help="port to listen on (default 8080; 0 picks a free one and prints it)")
    parser.add_argument("--base-url", type=_base_url, default="/", metavar="/PATH/",
                        help="serve everything under this path (default /), e.g. /class/ behind a reverse "
                             "proxy that keeps the path; with --sessions the students' websockets still go "
                             "to their own ports, not through the proxy")
    parser.add_argument("--certfile", metavar="FILE",
                        help="serve over TLS (https:// and wss://) with this PEM certificate (chain)")
    parser.add_argument("--keyfile", metavar="FILE",
                        help="the PEM private key of --certfile (default: in the certificate's file)")
    parser.add_argument("--scene", metavar="SCENE",
                        help="open with this scene (a .toml scene file or a PNG with an embedded scene)")
    parser.add_argument("--lessons", action="append", default=[], metavar="DIR",
                        help="a folder of extra lesson files for the lesson picker (repeatable)")
    parser.add_argument("--token", type=_token, metavar="TOKEN",
                        help="the teacher's token (default: a new random one each start; 8-256 URL-safe "
                             "characters)")
    parser.add_argument("--allow-origin", type=_origin, action="append", default=[], metavar="ORIGIN",
                        help="also accept pages from this origin, e.g. https://proxy.example (a reverse "
                             "proxy; repeatable)")
    parser.add_argument("--max-followers", type=_followers, default=None, metavar="N",
                        help="followers at once (default 100); one more is refused")
    parser.add_argument("--sessions", type=_sessions, default=0, metavar="N",
                        help="a class of students: every page without the token gets its own explorer "
                             "(a process each, started by wslink's launcher), at most N at once")
    parser.add_argument("--class-code", type=_class_code, metavar="WORD",
                        help="with --sessions: a seat only for pages that know this code (default: a new "
                             "one each start, printed; 4-64 URL-safe characters); the token stays the "
                             "teacher's")
    parser.add_argument("--idle-timeout", type=_seconds, default=600, metavar="SECONDS",
                        help="with --sessions: a student's explorer ends after this long without use "
                             "(default 600), or soon after its page is closed")
    for hidden in ("--student-of", "--ticket"):       # how the launcher starts a student's explorer
        parser.add_argument(hidden, help=argparse.SUPPRESS)
    parser.add_argument("--class-port", type=_port, default=0, help=argparse.SUPPRESS)
    add_raster_argument(parser)
    parser.add_argument("--no-browser", action="store_true",
                        help="accepted for compatibility: the explorer never opens a browser itself")


def _load(path: str):  # noqa: ANN202 - explorer.Scene, imported lazily
    from ...export.cli import load_source

    return load_source(path)[0]


def _log_to_stderr() -> None:
    """The server's own notes (a refused connection, a bad message): one line each on stderr."""
    import logging

    logger = logging.getLogger("explorer")
    if not logger.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("explorer serve: %(message)s"))
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)
        logger.propagate = False


def _checked(args: argparse.Namespace) -> tuple[Any, Any]:
    """The scene of ``--scene`` and the TLS context of ``--certfile`` (each None when not given);
    a ``ValueError`` naming what is wrong with the files."""
    scene = _load(args.scene) if args.scene else None
    for folder in args.lessons:
        if not os.path.isdir(folder):
            raise ValueError(f"--lessons {folder!r} is not a folder")
    if args.class_code and not args.sessions and not args.student_of:
        raise ValueError("--class-code needs --sessions (it gives the students' seats)")
    if args.keyfile and not args.certfile:
        raise ValueError("--keyfile needs --certfile (the certificate it is the key of)")
    if not args.certfile:
        return scene, None
    from .tls import tls_context

    return scene, tls_context(args.certfile, args.keyfile)


def _bind(server: Any, base_url: str, tls: Any) -> None:
    """Where and how the web server listens: under ``base_url``, over TLS with ``tls`` (or plain)."""
    from .prefix import serve_under
    from .tls import serve_tls

    def bind(ws_server: Any) -> None:
        serve_tls(ws_server, tls)
        serve_under(ws_server, base_url)

    server.controller.on_server_bind.add(bind)


def run(args: argparse.Namespace) -> int:
    """Start the server (blocks until it is stopped). Returns 0, or 2 for a bad --scene, --lessons,
    --certfile or --keyfile."""
    if args.raster:                          # every Renderer of this server and its students' processes
        from ...renderer.zbuffer import RASTER_VARIABLE

        os.environ[RASTER_VARIABLE] = args.raster
    try:
        scene, tls = _checked(args)
    except ValueError as exc:
        print(f"explorer serve: {exc}", file=sys.stderr)
        return 2
    # trame parses sys.argv itself unless TRAME_ARGS is set: keep our options to ourselves
    os.environ.setdefault("TRAME_ARGS", "")
    from trame.app import get_server

    from ..session.state import StateError
    from .access import DEFAULT_MAX_FOLLOWERS, Access, new_token
    from .app import App
    from .httpguard import raise_open_files_limit
    from .tls import tls_arguments

    _log_to_stderr()
    raise_open_files_limit()       # a thousand half-open connections must not lock the class out
    os.environ["WSLINK_READY_MSG"] = ""      # wslink's own start-up note would follow our first line
    server = get_server("lighting-explorer", client_type="vue3")
    # a student's process serves only its websocket, on its own port: never under the base URL
    _bind(server, "/" if args.student_of else args.base_url, tls)
    if args.student_of:
        from .student import run_student

        return run_student(args)
    followers = DEFAULT_MAX_FOLLOWERS if args.max_followers is None else args.max_followers
    access = Access(args.token or new_token(), allowed_origins=tuple(args.allow_origin),
                    max_followers=0 if args.sessions else followers)
    classroom = None
    try:
        if args.sessions:
            from .classroom import Classroom, teacher_panels

            app = App(server, scene=scene, lessons_dirs=args.lessons, access=access, panels=teacher_panels())
            classroom = app.classroom = Classroom(app, access, sessions=args.sessions, host=args.host,
                                                  idle_timeout=args.idle_timeout, lessons_dirs=args.lessons,
                                                  extra_args=tls_arguments(args.certfile, args.keyfile),
                                                  class_code=args.class_code)
        else:
            app = App(server, scene=scene, lessons_dirs=args.lessons, access=access)
    except StateError as exc:
        print(f"explorer serve: {args.scene}: {exc}", file=sys.stderr)
        return 2
    app.base_url, app.scheme = args.base_url, "https" if tls else "http"
    try:
        server.start(host=args.host, port=args.port, open_browser=False, show_connection_info=False,
                     timeout=0, disable_logging=True)
    finally:
        if classroom is not None:
            classroom.close()        # every student's explorer ends with the class's server
        app.session.close()
    return 0
