"""The ``explorer`` command: ``render``, ``serve``, ``bench`` and ``lessons`` sub-commands.

Each sub-command lives in its own module exposing ``add_arguments(parser)`` and ``run(args)``;
those modules import VTK, trame or matplotlib only inside ``run``, so ``explorer --help`` is quick.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: sub-command -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "render": ("explorer.export.cli", "render a scene (TOML or PNG with an embedded scene) to a PNG"),
    "serve": ("explorer.web.server.cli", "start the web explorer (binds 127.0.0.1 unless told otherwise)"),
    "bench": ("explorer.study.cli", "measure what accuracy costs in time; write tables and plots"),
    "lessons": ("explorer.lessons.cli", "list the lessons or export them as figures and handouts"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="explorer", description="Lighting Explorer: the Phong reflectance model, interactive.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        mod = importlib.import_module(module)
        p = sub.add_parser(name, help=help_text, description=help_text)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def _version() -> str:
    """The installed package's version (its metadata); ``explorer.__version__`` when run from a
    source tree that was never installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("lighting-explorer")
    except PackageNotFoundError:
        from . import __version__

        return __version__


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    return int(args._run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
