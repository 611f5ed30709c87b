"""Timing repeated frames honestly: the median of several frames, with the fastest and slowest.

One frame is never enough on a shared machine — another process can steal a core for tens of
milliseconds.  The median of ``repeats`` frames is the figure we report; min and max show the
spread.  Times are kept in seconds and written in milliseconds.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class Timing:
    """Median, min and max of repeated measurements, in seconds.

    >>> t = Timing.of([0.012, 0.010, 0.030])
    >>> t.median, t.min, t.max, t.n
    (0.012, 0.01, 0.03, 3)
    >>> Timing.of([0.012, 0.010, 0.030]).as_columns("frame")["frame_ms"]
    12.0
    """

    median: float
    min: float
    max: float
    n: int

    @classmethod
    def of(cls, samples: Iterable[float]) -> Timing:
        values = [float(s) for s in samples]
        if not values:
            raise ValueError("a timing needs at least one measurement, got none")
        return cls(median=statistics.median(values), min=min(values), max=max(values), n=len(values))

    def as_columns(self, name: str) -> dict[str, float]:
        """``{name_ms, name_ms_min, name_ms_max}`` in milliseconds, for a table row."""
        return {f"{name}_ms": round(1e3 * self.median, 4), f"{name}_ms_min": round(1e3 * self.min, 4),
                f"{name}_ms_max": round(1e3 * self.max, 4)}
