"""Meshes for the renderer: built-ins by name, files, or any PyVista mesh → a clean triangle mesh.

:func:`build_mesh` returns a :class:`pyvista.PolyData` that holds **only triangles** and carries
unit point normals in a ``Normals`` point array:

- a mesh that already carries ``Normals`` point data is shaded with them;
- otherwise PyVista computes them (``compute_normals``), splitting vertices at edges sharper
  than :data:`FEATURE_ANGLE` so that a cube is flat-faced while a sphere stays smooth;
- polygons and strips are triangulated; points and lines are ignored (they have no surface);
- an empty mesh, a mesh without any surface, or points that are NaN/inf raise ``ValueError``.

Built-in meshes (``MeshSpec(name, resolution)``), all centred at the origin:

========== ============================================== ==================
name       resolution means                               default
========== ============================================== ==================
sphere     θ = φ resolution of a UV sphere, radius 1      64  (~8k triangles)
icosphere  subdivisions of an icosahedron, radius 1        3  (1280)
torus      segments around the ring (R = 1, r = 0.35)     64  (4096)
plane      cells along each side of a 4 × 4 plane, z = 0   2  (8)
cube       (ignored) side 1.5                              —
cylinder   facets around a capped cylinder                32
airplane, nut, ant, hills   PyVista's bundled examples, scaled to fit the unit sphere
========== ============================================== ==================

The sphere and the torus carry their exact normals (the analytic reference of
:mod:`explorer.renderer.reference` uses the same surfaces).  Nothing here downloads anything.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ..core.scene import BUILTIN_MESHES, MeshSpec

#: Dihedral angle (degrees) above which compute_normals splits a vertex: cube edges (90°) are
#: sharp, a 32-facet cylinder's side (11.25°) and a UV sphere's stay smooth.
FEATURE_ANGLE = 30.0

#: Geometry of the analytic built-ins (shared with :mod:`explorer.renderer.reference`).
SPHERE_RADIUS = 1.0
TORUS_RING_RADIUS = 1.0      # R: centre of the tube to the axis
TORUS_TUBE_RADIUS = 0.35     # r: radius of the tube
PLANE_SIZE = 4.0
CUBE_SIZE = 1.5

DEFAULT_RESOLUTION = {"sphere": 64, "icosphere": 3, "torus": 64, "plane": 2, "cylinder": 32}
MAX_ICOSPHERE_SUBDIVISIONS = 7       # 20·4^7 = 327 680 triangles

#: PyVista's example meshes that ship inside the wheel (no download), by our name.
EXAMPLE_LOADERS = {"airplane": "load_airplane", "nut": "load_nut", "ant": "load_ant",
                   "hills": "load_random_hills"}


def build_mesh(mesh: Any) -> Any:
    """A triangle-only ``pyvista.PolyData`` with unit ``Normals`` point data, ready to render.

    ``mesh`` is a :class:`~explorer.core.scene.MeshSpec` (built-in name or file path), a built-in
    name, or any PyVista dataset.  Built-ins and files are cached (treat the result as
    read-only); a PyVista mesh is never modified (a new mesh is returned).

    >>> m = build_mesh(MeshSpec("cube"))
    >>> m.n_cells, bool(m.is_all_triangles), "Normals" in m.point_data
    (12, True, True)
    """
    if isinstance(mesh, str):
        mesh = MeshSpec(mesh)
    if isinstance(mesh, MeshSpec):
        return _build_spec(mesh)
    return prepare(mesh, what="mesh")


@functools.lru_cache(maxsize=16)
def _build_spec(spec: MeshSpec) -> Any:
    if spec.path is not None:
        return prepare(read_mesh_file(spec.path), what=f"mesh file {spec.path!r}")
    return prepare(builtin(spec.name, spec.resolution), what=f"built-in mesh {spec.name!r}")


def builtin(name: str, resolution: int | None = None) -> Any:
    """The built-in mesh ``name`` as PyVista made it (see the table in the module docstring)."""
    import pyvista as pv

    if name not in BUILTIN_MESHES:
        raise ValueError(f"unknown mesh {name!r}; built-in meshes are {', '.join(BUILTIN_MESHES)}")
    res = resolution if resolution is not None else DEFAULT_RESOLUTION.get(name)
    if name == "sphere":
        res = max(res, 3)
        return _with_normals(pv.Sphere(radius=SPHERE_RADIUS, theta_resolution=res,
                                       phi_resolution=res), sphere_normals)
    if name == "icosphere":
        if res > MAX_ICOSPHERE_SUBDIVISIONS:
            raise ValueError(f"icosphere resolution (subdivisions) must be at most "
                             f"{MAX_ICOSPHERE_SUBDIVISIONS}, got {res}")
        return _with_normals(pv.Icosphere(radius=SPHERE_RADIUS, nsub=res), sphere_normals)
    if name == "torus":
        res = max(res, 3)
        torus = pv.ParametricTorus(ringradius=TORUS_RING_RADIUS, crosssectionradius=TORUS_TUBE_RADIUS,
                                   u_res=res, v_res=max(3, res // 2), w_res=0)
        return _with_normals(torus, torus_normals)
    if name == "plane":
        return _without_normals(pv.Plane(i_size=PLANE_SIZE, j_size=PLANE_SIZE,
                                         i_resolution=res, j_resolution=res))
    if name == "cube":
        return _without_normals(pv.Cube(x_length=CUBE_SIZE, y_length=CUBE_SIZE, z_length=CUBE_SIZE))
    if name == "cylinder":
        return _without_normals(pv.Cylinder(radius=0.7, height=1.5, direction=(0, 1, 0),
                                            resolution=max(res, 3), capping=True))
    from pyvista import examples

    example = getattr(examples, EXAMPLE_LOADERS[name])()
    return _fit_unit_sphere(_without_normals(example))


def sphere_normals(points: np.ndarray) -> np.ndarray:
    """Exact normals of the sphere |p| = R: n = p/|p|."""
    return points / np.linalg.norm(points, axis=1, keepdims=True)


def torus_normals(points: np.ndarray) -> np.ndarray:
    """Exact normals of the torus (√(x²+y²) − R)² + z² = r²: n = (p − R·(x, y, 0)/√(x²+y²))/|…|."""
    rho = np.hypot(points[:, 0], points[:, 1])
    centre = np.zeros_like(points)
    centre[:, 0] = TORUS_RING_RADIUS * points[:, 0] / rho
    centre[:, 1] = TORUS_RING_RADIUS * points[:, 1] / rho
    d = points - centre
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def _with_normals(mesh: Any, normals_of: Any) -> Any:
    mesh = _without_normals(mesh).triangulate()
    mesh.point_data["Normals"] = normals_of(np.asarray(mesh.points, dtype=np.float64))
    return mesh


def _without_normals(mesh: Any) -> Any:
    mesh = mesh.copy()
    mesh.clear_data()
    return mesh


def _fit_unit_sphere(mesh: Any) -> Any:
    """Centre at the origin and scale so the bounding box's half-diagonal is 1."""
    b = np.asarray(mesh.bounds, dtype=np.float64).reshape(3, 2)
    centre = b.mean(axis=1)
    half_diagonal = np.linalg.norm(b[:, 1] - b[:, 0]) / 2.0
    mesh.points = (np.asarray(mesh.points, dtype=np.float64) - centre) / half_diagonal
    return mesh


def read_mesh_file(path: str, *, name: str | None = None) -> Any:
    """A mesh file (STL, PLY, OBJ, VTK, VTP, VTU, …) as a ``pyvista.PolyData`` of its surface's
    triangles, with the file's ``Normals`` point data if it has them.

    The file is parsed in a child process with a memory and a time limit after its header counts
    were checked (:mod:`explorer.io.meshfile`): a malformed or forged file raises ``ValueError``
    naming it (as ``name``, default ``path``) and never crashes or bloats this process.  A file
    without triangles gives its points alone, which :func:`prepare` refuses as "no surface".
    """
    import pyvista as pv

    from ..io.meshfile import read

    arrays = read(path, name=name)
    if len(arrays.triangles) == 0:
        return pv.PolyData(arrays.points) if len(arrays.points) else pv.PolyData()
    faces = np.column_stack([np.full(len(arrays.triangles), 3), arrays.triangles]).ravel()
    mesh = pv.PolyData(arrays.points, faces=faces)
    if arrays.normals is not None:
        mesh.point_data["Normals"] = arrays.normals
    return mesh


def prepare(mesh: Any, *, what: str = "mesh") -> Any:
    """Validate, extract the surface, triangulate and give unit point ``Normals``; a new mesh."""
    import pyvista as pv

    if not isinstance(mesh, pv.DataSet) and hasattr(mesh, "GetNumberOfPoints"):
        mesh = pv.wrap(mesh)                                       # a plain VTK data set
    if not isinstance(mesh, pv.DataSet):
        raise ValueError(f"{what} must be a PyVista mesh, a MeshSpec or a built-in name "
                         f"({', '.join(BUILTIN_MESHES)}), got {type(mesh).__name__}")
    if mesh.n_points == 0 or mesh.n_cells == 0:
        raise ValueError(f"{what} is empty ({mesh.n_points} points, {mesh.n_cells} cells)")
    if not np.isfinite(np.asarray(mesh.points)).all():
        raise ValueError(f"{what} has NaN or infinite point coordinates")
    surface = mesh if isinstance(mesh, pv.PolyData) else mesh.extract_surface(algorithm="dataset_surface")
    faces = surface.triangulate().faces if surface.GetNumberOfPolys() or surface.GetNumberOfStrips() else None
    triangles = _triangles(faces)
    if triangles.shape[0] == 0:
        raise ValueError(f"{what} has no surface cells (triangles, polygons or strips); "
                         "points and lines cannot be shaded")
    used, triangles = np.unique(triangles, return_inverse=True)    # drop points no triangle uses
    triangles = triangles.reshape(-1, 3)
    points = np.asarray(surface.points, dtype=np.float64)[used]
    normals = (np.asarray(surface.point_data["Normals"])[used]
               if "Normals" in surface.point_data else None)
    out = pv.PolyData(points, faces=np.column_stack([np.full(len(triangles), 3), triangles]).ravel())
    if normals is not None and normals.shape == (len(used), 3) and np.isfinite(normals).all() \
            and (np.abs(normals).max(axis=1) > 0).all():
        out.point_data["Normals"] = _unit(np.asarray(normals, dtype=np.float64))
        return out
    out = out.compute_normals(cell_normals=False, point_normals=True, split_vertices=True,
                              feature_angle=FEATURE_ANGLE, consistent_normals=True,
                              auto_orient_normals=False)
    keep = out.point_data["Normals"]
    out.clear_data()
    out.point_data["Normals"] = _unit(np.asarray(keep, dtype=np.float64))
    return out


def _triangles(faces: np.ndarray | None) -> np.ndarray:
    """(T, 3) vertex ids from a triangulated VTK face array [3, a, b, c, 3, ...]."""
    if faces is None or len(faces) == 0:
        return np.zeros((0, 3), dtype=np.int64)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 4)
    return faces[:, 1:].copy()


def _unit(n: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)
