"""Meshes for the renderer: built-ins, files, PyVista meshes → triangles with unit point normals."""

import socket

import numpy as np
import pytest
import pyvista as pv

import explorer as ex
from explorer.core.scene import BUILTIN_MESHES
from explorer.renderer import meshes
from explorer.renderer.meshes import build_mesh


def _faces(mesh):
    return np.asarray(mesh.faces).reshape(-1, 4)


def _check_clean(mesh):
    faces = _faces(mesh)
    assert (faces[:, 0] == 3).all()
    assert mesh.n_cells == faces.shape[0] > 0
    assert mesh.n_lines == 0 and mesh.n_verts == 0
    n = np.asarray(mesh.point_data["Normals"])
    assert n.shape == (mesh.n_points, 3)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)
    assert np.isfinite(np.asarray(mesh.points)).all()


@pytest.mark.parametrize("name", BUILTIN_MESHES)
def test_every_builtin_is_triangles_with_unit_normals(name):
    _check_clean(build_mesh(name))


def test_builtin_examples_need_no_network(monkeypatch):
    def refuse(*args, **kwargs):
        raise OSError("network is off in this test")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    for name in meshes.EXAMPLE_LOADERS:
        mesh = meshes.builtin(name)
        assert mesh.n_cells > 100
        # scaled into the unit sphere, centred, so the default camera frames it
        b = np.asarray(mesh.bounds).reshape(3, 2)
        assert np.linalg.norm(b[:, 1] - b[:, 0]) / 2 == pytest.approx(1.0)
        np.testing.assert_allclose(b.mean(axis=1), 0.0, atol=1e-9)


def test_resolution_sets_the_triangle_count():
    assert build_mesh(ex.MeshSpec("sphere", 24)).n_cells == 2 * 24 * 22
    assert build_mesh(ex.MeshSpec("icosphere", 2)).n_cells == 20 * 4 ** 2
    assert build_mesh(ex.MeshSpec("plane", 1)).n_cells == 2
    assert build_mesh(ex.MeshSpec("plane", 3)).n_cells == 18


def test_icosphere_resolution_is_bounded():
    with pytest.raises(ValueError, match="icosphere resolution"):
        build_mesh(ex.MeshSpec("icosphere", 9))


def test_sphere_and_torus_carry_exact_normals():
    s = build_mesh(ex.MeshSpec("sphere", 16))
    p = np.asarray(s.points, dtype=float)
    np.testing.assert_allclose(s.point_data["Normals"], p / np.linalg.norm(p, axis=1)[:, None], atol=1e-6)
    t = build_mesh(ex.MeshSpec("torus", 24))
    p = np.asarray(t.points, dtype=float)
    rho = np.hypot(p[:, 0], p[:, 1])
    on_ring = np.stack([p[:, 0] / rho, p[:, 1] / rho, 0 * rho], axis=1) * meshes.TORUS_RING_RADIUS
    expected = (p - on_ring) / meshes.TORUS_TUBE_RADIUS
    np.testing.assert_allclose(t.point_data["Normals"], expected, atol=1e-5)


def test_cube_is_flat_faced():
    cube = build_mesh("cube")
    faces = _faces(cube)[:, 1:]
    p = np.asarray(cube.points)
    face_n = np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]])
    face_n /= np.linalg.norm(face_n, axis=1, keepdims=True)
    n = np.asarray(cube.point_data["Normals"])
    for corner in range(3):   # each corner's normal is its face's normal (split at 90° edges)
        np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", n[faces[:, corner]], face_n)), 1.0,
                                   atol=1e-6)


def test_cylinder_sides_are_smooth():
    cyl = build_mesh(ex.MeshSpec("cylinder", 32))
    n = np.asarray(cyl.point_data["Normals"])
    side = np.abs(n[:, 1]) < 0.5            # axis along y: side normals are horizontal
    distinct = np.unique(np.round(n[side], 4), axis=0)
    assert len(distinct) >= 32              # one normal per vertex column, not per facet pair


def test_quads_are_triangulated_and_lines_points_ignored():
    quads = pv.Plane(i_resolution=2, j_resolution=2)
    mixed = quads + pv.Line((0, 0, 1), (1, 1, 1)) + pv.PolyData(np.array([[5.0, 5, 5]]))
    mesh = build_mesh(mixed)
    _check_clean(mesh)
    assert mesh.n_cells == 8


def test_volume_meshes_give_their_surface():
    mesh = build_mesh(pv.Sphere(theta_resolution=12, phi_resolution=12).delaunay_3d())
    _check_clean(mesh)
    r = np.linalg.norm(np.asarray(mesh.points), axis=1)
    assert r.min() > 0.45                   # only the outer surface, no interior points


def test_plain_vtk_data_sets_are_accepted():
    from vtkmodules.vtkFiltersSources import vtkSphereSource

    source = vtkSphereSource()
    source.Update()
    _check_clean(build_mesh(source.GetOutput()))


def test_carried_normals_are_kept():
    sphere = pv.Sphere(theta_resolution=12, phi_resolution=12)
    sphere.point_data["Normals"] = np.tile([0.0, 0.0, 2.0], (sphere.n_points, 1))
    mesh = build_mesh(sphere)
    np.testing.assert_allclose(mesh.point_data["Normals"], np.tile([0.0, 0.0, 1.0], (mesh.n_points, 1)))


def test_user_mesh_is_not_modified():
    quads = pv.Plane(i_resolution=2, j_resolution=2)
    before = quads.n_cells
    build_mesh(quads)
    assert quads.n_cells == before


@pytest.mark.parametrize("ext", ["stl", "ply", "vtp", "obj"])
def test_files_pyvista_reads(tmp_path, ext):
    path = tmp_path / f"ball.{ext}"
    pv.Sphere(theta_resolution=10, phi_resolution=10).save(path)
    mesh = build_mesh(ex.MeshSpec(path=str(path)))
    _check_clean(mesh)
    assert mesh.n_cells == 2 * 10 * 8


@pytest.mark.parametrize("bad, message", [
    (pv.PolyData(), "empty"),
    (pv.PolyData(np.zeros((4, 3))), "no surface cells"),
    (pv.Line(), "no surface cells"),
    (object(), "must be a PyVista mesh"),
])
def test_bad_meshes_are_refused_clearly(bad, message):
    with pytest.raises(ValueError, match=message):
        build_mesh(bad)


def test_nan_points_are_refused():
    sphere = pv.Sphere()
    sphere.points[3] = np.nan
    with pytest.raises(ValueError, match="NaN or infinite"):
        build_mesh(sphere)


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        build_mesh(ex.MeshSpec(path=str(tmp_path / "nothing.stl")))
    junk = tmp_path / "junk.stl"
    junk.write_bytes(b"\x00\x01 this is not an STL file")
    with pytest.raises(ValueError, match="junk.stl"):
        build_mesh(ex.MeshSpec(path=str(junk)))


