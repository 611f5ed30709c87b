"""Reading an untrusted mesh file safely: its header counts checked, then parsed in a child process.

VTK's readers trust their input: a PLY face that names vertex 2 000 000 000 crashes the process
(SIGSEGV), a header that declares 4 000 000 000 vertices aborts it, and a 111-byte legacy VTK file
that declares a 300³ grid costs seconds and gigabytes before anything can refuse it.  A file from
the web page or a scene therefore never meets VTK inside the caller:

1. :func:`~explorer.io.meshheader.check_header` reads at most ``HEADER_BYTES`` of the file and
   refuses counts above the caps (``MAX_MESH_POINTS``, ``MAX_MESH_TRIANGLES``, ``MAX_MESH_CELLS``)
   or larger than the file's size can hold (PLY, legacy VTK, binary STL, VTK XML) — nothing is
   allocated from a count;
2. :func:`read` parses the file with ``pv.read`` in a short-lived child process
   (``python -m explorer.io.meshfile``, never a fork of a threaded server) under a memory limit
   (``RLIMIT_AS``) and a time limit; the child hands back plain arrays only — points, triangle
   ids, optional point normals — as ``.npy`` files in a private temporary folder, read with
   ``allow_pickle=False``.  A crash, the memory or time limit, or a reader error becomes one
   ``ValueError`` that names the file by the name the user knows; the folder is always removed.

The caps live here (not in the web layer) so that ``explorer render`` and the web page refuse
the same files.
"""

from __future__ import annotations

import errno
import math
import os
import signal
import subprocess
import sys
import tempfile
import warnings
from dataclasses import dataclass

import numpy as np

from .meshheader import (  # noqa: F401  (the caps are part of this module's interface)
    HEADER_BYTES,
    MAX_MESH_BYTES,
    MAX_MESH_CELLS,
    MAX_MESH_POINTS,
    MAX_MESH_TRIANGLES,
    MESH_EXTENSIONS,
    check_header,
)

#: Address space of the child that parses a file (its imports, numba and PyVista, need about 0.55 GiB).
MEMORY_LIMIT = 2 * 1024**3
#: Seconds the child may take before it is killed.
TIME_LIMIT = 30.0
#: Largest file the child may write (its arrays, its error output).
OUTPUT_LIMIT = 128 * 1024**2

ALLOWED = (f"allowed: STL, PLY, OBJ, VTK, VTP or VTU files with at most {MAX_MESH_TRIANGLES} "
           f"triangles and {MAX_MESH_POINTS} points")
_ERROR_FILE = "error.txt"
_STDERR_FILE = "stderr.txt"
_ARRAYS = ("points", "triangles", "normals")


@dataclass(frozen=True)
class MeshArrays:
    """What a mesh file holds, as plain arrays: ``points`` (N, 3) float64, ``triangles`` (T, 3)
    int64 ids into ``points``, ``normals`` (N, 3) float64 if the file carries point normals."""

    points: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray | None = None


def read(path: str, *, name: str | None = None, memory_limit: int | None = None,
         time_limit: float | None = None) -> MeshArrays:
    """The surface of the mesh file ``path`` as triangles, parsed in a child process.

    ``name`` is how messages call the file (default ``path``).  Raises ``ValueError`` if the file
    is missing, its header declares too much, it is unreadable, or the child crashes or exceeds
    ``memory_limit`` bytes (default :data:`MEMORY_LIMIT`) or ``time_limit`` seconds
    (default :data:`TIME_LIMIT`).
    """
    name = path if name is None else name
    if not os.path.isfile(path):
        raise ValueError(f"mesh file {name!r} does not exist (or is not a file)")
    check_header(path, name)
    memory = MEMORY_LIMIT if memory_limit is None else int(memory_limit)
    seconds = TIME_LIMIT if time_limit is None else float(time_limit)
    with tempfile.TemporaryDirectory(prefix="explorer-mesh-", ignore_cleanup_errors=True) as tmp:
        _run_child(path, name, tmp, memory, seconds)
        return _load_arrays(tmp, name)


# --- the child process --------------------------------------------------------------------------

def _run_child(path: str, name: str, folder: str, memory: int, seconds: float) -> None:
    """Run ``python -m explorer.io.meshfile`` on ``path``; raise the one ValueError for any failure."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "PYTHONPATH": os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)}
    command = [sys.executable, "-m", "explorer.io.meshfile", path, folder, str(memory), str(seconds)]
    try:
        with open(os.path.join(folder, _STDERR_FILE), "wb") as err:
            done = subprocess.run(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                  stderr=err, env=env, timeout=seconds, check=False)
    except subprocess.TimeoutExpired:   # run() has killed the child
        raise ValueError(f"mesh file {name!r} takes longer to read than the time limit of "
                         f"{seconds:g} s; {ALLOWED}") from None
    if done.returncode != 0:
        raise ValueError(_failure(done.returncode, folder, path, name, memory))


def _failure(code: int, folder: str, path: str, name: str, memory: int) -> str:
    """The message for a child that did not succeed: its own report, or how it died."""
    amount = f"{memory / 2**30:g} GiB" if memory % 2**30 == 0 else f"{memory / 2**20:.0f} MiB"
    limit = f"the memory limit is {amount}"
    report = _tail(os.path.join(folder, _ERROR_FILE))
    kind, _, reason = report.partition("\t")
    reason = reason.replace(path, name)
    if kind == "refused":
        return f"mesh file {name!r} {reason}"
    if kind == "unreadable":
        return f"cannot read mesh file {name!r}: {reason}; {ALLOWED}"
    stderr = _tail(os.path.join(folder, _STDERR_FILE))
    if kind == "memory" or "bad_alloc" in stderr or "Unable to allocate" in stderr:
        return f"mesh file {name!r} needs more memory to read than allowed ({limit}); {ALLOWED}"
    how = f"signal {signal.Signals(-code).name}" if code < 0 and -code in signal.valid_signals() \
        else f"exit status {code}"
    return (f"mesh file {name!r} crashed the file reader ({how}): the file is malformed (for example "
            f"a face naming a vertex the file does not have) or too large ({limit}); {ALLOWED}")


def _tail(path: str, limit: int = 8192) -> str:
    """The last ``limit`` bytes of a text file ("" if it does not exist)."""
    try:
        with open(path, "rb") as fh:
            fh.seek(max(0, os.fstat(fh.fileno()).st_size - limit))
            return fh.read().decode("utf-8", "replace").strip()
    except OSError:
        return ""


def _load_arrays(folder: str, name: str) -> MeshArrays:
    """The child's arrays, checked: shapes, types and ids in range (the child parsed a hostile file)."""
    loaded = {}
    for key in _ARRAYS:
        file = os.path.join(folder, f"{key}.npy")
        if os.path.exists(file):
            loaded[key] = np.load(file, allow_pickle=False)
    points, triangles, normals = (loaded.get(key) for key in _ARRAYS)
    ok = (points is not None and triangles is not None and points.dtype == np.float64
          and triangles.dtype == np.int64 and points.ndim == triangles.ndim == 2
          and points.shape[1] == triangles.shape[1] == 3
          and (triangles.size == 0 or 0 <= triangles.min() <= triangles.max() < len(points))
          and (normals is None or (normals.dtype == np.float64 and normals.shape == points.shape)))
    if not ok:
        raise ValueError(f"cannot read mesh file {name!r}: the reader gave inconsistent arrays; {ALLOWED}")
    return MeshArrays(points, triangles, normals)


class _Refused(Exception):
    """The child refuses the file (a cap); the message completes "mesh file 'x' …"."""


def _limit_self(memory: int, seconds: float) -> None:
    """In the child: cap its address space, CPU time (if the parent dies), files and core dumps."""
    import resource

    cpu = math.ceil(seconds) + 1
    for which, value in ((resource.RLIMIT_AS, memory), (resource.RLIMIT_CPU, cpu),
                         (resource.RLIMIT_FSIZE, OUTPUT_LIMIT), (resource.RLIMIT_CORE, 0)):
        hard = resource.getrlimit(which)[1]
        value = value if hard == resource.RLIM_INFINITY else min(value, hard)
        resource.setrlimit(which, (value, value))


def _parse(path: str) -> dict[str, np.ndarray]:
    """In the child: ``pv.read`` the file and reduce it to its surface's triangles (+ normals)."""
    import pyvista as pv

    with warnings.catch_warnings():
        # a VTK reader that fails says so in a UserWarning (with a dump of VTK's request)
        warnings.simplefilter("error", UserWarning)
        data = pv.read(path)
    if isinstance(data, pv.MultiBlock):
        data = data.combine()
    if data is None:
        raise _Refused("holds no data")
    if data.n_points > MAX_MESH_POINTS:
        raise _Refused(f"has {data.n_points} points; the limit is {MAX_MESH_POINTS}")
    if data.n_points and not np.isfinite(np.asarray(data.points)).all():
        raise _Refused("has NaN or infinite point coordinates")
    surface = data if isinstance(data, pv.PolyData) else data.extract_surface(algorithm="dataset_surface")
    triangles = np.zeros((0, 3), dtype=np.int64)
    if surface.GetNumberOfPolys() or surface.GetNumberOfStrips():
        triangles = np.asarray(surface.triangulate().faces, dtype=np.int64).reshape(-1, 4)[:, 1:]
    if len(triangles) > MAX_MESH_TRIANGLES:
        raise _Refused(f"has {len(triangles)} triangles; the limit is {MAX_MESH_TRIANGLES}")
    out = {"points": np.asarray(surface.points, dtype=np.float64).reshape(-1, 3),
           "triangles": np.ascontiguousarray(triangles)}
    normals = surface.point_data.get("Normals") if surface.n_points else None
    if normals is not None and np.shape(normals) == out["points"].shape:
        out["normals"] = np.asarray(normals, dtype=np.float64)
    return out


def _out_of_memory(exc: BaseException) -> bool:
    """Whether the address-space cap stopped a lazy import or a library's ``mmap`` (VTK's readers
    load as the file's type asks): ENOMEM, or the dynamic loader failing to map a library."""
    text = str(exc)
    return getattr(exc, "errno", None) == errno.ENOMEM or "failed to map segment" in text \
        or "Cannot allocate memory" in text


def _unreadable(exc: BaseException) -> str:
    return "unreadable\t" + (str(exc).split("\n", 1)[0].strip().rstrip(".") or type(exc).__name__)


def _child(argv: list[str]) -> int:
    """``python -m explorer.io.meshfile PATH FOLDER MEMORY SECONDS``: write the arrays or error.txt."""
    path, folder, memory, seconds = argv[0], argv[1], int(argv[2]), float(argv[3])
    _limit_self(memory, seconds)
    try:
        arrays = _parse(path)
        for key, value in arrays.items():
            np.save(os.path.join(folder, f"{key}.npy"), value, allow_pickle=False)
        return 0
    except MemoryError:
        report = "memory\t"
    except _Refused as exc:
        report = f"refused\t{exc}"
    except (OSError, ImportError) as exc:     # the limit met outside Python's allocator
        report = "memory\t" if _out_of_memory(exc) else _unreadable(exc)
    except Exception as exc:   # noqa: BLE001 - PyVista raises many types for unreadable files
        report = _unreadable(exc)
    with open(os.path.join(folder, _ERROR_FILE), "w", encoding="utf-8") as fh:
        fh.write(report[:2000])
    return 3


if __name__ == "__main__":
    sys.exit(_child(sys.argv[1:]))
