"""The specular lobe plot: the lobes against closed forms, their peak and widths, the SVG/PNG."""

import io
import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import explorer as ex
from explorer.core.models import MODELS, REFLECTION_MODELS
from explorer.insight.lobe import (
    highlight_incidence_deg,
    lobe_curves,
    lobe_plot_png,
    lobe_plot_svg,
    scene_lobe_curves,
)

SVG = "{http://www.w3.org/2000/svg}"


def closed_form(theta_deg, alpha_deg, h, half=False):
    """cos^h(θ − α) (Phong) or cos^h((θ − α)/2) (Blinn, in the plane of incidence), 0 behind."""
    delta = np.radians(np.asarray(theta_deg) - alpha_deg)
    c = np.cos(delta / 2.0 if half else delta)
    return np.where(c > 0, np.clip(c, 0.0, 1.0) ** h, 0.0)


@pytest.mark.parametrize("alpha", [0.0, 20.0, 45.0, 70.0, -35.0])
def test_lobes_match_the_closed_forms(alpha):
    c = lobe_curves(ex.Material(shininess=40.0), alpha, shininess={"blinn-phong": 25.0})
    assert c.mirror_deg == pytest.approx(alpha, abs=1e-9)
    assert c.light == pytest.approx((-math.sin(math.radians(alpha)), 0.0, math.cos(math.radians(alpha))))
    assert c.mirror == pytest.approx((math.sin(math.radians(alpha)), 0.0, math.cos(math.radians(alpha))))
    np.testing.assert_allclose(c["phong"].values, closed_form(c.angles_deg, alpha, 40.0), atol=1e-12)
    np.testing.assert_allclose(c["blinn-phong"].values, closed_form(c.angles_deg, alpha, 25.0, half=True),
                               atol=1e-12)
    assert c.angles_deg[0] == -90.0 and c.angles_deg[-1] == 90.0
    assert np.all(np.diff(c.angles_deg) > 0)


@pytest.mark.parametrize("alpha", [0.0, 12.3, 30.0, 61.7])
def test_phong_peaks_at_the_mirror_direction(alpha):
    for h in (5.0, 50.0, 500.0):
        c = lobe_curves(ex.Material(shininess=h), alpha)
        assert c.angles_deg[np.argmax(c["phong"].values)] == pytest.approx(alpha, abs=1e-9)
        assert c.angles_deg[np.argmax(c["blinn-phong"].values)] == pytest.approx(alpha, abs=1e-9)
        assert c["phong"].values.max() == pytest.approx(1.0)


@pytest.mark.parametrize("h", [2.0, 10.0, 50.0, 200.0, 1000.0])
def test_half_maximum_widths(h):
    c = lobe_curves(ex.Material(shininess=h), 10.0)
    # (r·v)^h = ½ at θ − α = ±arccos(2^(−1/h)); Blinn at twice the angle: cos^h(Δ/2) = ½
    theta_half = math.degrees(math.acos(2.0 ** (-1.0 / h)))
    if 10.0 + theta_half < 90.0:
        assert c["phong"].fwhm_deg == pytest.approx(2 * theta_half, rel=1e-6)
    assert c["blinn-phong"].fwhm_deg > c["phong"].fwhm_deg                  # Blinn is wider at the same h
    if 10.0 + 2 * theta_half < 90.0:
        assert c["blinn-phong"].fwhm_deg == pytest.approx(4 * theta_half, rel=1e-6)
    matched = lobe_curves(ex.Material(shininess=h), 10.0,
                          shininess={"blinn-phong": ex.matched_blinn_exponent(h)})
    assert matched["blinn-phong"].fwhm_deg == pytest.approx(matched["phong"].fwhm_deg, rel=0.03)


def test_width_is_cut_by_the_horizon():
    c = lobe_curves(ex.Material(shininess=1.0), 60.0)   # cos(θ − 60°) > ½ up to θ = 90°
    assert c["phong"].fwhm_deg == pytest.approx(90.0 - 0.0, abs=1e-6)


def test_grazing_light_gives_no_lobe():
    for alpha in (90.0, -90.0):
        c = lobe_curves(ex.Material(shininess=20.0), alpha)
        assert not c["phong"].values.any() and not c["blinn-phong"].values.any()
        assert c["phong"].fwhm_deg is None and c["blinn-phong"].fwhm_deg is None


def test_exponent_zero_is_a_step():
    c = lobe_curves(ex.Material(shininess=0.0), 20.25)     # no sample exactly on the edge (cos = 0)
    inside = np.abs(c.angles_deg - 20.25) < 90.0
    np.testing.assert_array_equal(c["phong"].values, np.where(inside, 1.0, 0.0))


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="incidence_deg"):
        lobe_curves(ex.Material(), 120.0)
    with pytest.raises(ValueError, match="n must"):
        lobe_curves(ex.Material(), 10.0, n=2)
    with pytest.raises(ValueError, match="shininess of blinn-phong"):
        lobe_curves(ex.Material(), 10.0, shininess={"blinn-phong": -1.0})
    with pytest.raises(ValueError, match="material"):
        lobe_curves("shiny", 10.0)
    with pytest.raises(ValueError, match="width"):
        lobe_plot_svg(lobe_curves(ex.Material(), 10.0), width=10)


def test_highlight_incidence_of_a_scene():
    # the viewer looks down −z at the origin; the light comes from 60° off the view axis → α = 30°
    light = ex.DirectionalLight(direction=(-math.sin(math.radians(60)), 0.0, -math.cos(math.radians(60))))
    scene = ex.Scene(lights=(light,), camera=ex.Camera(position=(0.0, 0.0, 5.0)),
                     material=ex.Material(shininess=30.0), view=ex.ViewOptions(blinn_exponent="matched"))
    assert highlight_incidence_deg(scene) == pytest.approx(30.0)
    point = scene.with_(lights=(ex.PointLight(position=(5.0, 0.0, 0.0)),))
    assert highlight_incidence_deg(point) == pytest.approx(45.0)
    c = scene_lobe_curves(scene)
    assert c.incidence_deg == pytest.approx(30.0)
    assert c["blinn-phong"].shininess == pytest.approx(ex.matched_blinn_exponent(30.0))
    with pytest.raises(ValueError, match="light_index"):
        highlight_incidence_deg(scene, 1)
    with pytest.raises(ValueError, match="no lights"):
        highlight_incidence_deg(scene.with_(lights=()))


def _lobe_points(root, key):
    (poly,) = [p for p in root.iter(f"{SVG}polygon") if p.get("class") == f"lobe-{key}"]
    pts = np.array([[float(v) for v in pair.split(",")] for pair in poly.get("points").split()])
    return pts[0], pts[1:]                                          # origin, then the lobe


def test_svg_is_wellformed_and_draws_both_lobes():
    c = lobe_curves(ex.Material(shininess=30.0), 35.0)
    svg = lobe_plot_svg(c, width=360, height=220)
    root = ET.fromstring(svg)
    assert root.tag == f"{SVG}svg" and root.get("viewBox") == "0 0 360 220"
    texts = ["".join(t.itertext()) for t in root.iter(f"{SVG}text")]
    assert any(t.startswith("Phong (r·v)h") for t in texts)
    assert any(t.startswith("Blinn-Phong (n·h⃗)h") for t in texts)
    assert {"n", "l", "r"} <= set(texts)
    for key in ("phong", "blinn-phong"):
        origin, pts = _lobe_points(root, key)
        assert len(pts) == len(c.angles_deg)
        d = pts - origin
        far = d[np.argmax(np.hypot(d[:, 0], d[:, 1]))]
        # the farthest point of the lobe lies along the mirror direction, measured from n (up)
        assert math.degrees(math.atan2(far[0], -far[1])) == pytest.approx(35.0, abs=0.5)
    _, phong = _lobe_points(root, "phong")
    _, blinn = _lobe_points(root, "blinn-phong")
    assert not np.allclose(phong, blinn)


def test_svg_without_labels_has_no_text():
    svg = lobe_plot_svg(lobe_curves(ex.Material(), 20.0), width=120, height=80, labels=False)
    root = ET.fromstring(svg)
    assert not list(root.iter(f"{SVG}text"))
    assert len([p for p in root.iter(f"{SVG}polygon") if p.get("class")]) == 2


def test_png_decodes():
    from PIL import Image
    png = lobe_plot_png(lobe_curves(ex.Material(shininess=30.0), 35.0), width=300, height=200)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    image = Image.open(io.BytesIO(png))
    assert 100 < image.width <= 320 and 50 < image.height <= 220


def test_dict_is_json():
    d = json.loads(json.dumps(lobe_curves(ex.Material(), 90.0).to_dict(), allow_nan=False))
    (phong, blinn) = d["lobes"]
    assert phong["model"] == "phong" and blinn["model"] == "blinn-phong"
    assert phong["fwhm_deg"] is None and len(d["angles_deg"]) == len(phong["values"])


def test_every_registered_model_is_plotted():
    """Each model of the registry gets its lobe, its polygon and its legend line; Phong with W(α)
    has Phong's lobe and names its weight W(α) = k_s + (1 − k_s)(1 − cos α)⁵ (0.07 at α = 60°)."""
    c = lobe_curves(ex.Material(shininess=30.0, ks=0.04), 60.0, models=MODELS)
    assert [lobe.model for lobe in c.lobes] == list(MODELS)
    root = ET.fromstring(lobe_plot_svg(c, width=480, height=300))
    for model in MODELS:
        origin, pts = _lobe_points(root, model)
        assert len(pts) == len(c.angles_deg) and np.ptp(pts[:, 1]) > 10      # drawn, not flat
        (legend,) = [t for t in root.iter(f"{SVG}text") if t.get("class") == f"legend-{model}"]
        assert "".join(legend.itertext()).startswith(REFLECTION_MODELS[model].title + " (")
    np.testing.assert_array_equal(c["phong-fresnel"].values, c["phong"].values)
    assert c["phong"].weight == 0.04
    assert c["phong-fresnel"].weight == pytest.approx(0.04 + 0.96 * 0.5 ** 5, rel=1e-12)
    text = "".join(next(t for t in root.iter(f"{SVG}text") if t.get("class") == "legend-phong-fresnel")
                   .itertext())
    assert "W(α) = 0.07" in text
    with pytest.raises(KeyError, match="no lobe of model"):
        lobe_curves(ex.Material(), 10.0, models=("phong",))["blinn-phong"]
    with pytest.raises(ValueError, match="models must list different"):
        lobe_curves(ex.Material(), 10.0, models=("phong", "phong"))
