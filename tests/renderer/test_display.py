"""The displays: how linear E becomes 8-bit codes — clamp (the default, unchanged), tone-map, and
sRGB (IEC 61966-2-1) — in the frame, exported panels, ``explorer render``, scene files and links,
the page's pixels and the lessons' measures of what the screen shows."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

import explorer as ex
from explorer.cli import main
from explorer.export import compose
from explorer.export.caption import caption_for
from explorer.export.pngmeta import read_embedded, read_scene
from explorer.io.scenefile import example_path, scene_from_string, scene_to_string
from explorer.io.scenelink import scene_from_url_param, scene_to_url_param
from explorer.lessons.measures import measure
from explorer.renderer.frame import (
    CLIPPING_DISPLAYS,
    SRGB_GAMMA,
    SRGB_OFFSET,
    SRGB_SLOPE,
    SRGB_THRESHOLD,
    clamp,
    srgb_decode,
    srgb_encode,
    to_codes,
)
from explorer.renderer.render import Renderer

W, H = 96, 80
MAGENTA = np.array([255, 0, 255], np.uint8)
SPHERE = str(example_path("sphere"))


def test_the_iec_61966_2_1_constants():
    assert (SRGB_THRESHOLD, SRGB_SLOPE, SRGB_GAMMA, SRGB_OFFSET) == (0.0031308, 12.92, 2.4, 0.055)
    x = np.array([0.001, 0.0031308, 0.01, 0.18, 0.5, 0.9])
    expected = np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)
    np.testing.assert_allclose(srgb_encode(x), expected, rtol=0, atol=1e-15)


def test_srgb_is_monotone_from_0_to_1_and_continuous_at_the_threshold():
    x = np.linspace(0.0, 1.0, 100_001)
    v = srgb_encode(x)
    assert v[0] == 0.0 and v[-1] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(v) > 0)
    below, above = srgb_encode(np.array([SRGB_THRESHOLD, np.nextafter(SRGB_THRESHOLD, 1.0)]))
    assert above - below == pytest.approx(0.0, abs=1e-7)          # the two pieces meet (0.04045)
    assert below == pytest.approx(0.04045, abs=1e-6)
    assert to_codes(srgb_encode(np.array([0.0, 1.0]))).tolist() == [0, 255]


def test_0_28_is_code_144_with_srgb_and_71_raw_and_decoding_undoes_the_encoding():
    assert to_codes(srgb_encode(np.array([0.28]))).tolist() == [144]
    assert to_codes(clamp(np.array([0.28]))).tolist() == [71]
    assert srgb_decode(np.array([71 / 255]))[0] == pytest.approx(0.063, abs=0.001)   # 6 % of white
    x = np.linspace(0.0, 1.0, 1001)
    np.testing.assert_allclose(srgb_decode(srgb_encode(x)), x, atol=1e-12)


@pytest.fixture(scope="module")
def bright():
    """The example sphere with a 2.5× key light: its highlight overflows (E > 1)."""
    scene = ex.load_scene(SPHERE)
    lights = (replace(scene.lights[0], intensity=2.5), *scene.lights[1:])
    return scene.with_(lights=lights)


@pytest.fixture(scope="module")
def frames(bright):
    return Renderer().render_models(bright, window_size=(W, H))


def test_the_default_is_clamp_and_its_codes_are_the_linear_values_as_before(frames):
    assert ex.ViewOptions().display == "clamp" and CLIPPING_DISPLAYS == ("clamp", "srgb")
    for frame in frames.values():
        before = np.rint(np.clip(frame.rgb, 0.0, 1.0) * 255.0).astype(np.uint8)   # the old mapping
        np.testing.assert_array_equal(frame.to_uint8(), before)
        np.testing.assert_array_equal(frame.to_uint8("clamp"), before)


def test_srgb_clips_like_clamp_and_encodes_below_1(frames):
    frame = frames["phong"]
    codes = frame.to_uint8("srgb")
    np.testing.assert_array_equal(codes, to_codes(srgb_encode(clamp(frame.rgb))))
    assert frame.clipped.any() and (codes[frame.clipped].max(axis=-1) == 255).all()
    raw = frame.to_uint8("clamp")
    assert (codes >= raw).all() and (codes[frame.mask] > raw[frame.mask]).any()
    assert (codes[~frame.mask] == 0).all()                           # the background stays black
    with pytest.raises(ValueError, match="display"):
        frame.to_uint8("gamma")


def test_exported_panels_are_the_srgb_frames_clipped_marked_and_the_difference_stays_linear(frames):
    clamp_img = np.asarray(compose.side_by_side(frames, display="clamp", diff=True))
    srgb_img = np.asarray(compose.side_by_side(frames, display="srgb", diff=True))
    marked = np.asarray(compose.side_by_side(frames, display="srgb", mark_clipped=True))
    lay = compose.layout(3, (W, H), footer=True)
    for i, frame in enumerate(frames.values()):
        left, top, right, bottom = lay.panel_box(i)
        np.testing.assert_array_equal(srgb_img[top:bottom, left:right], frame.to_uint8("srgb"))
        m_left, m_top, m_right, m_bottom = compose.layout(2, (W, H), footer=True).panel_box(i)
        magenta = (marked[m_top:m_bottom, m_left:m_right] == MAGENTA).all(axis=-1)
        np.testing.assert_array_equal(magenta, frame.clipped)
    left, top, right, bottom = lay.panel_box(2)                     # |Δ| of linear E, any display
    np.testing.assert_array_equal(srgb_img[top:bottom, left:right], clamp_img[top:bottom, left:right])


def test_explorer_render_display_srgb(tmp_path, frames, bright):
    scene_file = tmp_path / "bright.toml"
    scene_file.write_text(scene_to_string(bright), encoding="utf-8")
    out = tmp_path / "srgb.png"
    assert main(["render", str(scene_file), "-o", str(out), "--size", f"{W}x{H}", "--display", "srgb",
                 "--mark-clipped"]) == 0
    assert read_scene(out).view.display == "srgb" and read_embedded(out)[1]["mark_clipped"] is True
    image = np.asarray(Image.open(out).convert("RGB"))
    left, top, right, bottom = compose.layout(2, (W, H), footer=True).panel_box(0)
    expected = frames["phong"].to_uint8("srgb").copy()
    expected[frames["phong"].clipped] = MAGENTA
    np.testing.assert_array_equal(image[top:bottom, left:right], expected)
    assert "sRGB" in caption_for(read_scene(out))
    with pytest.raises(SystemExit) as refused:                      # argparse lists the choices
        main(["render", str(scene_file), "-o", str(tmp_path / "x.png"), "--display", "gamma"])
    assert refused.value.code == 2


def test_scene_files_and_links_carry_srgb_and_old_files_stay_clamp():
    scene = ex.Scene(view=ex.ViewOptions(display="srgb"))
    text = scene_to_string(scene)
    assert 'display = "srgb"' in text
    assert scene_from_string(text) == scene
    assert scene_from_url_param(scene_to_url_param(scene)) == scene
    assert scene_from_string('[view]\ndisplay = "srgb"\n').view.display == "srgb"
    assert scene_from_string("[view]\nshading = \"flat\"\n").view.display == "clamp"
    assert ex.load_scene(SPHERE).view.display == "clamp"
    with pytest.raises(ValueError, match="srgb"):                   # the error lists the choices
        scene_from_string('[view]\ndisplay = "gamma"\n')


def test_the_page_marks_clipped_pixels_with_srgb_too(frames):
    from explorer.web.session.present import view_pixels

    frame = frames["phong"]
    for display in ("clamp", "srgb"):
        shown = view_pixels(frame, display, mark_clipped=True)
        np.testing.assert_array_equal((shown == MAGENTA).all(axis=-1), frame.clipped)
    np.testing.assert_array_equal(view_pixels(frame, "srgb", mark_clipped=False), frame.to_uint8("srgb"))
    assert not (view_pixels(frame, "tonemap", mark_clipped=True) == MAGENTA).all(axis=-1).any()


def _uniform(value: float, display: str):
    rgb = np.full((8, 8, 3), value)
    mask = np.ones((8, 8), bool)
    frame = SimpleNamespace(rgb=rgb, mask=mask, clipped=mask & (rgb > 1).any(-1))
    frame.to_uint8 = lambda display=display: ex.Frame.to_uint8(
        SimpleNamespace(rgb=rgb, scene=None, white_point=lambda: 1.0), display)
    return frame


@pytest.mark.parametrize("display, code, light", [("clamp", 71, 0.063), ("srgb", 144, 0.279)])
def test_the_measures_of_what_the_screen_shows(display, code, light):
    frame = _uniform(0.28, display)
    assert measure(frame, "mean_brightness") == pytest.approx(0.28)
    assert measure(frame, "mean_code") == pytest.approx(code)
    assert measure(frame, "mean_displayed") == pytest.approx(light, abs=0.001)


def test_the_measures_follow_the_frames_own_display():
    scene = ex.Scene(mesh=ex.MeshSpec("plane", resolution=4), material=ex.Material(color=(1, 1, 1), ka=0.0,
                     kd=0.28, ks=0.0), lights=(ex.DirectionalLight(direction=(0, 0, -1)),),
                     view=ex.ViewOptions(models=("phong",), display="srgb"))
    frame = ex.render(scene, window_size=(32, 32))
    assert measure(frame, "mean_code") == pytest.approx(144) and measure(frame, "coverage") == 1.0
    raw = ex.render(scene.with_(view=replace(scene.view, display="clamp")), window_size=(32, 32))
    assert measure(raw, "mean_code") == pytest.approx(71)
    assert np.isnan(measure(SimpleNamespace(mask=np.zeros((4, 4), bool), rgb=np.zeros((4, 4, 3)),
                                            to_uint8=lambda: None), "mean_code"))


def test_the_scene_files_of_the_course_and_examples_did_not_change_their_display():
    for path in Path(SPHERE).parent.glob("*.toml"):
        assert ex.load_scene(path).view.display == "clamp", path


def test_the_numbers_lesson_14_states():
    from explorer.lessons import load_lessons

    lesson = load_lessons().get("14-linear-light-and-the-display")
    text = Path(lesson.path).read_text(encoding="utf-8")
    assert round(1 / srgb_decode(np.array([1 / 255]))[0], -2) == 3300     # sRGB's darkest code
    assert (1 / 0.01 ** 2) / (1 / 1.0 ** 2) == pytest.approx(1e4)         # 1/d², 1 cm … 1 m
    assert 0.25 ** 2.2 == pytest.approx(0.05, abs=0.005)                  # a quarter shows as 5 %
    assert 0.25 ** (1 / 2.2) == pytest.approx(0.53, abs=0.01)             # the E that shows a quarter
    for words in ("code 71", "code 144", "6 % of white", "1/3300", "1000 : 1", "$10^4$", "$cos^{2.2} α$"):
        assert words in text, words
    for linked in ("02-diffuse", "06-light-distance"):
        assert "lesson 14" in Path(load_lessons().get(linked).path).read_text(encoding="utf-8")
