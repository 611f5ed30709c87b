"""The formula panel: terms kept and omitted as the plan says, numbers substituted, offline rendering."""

import base64
import io
import xml.etree.ElementTree as ET

import pytest

import explorer as ex
from explorer.insight.formula import formula_data_url, formula_image, formula_lines, to_text
from explorer.insight.probe import probe_point

MATERIAL = ex.Material(color=(1.0, 0.5, 0.25), ka=0.2, kd=0.5, ks=0.3, shininess=2.0)
POINT = ex.PointLight(position=(3.0, 0.0, 4.0), attenuation=(1.0, 0.2, 0.04))
SUN = ex.DirectionalLight(direction=(0.0, 0.0, -1.0), color=(1.0, 0.0, 0.0), intensity=0.5)
HAND = ex.Scene(material=MATERIAL, lights=(POINT, SUN), camera=ex.Camera(position=(0.0, 0.0, 5.0)),
                viewer="infinite")


def joined(scene, model="phong", probe=None):
    return "\n".join(formula_lines(scene, model, probe))


# --- which terms are written --------------------------------------------------------------------

def test_general_formula_for_two_lights():
    lines = formula_lines(HAND, "phong")
    assert lines[0] == (r"$E = E_a + \sum_{i=1}^{2} \dfrac{E_{d,i} + E_{s,i}}"
                        r"{c_1 + c_2\,d_i + c_3\,d_i^2}$")
    assert lines[1] == (r"$E = E_a + \dfrac{E_{d,1} + E_{s,1}}{1 + 0.2\,d_{1} + 0.04\,d_{1}^2}"
                        r" + E_{d,2} + E_{s,2}$")


def test_constants_are_substituted():
    text = joined(HAND)
    assert r"E_a = I_a\,C_d\,k_a = 1\cdot (1, 0.5, 0.25)\cdot 0.2 = (0.2, 0.1, 0.05)" in text
    assert r"E_{d,2} = I_{2}\,C_d\,k_d\,\cos\alpha_{2} = (0.5, 0, 0)\cdot (1, 0.5, 0.25)\cdot 0.5" in text
    assert r"E_{s,1} = I_{1}\,C_s\,k_s\,(r_{1}\cdot v)^h = 1\cdot 1\cdot 0.3\,(r_{1}\cdot v)^{2}" in text
    assert r"\dfrac{1}{1 + 0.2\,d_{1} + 0.04\,d_{1}^2}" in text


def test_ks_zero_removes_every_specular_term():
    text = joined(HAND.with_(material=MATERIAL.with_(ks=0.0)))
    assert "E_{s" not in text and "r_{1}" not in text
    assert "E_{d,1}" in text


def test_ka_zero_removes_the_ambient_term():
    text = joined(HAND.with_(material=MATERIAL.with_(ka=0.0)))
    assert "E_a" not in text
    assert formula_lines(HAND.with_(material=MATERIAL.with_(ka=0.0)), "phong")[0].startswith(
        r"$E = \sum_{i=1}^{2}")


def test_attenuation_identity_has_no_denominator():
    scene = HAND.with_(lights=(POINT.with_(attenuation=(1.0, 0.0, 0.0)), SUN))
    text = joined(scene)
    assert "c_1" not in text and "frac" not in text and "att" not in text
    assert formula_lines(scene, "phong")[0] == r"$E = E_a + \sum_{i=1}^{2} (E_{d,i} + E_{s,i})$"


def test_constant_attenuation():
    scene = HAND.with_(lights=(POINT.with_(attenuation=(2.0, 0.0, 0.0)),))
    lines = formula_lines(scene, "phong")
    assert lines[1] == r"$E = E_a + \dfrac{E_{d,1} + E_{s,1}}{2}$"
    assert any(r"f_{\mathrm{att},1} = 1/c_1 = 1/2 = 0.5" in s for s in lines)


def test_one_light_has_no_sum():
    lines = formula_lines(HAND.with_(lights=(SUN,)), "phong")
    assert lines[0] == r"$E = E_a + E_{d,1} + E_{s,1}$"
    assert len([s for s in lines if s.startswith("$E = ")]) == 1     # the explicit form is the same


def test_switched_off_light_is_not_in_the_sum():
    scene = HAND.with_(lights=(POINT.with_(enabled=False), SUN))
    lines = formula_lines(scene, "phong")
    assert lines[0] == r"$E = E_a + E_{d,2} + E_{s,2}$"
    assert "light 1 (point): skipped — switched off" in lines
    assert not any("E_{d,1}" in s for s in lines)
    three = HAND.with_(lights=(POINT, SUN.with_(enabled=False), SUN))
    assert formula_lines(three, "phong")[0].startswith(r"$E = E_a + \sum_{i \in \{1, 3\}}")


def test_no_lights_and_black():
    assert formula_lines(HAND.with_(lights=()), "phong")[0] == "$E = E_a$"
    black = formula_lines(HAND.with_(lights=(), material=MATERIAL.with_(ka=0.0)), "phong")
    assert black[0] == "$E = 0$" and "(no term contributes: the image is black)" in black


def test_fresnel_and_blinn():
    scene = HAND.with_(material=MATERIAL.with_(fresnel=True))
    phong = joined(scene, "phong")
    assert r"W(\alpha_{1}) = k_s + (1 - k_s)(1 - \cos\alpha_{1})^5 = 0.3 + 0.7" in phong
    assert r"C_s\,W(\alpha_{1})\,(r_{1}\cdot v)^h" in phong
    blinn = joined(scene, "blinn-phong")
    assert r"(n\cdot\vec{h}_{1})^h" in blinn and r"r_{1}\cdot v" not in blinn
    matched = joined(scene.with_(view=ex.ViewOptions(blinn_exponent="matched")), "blinn-phong")
    h = ex.matched_blinn_exponent(2.0)
    assert rf"^{{{h:.3g}}}" in matched and "(n\\cdot\\vec{h}_{1})^{h'}" in matched
    assert f"$h' = {h / 2.0:.3g}\\,h = {h:.3g}$" in matched


def test_constant_halfway_vector_is_noted():
    scene = HAND.with_(lights=(SUN,))                     # directional light, viewer at infinity
    assert any("constant: computed once" in s for s in formula_lines(scene, "blinn-phong"))
    assert not any("computed once" in s for s in formula_lines(HAND, "blinn-phong"))


# --- with a probe result --------------------------------------------------------------------------

def test_probe_values_are_substituted():
    # the hand-computed point of test_insight_probe: n·l₁ = 0.8, d₁ = 5, r₁·v = 0.8, f_att = 1/3
    probe = probe_point(HAND, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), "phong")
    lines = formula_lines(HAND, "phong", probe)
    text = "\n".join(lines)
    assert r"n\cdot l_{1} = 0.8,\ d_{1} = 5,\ r_{1}\cdot v = 0.8" in text
    assert r"d_{2} = \infty" in text
    assert r"\quad = 1\cdot (1, 0.5, 0.25)\cdot 0.5\cdot 0.8 = (0.4, 0.2, 0.1)" in text
    assert r"\quad = 1\cdot 1\cdot 0.3\cdot 0.8^{2} = 0.192" in text
    assert r"= \dfrac{1}{1 + 0.2\,d_{1} + 0.04\,d_{1}^2} = 0.333" in text
    # E = E_a + (E_d,1 + E_s,1)/3 + E_d,2 + E_s,2 = (0.797, 0.231, 0.147)
    assert lines[-1].endswith("= (0.797, 0.231, 0.147)$")


def test_probe_behind_the_surface_says_why():
    probe = probe_point(HAND, (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), "phong")
    text = joined(HAND, "phong", probe)
    assert "(light behind the surface: no highlight)" in text


def test_vertex_probe_shows_the_blend():
    from explorer.insight.probe import probe_with_plan, scene_plan
    p = scene_plan(HAND, "phong")
    r = probe_with_plan(p, [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, [0.5, 0.25, 0.25],
                        shading="vertex")
    last = formula_lines(HAND, "phong", r)[-1]
    assert last.startswith("per vertex (Gouraud): $E = w_1 E(p_1)") and r"0.5\cdot" in last


def test_mismatched_probe_is_refused():
    probe = probe_point(HAND, (0, 0, 0), (0, 0, 1), "blinn-phong")
    with pytest.raises(ValueError, match="another configuration"):
        formula_lines(HAND, "phong", probe)
    with pytest.raises(ValueError, match="notation"):
        formula_lines(HAND, "phong", notation="latex")
    with pytest.raises(ValueError, match="source"):
        formula_lines("sphere", "phong")


def test_other_sources():
    plan = ex.plan(MATERIAL, [SUN], view_direction=(0, 0, -1), model="blinn-phong")
    assert formula_lines(plan)[0] == r"$E = E_a + E_{d,1} + E_{s,1}$"
    with pytest.raises(ValueError, match="differs"):
        formula_lines(plan, "phong")
    assert formula_lines((MATERIAL.with_(ks=0.0), [SUN]), "phong")[0] == r"$E = E_a + E_{d,1}$"


# --- plain text -----------------------------------------------------------------------------------

def test_plain_text():
    lines = formula_lines(HAND, "phong", notation="text")
    assert lines[0] == "E = E_a + Σ_{i=1..2} (E_d,i + E_s,i)/(c₁ + c₂ d_i + c₃ d_i²)"
    assert lines[1] == "E = E_a + (E_d,1 + E_s,1)/(1 + 0.2 d₁ + 0.04 d₁²) + E_d,2 + E_s,2"
    assert not any("$" in s or "\\" in s for s in lines)
    assert to_text(r"$(n\cdot\vec{h}_{1})^{h'} = 1\times10^{-5}$, d = $\infty$") \
        == "(n·h⃗₁)^h' = 1×10⁻⁵, d = ∞"
    assert to_text(r"$\sum_{i \in \{1, 3\}} x_i$") == "Σ_{i ∈ {1, 3}} x_i"


# --- offline rendering ----------------------------------------------------------------------------

CONFIGS = [
    ("no lights", HAND.with_(lights=())),
    ("black", HAND.with_(lights=(), material=MATERIAL.with_(ka=0.0))),
    ("one directional", HAND.with_(lights=(SUN,))),
    ("point, identity attenuation", HAND.with_(lights=(POINT.with_(attenuation=(1, 0, 0)),))),
    ("two lights", HAND),
    ("four lights, one off, constant", HAND.with_(lights=(POINT, SUN.with_(enabled=False),
                                                          POINT.with_(attenuation=(3, 0, 0)), SUN))),
    ("ks = 0", HAND.with_(material=MATERIAL.with_(ks=0.0))),
    ("fresnel, matched", HAND.with_(material=MATERIAL.with_(fresnel=True),
                                    view=ex.ViewOptions(blinn_exponent="matched"))),
    ("tiny numbers", HAND.with_(material=MATERIAL.with_(shininess=900.0, kd=1e-7))),
]


@pytest.mark.parametrize("model", ex.core.scene.MODELS)
@pytest.mark.parametrize("name,scene", CONFIGS, ids=[c[0] for c in CONFIGS])
def test_every_generated_line_renders(name, scene, model):
    probe = probe_point(scene, (0.2, -0.1, 0.0), (0.1, 0.0, 1.0), model)
    for with_probe in (None, probe):
        lines = formula_lines(scene, model, with_probe)
        svg = formula_image(lines)
        root = ET.fromstring(svg)
        assert root.tag == "{http://www.w3.org/2000/svg}svg"
        assert len(root.findall("{http://www.w3.org/2000/svg}svg")) == len(lines)
        ids = [e.get("id") for e in root.iter() if e.get("id")]
        assert len(ids) == len(set(ids))                    # ids made unique per line
        assert b"http" not in svg.replace(b"http://www.w3.org/", b"")   # nothing to fetch


def test_png_and_data_url():
    from PIL import Image
    lines = formula_lines(HAND, "phong")
    png = formula_image(lines, fmt="png", fontsize=12, dpi=80)
    image = Image.open(io.BytesIO(png))
    assert image.mode == "RGBA" and image.height > 20 * len(lines) * 0.5
    assert image.getextrema()[3][1] == 255                  # something drawn, opaque ink
    url = formula_data_url(lines)
    assert url.startswith("data:image/svg+xml;base64,")
    assert base64.b64decode(url.split(",", 1)[1]) == formula_image(lines)
    assert formula_data_url(lines, fmt="png", dpi=80, fontsize=12).startswith("data:image/png;base64,")


def test_bad_mathtext_and_arguments_are_refused():
    with pytest.raises(ValueError, match="mathtext cannot render"):
        formula_image([r"$\notacommand{x}$"])
    with pytest.raises(ValueError, match="fmt"):
        formula_image(["x"], fmt="gif")
    with pytest.raises(ValueError, match="lines"):
        formula_image("E = E_a")
    with pytest.raises(ValueError, match="color"):
        formula_image(["x"], color="red; background: url(x)")
    with pytest.raises(ValueError, match="fontsize"):
        formula_image(["x"], fontsize=1000)


def test_rendering_from_worker_threads():
    from concurrent.futures import ThreadPoolExecutor
    jobs = [[rf"$E_{{d,{k}}} = {k}\cdot 0.5 = {k / 2}$"] for k in range(1, 9)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        images = list(pool.map(lambda lines: formula_image(lines, fmt="png", dpi=60), jobs))
    assert all(png[:8] == b"\x89PNG\r\n\x1a\n" for png in images)
    assert len(set(images)) == len(jobs)
