"""The integrated model evaluated on many points, block by block — the core's hot path.

E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i (:func:`explorer.core.integrated.shade`) is a sum of terms, each a
per-point **weight** times a constant **colour**:

=========================  =====================================  ===========================
term                       weight per point                       colour (constant)
=========================  =====================================  ===========================
E_a                        1                                      I_a·C_d·k_a
E_d,i (Lambert)            cos α·f_att = max(0, n·l)·f_att        I·C_d·k_d
E_s,i (any model)          lobe·(W(α))·(cos α)·f_att              I·C_s·k_s·N (I·C_s·N with W(α))
=========================  =====================================  ===========================

(cos α on E_s, and 1 − W(α) on E_d with Fresnel, only in the BRDF·cos form; N = N(h) the
lobe's normalisation when the material asks for it, else 1.)

so a block of points is a (terms, k) weight matrix times the (terms, 3) colours.  The weights
are formed from scalar products only — r and h⃗ are never built (see :func:`_term_weights`) —
in float64, following a :class:`~explorer.core.plan.ShadingPlan`: a term the plan skips is not
computed.  Every formula and guard comes from :mod:`explorer.core.shading`, which documents them;
the lobe's cos β from the plan's entry in :mod:`explorer.core.models`.

The weights depend only on the lighting's geometry (:func:`weight_key`), never on a colour: the
renderer keeps a frame's weights, and when only colours change it forms just the product
(:func:`compose`) — re-colouring instead of shading again.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, NamedTuple

import numpy as np

from .lights import DirectionalLight
from .plan import ShadingPlan
from .shading import TINY, ambient, attenuation, fresnel, halfway, lobe_inplace
from .validation import Vector3
from .vectors import CHUNK, Block, Columns, dot_columns, length_columns, normalize_columns


def shade_blocks(plans: ShadingPlan | Sequence[ShadingPlan], n_pts: int,
                 blocks: Iterable[Block], chunk: int = CHUNK) -> np.ndarray | list[np.ndarray]:
    """E = E_a + Σ_i (E_d,i + E_s,i), block by block, for one plan (or several sharing geometry):
    per block :func:`term_weights`, then :func:`compose` with the :func:`term_colors`."""
    single = isinstance(plans, ShadingPlan)
    plans = [plans] if single else list(plans)
    p = plans[0]
    rgbs = [np.empty((n_pts, 3)) for _ in plans]
    colors = [term_colors(q) for q in plans]                  # (terms, 3) each
    if not p.active_lights:                                   # E = E_a (or black)
        for rgb, c in zip(rgbs, colors, strict=True):
            with np.errstate(under="ignore"):
                rgb[...] = c.sum(axis=0)
        return rgbs[0] if single else rgbs
    weights = [np.empty((c.shape[0], min(chunk, n_pts))) for c in colors]  # reused
    for block, position, normal in blocks:
        k = block.stop - block.start
        ws = term_weights(plans, position, normal, out=[w[:, :k] for w in weights])
        for w, c, rgb in zip(ws, colors, rgbs, strict=True):
            compose(w, c, out=rgb[block])
    return rgbs[0] if single else rgbs


def term_weights(plans: Sequence[ShadingPlan], position: Columns, normal: Columns,
                 out: Sequence[np.ndarray] | None = None) -> list[np.ndarray]:
    """The weight of every term of E at every point: one (terms, N) array per plan, its rows in
    the order of :func:`term_colors` — 1 for E_a, cos α·f_att for each E_d,i, lobe·(W(α))·f_att for
    each E_s,i.  ``out``: arrays (or views) to write them into.  The plans must share their
    geometry (:func:`explorer.core.integrated.shade_columns_models` checks it); inputs are trusted.

    The weights depend only on what :func:`weight_key` lists, never on a colour or intensity.
    """
    n_pts = position[0].shape[0]
    if out is None:
        out = [np.empty((term_colors(q).shape[0], n_pts)) for q in plans]
    p = plans[0]
    if p.ambient:
        for w in out:
            w[0] = 1.0                                        # the weight of E_a
    if p.active_lights and n_pts:
        # underflow to 0 is the right answer everywhere here (c^h, d², tiny coefficients, ...)
        with np.errstate(under="ignore"):
            _term_weights(plans, position, normal, out=[w[1:] if p.ambient else w for w in out])
    return list(out)


def compose(weights: np.ndarray, colors: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """E = E_a + Σ_i (E_d,i + E_s,i) at every point: the (terms, N) ``weights`` times the
    (terms, 3) ``colors``, (N, 3) — one small matrix product, Wᵀ·C."""
    with np.errstate(under="ignore"):                         # tiny products vanish: right
        return np.matmul(weights.T, colors, out=out)


def weight_key(plans: Sequence[ShadingPlan]) -> tuple[Any, ...]:
    """Everything the :func:`term_weights` of ``plans`` depend on, and nothing else.

    Two scenes with the same key (and the same points) have identical weights: changing k_a,
    k_d, C_d, C_s, the ambient light, a light's colour or intensity — or k_s without Fresnel, or
    c1 of a constant attenuation — changes only the :func:`term_colors`, so the renderer re-uses
    the weights and re-colours (a matrix product per pixel) instead of shading again.  In the key:
    the model, the viewer, which terms exist, h, Fresnel (with k_s, which W(α) uses) and each
    active light's position or direction and distance compensation.
    """
    return tuple(_plan_key(q) for q in plans)


def _plan_key(q: ShadingPlan) -> tuple[Any, ...]:
    mat = q.material
    lights = []
    for lp in q.active_lights:
        light = q.light_sources[lp.index]
        if isinstance(light, DirectionalLight):
            where: Any = light.to_light
            compensation = None
        else:
            where = light.position
            compensation = light.attenuation if lp.attenuation == "distance" else None
        lights.append((lp.index, lp.kind, lp.diffuse, lp.specular, lp.attenuation, lp.light_vector,
                       lp.halfway, where, compensation))
    return (q.model, q.viewer, q.eye, q.view_vector, q.ambient, q.specular, q.fresnel,
            q.halfway_constant, mat.shininess, mat.fresnel, mat.ks if mat.fresnel else None,
            q.brdf_cos, tuple(lights))


def term_colors(p: ShadingPlan) -> np.ndarray:
    """The constant RGB factor of each per-point weight, in the order :func:`shade_blocks` and
    :func:`_term_weights` use: E_a = I_a·C_d·k_a first (if the plan has it), then per light
    I·C_d·k_d for a diffuse term and I·C_s·k_s (or I·C_s with Fresnel's W(α)) for a specular one,
    times the lobe's normalisation N(h) when the plan has one."""
    mat = p.material
    with np.errstate(under="ignore"):                         # tiny products vanish: right
        rows = [ambient(p.ambient_light, mat)] if p.ambient else []
        for lp in p.active_lights:
            radiance = p.light_sources[lp.index].radiance * lp.scale
            if lp.diffuse:
                rows.append(radiance * np.asarray(mat.color) * mat.kd)
            if lp.specular:
                rows.append(radiance * np.asarray(mat.specular_color) * (1.0 if mat.fresnel else mat.ks)
                            * p.normalization)
    return np.array(rows).reshape(-1, 3)


def _term_weights(plans: Sequence[ShadingPlan], position: Columns, normal: Columns,
                  out: Sequence[np.ndarray]) -> None:
    """Per-point weights into the rows of ``out[k]`` for plan k: cos α·f_att for each diffuse
    term, lobe·(W(α))·f_att for each specular term (vectors in world space, as given).

    Only scalar products are formed per point.  With unit n, l, v:

    - l = (L − p)/d, so n·l = n·(L − p)/d and l·v = (L − p)·v/d  (l is never normalized)
    - cos β from n·l, n·v and l·v by the model's :attr:`~explorer.core.models.ReflectionModel.cosine`
      (r·v = 2(n·l)(n·v) − l·v, n·h⃗ = (n·l + n·v)/√(2 + 2 l·v): r and h⃗ are never formed)

    The geometry (n, v, l, d, n·l, f_att, the diffuse weight) is the same for every plan; only
    the specular lobe is evaluated per plan.
    """
    p = plans[0]
    rows = [iter(o) for o in out]
    n, _ = normalize_columns(normal)                          # unit normals (zero stays zero)
    view = _view(plans, position, n) if p.specular else None
    for i, lp in enumerate(p.active_lights):
        light = p.light_sources[lp.index]
        if isinstance(light, DirectionalLight):
            l: Columns | Vector3 = light.to_light             # constant unit vector
            n_dot_l = dot_columns(n, l)
            d = inv_d = None                                  # no distance, no attenuation
        else:
            l, d, inv_d = _towards_light(light.position, position)   # l = (L − p)·inv_d
            n_dot_l = dot_columns(n, l)
            n_dot_l *= inv_d
        f_att = attenuation(d, light.attenuation) if lp.attenuation == "distance" else None
        if lp.diffuse:
            w = next(rows[0])
            np.maximum(n_dot_l, 0.0, out=w)                   # cos α = max(0, n·l)
            if p.brdf_cos and p.fresnel:                      # reflected at the surface: not
                w *= 1.0 - fresnel(p.material.ks, n_dot_l)    # scattered below it (1 − W(α))
            if f_att is not None:
                w *= f_att
            for r in rows[1:]:
                next(r)[...] = w                              # the same E_d for every model
        if lp.specular:
            inside = n_dot_l > 0                              # light behind the surface: no highlight
            per_point = [q.active_lights[i].halfway != "constant" for q in plans]
            l_dot_v = _l_dot_v(l, inv_d, view, n_dot_l) if any(per_point) else None
            last = max((k for k, pp in enumerate(per_point) if pp), default=-1)
            for k, (q, r) in enumerate(zip(plans, rows, strict=True)):
                w = next(r)
                # the last plan that needs l·v may use it up; the ones before get a copy
                lv = None if l_dot_v is None or not per_point[k] else (
                    l_dot_v if k == last else l_dot_v.copy())
                _specular_weight(q, q.active_lights[i].halfway, n, n_dot_l, l, inv_d, view,
                                 out=w, inside=inside.copy() if k < len(plans) - 1 else inside,
                                 l_dot_v=lv)   # type: ignore[arg-type]
                if f_att is not None:
                    w *= f_att


class _View(NamedTuple):
    """The viewer, seen from the points of one block."""

    v: Columns | Vector3          #: unit vector towards the viewer (constant at infinity)
    n_dot_v: np.ndarray
    defined: np.ndarray | None    #: |E − p| > 0 where the eye may sit on a point, else None


def _view(plans: Sequence[ShadingPlan], position: Columns, n: Columns) -> _View:
    """v per point towards the eye (local viewer), or one constant v (viewer at infinity)."""
    p = plans[0]
    if p.viewer == "infinite":
        v: Columns | Vector3 = p.view_vector  # type: ignore[assignment]
        defined = None
    else:
        ex, ey, ez = p.eye  # type: ignore[misc]
        v, v_len = normalize_columns((ex - position[0], ey - position[1], ez - position[2]))
        defined = None if v_len.min() > 0 else v_len > 0     # the eye exactly at a point
    return _View(v, dot_columns(n, v), defined)


#: Scales a subnormal L − p (and its length) into the normal range: 2⁻¹⁰⁷⁴·2⁶⁰⁰ ≈ 10⁻¹⁴³.
_SUBNORMAL_SCALE = 2.0 ** 600


def _towards_light(light_position: Vector3, position: Columns) -> tuple[Columns, np.ndarray, np.ndarray]:
    """L − p, its length d and 1/d per point, such that l = (L − p)·(1/d) is a unit vector.

    d = 0 (the light exactly at the point): L − p = 0 there, and (L − p)·(1/tiny) = 0 — that
    light contributes nothing at that point.  0 < d < 2⁻¹⁰²² (subnormal): 1/d would overflow, so
    there L − p and d are both scaled by 2⁶⁰⁰ first — the light is there, at full strength.
    """
    lx, ly, lz = light_position
    to_light = (lx - position[0], ly - position[1], lz - position[2])
    d = length_columns(to_light)
    inv_d = np.maximum(d, TINY)
    np.reciprocal(inv_d, out=inv_d)
    subnormal = (d < TINY) & (d > 0.0)
    if subnormal.any():                                  # only those rows: others may be 0 or huge
        to_light = tuple(c.copy() for c in to_light)
        for c in to_light:
            c[subnormal] *= _SUBNORMAL_SCALE
        inv_d[subnormal] = 1.0 / (d[subnormal] * _SUBNORMAL_SCALE)
    return to_light, d, inv_d


def _l_dot_v(l: Columns | Vector3, inv_d: np.ndarray | None, view: _View,
             n_dot_l: np.ndarray) -> np.ndarray:
    """l·v per point (``l`` = L − p with ``inv_d`` = 1/d, or a constant unit l), shared by the models."""
    l_dot_v = dot_columns(view.v, l)
    if inv_d is not None:
        l_dot_v *= inv_d
    elif np.ndim(l_dot_v) == 0:                               # l and v constant: only if asked
        l_dot_v = np.full_like(n_dot_l, l_dot_v)              # for h per point (tests do)
    return l_dot_v


def _specular_weight(p: ShadingPlan, halfway_mode: str, n: Columns, n_dot_l: np.ndarray,
                     l: Columns | Vector3, inv_d: np.ndarray | None, view: _View,
                     out: np.ndarray, inside: np.ndarray | None = None,
                     l_dot_v: np.ndarray | None = None) -> None:
    """lobe = (cos β)^h, times W(α) with Fresnel, into ``out``; cos β from the plan's model.

    ``l`` is the constant unit l of a directional light (``inv_d`` None) or L − p (``inv_d`` = 1/d).
    ``inside`` (n·l > 0, overwritten) and ``l_dot_v`` (l·v, may be used up) can be passed in
    when several models share them; else they are computed here.
    """
    if inside is None:
        inside = n_dot_l > 0                                  # light behind the surface: no highlight
    if halfway_mode == "constant":                            # Blinn 1977: h⃗ once per light
        hx, hy, hz = halfway(np.asarray(l), np.asarray(view.v))
        np.multiply(n[0], hx, out=out)
        out += n[1] * hy
        out += n[2] * hz                                      # n·h⃗
    else:
        if l_dot_v is None:
            l_dot_v = _l_dot_v(l, inv_d, view, n_dot_l)
        defined = p.reflection.cosine(n_dot_l, view.n_dot_v, l_dot_v, out)   # cos β
        if defined is not None:
            inside &= defined                                 # e.g. h⃗ undefined: no highlight
        if view.defined is not None:
            inside &= view.defined                            # v undefined: no highlight
    lobe_inplace(out, p.material.shininess, inside)
    if p.material.fresnel:
        out *= fresnel(p.material.ks, n_dot_l)                # W(α), cos α = n·l
    if p.brdf_cos:
        out *= np.maximum(n_dot_l, 0.0)                       # the BRDF·cos form: × cos α

