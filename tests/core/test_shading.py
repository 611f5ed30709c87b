"""The lecture's formulas against numbers computed by hand, and `shade` against an independent
evaluation that forms the vectors l, v, r = 2n(n·l) − l and h = (l + v)/|l + v| explicitly.

Conventions: n is the unit normal, l the unit vector to the light, v the unit vector to the
viewer; angles are measured in the xz-plane from n = (0, 0, 1), positive towards +x.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import explorer as ex
from explorer.core.shading import lambert, specular_lobe

SQRT2, SQRT3 = math.sqrt(2.0), math.sqrt(3.0)
N_UP = np.array([[0.0, 0.0, 1.0]])
ORIGIN = np.zeros((1, 3))


def unit_at(degrees: float) -> tuple[float, float, float]:
    """The unit vector at ``degrees`` from n = (0, 0, 1) in the xz-plane: (sin θ, 0, cos θ)."""
    t = math.radians(degrees)
    return (math.sin(t), 0.0, math.cos(t))


def towards(l: tuple[float, float, float]) -> ex.DirectionalLight:
    """A directional light whose l (towards the light) is ``l``: it travels along −l."""
    return ex.DirectionalLight(direction=tuple(-c for c in l))


def looking_along(v: tuple[float, float, float]) -> dict[str, tuple[float, ...]]:
    """view_direction for a viewer at infinity whose v (towards the viewer) is ``v``."""
    return {"view_direction": tuple(-c for c in v)}


def close(actual, expected, tol=1e-12):
    np.testing.assert_allclose(np.asarray(actual, dtype=float), np.asarray(expected, dtype=float),
                               rtol=tol, atol=tol)


# --- plain formula values, computed by hand from the lecture's definitions --------------------

def test_ambient_is_ia_times_cd_times_ka():
    # E_a = I_a·C_d·k_a with I_a = 0.5·(1, 0.8, 0.6), C_d = (0.8, 0.4, 0.2), k_a = 0.25:
    # 0.5·(1·0.8, 0.8·0.4, 0.6·0.2)·0.25 = 0.125·(0.8, 0.32, 0.12) = (0.1, 0.04, 0.015)
    amb = ex.AmbientLight(color=(1.0, 0.8, 0.6), intensity=0.5)
    mat = ex.Material(color=(0.8, 0.4, 0.2), ka=0.25, kd=0.7, ks=0.2)
    close(ex.ambient(amb, mat), [0.1, 0.04, 0.015])
    # with no lights, shade is E_a everywhere, whatever the normal (even a zero one)
    normals = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    rgb = ex.shade(np.zeros((3, 3)), normals, mat, [], eye=(0, 0, 5), ambient=amb)
    close(rgb, [[0.1, 0.04, 0.015]] * 3)


def test_default_ambient_light_is_white_intensity_one():
    # the seed's E_a = C_d·k_a: I_a = 1 → (0.8, 0.4, 0.2)·0.5 = (0.4, 0.2, 0.1)
    mat = ex.Material(color=(0.8, 0.4, 0.2), ka=0.5)
    close(ex.shade(ORIGIN, N_UP, mat, [], view_direction=(0, 0, -1)), [[0.4, 0.2, 0.1]])


@pytest.mark.parametrize(("degrees", "cos_alpha"), [(0.0, 1.0), (60.0, 0.5), (90.0, 0.0), (120.0, 0.0)])
def test_diffuse_is_lambert(degrees, cos_alpha):
    # E_d = I·C_d·k_d·cos α; I = 2·(1, 0.5, 0.25) = (2, 1, 0.5), C_d = (0.8, 0.4, 0.2), k_d = 0.5:
    # I·C_d·k_d = (1.6, 0.4, 0.1)·0.5 = (0.8, 0.2, 0.05);  at 60°: cos α = 0.5 → (0.4, 0.1, 0.025);
    # at 90° cos α = 0, at 120° n·l = −0.5 → max(0, n·l) = 0
    light = ex.DirectionalLight(direction=tuple(-c for c in unit_at(degrees)), color=(1, 0.5, 0.25),
                                intensity=2.0)
    mat = ex.Material(color=(0.8, 0.4, 0.2), ka=0.0, kd=0.5, ks=0.0)
    expected = np.array([0.8, 0.2, 0.05]) * cos_alpha
    close(ex.shade(ORIGIN, N_UP, mat, [light], view_direction=(0, 0, -1)), [expected])
    close(ex.diffuse(light, mat, np.array([math.cos(math.radians(degrees))])), [expected])


def test_lambert_clamps_at_zero():
    assert lambert(np.array([0.25, 0.0, -0.5])).tolist() == [0.25, 0.0, 0.0]


def test_reflect_mirrors_l_about_n():
    # l at +45°: l = (1/√2, 0, 1/√2), n·l = 1/√2; r = 2n(n·l) − l = (0, 0, √2) − l = (−1/√2, 0, 1/√2)
    r = ex.reflect(np.array(unit_at(45.0)), np.array([0.0, 0.0, 1.0]))
    close(r, [-1 / SQRT2, 0.0, 1 / SQRT2], 1e-15)


def test_halfway_is_the_bisector():
    # l at +45°, v at −15°: h = (l + v)/|l + v| lies at (45° − 15°)/2 = +15°
    h = ex.halfway(np.array(unit_at(45.0)), np.array(unit_at(-15.0)))
    close(h, unit_at(15.0), 1e-15)


# Phong: l at +45° → r at −45°; v at −15° → r·v = cos(−45° − (−15°)) = cos 30° = √3/2.
# Material C_s = (1, 1, 0.5), k_s = 0.4, light I = (1, 0.5, 1): I·C_s·k_s = (0.4, 0.2, 0.2).
PHONG_CASES = [(2.0, 0.75),                 # (√3/2)² = 3/4
               (10.0, 0.75 ** 5),           # (√3/2)^10 = (3/4)^5 = 0.2373046875
               (1.0, SQRT3 / 2)]


@pytest.mark.parametrize(("h", "lobe"), PHONG_CASES)
def test_phong_specular_hand_values(h, lobe):
    light = ex.DirectionalLight(direction=tuple(-c for c in unit_at(45.0)), color=(1.0, 0.5, 1.0))
    mat = ex.Material(ka=0.0, kd=0.0, ks=0.4, shininess=h, specular_color=(1.0, 1.0, 0.5))
    expected = np.array([0.4, 0.2, 0.2]) * lobe
    rgb = ex.shade(ORIGIN, N_UP, mat, [light], **looking_along(unit_at(-15.0)), model="phong")
    close(rgb, [expected])
    close(ex.phong_specular(light, mat, np.array([SQRT3 / 2]), np.array([1 / SQRT2])), [expected])


@pytest.mark.parametrize(("h", "lobe"), PHONG_CASES)
def test_phong_specular_local_viewer_and_point_light_give_the_same(h, lobe):
    # the same geometry with an eye at p + 4v and a point light at p + 3l (attenuation (1, 0, 0)),
    # anywhere in space
    mat = ex.Material(ka=0.0, kd=0.0, ks=0.4, shininess=h, specular_color=(1.0, 1.0, 0.5))
    expected = np.array([0.4, 0.2, 0.2]) * lobe
    for p in [(0.0, 0.0, 0.0), (1.5, -2.0, 3.25)]:
        l, v = np.array(unit_at(45.0)), np.array(unit_at(-15.0))
        light = ex.PointLight(position=tuple(p + 3 * l), color=(1.0, 0.5, 1.0))
        rgb = ex.shade(np.array([p]), N_UP, mat, [light], eye=tuple(p + 4 * v), model="phong")
        close(rgb, [expected])


@pytest.mark.parametrize("viewer", ["infinite", "local"])
def test_blinn_phong_specular_hand_values(viewer):
    # h = (l + v)/|l + v| at +15° (l at +45°, v at −15°): n·h = cos 15°;
    # exponent 2: cos² 15° = (1 + cos 30°)/2 = (2 + √3)/4 = 0.9330127018922193
    # I·C_s·k_s = (1, 0.5, 1)·(1, 1, 0.5)·0.4 = (0.4, 0.2, 0.2)
    mat = ex.Material(ka=0.0, kd=0.0, ks=0.4, shininess=2.0, specular_color=(1.0, 1.0, 0.5))
    expected = np.array([0.4, 0.2, 0.2]) * (2 + SQRT3) / 4
    if viewer == "infinite":
        light = ex.DirectionalLight(direction=tuple(-c for c in unit_at(45.0)), color=(1.0, 0.5, 1.0))
        rgb = ex.shade(ORIGIN, N_UP, mat, [light], **looking_along(unit_at(-15.0)), model="blinn-phong")
    else:
        light = ex.PointLight(position=tuple(3 * np.array(unit_at(45.0))), color=(1.0, 0.5, 1.0))
        rgb = ex.shade(ORIGIN, N_UP, mat, [light], eye=tuple(2 * np.array(unit_at(-15.0))),
                       model="blinn-phong")
    close(rgb, [expected])
    close(ex.blinn_specular(light, mat, np.array([math.cos(math.radians(15))]), np.array([1.0])),
          [expected])


def test_attenuation_formula():
    # f_att = 1/(c1 + c2·d + c3·d²) with (1, 0.5, 0.25): d = 0 → 1/1; d = 2 → 1/(1 + 1 + 1) = 1/3;
    # d = 4 → 1/(1 + 2 + 4) = 1/7
    close(ex.attenuation(np.array([0.0, 2.0, 4.0]), (1.0, 0.5, 0.25)), [1.0, 1 / 3, 1 / 7])
    # the physical 1/d²: d = 2 → 1/4
    close(ex.attenuation(np.array([2.0]), (0.0, 0.0, 1.0)), [0.25])


@pytest.mark.parametrize("model", ["phong", "blinn-phong"])
def test_point_light_divides_diffuse_and_specular(model):
    # light at (0, 0, 2) above the point: d = 2, l = n → cos α = 1; eye at (0, 0, 5) → v = n,
    # so r = n and r·v = 1 (Blinn: h = n, n·h = 1).  E = (E_d + E_s)/(1 + 0.5·2 + 0.25·2²)
    # = (0.6 + 0.3)/3 = 0.3 per channel
    mat = ex.Material(color=(1, 1, 1), ka=0.0, kd=0.6, ks=0.3, shininess=20)
    light = ex.PointLight(position=(0, 0, 2), attenuation=(1.0, 0.5, 0.25))
    close(ex.shade(ORIGIN, N_UP, mat, [light], eye=(0, 0, 5), model=model), [[0.3, 0.3, 0.3]])
    # a directional light along the same l is not attenuated: 0.6 + 0.3 = 0.9
    close(ex.shade(ORIGIN, N_UP, mat, [towards((0, 0, 1))], eye=(0, 0, 5), model=model), [[0.9] * 3])
    # constant attenuation (2, 0, 0) halves: 0.45
    halved = ex.PointLight(position=(0, 0, 2), attenuation=(2.0, 0.0, 0.0))
    close(ex.shade(ORIGIN, N_UP, mat, [halved], eye=(0, 0, 5), model=model), [[0.45] * 3])


def test_fresnel_schlick_values():
    # W(α) = k_s + (1 − k_s)(1 − cos α)^5, k_s = 0.2:
    # cos α = 1 → 0.2;  cos α = 0.5 → 0.2 + 0.8/32 = 0.225;  cos α = 0 → 1
    close(ex.fresnel(0.2, np.array([1.0, 0.5, 0.0])), [0.2, 0.225, 1.0])


@pytest.mark.parametrize("model", ["phong", "blinn-phong"])
def test_fresnel_replaces_ks_in_shade(model):
    # l at +60° (cos α = 0.5), v = r at −60°: r·v = 1 (Blinn: h = n, n·h = 1), so the lobe is 1
    # and E_s = I·C_s·W(α) = 0.225 with Fresnel, I·C_s·k_s = 0.2 without
    mat = ex.Material(ka=0.0, kd=0.0, ks=0.2, shininess=30)
    light = [towards(unit_at(60.0))]
    view = looking_along(unit_at(-60.0))
    close(ex.shade(ORIGIN, N_UP, mat.with_(fresnel=True), light, **view, model=model), [[0.225] * 3])
    close(ex.shade(ORIGIN, N_UP, mat, light, **view, model=model), [[0.2] * 3])


def test_several_lights_add_up():
    # E = E_a + Σ_i (E_d,i + E_s,i)/att_i at p = 0, n = (0, 0, 1), viewer at infinity with v = n.
    # C_d = (1, 0.5, 0.25), k_a = 0.1, k_d = 0.6, k_s = 0.2, h = 10, C_s white, I_a = 1.
    # E_a = (0.1, 0.05, 0.025).
    # A: point light at (0, 0, 2), white, att (1, 0.5, 0.25) → 1/3; l = n: cos α = 1, r·v = 1:
    #    E_d = (0.6, 0.3, 0.15), E_s = (0.2, 0.2, 0.2); (E_d + E_s)/3 = (0.8, 0.5, 0.35)/3
    # B: directional, l at 60°, colour (1, 1, 0.5): cos α = 0.5; r at −60°: r·v = 0.5 → 0.5^10 = 1/1024
    #    E_d = (1, 1, 0.5)·C_d·0.6·0.5 = (0.3, 0.15, 0.0375); E_s = (1, 1, 0.5)·0.2/1024
    # C (switched off) and D (intensity 0) add nothing.
    mat = ex.Material(color=(1.0, 0.5, 0.25), ka=0.1, kd=0.6, ks=0.2, shininess=10)
    lights = [ex.PointLight(position=(0, 0, 2), attenuation=(1.0, 0.5, 0.25)),
              ex.DirectionalLight(direction=tuple(-c for c in unit_at(60.0)), color=(1.0, 1.0, 0.5)),
              ex.PointLight(position=(0, 0, 1), enabled=False),
              ex.DirectionalLight(direction=(0, 0, -1), intensity=0.0)]
    expected = (np.array([0.1, 0.05, 0.025]) + np.array([0.8, 0.5, 0.35]) / 3
                + np.array([0.3, 0.15, 0.0375]) + np.array([1.0, 1.0, 0.5]) * 0.2 / 1024)
    close(ex.shade(ORIGIN, N_UP, mat, lights, view_direction=(0, 0, -1)), [expected])
    # spelled out: R = 0.1 + 0.8/3 + 0.3 + 0.2/1024 = 0.6668619791666...
    assert ex.shade(ORIGIN, N_UP, mat, lights, view_direction=(0, 0, -1))[0, 0] == pytest.approx(
        0.6668619791666667, abs=1e-15)


def test_colours_multiply_component_wise():
    # a red light on a green material: I·C_d = (1, 0, 0)·(0, 1, 0) = 0 → no diffuse at all, but
    # the white highlight colour reflects the light's red: I·C_s·k_s = (1, 0, 0)·0.5
    mat = ex.Material(color=(0.0, 1.0, 0.0), ka=0.0, kd=1.0, ks=0.5, shininess=5)
    red = [ex.DirectionalLight(direction=(0, 0, -1), color=(1.0, 0.0, 0.0))]
    close(ex.shade(ORIGIN, N_UP, mat, red, view_direction=(0, 0, -1)), [[0.5, 0.0, 0.0]])


def test_specular_color_tints_the_highlight():
    # l = v = n: the lobe is 1; E_s = I·C_s·k_s = (1, 1, 1)·(0.2, 0.4, 1)·0.5 = (0.1, 0.2, 0.5)
    mat = ex.Material(ka=0.0, kd=0.0, ks=0.5, specular_color=(0.2, 0.4, 1.0))
    light = [ex.DirectionalLight(direction=(0, 0, -1))]
    close(ex.shade(ORIGIN, N_UP, mat, light, view_direction=(0, 0, -1)), [[0.1, 0.2, 0.5]])
    # default C_s is white: the highlight takes the light's colour, (1, 0.5, 0)·0.5
    orange = [ex.DirectionalLight(direction=(0, 0, -1), color=(1.0, 0.5, 0.0))]
    close(ex.shade(ORIGIN, N_UP, mat.with_(specular_color=(1, 1, 1)), orange,
                   view_direction=(0, 0, -1)), [[0.5, 0.25, 0.0]])


def test_view_direction_is_where_the_camera_looks():
    # looking down −z from far away: v = −(0, 0, −3)/3 = (0, 0, 1) = n; with l = n, r·v = 1
    mat = ex.Material(color=(1, 1, 1), ka=0.0, kd=0.0, ks=1.0, shininess=100)
    light = [ex.DirectionalLight(direction=(0, 0, -1))]
    close(ex.shade(ORIGIN, N_UP, mat, light, view_direction=(0, 0, -3)), [[1.0, 1.0, 1.0]])
    # looking up +z: v = (0, 0, −1), the viewer is behind the surface, r·v = −1 → no highlight
    close(ex.shade(ORIGIN, N_UP, mat, light, view_direction=(0, 0, 3)), [[0.0, 0.0, 0.0]])


def test_result_is_linear_unclamped_float64():
    # two white lights along n on k_d = 1, C_d = 1: E_d = 1 + 1 = 2 (HDR, not clipped to 1)
    mat = ex.Material(color=(1, 1, 1), ka=0.0, kd=1.0, ks=0.0)
    lights = [ex.DirectionalLight(direction=(0, 0, -1))] * 2
    rgb = ex.shade(np.zeros((4, 3)), np.tile(N_UP, (4, 1)), mat, lights, view_direction=(0, 0, -1))
    assert rgb.dtype == np.float64 and rgb.shape == (4, 3) and rgb.flags.c_contiguous
    close(rgb, np.full((4, 3), 2.0))


def test_specular_lobe_function():
    # (cos β)^h inside the lobe; 0 where cos β <= 0 or the light is behind (n·l <= 0)
    lobe = specular_lobe(np.array([0.5, 0.5, -0.5, 0.5]), 3.0, np.array([1.0, 0.2, 1.0, -0.1]))
    assert lobe.tolist() == [0.125, 0.125, 0.0, 0.0]


def test_matched_blinn_exponent():
    # h = 1: the Phong lobe cos θ halves at θ½ = 60°; Blinn's n·h is then cos 30°, so
    # h' = ln ½/ln cos 30° = −0.6931472/−0.1438410 = 4.8188
    assert ex.matched_blinn_exponent(1.0) == pytest.approx(math.log(0.5) / math.log(math.cos(math.pi / 6)))
    assert ex.matched_blinn_exponent(1.0) == pytest.approx(4.8188, abs=1e-4)
    for h in [5.0, 50.0, 500.0]:
        hb = ex.matched_blinn_exponent(h)
        theta = math.acos(0.5 ** (1 / h))              # Phong falls to ½ here (normal incidence)
        assert math.cos(theta / 2) ** hb == pytest.approx(0.5, rel=1e-9)
        assert 3.5 * h < hb <= 4.0 * h + 1             # the rule of thumb: about 4×
    assert ex.matched_blinn_exponent(0.0) == 0.0


# --- an independent evaluation with explicit vectors ------------------------------------------

def _unit_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    length = np.linalg.norm(a, axis=-1, keepdims=True)
    return np.divide(a, length, out=np.zeros_like(a), where=length > 0), length[..., 0]


def reference_reflect(l: np.ndarray, n: np.ndarray) -> np.ndarray:
    """r = 2n(n·l) − l, row by row."""
    return 2.0 * n * np.sum(n * l, axis=-1, keepdims=True) - l


def reference_halfway(l: np.ndarray, v: np.ndarray) -> np.ndarray:
    """h = (l + v)/|l + v|; zero where |l + v|² <= 1e-12 (documented: light opposite the viewer)."""
    s = l + v
    len2 = np.sum(s * s, axis=-1, keepdims=True)
    return np.divide(s, np.sqrt(len2), out=np.zeros_like(s), where=len2 > 1e-12)


def reference_shade(points, normals, material, lights, *, eye=None, view_direction=None,
                    model="phong", ambient=None) -> np.ndarray:
    """The lecture's model written out with (N, 3) vectors: l, v, r and h per point.

    Guards as documented in explorer.core.shading: no E_d and no E_s where n·l <= 0, no E_s where the
    lobe's cosine is <= 0 or v is undefined (eye at the point); cosines clamped to <= 1; d = 0
    gives l = 0 (no light); zero normals stay zero; f_att's denominator floored at 1e-12.
    """
    p = np.asarray(points, dtype=np.float64)
    n, _ = _unit_rows(np.asarray(normals, dtype=np.float64))
    amb = ambient or ex.AmbientLight()
    mat = material
    if eye is not None:
        v, v_len = _unit_rows(np.asarray(eye, dtype=np.float64) - p)
        v_defined = v_len > 0
    else:
        d = np.asarray(view_direction, dtype=np.float64)
        v = np.broadcast_to(-d / np.linalg.norm(d), p.shape)
        v_defined = np.ones(len(p), dtype=bool)
    e = np.tile(amb.intensity * np.asarray(amb.color) * np.asarray(mat.color) * mat.ka, (len(p), 1))
    for light in lights:
        if not light.enabled:
            continue
        i_light = light.intensity * np.asarray(light.color)
        if light.kind == "point":
            l, dist = _unit_rows(np.asarray(light.position) - p)
            c1, c2, c3 = light.attenuation
            f_att = 1.0 / np.maximum(c1 + c2 * dist + c3 * dist * dist, 1e-12)
        else:
            dvec = np.asarray(light.direction, dtype=np.float64)
            l = np.broadcast_to(-dvec / np.linalg.norm(dvec), p.shape)
            f_att = np.ones(len(p))
        n_dot_l = np.sum(n * l, axis=-1)
        cos_alpha = np.maximum(n_dot_l, 0.0)
        e_d = np.outer(cos_alpha, i_light * np.asarray(mat.color) * mat.kd)
        if model == "phong":
            c = np.sum(reference_reflect(l, n) * v, axis=-1)          # r·v
        else:
            c = np.sum(n * reference_halfway(l, v), axis=-1)          # n·h
        inside = (n_dot_l > 0) & (c > 0) & v_defined
        with np.errstate(under="ignore"):
            lobe = np.where(inside, np.minimum(np.where(inside, c, 1.0), 1.0) ** mat.shininess, 0.0)
        if mat.fresnel:            # Schlick per channel, F0 = k_s·C_s (Real-Time Rendering 4th ed., 9.16)
            f0 = mat.ks * np.asarray(mat.specular_color)
            e_s = np.outer(lobe, i_light) * (f0 + (1 - f0) * ((1 - cos_alpha) ** 5)[:, None])
        else:
            e_s = np.outer(lobe * mat.ks, i_light * np.asarray(mat.specular_color))
        e += (e_d + e_s) * f_att[:, None]
    return e


def random_scene(rng: np.random.Generator, n_points: int = 200):
    """Points in [−2, 2]³ with random (non-unit) normals, 1–4 lights, a random viewer and model."""
    points = rng.uniform(-2, 2, (n_points, 3))
    normals = rng.normal(size=(n_points, 3)) * rng.uniform(0.1, 3.0, (n_points, 1))
    mat = ex.Material(color=tuple(rng.uniform(0, 1, 3)), ka=rng.uniform(), kd=rng.uniform(),
                      ks=rng.uniform(), shininess=float(rng.choice([0.0, 1.0, 5.0, 37.5, 500.0])),
                      specular_color=tuple(rng.uniform(0, 1, 3)), fresnel=bool(rng.uniform() < 0.3))
    lights = []
    for _ in range(rng.integers(1, 5)):
        if rng.uniform() < 0.6:
            att = (rng.uniform(0.2, 2), rng.choice([0.0, rng.uniform(0, 1)]),
                   rng.choice([0.0, rng.uniform(0, 1)]))
            lights.append(ex.PointLight(position=tuple(rng.normal(0, 4, 3)),
                                        color=tuple(rng.uniform(0, 1, 3)), intensity=rng.uniform(0, 3),
                                        attenuation=att))
        else:
            lights.append(ex.DirectionalLight(direction=tuple(rng.normal(size=3)),
                                              color=tuple(rng.uniform(0, 1, 3)), intensity=rng.uniform(0, 3)))
    viewer = ({"eye": tuple(rng.normal(0, 6, 3))} if rng.uniform() < 0.6
              else {"view_direction": tuple(rng.normal(size=3))})
    amb = ex.AmbientLight(color=tuple(rng.uniform(0, 1, 3)), intensity=rng.uniform(0, 1))
    return points, normals, mat, lights, viewer, amb


@pytest.mark.parametrize("model", ["phong", "blinn-phong"])
def test_shade_equals_explicit_vector_evaluation(model):
    # shade uses r·v = 2(n·l)(n·v) − l·v and n·h = (n·l + n·v)/√(2 + 2 l·v); the reference forms
    # r and h.  300 random scenes × 200 points.
    rng = np.random.default_rng(20240 + len(model))
    for _ in range(300):
        points, normals, mat, lights, viewer, amb = random_scene(rng)
        got = ex.shade(points, normals, mat, lights, **viewer, model=model, ambient=amb)
        want = reference_shade(points, normals, mat, lights, **viewer, model=model, ambient=amb)
        err = np.abs(got - want) / np.maximum(1.0, np.abs(want))
        assert err.max() <= 1e-10, (mat, lights, viewer)


def test_reference_is_not_trivially_zero():
    # the cross-check above means something only if the scenes light things up, highlights included
    rng = np.random.default_rng(7)
    lit = highlight = 0
    for _ in range(50):
        points, normals, mat, lights, viewer, amb = random_scene(rng)
        full = reference_shade(points, normals, mat, lights, **viewer)
        no_spec = reference_shade(points, normals, mat.with_(ks=0.0, fresnel=False), lights, **viewer)
        lit += int((full > 0).sum())
        highlight += int((full - no_spec > 1e-3).sum())
    assert lit > 10000 and highlight > 500


def test_benchmark_script_runs_and_prints_a_table(capsys):
    """python -m explorer.benchmarks.shade prints one row per case with min <= median <= max
    (finite, > 0), the marginal cost of a light and the ratios from those very medians (timings
    themselves are never asserted: the machine is shared)."""
    import re

    from explorer.benchmarks import shade as bench

    assert bench.main(["--repeat", "3", "--points", "64"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("`shade` throughput, 64 points, 3 repeats")
    assert "| case | median ns/point/light | min | max |" in out
    rows = {m[1]: tuple(map(float, m.groups()[1:]))
            # the marginal cost is a difference of times: at 64 points and with the lights compiled,
            # noise can make it negative
            for m in re.finditer(r"^\| ([^|]+?) \| (-?[\d.]+) \| (-?[\d.]+) \| (-?[\d.]+) \|$", out, re.M)}
    names = ["phong, 2 point lights, local viewer", "blinn-phong, 2 point lights, local viewer",
             "blinn-phong, 2 directional lights, viewer at infinity (h constant)",
             "phong via shade_columns (renderer path, no validation)", "phong, 1 point light",
             "phong, 4 point lights", "marginal cost of one more point light (phong; (t4 − t1)/3)"]
    assert list(rows) == names
    for name, (median, low, high) in rows.items():
        if not name.startswith("marginal"):
            assert 0 < low <= median <= high < 1e9 and math.isfinite(high), (name, rows[name])
    # the marginal cost is (4·t4 − t1)/3 per repeat (t per point per light), then its median
    (_, low1, high1), (_, low4, high4) = rows["phong, 1 point light"], rows["phong, 4 point lights"]
    marginal = rows[names[-1]]
    assert (4 * low4 - high1) / 3 - 0.2 <= marginal[1] <= marginal[0] <= marginal[2] \
        <= (4 * high4 - low1) / 3 + 0.2, (marginal, rows)
    ratios = dict(re.findall(r"^- (.+): ([\d.]+)$", out, re.M))
    phong, blinn = rows[names[0]][0], rows[names[1]][0]
    assert float(ratios["blinn-phong / phong (2 point lights, local viewer)"]) == \
        pytest.approx(blinn / phong, rel=0.01, abs=0.006)
    assert float(ratios["blinn-phong with h constant / with h per point"]) == \
        pytest.approx(rows[names[2]][0] / blinn, rel=0.01, abs=0.006)
    assert float(ratios["shade_columns / shade (what validation and the (N, 3) → columns transpose cost)"]) \
        == pytest.approx(rows[names[3]][0] / phong, rel=0.01, abs=0.006)
    for line in ["machine:", "numpy", "Python"]:
        assert line in out


def test_models_side_by_side_share_geometry_and_equal_separate_shading():
    """shade_columns_models (the renderer's path for Phong | Blinn-Phong) must give exactly what
    shading each plan alone gives — also with a matched Blinn exponent, Fresnel and attenuation."""
    from explorer.core.integrated import shade_columns, shade_columns_models
    from explorer.core.shading import matched_blinn_exponent

    rng = np.random.default_rng(7)
    points = rng.normal(size=(20000, 3))
    normals = rng.normal(size=(20000, 3))
    normals[:5] = 0.0                                           # degenerate normals too
    cols_p, cols_n = tuple(np.ascontiguousarray(points.T)), tuple(np.ascontiguousarray(normals.T))
    lights = [ex.PointLight(position=(2, 3, 4), attenuation=(1, 0.2, 0.05)),
              ex.DirectionalLight(direction=(1, -1, -1), intensity=0.5)]
    for fresnel in (False, True):
        mat = ex.Material(shininess=30.0, fresnel=fresnel)
        for view in ({"eye": (0, 0, 6)}, {"view_direction": (0, 0, -1)}):
            phong = ex.plan(mat, lights, model="phong", **view)
            blinn = ex.plan(mat.with_(shininess=matched_blinn_exponent(30.0)), lights,
                            model="blinn-phong", **view)
            together = shade_columns_models([phong, blinn], cols_p, cols_n)
            assert np.array_equal(together[0], shade_columns(phong, cols_p, cols_n))
            assert np.array_equal(together[1], shade_columns(blinn, cols_p, cols_n))


def test_models_side_by_side_refuse_plans_of_different_scenes():
    from explorer.core.integrated import shade_columns_models

    cols = tuple(np.ones((3, 4)))
    a = ex.plan(ex.Material(), [ex.PointLight()], eye=(0, 0, 5))
    b = ex.plan(ex.Material(), [ex.PointLight(position=(1, 1, 1))], eye=(0, 0, 5))
    with pytest.raises(ValueError, match="must share lights"):
        shade_columns_models([a, b], cols, cols)
    c = ex.plan(ex.Material(kd=0.2), [ex.PointLight()], eye=(0, 0, 5))
    with pytest.raises(ValueError, match="differ only in shininess"):
        shade_columns_models([a, c], cols, cols)


# --- the weights of the terms and what they depend on --------------------------------------------

# every field of the scene's inputs, with a change of it and whether the change is of colour only
# (a field added to these classes without an entry here makes the test below fail)
FIELD_CHANGES = {
    ex.Material: {"color": ((0.1, 0.9, 0.3), True), "ka": (0.35, True), "kd": (0.2, True),
                  "ks": (0.45, True), "specular_color": ((1.0, 0.5, 0.0), True),
                  "shininess": (12.0, False), "fresnel": (True, False),
                  "normalized": (True, True),             # N(h) multiplies the colour of E_s
                  "brdf_cos": (True, False)},             # cos α multiplies the weight of E_s
    ex.PointLight: {"position": ((1.0, 2.0, 3.5), False), "color": ((0.4, 0.6, 1.0), True),
                    "intensity": (0.3, True), "attenuation": ((1.0, 0.3, 0.1), False),
                    "enabled": (False, False), "kind": (None, None)},
    ex.DirectionalLight: {"direction": ((0.2, -1.0, -1.0), False), "color": ((1.0, 0.2, 0.2), True),
                          "intensity": (0.7, True), "enabled": (False, False), "kind": (None, None)},
    ex.AmbientLight: {"color": ((0.2, 0.2, 1.0), True), "intensity": (0.5, True)},
}


def test_the_weight_key_names_exactly_what_the_weights_depend_on():
    """Changing a colour (k_a, k_d, k_s without Fresnel, C_d, C_s, I, I_a, the lobe's N(h)) keeps
    ``weight_key`` and leaves every term weight bit for bit; changing anything else (h, Fresnel,
    where a light is, its distance compensation, switching it off) changes the key and the weights."""
    from dataclasses import fields

    from explorer.core.evaluate import term_weights, weight_key

    rng = np.random.default_rng(11)
    cols_p, cols_n = tuple(rng.normal(size=(3, 500))), tuple(rng.normal(size=(3, 500)))
    base = {"material": ex.Material(shininess=20.0), "ambient": ex.AmbientLight(),
            "lights": [ex.PointLight((2, 3, 4), attenuation=(1, 0.1, 0.02)),
                       ex.DirectionalLight((-1, -1, -1))]}

    def plans(material, ambient, lights):
        return [ex.plan(material, lights, ambient=ambient, eye=(0, 0, 6), model=m)
                for m in ("phong", "blinn-phong")]

    reference = plans(**base)
    ref_key, ref_w = weight_key(reference), term_weights(reference, cols_p, cols_n)
    for cls, changes in FIELD_CHANGES.items():
        assert {f.name for f in fields(cls)} == set(changes), f"classify every field of {cls.__name__}"
        for name, (value, colour_only) in changes.items():
            if colour_only is None:                     # the kind tag: not a setting
                continue
            scene = dict(base, lights=list(base["lights"]))
            if cls is ex.Material:
                scene["material"] = scene["material"].with_(**{name: value})
            elif cls is ex.AmbientLight:
                scene["ambient"] = ex.AmbientLight(**{**vars(base["ambient"]), name: value})
            else:
                i = 0 if cls is ex.PointLight else 1
                scene["lights"][i] = scene["lights"][i].with_(**{name: value})
            changed = plans(**scene)
            same = weight_key(changed) == ref_key
            assert same == colour_only, f"{cls.__name__}.{name}"
            w = term_weights(changed, cols_p, cols_n)
            equal = all(a.shape == b.shape and np.array_equal(a, b) for a, b in zip(w, ref_w, strict=True))
            assert equal == colour_only, f"{cls.__name__}.{name}"


def test_without_specular_the_result_is_the_ambient_plus_diffuse_reference():
    # the plan skips E_s for k_s = 0: what is left must be exactly E_a + Σ E_d,i·f_att,i, as the
    # explicit-vector reference computes it
    rng = np.random.default_rng(21)
    for _ in range(100):
        points, normals, mat, lights, viewer, amb = random_scene(rng, 100)
        mat = mat.with_(ks=0.0, fresnel=False)
        for model in ["phong", "blinn-phong"]:
            got = ex.shade(points, normals, mat, lights, **viewer, model=model, ambient=amb)
            want = reference_shade(points, normals, mat, lights, **viewer, model=model, ambient=amb)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)
