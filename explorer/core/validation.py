"""Checks shared by every public constructor and function.

Each check raises :class:`ValueError` naming the argument and what is allowed, so that bad input
from a scene file, the command line or the browser is refused at once and nothing is half-changed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

Vector3 = tuple[float, float, float]

#: Largest |coordinate| accepted for points, light positions and the eye.  Far beyond any scene,
#: and small enough that every difference, squared distance and c3·d² stays finite in float64
#: (2·10¹⁵⁰ squared, times 3 and times c3 <= 10⁶, is about 10³⁰⁷ < 1.8·10³⁰⁸).
MAX_COORDINATE = 1.0e150

#: Longest rendering of a refused value in a message (a megabyte of text is cut down to this).
MAX_SHOWN = 80


def shown(value: Any, limit: int = MAX_SHOWN) -> str:
    """``repr(value)``, shortened in the middle if longer than ``limit`` characters (for messages).

    >>> shown("x" * 1000)[:12], len(shown("x" * 1000))
    ("'xxxxxxxxxxx", 80)
    >>> shown(10 ** 400)
    'an integer of about 401 digits'
    """
    if isinstance(value, int) and value.bit_length() > 256:   # str() of 10**5000 itself refuses
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001 - a value whose repr fails is shown by its type
        text = f"<{type(value).__name__}>"
    if len(text) <= limit:
        return text
    half = (limit - 3) // 2
    return f"{text[:half]} … {text[half + 3 - limit:]}"



def check_real(name: str, value: Any, *, low: float | None = None, high: float | None = None,
               low_open: bool = False) -> float:
    """Return ``value`` as a finite float inside [low, high] (or (low, high] with ``low_open``).

    >>> check_real("ka", 0.5, low=0.0, high=1.0)
    0.5
    >>> check_real("ka", 1.5, low=0.0, high=1.0)
    Traceback (most recent call last):
    ...
    ValueError: ka must be a number in [0, 1], got 1.5
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a number{_range_text(low, high, low_open)}, "
                         f"got {shown(value)}")
    try:
        x = float(value)
    except OverflowError:                 # an int beyond float range (e.g. 10**400)
        raise ValueError(f"{name} must be a number{_range_text(low, high, low_open)}, "
                         "got an integer too large for a float") from None
    bad = not math.isfinite(x)
    if low is not None and (x < low or (low_open and x <= low)):
        bad = True
    if high is not None and x > high:
        bad = True
    if bad:
        raise ValueError(f"{name} must be a number{_range_text(low, high, low_open)}, got {shown(value)}")
    return x


def _range_text(low: float | None, high: float | None, low_open: bool) -> str:
    if low is None and high is None:
        return " (finite)"
    if high is None:
        return f" > {_fmt(low)} (finite)" if low_open else f" >= {_fmt(low)} (finite)"
    if low is None:
        return f" <= {_fmt(high)}"
    return f" in {'(' if low_open else '['}{_fmt(low)}, {_fmt(high)}]"


def _fmt(x: float | None) -> str:
    return f"{x:g}"


def check_vector(name: str, value: Any, *, nonzero: bool = False,
                 max_abs: float | None = None) -> Vector3:
    """Return ``value`` as a tuple of three finite floats; ``nonzero`` rejects the zero vector,
    ``max_abs`` bounds every component (positions use :data:`MAX_COORDINATE`).

    >>> check_vector("direction", (0, 0, -1), nonzero=True)
    (0.0, 0.0, -1.0)
    >>> check_vector("eye", (0, 0, 1e200), max_abs=MAX_COORDINATE)
    Traceback (most recent call last):
    ...
    ValueError: eye[2] must be a number in [-1e+150, 1e+150], got 1e+200
    """
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise ValueError(f"{name} must be three finite numbers (x, y, z), got {shown(value)}")
    if len(value) != 3:
        raise ValueError(f"{name} must be three finite numbers (x, y, z), got {len(value)} values")
    low = None if max_abs is None else -max_abs
    out = tuple(check_real(f"{name}[{i}]", v, low=low, high=max_abs) for i, v in enumerate(value))
    if nonzero and math.hypot(*out) == 0.0:
        raise ValueError(f"{name} must have non-zero length, got {shown(value)}")
    return out  # type: ignore[return-value]


def check_color(name: str, value: Any) -> Vector3:
    """Return ``value`` as an RGB triple with every channel in [0, 1].

    >>> check_color("color", (1, 0.5, 0))
    (1.0, 0.5, 0.0)
    """
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)) \
            or len(value) != 3:
        raise ValueError(f"{name} must be an RGB triple with channels in [0, 1], got {shown(value)}")
    return tuple(check_real(f"{name}[{i}]", v, low=0.0, high=1.0)  # type: ignore[return-value]
                 for i, v in enumerate(value))


def check_points(name: str, value: Any, *, max_abs: float | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array of shape (N, 3) with finite entries.

    >>> check_points("points", [[0, 0, float("nan")]])
    Traceback (most recent call last):
    ...
    ValueError: points must be finite (no NaN or inf)
    """
    return np.ascontiguousarray(check_point_rows(name, value, max_abs=max_abs), dtype=np.float64)


def check_point_rows(name: str, value: Any, *, max_abs: float | None = None) -> np.ndarray:
    """Validate an (N, 3) array of real, finite numbers (each |x| <= ``max_abs`` if given).

    Returns the array as given (no copy; float32 stays float32): :func:`explorer.core.integrated.shade`
    converts it to float64 one cache-sized block at a time.

    >>> check_point_rows("points", np.zeros((2, 3), dtype=np.float32)).dtype
    dtype('float32')
    >>> check_point_rows("points", [[0, 0, 1e200]], max_abs=MAX_COORDINATE)
    Traceback (most recent call last):
    ...
    ValueError: points must have coordinates in [-1e+150, 1e+150], got 1e+200
    """
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError) as exc:           # ragged nested lists
        raise ValueError(f"{name} must be an array of shape (N, 3) of real numbers ({exc})") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must be an array of shape (N, 3), got shape {arr.shape}")
    if arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.number) \
            or np.issubdtype(arr.dtype, np.complexfloating):
        raise ValueError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    if arr.size == 0:
        return arr
    if max_abs is None:
        # one pass without a temporary: the sum is finite exactly when every entry is (unless
        # it overflowed — then the exact test decides)
        with np.errstate(over="ignore", invalid="ignore"):
            total = arr.sum()
        if not np.isfinite(total) and not np.isfinite(arr).all():
            raise ValueError(f"{name} must be finite (no NaN or inf)")
        return arr
    lo, hi = float(arr.min()), float(arr.max())   # NaN shows in both, ±inf in one (and a
    # Python float compares without casting the bound to float32)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    if lo < -max_abs or hi > max_abs:
        worst = lo if -lo > hi else hi
        raise ValueError(f"{name} must have coordinates in [{-max_abs:g}, {max_abs:g}], got {worst:g}")
    return arr


def check_point_columns(name: str, value: Any, *, max_abs: float | None = None) -> np.ndarray:
    """Validate an (N, 3) array of real, finite numbers; return it as a (3, N) float64 array.

    The (3, N) layout gives three contiguous columns x, y, z (structure of arrays).
    """
    return np.ascontiguousarray(check_point_rows(name, value, max_abs=max_abs).T, dtype=np.float64)


def check_choice(name: str, value: Any, allowed: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``allowed``.

    >>> check_choice("model", "phong", ("phong", "blinn-phong"))
    'phong'
    """
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {shown(value)}")
    return value
