"""The lecture's consistency rule as a slider lock.

"k_a + k_d + k_s = 1" (to avoid overflow) — "there's usually no need to be so strict; for HDR it
is enough to keep k_d + k_s constant".  :func:`balance` adjusts the other coefficients after one
slider moved, so the chosen rule holds.
"""

from __future__ import annotations

import math
from typing import Literal

from .validation import check_choice, check_real

RULES: tuple[str, ...] = ("sum-to-one", "kd+ks-constant")
Coefficient = Literal["ka", "kd", "ks"]
NAMES: tuple[Coefficient, ...] = ("ka", "kd", "ks")


def balance(ka: float, kd: float, ks: float, *,
            rule: Literal["sum-to-one", "kd+ks-constant"] = "sum-to-one",
            changed: Coefficient = "kd", total: float | None = None) -> tuple[float, float, float]:
    """Return (k_a, k_d, k_s) adjusted so that ``rule`` holds, keeping the ``changed`` one.

    - ``"sum-to-one"``: k_a + k_d + k_s = 1.  The two coefficients that did not change share
      1 − (changed) in the proportion they had (equally if both were 0), growing or shrinking.
      ``total`` is ignored.
    - ``"kd+ks-constant"``: k_d + k_s = ``total`` (default 1 − k_a, at most 2); k_a is free.
      Moving k_d moves k_s the other way and vice versa.  The changed one keeps its value unless
      the other could not make up the total within [0, 1]: then it is clamped to
      [total − 1, min(total, 1)].  Moving k_a keeps k_d + k_s at ``total`` (rescaling both in
      proportion if they did not add up to it).

    Every coefficient returned is in [0, 1] and the sum holds exactly in floating point, added
    left to right: ``ka + kd + ks == 1.0`` or ``kd + ks == total``.  An adjusted coefficient
    absorbs the rounding (a few units in the last place).  Floating point cannot always do that
    with one free coefficient: no double x gives ``0.2 + x == 0.9`` (0.2 + 0.7 rounds below
    0.9, the next double above 0.7 rounds above it).  Then the changed coefficient moves by one
    or two units in the last place (0.2 → 0.20000000000000004) — invisible on a slider, and
    the rule holds exactly.

    Examples
    --------
    >>> balance(0.2, 0.6, 0.6, rule="sum-to-one", changed="ka")
    (0.2, 0.4, 0.4)
    >>> balance(0.1, 0.75, 0.3, rule="kd+ks-constant", changed="kd", total=1.0)
    (0.1, 0.75, 0.25)
    """
    check_choice("rule", rule, RULES)
    check_choice("changed", changed, NAMES)
    k = {"ka": check_real("ka", ka, low=0.0, high=1.0), "kd": check_real("kd", kd, low=0.0, high=1.0),
         "ks": check_real("ks", ks, low=0.0, high=1.0)}
    if rule == "sum-to-one":
        summed, target = NAMES, 1.0
        free = [name for name in NAMES if name != changed]
    else:
        summed = ("kd", "ks")
        target = 1.0 - k["ka"] if total is None else check_real("total", total, low=0.0, high=2.0)
        if changed == "ka":
            free = ["kd", "ks"]
        else:
            k[changed] = min(max(k[changed], target - 1.0), target, 1.0)
            free = ["ks" if changed == "kd" else "kd"]
    _share(k, free, target - math.fsum(k[name] for name in summed if name not in free))
    # the larger free coefficient absorbs the rounding; if no value of it makes the sum exact (a
    # rounding tie), the other one does — and as the last resort the changed one, by an ulp or two
    last_resort = [changed] if changed in summed else []
    for absorber in sorted(free, key=lambda name: -k[name]) + last_resort:
        if _make_exact(k, summed, absorber, target):
            break
    return k["ka"], k["kd"], k["ks"]


def _share(k: dict[str, float], free: list[str], rest: float) -> None:
    """Give ``rest`` to the ``free`` coefficients in the proportion they had (equally if all 0),
    none above 1 (a capped one passes its excess to the other)."""
    rest = min(max(rest, 0.0), float(len(free)))
    if len(free) == 1:
        k[free[0]] = rest
        return
    a, b = free
    old = k[a] + k[b]
    k[a] = rest * (k[a] / old) if old > 0 else rest / 2
    k[a] = min(max(k[a], rest - 1.0), 1.0)
    k[b] = rest - k[a]


def _make_exact(k: dict[str, float], summed: tuple[str, ...], free: str, target: float) -> bool:
    """Adjust ``k[free]`` by the rounding residue until the left-to-right sum is ``target``.

    Returns whether that worked (it may not: e.g. ``0.14… + x`` can jump over 0.9 as x moves by
    one unit in the last place; then the caller lets another coefficient absorb it).
    """
    def total() -> float:
        s = 0.0
        for name in summed:
            s += k[name]
        return s

    start = k[free]
    for _ in range(4):                 # the residue is a unit in the last place or two
        s = total()
        if s == target:
            return True
        k[free] = min(max(k[free] + (target - s), 0.0), 1.0)
    for _ in range(16):                # ... unless adding it rounds away: then step by ulps
        s = total()
        if s == target:
            return True
        k[free] = min(max(math.nextafter(k[free], math.inf if s < target else -math.inf), 0.0), 1.0)
    if total() == target:
        return True
    k[free] = start
    return False
