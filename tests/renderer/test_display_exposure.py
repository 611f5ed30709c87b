"""The displays for comparisons: "exposure" (the tone map with a fixed white point, E = 4 → 255,
so that a brighter scene looks brighter) and "tonemap-srgb" (the frame's tone map, then the sRGB
encoding).  The mappings are written out here from the formulas (extended Reinhard, IEC 61966-2-1)."""

from __future__ import annotations

import numpy as np
import pytest

import explorer as ex
from explorer.core.scene import DISPLAYS
from explorer.lessons.measures import measure


def reinhard(e, white):
    e = np.maximum(e, 0.0)
    return e * (1 + e / white**2) / (1 + e)


def srgb(x):
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def codes(x):
    return np.round(np.clip(x, 0.0, 1.0) * 255).astype(np.uint8)


def _frame(intensity, display):
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", 32), lights=(ex.PointLight((2, 2, 5), intensity=intensity),),
                     material=ex.Material(ka=0.1, kd=0.6, ks=0.3, shininess=20.0),
                     view=ex.ViewOptions(display=display))
    return ex.render(scene, window_size=(64, 64))


def test_the_displays_are_offered():
    assert DISPLAYS == ("clamp", "tonemap", "srgb", "exposure", "tonemap-srgb")


@pytest.mark.parametrize("intensity", [0.5, 2.0, 9.0])
def test_exposure_is_reinhard_with_white_4_in_every_frame(intensity):
    frame = _frame(intensity, "exposure")
    expected = codes(reinhard(frame.rgb, 4.0))
    assert np.array_equal(frame.to_uint8(), expected)
    assert np.array_equal(frame.to_uint8(white=1.0), expected)            # no per-frame white


@pytest.mark.parametrize("intensity", [0.5, 3.0])
def test_tonemap_srgb_is_the_frames_tone_map_then_srgb(intensity):
    frame = _frame(intensity, "tonemap-srgb")
    white = max(1.0, frame.rgb[frame.mask].max())
    got = frame.to_uint8().astype(int)
    want = codes(srgb(reinhard(frame.rgb, white))).astype(int)
    assert np.abs(got - want).max() <= 1 and (got == want).mean() > 0.99   # rounding at the .5 codes
    if intensity == 0.5:                                                  # nothing to compress: sRGB
        assert np.array_equal(frame.to_uint8(), frame.to_uint8(display="srgb"))


def test_with_exposure_a_brighter_highlight_looks_brighter_with_tonemap_its_peak_is_always_white():
    def peak(intensity, display):
        return int(_frame(intensity, display).to_uint8().max())
    assert [peak(i, "tonemap") for i in (2.0, 4.0, 8.0)] == [255, 255, 255]
    exposure = [peak(i, "exposure") for i in (1.0, 2.0, 4.0)]
    assert exposure[0] < exposure[1] < exposure[2]
    means = [measure(_frame(i, "exposure"), "mean_code") for i in (2.0, 4.0, 8.0)]
    assert means[0] < means[1] < means[2]
