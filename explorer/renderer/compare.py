"""How far is a frame from another (usually the analytic reference)?  Error statistics and image.

The error of a pixel is the mean over R, G, B of the absolute difference of the linear values,
|ΔE| = (|ΔR| + |ΔG| + |ΔB|)/3, in the units of the image (1 = full white); "levels" express the
same number in 8-bit steps (× 255).  Statistics are taken over the pixels both frames cover;
pixels covered by only one of them (the polygonal silhouette against the exact one) are counted
separately.

>>> import numpy as np
>>> e = error_image(np.ones((1, 2, 3)), np.zeros((1, 2, 3)), np.array([[True, False]]))
>>> e.tolist()
[[1.0, 0.0]]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .frame import Frame

#: 8-bit levels per unit of linear value.
LEVELS = 255.0


@dataclass(frozen=True, eq=False)
class ErrorStats:
    """Error statistics of ``frame`` against ``reference`` over the pixels both cover."""

    mean: float                  # mean |ΔE|, 0..1
    p99: float                   # 99th percentile of |ΔE|
    max: float                   # largest |ΔE|
    pixels: int                  # pixels covered by both
    only_frame: int              # pixels covered by the frame but not by the reference
    only_reference: int          # … by the reference but not by the frame
    error: np.ndarray            # (H, W) |ΔE| per pixel, 0 where not covered by both
    mask: np.ndarray             # (H, W) bool, covered by both

    @property
    def mean_levels(self) -> float:
        """Mean error in 8-bit levels."""
        return self.mean * LEVELS

    @property
    def p99_levels(self) -> float:
        """99th percentile in 8-bit levels."""
        return self.p99 * LEVELS

    @property
    def max_levels(self) -> float:
        """Largest error in 8-bit levels."""
        return self.max * LEVELS

    def summary(self) -> str:
        """One line for reports."""
        return (f"mean {self.mean:.5f} ({self.mean_levels:.2f} levels), p99 {self.p99:.4f} "
                f"({self.p99_levels:.1f}), max {self.max:.3f} ({self.max_levels:.0f}) over "
                f"{self.pixels} pixels; silhouette differs in {self.only_frame + self.only_reference}")


def error_image(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(H, W) mean over channels of |a − b|, 0 outside ``mask``."""
    e = np.abs(np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)).mean(axis=-1)
    return np.where(mask, e, 0.0)


def compare(frame: Frame, reference: Frame) -> ErrorStats:
    """Error statistics of ``frame`` against ``reference`` (same window size required)."""
    for name, f in (("frame", frame), ("reference", reference)):
        if not isinstance(f, Frame):
            raise ValueError(f"{name} must be an explorer Frame, got {type(f).__name__}")
    if frame.rgb.shape != reference.rgb.shape:
        raise ValueError(f"frames must have the same size, got {frame.window_size} and "
                         f"{reference.window_size}")
    both = frame.mask & reference.mask
    error = error_image(frame.rgb, reference.rgb, both)
    values = error[both]
    mean, p99, top = ((float(values.mean()), float(np.percentile(values, 99)), float(values.max()))
                      if values.size else (0.0, 0.0, 0.0))
    return ErrorStats(mean=mean, p99=p99, max=top, pixels=int(values.size),
                      only_frame=int((frame.mask & ~reference.mask).sum()),
                      only_reference=int((reference.mask & ~frame.mask).sum()),
                      error=error, mask=both)
