"""Small vector helpers on (..., 3) arrays and on structure-of-arrays columns.

Hot paths keep x, y and z in separate contiguous float64 columns ("structure of arrays"): a
component-wise ``ax*bx + ay*by + az*bz`` is several times faster in numpy than ``(a * b).sum(-1)``
on an (N, 3) array.
"""

from __future__ import annotations

import numpy as np

Columns = tuple[np.ndarray, np.ndarray, np.ndarray]

#: Squared lengths outside (TINY2, HUGE2) are recomputed after rescaling, so that normalizing
#: neither underflows a short vector to zero nor overflows a long one to inf.
TINY2 = 1.0e-290
HUGE2 = 1.0e290


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a·b over the last axis of (..., 3) arrays.

    >>> dot(np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0]))
    np.float64(32.0)
    """
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def normalize(a: np.ndarray) -> np.ndarray:
    """a/|a| over the last axis; the zero vector stays zero (it has no direction).

    >>> normalize(np.array([[3.0, 0.0, 4.0], [0.0, 0.0, 0.0]])).tolist()
    [[0.6, 0.0, 0.8], [0.0, 0.0, 0.0]]
    """
    a = np.asarray(a, dtype=np.float64)
    cols = normalize_columns((a[..., 0], a[..., 1], a[..., 2]))[0]
    return np.stack(cols, axis=-1)


def to_columns(a: np.ndarray) -> Columns:
    """(N, 3) array → three contiguous float64 columns."""
    t = np.ascontiguousarray(np.asarray(a, dtype=np.float64).T)
    return t[0], t[1], t[2]


def dot_columns(a: Columns, b: Columns | tuple[float, float, float]) -> np.ndarray:
    """ax·bx + ay·by + az·bz for columns (or a column triple with a constant vector)."""
    out = a[0] * b[0]
    out += a[1] * b[1]
    out += a[2] * b[2]
    return out


def normalize_columns(a: Columns, *, unit: bool = True) -> tuple[Columns, np.ndarray]:
    """Return (a/|a|, |a|) per row; rows of zero length give the zero vector and length 0.

    The squared length is formed directly; the rare rows whose square would under- or overflow
    (|a| < 1e-145 or > 1e145) are rescaled by their largest component first.  With
    ``unit=False`` only the length is computed (the first item is ``a`` itself).
    """
    x, y, z = a
    len2 = x * x
    len2 += y * y
    len2 += z * z
    length = np.sqrt(len2)
    if not (len2.min(initial=np.inf) > TINY2 and len2.max(initial=0.0) < HUGE2):
        length = _careful_length(x, y, z, len2, length)
    if not unit:
        return a, length
    safe = length + (length == 0)       # x = y = z = 0 there, so 0/1 keeps the zero vector
    return (x / safe, y / safe, z / safe), length


def _careful_length(x: np.ndarray, y: np.ndarray, z: np.ndarray, len2: np.ndarray,
                    length: np.ndarray) -> np.ndarray:
    """|a| for rows whose squared length under- or overflowed: rescale by max |component|."""
    extreme = ~((len2 > TINY2) & (len2 < HUGE2))
    big = np.maximum(np.maximum(np.abs(x), np.abs(y)), np.abs(z))
    safe = np.where(big > 0, big, 1.0)
    sx, sy, sz = x / safe, y / safe, z / safe
    return np.where(extreme, big * np.sqrt(sx * sx + sy * sy + sz * sz), length)
