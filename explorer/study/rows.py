"""Reading the study's result rows: the shading modes' names, and where per-vertex stops being cheaper.

Shared by the report (:mod:`explorer.study.report`), its plots (:mod:`explorer.study.plots`) and the
live accuracy panel (:mod:`explorer.study.live`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

#: How the study names each shading frequency.
SHADING_NAMES = {"flat": "flat", "vertex": "per-vertex", "pixel": "per-pixel"}


def unique(values: Iterable[Any]) -> list[Any]:
    """``values`` without repeats, in their first order."""
    return list(dict.fromkeys(values))


def crossover(recs: Sequence[dict[str, Any]], surface: str = "sphere",
              measure: str = "frame") -> float | None:
    """Triangles above which per-vertex costs more than per-pixel, or None (never, in the range).

    Uses the paired ratio per-vertex/per-pixel (``frame_ratio`` or ``shade_ratio``) where the rows
    have it, else the ratio of the medians; the crossing of 1 is interpolated on log scales.

    >>> rows = [{"section": "frontier", "surface": "sphere", "shading": s, "triangles": t,
    ...          "frame_ms": 1.0, "frame_ratio": r} for s, t, r in
    ...         [("vertex", 1000, 0.5), ("pixel", 1000, 1.0), ("vertex", 100000, 2.0),
    ...          ("pixel", 100000, 1.0)]]
    >>> round(crossover(rows))
    10000
    """
    rows = [r for r in recs if r["section"] == "frontier" and r["surface"] == surface]
    logs = []
    for tri in sorted(unique(r["triangles"] for r in rows)):
        v = next((r for r in rows if r["triangles"] == tri and r["shading"] == "vertex"), None)
        p = next((r for r in rows if r["triangles"] == tri and r["shading"] == "pixel"), None)
        if v is None or p is None:
            continue
        ratio = v.get(f"{measure}_ratio")
        if ratio in (None, ""):
            ratio = v[f"{measure}_ms"] / p[f"{measure}_ms"]
        logs.append((tri, math.log(ratio)))
    for (t0, d0), (t1, d1) in zip(logs, logs[1:], strict=False):
        if d0 <= 0 < d1:
            a = d0 / (d0 - d1)
            return math.exp(math.log(t0) + a * (math.log(t1) - math.log(t0)))
    if logs and logs[0][1] > 0:
        return float(logs[0][0])
    return None
