"""The lecture's per-point formulas as scalar functions, compiled: the one definition of each.

Every formula of :mod:`explorer.core.shading` that is evaluated per point is written here once,
on plain floats, and compiled with numba (:func:`explorer.core.jit.njit`: ``nogil``, no
fast-math).  The evaluator's loop over points (:func:`explorer.core.evaluate.term_weights`,
which ``ex.shade`` and the renderer both call), the public array functions of
:mod:`explorer.core.shading` (``ex.fresnel``, ``ex.attenuation``, …) and the compiled reference of
:mod:`explorer.benchmarks.compiled` call these functions; none has its own copy of the maths.
The models' cos β (r·v, n·h⃗) are the registry's scalar functions in :mod:`explorer.core.models`.

==========================  ===============================================================
:func:`cos_alpha`           cos α = max(0, n·l) (Lambert)
:func:`lobe_cutoff`         the smallest cos β whose (cos β)^h is a normal float
:func:`lobe`                (cos β)^h, guarded
:func:`schlick`             W(α) = k_s + (1 − k_s)(1 − cos α)^5
:func:`attenuation`         f_att = 1/max(c1 + c2·d + c3·d², 10⁻¹²)
:func:`length`              |a| without under- or overflow
:func:`unit`                a/|a| and |a|; the zero vector stays zero
:func:`towards_light`       L − p and 1/d for l = (L − p)/d; d = 0 and subnormal d guarded
:func:`towards_viewer`      v = (E − p)/|E − p|; the eye at the point guarded
==========================  ===============================================================
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
from numba import types

from .jit import njit, vectorize
from .lights import MIN_ATTENUATION_DENOMINATOR

#: The smallest positive normal float64: 1/d is finite for d >= NORMAL_MIN.
NORMAL_MIN = float(np.finfo(np.float64).tiny)
#: The smallest positive float64 (subnormal): divisor for zero-length vectors.
SMALLEST = float(np.finfo(np.float64).smallest_subnormal)
#: |a| outside (SHORT, LONG) is recomputed after rescaling: below, |a|² would lose digits or
#: vanish; above, it could overflow.
SHORT, LONG = 1.0e-145, 1.0e145
#: cos β at one point from n·l, n·v and l·v: ``(cos β, defined)``; where defined is False (e.g. h⃗
#: undefined) the point gets no highlight and cos β is any finite value.  The numba signature
#: every registered cosine is compiled for (:data:`COSINE_TYPE` is its first-class function type,
#: which the evaluator's compiled loop takes as an argument).
COSINE_SIGNATURE = types.Tuple((types.float64, types.boolean))(types.float64, types.float64,
                                                                 types.float64)
COSINE_TYPE = types.FunctionType(COSINE_SIGNATURE)
#: A compiled scalar cosine (a numba dispatcher), as :func:`r_dot_v` and :func:`n_dot_halfway`.
Cosine = Any
#: Scales a subnormal L − p (and its length) into the normal range: 2⁻¹⁰⁷⁴·2⁶⁰⁰ ≈ 10⁻¹⁴³.
SUBNORMAL_SCALE = 2.0 ** 600


# --- the terms ----------------------------------------------------------------------------------

@njit(nogil=True, error_model="numpy")
def cos_alpha(n_dot_l: float) -> float:
    """cos α = max(0, n·l): Lambert's cosine law, zero behind the terminator."""
    return max(n_dot_l, 0.0)


@njit(nogil=True, error_model="numpy")
def lobe_cutoff(shininess: float) -> float:
    """2^(−1021/h): only cos β above it gives (cos β)^h >= 2^−1021, a normal float; 0 for h = 0."""
    return 2.0 ** (-1021.0 / shininess) if shininess > 0.0 else 0.0


@njit(nogil=True, error_model="numpy")
def lobe(cos_beta: float, n_dot_l: float, shininess: float, cutoff: float) -> float:
    """(cos β)^h = min(cos β, 1)^h where n·l > 0 and cos β > ``cutoff`` (:func:`lobe_cutoff` of h),
    else 0.  The caller has already decided that cos β is defined.

    Guards: n·l <= 0 gives 0 — the light is behind the surface, and a highlight must not leak
    past the terminator, even though r·v can be positive there; cos β <= 0 gives 0 (never the
    power of a negative number: (−0.5)^2.5 is NaN); cos β is clamped to <= 1, so rounding cannot
    make the lobe exceed 1 (1.0000001^h is 1.1 at h = 10⁶); h = 0 gives 1 inside the lobe and 0
    outside (never pow(0, 0) = 1); results that would be below 2^−1021 (large h) are exactly 0,
    so pow() never takes libm's slow path for results that underflow.
    """
    if not (n_dot_l > 0.0 and cos_beta > cutoff):
        return 0.0
    return min(cos_beta, 1.0) ** shininess


@njit(nogil=True, error_model="numpy")
def schlick(ks: float, cos_alpha: float) -> float:
    """Schlick's W(α) = k_s + (1 − k_s)(1 − cos α)^5, cos α clamped to [0, 1]."""
    t = 1.0 - min(max(cos_alpha, 0.0), 1.0)
    t2 = t * t
    return ks + (1.0 - ks) * (t2 * t2 * t)


@njit(nogil=True, error_model="numpy")
def attenuation(d: float, c1: float, c2: float, c3: float) -> float:
    """f_att = 1/(c1 + c2·d + c3·d²), evaluated as 1/(c1 + (c2 + c3·d)·d).

    The denominator is floored at :data:`~explorer.core.lights.MIN_ATTENUATION_DENOMINATOR`
    (10⁻¹²), so the factor stays finite (and <= 10¹²) for any coefficients and distance.
    """
    return 1.0 / max((d * c3 + c2) * d + c1, MIN_ATTENUATION_DENOMINATOR)


# --- the vectors --------------------------------------------------------------------------------

@njit(nogil=True, error_model="numpy")
def length(x: float, y: float, z: float) -> float:
    """|a| = √(x² + y² + z²) for any finite a: where |a| < 10⁻¹⁴⁵ (|a|² loses digits or vanishes)
    or |a| > 10¹⁴⁵ (|a|² may overflow), a is divided by its largest component first."""
    d = math.sqrt((x * x + y * y) + z * z)
    if d > SHORT and d < LONG:
        return d
    big = max(abs(x), abs(y), abs(z))
    if big == 0.0:
        return 0.0
    sx, sy, sz = x / big, y / big, z / big                # largest component ±1
    return big * math.sqrt((sx * sx + sy * sy) + sz * sz)


@njit(nogil=True, error_model="numpy")
def unit(x: float, y: float, z: float) -> tuple[float, float, float, float]:
    """(a/|a|, |a|); the zero vector has no direction and stays zero (a zero normal: n·l = 0).

    A subnormal |a| is rounded to a multiple of 2⁻¹⁰⁷⁴, so a/|a| can be far from unit length
    (a = (0, 5e-324, 5e-324) has |a| = 5e-324 and a/|a| = (0, 1, 1)): there a is divided by its
    largest component first, whose length is a normal number in [1, √3].
    """
    d = length(x, y, z)
    if d >= NORMAL_MIN or d == 0.0:
        safe = max(d, SMALLEST)                         # 0/SMALLEST keeps the zero vector
        return x / safe, y / safe, z / safe, d
    big = max(abs(x), abs(y), abs(z))
    sx, sy, sz = x / big, y / big, z / big
    s = math.sqrt((sx * sx + sy * sy) + sz * sz)
    return sx / s, sy / s, sz / s, d


@njit(nogil=True, error_model="numpy")
def towards_light(lx: float, ly: float, lz: float, px: float, py: float,
                  pz: float) -> tuple[float, float, float, float, float]:
    """(L − p, d, 1/d) of a point light at L seen from p, such that l = (L − p)·(1/d).

    d = 0 (the light exactly at the point): l is undefined; L − p = 0 and 1/d is returned as 0,
    so l = 0 and the light contributes nothing there.  0 < d < 2⁻¹⁰²² (subnormal): 1/d would
    overflow, and d itself carries few digits (it is rounded to a multiple of 2⁻¹⁰⁷⁴), so L − p is
    scaled by 2⁶⁰⁰ (exactly) and l is formed from the scaled vector and its own length — the light
    is there, at full strength, in its exact direction; d (for f_att) stays the distance.
    """
    tx, ty, tz = lx - px, ly - py, lz - pz
    d = length(tx, ty, tz)
    if d == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    if d < NORMAL_MIN:
        s = SUBNORMAL_SCALE
        tx, ty, tz = tx * s, ty * s, tz * s
        return tx, ty, tz, d, 1.0 / length(tx, ty, tz)
    return tx, ty, tz, d, 1.0 / d


@njit(nogil=True, error_model="numpy")
def towards_viewer(ex: float, ey: float, ez: float, px: float, py: float,
                   pz: float) -> tuple[float, float, float, bool]:
    """(v, defined): v = (E − p)/|E − p| for a local viewer at E; with the eye exactly at the
    point v is undefined (defined = False, v = 0) and the point gets no E_s."""
    vx, vy, vz, v_len = unit(ex - px, ey - py, ez - pz)
    return vx, vy, vz, v_len > 0.0


@njit(nogil=True, error_model="numpy")
def dot(ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> float:
    """a·b = (a_x·b_x + a_y·b_y) + a_z·b_z (in this order, everywhere)."""
    return (ax * bx + ay * by) + az * bz


# --- the formulas as numpy ufuncs -------------------------------------------------------------

# The scalar formulas above as numpy ufuncs (float64 loops only: float32 input is widened); the
# public functions of :mod:`explorer.core.shading` are these, with their arguments.

@vectorize(["float64(float64)"])
def cos_alpha_ufunc(n_dot_l: float) -> float:
    return cos_alpha(n_dot_l)


@vectorize(["float64(float64, float64, float64, float64)"])
def lobe_ufunc(cos_beta: float, n_dot_l: float, shininess: float, cutoff: float) -> float:
    return lobe(cos_beta, n_dot_l, shininess, cutoff)


@vectorize(["float64(float64, float64)"])
def schlick_ufunc(ks: float, cos_alpha: float) -> float:
    return schlick(ks, cos_alpha)


@vectorize(["float64(float64, float64, float64, float64)"])
def attenuation_ufunc(d: float, c1: float, c2: float, c3: float) -> float:
    return attenuation(d, c1, c2, c3)


# --- the loop over points -------------------------------------------------------------------

def offsets(layout: tuple[tuple[str, int], ...]) -> dict[str, int]:
    """Where each column of a row laid out as ``layout`` ((name, width), in order) starts.

    >>> offsets((("POINT", 1), ("WHERE", 3), ("DISTANCE", 1)))
    {'POINT': 0, 'WHERE': 1, 'DISTANCE': 4}
    """
    starts = itertools.accumulate((width for _, width in layout), initial=0)
    return {name: start for (name, _), start in zip(layout, starts, strict=False)}


#: A row of a light table (:func:`explorer.core.evaluate.light_table`), one per active light: the
#: one list its columns are named from (offsets computed, not typed; numba freezes them into the
#: compiled loop as constants, and its cache follows this file).
LIGHT_LAYOUT = (("POINT", 1),             # a point light (1) or a directional one (0)
                ("WHERE", 3),             # its position L, or its constant unit l
                ("COEFFICIENTS", 3),      # c1, c2, c3 (0 unless DISTANCE)
                ("DISTANCE", 1),          # f_att computed per point (1/0)
                ("DIFFUSE", 1),           # the light has an E_d term (1/0)
                ("SPECULAR", 1),          # ... and an E_s term (1/0)
                ("HALFWAY_CONSTANT", 1),  # h⃗ constant (1/0, Blinn 1977) ...
                ("HALFWAY", 3))           # ... and that h⃗ (0 unless HALFWAY_CONSTANT)
_LIGHT = offsets(LIGHT_LAYOUT)
POINT, WHERE, COEFFICIENTS, DISTANCE = (_LIGHT[c] for c in ("POINT", "WHERE", "COEFFICIENTS", "DISTANCE"))
DIFFUSE, SPECULAR, HALFWAY_CONSTANT = (_LIGHT[c] for c in ("DIFFUSE", "SPECULAR", "HALFWAY_CONSTANT"))
HALFWAY, LIGHT_COLUMNS = _LIGHT["HALFWAY"], sum(width for _, width in LIGHT_LAYOUT)

#: A plan's ``spec`` for :func:`light_weights` (:func:`explorer.core.evaluate.spec_row`), the same way.
SPEC_LAYOUT = (("SHININESS", 1),          # h
               ("FRESNEL", 1),            # Fresnel's W(α) in place of k_s (1/0)
               ("KS", 1),                 # k_s, which W(α) starts from (0 unless FRESNEL)
               ("BRDF_COS", 1),           # the BRDF·cos form (1/0)
               ("PER_CHANNEL", 1))        # W(α) per channel (1/0: a second E_s row per light)
_SPEC = offsets(SPEC_LAYOUT)
SHININESS, FRESNEL, KS, BRDF_COS = (_SPEC[c] for c in ("SHININESS", "FRESNEL", "KS", "BRDF_COS"))
PER_CHANNEL, SPEC_COLUMNS = _SPEC["PER_CHANNEL"], sum(width for _, width in SPEC_LAYOUT)

# Each pass below is a simple loop over the points, so LLVM vectorises the common case (AVX2: four
# points per instruction); the rare points — lengths outside (SHORT, LONG): zero, tiny or huge —
# are then redone one by one by :func:`unit` and :func:`towards_light`, with every guard.
_PASS = {"nogil": True, "error_model": "numpy"}


@njit(**_PASS)
def _units(x: np.ndarray, y: np.ndarray, z: np.ndarray, ox: np.ndarray, oy: np.ndarray,
           oz: np.ndarray, length_out: np.ndarray) -> None:
    """a/|a| into o and |a| into ``length_out`` per point, as :func:`unit` gives them."""
    rare = False
    for i in range(x.size):
        d = math.sqrt((x[i] * x[i] + y[i] * y[i]) + z[i] * z[i])
        ox[i], oy[i], oz[i], length_out[i] = x[i] / d, y[i] / d, z[i] / d, d
        rare |= not ((d > SHORT) & (d < LONG))
    if rare:
        for i in range(x.size):
            if not ((length_out[i] > SHORT) & (length_out[i] < LONG)):
                ox[i], oy[i], oz[i], length_out[i] = unit(x[i], y[i], z[i])


@njit(**_PASS)
def _point_light(lights: np.ndarray, k: int, p: tuple, n: tuple, v: tuple, d: np.ndarray,
                 n_dot_l: np.ndarray, l_dot_v: np.ndarray, f_att: np.ndarray) -> None:
    """n·l, l·v, f_att and d of point light k per point: L − p and 1/d by :func:`towards_light`
    (d = 0 gives 1/d = 0, so n·l = 0: the light adds nothing there), n·l = n·(L − p)·(1/d)."""
    (px, py, pz), (nx, ny, nz), (vx, vy, vz) = p, n, v
    lx, ly, lz = lights[k, WHERE], lights[k, WHERE + 1], lights[k, WHERE + 2]
    c1, c2, c3 = lights[k, COEFFICIENTS], lights[k, COEFFICIENTS + 1], lights[k, COEFFICIENTS + 2]
    distance = lights[k, DISTANCE] != 0.0
    rare = False
    for i in range(px.size):
        tx, ty, tz = lx - px[i], ly - py[i], lz - pz[i]
        d[i] = math.sqrt((tx * tx + ty * ty) + tz * tz)
        inv_d = 1.0 / d[i]
        n_dot_l[i] = dot(nx[i], ny[i], nz[i], tx, ty, tz) * inv_d
        l_dot_v[i] = dot(vx[i], vy[i], vz[i], tx, ty, tz) * inv_d
        f_att[i] = attenuation(d[i], c1, c2, c3) if distance else 1.0
        rare |= not ((d[i] > SHORT) & (d[i] < LONG))
    if rare:
        for i in range(px.size):
            if not ((d[i] > SHORT) & (d[i] < LONG)):
                tx, ty, tz, d[i], inv_d = towards_light(lx, ly, lz, px[i], py[i], pz[i])
                n_dot_l[i] = dot(nx[i], ny[i], nz[i], tx, ty, tz) * inv_d
                l_dot_v[i] = dot(vx[i], vy[i], vz[i], tx, ty, tz) * inv_d
                f_att[i] = attenuation(d[i], c1, c2, c3) if distance else 1.0


@njit(**_PASS)
def _directional_light(lights: np.ndarray, k: int, n: tuple, v: tuple, n_dot_l: np.ndarray,
                       l_dot_v: np.ndarray, f_att: np.ndarray) -> None:
    """n·l and l·v of directional light k per point (l constant; no f_att at infinity)."""
    (nx, ny, nz), (vx, vy, vz) = n, v
    lx, ly, lz = lights[k, WHERE], lights[k, WHERE + 1], lights[k, WHERE + 2]
    for i in range(nx.size):
        n_dot_l[i] = dot(nx[i], ny[i], nz[i], lx, ly, lz)
        l_dot_v[i] = dot(vx[i], vy[i], vz[i], lx, ly, lz)
        f_att[i] = 1.0


@njit(**_PASS)
def _diffuse_row(n_dot_l: np.ndarray, f_att: np.ndarray, spec: np.ndarray, out: np.ndarray) -> None:
    """E_d's weight cos α·f_att per point; with Fresnel and the BRDF·cos form × (1 − W(α)): the
    light W(α) reflects at the surface is not scattered below it."""
    reflected, ks = spec[FRESNEL] != 0.0 and spec[BRDF_COS] != 0.0, spec[KS]
    for i in range(n_dot_l.size):
        e_d = cos_alpha(n_dot_l[i])
        if reflected:
            e_d *= 1.0 - schlick(ks, n_dot_l[i])
        out[i] = e_d * f_att[i]


@njit(**_PASS)
def _specular_row(lights: np.ndarray, k: int, n: tuple, n_dot_l: np.ndarray, n_dot_v: np.ndarray,
                  l_dot_v: np.ndarray, f_att: np.ndarray, v_len: np.ndarray, spec: np.ndarray,
                  cosine: Cosine, grazing: bool, out: np.ndarray) -> None:
    """E_s's weight lobe·(W(α))·(cos α)·f_att per point; with ``grazing`` the second row of W(α)
    per channel instead, lobe·(1 − cos α)^5·(cos α)·f_att (Schlick's W of k_s = 0).  cos β by the
    model's ``cosine`` from n·l, n·v and l·v (r·v = 2(n·l)(n·v) − l·v,
    n·h⃗ = (n·l + n·v)/√(2 + 2 l·v): r and h⃗ are never formed), or n·h⃗ with the light's constant
    h⃗ (Blinn 1977).  No E_s where cos β is undefined (h⃗ for l = −v) or v is (the eye at the
    point, |E − p| = 0); :func:`lobe` gives none behind the surface (n·l <= 0)."""
    nx, ny, nz = n
    shininess, ks, fresnel, brdf_cos = spec[SHININESS], spec[KS], spec[FRESNEL] != 0.0, spec[BRDF_COS] != 0.0
    cutoff = lobe_cutoff(shininess)
    constant = lights[k, HALFWAY_CONSTANT] != 0.0
    hx, hy, hz = lights[k, HALFWAY], lights[k, HALFWAY + 1], lights[k, HALFWAY + 2]
    for i in range(n_dot_l.size):
        if constant:
            c, defined = dot(nx[i], ny[i], nz[i], hx, hy, hz), True
        else:
            c, defined = cosine(n_dot_l[i], n_dot_v[i], l_dot_v[i])
        if not (defined and v_len[i] > 0.0):
            out[i] = 0.0
            continue
        e_s = lobe(c, n_dot_l[i], shininess, cutoff)
        if grazing:
            e_s *= schlick(0.0, n_dot_l[i])                   # (1 − cos α)^5: the white part
        elif fresnel:
            e_s *= schlick(ks, n_dot_l[i])                    # W(α), cos α = n·l
        if brdf_cos:
            e_s *= cos_alpha(n_dot_l[i])                      # the BRDF·cos form: × cos α
        out[i] = e_s * f_att[i]


_COLUMN, _TABLE = types.float64[::1], types.float64[:, :]
_PLAN = (_TABLE, _COLUMN, COSINE_TYPE, _TABLE)               # lights, spec, cosine, out


@njit(types.void(*[_COLUMN] * 6, _COLUMN, types.boolean, *_PLAN, *_PLAN, types.boolean), **_PASS)
def light_weights(px: np.ndarray, py: np.ndarray, pz: np.ndarray, nx: np.ndarray, ny: np.ndarray,
                  nz: np.ndarray, viewer: np.ndarray, local: bool,
                  lights_a: np.ndarray, spec_a: np.ndarray, cosine_a: Cosine, out_a: np.ndarray,
                  lights_b: np.ndarray, spec_b: np.ndarray, cosine_b: Cosine, out_b: np.ndarray,
                  two: bool) -> None:
    """The weights of every light's terms at every point for plan a (and plan b if ``two``),
    compiled, the GIL released: per light of a light table, a row of ``out`` with cos α·f_att for
    its E_d and one with lobe·(W(α))·(cos α)·f_att for its E_s (and, with W(α) per channel, one
    with lobe·(1 − cos α)^5·(cos α)·f_att).  The points are contiguous columns p and (not unit)
    n; the plans share all but their ``spec``, cosine and h⃗.  Nothing else is read: every input
    but the points (:func:`explorer.core.evaluate.loop_inputs`) is what ``weight_key`` hashes.

    n is normalised (a zero normal stays zero: ambient only) and v = (E − p)/|E − p| found (a
    local viewer at ``viewer``) or taken (``viewer`` is the unit v of one at infinity); per light,
    n·l, l·v and f_att once for both plans (l = (L − p)/d is never formed).
    """
    m = px.size
    n = (np.empty(m), np.empty(m), np.empty(m))
    v = (np.empty(m), np.empty(m), np.empty(m))
    n_len, v_len = np.empty(m), np.ones(m)
    _units(nx, ny, nz, n[0], n[1], n[2], n_len)
    if local:
        ex, ey, ez = viewer[0] - px, viewer[1] - py, viewer[2] - pz
        _units(ex, ey, ez, v[0], v[1], v[2], v_len)
    else:
        v[0][:], v[1][:], v[2][:] = viewer[0], viewer[1], viewer[2]
    n_dot_v = np.empty(m)
    for i in range(m):
        n_dot_v[i] = dot(n[0][i], n[1][i], n[2][i], v[0][i], v[1][i], v[2][i])
    n_dot_l, l_dot_v, f_att, d, row = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    r = 0
    for k in range(lights_a.shape[0]):
        if lights_a[k, POINT] != 0.0:
            _point_light(lights_a, k, (px, py, pz), n, v, d, n_dot_l, l_dot_v, f_att)
        else:
            _directional_light(lights_a, k, n, v, n_dot_l, l_dot_v, f_att)
        if lights_a[k, DIFFUSE] != 0.0:
            _diffuse_row(n_dot_l, f_att, spec_a, out_a[r])
            if two:
                _diffuse_row(n_dot_l, f_att, spec_b, out_b[r])
            r += 1
        if lights_a[k, SPECULAR] != 0.0:
            for part in range(2 if spec_a[PER_CHANNEL] != 0.0 else 1):
                grazing = part == 1
                _specular_row(lights_a, k, n, n_dot_l, n_dot_v, l_dot_v, f_att, v_len, spec_a,
                              cosine_a, grazing, row)
                out_a[r] = row
                if two:
                    _specular_row(lights_b, k, n, n_dot_l, n_dot_v, l_dot_v, f_att, v_len, spec_b,
                                  cosine_b, grazing, row)
                    out_b[r] = row
                r += 1
