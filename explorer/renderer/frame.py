"""A rendered frame: linear HDR colours, coverage, timings, and what each pixel was computed from.

``Frame.rgb`` holds the lecture's E = E_a + Σ(E_d + E_s)·f_att per pixel, linear and unclamped —
values above 1 are the lecture's "overflow" (``Frame.clipped``).  For a display or a PNG,
:meth:`Frame.to_uint8` maps them to 8 bits:

- ``"clamp"``: min(E, 1)·255, rounded — what a monitor does with overflow; no gamma: the linear
  value is the code, and a monitor (which expects sRGB codes) shows about E^2.2 (:func:`clamp`).
- ``"tonemap"``: extended Reinhard per channel, E·(1 + E/W²)/(1 + E) with the white point
  W = max(1, largest covered value): W maps to 1, so nothing clips, and an image that does not
  overflow (W = 1) comes out exactly as with "clamp" (:func:`tonemap`).
- ``"srgb"``: min(E, 1) encoded with the sRGB transfer function of IEC 61966-2-1, then ·255 and
  rounded: the screen then emits light in proportion to E (:func:`srgb_encode`; its inverse, what
  a monitor does with a code, :func:`srgb_decode`).
- ``"exposure"``: the same Reinhard curve with a **fixed** white point W = :data:`EXPOSURE_WHITE`
  (4): every frame is mapped alike, so a scene that reflects more light looks brighter — the
  display for comparing brightness; values above W are cut.  "tonemap" instead maps every frame's
  own largest value to white, so a brighter scene does not look brighter.
- ``"tonemap-srgb"``: "tonemap", then sRGB-encoded — what a renderer for photographs does:
  compress the range, then encode for the screen.

"clamp" and "srgb" both cut values above 1 (:data:`CLIPPING_DISPLAYS`: they can mark clipped
pixels); "clamp" is the default, so images and scene files made before "srgb" existed are unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.scene import DISPLAYS
from ..core.validation import check_choice

#: The displays that cut values above 1 (where marking clipped pixels means something).
CLIPPING_DISPLAYS: tuple[str, ...] = ("clamp", "srgb")
#: The "exposure" display's fixed white point: E = 4 maps to 255 in every frame.
EXPOSURE_WHITE = 4.0
#: The displays that tone-map (with the frame's white point, or the fixed one of "exposure").
TONEMAP_DISPLAYS: tuple[str, ...] = ("tonemap", "exposure", "tonemap-srgb")
#: IEC 61966-2-1 (sRGB): linear segment 12.92·x up to x = 0.0031308, then 1.055·x^(1/2.4) − 0.055.
SRGB_THRESHOLD = 0.0031308
SRGB_SLOPE = 12.92
SRGB_GAMMA = 2.4
SRGB_OFFSET = 0.055


@dataclass(frozen=True, eq=False)
class PixelSample:
    """What one pixel's colour was computed from: rgb = Σ_i weights_i · shade(points_i, normals_i).

    k = 1 sample for "pixel" (the hit point, interpolated unit normal) and "flat" (the centroid,
    the unit face normal); k = 3 for "vertex" (the corners, their normals, the barycentric
    weights).  Normals are already flipped where the camera sees a triangle's back (two-sided lighting).
    """

    points: np.ndarray     # (k, 3)
    normals: np.ndarray    # (k, 3)
    weights: np.ndarray    # (k,)
    triangle: int          # id of the triangle seen (−1 for an analytic reference)


@dataclass(frozen=True, eq=False)
class Frame:
    """One rendered image; see the module docstring for the display mappings.

    ``timings`` (seconds): "raster" (VTK draws and reads back the visibility buffer; 0 when it
    came from the cache, then "raster_render" and "readback" are absent), "reconstruct" (rays,
    barycentrics, the samples; 0 when cached), "shade" (this model's lighting and image; models
    shaded together share the geometry and each reports an equal share of the time; after a
    camera move the black image is made while VTK draws, so it counts in "raster"), "weights"
    (the part of "shade" spent on the terms' per-sample weights — n·l, the lobes, f_att; 0 when
    only colours changed since the last frame and they were re-used; absent for frames too large
    to keep them, which compute them block by block with the colours),
    "total" (raster + reconstruct + shade as spent for this frame).  Frames made together by
    ``render_models`` share raster and reconstruct, and each reports them.
    """

    rgb: np.ndarray                      # (H, W, 3) float64, linear HDR, background 0
    mask: np.ndarray                     # (H, W) bool, the surface covers the pixel centre
    timings: dict[str, float]            # stage → seconds: raster, reconstruct, shade, total, …
    plan: Any                            # the ShadingPlan used
    scene: Any
    shading: str                         # "flat" | "vertex" | "pixel" | "reference"
    model: str
    window_size: tuple[int, int]         # (W, H)
    ids: np.ndarray | None = None        # (H, W) int32 triangle ids, −1 background
    sampler: Callable[[int, int], PixelSample] | None = field(default=None, repr=False)
    weigher: Callable[[], np.ndarray] | None = field(default=None, repr=False)

    @property
    def clipped(self) -> np.ndarray:
        """(H, W) bool: covered pixels where some channel exceeds 1 (overflow of the model)."""
        return self.mask & (self.rgb > 1.0).any(axis=-1)

    def white_point(self) -> float:
        """W = max(1, the largest covered channel value): the value "tonemap" maps to 255."""
        covered = self.rgb[self.mask]
        return max(1.0, float(covered.max())) if covered.size else 1.0

    def to_uint8(self, display: str | None = None, *, white: float | None = None) -> np.ndarray:
        """(H, W, 3) uint8 for a PNG: ``display`` "clamp", "tonemap" or "srgb" (default: the
        scene's); see the module docstring.

        ``white`` overrides the tone-mapping white point W of "tonemap" and "tonemap-srgb" (e.g.
        one W shared by two panels shown side by side); it must be ≥ 1.  "exposure" always uses
        :data:`EXPOSURE_WHITE`.
        """
        display = self.scene.view.display if display is None else display
        check_choice("display", display, DISPLAYS)
        e = self.rgb
        if display in TONEMAP_DISPLAYS:
            w = EXPOSURE_WHITE if display == "exposure" else (
                self.white_point() if white is None else float(white))
            if not w >= 1.0 or not np.isfinite(w):
                raise ValueError(f"white must be a finite number >= 1, got {white!r}")
            e = tonemap(e, w)
        if display in ("srgb", "tonemap-srgb"):
            return to_codes(srgb_encode(clamp(e)))
        return to_codes(clamp(e))

    def term_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """(W, C): the image as E = Σ_t W_t·C_t per pixel — W the (terms, H, W) float32 weights
        of the terms (1 for E_a, cos α·f_att for each E_d,i, lobe·f_att for each E_s,i, carried to
        the pixels as this shading carries colours; 0 on the background), C the (terms, 3) term
        colours of :func:`explorer.core.evaluate.term_colors`.  A change of colours only (the same
        :func:`~explorer.core.evaluate.weight_key`) changes C alone: the web page re-colours with
        these W without a new frame.

        >>> import explorer as ex
        >>> frame = ex.render(ex.Scene(), window_size=(32, 32))
        >>> w, c = frame.term_weights()
        >>> bool(abs(np.einsum("thw,tc->hwc", w, c) - frame.rgb).max() < 1e-6)
        True
        """
        if self.weigher is None:
            raise ValueError("this frame does not carry its term weights (an analytic reference)")
        from ..core.evaluate import term_colors

        width, height = self.window_size
        return self.weigher().reshape(-1, height, width), term_colors(self.plan)

    def sample(self, row: int, col: int) -> PixelSample | None:
        """What pixel (row, col) was computed from (row 0 at the top); None on the background."""
        width, height = self.window_size
        if isinstance(row, bool) or isinstance(col, bool) or not (
                isinstance(row, (int, np.integer)) and isinstance(col, (int, np.integer))) \
                or not (0 <= row < height and 0 <= col < width):
            raise ValueError(f"pixel (row, col) must be whole numbers in [0, {height}) × "
                             f"[0, {width}), got ({row!r}, {col!r})")
        if not self.mask[row, col] or self.sampler is None:
            return None
        triangle = int(self.ids[row, col]) if self.ids is not None else -1
        return self.sampler(int(row) * width + int(col), triangle)


def clamp(e: np.ndarray) -> np.ndarray:
    """min(max(E, 0), 1) per channel, a new array: the "overflow" above 1 is cut.

    >>> clamp(np.array([-0.5, 0.28, 1.7])).tolist()
    [0.0, 0.28, 1.0]
    """
    return np.clip(e, 0.0, 1.0)


def tonemap(e: np.ndarray, white: float) -> np.ndarray:
    """Extended Reinhard, per channel: E·(1 + E/W²)/(1 + E); E = W → 1, W = 1 → identity on [0, 1].

    >>> tonemap(np.array([0.0, 1.0, 4.0]), 4.0).tolist()
    [0.0, 0.53125, 1.0]
    """
    e = np.maximum(e, 0.0)
    return e * (1.0 + e / (white * white)) / (1.0 + e)


def srgb_encode(x: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) on linear values x in [0, 1]:
    12.92·x for x ≤ 0.0031308, else 1.055·x^(1/2.4) − 0.055 (0 → 0, 1 → 1, continuous at the
    threshold: both pieces give 0.040450 there).

    >>> codes = to_codes(srgb_encode(np.array([0.0, 0.0031308, 0.28, 1.0])))
    >>> codes.tolist(), to_codes(np.array([0.28])).tolist()       # sRGB vs the raw code of 0.28
    ([0, 10, 144, 255], [71])
    """
    x = np.asarray(x, dtype=np.float64)
    curve = (1.0 + SRGB_OFFSET) * np.power(np.maximum(x, SRGB_THRESHOLD), 1.0 / SRGB_GAMMA) - SRGB_OFFSET
    return np.where(x <= SRGB_THRESHOLD, SRGB_SLOPE * x, curve)


def srgb_decode(v: np.ndarray) -> np.ndarray:
    """The inverse of :func:`srgb_encode`: the light a monitor that follows sRGB emits for the
    encoded value v in [0, 1], relative to its white — v/12.92 for v ≤ 0.04045, else
    ((v + 0.055)/1.055)^2.4 (close to v^2.2 everywhere).

    >>> srgb_decode(np.array([71, 144, 255]) / 255).round(3).tolist()   # raw 0.28 shows as 6 %
    [0.063, 0.279, 1.0]
    """
    v = np.asarray(v, dtype=np.float64)
    knee = SRGB_SLOPE * SRGB_THRESHOLD
    curve = np.power((np.maximum(v, knee) + SRGB_OFFSET) / (1.0 + SRGB_OFFSET), SRGB_GAMMA)
    return np.where(v <= knee, v / SRGB_SLOPE, curve)


def to_codes(levels: np.ndarray) -> np.ndarray:
    """Values in [0, 1] → 8-bit codes, round(255·x), as uint8 (``levels`` may be reused).

    >>> to_codes(np.array([0.0, 0.5, 1.0])).tolist()
    [0, 128, 255]
    """
    levels = np.asarray(levels, dtype=np.float64)
    levels *= 255.0
    return np.rint(levels, out=levels).astype(np.uint8)
