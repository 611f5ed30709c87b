"""Untrusted mesh files (explorer.io.meshfile): forged headers refused up front, crashes, memory and time
kept in a child process, one clear ValueError, no temporary files left, good meshes unchanged."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest
import pyvista as pv

import explorer as ex
from explorer.io import meshfile
from explorer.renderer.meshes import build_mesh, prepare

PLY_HEAD = ("ply\nformat {fmt} 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\n"
            "property float z\nelement face {faces}\nproperty list uchar int vertex_indices\nend_header\n")


def ascii_ply_with_a_far_vertex() -> bytes:
    """The audit's 189-byte ASCII PLY: three vertices, one face naming vertex 2 000 000 000."""
    body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2000000000\n"
    return (PLY_HEAD.format(fmt="ascii", vertices=3, faces=1) + body).encode()


def binary_ply_header(vertices: int, faces: int = 1) -> bytes:
    return PLY_HEAD.format(fmt="binary_little_endian", vertices=vertices, faces=faces).encode() \
        + bytes(64)


def legacy_vtk_grid(nx: int, ny: int, nz: int) -> bytes:
    return (f"# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS {nx} {ny} {nz}\n"
            "SPACING 1 1 1\nORIGIN 0 0 0\n").encode()


def binary_stl(declared: int, actual: int) -> bytes:
    """A binary STL whose header declares ``declared`` triangles and that holds ``actual``."""
    return bytes(80) + declared.to_bytes(4, "little") + bytes(50 * actual)


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """Temporary folders made by the code under test go here, so a test can see what is left."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


@pytest.fixture
def no_child(monkeypatch):
    """Fail the test if a child process is started: the header check must refuse on its own."""
    def refuse(*args, **kwargs):
        raise AssertionError("the file reached the child process")

    monkeypatch.setattr(subprocess, "run", refuse)


def write(tmp_path, name: str, content: bytes) -> str:
    path = tmp_path / name
    path.write_bytes(content)
    return str(path)


# --- the audit's files ----------------------------------------------------------------------------

def test_a_face_naming_a_far_vertex_crashes_only_the_child(tmp_path, private_tmp):
    content = ascii_ply_with_a_far_vertex()
    assert len(content) == 189
    path = write(tmp_path, "far.ply", content)
    with pytest.raises(ValueError, match=r"mesh file 'far.ply' crashed the file reader \(signal SIG") as info:
        meshfile.read(path, name="far.ply")
    assert path not in str(info.value) and "allowed: STL, PLY" in str(info.value)
    assert os.listdir(private_tmp) == []
    with pytest.raises(ValueError, match="crashed the file reader"):      # what explorer render uses
        build_mesh(ex.MeshSpec(path=path))


@pytest.mark.parametrize("vertices", [4_000_000_000, 2_000_000_000])
def test_a_binary_ply_declaring_billions_of_vertices_is_refused_before_reading(tmp_path, no_child, vertices):
    path = write(tmp_path, "huge.ply", binary_ply_header(vertices))
    message = f"mesh file 'huge.ply' declares {vertices} vertices; the limit is {meshfile.MAX_MESH_POINTS}"
    with pytest.raises(ValueError, match=message):
        meshfile.read(path, name="huge.ply")


def test_ply_counts_the_file_cannot_hold_are_refused(tmp_path, no_child):
    path = write(tmp_path, "short.ply", binary_ply_header(100_000, faces=10))   # 1.2 MB of vertices
    with pytest.raises(ValueError, match=r"'short.ply' is \d+ bytes, but its header declares content that "
                                         r"needs at least 1200\d+ bytes"):
        meshfile.read(path, name="short.ply")
    path = write(tmp_path, "faces.ply", binary_ply_header(3, faces=2_000_000))
    with pytest.raises(ValueError, match="declares 2000000 faces; the limit is 1000000"):
        meshfile.read(path, name="faces.ply")
    path = write(tmp_path, "words.ply", b"ply\nformat ascii 1.0\nelement vertex lots\nend_header\n")
    with pytest.raises(ValueError, match="not a whole number: 'lots'"):
        meshfile.read(path, name="words.ply")


def test_a_111_byte_vtk_declaring_a_300_cubed_grid_is_refused_at_once(tmp_path, no_child):
    content = legacy_vtk_grid(300, 300, 300)
    assert len(content) == 111
    path = write(tmp_path, "grid.vtk", content)
    start = time.perf_counter()
    with pytest.raises(ValueError, match=r"grid.vtk' declares a 300 × 300 × 300 grid \(27000000 points\); "
                                         r"the limit is 3000000 points"):
        build_mesh(ex.MeshSpec(path=path))
    assert time.perf_counter() - start < 0.5


@pytest.mark.parametrize("section, message", [
    ("POINTS 4000000 float\n", "declares 4000000 points; the limit is 3000000"),
    ("POINTS 1000 float\n", "needs at least 6000 bytes"),                 # 3·1000 numbers, 2 bytes each
    ("POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 2000000 8000000\n", "declares 2000000 polygons"),
    ("POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 900000\n", "needs at least 1800018 bytes"),
])
def test_legacy_vtk_section_counts_are_checked(tmp_path, no_child, section, message):
    content = b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\n" + section.encode()
    with pytest.raises(ValueError, match=message):
        meshfile.read(write(tmp_path, "p.vtk", content))


def test_legacy_vtk_cells_count_against_the_cap(tmp_path, no_child):
    content = b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n" \
              b"0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 5000000 25000000\n"
    with pytest.raises(ValueError, match="declares 5000000 cells; the limit is 3000000"):
        meshfile.read(write(tmp_path, "u.vtk", content))


@pytest.mark.parametrize("declared, actual, message", [
    (10, 2, r"declares 10 triangles, which take 84 \+ 50 × 10 = 584 bytes, but the file has 184 bytes"),
    (0, 3, r"declares 0 triangles, which take 84 \+ 50 × 0 = 84 bytes, but the file has 234 bytes"),
    (4_000_000_000, 1, "declares 4000000000 triangles; the limit is 1000000"),
])
def test_a_binary_stl_whose_count_disagrees_with_its_size_is_refused(tmp_path, no_child, declared, actual,
                                                                      message):
    with pytest.raises(ValueError, match=message):
        meshfile.read(write(tmp_path, "bad.stl", binary_stl(declared, actual)), name="bad.stl")


def test_vtk_xml_piece_counts_are_checked(tmp_path, no_child):
    content = b'<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="9000000" NumberOfPolys="1">'
    with pytest.raises(ValueError, match="declares 9000000 points; the limit is 3000000"):
        meshfile.read(write(tmp_path, "x.vtp", content))


# --- the child's limits -------------------------------------------------------------------------

@pytest.mark.slow
def test_the_memory_limit_stops_the_child(tmp_path, private_tmp):
    # 700 MiB holds the child's imports (numba, PyVista: ~0.55 GiB of address space) and a small
    # mesh, not 3M points (the cap) whose surface has 4M triangles (~0.8 GB more to build)
    import pyvista as pv

    small = tmp_path / "ball.stl"
    pv.Icosphere(nsub=2).save(small)
    assert meshfile.read(str(small), name="ball.stl", memory_limit=700 * 2**20).triangles.shape == (320, 3)
    path = write(tmp_path, "wide.vtk", legacy_vtk_grid(1000, 1000, 3))
    with pytest.raises(ValueError, match=r"'wide.vtk' needs more memory to read than allowed \(the memory "
                                         r"limit is 700 MiB\)"):
        meshfile.read(path, name="wide.vtk", memory_limit=700 * 2**20)
    assert os.listdir(private_tmp) == []


@pytest.mark.slow
def test_a_limit_below_what_the_readers_need_is_said_as_memory(tmp_path, private_tmp):
    """Below the imports' own need the loader fails to map a library or a lazy import gets
    ENOMEM: that is the memory limit too, not an unreadable file."""
    import pyvista as pv

    small = tmp_path / "ball.stl"
    pv.Icosphere(nsub=2).save(small)
    for mib in range(300, 500, 20):         # where it fails: MemoryError, ENOMEM, or a library unmapped
        with pytest.raises(ValueError, match=rf"needs more memory to read than allowed \(the memory limit is "
                                             rf"{mib} MiB\)"):
            meshfile.read(str(small), name="ball.stl", memory_limit=mib * 2**20)


def test_the_time_limit_kills_the_child(tmp_path, private_tmp):
    path = tmp_path / "ball.stl"
    pv.Sphere().save(path)
    start = time.perf_counter()
    with pytest.raises(ValueError, match=r"'ball.stl' takes longer to read than the time limit of 0.05 s"):
        meshfile.read(str(path), name="ball.stl", time_limit=0.05)
    assert time.perf_counter() - start < 5
    assert os.listdir(private_tmp) == []


def test_the_cap_on_triangles_holds_after_reading_too(tmp_path, private_tmp):
    path = write(tmp_path, "wide.vtk", legacy_vtk_grid(1000, 1000, 3))    # header within the caps
    with pytest.raises(ValueError, match=r"'wide.vtk' has 4007988 triangles; the limit is 1000000"):
        meshfile.read(path, name="wide.vtk")
    assert os.listdir(private_tmp) == []


def test_reader_errors_name_the_file_as_the_user_knows_it(tmp_path, private_tmp):
    path = write(tmp_path, "junk.vtk", b"this is no VTK file\n")
    with pytest.raises(ValueError, match="cannot read mesh file 'mine.vtk': ") as info:
        meshfile.read(path, name="mine.vtk")
    assert str(tmp_path) not in str(info.value)
    assert os.listdir(private_tmp) == []
    with pytest.raises(ValueError, match="does not exist"):
        meshfile.read(str(tmp_path / "nothing.ply"))


def test_the_childs_arrays_are_checked(tmp_path):
    np.save(tmp_path / "points.npy", np.zeros((3, 3)))
    np.save(tmp_path / "triangles.npy", np.array([[0, 1, 3]]))              # vertex 3 of 3
    with pytest.raises(ValueError, match="inconsistent arrays"):
        meshfile._load_arrays(str(tmp_path), "x.ply")
    np.save(tmp_path / "triangles.npy", np.array([[0, 1, 2]]))
    np.save(tmp_path / "normals.npy", np.array([{"not": "numbers"}], dtype=object), allow_pickle=True)
    with pytest.raises(ValueError):                                         # never unpickled
        meshfile._load_arrays(str(tmp_path), "x.ply")


def test_explorer_render_reports_a_crashing_mesh_and_exits_cleanly(tmp_path):
    write(tmp_path, "far.ply", ascii_ply_with_a_far_vertex())
    (tmp_path / "scene.toml").write_text('[mesh]\npath = "far.ply"\n')
    done = subprocess.run([sys.executable, "-m", "explorer", "render", str(tmp_path / "scene.toml"),
                           "-o", str(tmp_path / "out.png")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "crashed the file reader" in done.stderr and not (tmp_path / "out.png").exists()


# --- good files still load as before ----------------------------------------------------------

GOOD = {"sphere": lambda: pv.Sphere(theta_resolution=12, phi_resolution=10),
        "cube": lambda: pv.Cube().triangulate()}


@pytest.mark.parametrize("shape", sorted(GOOD))
@pytest.mark.parametrize("ext", ["stl", "ply", "obj", "vtk", "vtp"])
def test_good_files_load_with_the_same_points_triangles_and_normals(tmp_path, private_tmp, shape, ext):
    source = GOOD[shape]()
    path = tmp_path / f"{shape}.{ext}"
    source.save(path)
    arrays = meshfile.read(str(path))
    assert len(arrays.triangles) == source.n_cells                         # 12 for the cube
    np.testing.assert_allclose(np.unique(arrays.points.round(5), axis=0),
                               np.unique(np.asarray(source.points, dtype=float).round(5), axis=0), atol=1e-5)
    mesh = build_mesh(ex.MeshSpec(path=str(path)))
    in_process = prepare(pv.read(path))                                    # the reading this replaces
    np.testing.assert_array_equal(mesh.points, in_process.points)
    np.testing.assert_array_equal(mesh.faces, in_process.faces)
    np.testing.assert_allclose(mesh.point_data["Normals"], in_process.point_data["Normals"], atol=1e-12)
    assert os.listdir(private_tmp) == []


def test_a_volume_file_gives_its_surface(tmp_path):
    path = tmp_path / "ball.vtu"
    pv.Sphere(theta_resolution=10, phi_resolution=10).delaunay_3d().save(path)
    mesh = build_mesh(ex.MeshSpec(path=str(path)))
    r = np.linalg.norm(np.asarray(mesh.points), axis=1)
    assert mesh.n_cells > 100 and r.min() > 0.45                          # the outer surface only


def test_carried_normals_reach_the_mesh(tmp_path):
    plane = pv.Plane(i_resolution=2, j_resolution=2).triangulate()
    plane.point_data["Normals"] = np.tile([0.0, 0.6, 0.8], (plane.n_points, 1))
    path = tmp_path / "tilted.vtp"
    plane.save(path)
    mesh = build_mesh(ex.MeshSpec(path=str(path)))
    np.testing.assert_allclose(mesh.point_data["Normals"], np.tile([0.0, 0.6, 0.8], (mesh.n_points, 1)))


def test_files_without_a_surface_keep_their_messages(tmp_path):
    lines = tmp_path / "lines.vtp"
    pv.Line().save(lines)
    with pytest.raises(ValueError, match="has no surface cells"):
        build_mesh(ex.MeshSpec(path=str(lines)))
    nan = pv.Sphere(theta_resolution=8, phi_resolution=8)
    nan.points[2] = np.nan
    path = tmp_path / "nan.vtp"
    nan.save(path)
    with pytest.raises(ValueError, match="has NaN or infinite point coordinates"):
        build_mesh(ex.MeshSpec(path=str(path)))


