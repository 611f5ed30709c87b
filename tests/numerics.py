"""Helpers shared by the numerical tests (imported as ``numerics``: pytest puts tests/ on the path)."""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator

import numpy as np


@contextlib.contextmanager
def strict() -> Iterator[None]:
    """Every floating-point event raises, every warning is an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(all="raise"):
            yield
