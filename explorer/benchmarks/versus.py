"""This code against another checkout of it, interleaved: frame and slider times per shading mode.

    python -m explorer.benchmarks.versus OTHER_DIR [--rounds 3] [--frames 15] [--resolution 100]

``OTHER_DIR`` is another checkout of the repository (for example ``git worktree add /tmp/old
<commit>``).  Each round runs one process per code, the other code first, each rendering the
benchmark scene (:func:`explorer.benchmarks.render.scene`; ``--resolution`` 100 = 19,600
triangles) flat, per vertex and per pixel, both models, 512², ``--frames`` new cameras each,
and after each camera move a slider move.  Alternating processes spreads the machine's drifting
speed over both codes; the table gives each round's medians and the range of the new/old ratios.
The child processes only use what the renderer has had since its first version
(``Renderer.render_models``, ``Scene.with_``), so older checkouts can be measured too.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

#: What each child process runs (with the code under test first on sys.path).
CHILD = r"""
import json, sys, time
import numpy as np
from explorer.benchmarks.render import MODELS, orbit, scene
from explorer import Renderer          # public in every version, wherever its module lives

resolution, frames = int(sys.argv[1]), int(sys.argv[2])
renderer, base = Renderer(), scene(resolution)
shadings = ("flat", "vertex", "pixel")
for shading in shadings:                               # warm-up: mesh, tables, compiled loops
    renderer.render_models(orbit(base, -1), MODELS, shading, (512, 512))
times = {s: {"frame": [], "slider": []} for s in shadings}
for i in range(frames):
    for k, shading in enumerate(shadings):
        moved = orbit(base, 3 * i + k)                 # a camera no frame has used
        t0 = time.perf_counter()
        renderer.render_models(moved, MODELS, shading, (512, 512))
        times[shading]["frame"].append(time.perf_counter() - t0)
        slider = moved.with_(material=moved.material.with_(ks=0.2 + 0.01 * (i % 10)))
        t0 = time.perf_counter()
        renderer.render_models(slider, MODELS, shading, (512, 512))
        times[shading]["slider"].append(time.perf_counter() - t0)
renderer.close()
print(json.dumps({s: {m: 1e3 * float(np.median(v)) for m, v in t.items()} for s, t in times.items()}))
"""


def run_child(code_dir: Path, resolution: int, frames: int) -> dict[str, dict[str, float]]:
    """Medians (ms) per shading and path from one process running the code in ``code_dir``."""
    env = {**os.environ, "PYTHONPATH": str(code_dir)}
    out = subprocess.run([sys.executable, "-c", CHILD, str(resolution), str(frames)], env=env,
                         cwd=code_dir, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def table(rounds: list[dict[str, dict[str, dict[str, float]]]]) -> list[str]:
    lines = ["| shading | frame, old → new (ms) | ratio | slider, old → new (ms) | ratio |",
             "|---|---|---:|---|---:|"]
    for shading in ("flat", "vertex", "pixel"):
        cells = []
        for path in ("frame", "slider"):
            pairs = [(r["old"][shading][path], r["new"][shading][path]) for r in rounds]
            ratios = [new / old for old, new in pairs]
            cells += [", ".join(f"{old:.1f} → {new:.1f}" for old, new in pairs),
                      f"{min(ratios):.2f}–{max(ratios):.2f}"]
        lines.append(f"| {shading} | " + " | ".join(cells) + " |")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.versus",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("other", type=Path, help="another checkout of the repository (the 'old' code)")
    parser.add_argument("--rounds", type=int, default=3, help="alternating rounds (default 3)")
    parser.add_argument("--frames", type=int, default=15, help="new cameras per mode per round (default 15)")
    parser.add_argument("--resolution", type=int, default=100,
                        help="sphere resolution of the benchmark scene (default 100: 19,600 triangles)")
    args = parser.parse_args(argv)
    here = Path(__file__).resolve().parents[2]
    if not (args.other / "explorer" / "benchmarks" / "render.py").is_file():
        parser.error(f"{args.other} is not a checkout of this repository (no explorer/benchmarks/render.py)")
    if not (1 <= args.rounds <= 20 and 1 <= args.frames <= 200 and 3 <= args.resolution <= 400):
        parser.error("--rounds must be in [1, 20], --frames in [1, 200], --resolution in [3, 400]")
    rounds = []
    for i in range(args.rounds):
        old = run_child(args.other.resolve(), args.resolution, args.frames)
        new = run_child(here, args.resolution, args.frames)
        rounds.append({"old": old, "new": new})
        print(f"round {i + 1}: old {json.dumps(old)}\n         new {json.dumps(new)}", flush=True)
    from .shade import machine

    print(f"\nold: {args.other.resolve()}, new: {here}; sphere resolution {args.resolution}, "
          f"512², both models, medians of {args.frames} frames per round\n")
    print("\n".join(table(rounds)))
    print(f"machine: {machine()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
