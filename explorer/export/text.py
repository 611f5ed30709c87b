"""Text in composed pictures: the lecture's notation drawn with sub- and superscripts, fitted and wrapped.

``k_a``, ``I_a``, ``C_d`` are drawn with a lowered, smaller letter and ``^h`` raised, so captions
and panel titles read like the slides.  The font is DejaVu Sans as matplotlib ships it: the picture
does not depend on the system's fonts.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path

from PIL import ImageDraw, ImageFont


@cache
def load_font(size: int, bold: bool = False) -> ImageFont.FreeTypeFont:
    import matplotlib

    name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
    return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / name), size)


#: "^h" / "^h'" → superscript; "k_a", "I_a", "C_d" → subscript (a letter after a letter and "_")
_MARKUP = re.compile(r"\^(\w+'?)|(?<=[A-Za-z])_([a-z])\b")


def _segments(text: str) -> list[tuple[str, int]]:
    """``text`` split into (part, position): 0 on the line, 1 superscript, -1 subscript."""
    out: list[tuple[str, int]] = []
    pos = 0
    for m in _MARKUP.finditer(text):
        if m.start() > pos:
            out.append((text[pos:m.start()], 0))
        out.append((m[1], 1) if m[1] is not None else (m[2], -1))
        pos = m.end()
    if pos < len(text):
        out.append((text[pos:], 0))
    return out


def _small(font: ImageFont.FreeTypeFont) -> ImageFont.FreeTypeFont:
    return load_font(max(1, round(font.size * 0.7)), _is_bold(font))


def _rich_width(text: str, font: ImageFont.FreeTypeFont) -> float:
    small = _small(font)
    return sum((small if where else font).getlength(p) for p, where in _segments(text))


def _is_bold(font: ImageFont.FreeTypeFont) -> bool:
    return "Bold" in (font.getname()[1] or "")


def draw_rich(draw: ImageDraw.ImageDraw, xy: tuple[float, float], text: str,
               font: ImageFont.FreeTypeFont, fill: tuple[int, int, int]) -> None:
    """Draw ``text`` with ``^h`` raised and ``k_a`` lowered, smaller: the lecture's notation."""
    x, y = xy
    small = _small(font)
    for part, where in _segments(text):
        f = small if where else font
        dy = {0: 0.0, 1: -0.3 * font.size, -1: 0.45 * font.size}[where]
        draw.text((x, y + dy), part, font=f, fill=fill)
        x += f.getlength(part)


def fitted(text: str, font: ImageFont.FreeTypeFont, width: float) -> ImageFont.FreeTypeFont:
    """``font``, or a smaller size of it, so that ``text`` fits in ``width`` pixels."""
    size = font.size
    while size > 7 and _rich_width(text, font) > width:
        size -= 1
        font = load_font(size, _is_bold(font))
    return font


def centred(draw: ImageDraw.ImageDraw, left: int, width: int, y: float, text: str,
             font: ImageFont.FreeTypeFont, fill: tuple[int, int, int]) -> None:
    font = fitted(text, font, width)
    draw_rich(draw, (left + (width - _rich_width(text, font)) / 2.0, y), text, font, fill)


def wrap(text: str, font: ImageFont.FreeTypeFont, width: float) -> list[str]:
    """Wrap caption lines to ``width`` pixels, between fields ("   " or "; "), else between words."""
    out: list[str] = []
    for line in text.splitlines():
        pieces = re.split(r"(?<=   )|(?<=; )", line)
        chunks = [w + " " for p in pieces for w in p.split(" ") if w] \
            if max(_rich_width(p.rstrip(), font) for p in pieces) > width else pieces
        current = ""
        for chunk in chunks:
            if current and _rich_width((current + chunk).rstrip(), font) > width:
                out.append(current.rstrip())
                current = ""
            current += chunk
        out.append(current.rstrip())
    return out
