"""The compiled z-buffer (explorer.renderer.zbuffer) against VTK's ids, and its own rules.

VTK (through EGL) is the oracle: on the built-in meshes, at several sizes and cameras — from
outside, inside a closed mesh (the near plane cuts what is close), grazing, parallel — the two
rasterisers must see the same triangle on ≥ 99.9 % of the pixels, and differ only on edges (a
pixel with a 4-neighbour of another id, in either image).  The fill rule, depth test, clipping and
culling are also checked on hand-made triangles whose answer is known without either rasteriser.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import explorer as ex
from explorer.renderer import zbuffer
from explorer.renderer.meshes import build_mesh
from explorer.renderer.projection import camera_matrices, clipping_range
from explorer.renderer.raster import Rasterizer
from explorer.renderer.reconstruct import triangle_table
from explorer.renderer.render import Renderer

MESHES = [("sphere", 100), ("torus", 48), ("plane", 4), ("cube", None), ("icosphere", 3),
          ("cylinder", 32), ("nut", None)]
CAMERAS = {
    "outside": ex.Camera(position=(0.5, 2.0, 4.5)),
    "orbited": ex.Camera(position=(0.5, 2.0, 4.5)).orbit(137.0, -61.0),
    "parallel": ex.Camera(position=(1.0, 2.0, 3.0), parallel_projection=True, parallel_scale=1.2),
    "grazing": ex.Camera(position=(4.0, 0.3, 0.02), focal_point=(0.0, 0.0, 0.0), view_up=(0, 0, 1),
                         view_angle=20.0),
    "wide": ex.Camera(position=(0.2, -1.6, 0.9), view_angle=120.0),
}
#: Cameras inside a closed mesh: the centre, and next to the wall (the near plane clips there).
INSIDE = {
    "sphere": [ex.Camera(position=(0.0, 0.0, 0.3), focal_point=(0.0, 0.0, -1.0)),
               ex.Camera(position=(0.0, 0.0, 0.998), focal_point=(0.0, 1.0, 0.998), view_up=(0, 0, 1),
                         view_angle=90.0)],
    "cube": [ex.Camera(position=(0.2, 0.1, 0.0), focal_point=(1.0, 0.3, 0.2)),
             ex.Camera(position=(0.749, 0.0, 0.0), focal_point=(0.749, 1.0, 0.3), view_up=(0, 0, 1),
                       view_angle=100.0)],
    "torus": [ex.Camera(position=(1.0, 0.0, 0.0), focal_point=(1.0, 1.0, 0.0), view_up=(0, 0, 1))],
    "cylinder": [ex.Camera(position=(0.0, -0.5, 0.0), focal_point=(0.1, 1.0, 0.0), view_up=(0, 0, 1))],
}
SIZES = [(512, 512), (300, 200), (97, 64)]


@pytest.fixture(scope="module")
def vtk():
    r = Rasterizer()
    yield r
    r.close()


def edge_pixels(ids: np.ndarray) -> np.ndarray:
    """Pixels with a 4-neighbour of another id."""
    edge = np.zeros(ids.shape, dtype=bool)
    for axis in (0, 1):
        step = np.diff(ids, axis=axis) != 0
        lo = [slice(None)] * 2
        hi = [slice(None)] * 2
        lo[axis], hi[axis] = slice(None, -1), slice(1, None)
        edge[tuple(lo)] |= step
        edge[tuple(hi)] |= step
    return edge


def both(vtk, name, resolution, camera, size):
    mesh = build_mesh(ex.MeshSpec(name, resolution))
    cull = triangle_table(mesh).may_cull(camera.position)
    oracle, vtk_matrices, _ = vtk.visibility(name, mesh, camera, size, cull=cull)
    ids, matrices = zbuffer.visibility(*zbuffer.mesh_arrays(mesh), camera, size, cull)
    return ids, oracle, matrices, vtk_matrices


def check_agreement(ids: np.ndarray, oracle: np.ndarray) -> float:
    differ = ids != oracle
    assert not (differ & ~edge_pixels(ids) & ~edge_pixels(oracle)).any(), "a difference off the edges"
    agree = 1.0 - float(differ.mean())
    assert agree >= 0.999, f"ids agree on {agree:.5f} of the pixels"
    return agree


CASES = [(m, r, c, s) for m, r in MESHES for c in CAMERAS for s in SIZES]


@pytest.mark.parametrize(("name", "resolution", "camera", "size"), CASES,
                         ids=[f"{m}-{c}-{s[0]}x{s[1]}" for m, _, c, s in CASES])
def test_the_same_ids_as_vtk(vtk, name, resolution, camera, size):
    ids, oracle, matrices, vtk_matrices = both(vtk, name, resolution, CAMERAS[camera], size)
    check_agreement(ids, oracle)
    if camera != "grazing" or name != "plane":
        assert (oracle >= 0).mean() > 0.01                  # the mesh is in the picture
    np.testing.assert_allclose(matrices.projection, vtk_matrices.projection, rtol=1e-12, atol=1e-12)


INSIDE_CASES = [(m, i, s) for m, cams in INSIDE.items() for i in range(len(cams)) for s in SIZES[:2]]


@pytest.mark.parametrize(("name", "i", "size"), INSIDE_CASES,
                         ids=[f"{m}-{i}-{s[0]}x{s[1]}" for m, i, s in INSIDE_CASES])
def test_inside_a_closed_mesh_the_same_ids_as_vtk(vtk, name, i, size):
    resolution = dict(MESHES)[name]
    ids, oracle, *_ = both(vtk, name, resolution, INSIDE[name][i], size)
    assert (oracle >= 0).mean() > 0.5                       # walls all round
    check_agreement(ids, oracle)


def test_the_near_plane_clips_instead_of_dropping(vtk):
    """Next to the sphere's wall some triangles cross the near plane: drawn cut, not skipped —
    dropping them leaves holes where VTK sees the wall."""
    camera = INSIDE["sphere"][1]
    mesh = build_mesh(ex.MeshSpec("sphere", 100))
    points, corners, bounds = zbuffer.mesh_arrays(mesh)
    matrices = camera_matrices(camera, 1.0, clipping_range(bounds, camera))
    clip = np.c_[points, np.ones(len(points))] @ matrices.projection.T
    crossing = ((clip[corners, 2] < -clip[corners, 3]).any(axis=1)
                & (clip[corners, 2] >= -clip[corners, 3]).any(axis=1))
    assert crossing.sum() >= 4
    ids, _ = zbuffer.visibility(points, corners, bounds, camera, (256, 256), "none")
    assert np.isin(np.flatnonzero(crossing), ids).any()     # a cut triangle is seen
    assert (ids >= 0).all()


# --- the rules, on triangles drawn straight onto the screen ---------------------------------

def fill(triangles, size=(8, 8), cull=0) -> np.ndarray:
    """Screen-space triangles (T, 3, 3: column, row, depth) through zbuffer.fill, in order."""
    width, height = size
    depth, ids = np.full(width * height, np.inf), np.full(width * height, -1, dtype=np.int32)
    for t, tri in enumerate(np.asarray(triangles, dtype=np.float64)):
        zbuffer.fill(*tri.reshape(-1), t, cull, width, height, depth, ids)
    return ids.reshape(height, width)


def test_top_left_rule_on_pixel_centres():
    """A square whose edges run exactly through pixel centres: its left column and top row are
    in, its right column and bottom row out — and each of its two triangles owns its half."""
    square = [[(1.5, 1.5, 0.0), (4.5, 1.5, 0.0), (4.5, 4.5, 0.0)],
              [(1.5, 1.5, 0.0), (4.5, 4.5, 0.0), (1.5, 4.5, 0.0)]]
    ids = fill(square)
    expected = np.full((8, 8), -1)
    expected[1:4, 1:4] = 1
    expected[1:4, 1:4][np.triu_indices(3)] = 0            # the diagonal goes to the upper triangle
    assert (ids == expected).all()
    reversed_winding = fill([t[::-1] for t in square])     # the rule does not depend on winding
    assert (reversed_winding == expected).all()


def test_a_fan_of_slivers_has_no_cracks_and_no_overlaps():
    """Triangles round random sub-pixel points: every pixel centre inside the polygon is covered
    by exactly one triangle (no hole, no pixel drawn by two neighbours)."""
    rng = np.random.default_rng(5)
    angles = np.sort(rng.uniform(0, 2 * np.pi, 40))
    radii = 25.0 + rng.uniform(-0.3, 0.3, 40)
    rim = np.c_[32 + radii * np.cos(angles), 32 + radii * np.sin(angles)]
    centre = np.array([31.77, 32.31])
    tris = [[(*centre, 0.0), (*rim[i], 0.0), (*rim[(i + 1) % 40], 0.0)] for i in range(40)]
    counts = np.zeros((64, 64), dtype=int)
    for tri in tris:
        counts += fill([tri], (64, 64)) >= 0
    ids = fill(tris, (64, 64))
    inner = np.hypot(*(np.mgrid[0:64, 0:64][::-1] + 0.5 - centre[:, None, None])) < 20
    assert (counts <= 1).all() and (counts[inner] == 1).all() and (ids[inner] >= 0).all()


def test_depth_test_nearer_wins_and_ties_go_to_the_later_triangle():
    near = [(0.0, 0.0, -0.5), (8.0, 0.0, -0.5), (0.0, 8.0, -0.5)]
    far = [(0.0, 0.0, 0.5), (8.0, 0.0, 0.5), (0.0, 8.0, 0.5)]
    assert (fill([near, far])[:3, :3] == 0).all()
    assert (fill([far, near])[:3, :3] == 1).all()
    assert (fill([far, far])[:3, :3] == 1).all()            # GL_LEQUAL: the later one


def test_culling_follows_the_winding():
    front = [(0.0, 0.0, 0.0), (0.0, 8.0, 0.0), (8.0, 0.0, 0.0)]     # counter-clockwise in NDC
    assert (fill([front], cull=1) >= 0).any() and not (fill([front], cull=2) >= 0).any()
    back = front[::-1]
    assert not (fill([back], cull=1) >= 0).any() and (fill([back], cull=2) >= 0).any()


def test_nothing_behind_the_camera():
    mesh = build_mesh(ex.MeshSpec("cube"))
    camera = ex.Camera(position=(0.0, 0.0, 5.0), focal_point=(0.0, 0.0, 10.0))
    ids, _ = zbuffer.visibility(*zbuffer.mesh_arrays(mesh), camera, (32, 32), "back")
    assert (ids == -1).all()


# --- the renderer's choice ------------------------------------------------------------------

def test_the_renderer_draws_with_the_chosen_rasteriser(monkeypatch):
    monkeypatch.delenv(zbuffer.RASTER_VARIABLE, raising=False)
    assert Renderer().raster == "numba"
    monkeypatch.setenv(zbuffer.RASTER_VARIABLE, "vtk")
    assert Renderer().raster == "vtk"
    assert Renderer(raster="numba").raster == "numba"
    with pytest.raises(ValueError, match="raster must be one of numba, vtk"):
        Renderer(raster="opengl")
    monkeypatch.setenv(zbuffer.RASTER_VARIABLE, "gl")
    with pytest.raises(ValueError, match=r"\$EXPLORER_RASTER must be one of numba, vtk, got 'gl'"):
        Renderer()


def test_serve_passes_its_raster_option_to_every_renderer_it_starts(monkeypatch, tmp_path, capsys):
    """``explorer serve --raster vtk`` names the rasteriser in $EXPLORER_RASTER, which the
    server's Renderers and its students' processes (started with its environment) read."""
    from explorer.cli import build_parser
    from explorer.web.server import cli

    monkeypatch.setenv(zbuffer.RASTER_VARIABLE, "numba")
    args = build_parser().parse_args(["serve", "--raster", "vtk", "--scene", str(tmp_path / "none.toml")])
    assert cli.run(args) == 2                               # stops at the missing scene, before serving
    assert zbuffer.default_raster() == "vtk" and Renderer().raster == "vtk"
    assert "none.toml" in capsys.readouterr().err


def test_both_rasterisers_give_the_same_frame():
    s = ex.load_scene("explorer/scenes/sphere.toml")
    a, b = ex.render(s, raster="numba"), ex.render(s, raster="vtk")
    assert (a.ids >= 0).mean() > 0.2
    assert (a.ids == b.ids).mean() >= 0.999
    same = a.ids == b.ids
    assert np.abs(a.rgb - b.rgb)[same].max() <= 1e-12


def test_the_default_path_needs_no_gl():
    """Rendering with the default rasteriser loads none of VTK's rendering modules and no GL
    library (libEGL, libGL); VTK's path does (so the check sees them when they are there)."""
    code = textwrap.dedent("""
        import sys, explorer as ex
        def gl():
            with open("/proc/self/maps") as f:
                return sorted({l.split()[-1].rsplit("/", 1)[-1] for l in f
                               if "libEGL" in l or "libGL" in l or "libOpenGL" in l})
        s = ex.load_scene("explorer/scenes/sphere.toml")
        ex.render(s)
        print(sorted(m for m in sys.modules if m.startswith("vtkmodules.vtkRendering")), gl())
        ex.render(s, raster="vtk")
        print(bool(gl()))
    """)
    env = {k: v for k, v in __import__("os").environ.items() if k != zbuffer.RASTER_VARIABLE}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env=env, timeout=300).stdout.splitlines()
    assert out == ["[] []", "True"]
