"""Per-stage times of the renderer: 512² frames of a sphere at ~1k, ~20k and ~200k triangles.

    python -m explorer.benchmarks.render [--repeat N] [--size W H]

For every mesh and shading frequency (flat, vertex, pixel) the UI's two paths are timed:

- **new camera** (orbiting): the visibility buffer is drawn — by each rasteriser in turn
  (``--raster``: the compiled z-buffer "numba", the default, and VTK's "vtk") — the renderer
  reconstructs points and normals and shades both models (Phong and Blinn-Phong) —
  ``Renderer.render_models``;
- **h slider** (the exponent h changed, camera unchanged): only the lighting, evaluated again
  for both models ("re-shade");
- **k_s slider** (a colour changed, camera unchanged): the renderer re-uses the terms' weights of
  the frame before and only re-colours ("re-colour").

The scene: two point lights with distance compensation, a local viewer, the default material.
Each repeat moves the camera a little (so nothing is cached on the camera path); the cases are
interleaved round-robin so that load from other processes spreads evenly.  Stage columns are
medians of ``Frame.timings`` ("shade" adds both models' shares); "frame" is the median wall time
of the whole call for both models, with the fastest repeat — on a shared machine the closest to
the uncontended cost.  The per-pixel stages run in bands, one per core (``--workers``); the last
table compares one worker with all of them on the per-pixel case, interleaved.  The goal for
that case is a ratio, measured by ``python -m explorer.benchmarks.compiled``: at most 1.5× a
compiled one-thread reference pipeline, interleaved in one run.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np

import explorer as ex
from explorer.benchmarks.shade import machine
from explorer.renderer.render import Renderer
from explorer.renderer.zbuffer import RASTERS

#: sphere resolution → triangles: 24 → 1 056, 100 → 19 600, 318 → 200 976
RESOLUTIONS = (24, 100, 318)
SHADINGS = ("flat", "vertex", "pixel")
MODELS = ("phong", "blinn-phong")
CASE = "per-pixel frame, both models, 2 lights, ~20k triangles, 512²"


def scene(resolution: int) -> ex.Scene:
    lights = (ex.PointLight((3, 3, 5), attenuation=(1.0, 0.05, 0.01)),
              ex.PointLight((-3, 1, 4), intensity=0.6, attenuation=(1.0, 0.05, 0.01)))
    return ex.Scene(mesh=ex.MeshSpec("sphere", resolution), lights=lights,
                    camera=ex.Camera(position=(0.5, 2.0, 4.5)))


def orbit(base: ex.Scene, step: int) -> ex.Scene:
    """The camera turned by ``step`` × 0.05° about view-up (a new visibility buffer)."""
    return base.with_(camera=base.camera.orbit(0.05 * step, 0.0))


def measure(repeat: int, size: tuple[int, int], workers: int | None = None,
            rasters: Sequence[str] = RASTERS) -> dict[tuple[int, str], dict[str, list[float]]]:
    """Per (resolution, shading): each stage's seconds, the new-camera frame once per rasteriser
    (keys "raster numba", "frame vtk", …; interleaved); the other stages with the last one."""
    renderers = {r: Renderer(workers=workers, raster=r) for r in rasters}
    scenes = {res: scene(res) for res in RESOLUTIONS}
    results: dict[tuple[int, str], dict[str, list[float]]] = {}
    cases = [(res, sh) for res in RESOLUTIONS for sh in SHADINGS]
    for res, sh in cases:                                       # warm-up: meshes, tables, first frame
        for renderer in renderers.values():
            renderer.render_models(orbit(scenes[res], -1 - len(results)), MODELS, sh, size)
        results[(res, sh)] = {f"{k} {r}": [] for k in ("raster", "raster_render", "readback", "frame")
                              for r in rasters} | {k: [] for k in ("reconstruct", "shade", "recolour",
                                                                    "reshade")}
    for step in range(repeat):
        for i, (res, sh) in enumerate(cases):
            r = results[(res, sh)]
            s = orbit(scenes[res], step * len(cases) + i)        # a camera no case has seen
            for name, renderer in renderers.items():
                t0 = time.perf_counter()
                frames = renderer.render_models(s, MODELS, sh, size)
                r[f"frame {name}"].append(time.perf_counter() - t0)
                first = frames[MODELS[0]].timings
                for key in ("raster", "raster_render", "readback"):
                    r[f"{key} {name}"].append(first.get(key, 0.0))
            r["reconstruct"].append(first.get("reconstruct", 0.0))
            r["shade"].append(sum(f.timings["shade"] for f in frames.values()))
            for key, material in (("recolour", s.material.with_(ks=0.2 + 0.01 * (step % 10))),
                                  ("reshade", s.material.with_(shininess=40.0 + (step % 10)))):
                t0 = time.perf_counter()
                renderer.render_models(s.with_(material=material), MODELS, sh, size)
                r[key].append(time.perf_counter() - t0)
    for renderer in renderers.values():
        renderer.close()
    return results


def threads(repeat: int, size: tuple[int, int], workers: int | None) -> list[str]:
    """The per-pixel case (~20k triangles) with 1 worker and with ``workers``, interleaved."""
    renderers = {1: Renderer(workers=1), "all": Renderer(workers=workers)}
    base = scene(100)
    times: dict[object, dict[str, list[float]]] = {k: {"frame": [], "h slider": []} for k in renderers}
    for r in renderers.values():
        r.render_models(orbit(base, -1), MODELS, "pixel", size)
    for step in range(repeat):
        for k, r in renderers.items():
            s = orbit(base, 1000 + step)
            t0 = time.perf_counter()
            r.render_models(s, MODELS, "pixel", size)
            times[k]["frame"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            r.render_models(s.with_(material=s.material.with_(shininess=40.0 + (step % 10))), MODELS,
                            "pixel", size)
            times[k]["h slider"].append(time.perf_counter() - t0)
    n = renderers["all"].bands.workers
    for r in renderers.values():
        r.close()
    med = {k: {m: 1e3 * float(np.median(v)) for m, v in t.items()} for k, t in times.items()}
    return [f"| per-pixel, ~20k triangles | 1 worker | {n} workers | ratio |", "|---|---:|---:|---:|",
            *(f"| {m} | {med[1][m]:.1f} | {med['all'][m]:.1f} | {med['all'][m] / med[1][m]:.2f} |"
              for m in ("frame", "h slider"))]


def table(results: dict[tuple[int, str], dict[str, list[float]]], rasters: Sequence[str]) -> list[str]:
    """Medians (ms); the raster and frame columns once per rasteriser, the rest with the last."""
    heads = [*(f"raster {r} (draw + readback)" for r in rasters), "reconstruct", "shade (2 models)",
             *(f"**frame, new camera**, {r} (min)" for r in rasters), "h slider (re-shade)",
             "k_s slider (re-colour)"]
    lines = ["| triangles | shading | " + " | ".join(heads) + " |",
             "|---:|---|" + "---:|" * len(heads)]
    for (res, sh), r in results.items():
        ms = {k: 1e3 * float(np.median(v)) for k, v in r.items()}
        cells = [*(f"{ms[f'raster {n}']:.1f} ({ms[f'raster_render {n}']:.1f} + {ms[f'readback {n}']:.1f})"
                   for n in rasters), f"{ms['reconstruct']:.1f}", f"{ms['shade']:.1f}",
                 *(f"**{ms[f'frame {n}']:.1f}** ({1e3 * min(r[f'frame {n}']):.1f})" for n in rasters),
                 f"{ms['reshade']:.1f}", f"{ms['recolour']:.1f}"]
        lines.append(f"| {2 * res * (res - 2):,} | {sh} | " + " | ".join(cells) + " |")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.render",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15, help="timed frames per case (default: 15)")
    parser.add_argument("--workers", type=int, default=None,
                        help="threads for the per-pixel stages (default: every available core)")
    parser.add_argument("--size", type=int, nargs=2, default=(512, 512), metavar=("W", "H"),
                        help="window size (default: 512 512)")
    parser.add_argument("--raster", nargs="+", choices=RASTERS, default=list(RASTERS),
                        help="rasterisers to time, interleaved (default: numba vtk)")
    args = parser.parse_args(argv)
    if args.repeat < 1 or min(args.size) < 16 or (args.workers is not None and args.workers < 1):
        parser.error("--repeat and --workers must be >= 1 and the size at least 16 × 16")
    results = measure(args.repeat, tuple(args.size), args.workers, args.raster)
    print(f"renderer, {args.size[0]}×{args.size[1]}, sphere, 2 point lights, local viewer, "
          f"Phong + Blinn-Phong, medians of {args.repeat} frames, milliseconds\n")
    print("\n".join(table(results, args.raster)))
    pixel_20k = 1e3 * float(np.median(results[(100, "pixel")][f"frame {args.raster[0]}"]))
    best = 1e3 * min(results[(100, "pixel")][f"frame {args.raster[0]}"])
    print(f"\n{CASE}, {args.raster[0]} raster: median {pixel_20k:.1f} ms, fastest {best:.1f} ms "
          "(its goal, a ratio: python -m explorer.benchmarks.compiled)")
    print("\nthreads (medians, ms):\n")
    print("\n".join(threads(args.repeat, tuple(args.size), args.workers)))
    print(f"machine: {machine()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
