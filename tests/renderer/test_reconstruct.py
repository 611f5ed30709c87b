"""Reconstruction: the per-triangle affine maps give Möller–Trumbore's answer at every pixel."""

import itertools

import numpy as np
import pytest
import pyvista as pv

import explorer as ex
from explorer.renderer.projection import camera_matrices
from explorer.renderer.rays import camera_rays, ndc_axes, pixel_rays
from explorer.renderer.reconstruct import Coverage, coverage, reconstruct, triangle_table

CAMERAS = {
    "perspective": ex.Camera(position=(0.7, 1.9, 4.2), focal_point=(0.1, -0.2, 0.0), view_angle=40.0),
    "parallel": ex.Camera(position=(0.7, 1.9, 4.2), parallel_projection=True, parallel_scale=1.5),
}


def moller_trumbore(o, d, p0, p1, p2):
    """Textbook Möller–Trumbore, one ray per row: (t, u, v) with hit = o + t·d = (1−u−v)p0 + u·p1 + v·p2."""
    e1, e2 = p1 - p0, p2 - p0
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    s = o - p0
    u = np.einsum("ij,ij->i", s, p) / det
    q = np.cross(s, e1)
    v = np.einsum("ij,ij->i", d, q) / det
    t = np.einsum("ij,ij->i", e2, q) / det
    return t, u, v


def random_mesh(rng, n_triangles):
    """Separate random triangles near the origin with random unit vertex normals."""
    points = rng.uniform(-1, 1, (3 * n_triangles, 3))
    normals = rng.normal(size=points.shape)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    faces = np.hstack([np.full((n_triangles, 1), 3), np.arange(3 * n_triangles).reshape(-1, 3)])
    mesh = pv.PolyData(points, faces=faces.ravel())
    mesh.point_data["Normals"] = normals
    return mesh


@pytest.mark.parametrize("kind", sorted(CAMERAS))
def test_affine_maps_match_moller_trumbore(kind):
    rng = np.random.default_rng(7)
    mesh = random_mesh(rng, 50)
    table = triangle_table(mesh)
    width, height = 64, 48
    ids = rng.integers(0, 50, (height, width)).astype(np.int32)   # any triangle behind any pixel
    ids[rng.random(ids.shape) < 0.2] = -1
    cover = coverage(ids, 50)
    matrices = camera_matrices(CAMERAS[kind], width / height)
    rec = reconstruct(cover, matrices, table)

    origin, direction = pixel_rays(matrices, cover.pixel, width, height)
    n = cover.pixel.size
    o = np.stack([np.broadcast_to(c, (n,)) for c in origin], 1)
    d = np.stack([np.broadcast_to(c, (n,)) for c in direction], 1)
    corners = table.corners[cover.triangle]
    p = [np.asarray(mesh.points, dtype=np.float64)[corners[:, i]] for i in range(3)]
    t, u, v = moller_trumbore(o, d, *p)
    np.testing.assert_allclose(rec.w1, u, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rec.w2, v, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(rec.w0, 1 - u - v, rtol=1e-9, atol=1e-9)
    hit = o + t[:, None] * d
    np.testing.assert_allclose(np.stack(rec.position, 1), hit, rtol=1e-9, atol=1e-9)
    # the normal: interpolated with the barycentrics, any length, flipped where the camera sees
    # the triangle's back — the side of its plane N = e₁ × e₂ its vertex normals point away from
    # (not where the interpolated normal faces away: that is a silhouette of a front face)
    nv = np.asarray(mesh.point_data["Normals"])[corners]
    expected = (1 - u - v)[:, None] * nv[:, 0] + u[:, None] * nv[:, 1] + v[:, None] * nv[:, 2]
    face = np.cross(p[1] - p[0], p[2] - p[0])
    sigma = np.sign(np.einsum("ij,ij->i", face, nv.sum(axis=1)))
    expected *= np.where(sigma * np.einsum("ij,ij->i", face, d) > 0, -1.0, 1.0)[:, None]
    got = np.stack(rec.normal, 1)
    unit = np.linalg.norm(expected, axis=1) > 1e-3                # well-defined directions only
    np.testing.assert_allclose((got / np.linalg.norm(got, axis=1, keepdims=True))[unit],
                               (expected / np.linalg.norm(expected, axis=1, keepdims=True))[unit],
                               atol=1e-9)


def test_rays_are_affine_in_ndc():
    matrices = camera_matrices(CAMERAS["perspective"], 4 / 3)
    rays = camera_rays(matrices)
    xs, ys = ndc_axes(8, 6)
    ux, uy, u1 = rays.varying
    pixel = np.arange(48)
    _, d = pixel_rays(matrices, pixel, 8, 6)
    row, col = np.divmod(pixel, 8)
    for i in range(3):
        np.testing.assert_allclose(d[i], ux[i] * xs[col] + uy[i] * ys[row] + u1[i], rtol=1e-12)
    # the ray through NDC (x, y) really projects to (x, y)
    for x, y in ((0.3, -0.7), (-1.0, 1.0)):
        point = np.asarray(rays.constant) + 2.5 * (ux * x + uy * y + u1)
        h = matrices.projection @ np.append(point, 1.0)
        np.testing.assert_allclose(h[:2] / h[3], (x, y), atol=1e-12)


def test_a_ray_along_the_triangle_takes_its_centroid():
    """The eye in the triangle's plane: no intersection to solve; the pixel shows the centroid's
    normal (towards the camera) at the ray's point nearest the centroid, weights ⅓ each."""
    points = np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])   # in the plane x = 0
    mesh = pv.PolyData(points, faces=[3, 0, 1, 2])
    mesh.point_data["Normals"] = np.array([[1.0, 0.0, 0.0], [1.0, 0.2, 0.0], [1.0, 0.0, 0.2]])
    table = triangle_table(mesh)
    width = height = 5
    ids = np.full((height, width), -1, dtype=np.int32)
    ids[2, 2] = 0                                              # the centre pixel: ray along −z in x = 0
    camera = ex.Camera(position=(0.0, 0.0, 5.0))
    rec = reconstruct(coverage(ids, 1), camera_matrices(camera, 1.0), table)
    assert rec.along.tolist() == [0]
    np.testing.assert_allclose([rec.w0[0], rec.w1[0], rec.w2[0]], [1 / 3] * 3)
    centroid = points.mean(axis=0)
    np.testing.assert_allclose([c[0] for c in rec.position], [0.0, 0.0, centroid[2]], atol=1e-12)
    n = np.array([c[0] for c in rec.normal])
    mean = np.array([3.0, 0.2, 0.2])                          # ∝ n₀ + n₁ + n₂
    np.testing.assert_allclose(n / np.linalg.norm(n), mean / np.linalg.norm(mean))
    assert all(np.isfinite(c).all() for c in (*rec.position, *rec.normal))


def test_no_covered_pixels():
    mesh = random_mesh(np.random.default_rng(1), 3)
    empty = Coverage(shape=(4, 4), pixel=np.array([], dtype=np.intp), triangle=np.array([], dtype=np.intp),
                     faces=np.array([], dtype=np.intp), local=np.array([], dtype=np.intp))
    rec = reconstruct(empty, camera_matrices(CAMERAS["perspective"], 1.0), triangle_table(mesh))
    assert rec.w1.size == 0 and rec.position[0].size == 0 and rec.normal[2].size == 0


def sparse_ids(rng, width, height, n_triangles):
    """Random ids with ~30 % background and whole rows uncovered (the row search must skip them)."""
    ids = rng.integers(0, n_triangles, (height, width)).astype(np.int32)
    ids[rng.random(ids.shape) < 0.3] = -1
    ids[[0, 5, 6, 7, height - 1]] = -1
    return ids


def numpy_evaluation(rec, width, height):
    """The per-triangle maps evaluated with whole-array numpy in the order the kernels document:
    u = (u_1 + u_x·x) + u_y·y per map, ray part (u_x·x + u_1) + u_y·y, p = t·d + o."""
    row, col = np.divmod(rec.pixel, width)
    xs, ys = ndc_axes(width, height)
    x, y, local = xs[col], ys[row], rec.cover.local
    surface, weights = rec.maps(surface=True), rec.maps(surface=False)

    def at(table, k):
        ux, uy, u1 = (table[local, 3 * k + j] for j in range(3))
        return (u1 + ux * x) + uy * y
    det = at(surface, 0)
    assert np.array_equal(det, at(weights, 0))
    ok = np.abs(det) > rec.min_det
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    ux, uy, u1 = rec.rays.varying
    moving = [(ux[j] * x + u1[j]) + uy[j] * y for j in range(3)]
    fixed = [np.full_like(x, c) for c in rec.rays.constant]
    o, d = (moving, fixed) if rec.rays.parallel else (fixed, moving)
    t = at(surface, 1) * inv
    p = [t * d[j] + o[j] for j in range(3)]
    n = [at(surface, 2 + j) for j in range(3)]               # already turned to the side seen
    return inv, at(weights, 1) * inv, at(weights, 2) * inv, p, n


@pytest.mark.parametrize("kind", sorted(CAMERAS))
def test_compiled_loops_compute_the_numpy_formulas_bit_for_bit(kind):
    """The per-pixel loops of explorer.renderer.kernels promise the same arithmetic in the same order as
    whole-array numpy (no fast-math, no fused multiply-add): equal to the last bit, not just close."""
    rng = np.random.default_rng(11)
    mesh = random_mesh(rng, 40)
    width, height = 37, 23                                   # rows not a power of two
    cover = coverage(sparse_ids(rng, width, height, 40), 40)
    rec = reconstruct(cover, camera_matrices(CAMERAS[kind], width / height), triangle_table(mesh))
    inv, w1, w2, p, n = numpy_evaluation(rec, width, height)
    assert rec.along.size == 0                               # random triangles: no edge-on ray
    assert np.array_equal(rec.inv_det, inv)
    assert np.array_equal(rec.w1, w1) and np.array_equal(rec.w2, w2)
    for got, expected in zip((*rec.position, *rec.normal), (*p, *n), strict=True):
        assert np.array_equal(got, expected)


def uneven_bands(n, job, *, block=None, min_band=None):
    """A band runner that cuts ``range(n)`` at awkward places: mid-row, one pixel, the rest."""
    cuts = sorted({0, 1, 2, n // 3, n // 3 + 1, n - 1, n})
    for start, stop in itertools.pairwise(cuts):
        if start < stop:
            job(slice(start, stop))


@pytest.mark.parametrize("kind", sorted(CAMERAS))
def test_bands_may_start_anywhere(kind):
    """Each band finds its first pixel's row by itself; any cut gives the serial result."""
    rng = np.random.default_rng(5)
    mesh = random_mesh(rng, 30)
    table = triangle_table(mesh)
    width, height = 29, 17
    cover = coverage(sparse_ids(rng, width, height, 30), 30)
    matrices = camera_matrices(CAMERAS[kind], width / height)
    whole, cut = reconstruct(cover, matrices, table), reconstruct(cover, matrices, table, uneven_bands)
    for a, b in zip((whole.w1, whole.w2, *whole.position, *whole.normal),
                    (cut.w1, cut.w2, *cut.position, *cut.normal), strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("background", [0.0, 0.4, 1.0])
def test_coverage_lists_pixels_and_visible_triangles(background):
    rng = np.random.default_rng(3)
    ids = rng.integers(0, 25, (13, 17)).astype(np.int32)
    ids[rng.random(ids.shape) < background] = -1
    cover = coverage(ids, 30)                                  # triangles 25..29 never seen
    flat = ids.reshape(-1)
    assert cover.shape == (13, 17)
    np.testing.assert_array_equal(cover.pixel, np.flatnonzero(flat >= 0))
    np.testing.assert_array_equal(cover.triangle, flat[flat >= 0])
    np.testing.assert_array_equal(cover.faces, np.unique(flat[flat >= 0]))
    np.testing.assert_array_equal(cover.faces[cover.local], cover.triangle)


def test_coverage_refuses_an_id_beyond_the_mesh():
    ids = np.array([[0, 1], [-1, 7]], dtype=np.int32)
    with pytest.raises(ValueError, match="beyond the mesh"):
        coverage(ids, 5)


def test_a_degenerate_triangle_takes_its_centroid():
    """Zero area (N = e₁ × e₂ = 0): no plane to intersect, det = 0 for every ray; such pixels
    take the centroid like rays along a plane, with finite numbers throughout."""
    points = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])    # on a line
    mesh = pv.PolyData(points, faces=[3, 0, 1, 2])
    mesh.point_data["Normals"] = np.tile([0.0, 0.0, 1.0], (3, 1))
    ids = np.full((4, 4), -1, dtype=np.int32)
    ids[1, 1:3] = 0
    rec = reconstruct(coverage(ids, 1), camera_matrices(CAMERAS["perspective"], 1.0), triangle_table(mesh))
    assert rec.along.tolist() == [0, 1]
    np.testing.assert_allclose(np.stack([rec.w0, rec.w1, rec.w2]), 1 / 3)
    assert all(np.isfinite(c).all() for c in (*rec.position, *rec.normal))
    np.testing.assert_allclose([c[0] for c in rec.normal], [0.0, 0.0, 1.0])   # towards the camera
