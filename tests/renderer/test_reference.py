"""The analytic reference (exact sphere and torus) and how the shading frequencies converge to it.

The reference shades its exact points and normals with the same core ``shade`` as the renderer,
so every comparison here measures geometry — the mesh, rasterization, interpolation per vertex or
per pixel, reconstruction — never the lighting formulas themselves; those are tested against
values computed apart in tests/core/test_shading.py, tests/core/test_hard_cases.py and
tests/core/test_properties.py.
"""

import numpy as np
import pytest
import pyvista as pv

import explorer as ex
from explorer.renderer import meshes
from explorer.renderer.compare import ErrorStats, compare
from explorer.renderer.reference import reference

SIZE = (160, 160)
MATERIAL = ex.Material(color=(0.8, 0.5, 0.3), ka=0.1, kd=0.6, ks=0.3, shininess=50.0)
LIGHTS = (ex.PointLight((3, 3, 5)), ex.DirectionalLight((-1, -0.5, -1), intensity=0.5))


def scene(name="sphere", resolution=48, **kw):
    kw.setdefault("camera", ex.Camera(position=(0.5, 2.0, 4.5)))
    return ex.Scene(mesh=ex.MeshSpec(name, resolution), material=MATERIAL, lights=LIGHTS, **kw)


def hits(frame):
    rows, cols = np.nonzero(frame.mask)
    samples = [frame.sample(int(r), int(c)) for r, c in zip(rows, cols, strict=True)]
    return np.array([s.points[0] for s in samples]), np.array([s.normals[0] for s in samples])


@pytest.mark.parametrize("camera", [
    ex.Camera(position=(0.5, 2.0, 4.5)),
    ex.Camera(position=(3, 0, 1), parallel_projection=True, parallel_scale=1.6)])
def test_sphere_reference_points_and_normals_are_exact(camera):
    ref = reference(scene(camera=camera), window_size=(40, 40))
    assert ref.shading == "reference" and ref.mask.any()
    p, n = hits(ref)
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), meshes.SPHERE_RADIUS, atol=1e-12)
    np.testing.assert_allclose(n, p, atol=1e-12)
    eye = np.asarray(camera.position)
    assert (np.einsum("ij,ij->i", n, eye - p) > 0).all() if not camera.parallel_projection else \
        (n @ np.asarray(camera.direction) < 0).all()


def test_torus_reference_points_lie_on_the_torus_and_normals_are_its_gradient():
    ref = reference(scene("torus"), window_size=(48, 48))
    p, n = hits(ref)
    rho = np.hypot(p[:, 0], p[:, 1])
    np.testing.assert_allclose(np.hypot(rho - meshes.TORUS_RING_RADIUS, p[:, 2]), meshes.TORUS_TUBE_RADIUS,
                               atol=1e-9)
    shrink = 1 - meshes.TORUS_RING_RADIUS / rho               # ∇[(ρ − R)² + z²] ∝ (x(1 − R/ρ), y(1 − R/ρ), z)
    grad = np.stack([p[:, 0] * shrink, p[:, 1] * shrink, p[:, 2]], axis=1)
    grad /= np.linalg.norm(grad, axis=1, keepdims=True)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", n, grad)), 1.0, atol=1e-9)


def test_torus_hole_is_empty_and_first_hit_is_the_near_side():
    top = scene("torus", camera=ex.Camera(position=(0, 0, 5)))
    ref = reference(top, window_size=(41, 41))
    assert not ref.mask[20, 20]                                   # the ray down the axis passes the hole
    p, _ = hits(ref)
    assert (p[:, 2] > 0).all()                                    # seen from above: upper half only
    side = reference(scene("torus", camera=ex.Camera(position=(5, 0, 0), view_up=(0, 0, 1))),
                     window_size=(41, 41))
    centre = side.sample(20, 20).points[0]                        # through both tubes: the near one
    assert centre[0] == pytest.approx(meshes.TORUS_RING_RADIUS + meshes.TORUS_TUBE_RADIUS, abs=0.02)


def test_reference_shading_is_the_core_shading():
    """The reference colours are ``ex.shade`` at the reference's points (by design: the same core)."""
    ref = reference(scene(), model="blinn-phong", window_size=(40, 40))
    rows, cols = np.nonzero(ref.mask)
    for r, c in list(zip(rows, cols, strict=True))[::37]:
        s = ref.sample(int(r), int(c))
        e = ex.shade(s.points, s.normals, MATERIAL, LIGHTS, eye=(0.5, 2.0, 4.5), model="blinn-phong")
        np.testing.assert_allclose(e[0], ref.rgb[r, c], atol=1e-12)
    assert (ref.rgb[~ref.mask] == 0).all()


def test_camera_inside_the_sphere_sees_its_inside():
    inside = scene(camera=ex.Camera(position=(0, 0, 0.2), focal_point=(0, 0, -1)))
    ref = reference(inside, window_size=(20, 20))
    assert ref.mask.all()
    p, n = hits(ref)
    assert (np.einsum("ij,ij->i", n, np.array([0, 0, 0.2]) - p) > 0).all()   # turned to the camera


@pytest.mark.parametrize("mesh", [ex.MeshSpec("cube"), ex.MeshSpec("plane"), pv.Sphere()])
def test_no_reference_for_other_meshes(mesh):
    with pytest.raises(ValueError, match="no analytic reference.*sphere, icosphere, torus"):
        reference(scene().with_(mesh=mesh))


def errors(name, resolution, shading, model="blinn-phong", size=SIZE):
    s = scene(name, resolution)
    return compare(ex.render(s, shading=shading, model=model, window_size=size),
                   reference(s, model=model, window_size=size))


def test_per_pixel_sphere_matches_the_reference():
    """Per-pixel shading of a fine mesh is close to the exact sphere.  Both sides are shaded by the
    same ``shade``: this measures the mesh and the per-pixel interpolation, not the lighting."""
    stats = errors("sphere", 100, "pixel")                        # 19 600 triangles
    assert isinstance(stats, ErrorStats)
    assert stats.pixels > 0.3 * SIZE[0] * SIZE[1]
    assert stats.mean < 5e-4                                      # prototype: ≈ 1e-4 at 512²
    assert stats.mean_levels == pytest.approx(255 * stats.mean)
    assert stats.p99 < 0.01 and stats.p99 <= stats.max
    assert stats.only_frame + stats.only_reference < 0.02 * stats.pixels   # the polygon's silhouette


@pytest.mark.parametrize("shading", ["pixel", "vertex", "flat"])
def test_error_falls_as_the_mesh_is_refined(shading):
    """Convergence under refinement.  The expected values are the same ``shade`` at exact points and
    normals, so this tests geometry (mesh, interpolation), not lighting."""
    coarse, medium, fine = (errors("sphere", r, shading).mean for r in (12, 24, 100))
    assert coarse > medium > fine
    assert fine < 0.5 * coarse


def test_per_pixel_beats_per_vertex_beats_flat():
    """The shading frequencies rank by error.  Both images come from the same ``shade``: a test of
    where each frequency evaluates it (geometry), not of the lighting."""
    for resolution in (24, 100):
        pixel, vertex, flat = (errors("sphere", resolution, sh).mean for sh in ("pixel", "vertex", "flat"))
        assert pixel < vertex < flat


def test_torus_converges_too():
    """As test_error_falls_as_the_mesh_is_refined, on the torus: geometry, not lighting."""
    coarse, fine = (errors("torus", r, "pixel", model="phong", size=(96, 96)).mean for r in (24, 96))
    assert fine < 0.5 * coarse and fine < 3e-3


def test_compare_counts_and_image():
    s = scene("sphere", 16)
    frame = ex.render(s, window_size=(50, 50))
    ref = reference(s, window_size=(50, 50))
    stats = compare(frame, ref)
    assert stats.error.shape == (50, 50) and (stats.error[~stats.mask] == 0).all()
    np.testing.assert_array_equal(stats.mask, frame.mask & ref.mask)
    np.testing.assert_allclose(stats.error[stats.mask], np.abs(frame.rgb - ref.rgb).mean(axis=2)[stats.mask])
    assert stats.only_reference > 0                               # the inscribed polygon is smaller
    assert compare(ref, ref).max == 0.0
    assert "levels" in stats.summary()
    with pytest.raises(ValueError, match="same size"):
        compare(frame, reference(s, window_size=(40, 50)))
    with pytest.raises(ValueError, match="Frame"):
        compare(frame, frame.rgb)


def test_the_module_names_are_callable_like_the_functions():
    import explorer.renderer.compare
    import explorer.renderer.reference  # noqa: F401  (binds ex.reference/ex.compare to the modules)

    s = scene("sphere", 8)
    assert ex.reference(s, window_size=(16, 16)).mask.any()
    assert ex.compare(ex.render(s, window_size=(16, 16)), ex.reference(s, window_size=(16, 16))).pixels > 0
