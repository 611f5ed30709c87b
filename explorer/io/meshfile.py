"""Reading an untrusted mesh file safely: its header counts checked, then parsed in a child process.

VTK's readers trust their input: a PLY face that names vertex 2 000 000 000 crashes the process
(SIGSEGV), a header that declares 4 000 000 000 vertices aborts it, and a 111-byte legacy VTK file
that declares a 300³ grid costs seconds and gigabytes before anything can refuse it.  A file from
the web page or a scene therefore never meets VTK inside the caller:

1. :func:`check_header` reads at most :data:`HEADER_BYTES` of the file and refuses counts above
   the caps (:data:`MAX_MESH_POINTS`, :data:`MAX_MESH_TRIANGLES`, :data:`MAX_MESH_CELLS`) or
   larger than the file's size can hold (PLY, legacy VTK, binary STL, VTK XML) — nothing is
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

import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import warnings
from dataclasses import dataclass

import numpy as np

from ..core.limits import MAX_TRIANGLES

#: Largest mesh file accepted from the browser (the command line reads any size).
MAX_MESH_BYTES = 20 * 1024 * 1024
#: Most triangles a mesh may have (one number for every route: :mod:`explorer.core.limits`).
MAX_MESH_TRIANGLES = MAX_TRIANGLES
#: Most points a file may declare (a triangle soup of MAX_MESH_TRIANGLES has 3 per triangle).
MAX_MESH_POINTS = 3 * MAX_MESH_TRIANGLES
#: Most cells (volume cells, lines, vertices) a file may declare.
MAX_MESH_CELLS = 3 * MAX_MESH_TRIANGLES
#: Mesh file types accepted from the browser (all read by PyVista's data readers, no code involved).
MESH_EXTENSIONS = (".stl", ".ply", ".obj", ".vtk", ".vtp", ".vtu")
#: Address space of the child that parses a file (importing PyVista needs about 0.35 GiB).
MEMORY_LIMIT = 2 * 1024**3
#: Seconds the child may take before it is killed.
TIME_LIMIT = 30.0
#: How much of a file :func:`check_header` reads.
HEADER_BYTES = 64 * 1024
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


# --- header checks (in the caller, before anything is allocated) --------------------------------

def check_header(path: str, name: str | None = None) -> None:
    """Refuse a file whose header declares more than the caps or more than its size can hold.

    Reads at most :data:`HEADER_BYTES`; the format is chosen by the extension, as ``pv.read``
    chooses its reader (OBJ and unknown types have no counts to check).
    """
    name = path if name is None else name
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        head = fh.read(HEADER_BYTES)
    check = _HEADER_CHECKS.get(os.path.splitext(path)[1].lower())
    problem = check(head, size) if check is not None else None
    if problem:
        raise ValueError(f"mesh file {name!r} {problem}")


def _over(count: int, what: str, cap: int) -> str | None:
    """A refusal if ``count`` ``what`` is above ``cap`` or negative, else None.

    >>> _over(4_000_000_000, "vertices", MAX_MESH_POINTS)
    'declares 4000000000 vertices; the limit is 3000000'
    """
    if count < 0:
        return f"declares {count} {what}; a count cannot be negative"
    return f"declares {count} {what}; the limit is {cap}" if count > cap else None


def _too_small(need: int, size: int) -> str | None:
    if need > size:
        return (f"is {size} bytes, but its header declares content that needs at least {need} "
                "bytes (a damaged or forged header)")
    return None


def _whole(text: str) -> int | None:
    return int(text) if re.fullmatch(r"[+-]?\d{1,30}", text) else None


_PLY_TYPES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
              "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
              "double": 8, "float64": 8}
_PLY_CAPS = {"vertex": ("vertices", MAX_MESH_POINTS), "face": ("faces", MAX_MESH_TRIANGLES)}


def _ply_problem(head: bytes, size: int) -> str | None:
    """PLY: each ``element NAME N`` against its cap and the bytes its records need at least.

    >>> header = b"ply\\nformat ascii 1.0\\nelement vertex 8\\nproperty float x\\nend_header\\n"
    >>> print(len(header), _ply_problem(header + b"0\\n1\\n", len(header) + 4))  # 8 values, ≥ 2 bytes each
    66 is 70 bytes, but its header declares content that needs at least 82 bytes (a damaged or forged header)
    """
    end = head.find(b"end_header")
    if not head.startswith(b"ply") or end < 0:
        return f"is not a PLY file (no 'ply' … 'end_header' header in its first {HEADER_BYTES} bytes)"
    body = head.find(b"\n", end)
    need = len(head) if body < 0 else body + 1
    binary = b"binary_" in head[:end]
    elements: list[list] = []                          # [name, count, least bytes per record]
    for tokens in (line.split() for line in head[:end].decode("latin-1").splitlines()):
        if tokens[:1] == ["element"] and len(tokens) >= 3:
            count = _whole(tokens[2])
            if count is None:
                return f"has an element count that is not a whole number: {tokens[2][:20]!r}"
            elements.append([tokens[1], count, 0])
        elif tokens[:1] == ["property"] and elements:  # a list may be empty: its count only
            kind = tokens[2] if tokens[1:2] == ["list"] and len(tokens) > 2 else "".join(tokens[1:2])
            elements[-1][2] += _PLY_TYPES.get(kind, 1) if binary else 2
    for element, count, record in elements:
        what, cap = _PLY_CAPS.get(element, (f"{element!r} elements", MAX_MESH_POINTS))
        problem = _over(count, what, cap)
        if problem:
            return problem
        need += count * record
    return _too_small(need, size)


#: Legacy VTK keywords whose first number is a count: (what, cap, numbers per item in the file).
_VTK_COUNTS = {"POINTS": ("points", MAX_MESH_POINTS, 3), "POLYGONS": ("polygons", MAX_MESH_TRIANGLES, 0),
               "TRIANGLE_STRIPS": ("triangle strips", MAX_MESH_TRIANGLES, 0),
               "VERTICES": ("vertex cells", MAX_MESH_CELLS, 0), "LINES": ("lines", MAX_MESH_CELLS, 0),
               "CELLS": ("cells", MAX_MESH_CELLS, 0), "CELL_TYPES": ("cell types", MAX_MESH_CELLS, 1),
               "POINT_DATA": ("point data values", MAX_MESH_POINTS, 0),
               "CELL_DATA": ("cell data values", MAX_MESH_CELLS, 0),
               "X_COORDINATES": ("x coordinates", MAX_MESH_POINTS, 1),
               "Y_COORDINATES": ("y coordinates", MAX_MESH_POINTS, 1),
               "Z_COORDINATES": ("z coordinates", MAX_MESH_POINTS, 1)}
_VTK_TYPES = {"bit": 1, "char": 1, "unsigned_char": 1, "short": 2, "unsigned_short": 2, "int": 4,
              "unsigned_int": 4, "long": 4, "unsigned_long": 4, "vtktypeint64": 8, "vtktypeuint64": 8,
              "float": 4, "double": 8}


def _vtk_problem(head: bytes, size: int) -> str | None:
    """Legacy VTK: grid ``DIMENSIONS`` and every section count in the prefix, against the caps and
    the bytes they need at least (2 per number in ASCII, the type's size in binary).

    >>> _vtk_problem(b"# vtk DataFile Version 3.0\\nx\\nASCII\\nDATASET STRUCTURED_POINTS\\n"
    ...              b"DIMENSIONS 300 300 300\\n", 111)
    'declares a 300 × 300 × 300 grid (27000000 points); the limit is 3000000 points'
    """
    lines = head.decode("latin-1").splitlines()
    binary = len(lines) > 2 and lines[2].strip().upper() == "BINARY"
    need = 0
    for tokens in (line.split() for line in lines[3:]):
        keyword = tokens[0].upper() if tokens else ""
        numbers = [_whole(t) for t in tokens[1:]]
        if keyword == "DIMENSIONS" and len(numbers) == 3 and None not in numbers:
            problem = _grid_problem(numbers)  # type: ignore[arg-type]
        elif keyword in _VTK_COUNTS and numbers and numbers[0] is not None:
            what, cap, _ = _VTK_COUNTS[keyword]
            problem = _over(numbers[0], what, cap)
            need += _vtk_bytes(keyword, tokens, numbers, binary)
        else:
            continue
        if problem:
            return problem
    return _too_small(need, size)


def _vtk_bytes(keyword: str, tokens: list[str], numbers: list[int | None], binary: bool) -> int:
    """The least bytes a legacy VTK section needs: its numbers × (2 in ASCII, their size in binary).

    ``POINTS n float`` holds 3·n numbers of the named type, ``CELL_TYPES n`` n ints,
    ``POLYGONS n size`` (and the other cell sections) ``size`` ints; the data sections none here.
    """
    per_item = _VTK_COUNTS[keyword][2]
    if per_item:
        items, width = numbers[0] * per_item, _VTK_TYPES.get(tokens[2].lower(), 4) if len(tokens) > 2 else 4
    else:
        items, width = (numbers[1] or 0) if len(numbers) > 1 else 0, 4
    return max(items, 0) * (width if binary else 2)  # type: ignore[operator]


def _grid_problem(dims: list[int]) -> str | None:
    """A structured grid's ``DIMENSIONS nx ny nz`` against the point cap."""
    if min(dims) < 0:
        return f"declares grid dimensions {' × '.join(map(str, dims))}; they cannot be negative"
    count = math.prod(dims)
    if count > MAX_MESH_POINTS:
        return (f"declares a {' × '.join(map(str, dims))} grid ({count} points); the limit is "
                f"{MAX_MESH_POINTS} points")
    return None


def _stl_problem(head: bytes, size: int) -> str | None:
    """Binary STL: the triangle count after the 80-byte header must fit the cap and the file size
    (84 + 50 bytes per triangle).  Text (as VTK's reader decides: ≤ 5 % odd bytes) is ASCII STL.

    >>> _stl_problem(bytes(80) + (10).to_bytes(4, "little") + bytes(50), 134)
    'declares 10 triangles, which take 84 + 50 × 10 = 584 bytes, but the file has 134 bytes'
    """
    sample = np.frombuffer(head[:256], dtype=np.uint8)
    odd = np.count_nonzero(((sample < 32) & ~np.isin(sample, (9, 10, 13))) | (sample > 126))
    if sample.size and odd <= 0.05 * sample.size:
        return None
    if size < 84:
        return (f"is {size} bytes: neither ASCII STL text nor a binary STL (an 80-byte header and "
                "a 4-byte triangle count, then 50 bytes per triangle)")
    count = int.from_bytes(head[80:84], "little")
    problem = _over(count, "triangles", MAX_MESH_TRIANGLES)
    if problem:
        return problem
    if size != 84 + 50 * count:
        return (f"declares {count} triangles, which take 84 + 50 × {count} = {84 + 50 * count} "
                f"bytes, but the file has {size} bytes")
    return None


_XML_COUNTS = {"Points": ("points", MAX_MESH_POINTS), "Polys": ("polygons", MAX_MESH_TRIANGLES),
               "Strips": ("triangle strips", MAX_MESH_TRIANGLES), "Cells": ("cells", MAX_MESH_CELLS),
               "Verts": ("vertex cells", MAX_MESH_CELLS), "Lines": ("lines", MAX_MESH_CELLS)}


def _xml_problem(head: bytes, size: int) -> str | None:
    """VTK XML (VTP, VTU): the pieces' ``NumberOfPoints="N"`` etc. in the prefix against the caps."""
    totals = dict.fromkeys(_XML_COUNTS, 0)
    for kind, count in re.findall(rb'NumberOf(Points|Polys|Strips|Cells|Verts|Lines)\s*=\s*"(\d{1,30})"',
                                  head):
        totals[kind.decode()] += int(count)
    for kind, (what, cap) in _XML_COUNTS.items():
        problem = _over(totals[kind], what, cap)
        if problem:
            return problem
    return None


_HEADER_CHECKS = {".ply": _ply_problem, ".vtk": _vtk_problem, ".stl": _stl_problem,
                  ".vtp": _xml_problem, ".vtu": _xml_problem}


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
    except Exception as exc:   # noqa: BLE001 - PyVista raises many types for unreadable files
        report = "unreadable\t" + (str(exc).split("\n", 1)[0].strip().rstrip(".") or type(exc).__name__)
    with open(os.path.join(folder, _ERROR_FILE), "w", encoding="utf-8") as fh:
        fh.write(report[:2000])
    return 3


if __name__ == "__main__":
    sys.exit(_child(sys.argv[1:]))
