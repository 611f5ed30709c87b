"""``explorer bench [--quick] [--out DIR]``: measure what accuracy costs in time on this machine.

Runs the fixed study of :mod:`explorer.study.runner` with a progress bar on stderr and writes
``report.md``, ``results.csv`` and the PNG plots into ``--out`` (default ``./explorer-bench/``).
``--quick`` is the smoke-test study (smaller frames, fewer meshes and repeats: under a minute);
the full study takes a few minutes.  VTK and matplotlib load only inside :func:`run`.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys

DEFAULT_OUT = "explorer-bench"


def _repeats(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 100:
        raise argparse.ArgumentTypeError(f"repeats must be a whole number in [1, 100], got {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="the small study for CI smoke tests (under a minute)")
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                        help=f"folder for report.md, results.csv and the plots (default: ./{DEFAULT_OUT}/)")
    parser.add_argument("--repeats", type=_repeats, default=None, metavar="N",
                        help="frames per figure (default: 12, with --quick 3)")


def command_line(args: argparse.Namespace) -> str:
    """The command that reproduces this run, for the report's header."""
    words = ["explorer", "bench"]
    if args.quick:
        words.append("--quick")
    if args.repeats is not None:
        words += ["--repeats", str(args.repeats)]
    words += ["--out", args.out]
    return shlex.join(words)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from .progress import ProgressBar
    from .report import write_report
    from .runner import FULL, QUICK, run_study

    config = QUICK if args.quick else FULL
    if args.repeats is not None:
        config = replace(config, repeats=args.repeats, passes=min(config.passes, args.repeats))
    out = args.out
    if os.path.exists(out) and not os.path.isdir(out):
        print(f"explorer bench: --out {out!r} exists and is not a folder", file=sys.stderr)
        return 2
    print(f"explorer bench: {'quick' if config.quick else 'full'} study, "
          f"{config.size[0]}×{config.size[1]} frames, {config.repeats} repeats → {out}/", file=sys.stderr)
    bar = ProgressBar(config.steps())
    try:
        result = run_study(config, progress=bar.advance)
    finally:
        bar.close()
    result.meta["command"] = command_line(args)
    paths = write_report(result, out)
    for path in paths:
        print(path)
    return 0
