"""The side-by-side composition, tested with synthetic frames (no renderer needed)."""

from __future__ import annotations

from dataclasses import dataclass, field

import matplotlib
import numpy as np
import pytest

import explorer as ex
from explorer.export import compose
from explorer.export.compose import caption_for, side_by_side

PAGE = np.array([255, 255, 255], np.uint8)
MAGENTA = np.array([255, 0, 255], np.uint8)


@dataclass
class FakeFrame:
    """What compose needs of explorer.renderer.render.Frame: rgb, mask, clipped, model, shading, to_uint8."""

    rgb: np.ndarray
    model: str = "phong"
    shading: str = "pixel"
    scene: object = None
    mask: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.mask = self.rgb.max(axis=-1) > 0

    @property
    def clipped(self) -> np.ndarray:
        return self.mask & (self.rgb > 1.0).any(axis=-1)

    def to_uint8(self, display: str = "clamp") -> np.ndarray:
        x = np.clip(self.rgb, 0, 1) if display == "clamp" else self.rgb / (1.0 + self.rgb)
        return np.round(x * 255).astype(np.uint8)


def disc(w: int, h: int, peak: float, seed: int = 0) -> np.ndarray:
    """A lit disc on black: a smooth ramp up to ``peak`` in the middle, plus a little noise."""
    yy, xx = np.mgrid[0:h, 0:w]
    r2 = ((xx + 0.5 - w / 2) / (w / 2.2)) ** 2 + ((yy + 0.5 - h / 2) / (h / 2.2)) ** 2
    rng = np.random.default_rng(seed)
    base = np.where(r2 < 1, peak * (1 - r2) + 0.05, 0.0)[..., None] * np.array([1.0, 0.6, 0.3])
    noise = rng.uniform(0, 0.01, base.shape) * (base > 0)
    return base + noise


def pair(w: int = 80, h: int = 60, peak: float = 1.4) -> dict[str, FakeFrame]:
    a = disc(w, h, peak)
    b = a.copy()
    b[h // 3: h // 2, w // 3: w // 2] *= 0.5
    return {"phong": FakeFrame(a, "phong"), "blinn-phong": FakeFrame(b, "blinn-phong")}


def as_array(image) -> np.ndarray:
    return np.asarray(image.convert("RGB"))


def test_layout_width_is_panels_plus_margins_and_panels_hold_the_frames() -> None:
    frames = pair(80, 60)
    image = side_by_side(frames)
    lay = compose.layout(2, (80, 60))
    assert lay.margin >= 4
    assert image.size == (2 * 80 + 3 * lay.margin, lay.height)
    pixels = as_array(image)
    for i, frame in enumerate(frames.values()):
        left, top, right, bottom = lay.panel_box(i)
        assert (right - left, bottom - top) == (80, 60)
        np.testing.assert_array_equal(pixels[top:bottom, left:right], frame.to_uint8("clamp"))
    # the gaps between and around the panels are page colour
    top, bottom = lay.panel_box(0)[1], lay.panel_box(0)[3]
    assert (pixels[top:bottom, : lay.margin] == PAGE).all()
    assert (pixels[top:bottom, lay.panel_box(0)[2]: lay.panel_box(1)[0]] == PAGE).all()


def test_layout_at_512_pixel_panels() -> None:
    lay = compose.layout(3, (512, 512), footer=True, caption_lines=3)
    assert lay.margin == 16
    assert lay.width == 3 * 512 + 4 * 16
    # label strip holds two lines of text: at least 20 + 15 pixels at 512-pixel panels
    assert 35 <= lay.label_height <= 90
    assert lay.height == 2 * 16 + lay.label_height + 512 + lay.footer_height + lay.caption_height


def test_labels_scale_with_panel_size() -> None:
    small = compose.layout(2, (512, 512), caption_lines=2)
    large = compose.layout(2, (1024, 1024), caption_lines=2)
    assert large.margin == 2 * small.margin
    assert 1.8 <= large.label_height / small.label_height <= 2.2
    assert 1.8 <= large.caption_height / small.caption_height <= 2.2


def test_each_panel_is_labelled_within_its_own_column() -> None:
    frames = pair(200, 120)
    image = side_by_side(frames, diff=True)
    lay = compose.layout(3, (200, 120))
    pixels = as_array(image)
    strip = pixels[lay.margin: lay.panel_top]
    ink = (strip < 200).any(axis=-1)              # dark text on the white page
    for i in range(3):
        left, _, right, _ = lay.panel_box(i)
        cols = np.flatnonzero(ink[:, left:right].any(axis=0))
        assert cols.size > 40, f"panel {i} has no label"
        assert cols.min() > 0 and cols.max() < right - left - 1   # centred, not cut off
    gaps = [ink[:, lay.panel_box(i)[2]: lay.panel_box(i + 1)[0]] for i in range(2)]
    assert not any(g.any() for g in gaps)


def test_panel_titles_and_shading_names_are_the_lectures() -> None:
    assert compose.panel_title("phong") == "Phong (r·v)^h"
    assert compose.panel_title("blinn-phong") == "Blinn-Phong (n·h⃗)^h"
    assert compose.SHADING_NAMES == {"pixel": "per-pixel (Phong shading)",
                                     "vertex": "per-vertex (Gouraud)", "flat": "flat"}


def test_diff_panel_is_the_max_channel_difference_coloured_by_inferno() -> None:
    w, h = 80, 60
    a = disc(w, h, 0.8)
    b = a.copy()
    b[10:20, 30:40, 1] -= 0.2          # one channel lowered by 0.2 in a block
    b[40:45, 30:40, :] -= 0.1          # all channels lowered by 0.1 in another
    frames = [FakeFrame(a, "phong"), FakeFrame(b, "blinn-phong")]
    image = side_by_side(frames, diff=True)
    lay = compose.layout(3, (w, h), footer=True)
    assert image.size == (3 * w + 4 * lay.margin, lay.height)
    left, top, right, bottom = lay.panel_box(2)
    panel = as_array(image)[top:bottom, left:right]
    inferno = matplotlib.colormaps["inferno"]
    top_colour = np.round(np.array(inferno(1.0)[:3]) * 255)
    half_colour = np.round(np.array(inferno(128 / 255)[:3]) * 255)    # 0.1 of a 0.2 scale
    zero_colour = np.round(np.array(inferno(0.0)[:3]) * 255)
    np.testing.assert_allclose(panel[15, 35], top_colour, atol=1)
    np.testing.assert_allclose(panel[42, 35], half_colour, atol=1)
    np.testing.assert_allclose(panel[h // 2 + 8, w // 2], zero_colour, atol=1)
    assert (panel[0, 0] == 0).all()                                  # background stays black


def test_diff_scale_can_be_fixed_and_largest_value_picks_a_nice_top() -> None:
    assert compose.nice_scale(0.2) == 0.2
    assert compose.nice_scale(0.21) == 0.25
    assert compose.nice_scale(3e-4) == 5e-4
    frames = pair()
    loose = as_array(side_by_side(frames, diff=True, diff_scale=10.0))
    tight = as_array(side_by_side(frames, diff=True))
    lay = compose.layout(3, (80, 60), footer=True)
    left, top, right, bottom = lay.panel_box(2)
    assert loose[top:bottom, left:right].sum() < tight[top:bottom, left:right].sum()
    with pytest.raises(ValueError, match="diff_scale"):
        side_by_side(frames, diff=True, diff_scale=0.0)


def test_colour_bar_runs_from_darkest_to_brightest_under_the_diff_panel() -> None:
    image = as_array(side_by_side(pair(160, 100), diff=True))
    lay = compose.layout(3, (160, 100), footer=True)
    left, _, right, bottom = lay.panel_box(2)
    table = np.round(matplotlib.colormaps["inferno"](np.linspace(0, 1, 256))[:, :3] * 255)
    footer = image[bottom: bottom + lay.footer_height, left:right].reshape(-1, 3).astype(float)
    for colour in (table[2], table[128], table[253]):
        assert (np.abs(footer - colour).max(axis=1) <= 2).any()
    # nothing like the bar under the model panels
    l0, _, r0, _ = lay.panel_box(0)
    under_first = image[bottom: bottom + lay.footer_height, l0:r0].reshape(-1, 3).astype(float)
    assert not (np.abs(under_first - table[200]).max(axis=1) <= 2).any()


def test_clipped_pixels_are_marked_only_on_request_and_only_when_clamped() -> None:
    frames = pair(80, 60, peak=1.6)
    clipped = frames["phong"].clipped
    assert 0 < clipped.sum() < frames["phong"].mask.sum()
    lay = compose.layout(2, (80, 60))
    left, top, right, bottom = lay.panel_box(0)
    plain = as_array(side_by_side(frames))[top:bottom, left:right]
    assert not (plain == MAGENTA).all(axis=-1).any()
    marked_img = side_by_side(frames, mark_clipped=True)
    lay_m = compose.layout(2, (80, 60), footer=True)
    left, top, right, bottom = lay_m.panel_box(0)
    marked = as_array(marked_img)[top:bottom, left:right]
    np.testing.assert_array_equal((marked == MAGENTA).all(axis=-1), clipped)
    np.testing.assert_array_equal(marked[~clipped], frames["phong"].to_uint8()[~clipped])
    tonemapped = as_array(side_by_side(frames, display="tonemap", mark_clipped=True))
    np.testing.assert_array_equal(tonemapped[top:bottom, left:right], frames["phong"].to_uint8("tonemap"))


def test_scale_magnifies_panels_by_pixel_repetition() -> None:
    frames = pair(40, 30)
    image = side_by_side(frames, scale=2)
    lay = compose.layout(2, (80, 60))
    assert image.size == (lay.width, lay.height)
    left, top, right, bottom = lay.panel_box(1)
    big = frames["blinn-phong"].to_uint8().repeat(2, axis=0).repeat(2, axis=1)
    np.testing.assert_array_equal(as_array(image)[top:bottom, left:right], big)


def test_caption_strip_is_wrapped_to_the_width() -> None:
    frames = pair(64, 64)
    caption = "\n".join(["material: " + "   ".join(f"k_{i} = 0.{i}" for i in range(12)),
                         "lights: " + "; ".join(f"{i} point at (3, 3, 3), I = 1" for i in range(6))])
    image = side_by_side(frames, caption=caption)
    bare = side_by_side(frames)
    assert image.width == bare.width
    line = compose.layout(2, (64, 64), caption_lines=1).caption_height
    assert image.height - bare.height > 3 * (line - 5)              # wrapped to several lines
    pixels = as_array(image)
    lay = compose.layout(2, (64, 64))
    strip = pixels[lay.panel_top + 64:]
    ink = (strip < 200).any(axis=-1)
    assert ink.any()
    cols = np.flatnonzero(ink.any(axis=0))
    assert cols.min() >= lay.margin - 1 and cols.max() <= image.width - lay.margin


def test_bad_arguments_are_refused() -> None:
    frames = pair()
    with pytest.raises(ValueError, match="diff needs two frames"):
        side_by_side([frames["phong"]], diff=True)
    with pytest.raises(ValueError, match="display"):
        side_by_side(frames, display="gamma")
    with pytest.raises(ValueError, match="scale"):
        side_by_side(frames, scale=0)
    with pytest.raises(ValueError, match="same size"):
        side_by_side([FakeFrame(disc(20, 20, 1)), FakeFrame(disc(30, 20, 1), "blinn-phong")])
    with pytest.raises(ValueError, match="at least one frame"):
        side_by_side([])


def test_a_single_panel_is_allowed() -> None:
    frame = FakeFrame(disc(50, 40, 1.0), "blinn-phong", shading="vertex")
    image = side_by_side([frame])
    lay = compose.layout(1, (50, 40))
    assert image.size == (50 + 2 * lay.margin, lay.height)


def test_caption_names_the_key_parameters() -> None:
    scene = ex.Scene(
        material=ex.Material(ka=0.2, kd=0.5, ks=0.3, shininess=80),
        lights=(ex.PointLight(position=(2, 3, 4), intensity=0.8, attenuation=(1, 0.1, 0.01)),
                ex.DirectionalLight(direction=(0, -1, 0), color=(1, 0.5, 0.5), enabled=False)),
        ambient=ex.AmbientLight(intensity=0.3), viewer="infinite",
        view=ex.ViewOptions(shading="vertex", display="tonemap"))
    text = caption_for(scene)
    for piece in ("k_a = 0.2", "k_d = 0.5", "k_s = 0.3", "h = 80", "k_a + k_d + k_s = 1",
                  "L1: point at (2, 3, 4), I = 0.8, 1/(1 + 0.1·d + 0.01·d²)",
                  "L2: directional along (0, -1, 0), I = 1·(1, 0.5, 0.5) (off)",
                  "ambient I_a = 0.3", "viewer: at infinity", "shading: per-vertex (Gouraud)",
                  "display: tone-mapped", "Blinn exponent: same h", "mesh: sphere"):
        assert piece in text, piece
    local = caption_for(scene.with_(viewer="local", view=ex.ViewOptions(blinn_exponent="matched")))
    assert "viewer: local, eye at (0, 0, 5)" in local
    assert "shading: per-pixel (Phong shading)" in local and "display: clamp" in local
    # h' for h = 80 is about 4·h (the rule of thumb's upper end): 300 … 330
    matched = float(local.split("h′ = ")[1].split(",")[0])
    assert 300 < matched < 330


