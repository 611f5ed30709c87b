"""The integrated model at many points: E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i.

:func:`shade` is the core's public entry (rows of points and normals, checked);
:func:`shade_columns` and :func:`shade_columns_models` are the renderer's structure-of-arrays
forms (trusted input, several models sharing one geometry).  Each follows a
:class:`~explorer.core.plan.ShadingPlan` and evaluates it with
:func:`explorer.core.evaluate.shade_blocks`, whose terms are the formulas of
:mod:`explorer.core.shading`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .evaluate import shade_blocks
from .lights import AmbientLight, Light
from .material import Material
from .plan import ShadingPlan, plan
from .validation import MAX_COORDINATE, check_point_rows
from .vectors import CHUNK, Columns, column_blocks, row_blocks


def shade(points: np.ndarray, normals: np.ndarray, material: Material,
          lights: Sequence[Light] | Light, *, eye: Sequence[float] | None = None,
          view_direction: Sequence[float] | None = None, model: str = "phong",
          ambient: AmbientLight | None = None) -> np.ndarray:
    """E = E_a + Σ_i (E_d,i + E_s,i)·f_att,i at every point: linear, unclamped RGB, shape (N, 3).

    Parameters
    ----------
    points, normals : (N, 3) arrays, float32 or float64
        Surface points (every coordinate within ±:data:`~explorer.core.validation.MAX_COORDINATE`) and
        normals (normalized here; zero normals give ambient only).
    material : Material
    lights : list of PointLight / DirectionalLight
    eye : (3,), optional
        Local viewer: v points from each point to ``eye``.
    view_direction : (3,), optional
        Viewer at infinity: the direction the camera looks; v = −view_direction/|view_direction|.
    model : {"phong", "blinn-phong"}, default: "phong"
    ambient : AmbientLight, default: white, intensity 1

    Everything is computed in float64 (float32 input is widened block by block), so float32
    input adds no rounding of its own, and moving the whole scene changes only the rounding of
    the differences L − p and E − p.

    Examples
    --------
    >>> import numpy as np, explorer as ex
    >>> rgb = ex.shade(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]),
    ...                ex.Material(color=(1, 1, 1), ka=0.1, kd=0.5, ks=0.4, shininess=10),
    ...                [ex.DirectionalLight(direction=(0, 0, -1))], view_direction=(0, 0, -1))
    >>> rgb.round(12).tolist()   # E_a + E_d + E_s = 0.1 + 0.5·1 + 0.4·1^10
    [[1.0, 1.0, 1.0]]
    """
    p = plan(material, lights, ambient=ambient, eye=eye, view_direction=view_direction, model=model)
    position = check_point_rows("points", points, max_abs=MAX_COORDINATE)
    normal = check_point_rows("normals", normals)
    if position.shape != normal.shape:
        raise ValueError("points and normals must have the same shape, "
                         f"got {position.shape} and {normal.shape}")
    return shade_blocks(p, position.shape[0], row_blocks(position, normal))


def shade_columns(p: ShadingPlan, position: Columns, normal: Columns) -> np.ndarray:
    """:func:`shade` on structure-of-arrays input (the renderer's hot path), following plan ``p``.

    ``position`` and ``normal`` are three float64 columns each; inputs are trusted (validated by
    the caller).  Returns (N, 3) linear RGB.
    """
    return shade_blocks(p, position[0].shape[0], column_blocks(position, normal))


def shade_columns_models(plans: Sequence[ShadingPlan], position: Columns,
                         normal: Columns, *, chunk: int | None = None) -> list[np.ndarray]:
    """:func:`shade_columns` for several plans of one scene (Phong and Blinn-Phong side by side).

    The plans may differ only in the model and the exponent h (e.g. Blinn's matched h'); every
    point's geometry — n, v, l, d, n·l, f_att and the diffuse terms — is computed once and shared,
    only the specular lobes are evaluated per plan.  Returns one (N, 3) array per plan.

    ``chunk``: points per block (default :data:`~explorer.core.vectors.CHUNK`; threads sharing the
    GIL want larger blocks).
    """
    plans = list(plans)
    first = plans[0]
    for q in plans[1:]:
        if not _same_geometry(first, q):
            raise ValueError("shade_columns_models: the plans must share lights, ambient light "
                             "and viewer; they may differ only in model and shininess")
        if q.material.with_(shininess=first.material.shininess) != first.material:
            raise ValueError("shade_columns_models: the plans' materials may differ only in shininess")
    n_pts = position[0].shape[0]
    return shade_blocks(plans, n_pts, column_blocks(position, normal, chunk),
                         CHUNK if chunk is None else chunk)


def _same_geometry(p: ShadingPlan, q: ShadingPlan) -> bool:
    """Plans whose light table differs only in the halfway mode (Phong vs Blinn-Phong)."""
    return (p.light_sources, p.ambient_light, p.viewer, p.eye, p.view_vector) == (
        q.light_sources, q.ambient_light, q.viewer, q.eye, q.view_vector) and all(
        (a.active, a.diffuse, a.specular, a.attenuation, a.scale)
        == (b.active, b.diffuse, b.specular, b.attenuation, b.scale)
        for a, b in zip(p.lights, q.lights, strict=True))
