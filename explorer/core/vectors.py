"""Small vector helpers on (..., 3) arrays and on structure-of-arrays columns.

Hot paths keep x, y and z in separate contiguous float64 columns ("structure of arrays"): a
component-wise ``ax*bx + ay*by + az*bz`` is several times faster in numpy than ``(a * b).sum(-1)``
on an (N, 3) array.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

Columns = tuple[np.ndarray, np.ndarray, np.ndarray]
Block = tuple[slice, Columns, Columns]   #: which rows, their positions and normals as columns

#: Points per block: the temporaries of one block stay in the CPU's cache, which makes numpy's
#: memory-bound element-wise arithmetic much faster than whole-array passes (8192 float64 =
#: 64 KiB per temporary, below glibc's mmap threshold, so reused without page faults).
CHUNK = 8192

#: Squared lengths outside (TINY2, HUGE2) are recomputed after rescaling, so that normalizing
#: neither underflows a short vector to zero nor overflows a long one to inf.
TINY2 = 1.0e-290
HUGE2 = 1.0e290
#: The same bounds on |a| (for the lengths after the square root).
TINY, HUGE = TINY2 ** 0.5, HUGE2 ** 0.5
#: The smallest positive float64 (subnormal): divisor for zero-length rows.
SMALLEST = float(np.finfo(np.float64).smallest_subnormal)


def normalize(a: np.ndarray) -> np.ndarray:
    """a/|a| over the last axis; the zero vector stays zero (it has no direction).

    >>> normalize(np.array([[3.0, 0.0, 4.0], [0.0, 0.0, 0.0]])).tolist()
    [[0.6, 0.0, 0.8], [0.0, 0.0, 0.0]]
    >>> normalize(np.array([0.0, 3.0, 4.0])).tolist()
    [0.0, 0.6, 0.8]
    """
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 1:
        return normalize(a[np.newaxis])[0]
    cols = normalize_columns((a[..., 0], a[..., 1], a[..., 2]))[0]
    return np.stack(cols, axis=-1)


def unit_vector(a: tuple[float, float, float] | np.ndarray) -> tuple[float, float, float]:
    """a/|a| for one non-zero vector of any finite size, as a tuple of floats (no -0.0).

    Rescaled by its largest component first, so |a|² can neither overflow nor vanish.

    >>> unit_vector((0.0, 0.0, -1e-300))
    (0.0, 0.0, -1.0)
    """
    d = np.asarray(a, dtype=np.float64)
    with np.errstate(under="ignore"):                  # tiny components may vanish: harmless
        d = d / np.max(np.abs(d))                      # largest component ±1
        d = d / np.sqrt(d @ d) + 0.0                   # + 0.0 turns -0.0 into 0.0
    return (float(d[0]), float(d[1]), float(d[2]))


def dot_columns(a: Columns, b: Columns | tuple[float, float, float]) -> np.ndarray:
    """ax·bx + ay·by + az·bz for columns (or a column triple with a constant vector)."""
    out = a[0] * b[0]
    out += a[1] * b[1]
    out += a[2] * b[2]
    return out


def squared_length_columns(a: Columns) -> np.ndarray:
    """|a|² = ax² + ay² + az² per row (may under- or overflow: see :func:`length_columns`)."""
    x, y, z = a
    len2 = x * x
    len2 += y * y
    len2 += z * z
    return len2


def length_columns(a: Columns) -> np.ndarray:
    """|a| per row for any finite components: rows whose square would under- or overflow
    (|a| < 1e-145 or > 1e145) are rescaled by their largest component first.

    >>> length_columns((np.array([3e-200, 0.0]), np.array([4e-200, 0.0]), np.zeros(2))).tolist()
    [5e-200, 0.0]
    """
    with np.errstate(over="ignore", under="ignore"):       # such rows are redone below
        len2 = squared_length_columns(a)
    extreme = not (len2.min(initial=np.inf) > TINY2 and len2.max(initial=0.0) < HUGE2)
    length = np.sqrt(len2, out=len2)
    if extreme:
        length = _careful_length(*a, length)
    return length


def normalize_columns(a: Columns) -> tuple[Columns, np.ndarray]:
    """Return (a/|a|, |a|) per row; rows of zero length give the zero vector and length 0.

    Works for any finite components: rows whose squared length would under- or overflow
    (|a| < 1e-145 or > 1e145) are rescaled by their largest component first.
    """
    length = length_columns(a)
    # |a| = 0 only where x = y = z = 0, and 0/SMALLEST keeps the zero vector; every other length
    # (even a subnormal one) is >= SMALLEST and divides as usual
    safe = np.maximum(length, SMALLEST)
    x, y, z = a
    unit = (x / safe, y / safe, z / safe)
    if length.min(initial=np.inf) < NORMAL_MIN:
        _renormalize_subnormal(a, length, unit)
    return unit, length


#: The smallest positive normal float64: below it a length keeps fewer than 52 bits.
NORMAL_MIN = float(np.finfo(np.float64).tiny)


def _renormalize_subnormal(a: Columns, length: np.ndarray, unit: Columns) -> None:
    """Rows of ``unit`` whose |a| is subnormal, redone from the rescaled components.

    A subnormal |a| is rounded to a multiple of 2⁻¹⁰⁷⁴, so a/|a| can be far from unit length:
    a = (0, 5e-324, 5e-324) has |a| = 5e-324 after rounding, and a/|a| = (0, 1, 1) — longer
    than 1, so n·l could exceed 1.  Divided by its largest component, a becomes s with
    max |s_i| = 1, whose length is a normal number in [1, √3], and s/|s| is a unit vector again.
    """
    rows = np.flatnonzero((length > 0) & (length < NORMAL_MIN))
    _, scaled, s_len = _by_largest(*(c[rows] for c in a))
    for u, c in zip(unit, scaled, strict=True):
        u[rows] = c / s_len


def _careful_length(x: np.ndarray, y: np.ndarray, z: np.ndarray, length: np.ndarray) -> np.ndarray:
    """|a| for rows whose squared length under- or overflowed: rescale by max |component|."""
    extreme = ~((length > TINY) & (length < HUGE))
    big, _, s_len = _by_largest(x, y, z)
    return np.where(extreme, big * s_len, length)


def _by_largest(x: np.ndarray, y: np.ndarray,
                z: np.ndarray) -> tuple[np.ndarray, Columns, np.ndarray]:
    """(m, s, |s|) per row with m = max |component| and s = a/m (a zero row keeps s = 0): the
    largest component of s is ±1, so |s|² neither overflows nor loses the small ones' digits."""
    big = np.maximum(np.maximum(np.abs(x), np.abs(y)), np.abs(z))
    safe = np.where(big > 0, big, 1.0)
    sx, sy, sz = x / safe, y / safe, z / safe          # largest component ±1: no overflow
    with np.errstate(under="ignore"):                  # a tiny component's square may vanish
        return big, (sx, sy, sz), np.sqrt(sx * sx + sy * sy + sz * sz)


def blocks(n_rows: int, chunk: int | None = None) -> list[slice]:
    """Consecutive slices of at most ``chunk`` (default :data:`CHUNK`) rows covering ``range(n_rows)``."""
    chunk = CHUNK if chunk is None else chunk
    return [slice(start, min(start + chunk, n_rows)) for start in range(0, n_rows, chunk)]


def column_blocks(position: Columns, normal: Columns, chunk: int | None = None) -> Iterator[Block]:
    """Blocks of at most ``chunk`` rows of columns (views, no copy)."""
    for block in blocks(position[0].shape[0], chunk):
        yield block, (position[0][block], position[1][block], position[2][block]), \
            (normal[0][block], normal[1][block], normal[2][block])


def row_blocks(points: np.ndarray, normals: np.ndarray) -> Iterator[Block]:
    """(N, 3) rows → blocks of three contiguous float64 columns x, y, z (structure of arrays).

    Each block is transposed (and widened from float32) into the same small buffer while it is
    in cache, instead of copying the whole (N, 3) arrays first.  A block is valid until the
    next one is produced.
    """
    n_rows = points.shape[0]
    buffer = np.empty((2, 3, min(CHUNK, n_rows)))
    for block in blocks(n_rows):
        k = block.stop - block.start
        position, normal = buffer[0, :, :k], buffer[1, :, :k]
        np.copyto(position, points[block].T)
        np.copyto(normal, normals[block].T)
        yield block, (position[0], position[1], position[2]), (normal[0], normal[1], normal[2])
