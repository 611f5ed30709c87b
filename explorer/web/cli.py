"""``explorer serve``: start the web explorer.

    explorer serve                      # http://127.0.0.1:8080/
    explorer serve --port 0             # a free port; the line "serving on http://…" names it
    explorer serve --host 0.0.0.0       # reachable from other machines (an explicit choice)
    explorer serve --scene explorer/scenes/sphere.toml
    explorer serve --lessons my-lessons/   # add a teacher's lessons to the picker

The server runs until it is stopped (Ctrl-C or SIGTERM); it never opens a browser by itself and
has no idle timeout.  One server process has one shared state: every tab shows the same scene.
"""

from __future__ import annotations

import argparse
import os
import sys


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"port must be a whole number in [0, 65535], got {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port must be a whole number in [0, 65535], got {text!r}")
    return port


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``explorer serve``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = ("One server process has one shared state: every browser tab shows and changes the\n"
                     "same scene. The server runs until Ctrl-C or SIGTERM.")
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to bind (default 127.0.0.1: this machine only; 0.0.0.0 opens it "
                             "to the network)")
    parser.add_argument("--port", type=_port, default=8080,
                        help="port to listen on (default 8080; 0 picks a free one and prints it)")
    parser.add_argument("--scene", metavar="SCENE",
                        help="open with this scene (a .toml scene file or a PNG with an embedded scene)")
    parser.add_argument("--lessons", action="append", default=[], metavar="DIR",
                        help="a folder of extra lesson files for the lesson picker (repeatable)")
    parser.add_argument("--no-browser", action="store_true",
                        help="accepted for compatibility: the explorer never opens a browser itself")


def _load(path: str):  # noqa: ANN202 - explorer.Scene, imported lazily
    from ..export.cli import load_source

    return load_source(path)[0]


def run(args: argparse.Namespace) -> int:
    """Start the server (blocks until it is stopped). Returns 0, or 2 for a bad --scene."""
    scene = None
    if args.scene:
        try:
            scene = _load(args.scene)
        except ValueError as exc:
            print(f"explorer serve: {exc}", file=sys.stderr)
            return 2
    for folder in args.lessons:
        if not os.path.isdir(folder):
            print(f"explorer serve: --lessons {folder!r} is not a folder", file=sys.stderr)
            return 2
    # trame parses sys.argv itself unless TRAME_ARGS is set: keep our options to ourselves
    os.environ.setdefault("TRAME_ARGS", "")
    from trame.app import get_server

    from .app import App
    from .state import StateError

    server = get_server("lighting-explorer", client_type="vue3")
    try:
        app = App(server, scene=scene, lessons_dirs=args.lessons)
    except StateError as exc:
        print(f"explorer serve: {args.scene}: {exc}", file=sys.stderr)
        return 2
    try:
        server.start(host=args.host, port=args.port, open_browser=False, show_connection_info=False,
                     timeout=0, disable_logging=True)
    finally:
        app.session.close()
    return 0
