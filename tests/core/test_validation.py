"""Invalid input is refused at once with a ValueError naming the argument and what is allowed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import explorer as ex
from explorer.core.validation import (
    MAX_COORDINATE,
    check_color,
    check_point_columns,
    check_point_rows,
    check_points,
    check_real,
    check_vector,
)

NAN, INF = math.nan, math.inf
P = np.zeros((2, 3))
N = np.tile([0.0, 0.0, 1.0], (2, 1))
MAT = ex.Material()
LIGHTS = [ex.PointLight()]


def shade(points=P, normals=N, material=MAT, lights=LIGHTS, **kw):
    kw = kw or {"eye": (0, 0, 5)}
    return ex.shade(points, normals, material, lights, **kw)


def nan_at(shape, index, value=NAN, dtype=np.float64):
    a = np.zeros(shape, dtype=dtype)
    a[index] = value
    return a


# (what, call, words the message must contain)
CASES = [
    # --- non-finite values anywhere
    ("NaN point", lambda: shade(points=nan_at((2, 3), (1, 2))), ["points", "finite", "NaN"]),
    ("inf point", lambda: shade(points=nan_at((2, 3), (0, 0), INF)), ["points", "finite"]),
    ("-inf float32 point", lambda: shade(points=nan_at((2, 3), (0, 1), -INF, np.float32)),
     ["points", "finite"]),
    ("NaN normal", lambda: shade(normals=nan_at((2, 3), (0, 1))), ["normals", "finite"]),
    ("inf normal", lambda: shade(normals=nan_at((2, 3), (1, 0), INF)), ["normals", "finite"]),
    ("NaN ka", lambda: ex.Material(ka=NAN), ["ka", "[0, 1]", "nan"]),
    ("inf shininess", lambda: ex.Material(shininess=INF), ["shininess", "[0, 1e+06]"]),
    ("NaN colour", lambda: ex.Material(color=(0.5, NAN, 0.5)), ["color[1]", "[0, 1]"]),
    ("NaN intensity", lambda: ex.DirectionalLight(intensity=NAN), ["intensity", "[0, 1e+06]"]),
    ("inf light position", lambda: ex.PointLight(position=(0, INF, 0)), ["position[1]", "1e+150"]),
    ("NaN direction", lambda: ex.DirectionalLight(direction=(NAN, 0, -1)), ["direction[0]", "finite"]),
    ("NaN attenuation", lambda: ex.PointLight(attenuation=(1, NAN, 0)), ["attenuation c2", "[0, 1e+06]"]),
    ("NaN eye", lambda: shade(eye=(0, 0, NAN)), ["eye[2]", "1e+150"]),
    ("inf view direction", lambda: shade(view_direction=(0, -INF, 0)), ["view_direction[1]", "finite"]),
    ("NaN ambient", lambda: ex.AmbientLight(intensity=NAN), ["ambient intensity", "[0, 1e+06]"]),
    # --- coordinates beyond the bound
    ("huge point", lambda: shade(points=np.full((2, 3), 1e151)), ["points", "[-1e+150, 1e+150]", "1e+151"]),
    ("huge negative point", lambda: shade(points=nan_at((2, 3), (1, 1), -2e150)), ["points", "-2e+150"]),
    ("huge eye", lambda: shade(eye=(1e200, 0, 0)), ["eye[0]", "[-1e+150, 1e+150]"]),
    ("huge light", lambda: ex.PointLight(position=(0, 0, -1e160)), ["position[2]", "[-1e+150, 1e+150]"]),
    # --- wrong shapes and types
    ("(N, 2) points", lambda: shade(points=np.zeros((2, 2))), ["points", "shape (N, 3)", "(2, 2)"]),
    ("(3,) points", lambda: shade(points=np.zeros(3)), ["points", "shape (N, 3)", "(3,)"]),
    ("(N, 3, 1) normals", lambda: shade(normals=np.zeros((2, 3, 1))), ["normals", "shape (N, 3)"]),
    ("ragged points", lambda: shade(points=[[0, 0, 0], [0, 0]]), ["points", "shape (N, 3)"]),
    ("text points", lambda: shade(points=[["a", "b", "c"]] * 2), ["points", "real numbers"]),
    ("bool normals", lambda: shade(normals=np.ones((2, 3), dtype=bool)), ["normals", "real numbers", "bool"]),
    ("complex points", lambda: shade(points=np.zeros((2, 3), dtype=complex)), ["points", "real numbers"]),
    ("count mismatch", lambda: shade(points=np.zeros((3, 3))), ["points and normals", "same shape"]),
    ("2-vector eye", lambda: shade(eye=(0, 5)), ["eye", "three", "2 values"]),
    ("text eye", lambda: shade(eye="front"), ["eye", "three finite numbers"]),
    ("4-vector direction", lambda: ex.DirectionalLight(direction=(0, 0, -1, 0)), ["direction", "three"]),
    ("2-channel colour", lambda: ex.Material(color=(1, 0)), ["color", "RGB triple", "[0, 1]"]),
    ("2-term attenuation", lambda: ex.PointLight(attenuation=(1, 0)), ["attenuation", "(c1, c2, c3)"]),
    ("text coefficient", lambda: ex.Material(kd="0.5"), ["kd", "number", "[0, 1]"]),
    ("bool coefficient", lambda: ex.Material(ks=True), ["ks", "number"]),
    ("lights not a list", lambda: shade(lights="sun"), ["lights", "list"]),
    ("ambient in lights", lambda: shade(lights=[ex.AmbientLight()]),
     ["lights[0]", "PointLight or DirectionalLight"]),
    ("too many lights", lambda: shade(lights=[ex.PointLight()] * 5), ["lights", "at most 4"]),
    ("material not a Material", lambda: shade(material={"kd": 0.5}), ["material", "explorer.Material"]),
    ("ambient not an AmbientLight", lambda: shade(ambient=(1, 1, 1), eye=(0, 0, 5)),
     ["ambient", "AmbientLight"]),
    ("enabled not a bool", lambda: ex.PointLight(enabled=1), ["enabled", "true or false"]),
    ("fresnel not a bool", lambda: ex.Material(fresnel="yes"), ["fresnel", "true or false"]),
    # --- coefficients outside [0, 1]
    ("ka < 0", lambda: ex.Material(ka=-0.1), ["ka", "[0, 1]", "-0.1"]),
    ("ka > 1", lambda: ex.Material(ka=1.5), ["ka", "[0, 1]", "1.5"]),
    ("kd < 0", lambda: ex.Material(kd=-1e-9), ["kd", "[0, 1]"]),
    ("kd > 1", lambda: ex.Material(kd=1.0000001), ["kd", "[0, 1]"]),
    ("ks < 0", lambda: ex.Material(ks=-2), ["ks", "[0, 1]"]),
    ("ks > 1", lambda: ex.Material(ks=3), ["ks", "[0, 1]"]),
    ("with_ re-validates", lambda: MAT.with_(kd=2.0), ["kd", "[0, 1]"]),
    # --- colours outside [0, 1]
    ("material colour > 1", lambda: ex.Material(color=(1.2, 0, 0)), ["color[0]", "[0, 1]", "1.2"]),
    ("specular colour < 0", lambda: ex.Material(specular_color=(0, -0.1, 0)),
     ["specular_color[1]", "[0, 1]"]),
    ("light colour > 1", lambda: ex.PointLight(color=(0, 0, 2)), ["color[2]", "[0, 1]"]),
    ("directional colour < 0", lambda: ex.DirectionalLight(color=(-1, 0, 0)), ["color[0]", "[0, 1]"]),
    ("ambient colour > 1", lambda: ex.AmbientLight(color=(2, 0, 0)), ["ambient color[0]", "[0, 1]"]),
    # --- negative intensity or shininess (and too large)
    ("negative intensity", lambda: ex.PointLight(intensity=-1), ["intensity", "[0, 1e+06]", "-1"]),
    ("negative directional intensity", lambda: ex.DirectionalLight(intensity=-0.5),
     ["intensity", "[0, 1e+06]"]),
    ("huge intensity", lambda: ex.PointLight(intensity=1e7), ["intensity", "[0, 1e+06]"]),
    ("negative ambient intensity", lambda: ex.AmbientLight(intensity=-2),
     ["ambient intensity", "[0, 1e+06]"]),
    ("negative shininess", lambda: ex.Material(shininess=-1), ["shininess", "[0, 1e+06]", "-1"]),
    ("huge shininess", lambda: ex.Material(shininess=1e7), ["shininess", "[0, 1e+06]"]),
    # --- attenuation
    ("negative c1", lambda: ex.PointLight(attenuation=(-1, 0, 0)), ["attenuation c1", "[0, 1e+06]", "-1"]),
    ("negative c3", lambda: ex.PointLight(attenuation=(1, 0, -0.5)), ["attenuation c3", "[0, 1e+06]"]),
    ("all-zero attenuation", lambda: ex.PointLight(attenuation=(0, 0, 0)),
     ["attenuation", "not be all zero"]),
    # --- zero-length directions
    ("zero light direction", lambda: ex.DirectionalLight(direction=(0, 0, 0)),
     ["direction", "non-zero length"]),
    ("zero view direction", lambda: shade(view_direction=(0.0, 0.0, 0.0)),
     ["view_direction", "non-zero length"]),
    # --- the viewer: exactly one of eye and view_direction
    ("both viewers", lambda: shade(eye=(0, 0, 5), view_direction=(0, 0, -1)),
     ["exactly one", "eye", "view_direction"]),
    ("no viewer", lambda: ex.shade(P, N, MAT, LIGHTS), ["exactly one", "eye", "view_direction"]),
    # --- model names
    ("unknown model", lambda: shade(model="gouraud"), ["model", "'phong', 'blinn-phong'", "gouraud"]),
    ("model is case-sensitive", lambda: shade(model="Phong"), ["model", "'phong'"]),
    ("model not a string", lambda: shade(model=1), ["model", "one of"]),
    ("plan: unknown model", lambda: ex.plan(MAT, LIGHTS, eye=(0, 0, 1), model="blinn"), ["model", "one of"]),
    ("plan: no viewer", lambda: ex.plan(MAT, LIGHTS), ["exactly one"]),
]


@pytest.mark.parametrize(("what", "call", "words"), CASES, ids=[c[0] for c in CASES])
def test_invalid_input_is_refused_with_a_clear_message(what, call, words):
    with pytest.raises(ValueError) as info:
        call()
    message = str(info.value)
    for word in words:
        assert word in message, f"{what}: {word!r} not in {message!r}"


def test_valid_edges_are_accepted():
    """The ends of every range are allowed — and give the lecture's values there, not just no error."""
    origin, up = np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]])
    light = [ex.PointLight(position=(1.0, 0.0, 1.0))]         # l at 45°: r = (−1, 0, 1)/√2
    # h = 0: (r·v)^0 = 1 inside the lobe (r·v > 0), 0 outside it; a black C_d gives E_s alone
    h0 = ex.Material(color=(0, 0, 0), ka=0.0, kd=1.0, ks=1.0, shininess=0.0, specular_color=(1, 1, 1))
    assert (h0.ka, h0.kd, h0.ks, h0.shininess, h0.color) == (0.0, 1.0, 1.0, 0.0, (0.0, 0.0, 0.0))
    for model in ("phong", "blinn-phong"):
        assert ex.shade(origin, up, h0, light, eye=(-1.0, 0.0, 1.0), model=model).tolist() == [[1.0] * 3]
    assert ex.shade(origin, up, h0, light, eye=(2.0, 0.0, 1.0)).tolist() == [[0.0] * 3]   # r·v < 0
    # h = 10⁶: the whole k_s in the mirror direction (r·v = 1 up to rounding, which h = 10⁶
    # amplifies to ~10⁻¹⁰), nothing a little off it
    sharp = ex.Material(shininess=1e6)
    diffuse = 0.1 * np.array(sharp.color) + 0.6 * np.array(sharp.color) / math.sqrt(2)
    np.testing.assert_allclose(ex.shade(origin, up, sharp, light, eye=(-1.0, 0.0, 1.0))[0],
                               diffuse + 0.3, rtol=1e-9)
    np.testing.assert_allclose(ex.shade(origin, up, sharp, light, eye=(-1.0, 0.0, 1.2))[0], diffuse,
                               rtol=1e-12)
    # the farthest, strongest, most attenuated light: I/(c3·d²) = 10⁶/(10⁶·2·10³⁰⁰), n·l = 1
    far = ex.PointLight(position=(MAX_COORDINATE, -MAX_COORDINATE, 0), intensity=1e6, attenuation=(0, 0, 1e6))
    assert far.position == (MAX_COORDINATE, -MAX_COORDINATE, 0.0) and far.attenuation == (0.0, 0.0, 1e6)
    white_diffuse = ex.Material(color=(1, 1, 1), ka=0.0, kd=1.0, ks=0.0)
    got = ex.shade(origin, np.array([[1.0, -1.0, 0.0]]), white_diffuse, [far], eye=(0, 0, 5))
    np.testing.assert_allclose(got, [[5e-301] * 3], rtol=1e-12)
    # a light of intensity 0 adds nothing: E_a = k_a·C_d alone
    dark = ex.PointLight(intensity=0.0, attenuation=(0, 1e-300, 0))
    np.testing.assert_allclose(ex.shade(origin, up, MAT, [dark], eye=(0, 0, 5)), [[0.08, 0.04, 0.02]],
                               rtol=1e-15)
    # a subnormal direction is still a direction: l = (0, 0, −1) exactly, full strength there
    tiny = ex.DirectionalLight(direction=(0, 0, 5e-324))
    assert tiny.to_light == (0.0, 0.0, -1.0)
    assert ex.shade(origin, -up, white_diffuse, [tiny], eye=(0, 0, -5)).tolist() == [[1.0] * 3]
    # no ambient light: no E_a at all
    none = ex.AmbientLight(intensity=0.0, color=(0, 0, 0))
    assert ex.shade(origin, up, ex.Material(ka=1.0, kd=0.0, ks=0.0), light, eye=(0, 0, 5),
                    ambient=none).tolist() == [[0.0] * 3]
    # points at the coordinate bound: finite, the light behind them (n·l < 0), so E_a only
    rgb = shade(points=np.full((2, 3), MAX_COORDINATE), eye=(-MAX_COORDINATE, 0, 0))
    np.testing.assert_allclose(rgb, [[0.08, 0.04, 0.02]] * 2, rtol=1e-15)
    # integers are numbers too (the same values as floats); N = 0 points is an empty image
    ints = shade(points=np.zeros((2, 3), dtype=np.int64), normals=np.array([[0, 0, 1]] * 2))
    assert ints.dtype == np.float64 and np.array_equal(ints, shade())
    empty = shade(points=np.zeros((0, 3)), normals=np.zeros((0, 3)))
    assert empty.shape == (0, 3) and empty.dtype == np.float64


def test_nothing_is_half_changed():
    # a failed with_() leaves the original as it was; a refused shade() returns nothing
    mat = ex.Material(kd=0.4)
    with pytest.raises(ValueError):
        mat.with_(kd=0.5, ks=7)
    assert mat.kd == 0.4 and mat.ks == 0.3
    light = ex.PointLight(position=(1, 2, 3))
    with pytest.raises(ValueError):
        light.with_(position=(NAN, 0, 0))
    assert light.position == (1.0, 2.0, 3.0)
    points = np.zeros((2, 3))
    with pytest.raises(ValueError):
        shade(points=points, normals=nan_at((2, 3), (0, 0)))
    assert (points == 0).all()


def test_input_arrays_are_not_modified():
    rng = np.random.default_rng(0)
    points, normals = rng.normal(size=(50, 3)), rng.normal(size=(50, 3)) * 7
    p0, n0 = points.copy(), normals.copy()
    shade(points=points, normals=normals)
    assert (points == p0).all() and (normals == n0).all()


def test_check_helpers():
    assert check_real("x", 3, low=0.0) == 3.0 and isinstance(check_real("x", np.float32(0.5)), float)
    with pytest.raises(ValueError, match=r"x must be a number > 0 \(finite\), got 0"):
        check_real("x", 0, low=0.0, low_open=True)
    with pytest.raises(ValueError, match=r"x must be a number <= 2, got 3"):
        check_real("x", 3, high=2.0)
    assert check_vector("v", np.array([1, 2, 3])) == (1.0, 2.0, 3.0)
    assert check_color("c", [0, 0.5, 1]) == (0.0, 0.5, 1.0)
    a = np.arange(6, dtype=np.float32).reshape(2, 3)
    assert check_point_rows("p", a) is a                      # no copy
    cols = check_point_columns("p", a)
    assert cols.shape == (3, 2) and cols.dtype == np.float64 and cols.flags.c_contiguous
    assert (cols == a.T).all()
    rows = check_points("p", a)
    assert rows.dtype == np.float64 and (rows == a).all()
    with pytest.raises(ValueError, match="p must have coordinates in"):
        check_points("p", [[0, 0, 1e300]], max_abs=MAX_COORDINATE)
    # a finite array whose sum overflows is still finite — and checking it is quiet
    with np.errstate(all="raise"):
        assert check_point_rows("n", np.full((4, 3), 1e308)).shape == (4, 3)
        with pytest.raises(ValueError, match="finite"):
            check_point_rows("n", np.array([[INF, -INF, 0.0]]))


def test_int_beyond_float_range_is_a_value_error_naming_the_field():
    """10**400 cannot become a float: it must be refused like any out-of-range value."""
    import explorer as ex

    with pytest.raises(ValueError, match=r"ka must be a number in \[0, 1\], got an integer too large"):
        ex.Material(ka=10**400)
