"""Throughput of :func:`explorer.shade` in nanoseconds per point per light.

    python -m explorer.benchmarks.shade [--repeat N] [--points N]

The issue's case: 512×512 points on a unit sphere (normals = the radial direction), two point
lights with per-point distance compensation 1/(c1 + c2·d + c3·d²), a local viewer; for both
models.  Also: Blinn-Phong with a constant halfway vector (two directional lights, viewer at
infinity — Blinn's 1977 condition), the renderer's structure-of-arrays entry ``shade_columns``,
and the marginal cost of one more point light (slope between 1 and 4 lights, the most a scene holds).

Each case is timed ``--repeat`` times, the cases interleaved round-robin so that load from other
processes on a shared machine spreads evenly; the table gives the median with min and max.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence

import numpy as np

import explorer as ex
from explorer.core.integrated import shade_columns
from explorer.core.validation import check_point_columns

from ..core.limits import MAX_LIGHTS

EYE = (0.0, 0.0, 5.0)
ATTENUATION = (1.0, 0.05, 0.01)
LIGHT_POSITIONS = [(3.0, 3.0, 3.0), (-3.0, 2.0, 4.0), (0.0, -4.0, 3.0), (4.0, -1.0, 2.0),
                   (-2.0, -3.0, 4.0), (1.0, 4.0, 2.0), (-4.0, 0.0, 1.0), (2.0, 2.0, -4.0)]


def sphere(n_points: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n_points`` random points on the unit sphere; their normals are the points themselves."""
    p = np.random.default_rng(seed).normal(size=(n_points, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return p, p.copy()


def point_lights(count: int) -> list[ex.PointLight]:
    return [ex.PointLight(position=pos, intensity=0.7, attenuation=ATTENUATION)
            for pos in LIGHT_POSITIONS[:count]]


def cases(points: np.ndarray, normals: np.ndarray) -> dict[str, tuple[int, Callable[[], object]]]:
    """name → (number of lights, a call to time)."""
    mat = ex.Material()
    two = point_lights(2)
    directional = [ex.DirectionalLight(direction=(-1, -1, -1)), ex.DirectionalLight(direction=(1, -0.5, -1))]
    plan = ex.plan(mat, two, eye=EYE)
    position, normal = tuple(check_point_columns("points", points)), tuple(check_point_columns("n", normals))
    out: dict[str, tuple[int, Callable[[], object]]] = {
        "phong, 2 point lights, local viewer":
            (2, lambda: ex.shade(points, normals, mat, two, eye=EYE, model="phong")),
        "blinn-phong, 2 point lights, local viewer":
            (2, lambda: ex.shade(points, normals, mat, two, eye=EYE, model="blinn-phong")),
        "blinn-phong, 2 directional lights, viewer at infinity (h constant)":
            (2, lambda: ex.shade(points, normals, mat, directional, view_direction=(0, 0, -1),
                                 model="blinn-phong")),
        "phong via shade_columns (renderer path, no validation)":
            (2, lambda: shade_columns(plan, position, normal)),
    }
    for count in (1, MAX_LIGHTS):
        lights = point_lights(count)
        out[f"phong, {count} point light{'s' if count > 1 else ''}"] = (
            count, lambda lights=lights: ex.shade(points, normals, mat, lights, eye=EYE, model="phong"))
    return out


def measure(calls: dict[str, tuple[int, Callable[[], object]]], repeat: int) -> dict[str, list[float]]:
    """Seconds per call, ``repeat`` times each, cases interleaved; two warm-up calls each first."""
    for _, call in calls.values():
        call()
        call()
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(repeat):
        for name, (_, call) in calls.items():
            start = time.perf_counter()
            call()
            times[name].append(time.perf_counter() - start)
    return times


def machine() -> str:
    """CPU model, cores, versions, BLAS threads and the load: what the numbers depend on."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    load = " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"
    blas = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    return (f"{cpu}, {os.cpu_count()} cores ({usable} usable), Python {platform.python_version()}, "
            f"numpy {np.__version__}, OPENBLAS_NUM_THREADS={blas}, load average {load}")


def table(times: dict[str, list[float]], calls: dict[str, tuple[int, Callable[[], object]]],
          n_points: int) -> list[str]:
    def ns(name: str) -> np.ndarray:
        return np.array(times[name]) / (n_points * calls[name][0]) * 1e9

    lines = ["| case | median ns/point/light | min | max |", "|---|---:|---:|---:|"]
    for name in calls:
        t = ns(name)
        lines.append(f"| {name} | {np.median(t):.1f} | {t.min():.1f} | {t.max():.1f} |")
    # marginal cost of a light: (t(n lights) − t(1 light))/(n − 1), per repeat, then the median
    n = MAX_LIGHTS
    one, many = np.array(times["phong, 1 point light"]), np.array(times[f"phong, {n} point lights"])
    extra = (many - one) / (n - 1) / n_points * 1e9
    lines.append(f"| marginal cost of one more point light (phong; (t{n} − t1)/{n - 1}) "
                 f"| {np.median(extra):.1f} | {extra.min():.1f} | {extra.max():.1f} |")
    return lines


def ratios(times: dict[str, list[float]]) -> list[str]:
    """Ratios of medians (same number of lights in each pair)."""
    med = {name: float(np.median(t)) for name, t in times.items()}
    phong = med["phong, 2 point lights, local viewer"]
    blinn = med["blinn-phong, 2 point lights, local viewer"]
    constant = med["blinn-phong, 2 directional lights, viewer at infinity (h constant)"]
    columns = med["phong via shade_columns (renderer path, no validation)"]
    return [f"- blinn-phong / phong (2 point lights, local viewer): {blinn / phong:.2f}",
            f"- blinn-phong with h constant / with h per point: {constant / blinn:.2f}",
            f"- shade_columns / shade (what validation and the (N, 3) → columns transpose cost): "
            f"{columns / phong:.2f}"]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.shade",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15, help="timed calls per case (default: 15)")
    parser.add_argument("--points", type=int, default=512 * 512, help="points (default: 512×512)")
    args = parser.parse_args(argv)
    if args.repeat < 1 or args.points < 1:
        parser.error("--repeat and --points must be >= 1")
    points, normals = sphere(args.points)
    calls = cases(points, normals)
    times = measure(calls, args.repeat)
    print(f"`shade` throughput, {args.points} points, {args.repeat} repeats "
          f"(goal: <= 40 ns/point/light for 2 point lights)\n")
    print("\n".join(table(times, calls, args.points)))
    print("\nratios of medians:")
    print("\n".join(ratios(times)))
    print(f"\nmachine: {machine()}")
    print("note: OPENBLAS_NUM_THREADS only affects the small (terms × 3) colour product per block; "
          "set it to 1 on a busy shared machine to avoid BLAS threads competing for cores.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
