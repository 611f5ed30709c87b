"""The lecture's consistency rule as a slider lock.

"k_a + k_d + k_s = 1" (to avoid overflow) — "there's usually no need to be so strict; for HDR it
is enough to keep k_d + k_s constant".  :func:`balance` adjusts the other coefficients after one
slider moved, so the chosen rule holds.
"""

from __future__ import annotations

from typing import Literal

from .validation import check_choice, check_real

RULES: tuple[str, ...] = ("sum-to-one", "kd+ks-constant")
Coefficient = Literal["ka", "kd", "ks"]


def balance(ka: float, kd: float, ks: float, *,
            rule: Literal["sum-to-one", "kd+ks-constant"] = "sum-to-one",
            changed: Coefficient = "kd", total: float | None = None) -> tuple[float, float, float]:
    """Return (k_a, k_d, k_s) adjusted so that ``rule`` holds, keeping the ``changed`` one.

    - ``"sum-to-one"``: k_a + k_d + k_s = 1.  The two coefficients that did not change share
      1 − (changed) in the proportion they had (equally if both were 0).  If the changed one is
      already > 1 − (the others) it keeps its value and the others shrink to make room.
    - ``"kd+ks-constant"``: k_d + k_s = ``total`` (default 1 − k_a).  Moving k_d moves k_s the
      other way and vice versa; k_d or k_s is capped at ``total``; k_a is free.

    Examples
    --------
    >>> balance(0.2, 0.6, 0.6, rule="sum-to-one", changed="ka")
    (0.2, 0.4, 0.4)
    >>> balance(0.1, 0.7, 0.3, rule="kd+ks-constant", changed="kd", total=0.9)
    (0.1, 0.7, 0.2)
    """
    check_choice("rule", rule, RULES)
    check_choice("changed", changed, ("ka", "kd", "ks"))
    k = {"ka": check_real("ka", ka, low=0.0, high=1.0), "kd": check_real("kd", kd, low=0.0, high=1.0),
         "ks": check_real("ks", ks, low=0.0, high=1.0)}
    if rule == "sum-to-one":
        others = [name for name in ("ka", "kd", "ks") if name != changed]
        rest = 1.0 - k[changed]
        old = k[others[0]] + k[others[1]]
        for name in others:
            k[name] = rest * (k[name] / old if old > 0 else 0.5)
        # exact sum: give the rounding residue to the larger of the two
        big = max(others, key=lambda name: k[name])
        k[big] = max(0.0, 1.0 - k[changed] - k[others[0] if big == others[1] else others[1]])
    else:
        t = 1.0 - k["ka"] if total is None else check_real("total", total, low=0.0, high=2.0)
        if changed == "kd":
            k["kd"] = min(k["kd"], t, 1.0)
            k["ks"] = min(max(t - k["kd"], 0.0), 1.0)
        elif changed == "ks":
            k["ks"] = min(k["ks"], t, 1.0)
            k["kd"] = min(max(t - k["ks"], 0.0), 1.0)
    return round(k["ka"], 15), round(k["kd"], 15), round(k["ks"], 15)
