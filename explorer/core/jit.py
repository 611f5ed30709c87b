"""numba's compiler as the package uses it: cached where it can be, never fast-math.

The core's scalar formulas (:mod:`explorer.core.pointwise`), the evaluator's loop over points
(:mod:`explorer.core.evaluate`) and the renderer's per-pixel loops
(:mod:`explorer.renderer.kernels`) are compiled with :func:`njit`.  No ``fastmath``: the
compiled arithmetic is IEEE arithmetic in the order written, with no fused multiply-add and no
reassociation, so a formula gives the same bits wherever it is called from.

numba's cache is keyed on the source file of the cached function alone: a cached function that
calls compiled functions of *other* modules keeps their old code when those change.  So the
formulas and every cached loop that calls them share one module (:mod:`explorer.core.pointwise`);
the models' cosines are called through a function pointer (their first-class function type), and
code elsewhere that calls the formulas is compiled with ``cache=False``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from numba import njit as _numba_njit
from numba import vectorize as _numba_vectorize


def njit(*signature: Any, cache: bool = True, **options: Any) -> Callable[[Callable[..., Any]], Any]:
    """numba's ``njit(*signature, cache=cache, **options)``; where numba finds no writable place
    for its cache (a read-only install and no writable home directory), the function is compiled
    anew in each process instead of failing on import."""
    def compile_(fn: Callable[..., Any]) -> Any:
        try:
            return _numba_njit(*signature, cache=cache, **options)(fn)
        except RuntimeError:                   # "cannot cache function …: no locator available"
            return _numba_njit(*signature, **options)(fn)
    return compile_


def vectorize(signatures: list[str]) -> Callable[[Callable[..., Any]], Any]:
    """``numba.vectorize(signatures, cache=True)``: a numpy ufunc from a scalar function (with the
    same fallback as :func:`njit`).  Only float64 loops are given, so numpy widens float32 input."""
    def compile_(fn: Callable[..., Any]) -> Any:
        try:
            return _numba_vectorize(signatures, cache=True)(fn)
        except RuntimeError:
            return _numba_vectorize(signatures)(fn)
    return compile_
