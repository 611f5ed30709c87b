"""The study's report: a Markdown page, one CSV table and the PNG plots, with a header saying where.

:func:`write_report` takes a :class:`~explorer.study.runner.StudyResult` and writes, into one
folder,

- ``report.md`` — machine, versions, date and command line; how frames were timed; one table and
  one plot per question of the study;
- ``results.csv`` — every measured row (all sections, one column set, see :data:`COLUMNS`);
- ``frontier.png``, ``models.png``, ``savings.png``, ``growth.png``, ``vtk.png`` — see
  :mod:`explorer.study.plots`.

Times are medians over repeated frames, written "median (min–max)" in milliseconds; errors are
in 8-bit levels (1 level = 1/255 of full scale) of |ΔE| = (|ΔR| + |ΔG| + |ΔB|)/3 on the linear,
unclamped image (:func:`explorer.renderer.compare.compare`), over pixels both images cover.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Sequence
from typing import Any

from .rows import SHADING_NAMES, crossover, unique

#: The CSV's columns, in order (a row leaves out what its section does not measure).
COLUMNS: tuple[str, ...] = (
    "section", "surface", "variant", "shading", "model", "resolution", "triangles", "vertices",
    "width", "height", "covered_pixels", "shaded_points", "repeats",
    "frame_ms", "frame_ms_min", "frame_ms_max", "shade_ms", "shade_ms_min", "shade_ms_max",
    "reshade_ms", "reshade_ms_min", "reshade_ms_max", "vs", "frame_ratio", "shade_ratio",
    "reshade_ratio", "err_mean", "err_p99", "err_max")


MEASURES = """\
**What is timed.** *Frame* = one `Renderer.render` call after the camera moved (a new camera
position each repeat, orbiting the object by a fraction of a degree): the visibility buffer drawn
(the compiled z-buffer, `explorer/renderer/zbuffer.py`), reconstruction of points and normals,
shading, image — what the explorer pays while the user drags the view. *Shade* = the renderer's own
`frame.timings["shade"]` in those frames. *Re-shade* = a whole `render` call after only the exponent
h changed (same camera: the renderer reuses its visibility buffer and per-pixel geometry and
evaluates the lighting again) — what a move of the h slider or of a light costs; a colour slider
(k_d, C_d, a light's intensity) costs less, because the renderer then re-uses the terms' weights and
only re-colours. Each figure is the median over the repeated frames, with (min–max).

**What the error is.** Per pixel |ΔE| = (|ΔR| + |ΔG| + |ΔB|)/3 between the frame and the
reference, on the linear, unclamped values (`explorer.renderer.compare`), in 8-bit levels (1 level = 1/255
of full white), over the pixels both cover; *mean*, *p99* (99th percentile: the worst 1 % of
pixels, i.e. edges of highlights) and *max*."""


def write_report(result: Any, out_dir: str) -> list[str]:
    """Write ``report.md``, ``results.csv`` and the plots into ``out_dir``; return the paths."""
    from . import plots

    os.makedirs(out_dir, exist_ok=True)
    paths = [write_csv(result.records, os.path.join(out_dir, "results.csv"))]
    paths += plots.write_plots(result, out_dir)
    md = os.path.join(out_dir, "report.md")
    with open(md, "w", encoding="utf-8") as f:
        f.write(markdown(result, [os.path.basename(p) for p in paths]))
    return [md, *paths]


def write_csv(records: Sequence[dict[str, Any]], path: str) -> str:
    """All rows into one CSV (:data:`COLUMNS`); an unknown key is refused, not silently dropped."""
    for r in records:
        extra = set(r) - set(COLUMNS)
        if extra:
            raise ValueError(f"record has columns the CSV does not know: {sorted(extra)}")
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS, restval="")
        writer.writeheader()
        for r in records:
            writer.writerow(r)
    return path


# --- Markdown ----------------------------------------------------------------------------------

def markdown(result: Any, files: Iterable[str] = ()) -> str:
    """The whole report as Markdown (images referenced by file name, next to the report)."""
    files = set(files)
    recs = result.records
    parts = [header(result.meta), MEASURES, ""]
    parts += [summary_section(recs), ""]
    parts += _section("1. The accuracy–time frontier", "frontier.png", files, FRONTIER_TEXT,
                      frontier_table(recs))
    parts += _section("2. Phong vs Blinn-Phong, with and without Blinn's constant h", "models.png",
                      files, models_text(recs), models_table(recs))
    parts += _section("3. Simulate only what the scene calls for", "savings.png", files,
                      SAVINGS_TEXT, savings_table(recs))
    parts += _section("4. How the cost grows", "growth.png", files, growth_text(recs),
                      growth_table(recs))
    parts += _section("5. Baseline: VTK's own lighting", "vtk.png", files,
                      VTK_TEXT + "\n\n" + result.meta.get("vtk_notes", ""), vtk_table(recs))
    return "\n".join(parts).rstrip() + "\n"


def header(meta: dict[str, Any]) -> str:
    """Title and the facts a reader needs to trust (or repeat) the numbers."""
    v = meta.get("versions", {})
    versions = ", ".join(f"{k} {v[k]}" for k in ("python", "numpy", "vtk", "pyvista", "matplotlib")
                         if k in v)
    return "\n".join([
        "# What accuracy costs in time", "",
        f"- **Command:** `{meta.get('command', 'explorer bench')}`",
        f"- **Date:** {meta.get('date', '?')}; the study took {meta.get('seconds', float('nan')):.0f} s",
        f"- **Machine:** {meta.get('cpu', '?')}, {meta.get('cores', '?')} cores "
        f"({meta.get('platform', '?')})",
        f"- **Versions:** {versions}",
        f"- **Frames:** {meta.get('width', '?')}×{meta.get('height', '?')} pixels, median of "
        f"{meta.get('repeats', '?')} frames per figure, taken in {meta.get('passes', 1)} sweep(s) over "
        "all cases" + (" (`--quick`)" if meta.get("quick") else ""),
        f"- **Load:** 1-minute load average {_load(meta.get('load'))} (start, end of the study) "
        "— other processes sharing the cores; ratios are paired per round to withstand it",
        f"- **Scene:** {meta.get('scene', '')}", ""])


def _load(load: Any) -> str:
    if not load or any(x is None for x in load):
        return "unknown"
    return f"{load[0]:.2f}, {load[1]:.2f}"


def _section(title: str, image: str, files: set[str], text: str, table: str) -> list[str]:
    out = [f"## {title}", "", text.strip(), ""]
    if image in files:
        out += [f"![{title}]({image})", ""]
    out += [table, ""]
    return out


FRONTIER_TEXT = """\
Error against the analytic reference (exact ray–surface intersection and exact normals per pixel,
same shading code) versus time per frame, one curve per shading mode, mesh resolution growing
along each curve.  A mode is worth using where its curve lies below and left of the others."""

MODELS_TEXT = """\
Both models on the same per-pixel frame.  With point lights and a local viewer l, v and
h = (l+v)/|l+v| change from pixel to pixel; with directional lights l is constant but v is not;
with directional lights and the viewer at infinity l and v are constant, so Blinn's h is computed
**once per light** (Blinn 1977) — Phong's r = 2n(n·l) − l still changes with n at every pixel.
How our core evaluates the two: Phong's r is never formed, r·v = 2(n·l)(n·v) − l·v from dot
products the diffuse term (n·l) and all lights (n·v) share; Blinn's n·h = (n·l + n·v)/√(2 + 2 l·v)
per pixel, or one dot product n·h per light when h is constant.  Blinn's 1977 saving was the
reflection vector r per pixel — which this formulation never computes."""


def models_text(recs: Sequence[dict[str, Any]]) -> str:
    """The section's text and, in words, what was measured."""
    rows = [r for r in recs if r["section"] == "models" and r["model"] == "blinn-phong"]
    said = [f"{_x(r.get('shade_ratio'))} with {r['variant']}" for r in rows]
    return MODELS_TEXT + ("\n\n**Measured:** Blinn-Phong's shading stage relative to Phong's "
                          "(paired ratios): " + "; ".join(said) + "." if said else "")

SAVINGS_TEXT = """\
The same per-pixel Blinn-Phong frame with one simplification at a time, against the full
computation (two point lights with distance compensation 1/(c1 + c2·d + c3·d²), local viewer).
The plan (`explorer.core.plan`) sees the simplification and skips the work: k_s = 0 → no E_s;
attenuation (1, 0, 0) → no 1/(c1 + c2·d + c3·d²) per pixel; a zero-intensity light → that
light is skipped; directional lights → l constant, no distance; and with the viewer at infinity
as well, Blinn's h is constant (computed once per light).  The two directional rows separate
what the constant l saves from what the constant h adds."""

VTK_TEXT = """\
The same scene drawn by PyVista/VTK's own OpenGL lighting (Mesa's software rasterizer on this
machine, no GPU), at the same size: the baseline a user would otherwise pick.  Time = render +
read-back of the image, camera moved each frame.  The error columns here are VTK's pixel
difference to our per-pixel Phong (local viewer), in 8-bit levels over pixels both cover."""


def summary_section(recs: Sequence[dict[str, Any]]) -> str:
    """The key table: for each surface and mesh size, error and frame time per shading mode."""
    rows = [r for r in recs if r["section"] == "frontier"]
    if not rows:
        return ""
    lines = ["## Key table", "",
             "Mean / p99 error in 8-bit levels and time per frame (median, ms), Phong, "
             "two point lights, local viewer.", "",
             "| surface | triangles | flat | per-vertex | per-pixel |", "|---|---:|---|---|---|"]
    for surface in unique(r["surface"] for r in rows):
        by_res = [r for r in rows if r["surface"] == surface]
        for tri in unique(r["triangles"] for r in by_res):
            cells = []
            for s in ("flat", "vertex", "pixel"):
                r = next((x for x in by_res if x["triangles"] == tri and x["shading"] == s), None)
                cells.append("—" if r is None else
                             f"{_num(r['err_mean'])} / {_num(r['err_p99'])} lv · {r['frame_ms']:.1f} ms")
            lines.append(f"| {surface} | {tri:,} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def frontier_table(recs: Sequence[dict[str, Any]]) -> str:
    head = ("| surface | triangles | vertices | shading | frame ms | frame vs per-pixel | shade ms "
            "| re-shade ms | mean | p99 | max |\n|---|---:|---:|---|---|---:|---|---|---:|---:|---:|")
    body = [f"| {r['surface']} | {r['triangles']:,} | {r['vertices']:,} | {SHADING_NAMES[r['shading']]} "
            f"| {_t(r, 'frame')} | {_x(r.get('frame_ratio'))} | {_t(r, 'shade')} | {_t(r, 'reshade')} "
            f"| {_num(r['err_mean'])} | {_num(r['err_p99'])} | {_num(r['err_max'])} |"
            for r in recs if r["section"] == "frontier"]
    return "\n".join([head, *body]) + ("\n\nErrors in 8-bit levels.  *frame vs per-pixel*: median of "
                                        "the per-round ratios of frame times (the three shadings were "
                                        "timed round-robin).")


def models_table(recs: Sequence[dict[str, Any]]) -> str:
    rows = [r for r in recs if r["section"] == "models"]
    head = ("| lights and viewer | model | frame ms | shade ms | re-shade ms | shade vs Phong "
            "| re-shade vs Phong |\n|---|---|---|---|---|---:|---:|")
    body = [f"| {r['variant']} | {r['model']} | {_t(r, 'frame')} | {_t(r, 'shade')} | {_t(r, 'reshade')} "
            f"| {_x(r.get('shade_ratio'))} | {_x(r.get('reshade_ratio'))} |" for r in rows]
    return "\n".join([head, *body]) + PAIRED


def savings_table(recs: Sequence[dict[str, Any]]) -> str:
    rows = [r for r in recs if r["section"] == "savings"]
    head = ("| scene | frame ms | shade ms | re-shade ms | shade vs full | re-shade vs full "
            "| frame vs full |\n|---|---|---|---|---:|---:|---:|")
    body = [f"| {r['variant']} | {_t(r, 'frame')} | {_t(r, 'shade')} | {_t(r, 'reshade')} "
            f"| {_x(r.get('shade_ratio'))} | {_x(r.get('reshade_ratio'))} | {_x(r.get('frame_ratio'))} |"
            for r in rows]
    return "\n".join([head, *body]) + PAIRED


def growth_text(recs: Sequence[dict[str, Any]]) -> str:
    """The crossover, said in words."""
    text = ("Left: time per frame against triangles for the sphere (from section 1).  Right: the "
            "shading stage alone against the number of points shaded — the visible vertices for "
            "per-vertex (mesh sweep of section 1), the covered pixels for per-pixel (window sizes "
            "swept at a fixed mesh).  Per-pixel cost grows with the covered pixels; per-vertex "
            "cost with the mesh, above a floor: its shading stage also interpolates the vertex "
            "colours at every covered pixel.")
    size = _frontier_size(recs)
    for key, what in (("frame", "a whole frame"), ("shade", "the shading stage")):
        x = crossover(recs, measure=key)
        text += (f"\n\n**Crossover ({what}, {size}):** " + (
            f"per-vertex is no longer the cheaper mode above about **{x:,.0f} triangles** (the "
            "paired per-vertex/per-pixel time ratio crosses 1 there)."
            if x is not None else "per-vertex stays cheaper than per-pixel over the whole range measured."))
    return text


def growth_table(recs: Sequence[dict[str, Any]]) -> str:
    head = ("| shading | size | triangles | covered pixels | points shaded | frame ms | shade ms "
            "| frame vs per-pixel |\n|---|---|---:|---:|---:|---|---|---:|")
    body = [f"| {SHADING_NAMES[r['shading']]} | {r['width']}×{r['height']} | {r['triangles']:,} "
            f"| {r['covered_pixels']:,} | {r['shaded_points']:,} | {_t(r, 'frame')} | {_t(r, 'shade')} "
            f"| {_x(r.get('frame_ratio'))} |" for r in recs if r["section"] == "growth"]
    return "\n".join([head, *body]) + PAIRED


def vtk_table(recs: Sequence[dict[str, Any]]) -> str:
    head = ("| renderer | triangles | frame ms | frame vs ours | difference to ours: mean | p99 | max |\n"
            "|---|---:|---|---:|---:|---:|---:|")
    body = [f"| {r['variant']} | {r['triangles']:,} | {_t(r, 'frame')} | {_x(r.get('frame_ratio'))} "
            f"| {_num(r.get('err_mean'))} | {_num(r.get('err_p99'))} | {_num(r.get('err_max'))} |"
            for r in recs if r["section"] == "vtk"]
    return "\n".join([head, *body]) + PAIRED


# --- formatting --------------------------------------------------------------------------------

def _t(r: dict[str, Any], name: str) -> str:
    """``median (min–max)`` of a timing in ms, or — when the row does not have it."""
    if r.get(f"{name}_ms") in (None, ""):
        return "—"
    return f"{r[f'{name}_ms']:.1f} ({r[f'{name}_ms_min']:.1f}–{r[f'{name}_ms_max']:.1f})"


def _num(x: Any) -> str:
    if x in (None, ""):
        return "—"
    return f"{x:.3g}" if abs(x) < 100 else f"{x:.0f}"


def _x(ratio: float | None) -> str:
    """A ratio as ``0.62×`` (— when missing)."""
    return "—" if ratio in (None, "") else f"{ratio:.2f}×"


PAIRED = ("\n\nRatios (×): median over rounds of the per-round ratio — the compared cases were "
          "timed round-robin, one frame of each per round, so a burst of load from other "
          "processes slows both sides of a ratio.")


def _frontier_size(recs: Sequence[dict[str, Any]]) -> str:
    r = next((r for r in recs if r["section"] == "frontier"), None)
    return f"{r['width']}×{r['height']}" if r else "?"
