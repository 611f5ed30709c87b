"""The study's PNG plots (matplotlib's Agg backend through ``Figure``; pyplot is never imported).

- ``frontier.png`` — mean (solid) and p99 (dashed) error in 8-bit levels against time per frame,
  one curve per shading mode, one panel per surface; horizontal bars span min–max of the frames;
- ``models.png`` — Phong vs Blinn-Phong shading time, with and without Blinn's constant h;
- ``savings.png`` — shading time of each simplification against the full computation;
- ``growth.png`` — frame time against triangles (the crossover), and shading time against the
  number of points shaded (vertices for per-vertex, covered pixels for per-pixel);
- ``vtk.png`` — VTK's own lighting next to ours and their difference.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from .rows import SHADING_NAMES, crossover

COLORS = {"flat": "#d95f02", "vertex": "#7570b3", "pixel": "#1b9e77"}
DPI = 100


def write_plots(result: Any, out_dir: str) -> list[str]:
    """Every plot whose section has rows; returns the paths written."""
    recs = result.records
    paths = []
    for name, draw, section in (("frontier", frontier_plot, "frontier"),
                                ("models", models_plot, "models"),
                                ("savings", savings_plot, "savings"),
                                ("growth", growth_plot, "frontier"),
                                ("vtk", vtk_plot, "vtk")):
        if not any(r["section"] == section for r in recs):
            continue
        fig = draw(recs) if name != "vtk" else draw(recs, getattr(result, "images", {}))
        path = os.path.join(out_dir, f"{name}.png")
        save_small_png(fig, path)
        paths.append(path)
    return paths


def save_small_png(fig: Any, path: str, colors: int = 256) -> None:
    """Save ``fig`` as a palette PNG (≤ ``colors`` colours): a third of the bytes of RGBA, the
    same look — the study's plots are committed to the repository."""
    import io

    from PIL import Image

    buffer = io.BytesIO()
    fig.savefig(buffer, dpi=DPI, format="png")
    buffer.seek(0)
    with Image.open(buffer) as image:
        image.convert("RGB").quantize(colors=colors).save(path, format="PNG", optimize=True)


def _figure(width: float, height: float) -> Any:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _log_axes(ax: Any, x: bool = True, y: bool = True, wide_x: bool = False) -> None:
    """Log scales with plain tick labels (10, 20, 50, 1k, 20k — not 10^1, 2×10^4).

    ``wide_x``: the x axis spans many decades — label powers of ten only.
    """
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    plain = FuncFormatter(lambda value, _: _short(value) if value >= 1000 else f"{value:.4g}")
    for on, axis, scale, wide in ((x, ax.xaxis, ax.set_xscale, wide_x),
                                  (y, ax.yaxis, ax.set_yscale, False)):
        if on:
            scale("log")
            axis.set_major_locator(LogLocator(base=10, subs=(1.0,) if wide else (1.0, 2.0, 5.0)))
            axis.set_major_formatter(plain)
            axis.set_minor_formatter(NullFormatter())


def _spread(rows: Sequence[dict[str, Any]], key: str) -> tuple[np.ndarray, np.ndarray]:
    """Median and (below, above) distances to min/max, for error bars."""
    med = np.array([r[key] for r in rows], dtype=float)
    lo = np.array([r[f"{key}_min"] for r in rows], dtype=float)
    hi = np.array([r[f"{key}_max"] for r in rows], dtype=float)
    return med, np.vstack([med - lo, hi - med])


def frontier_plot(recs: Sequence[dict[str, Any]]) -> Any:
    rows = [r for r in recs if r["section"] == "frontier"]
    surfaces = list(dict.fromkeys(r["surface"] for r in rows))
    fig = _figure(5.0 * len(surfaces), 4.2)
    axes = fig.subplots(1, len(surfaces), squeeze=False)[0]
    for ax, surface in zip(axes, surfaces, strict=False):
        for shading in ("flat", "vertex", "pixel"):
            curve = sorted((r for r in rows if r["surface"] == surface and r["shading"] == shading),
                           key=lambda r: r["triangles"])
            if not curve:
                continue
            t, terr = _spread(curve, "frame_ms")
            mean = np.maximum([r["err_mean"] for r in curve], 1e-3)
            p99 = np.maximum([r["err_p99"] for r in curve], 1e-3)
            color = COLORS[shading]
            ax.errorbar(t, mean, xerr=terr, color=color, marker="o", ms=4, capsize=2,
                        label=f"{SHADING_NAMES[shading]} (mean)")
            ax.plot(t, p99, color=color, ls="--", lw=1, alpha=0.6, label=f"{SHADING_NAMES[shading]} (p99)")
            if shading == "vertex":
                for x, y, r in zip(t, mean, curve, strict=True):
                    ax.annotate(_short(r["triangles"]), (x, y), textcoords="offset points",
                                xytext=(4, 4), fontsize=7, color=color)
        _log_axes(ax)
        ax.set_xlabel("time per frame (ms, median; bars: min–max)")
        ax.set_ylabel("error vs analytic reference (8-bit levels)")
        ax.set_title(f"{surface}: accuracy vs time (labels: triangles)")
        ax.grid(True, which="both", alpha=0.25)
    axes[0].legend(fontsize=7, loc="best")
    return fig


def models_plot(recs: Sequence[dict[str, Any]]) -> Any:
    rows = [r for r in recs if r["section"] == "models"]
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    models = list(dict.fromkeys(r["model"] for r in rows))
    fig = _figure(8.0, 3.8)
    axes = fig.subplots(1, 2)
    width = 0.8 / max(len(models), 1)
    for ax, key, title in ((axes[0], "shade_ms", "shading stage"),
                           (axes[1], "frame_ms", "whole frame after a camera move")):
        for j, model in enumerate(models):
            sel = [next(r for r in rows if r["variant"] == v and r["model"] == model) for v in variants]
            med, err = _spread(sel, key)
            x = np.arange(len(variants)) + (j - (len(models) - 1) / 2) * width
            ax.bar(x, med, width, yerr=err, capsize=3, label=model,
                   color=["#1f78b4", "#33a02c"][j % 2])
        ax.set_xticks(np.arange(len(variants)), [_wrap(v) for v in variants], fontsize=8)
        ax.set_ylabel("ms (median; bars: min–max)")
        ax.set_title(title)
        ax.grid(True, axis="y", alpha=0.25)
    axes[0].legend(fontsize=8)
    return fig


def savings_plot(recs: Sequence[dict[str, Any]]) -> Any:
    rows = [r for r in recs if r["section"] == "savings"]
    full = next((r for r in rows if r["variant"] == "full computation"), rows[0])
    fig = _figure(7.5, 0.45 * len(rows) + 1.4)
    ax = fig.subplots()
    med, err = _spread(rows, "shade_ms")
    y = np.arange(len(rows))[::-1]
    ax.barh(y, med, xerr=err, capsize=3,
            color=["#999999" if r is full else "#1b9e77" for r in rows])
    for yy, m, above, r in zip(y, med, err[1], rows, strict=True):
        ratio = r.get("shade_ratio") or m / full["shade_ms"]
        ax.text(m + above, yy, f"  {ratio:.2f}× full", va="center", fontsize=8)
    ax.set_yticks(y, [r["variant"] for r in rows], fontsize=8)
    ax.set_xlabel("shading stage, ms (median; bars: min–max)")
    ax.set_title("what each simplification saves (per-pixel Blinn-Phong)")
    ax.set_xlim(0, float(np.max(med + err[1])) * 1.35)
    ax.grid(True, axis="x", alpha=0.25)
    return fig


def growth_plot(recs: Sequence[dict[str, Any]]) -> Any:
    front = [r for r in recs if r["section"] == "frontier" and r["surface"] == "sphere"]
    sweep = [r for r in recs if r["section"] == "growth"]
    fig = _figure(10.0, 4.0)
    left, right = fig.subplots(1, 2)
    for shading in ("flat", "vertex", "pixel"):
        curve = sorted((r for r in front if r["shading"] == shading), key=lambda r: r["triangles"])
        if curve:
            med, err = _spread(curve, "frame_ms")
            left.errorbar([r["triangles"] for r in curve], med, yerr=err, marker="o", ms=4,
                          capsize=2, color=COLORS[shading], label=SHADING_NAMES[shading])
    x = crossover(recs)
    if x is not None:
        left.axvline(x, color="k", ls=":", lw=1)
        left.annotate(f"crossover ≈ {_short(x)}", (x, 0.9), xycoords=("data", "axes fraction"),
                      xytext=(4, 0), textcoords="offset points", fontsize=8)
    _log_axes(left, wide_x=True)
    left.set_xlabel("triangles (sphere)")
    left.set_ylabel("time per frame, ms")
    size = f"{front[0]['width']}×{front[0]['height']}" if front else ""
    left.set_title(f"frame time vs mesh size at {size}")
    left.legend(fontsize=8)
    vertex = sorted((r for r in front if r["shading"] == "vertex"), key=lambda r: r["shaded_points"])
    pixel = sorted((r for r in sweep if r["shading"] == "pixel"), key=lambda r: r["shaded_points"])
    if vertex:
        med, err = _spread(vertex, "shade_ms")
        right.errorbar([r["shaded_points"] for r in vertex], med, yerr=err, marker="o", ms=4, capsize=2,
                       color=COLORS["vertex"], label="per-vertex: vs visible vertices (mesh sweep)")
    if pixel:
        med, err = _spread(pixel, "shade_ms")
        right.errorbar([r["shaded_points"] for r in pixel], med, yerr=err, marker="s", ms=4,
                       capsize=2, color=COLORS["pixel"], label="per-pixel: vs covered pixels (window sweep)")
    _log_axes(right, wide_x=True)
    right.set_xlabel("points lit (visible vertices, or covered pixels)")
    right.set_ylabel("shading stage, ms")
    right.set_title("shading stage vs points lit")
    right.legend(fontsize=8)
    for ax in (left, right):
        ax.grid(True, which="both", alpha=0.25)
    return fig


def vtk_plot(recs: Sequence[dict[str, Any]], images: dict[str, np.ndarray]) -> Any:
    rows = [r for r in recs if r["section"] == "vtk"]
    if not {"vtk", "ours", "diff"} <= set(images):
        fig = _figure(6.0, 3.5)
        ax = fig.subplots()
        med, err = _spread(rows, "frame_ms")
        ax.bar(range(len(rows)), med, yerr=err, capsize=3)
        ax.set_xticks(range(len(rows)), [f"{r['variant']}\n{_short(r['triangles'])}" for r in rows],
                      fontsize=7)
        ax.set_ylabel("time per frame, ms")
        return fig
    fig = _figure(11.0, 3.9)
    axes = fig.subplots(1, 3)
    axes[0].imshow(images["vtk"])
    axes[0].set_title("VTK's lighting (per fragment)", fontsize=9)
    axes[1].imshow(images["ours"])
    axes[1].set_title("ours: per-pixel Phong", fontsize=9)
    diff = images["diff"]
    im = axes[2].imshow(diff, cmap="magma", vmin=0, vmax=max(float(np.max(diff)), 1.0))
    axes[2].set_title("|VTK − ours| (8-bit levels, mean of R, G, B)", fontsize=9)
    fig.colorbar(im, ax=axes[2], fraction=0.046)
    for ax in axes:
        ax.set_axis_off()
    return fig


def _short(n: float) -> str:
    """12345 → '12k', 300000 → '300k', 1000 → '1k', 1500 → '1.5k', 48 → '48'."""
    if n >= 1e6:
        return f"{n / 1e6:.3g}M"
    if n >= 1e4:
        return f"{n / 1e3:.0f}k"
    if n >= 1e3:
        return f"{n / 1e3:.2g}k"
    return f"{n:.0f}"


def _wrap(text: str, width: int = 22) -> str:
    words, lines, line = text.split(), [], ""
    for w in words:
        if line and len(line) + 1 + len(w) > width:
            lines.append(line)
            line = w
        else:
            line = f"{line} {w}".strip()
    return "\n".join([*lines, line])
