"""Compose rendered frames into one picture: labelled panels side by side, an optional
difference heat-map |Phong − Blinn-Phong| with its colour bar, and a caption strip.

Layout, in output pixels (W×H = the frames' size · ``scale``, m = :attr:`Layout.margin`)::

    m | label strip: "Phong (r·v)^h" / "per-pixel (Phong shading)"  (one per panel)
      | [panel 1]  m  [panel 2]  m  [|Δ| heat-map]       panels W×H, m apart, m from the sides
      | footer: clipped-pixel legend / colour bar          (only with mark_clipped or diff)
      | caption lines: k_a, k_d, k_s, h, lights, viewer…   (only with a caption)
    m |

    width  = n·W + (n + 1)·m
    height = m + label + H + footer + caption + m

Every size (margin, fonts, bar) grows with the panel size (1× at 512-pixel panels), so the labels
are as readable on a 512² export as on a 1024² one.  Text uses the DejaVu Sans font shipped with
matplotlib: the picture does not depend on the system's fonts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ..core.models import REFLECTION_MODELS
from ..core.scene import DISPLAYS
from ..core.validation import check_choice
from ..renderer.frame import CLIPPING_DISPLAYS
from .caption import SHADING_NAMES, caption_for
from .text import centred, draw_rich, fitted, load_font, wrap

__all__ = ["SHADING_NAMES", "CLIPPED_COLOR", "Layout", "layout", "side_by_side",
           "caption_for", "difference", "heatmap", "nice_scale", "panel_title"]


PAGE = (255, 255, 255)
INK = (25, 25, 30)
MUTED = (85, 85, 95)
#: Colour of clipped ("overflowing", some channel > 1) pixels with ``mark_clipped``.
CLIPPED_COLOR = (255, 0, 255)
COLORMAP = "inferno"


@dataclass(frozen=True)
class Layout:
    """Where everything goes in the composed picture (see the module docstring)."""

    n_panels: int
    panel_width: int
    panel_height: int
    margin: int
    label_height: int
    footer_height: int
    caption_height: int

    @property
    def width(self) -> int:
        return self.n_panels * self.panel_width + (self.n_panels + 1) * self.margin

    @property
    def height(self) -> int:
        return (2 * self.margin + self.label_height + self.panel_height + self.footer_height
                + self.caption_height)

    @property
    def panel_top(self) -> int:
        return self.margin + self.label_height

    def panel_box(self, i: int) -> tuple[int, int, int, int]:
        """(left, top, right, bottom) of panel ``i``, right/bottom exclusive."""
        left = self.margin + i * (self.panel_width + self.margin)
        return left, self.panel_top, left + self.panel_width, self.panel_top + self.panel_height


@dataclass(frozen=True)
class _Style:
    """Sizes for one panel size: 1× at 512 pixels, never below half of that."""

    ui: float

    def px(self, base: float) -> int:
        return max(1, round(base * self.ui))

    @property
    def margin(self) -> int:
        return self.px(16)

    def font(self, role: str) -> ImageFont.FreeTypeFont:
        base, smallest = {"title": (26, 12), "sub": (19, 10), "caption": (16, 10), "tick": (15, 9)}[role]
        return load_font(max(smallest, self.px(base)), bold=role == "title")

    def line(self, role: str) -> int:
        ascent, descent = self.font(role).getmetrics()
        return ascent + descent


def _style(panel_width: int, panel_height: int) -> _Style:
    return _Style(max(min(panel_width, panel_height) / 512.0, 0.5))


def layout(n_panels: int, panel_size: tuple[int, int], *, footer: bool = False,
           caption_lines: int = 0) -> Layout:
    """The layout for ``n_panels`` panels of ``panel_size`` = (W, H) output pixels."""
    w, h = panel_size
    st = _style(w, h)
    label = st.line("title") + st.px(4) + st.line("sub") + st.px(8)
    foot = st.px(10) + st.px(14) + st.px(4) + 2 * st.line("tick") if footer else 0
    cap = st.px(10) + caption_lines * st.line("caption") if caption_lines else 0
    return Layout(n_panels, w, h, st.margin, label, foot, cap)


def panel_title(model: str) -> str:
    """The title of a model's panel: its registry heading, e.g. ``"Phong (r·v)^h"`` ("^h" is
    drawn as a superscript)."""
    return REFLECTION_MODELS[model].heading if model in REFLECTION_MODELS else model


# --- the difference panel ---------------------------------------------------------------------

def difference(rgb_a: np.ndarray, rgb_b: np.ndarray) -> np.ndarray:
    """|a − b| per pixel, the largest over R, G, B, in linear (unclamped) units: (H, W) float64."""
    return np.max(np.abs(np.asarray(rgb_a, np.float64) - np.asarray(rgb_b, np.float64)), axis=-1)


def nice_scale(largest: float) -> float:
    """The smallest of 1, 2, 2.5, 5 × 10^k that is ≥ ``largest`` (0.01 if there is no difference).

    >>> nice_scale(0.083), nice_scale(0.3), nice_scale(1.7), nice_scale(0.0)
    (0.1, 0.5, 2.0, 0.01)
    """
    if not np.isfinite(largest) or largest <= 0.0:
        return 0.01
    exponent = np.floor(np.log10(largest))
    for mantissa in (1.0, 2.0, 2.5, 5.0, 10.0):
        value = float(f"{mantissa * 10.0 ** exponent:.12g}")
        if value >= largest * (1 - 1e-12):
            return value
    return float(10.0 ** (exponent + 1))


@cache
def colormap_table(name: str = COLORMAP) -> np.ndarray:
    """The heat-map's 256 colours, (256, 3) uint8: level i of :func:`heatmap` is row i."""
    import matplotlib

    return np.round(matplotlib.colormaps[name](np.linspace(0.0, 1.0, 256))[:, :3] * 255).astype(np.uint8)


def heatmap(diff: np.ndarray, scale: float, mask: np.ndarray | None = None) -> np.ndarray:
    """Colour ``diff`` (H, W) with the colormap, 0 → darkest, ``scale`` → brightest: (H, W, 3) uint8.

    Pixels outside ``mask`` (background) are black.
    """
    index = np.clip(np.round(np.asarray(diff) / scale * 255.0), 0, 255).astype(np.intp)
    out = colormap_table()[index]
    if mask is not None:
        out[~np.asarray(mask, bool)] = 0
    return out


def _ticks(scale: float) -> list[float]:
    return [0.0, scale / 2.0, scale]


# --- composition ------------------------------------------------------------------------------

def _as_list(frames: Mapping[str, Any] | Sequence[Any]) -> list[tuple[str, Any]]:
    if isinstance(frames, Mapping):
        items = [(str(k), f) for k, f in frames.items()]
    else:
        items = [(str(getattr(f, "model", "")), f) for f in frames]
    if not items:
        raise ValueError("side_by_side needs at least one frame")
    sizes = {np.shape(f.rgb)[:2] for _, f in items}
    if len(sizes) != 1:
        raise ValueError(f"all frames must have the same size, got {sorted(sizes)}")
    return items


def side_by_side(frames: Mapping[str, Any] | Sequence[Any], *, display: str = "clamp",
                 diff: bool = False, caption: str | None = None, mark_clipped: bool = False,
                 scale: int = 1, diff_scale: float | None = None) -> Image.Image:
    """The frames' images side by side, each labelled with its model and shading.

    ``frames``: a dict model → Frame (in panel order) or a list of Frames (``.model`` names each).
    ``display``: "clamp" (values > 1 cut to 1, the lecture's "overflow"), "tonemap" (with one
    white point for all panels, the largest ``frame.white_point()``, so that equal values look
    equal side by side) or "srgb" (cut to 1, then sRGB-encoded; see :mod:`explorer.renderer.frame`).
    ``diff``: add a panel |first − second| (max over R, G, B, linear units) coloured with
    :data:`COLORMAP` and a colour bar; the bar's top is ``diff_scale`` or :func:`nice_scale` of the
    largest difference (always of the linear values, whatever the display).  ``mark_clipped``: with
    a display that clips ("clamp", "srgb"), paint ``frame.clipped`` pixels
    :data:`CLIPPED_COLOR` (and say how many).  ``caption``: text for the caption strip
    (see :func:`caption_for`); lines are wrapped to the width.  ``scale``: whole-number
    magnification of the panels (nearest neighbour, no smoothing), labels grow with it.
    """
    check_choice("display", display, DISPLAYS)
    if isinstance(scale, bool) or not isinstance(scale, int) or not 1 <= scale <= 8:
        raise ValueError(f"scale must be a whole number in [1, 8], got {scale!r}")
    items = _as_list(frames)
    if diff and len(items) < 2:
        raise ValueError("diff needs two frames (e.g. Phong and Blinn-Phong), got "
                         f"{len(items)}")
    h0, w0 = np.shape(items[0][1].rgb)[:2]
    w, h = w0 * scale, h0 * scale
    st = _style(w, h)
    n = len(items) + (1 if diff else 0)
    footer = diff or mark_clipped
    cap_font = st.font("caption")
    probe = layout(n, (w, h))
    lines = wrap(caption, cap_font, probe.width - 2 * probe.margin) if caption else []
    lay = layout(n, (w, h), footer=footer, caption_lines=len(lines))

    image = Image.new("RGB", (lay.width, lay.height), PAGE)
    draw = ImageDraw.Draw(image)
    white = _shared_white(items) if display in ("tonemap", "tonemap-srgb") else None
    labels: list[tuple[str, str]] = []
    for i, (model, frame) in enumerate(items):
        pixels = (frame.to_uint8(display=display) if white is None
                  else frame.to_uint8(display=display, white=white)).copy()
        clipped = np.asarray(frame.clipped, bool)
        if mark_clipped and display in CLIPPING_DISPLAYS:
            pixels[clipped] = CLIPPED_COLOR
        _paste(image, pixels, lay.panel_box(i), scale)
        labels.append((panel_title(model), SHADING_NAMES.get(str(frame.shading), str(frame.shading))))
        if mark_clipped:
            _clipped_legend(draw, lay, st, i, clipped, np.asarray(frame.mask, bool), display)
    if diff:
        labels.append(_difference_panel(image, draw, lay, st, items, diff_scale, scale))
    _labels(draw, lay, st, labels)
    y = lay.panel_top + lay.panel_height + lay.footer_height + st.px(10)
    for line in lines:
        draw_rich(draw, (lay.margin, y), line, cap_font, MUTED)
        y += st.line("caption")
    return image


def _difference_panel(image: Image.Image, draw: ImageDraw.ImageDraw, lay: Layout, st: _Style,
                      items: list[tuple[str, Any]], diff_scale: float | None, scale: int) -> tuple[str, str]:
    """The |first − second| heat-map in the panel after the frames, with its colour bar; its label."""
    (name_a, a), (name_b, b) = items[0], items[1]
    d = difference(a.rgb, b.rgb)
    mask = np.asarray(a.mask, bool) | np.asarray(b.mask, bool)
    largest = float(d[mask].max()) if mask.any() else 0.0
    top = nice_scale(largest) if diff_scale is None else float(diff_scale)
    if not np.isfinite(top) or top <= 0:
        raise ValueError(f"diff_scale must be a positive number, got {diff_scale!r}")
    i = len(items)
    _paste(image, heatmap(d, top, mask), lay.panel_box(i), scale)
    _colour_bar(image, draw, lay, st, i, top, largest)
    return f"|{_plain(name_a)} − {_plain(name_b)}|", "max over R, G, B · linear"


def _shared_white(items: list[tuple[str, Any]]) -> float | None:
    """One tone-mapping white point W for every panel (the largest), so equal values look equal."""
    if not all(hasattr(f, "white_point") for _, f in items):
        return None
    return max(float(f.white_point()) for _, f in items)


def _plain(model: str) -> str:
    return REFLECTION_MODELS[model].title if model in REFLECTION_MODELS else model


def _paste(image: Image.Image, pixels: np.ndarray, box: tuple[int, int, int, int], scale: int) -> None:
    if scale > 1:
        pixels = np.repeat(np.repeat(pixels, scale, axis=0), scale, axis=1)
    image.paste(Image.fromarray(np.ascontiguousarray(pixels, dtype=np.uint8), "RGB"), box[:2])


def _labels(draw: ImageDraw.ImageDraw, lay: Layout, st: _Style, labels: list[tuple[str, str]]) -> None:
    """Title and subtitle centred over each panel; one font size for all titles (the one that fits)."""
    width = lay.panel_width
    title_font = min((fitted(t, st.font("title"), width) for t, _ in labels), key=lambda f: f.size)
    sub_font = min((fitted(s, st.font("sub"), width) for _, s in labels), key=lambda f: f.size)
    for i, (title, sub) in enumerate(labels):
        left = lay.panel_box(i)[0]
        centred(draw, left, width, lay.margin, title, title_font, INK)
        centred(draw, left, width, lay.margin + st.line("title") + st.px(4), sub, sub_font, MUTED)


def _clipped_legend(draw: ImageDraw.ImageDraw, lay: Layout, st: _Style, i: int,
                    clipped: np.ndarray, mask: np.ndarray, display: str) -> None:
    left, _, right, bottom = lay.panel_box(i)
    y = bottom + st.px(10)
    if display not in CLIPPING_DISPLAYS:
        text = "tone-mapped: nothing is clipped"
    else:
        share = 100.0 * clipped.sum() / max(int(mask.sum()), 1)
        amount = "< 0.1" if 0 < share < 0.05 else f"{share:.1f}"
        box = st.px(14)
        draw.rectangle((left, y, left + box - 1, y + box - 1), fill=CLIPPED_COLOR)
        left += box + st.px(6)
        text = f"clipped (a channel > 1): {amount} % of the mesh"
        if st.font("tick").getlength(text) > right - left:
            text = f"clipped: {amount} %"
    tick_font = fitted(text, st.font("tick"), right - left)
    draw.text((left, y), text, font=tick_font, fill=INK)


def _colour_bar(image: Image.Image, draw: ImageDraw.ImageDraw, lay: Layout, st: _Style, i: int,
                top: float, largest: float) -> None:
    """A horizontal bar 0 … ``top`` under panel ``i``, ticks labelled, largest value stated."""
    left, _, right, bottom = lay.panel_box(i)
    y0, thick = bottom + st.px(10), st.px(14)
    width = right - left
    ramp = colormap_table()[np.round(np.linspace(0, 255, width)).astype(np.intp)]
    image.paste(Image.fromarray(np.ascontiguousarray(np.broadcast_to(ramp, (thick, width, 3)))),
                (left, y0))
    draw.rectangle((left, y0, right - 1, y0 + thick - 1), outline=INK)
    tick_font = st.font("tick")
    y_text = y0 + thick + st.px(4)
    for k, value in enumerate(_ticks(top)):
        x = left + round(value / top * (width - 1))
        draw.line((x, y0 + thick, x, y0 + thick + st.px(3)), fill=INK)
        text = f"{value:g}"
        tw = tick_font.getlength(text)
        tx = x - tw / 2 if 0 < k < 2 else (x if k == 0 else x - tw)
        draw.text((tx, y_text), text, font=tick_font, fill=INK)
    levels = largest * 255.0
    if largest <= 0:
        note = "identical: |Δ| = 0 everywhere"
    elif levels < 1:
        note = f"largest |Δ| = {largest:.3g} ≈ {levels:.2g}/255 (under one 8-bit level)"
    else:
        note = f"largest |Δ| = {largest:.3g} ≈ {levels:.0f}/255"
    centred(draw, left, width, y_text + st.line("tick"), note, tick_font, MUTED)
