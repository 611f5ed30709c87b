"""A mesh file's header counts, checked before anything is allocated from them.

:func:`check_header` reads at most :data:`HEADER_BYTES` of a file and refuses one whose header
declares more points, triangles or cells than the caps allow, or more than the file's size can
hold: PLY (ASCII and binary), legacy VTK, binary STL and VTK XML.  OBJ has no counts to check.
:mod:`explorer.io.meshfile` runs it before it hands the file to a child process to parse.
"""

from __future__ import annotations

import math
import os
import re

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
#: How much of a file :func:`check_header` reads.
HEADER_BYTES = 64 * 1024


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
