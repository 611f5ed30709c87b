"""Every hard case of the issue's "numerical behaviour" list: finite numbers, no warnings, and the
documented value.  Each test builds a case in which the guard matters — without it the value
would be different (a leaking highlight, 1.0000001^h, pow(0, 0) = 1, NaN, a warning).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.numerics import MODEL_MEANINGS, Reference, strict

import explorer as ex
from explorer.core.models import MODELS  # every registered reflection model
from explorer.core.shading import specular_lobe


def uses_r_dot_v(model: str) -> bool:
    """The model's lobe is Phong's (r·v)^h (else Blinn's (n·h⃗)^h) — the tests' own table."""
    return MODEL_MEANINGS[model][0] == "r·v"


def uses_w_alpha(model: str) -> bool:
    """W(α) replaces k_s in the model — the tests' own table."""
    return MODEL_MEANINGS[model][1]
N_UP = np.array([[0.0, 0.0, 1.0]])
ORIGIN = np.zeros((1, 3))


def shade(*args, **kwargs) -> np.ndarray:
    with strict():
        rgb = ex.shade(*args, **kwargs)
    assert np.isfinite(rgb).all()
    return rgb


def unit(*c: float) -> tuple[float, ...]:
    a = np.array(c, dtype=float)
    return tuple(a / np.linalg.norm(a))


def at(degrees: float) -> tuple[float, float, float]:
    t = math.radians(degrees)
    return (math.sin(t), 0.0, math.cos(t))


SPECULAR_ONLY = ex.Material(color=(1, 1, 1), ka=0.0, kd=0.0, ks=0.5, shininess=2.0)


# --- n·l <= 0: no diffuse and no specular ---------------------------------------------------

@pytest.mark.parametrize("model", MODELS)
def test_no_highlight_behind_the_terminator(model):
    # light just below the horizon: l at 100° from n, n·l = cos 100° = −0.17.
    # Phong: r = 2n(n·l) − l = (−sin 100°, 0, cos 100°); a viewer low on the other side,
    # v = unit(−1, 0, 0.1), sees r·v ≈ 0.96 > 0 — without the guard that is a highlight
    # 0.5·0.96² ≈ 0.46 on the dark side.  Blinn: with v = n, n·h = (n·l + 1)/|l + v| > 0.
    l = np.array(at(100.0))
    v = np.array(unit(-1.0, 0.0, 0.1)) if uses_r_dot_v(model) else np.array([0.0, 0.0, 1.0])
    n = np.array([0.0, 0.0, 1.0])
    if uses_r_dot_v(model):
        unguarded = (2 * n * (n @ l) - l) @ v
    else:
        unguarded = n @ ((l + v) / np.linalg.norm(l + v))
    assert n @ l < 0 and unguarded > 0.3                      # the case is what it claims
    mat = SPECULAR_ONLY.with_(kd=0.5, ka=0.1)
    for light, view in [(ex.DirectionalLight(direction=tuple(-l)), {"view_direction": tuple(-v)}),
                        (ex.PointLight(position=tuple(2 * l)), {"eye": tuple(3 * v)})]:
        rgb = shade(ORIGIN, N_UP, mat, [light], **view, model=model)
        assert rgb.tolist() == [[0.1, 0.1, 0.1]]              # E_a only: no E_d, no E_s


def test_no_highlight_behind_the_terminator_with_fresnel():
    # Schlick's W(α) is largest (1) at grazing light; behind the surface it must still give 0
    l = np.array(at(95.0))
    v = np.array(unit(-1.0, 0.0, 0.05))
    mat = SPECULAR_ONLY.with_(fresnel=True, ks=0.0)
    rgb = shade(ORIGIN, N_UP, mat, [ex.DirectionalLight(direction=tuple(-l))], view_direction=tuple(-v))
    assert rgb.tolist() == [[0.0, 0.0, 0.0]]


def test_specular_lobe_function_needs_light_in_front():
    assert specular_lobe(np.array([0.9]), 2.0, np.array([-1e-300])).tolist() == [0.0]
    assert specular_lobe(np.array([0.9]), 2.0, np.array([0.0])).tolist() == [0.0]


# --- c <= 0: no specular; c clamped to <= 1 ---------------------------------------------------

@pytest.mark.parametrize("h", [0.0, 1.0, 2.0, 3.0, 4.5])
@pytest.mark.parametrize(("model", "v_degrees"), [("phong", 60.0), ("phong", 150.0), ("blinn-phong", 150.0)])
def test_negative_cosine_gives_no_highlight(h, model, v_degrees):
    # l at +60° (n·l = 0.5 > 0), so only the lobe's cosine c decides.
    # Phong, v at +60° (beside the light): r at −60°, r·v = cos 120° = −0.5.
    # v at 150°: r·v = cos 210° = −0.87; Blinn: n·h = (n·l + n·v)/|l + v| = (0.5 − 0.87)/|l + v| < 0.
    # pow(c, 2) would be positive, pow(c, 0) = 1, pow(c, 4.5) NaN — all must give 0
    l, v, n = np.array(at(60.0)), np.array(at(v_degrees)), np.array([0.0, 0.0, 1.0])
    c = (2 * n * (n @ l) - l) @ v if uses_r_dot_v(model) else n @ (l + v) / np.linalg.norm(l + v)
    assert n @ l > 0 and c < -0.1
    mat = SPECULAR_ONLY.with_(shininess=h)
    rgb = shade(ORIGIN, N_UP, mat, [ex.DirectionalLight(direction=tuple(-l))], view_direction=tuple(-v),
                model=model)
    assert rgb.tolist() == [[0.0, 0.0, 0.0]]


def test_zero_cosine_with_zero_exponent_is_not_pow_0_0():
    # l = n, v ⟂ n: r·v = 0 exactly; (r·v)^0 must not be pow(0, 0) = 1 (the three.js bug)
    mat = SPECULAR_ONLY.with_(shininess=0.0)
    rgb = shade(ORIGIN, N_UP, mat, [ex.DirectionalLight(direction=(0, 0, -1))], view_direction=(-1, 0, 0))
    assert rgb.tolist() == [[0.0, 0.0, 0.0]]


@pytest.mark.parametrize("model", MODELS)
def test_cosine_is_clamped_to_one(model):
    # l = v = n along many random directions: r·v and n·h are 1 mathematically, and rounding puts
    # some of them above 1.  With h = 10⁶ (the largest allowed), (1 + 2.2e-16)^h = 1 + 2.2e-10:
    # unclamped, E_s would exceed I·C_s·k_s = 0.5.  Clamped, E_s <= 0.5 exactly.
    rng = np.random.default_rng(3)
    dirs = rng.normal(size=(2000, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    mat = SPECULAR_ONLY.with_(shininess=1.0e6)
    points = np.zeros((1, 3))
    top = []
    for n in dirs[:400]:
        light = [ex.DirectionalLight(direction=tuple(-n))]
        rgb = shade(points, n[None, :], mat, light, view_direction=tuple(-n), model=model)
        top.append(rgb.max())
        local = shade(points, n[None, :], mat, [ex.PointLight(position=tuple(2 * n))], eye=tuple(3 * n),
                      model=model)
        top.append(local.max())
    top = np.array(top)
    assert top.max() <= 0.5                                   # never more than I·C_s·k_s
    assert (top > 0.5 * (1 - 1e-9)).mean() > 0.95             # and the highlight is there


def test_specular_lobe_clamps_rounding_above_one():
    assert specular_lobe(np.array([1.0000001]), 1.0e4, np.ones(1)).tolist() == [1.0]


# --- h = 0 and very large h -------------------------------------------------------------------

@pytest.mark.parametrize("model", MODELS)
def test_zero_exponent_gives_ks_inside_and_zero_outside(model):
    # h = 0: E_s = I·C_s·k_s = 0.5 wherever n·l > 0 and c > 0, else 0 (a flat, sharp-edged lobe)
    rng = np.random.default_rng(5)
    normals = rng.normal(size=(3000, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    l, v = np.array(unit(1.0, 0.5, 2.0)), np.array(unit(-1.0, 0.2, 1.0))
    mat = SPECULAR_ONLY.with_(shininess=0.0)
    rgb = shade(np.zeros_like(normals), normals, mat, [ex.DirectionalLight(direction=tuple(-l))],
                view_direction=tuple(-v), model=model)
    n_dot_l = normals @ l
    if uses_r_dot_v(model):
        c = 2 * n_dot_l * (normals @ v) - l @ v
    else:
        c = normals @ ((l + v) / np.linalg.norm(l + v))
    inside = (n_dot_l > 0) & (c > 0)
    assert 300 < inside.sum() < 2700                           # both kinds of point are there
    if uses_w_alpha(model):                                    # W(α) = k_s + (1 − k_s)(1 − cos α)^5
        w = 0.5 + 0.5 * (1 - n_dot_l[inside]) ** 5
        np.testing.assert_allclose(rgb[inside], np.repeat(w[:, None], 3, axis=1), rtol=1e-14)
    else:
        assert (rgb[inside] == 0.5).all()
    assert (rgb[~inside] == 0.0).all()


@pytest.mark.parametrize("h", [1.0e4, 1.0e6])
@pytest.mark.parametrize("model", MODELS)
def test_huge_exponent_underflows_cleanly(h, model):
    # c^h for c < 1 underflows to 0 — silently (no FloatingPointError under errstate(all="raise"),
    # no warning); exactly on the lobe's axis c = 1 and E_s = k_s
    rng = np.random.default_rng(11)
    normals = rng.normal(size=(5000, 3))
    normals[0] = (0, 0, 1)
    l = v = np.array([0.0, 0.0, 1.0])
    mat = SPECULAR_ONLY.with_(shininess=h, kd=0.3)
    for lights, view in [([ex.DirectionalLight(direction=(0, 0, -1))], {"view_direction": (0, 0, -1)}),
                         ([ex.PointLight(position=(0, 0, 1e3))], {"eye": (0, 0, 2e3)})]:
        rgb = shade(np.zeros_like(normals), normals, mat, lights, **view, model=model)
        assert rgb[0].tolist() == pytest.approx([0.8, 0.8, 0.8], abs=1e-6)   # k_d + k_s on the axis
        n_unit = normals / np.linalg.norm(normals, axis=1, keepdims=True)
        diffuse = 0.3 * np.maximum(n_unit @ l, 0)
        away = n_unit @ v < 0.99                              # c^h < 0.99^1e4 = 2e-44 → E_s ≈ 0
        assert away.sum() > 4000
        np.testing.assert_allclose(rgb[away, 0], diffuse[away], rtol=1e-12, atol=1e-40)


def test_lobe_near_the_underflow_cutoff_is_quiet():
    # c just above and below 2^(−1021/h): results near the smallest normal float, no warnings
    h = 1.0e4
    cutoff = 2.0 ** (-1021.0 / h)
    c = np.array([cutoff * (1 - 1e-12), cutoff, cutoff * (1 + 1e-12), np.nextafter(cutoff, 0), 0.5])
    with strict():
        lobe = specular_lobe(c, h, np.ones_like(c))
    assert np.isfinite(lobe).all() and (lobe >= 0).all() and lobe.max() < 1e-300


@pytest.mark.parametrize("model", MODELS)
def test_tiny_highlights_times_small_factors_underflow_quietly(model):
    # h = 10⁴ leaves c^h ≈ 1e-300 near the lobe's edge; Fresnel's W(α) with k_s = 0 is
    # (1 − cos α)^5 (small near normal incidence) and a far light's 1/d² is 1e-10: their products
    # fall below the smallest normal float.  That must flush to 0 without a FloatingPointError.
    rng = np.random.default_rng(4)
    normals = np.array([0.0, 0.0, 1.0]) + rng.normal(scale=0.3, size=(20000, 3))
    mat = ex.Material(color=(1, 1, 1), ka=0.0, kd=0.0, ks=0.0, shininess=1.0e4, fresnel=True)
    far = ex.PointLight(position=(0.0, 0.0, 1.0e5), intensity=1.0, attenuation=(0.0, 0.0, 1.0))
    rgb = shade(np.zeros_like(normals), normals, mat, [far], eye=(0.0, 0.0, 3.0), model=model)
    assert (rgb >= 0).all() and ((rgb > 0) & (rgb < 1e-300)).any()


# --- l + v = 0: no Blinn highlight --------------------------------------------------------------

@pytest.mark.parametrize("offset", [0.0, 1e-9, 1e-7])
def test_light_opposite_the_viewer_gives_no_blinn_highlight(offset):
    # l = unit(0, 0.6, 0.8) (n·l = 0.8 > 0), v = −l tilted by ``offset`` towards n: |l + v| <= 1e-6,
    # h = (l + v)/|l + v| is undefined (or pure rounding noise), so E_s = 0.  Unguarded, a tilt
    # towards n makes n·h ≈ 1: a full highlight from nowhere.
    l = np.array([0.0, 0.6, 0.8])
    v = -l + np.array([0.0, 0.0, offset])
    v /= np.linalg.norm(v)
    mat = SPECULAR_ONLY.with_(shininess=1.0, kd=0.25)
    diffuse_only = [[0.2, 0.2, 0.2]]                          # k_d·n·l = 0.25·0.8
    rgb = shade(ORIGIN, N_UP, mat, [ex.DirectionalLight(direction=tuple(-l))], view_direction=tuple(-v),
                model="blinn-phong")
    np.testing.assert_allclose(rgb, diffuse_only, rtol=0, atol=1e-15)
    rgb = shade(ORIGIN, N_UP, mat, [ex.PointLight(position=tuple(2 * l))], eye=tuple(3 * v),
                model="blinn-phong")
    np.testing.assert_allclose(rgb, diffuse_only, rtol=0, atol=1e-15)


def test_halfway_of_opposite_vectors_is_zero():
    assert ex.halfway(np.array([0.0, 0.6, 0.8]), np.array([0.0, -0.6, -0.8])).tolist() == [0.0, 0.0, 0.0]


def test_light_nearly_opposite_but_resolved_still_shines():
    # |l + v| ≈ 1e-3 is well above the threshold: the highlight is computed, E_s = k_s·(n·h)^1
    l = np.array([0.0, 0.6, 0.8])
    v = -l + np.array([0.0, 0.0, 1e-3])
    v /= np.linalg.norm(v)
    h = (l + v) / np.linalg.norm(l + v)
    assert 1e-4 < np.linalg.norm(l + v) < 1e-2 and h[2] > 0.5
    rgb = shade(ORIGIN, N_UP, SPECULAR_ONLY.with_(shininess=1.0), [ex.DirectionalLight(direction=tuple(-l))],
                view_direction=tuple(-v), model="blinn-phong")
    np.testing.assert_allclose(rgb, [[0.5 * h[2]] * 3], rtol=1e-9)


# --- d = 0: a point light at the shaded point -------------------------------------------------

@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("attenuation", [(1.0, 0.0, 0.0), (1.0, 0.5, 0.25), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)])
def test_point_light_at_the_point_contributes_nothing(model, attenuation):
    # l = (L − p)/|L − p| is undefined at d = 0; with c1 = 0, 1/(c1 + c2·d + c3·d²) would be 1/0
    points = np.array([[0.5, 0.25, 0.0], [0.5, 0.0, -0.5], [0.5, 0.25, 0.125]])
    normals = np.tile(N_UP, (3, 1))
    mat = ex.Material(color=(1, 1, 1), ka=0.1, kd=0.6, ks=0.3, shininess=4, fresnel=model == "phong")
    light = ex.PointLight(position=(0.5, 0.25, 0.0), attenuation=attenuation)
    rgb = shade(points, normals, mat, [light], eye=(0, 0, 5), model=model)
    assert rgb[0].tolist() == [0.1, 0.1, 0.1]                 # E_a only
    assert rgb[1, 0] > 0.1                                    # the light still lights its neighbours
    assert rgb[2].tolist() == [0.1, 0.1, 0.1]                 # above the point light: n·l = −1


# --- normals: zero, non-unit, tiny, huge --------------------------------------------------------

@pytest.mark.parametrize("model", MODELS)
def test_zero_normals_give_ambient_only(model):
    mat = ex.Material(color=(0.5, 1.0, 0.25), ka=0.2, kd=0.6, ks=0.4, shininess=0.0, fresnel=True)
    lights = [ex.PointLight(position=(1, 2, 3)), ex.DirectionalLight(direction=(0, 0, -1), intensity=3)]
    rgb = shade(np.random.default_rng(0).normal(size=(50, 3)), np.zeros((50, 3)), mat, lights,
                eye=(0, 0, 4), model=model)
    assert (rgb == np.array([0.1, 0.2, 0.05])).all()


@pytest.mark.parametrize("scale", [3.7, 1e-3, 1e-200, 1e-310, 1e200, 1e300])
@pytest.mark.parametrize("model", MODELS)
def test_normals_of_any_length_are_normalized(scale, model):
    # n and s·n describe the same surface: the result must not depend on s — also where |n|²
    # would underflow (1e-200, subnormal 1e-310) or overflow (1e200, 1e300)
    rng = np.random.default_rng(2)
    points = rng.uniform(-1, 1, (300, 3))
    normals = rng.normal(size=(300, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    mat = ex.Material(ka=0.1, kd=0.5, ks=0.4, shininess=20.0)
    lights = [ex.PointLight(position=(2, 2, 3), attenuation=(1, 0.1, 0.01)), ex.DirectionalLight()]
    unit_rgb = shade(points, normals, mat, lights, eye=(0, 1, 5), model=model)
    scaled_rgb = shade(points, normals * scale, mat, lights, eye=(0, 1, 5), model=model)
    tol = 1e-12 if scale > 1e-300 else 1e-6        # a subnormal normal keeps only ~7 digits
    np.testing.assert_allclose(scaled_rgb, unit_rgb, rtol=tol, atol=tol)


def test_mixed_tiny_and_huge_normals_in_one_array():
    normals = np.array([[0, 0, 1e-200], [0, 0, 1e200], [0, 0, 1.0], [0, 0, 5e-324], [0, 0, 0]], dtype=float)
    mat = ex.Material(color=(1, 1, 1), ka=0.0, kd=1.0, ks=0.0)
    rgb = shade(np.zeros((5, 3)), normals, mat, [ex.DirectionalLight(direction=(0, 0, -1))],
                view_direction=(0, 0, -1))
    assert rgb[:, 0].tolist() == [1.0, 1.0, 1.0, 1.0, 0.0]


@pytest.mark.parametrize("normal", [(0.0, 5e-324, 5e-324), (5e-324, 1e-323, -1.5e-323),
                                    (-3e-310, 2e-310, 1e-323), (1e-309, 0.0, 0.0)])
def test_a_subnormal_normal_is_normalized_to_unit_length(normal):
    """|n| subnormal is rounded to a multiple of 2⁻¹⁰⁷⁴, so n/|n| may be far from unit length
    ((0, 5e-324, 5e-324)/5e-324 = (0, 1, 1)); the normal must still become a unit vector in the
    direction the numbers represent, or n·l > 1 breaks the energy bound (found by hypothesis)."""
    n = np.array(normal)
    direction = tuple(n / np.abs(n).max() / np.linalg.norm(n / np.abs(n).max()))
    mat = ex.Material(color=(1, 1, 1), ka=0.0, kd=1.0, ks=0.0)
    lit = shade(np.zeros((1, 3)), n[None], mat, [ex.DirectionalLight(direction=tuple(-c for c in direction))],
                view_direction=(0, 0, -1))
    assert lit[0, 0] == pytest.approx(1.0, abs=1e-15)        # n·l = 1 exactly along n, not more


# --- the viewer exactly at a point ------------------------------------------------------------

@pytest.mark.parametrize("model", MODELS)
def test_viewer_at_a_point_sees_no_highlight_there(model):
    # v = (E − p)/|E − p| is undefined where E = p: no E_s there (E_d does not need v)
    points = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    normals = np.tile(N_UP, (2, 1))
    mat = ex.Material(color=(1, 1, 1), ka=0.0, kd=0.5, ks=0.5, shininess=1.0)
    light = [ex.DirectionalLight(direction=(0, 0, -1))]
    rgb = shade(points, normals, mat, light, eye=(0.0, 0.0, 0.0), model=model)
    assert rgb[0].tolist() == [0.5, 0.5, 0.5]                 # E_d only (n·l = 1)
    assert np.isfinite(rgb[1]).all()
    assert shade(points[:1], normals[:1], mat, light, eye=(0.0, 0.0, 1.0), model=model)[0, 0] == 1.0


# --- large coordinates and float32 --------------------------------------------------------------

TRANSLATIONS = [(1e6, 0, 0), (0, -1e6, 0), (0, 0, 1e6), (-1e6, 1e6, -1e6), (7.5e5, -3.25e5, 1e6)]


def _grid_scene(rng: np.random.Generator, n_points: int = 4000):
    """Points, lights and eye on multiples of 1/16 in [−2, 2] (exact in float32 even at ±2²⁰)."""
    points = rng.integers(-32, 33, (n_points, 3)) / 16.0
    normals = rng.normal(size=(n_points, 3))
    lights = [ex.PointLight(position=(3.0, 2.5, 4.0), attenuation=(1, 0.05, 0.01)),
              ex.PointLight(position=(-2.75, 1.0, 3.5), color=(1, 0.8, 0.6)),
              ex.DirectionalLight(direction=(-1, -1, -2), intensity=0.5)]
    return points, normals, lights, (0.5, 1.0, 6.0)


def _moved(lights, t):
    return [lt.with_(position=tuple(np.add(lt.position, t))) if lt.kind == "point" else lt for lt in lights]


def _assert_close_relative(a, b, tol):
    err = np.abs(a - b) / np.maximum(1.0, np.abs(b))
    assert err.max() <= tol, err.max()


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("h", [50.0, 1.0e4])
def test_translating_the_scene_by_a_million_changes_nothing(model, h):
    # float64: points, lights and eye all moved by up to 10⁶; the result changes by <= 1e-4
    # relative to max(1, |value|) (in fact by ~1e-10·h: only the rounding of p + t at 10⁶)
    rng = np.random.default_rng(8)
    points, normals, lights, eye = _grid_scene(rng)
    points = points + rng.uniform(0, 1 / 16, points.shape)            # off the grid: float64 only
    mat = ex.Material(ka=0.1, kd=0.5, ks=0.4, shininess=h, fresnel=True)
    base = shade(points, normals, mat, lights, eye=eye, model=model)
    assert (base > 0.2).any()
    for t in TRANSLATIONS:
        moved = shade(points + t, normals, mat, _moved(lights, t), eye=tuple(np.add(eye, t)), model=model)
        _assert_close_relative(moved, base, 1e-4)


@pytest.mark.parametrize("model", MODELS)
def test_translating_a_float32_scene_by_a_million_changes_nothing(model):
    """float32 points at 10⁶: the core must add no float32 error of its own.

    float32 cannot represent arbitrary points near 10⁶ (its spacing there is 2⁻⁴ = 0.0625), so a
    float32 scene moved to 10⁶ is a *different* scene unless its coordinates sit on that grid.
    Here the points, lights and eye are multiples of 1/16 within [−2, 2] and the translations
    are integers below 2²⁰, so every coordinate is exactly representable in float32 at both
    places (checked below).  Any difference then comes from the shading core itself — e.g. from
    subtracting L − p or E − p in float32 — and must stay within 1e-4 relative.
    """
    rng = np.random.default_rng(9)
    points, normals, lights, eye = _grid_scene(rng)
    mat = ex.Material(ka=0.1, kd=0.5, ks=0.4, shininess=50.0)
    base = shade(points, normals, mat, lights, eye=eye, model=model)
    for t in [(1e6, 0, 0), (-1e6, 1e6, -1e6), (1_000_000, -999_999, 524_288)]:
        moved32 = (points + t).astype(np.float32)
        assert (moved32.astype(np.float64) == points + t).all()       # exactly representable
        rgb = shade(moved32, normals.astype(np.float32), mat, _moved(lights, t),
                    eye=tuple(np.add(eye, t)), model=model)
        # the normals' float32 rounding (not the translation) limits the agreement here
        _assert_close_relative(rgb, base, 1e-4)


@pytest.mark.parametrize("model", MODELS)
def test_float32_input_is_evaluated_exactly_in_float64(model):
    # float32 values are widened, never computed in: the same numbers as float64 give bit-equal results
    rng = np.random.default_rng(10)
    points = rng.uniform(-1, 1, (5000, 3)).astype(np.float32)
    normals = rng.normal(size=(5000, 3)).astype(np.float32)
    mat = ex.Material(shininess=200.0)
    lights = [ex.PointLight(position=(2, 2, 2), attenuation=(1, 0.2, 0.1)), ex.DirectionalLight()]
    a = shade(points, normals, mat, lights, eye=(0, 0, 4), model=model)
    b = shade(points.astype(np.float64), normals.astype(np.float64), mat, lights, eye=(0, 0, 4), model=model)
    assert a.dtype == np.float64 and (a == b).all()


@pytest.mark.parametrize("model", MODELS)
def test_float32_input_agrees_with_float64_at_unit_scale(model):
    """float32 inputs at unit scale agree with the float64 evaluation within 1e-5 (h <= 50).

    Rounding the inputs to float32 moves n, l and v by up to ~2⁻²⁴ relative, so a cosine c moves
    by |δc| <= about 4·2⁻²⁴ = 2.4e-7, and E_s = I·C_s·k_s·c^h by up to I·k_s·h·|δc| — the exponent
    amplifies input rounding.  With I·k_s <= 0.4 and h = 50 that is <= 5e-6 < 1e-5.  For larger h
    the same bound, I·k_s·h·4·2⁻²⁴ (plus the diffuse part's 1e-6), is what holds; we test it at
    h = 500 too.  Points within 1e-5 of a light's terminator (|n·l| < 1e-5) are left out: there
    the model itself jumps (no highlight for n·l <= 0) and any rounding may cross the edge.
    """
    rng = np.random.default_rng(12)
    points = rng.uniform(-1, 1, (20000, 3))
    normals = rng.normal(size=(20000, 3))
    lights = [ex.PointLight(position=(2.0, 1.5, 2.5), attenuation=(1, 0.1, 0.02)),
              ex.DirectionalLight(direction=(1, -1, -1.5), intensity=0.5)]
    eye = (0.25, 0.5, 4.0)
    n_unit = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    l0 = np.array(lights[0].position) - points
    l0 /= np.linalg.norm(l0, axis=1, keepdims=True)
    keep = (np.abs(np.sum(n_unit * l0, axis=1)) > 1e-5) \
        & (np.abs(n_unit @ np.array(lights[1].to_light)) > 1e-5)
    for h in [50.0, 500.0]:
        mat = ex.Material(ka=0.1, kd=0.5, ks=0.4, shininess=h)
        rgb64 = shade(points, normals, mat, lights, eye=eye, model=model)
        rgb32 = shade(points.astype(np.float32), normals.astype(np.float32), mat, lights, eye=eye,
                      model=model)
        bound = 1e-5 if h <= 50 else 1.5 * 0.4 * h * 4 * 2.0 ** -24 + 1e-6
        err = np.abs(rgb32 - rgb64)[keep] / np.maximum(1.0, np.abs(rgb64[keep]))
        assert err.max() <= bound, (h, err.max())
        assert err.max() > 0                                  # float32 rounding did happen


# --- extreme but valid magnitudes ---------------------------------------------------------------

@pytest.mark.parametrize("model", MODELS)
def test_extreme_valid_inputs_stay_finite_and_quiet(model):
    # coordinates at the allowed bound ±1e150, the strongest attenuation c3 = 1e6, the largest
    # intensity, a light without constant term right next to the surface, a tiny c1
    big = 1e150
    points = np.array([[big, big, big], [-big, -big, -big], [0, 0, 0], [0, 0, 1e-160], [1, 1, 1]])
    normals = np.array([[1, 1, 1], [-1, -1, -1], [0, 0, 1], [0, 0, 1], [0, 1, 0]], dtype=float)
    lights = [ex.PointLight(position=(-big, -big, -big), intensity=1e6, attenuation=(0, 0, 1e6)),
              ex.PointLight(position=(0, 0, 1e-150), intensity=1e6, attenuation=(0, 0, 1)),
              ex.PointLight(position=(1, 3, 1), attenuation=(1e-320, 0, 0)),
              ex.DirectionalLight(direction=(1e-300, 0, -1e-300), intensity=1e6)]
    mat = ex.Material(ka=1.0, kd=1.0, ks=1.0, shininess=1e-300, fresnel=True)
    color = np.array(mat.color)
    for view in [{"eye": (big, -big, big)}, {"view_direction": (1e-300, 1e-300, -1e-300)}]:
        rgb = shade(points, normals, mat, lights, **view, model=model)    # finite, no warning
        assert (rgb >= 0).all()
        Reference(points, normals, mat, lights, **view, model=model).check(rgb)   # the tests' own E
        # the defined values: at ±10¹⁵⁰ the one light at the point (d = 0) adds nothing and the
        # others graze (n·l = 0) or reach it dimmed to ~10⁻³⁰¹: E_a = k_a·C_d, exactly to print
        np.testing.assert_allclose(rgb[:2], [color, color], rtol=1e-15)
        # a light 10⁻¹⁵⁰ away with 1/d²: the denominator's floor 10⁻¹² caps f_att at 10¹², so
        # I·f_att = 10¹⁸ — E_d = 10¹⁸·C_d (n·l = 1) and E_s = 10¹⁸ (h → 0: lobe 1, W(α) = k_s = 1),
        # the 10¹² of the other lights hidden below rtol 10⁻⁵
        np.testing.assert_allclose(rgb[2:4], [1e18 * (color + 1)] * 2, rtol=1e-5)
        # c1 = 10⁻³²⁰ alone: f_att = 10¹² (the floor), n·l = 1 — E_d = 10¹²·C_d; only Blinn's
        # h⃗ lies in front of the surface there (Phong's r·v < 0 for this viewer)
        lobe = 1e12 if not uses_r_dot_v(model) else 0.0
        np.testing.assert_allclose(rgb[4], 1e12 * color + color + lobe, rtol=1e-12)


# --- found by the property tests -----------------------------------------------------------------

@pytest.mark.parametrize("x", [5e-324, 1e-310])
def test_a_light_at_a_subnormal_distance_is_either_there_or_not(x):
    # the light at the origin, the point x away along +x, facing it: n·l = 1, no attenuation.
    # d = 0 gives nothing (documented); any d > 0 the lecture's E_d = k_d·I (l = (L − p)/d must
    # be a unit vector even where 1/d overflows: found by test_properties' hard scenes)
    mat = ex.Material(color=(1, 1, 1), ka=0.0, kd=1.0, ks=0.0)
    rgb = shade(np.array([[x, 0.0, 0.0]]), np.array([[-1.0, 0.0, 0.0]]), mat,
                [ex.PointLight(position=(0, 0, 0))], eye=(0.0, 0.0, 5.0))
    assert rgb[0, 0] == 0.0 or rgb[0, 0] == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_a_light_at_one_point_and_a_subnormal_distance_from_another_is_quiet(model):
    # one block, two points: the light exactly at the second (d = 0: nothing there) and 5e-324
    # from the first (d subnormal: full strength, n·l = 1 with the normal pointing at the light)
    points = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 5e-324]])
    normals = np.tile(N_UP, (2, 1))
    mat = ex.Material(color=(1, 1, 1), ka=0.1, kd=0.5, ks=0.0)
    rgb = shade(points, normals, mat, [ex.PointLight(position=(0.0, 0.0, 5e-324))], eye=(0.0, 0.0, 5.0),
                model=model)
    assert rgb[0].tolist() == pytest.approx([0.6] * 3, rel=1e-12)
    assert rgb[1].tolist() == [0.1, 0.1, 0.1]
