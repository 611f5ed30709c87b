"""How fast the insight panels update: lobe plot, pixel probe, formula, in milliseconds per call.

    python -m explorer.benchmarks.insight [--repeat N]

The lobe plot (numbers + SVG) is meant to follow every slider move (goal: a few ms); the probe
runs on a click; the formula image on a change of the configuration — "cold" renders every
line through mathtext, "one line changed" is the usual slider case (the other lines come from
the per-line cache).  Cases are interleaved round-robin; the table gives median, min and max.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence

import numpy as np

import explorer as ex
from explorer.benchmarks.shade import machine
from explorer.insight import mathimage
from explorer.insight.formula import formula_image, formula_lines
from explorer.insight.lobe import lobe_curves, lobe_plot_png, lobe_plot_svg
from explorer.insight.probe import probe_point

SCENE = ex.Scene(material=ex.Material(shininess=50.0, fresnel=True),
                 lights=(ex.PointLight(position=(2.0, 3.0, 4.0), attenuation=(1.0, 0.1, 0.01)),
                         ex.DirectionalLight(direction=(1.0, -0.5, -1.0))),
                 view=ex.ViewOptions(blinn_exponent="matched"))


def cases() -> dict[str, Callable[[], object]]:
    material = SCENE.material
    curves = lobe_curves(material, 30.0)
    result = probe_point(SCENE, (0.1, 0.2, 0.9), (0.1, 0.2, 0.9), "blinn-phong")
    lines = formula_lines(SCENE, "blinn-phong", result)
    counter = iter(range(10**9))

    def cold() -> object:
        mathimage._line_svg.cache_clear()
        return formula_image(lines)

    def one_line_changed() -> object:
        changed = [*lines[:-1], lines[-1] + f" ({next(counter)})"]     # a line never seen before
        return formula_image(changed)

    return {
        "lobe_curves (361 samples + half-max widths)": lambda: lobe_curves(material, 30.0),
        "lobe_curves + lobe_plot_svg (the live path)":
            lambda: lobe_plot_svg(lobe_curves(material, 30.0)),
        "lobe_plot_png (matplotlib)": lambda: lobe_plot_png(curves),
        "probe_point, 2 lights": lambda: probe_point(SCENE, (0.1, 0.2, 0.9), (0.1, 0.2, 0.9),
                                                     "blinn-phong"),
        "formula_lines with a probe": lambda: formula_lines(SCENE, "blinn-phong", result),
        f"formula_image SVG, cold ({len(lines)} lines)": cold,
        "formula_image SVG, one line changed": one_line_changed,
    }


def measure(calls: dict[str, Callable[[], object]], repeat: int) -> dict[str, list[float]]:
    """Seconds per call, ``repeat`` times each, interleaved, after one warm-up call each."""
    for call in calls.values():
        call()
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(repeat):
        for name, call in calls.items():
            start = time.perf_counter()
            call()
            times[name].append(time.perf_counter() - start)
    return times


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.insight",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15, help="timed calls per case (default: 15)")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat must be >= 1")
    calls = cases()
    times = measure(calls, args.repeat)
    print(f"insight panels, {args.repeat} repeats (goal: lobe plot a few ms per slider move)\n")
    print("| case | median ms | min | max |\n|---|---:|---:|---:|")
    for name, t in times.items():
        ms = np.array(t) * 1e3
        print(f"| {name} | {np.median(ms):.2f} | {ms.min():.2f} | {ms.max():.2f} |")
    print(f"\nmachine: {machine()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
