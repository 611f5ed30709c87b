"""Mathtext lines rendered offline to one SVG or PNG: matplotlib's own parser and fonts, no LaTeX.

Each line goes through :func:`matplotlib.mathtext.math_to_image` once and is cached, then the lines
are stacked: as nested ``<svg>`` elements (ids prefixed per line, so they stay unique) or as RGBA
rows of one PNG.  When a slider changes one number, only the lines that hold it are parsed again.
Nothing is fetched: the SVG draws glyphs as paths, the PNG is pixels.
"""

from __future__ import annotations

import base64
import functools
import io
import re
import threading
from collections.abc import Sequence

import numpy as np

FORMATS = ("svg", "png")

#: Vertical gap between two lines, in units of the font size.
LINE_GAP = 0.35

#: matplotlib's rcParams are global: one line at a time goes through mathtext (the web UI renders
#: from worker threads).
_MATHTEXT_LOCK = threading.Lock()


def formula_image(lines: Sequence[str], *, fontsize: float = 14, dpi: int = 100, fmt: str = "svg",
                  color: str = "#222222") -> bytes:
    """Render mathtext ``lines`` (see :func:`explorer.insight.formula.formula_lines`) to SVG or PNG.

    Offline: matplotlib's own mathtext parser and DejaVu fonts, no LaTeX, no network; SVG draws
    the glyphs as paths; the background is transparent.  Each line is rendered once and cached,
    so when a slider changes one number only the lines holding it are parsed again.  A string
    mathtext cannot parse raises ValueError.  (``dpi`` matters for PNG only; SVG is in points.)
    """
    if fmt not in FORMATS:
        raise ValueError(f"fmt must be one of {FORMATS!r}, got {fmt!r}")
    lines = _checked(lines, fontsize, dpi, color)
    if fmt == "svg":
        return _stack_svg([_line_svg(line, float(fontsize), color) for line in lines], float(fontsize))
    return _stack_png([_line_png(line, float(fontsize), dpi, color) for line in lines],
                      round(LINE_GAP * fontsize * dpi / 72.0))


def _checked(lines: Sequence[str], fontsize: float, dpi: int, color: str) -> list[str]:
    """The arguments of :func:`formula_image` checked (ValueError naming the wrong one); the lines
    with blank ones as one space (mathtext refuses an empty string)."""
    if isinstance(lines, str) or not all(isinstance(line, str) for line in lines):
        raise ValueError("lines must be a list of strings")
    if isinstance(fontsize, bool) or not isinstance(fontsize, (int, float)) or not 4 <= fontsize <= 96:
        raise ValueError(f"fontsize must be a number in [4, 96], got {fontsize!r}")
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not 20 <= dpi <= 600:
        raise ValueError(f"dpi must be a whole number in [20, 600], got {dpi!r}")
    if not isinstance(color, str) or not re.fullmatch(r"#[0-9a-fA-F]{6}|[a-z]{3,20}", color):
        raise ValueError(f"color must be '#rrggbb' or a colour name, got {color!r}")
    return [line if line.strip() else " " for line in lines] or [" "]


def _math_to_image(line: str, fontsize: float, dpi: int, fmt: str, color: str) -> bytes:
    """One line through matplotlib's mathtext (cropped to the line's own size)."""
    import matplotlib
    from matplotlib import mathtext
    from matplotlib.font_manager import FontProperties

    buf = io.BytesIO()
    with _MATHTEXT_LOCK, matplotlib.rc_context({"svg.fonttype": "path", "svg.hashsalt": "explorer-formula",
                                                "mathtext.fontset": "dejavusans"}):
        try:
            mathtext.math_to_image(line, buf, prop=FontProperties(size=fontsize), dpi=dpi,
                                   format=fmt, color=color)
        except ValueError as exc:
            raise ValueError(f"mathtext cannot render {line!r}: {exc}") from None
    return buf.getvalue()


@functools.lru_cache(maxsize=512)
def _line_svg(line: str, fontsize: float, color: str) -> tuple[float, float, str]:
    """(width, height) in points and the drawing (the root's children, ids made unique) of a line."""
    svg = _math_to_image(line, fontsize, 72, "svg", color).decode("utf-8")
    root = re.search(r"<svg\b[^>]*>", svg)
    assert root is not None, "matplotlib wrote an SVG without a root element"
    box = re.search(r'viewBox="0 0 ([\d.]+) ([\d.]+)"', root.group(0))
    assert box is not None, "matplotlib wrote an SVG without a viewBox"
    body = svg[root.end():svg.rindex("</svg>")]
    body = re.sub(r"<metadata>.*?</metadata>", "", body, flags=re.S)   # drops the date
    return float(box.group(1)), float(box.group(2)), body


def _stack_svg(parts: list[tuple[float, float, str]], fontsize: float) -> bytes:
    """One SVG with the lines one below the other; each line's ids get its own prefix."""
    gap = LINE_GAP * fontsize
    width = max(w for w, _, _ in parts)
    height = sum(h for _, h, _ in parts) + gap * (len(parts) - 1)
    out = ['<?xml version="1.0" encoding="utf-8"?>',
           f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
           f'version="1.1" width="{width:.2f}pt" height="{height:.2f}pt" '
           f'viewBox="0 0 {width:.2f} {height:.2f}">']
    y = 0.0
    for j, (w, h, body) in enumerate(parts):
        body = re.sub(r'(id="|xlink:href="#|url\(#)', lambda m, j=j: f"{m.group(1)}l{j}-", body)
        out.append(f'<svg x="0" y="{y:.2f}" width="{w:.2f}" height="{h:.2f}" '
                   f'viewBox="0 0 {w:.2f} {h:.2f}">{body}</svg>')
        y += h + gap
    out.append("</svg>")
    return "\n".join(out).encode("utf-8")


@functools.lru_cache(maxsize=512)
def _line_png(line: str, fontsize: float, dpi: int, color: str) -> np.ndarray:
    """A line as an RGBA uint8 array (read-only, shared by the cache)."""
    from PIL import Image

    rgba = np.asarray(Image.open(io.BytesIO(_math_to_image(line, fontsize, dpi, "png", color)))
                      .convert("RGBA"))
    rgba.flags.writeable = False
    return rgba


def _stack_png(parts: list[np.ndarray], gap: int) -> bytes:
    """One transparent PNG with the line images one below the other, left-aligned."""
    from PIL import Image

    width = max(a.shape[1] for a in parts)
    height = sum(a.shape[0] for a in parts) + gap * (len(parts) - 1)
    canvas = np.zeros((height, width, 4), dtype=np.uint8)
    y = 0
    for a in parts:
        canvas[y:y + a.shape[0], :a.shape[1]] = a
        y += a.shape[0] + gap
    buf = io.BytesIO()
    Image.fromarray(canvas, "RGBA").save(buf, format="png")
    return buf.getvalue()


def image_width(lines: Sequence[str], *, fontsize: float = 14, dpi: int = 72,
                color: str = "#222222") -> int:
    """The width in pixels of :func:`formula_image` (PNG) of ``lines`` (the widest line; each line
    is rendered once and cached, so the image itself then costs nothing more).  Line widths grow
    in proportion to ``fontsize``·``dpi``: at 72 dpi a ``fontsize`` of F gives F-pixel text.

    >>> a, b = image_width(["E = E_a"], fontsize=12), image_width(["E = E_a"], fontsize=24)
    >>> 1.8 < b / a < 2.2
    True
    """
    lines = _checked(lines, fontsize, dpi, color)
    return max(_line_png(line, float(fontsize), dpi, color).shape[1] for line in lines)


def formula_data_url(lines: Sequence[str], *, fmt: str = "svg", fontsize: float = 14,
                     dpi: int = 100, color: str = "#222222") -> str:
    """:func:`formula_image` as a ``data:image/svg+xml;base64,…`` (or image/png) URL for an <img>."""
    data = formula_image(lines, fontsize=fontsize, dpi=dpi, fmt=fmt, color=color)
    mime = "image/svg+xml" if fmt == "svg" else "image/png"
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"
