"""The integrated model evaluated on many points, block by block — the core's hot path.

E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i (:func:`explorer.core.integrated.shade`) is a sum of terms, each a
per-point **weight** times a constant **colour**:

=========================  =====================================  ===========================
term                       weight per point                       colour (constant)
=========================  =====================================  ===========================
E_a                        1                                      I_a·C_d·k_a
E_d,i (Lambert)            cos α·f_att = max(0, n·l)·f_att        I·C_d·k_d
E_s,i (any model)          lobe·(W(α))·(cos α)·f_att              I·C_s·k_s·N (I·C_s·N with W(α))
E_s,i, W(α) per channel    lobe·(1 − cos α)^5·(cos α)·f_att       I·(1 − C_s)·N
=========================  =====================================  ===========================

(W(α) per channel, :attr:`~explorer.core.plan.ShadingPlan.fresnel_per_channel`: with Fresnel and
a tinted C_s each channel has F = F0 + (1 − F0)(1 − cos α)^5, F0 = k_s·C_s — Schlick with an RGB
F0 (Real-Time Rendering, 4th ed., eq. 9.16).  F = C_s·W(α) + (1 − C_s)·(1 − cos α)^5 with W(α)
the Schlick of k_s, so E_s keeps its row and gains a second one, 0 for a white C_s, which is then
left out: a white C_s shades exactly as a single W(α).  E_d's 1 − W(α) in the BRDF·cos form
stays that of k_s.)

(cos α on E_s, and 1 − W(α) on E_d with Fresnel, only in the BRDF·cos form; N = N(h) the
lobe's normalisation when the material asks for it, else 1.)

so a block of points is a (terms, k) weight matrix times the (terms, 3) colours.  The weights
are formed from scalar products only — r and h⃗ are never built — in float64, following a
:class:`~explorer.core.plan.ShadingPlan`: a term the plan skips is not computed.  They are
computed by one compiled loop over the points (:func:`explorer.core.pointwise.light_weights`,
numba, the GIL released), which reads the plan as a light table (:func:`light_table`) and calls
the lecture's formulas as compiled scalar functions — their one definition, documented with
their guards in :mod:`explorer.core.shading` — and the plan's cos β from its entry in
:mod:`explorer.core.models`.  ``ex.shade`` and the renderer both come here.

The weights depend only on the lighting's geometry (:func:`weight_key`), never on a colour: the
renderer keeps a frame's weights, and when only colours change it forms just the product
(:func:`compose`) — re-colouring instead of shading again.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from .lights import DirectionalLight
from .plan import LightPlan, ShadingPlan
from .pointwise import LIGHT_COLUMNS, LIGHT_LAYOUT, SPEC_LAYOUT, Cosine, light_weights
from .shading import ambient, halfway
from .vectors import CHUNK, Block, Columns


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
    Plans whose terms are the same (the same lights with E_d and E_s, e.g. Phong and Blinn-Phong)
    go through the compiled loop two at a time, sharing n, v, l, d, n·l and f_att; a plan with
    other terms (Phong with W(α) has an E_s where k_s = 0 gives Phong none) goes on its own.
    """
    n_pts = position[0].shape[0]
    if out is None:
        out = [np.empty((term_colors(q).shape[0], n_pts)) for q in plans]
    rows = []
    for q, w in zip(plans, out, strict=True):
        if q.ambient:
            w[0] = 1.0                                        # the weight of E_a
        rows.append(w[1:] if q.ambient else w)
    k = 0
    while k < len(plans):                                     # two plans per pass over the points
        two = k + 1 < len(plans) and _terms(plans[k]) == _terms(plans[k + 1])
        if plans[k].active_lights and n_pts:
            _pair_weights(plans[k:k + 2 if two else k + 1], position, normal, rows[k:k + 2 if two else k + 1])
        k += 2 if two else 1
    return list(out)


def _terms(q: ShadingPlan) -> tuple[tuple[int, bool, bool, bool], ...]:
    """Which light has which terms: plans with the same share one pass of the loop."""
    return tuple((lp.index, lp.diffuse, lp.specular, q.fresnel_per_channel) for lp in q.active_lights)


def compose(weights: np.ndarray, colors: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """E = E_a + Σ_i (E_d,i + E_s,i) at every point: the (terms, N) ``weights`` times the
    (terms, 3) ``colors``, (N, 3) — one small matrix product, Wᵀ·C."""
    with np.errstate(under="ignore"):                         # tiny products vanish: right
        return np.matmul(weights.T, colors, out=out)


def weight_key(plans: Sequence[ShadingPlan]) -> tuple[Any, ...]:
    """Everything the :func:`term_weights` of ``plans`` depend on, and nothing else: per plan,
    whether it has E_a (its row of 1s) and what the compiled loop is given of it
    (:func:`loop_inputs`: the viewer, the light table, the spec and the cosine), arrays as
    their bytes — built by the function the loop's call uses, so the loop reads nothing the key
    leaves out.

    Two scenes with the same key (and the same points) have identical weights: changing k_a,
    k_d, C_d, C_s, the ambient light, a light's colour or intensity — or k_s without Fresnel, or
    c1 of a constant attenuation — changes only the :func:`term_colors` (the loop is given none
    of them), so the renderer re-uses the weights and re-colours (a matrix product per pixel)
    instead of shading again.
    """
    return tuple((q.ambient, *map(_bits, loop_inputs(q))) for q in plans)


def _bits(x: Any) -> Any:
    """An input as a key: an array as its dtype, shape and bytes; a flag or a cosine as itself."""
    return (x.dtype.str, x.shape, x.tobytes()) if isinstance(x, np.ndarray) else x


def term_colors(p: ShadingPlan) -> np.ndarray:
    """The constant RGB factor of each per-point weight, in the order :func:`shade_blocks` and
    :func:`explorer.core.pointwise.light_weights` use: E_a = I_a·C_d·k_a first (if the plan has
    it), then per light I·C_d·k_d for a diffuse term and I·C_s·k_s (or I·C_s with Fresnel's W(α))
    for a specular one, times the lobe's normalisation N(h) when the plan has one — and with W(α)
    per channel I·(1 − C_s)·N after it (:func:`term_labels` names the rows)."""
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
                if p.fresnel_per_channel:
                    rows.append(radiance * (1.0 - np.asarray(mat.specular_color)) * p.normalization)
    return np.array(rows).reshape(-1, 3)


def term_labels(p: ShadingPlan) -> list[tuple[str, int | None]]:
    """What each row of :func:`term_colors` (and of the weights) is: ("E_a", None), then per active
    light ("E_d", i) and ("E_s", i) — twice for E_s with W(α) per channel."""
    labels: list[tuple[str, int | None]] = [("E_a", None)] if p.ambient else []
    for lp in p.active_lights:
        if lp.diffuse:
            labels.append(("E_d", lp.index))
        if lp.specular:
            labels += [("E_s", lp.index)] * (2 if p.fresnel_per_channel else 1)
    return labels


class LoopInputs(NamedTuple):
    """What the compiled loop :func:`light_weights` is given of one plan — all but the points and
    the rows it writes — in the order of its parameters; the first :data:`SHARED` (the viewer)
    are the same for the two plans of one pass and given once."""

    viewer: np.ndarray    #: the eye E of a local viewer, or the unit v towards one at infinity
    local: bool           #: whether the viewer is local
    lights: np.ndarray    #: the light table (:func:`light_table`)
    spec: np.ndarray      #: h, W(α), k_s, BRDF·cos, W(α) per channel (:func:`spec_row`)
    cosine: Cosine        #: the model's cos β per point (its registry entry's)


#: How many of the :class:`LoopInputs` the plans of one pass share.
SHARED = 2


def loop_inputs(q: ShadingPlan) -> LoopInputs:
    """Everything :func:`light_weights` reads of plan ``q``: what :func:`_pair_weights` passes
    and :func:`weight_key` hashes."""
    viewer = np.array(q.eye if q.viewer == "local" else q.view_vector, dtype=np.float64)
    return LoopInputs(viewer, q.viewer == "local", light_table(q), spec_row(q), q.reflection.cosine)


def _pair_weights(plans: Sequence[ShadingPlan], position: Columns, normal: Columns,
                  out: Sequence[np.ndarray]) -> None:
    """The light rows of one or two plans into ``out`` by one call of the compiled loop
    :func:`light_weights` (the geometry once; a single plan is passed as both, written once)."""
    a, b = loop_inputs(plans[0]), loop_inputs(plans[-1])
    columns = [np.ascontiguousarray(c, dtype=np.float64) for c in (*position, *normal)]
    light_weights(*columns, *a, out[0], *b[SHARED:], out[-1], len(plans) == 2)


def layout_row(layout: Sequence[tuple[str, int]], values: Mapping[str, Any]) -> np.ndarray:
    """One row laid out as ``layout`` ((name, width), in order): each column's value from
    ``values`` by its name (a number, or a vector as wide as the column), 0 where none is given.

    >>> layout_row((("POINT", 1), ("WHERE", 3)), {"WHERE": (1.0, 2.0, 3.0)}).tolist()
    [0.0, 1.0, 2.0, 3.0]
    """
    names = [name for name, _ in layout]
    if not set(values) <= set(names):
        raise ValueError(f"no column {sorted(set(values) - set(names))} in the layout {names}")
    row, start = np.zeros(sum(width for _, width in layout)), 0
    for name, width in layout:
        if name in values:
            value = np.asarray(values[name], dtype=np.float64).reshape(-1)
            if value.size != width:
                raise ValueError(f"column {name} is {width} wide, got {value.size} values")
            row[start:start + width] = value
        start += width
    return row


def spec_row(q: ShadingPlan) -> np.ndarray:
    """The ``spec`` of plan ``q`` (:data:`~explorer.core.pointwise.SPEC_LAYOUT`): h where it has
    an E_s, W(α), k_s where W(α) uses it, the BRDF·cos form, W(α) per channel.  A value the loop
    does not read stays 0, so it changes neither the row nor :func:`weight_key`."""
    mat = q.material
    return layout_row(SPEC_LAYOUT, {"SHININESS": mat.shininess if q.specular else 0.0,
                                    "FRESNEL": mat.fresnel, "KS": mat.ks if mat.fresnel else 0.0,
                                    "BRDF_COS": q.brdf_cos, "PER_CHANNEL": q.fresnel_per_channel})


def light_table(p: ShadingPlan) -> np.ndarray:
    """The active lights of plan ``p`` as the compiled loop reads them: (lights, LIGHT_COLUMNS)
    float64 (:data:`~explorer.core.pointwise.LIGHT_LAYOUT`), in the plan's order (the order of
    the rows of :func:`term_colors`).  A light the plan skips is not in it; attenuation the plan
    folds or omits is not computed (DISTANCE = 0, and c1, c2, c3 left 0); h⃗ = (l + v)/|l + v|
    is computed here once when l and v are constant (Blinn 1977)."""
    rows = [_light_row(p, lp) for lp in p.active_lights]
    return np.array(rows, dtype=np.float64).reshape(-1, LIGHT_COLUMNS)


def _light_row(p: ShadingPlan, lp: LightPlan) -> np.ndarray:
    """Light ``lp``'s row: only what the loop reads for it is written (the rest stays 0)."""
    light = p.light_sources[lp.index]
    point = not isinstance(light, DirectionalLight)
    row = {"POINT": point, "WHERE": light.position if point else light.to_light,
           "DISTANCE": lp.attenuation == "distance", "DIFFUSE": lp.diffuse, "SPECULAR": lp.specular,
           "HALFWAY_CONSTANT": lp.halfway == "constant"}
    if row["DISTANCE"]:
        row["COEFFICIENTS"] = light.attenuation
    if row["HALFWAY_CONSTANT"]:
        row["HALFWAY"] = halfway(np.asarray(light.to_light), np.asarray(p.view_vector))
    return layout_row(LIGHT_LAYOUT, row)
