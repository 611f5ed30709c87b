"""Page controls that move others: the log slider of h, the mesh's default resolution, the lock.

:func:`couple` runs before :func:`explorer.web.session.state.scene_from_state`: it turns what the user
moved into the values of the controls that follow it (h from its log slider; the resolution
slider to the new mesh's default; under the consistency lock the other coefficients, via
:func:`explorer.core.balance`).  It changes nothing in place and keeps no state: the session passes its
lock in and keeps the one that comes back only if the whole change is accepted, so a refused
change leaves the lock exactly as it was.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from typing import Any, NamedTuple

from ...core.balance import balance
from ...core.limits import RESOLUTION_RANGES
from ...core.shading import matched_blinn_exponent
from ...renderer.meshes import DEFAULT_RESOLUTION
from .state import LOCKS, StateError, _choice, _is_number, _number


def round_sig(x: float, digits: int = 3) -> float:
    """``x`` rounded to ``digits`` significant digits.

    >>> round_sig(10 ** 1.5)
    31.6
    """
    return float(f"{x:.{digits}g}")


def h_to_slider(h: float) -> float:
    """Position of the log slider for exponent h: log10 h, clipped to the slider's 1…1000."""
    return round(math.log10(min(max(h, 1.0), 1000.0)), 3)


class Coupling(NamedTuple):
    """The page's values after the coupled controls moved, what they moved, the lock's new state."""

    values: dict[str, Any]
    updates: dict[str, Any]
    lock: str
    lock_total: float


def couple(values: Mapping[str, Any], modified: Collection[str], lock: str, lock_total: float) -> Coupling:
    """Controls that move others: the log slider of h, the mesh's default resolution, the lock.

    ``lock`` and ``lock_total`` (k_d + k_s held by "kd+ks-constant") are the session's; the new
    ones come back, to be kept only if the whole change is accepted.  Nothing is changed in place;
    a bad value raises :class:`StateError` naming the control.

    >>> c = couple({"lock": "sum-to-one", "ka": 0.2, "kd": 0.6, "ks": 0.6}, {"lock"}, "off", 1.0)
    >>> c.lock, c.values["kd"], c.updates["ks"]
    ('sum-to-one', 0.4, 0.4)
    >>> couple({"lock": "kd+ks-constant", "kd": "abc", "ks": 0.3}, {"lock", "kd"}, "off", 1.0)
    Traceback (most recent call last):
    ...
    explorer.web.session.state.StateError: k_d (diffuse coefficient) must be a number in [0, 1], got 'abc'
    """
    values, updates = dict(values), {}
    _couple_h(values, modified, updates)
    _couple_mesh(values, modified, updates)
    lock, lock_total = _couple_lock(values, modified, updates, lock, lock_total)
    updates["lock_total"] = round(lock_total, 4)
    return Coupling(values, updates, lock, lock_total)


def _couple_h(values: dict[str, Any], modified: Collection[str], updates: dict[str, Any]) -> None:
    """The log slider moved (and the exact field did not): h follows it, to 3 significant digits."""
    if "h_log" in modified and "h" not in modified:
        t = _number(values, "h_log", (0.0, 3.0))
        h = values.get("h")
        if not _is_number(h) or abs(h_to_slider(h) - t) > 1e-3:
            values["h"] = updates["h"] = round_sig(10.0 ** t)


def _couple_mesh(values: dict[str, Any], modified: Collection[str], updates: dict[str, Any]) -> None:
    """Another mesh picked (and no resolution with it): the slider goes to that mesh's default."""
    name = values.get("mesh_name")
    if "mesh_name" in modified and "mesh_resolution" not in modified and isinstance(name, str) \
            and name in RESOLUTION_RANGES:
        values["mesh_resolution"] = updates["mesh_resolution"] = DEFAULT_RESOLUTION[name]


def _couple_lock(values: dict[str, Any], modified: Collection[str], updates: dict[str, Any],
                 old: str, total: float) -> tuple[str, float]:
    """The consistency lock: turning it on or moving one of k_a, k_d, k_s moves the others."""
    lock = _choice(values, "lock", LOCKS)
    changed = [k for k in ("ka", "kd", "ks") if k in modified]
    if lock != old:
        if lock == "kd+ks-constant":
            total = _number(values, "kd") + _number(values, "ks")
        changed = changed or (["ka"] if lock == "sum-to-one" else [])
    if lock != "off" and len(changed) == 1:
        ka, kd, ks = (_number(values, k) for k in ("ka", "kd", "ks"))
        try:
            balanced = balance(ka, kd, ks, rule=lock, changed=changed[0],
                               total=total if lock == "kd+ks-constant" else None)
        except ValueError as exc:
            raise StateError(str(exc)) from exc
        for key, value in zip(("ka", "kd", "ks"), balanced, strict=True):
            if key != changed[0]:           # unrounded: the rule holds exactly (the page
                values[key] = updates[key] = value   # shows two decimals anyway)
    return lock, total



def blinn_factor_text(h: float) -> str:
    """The fitted Blinn exponent and its factor, next to the rule of thumb."""
    if h <= 0:
        return "h = 0: no highlight lobe to match"
    hb = matched_blinn_exponent(h)
    return f"matched h′ = {hb:.4g} = {hb / h:.2f} × h (rule of thumb: 2–4 ×)"
