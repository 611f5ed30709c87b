"""Per-pixel work split into bands, one per core, and each band into cache-sized blocks.

Covered pixels are numbered top row first, so a contiguous range of them is a horizontal band
of the image.  The per-pixel stages — reconstruction and shading — treat every pixel on its
own, so each band can be computed by its own thread into its own rows of preallocated arrays:
numpy releases the GIL inside its loops, and on k cores k bands run at once.

Within a band the work goes block by block: a block's temporaries stay in the cache and are
reused by the allocator instead of being mapped afresh (on a virtual machine a page fault per
fresh 4 KiB page costs more than the arithmetic on it).  With several threads the blocks are
larger (:data:`BAND_BLOCK`): per numpy call a thread holds the GIL for about a microsecond, and
with short calls the threads spend their time waiting for each other.

>>> seen = []
>>> with Bands(workers=2) as bands:
...     bands(5, seen.append, block=2, min_band=2)
>>> sorted((s.start, s.stop) for s in seen)
[(0, 2), (2, 4), (4, 5)]
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor

from ..core import vectors

#: Fewer pixels than this per band are done on one thread: handing work over costs ~0.1 ms.
MIN_BAND = 16384

#: Items per block when several threads share the work: each numpy call then computes long
#: enough (a few hundred µs) that the threads seldom wait for the GIL.  (One thread alone is
#: fastest with :data:`explorer.core.vectors.CHUNK`-sized blocks, which stay in its L2 cache.)
BAND_BLOCK = 32768

#: At most this many threads by default (beyond it, memory bandwidth, not cores, limits).
MAX_WORKERS = 8


def available_cores() -> int:
    """The number of CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:                     # not on Linux
        return os.cpu_count() or 1


def band_slices(n: int, parts: int) -> list[slice]:
    """``parts`` contiguous slices of nearly equal length covering ``range(n)``.

    >>> band_slices(10, 3)
    [slice(0, 3, None), slice(3, 6, None), slice(6, 10, None)]
    """
    edges = [n * i // parts for i in range(parts + 1)]
    return [slice(edges[i], edges[i + 1]) for i in range(parts)]


class Bands:
    """Runs ``job(block)`` over blocks covering ``range(n)``, one band of blocks per thread.

    ``workers``: threads to use (default: the available cores, at most :data:`MAX_WORKERS`);
    1 runs everything on the calling thread.  The caller's thread works on the first band.
    """

    def __init__(self, workers: int | None = None) -> None:
        if workers is None:
            workers = min(available_cores(), MAX_WORKERS)
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be a whole number >= 1, got {workers!r}")
        self.workers = workers
        self._pool: ThreadPoolExecutor | None = None
        self._lock = threading.Lock()

    def __call__(self, n: int, job: Callable[[slice], object], *, block: int | None = None,
                 min_band: int = MIN_BAND) -> None:
        """``job(s)`` for consecutive slices ``s`` of at most ``block`` items covering ``range(n)``.

        Every job has finished when this returns; if any raised, the first error is raised
        (after all bands have stopped, so no thread still writes into the outputs).
        """
        parts = max(1, min(self.workers, n // max(min_band, 1)))
        bands = band_slices(n, parts)
        if block is None:
            block = vectors.CHUNK if parts == 1 else BAND_BLOCK
        if parts == 1:
            _run_band(bands[0], job, block)
            return
        pool = self._executor()
        futures: list[Future[None]] = [pool.submit(_run_band, b, job, block) for b in bands[1:]]
        error: BaseException | None = None
        try:
            _run_band(bands[0], job, block)
        except BaseException as e:             # noqa: BLE001 — re-raised below, after the others
            error = e
        for f in futures:
            try:
                f.result()
            except BaseException as e:         # noqa: BLE001
                error = error or e
        if error is not None:
            raise error

    def _executor(self) -> ThreadPoolExecutor:
        with self._lock:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=self.workers - 1,
                                                thread_name_prefix="explorer-band")
            return self._pool

    def close(self) -> None:
        """Stop the threads (a later call starts them again)."""
        with self._lock:
            pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True)

    def __enter__(self) -> Bands:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _run_band(band: slice, job: Callable[[slice], object], block: int) -> None:
    for start in range(band.start, band.stop, block):
        job(slice(start, min(start + block, band.stop)))


def serial(n: int, job: Callable[[slice], object], *, block: int | None = None,
           min_band: int = MIN_BAND) -> None:
    """Like a one-thread :class:`Bands`, without a thread pool."""
    _run_band(slice(0, n), job, vectors.CHUNK if block is None else block)
