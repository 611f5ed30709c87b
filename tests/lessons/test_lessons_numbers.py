"""The numbers the lessons state, computed independently (numpy quadrature, geometry by hand, the
refractive index) and, where the explorer shows them, measured on its renders.  Each test also
checks that the lesson still says it, so a text and its physics cannot drift apart."""

from __future__ import annotations

import math

import numpy as np
import pytest

import explorer as ex
from explorer.lessons import load_lessons

COURSE = load_lessons()


def _text(lesson_id):
    lesson = COURSE.get(lesson_id)
    return "\n".join([lesson.goal, lesson.intro, *(s.text for s in lesson.steps),
                      *(s.look for s in lesson.steps), *(t.text for t in lesson.tasks)])


@pytest.mark.parametrize("h", [1.0, 10.0, 30.0, 100.0])
def test_the_phong_lobe_reflects_2pi_over_h_plus_2_against_pi_for_lambert(h):
    # l = n: r = n, r·v = cos θ; integrate over the hemisphere of v, weighted by cos θ
    theta = np.linspace(0.0, np.pi / 2, 400_001)
    ring = 2 * np.pi * np.sin(theta)                         # dω = sin θ dθ dφ
    lobe = ex.core.shading.specular_lobe(np.cos(theta), h, np.ones_like(theta))
    assert np.trapezoid(lobe * np.cos(theta) * ring, theta) == pytest.approx(2 * np.pi / (h + 2), rel=1e-6)
    assert np.trapezoid(np.cos(theta) * ring, theta) == pytest.approx(np.pi, rel=1e-9)


def test_lesson_4_says_what_a_unit_of_ks_reflects():
    text = _text("04-consistency")
    assert "2π/(h + 2)" in text and "1/16 at $h = 30$" in text and 2 / (30 + 2) == 1 / 16
    assert "(h + 2)/2π" in text and "Lewis, 1994" in text
    assert "without changing how much light it reflects overall" not in text


def test_the_terminator_of_lesson_5_at_y_0():
    # unit sphere, n = p, light at L: lit where n·(L − p) = n·L − 1 > 0; y = 0: −4x + 4z = 1, x² + z² = 1
    x = (-0.5 + math.sqrt(0.25 + 4 * 2 * (1 - 1 / 16))) / 4
    z = x + 0.25
    assert x * x + z * z == pytest.approx(1.0) and x == pytest.approx(0.571, abs=1e-3)
    # in the picture (camera at z = 5): two thirds of the way from the centre to the outline
    assert (x / (5 - z)) / (math.sqrt(1 - 0.04) / (5 - 0.2)) == pytest.approx(2 / 3, abs=0.01)
    text = _text("05-multiple-lights")
    assert "$x ≈ 0.57$" in text and "$−4x + 2y + 4z > 1$" in text and "only gets the ambient" not in text
    # the render agrees: on the middle row the unlit part starts 2/3 of the way out
    step = COURSE.get("05-multiple-lights").steps[0]
    frame = ex.render(step.scene, "pixel", "phong", window_size=(192, 192))
    row = frame.rgb[96] @ [0.2126, 0.7152, 0.0722]
    covered = np.flatnonzero(frame.mask[96])
    ambient = 0.1 * 0.8 + 1e-9                           # k_a·C_d, grey material, I_a = 1
    unlit = covered[row[covered] <= ambient]
    radius = covered.max() + 0.5 - 96
    assert unlit.size and (unlit.min() - 96) / radius == pytest.approx(2 / 3, abs=0.04)
    assert np.all(unlit > 96)                              # only on the right


def test_the_visible_rim_of_lesson_2_has_n_dot_l_one_fifth():
    # the eye at (0, 0, 5) sees the unit sphere up to the tangent points, where cos = 1/5: n_z = 1/5
    tangent = math.asin(1 / 5)
    for angle in np.linspace(0.0, tangent * (1 - 1e-9), 50)[1:]:
        d = np.array([math.sin(angle), 0.0, -math.cos(angle)])
        o = np.array([0.0, 0.0, 5.0])
        t = -(o @ d) - math.sqrt((o @ d) ** 2 - (o @ o - 1.0))          # the first hit
        assert (o + t * d)[2] >= 0.2 - 1e-9
    # the render agrees: with the light at the camera no pixel falls to the ambient term alone
    step = COURSE.get("02-diffuse").steps[0]
    frame = ex.render(step.scene, "pixel", "phong", window_size=(256, 256))
    y_cd = float(np.array([0.8, 0.4, 0.2]) @ [0.2126, 0.7152, 0.0722])
    y = frame.rgb[frame.mask] @ [0.2126, 0.7152, 0.0722]
    assert y.min() >= y_cd * (0.1 + 0.8 * 0.18)                      # k_a + k_d·(n·l ≈ 0.2)
    assert y.min() < y_cd * (0.1 + 0.8 * 0.4)                        # and it does fall towards it
    text = _text("02-diffuse")
    assert "$n_z = 1/5$" in text and "$n·l = 0.2$" in text and "$n·l → 0$" not in text


def test_the_display_code_of_lesson_2():
    # the linear value 0.28 goes to 8 bits unencoded; sRGB would encode it
    frame = ex.render(COURSE.get("02-diffuse").scene, window_size=(16, 16))
    frame.rgb[frame.mask] = 0.28
    assert int(frame.to_uint8("clamp")[frame.mask][0, 0]) == 71
    srgb = 1.055 * 0.28 ** (1 / 2.4) - 0.055
    assert round(srgb * 255) == 144 and (71 / 255) ** 2.2 == pytest.approx(0.06, abs=0.005)
    text = _text("02-diffuse")
    assert "code 71" in text and "code 144" in text and "6 %" in text


def test_base_reflectances_of_lesson_11():
    assert ((1.33 - 1) / (1.33 + 1)) ** 2 == pytest.approx(0.020, abs=5e-4)
    assert ((1.5 - 1) / (1.5 + 1)) ** 2 == pytest.approx(0.04)
    text = _text("11-fresnel")
    assert "about 0.02 for water" in text and "0.04 for glass and plastics" in text
    assert (1 - math.cos(math.radians(20))) ** 5 == pytest.approx(1e-6, rel=0.3) and "10^{−6}" in text


@pytest.mark.parametrize("theta_i", [0.0, 30.0, 45.0, 60.0, 75.0])
def test_blinns_half_angle_in_and_across_the_plane_of_incidence(theta_i):
    # lesson 7: v leaves r by β; the angle between n and h⃗ is β/2 in the plane, β/(2 cos θ_i) across it
    t, beta = math.radians(theta_i), 1e-4
    n = np.array([0.0, 0.0, 1.0])
    l = np.array([-math.sin(t), 0.0, math.cos(t)])
    r = ex.reflect(l, n)
    in_plane = np.cross([0.0, 1.0, 0.0], r)               # ⊥ r, in the plane of l and n
    across = np.array([0.0, 1.0, 0.0])                    # ⊥ the plane
    for side, expected in ((in_plane, 0.5), (across, 1 / (2 * math.cos(t)))):
        v = r * math.cos(beta) + side / np.linalg.norm(side) * math.sin(beta)
        h = ex.halfway(l, v)
        assert math.acos(min(1.0, float(h @ n))) / beta == pytest.approx(expected, rel=1e-3)
    text = _text("07-blinn-phong")
    assert "$h' = 4h·cos²θ_i$" in text and "$θ_i > 60°$" in text and "Fisher and Woo" in text


def test_a_rounding_error_of_cos_beta_is_harmless_but_pow_of_a_negative_is_not():
    assert 1.0000001 ** 1e6 == pytest.approx(math.exp(0.1), rel=1e-6) and math.exp(0.1) < 1.2
    with np.errstate(invalid="ignore"):
        assert np.isnan(np.power(-0.5, 2.5))
    text = _text("12-hard-cases")
    assert "e^{0.1} ≈ 1.1" in text and "NaN" in text and "can never blow up" not in text
    assert "no jump at the terminator" not in text


def test_phongs_h_0_lobe_stops_before_the_terminator_and_blinns_at_it():
    # lesson 12, step 3: light travelling (1, −1, −1), viewer at infinity v = z: l·v > 0, so at the
    # terminator r·v = −l·v < 0 (Phong's lobe ended earlier) while n·h⃗ = n·v/|l + v| > 0 (Blinn's is cut)
    step = COURSE.get("12-hard-cases").steps[2]
    scene = step.scene.with_(material=step.scene.material.with_(shininess=0.0))
    l = -np.array([1.0, -1.0, -1.0]) / math.sqrt(3)
    assert float(l @ [0.0, 0.0, 1.0]) > 0
    lit = {}
    for model in ("phong", "blinn-phong"):
        frame = ex.render(scene, "pixel", model, window_size=(128, 128))
        y = frame.rgb[64] @ [0.2126, 0.7152, 0.0722]
        jumps = np.flatnonzero(np.diff(y) < -0.2)         # a drop of about k_s·Y(white) = 0.4
        assert jumps.size == 1, model
        lit[model] = int(jumps[0])
    row = frame.rgb[64] @ [0.2126, 0.7152, 0.0722]
    ambient = 0.1 * float(np.array([0.8, 0.4, 0.2]) @ [0.2126, 0.7152, 0.0722])
    terminator = int(np.flatnonzero(frame.mask[64] & (row > ambient + 1e-6)).max())
    assert lit["phong"] < lit["blinn-phong"] == terminator      # Blinn's step is the terminator
