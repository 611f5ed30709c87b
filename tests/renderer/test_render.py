"""The renderer: what flat, per-vertex and per-pixel shading show, and the frame they return."""

import numpy as np
import pytest
import pyvista as pv

import explorer as ex
from explorer.renderer import bands
from explorer.renderer.render import Frame, PixelSample, Renderer, effective_material

SHADINGS = ("flat", "vertex", "pixel")
MATERIAL = ex.Material(color=(0.9, 0.6, 0.3), ka=0.1, kd=0.6, ks=0.3, shininess=40.0)


def sphere_scene(resolution=48, **kw):
    kw.setdefault("lights", (ex.PointLight((3, 3, 5)), ex.DirectionalLight((-1, 0.2, -1), intensity=0.5)))
    kw.setdefault("camera", ex.Camera(position=(0.4, 1.5, 4.5)))
    return ex.Scene(mesh=ex.MeshSpec("sphere", resolution), material=MATERIAL, **kw)


def shade_sample(frame, s):
    """Σ w_i·shade(p_i, n_i) with the frame's own scene, by the public ex.shade."""
    scene = frame.scene
    e = ex.shade(s.points, s.normals, effective_material(scene, frame.model), scene.lights,
                 model=frame.model, ambient=scene.ambient, **scene.view_kwargs())
    return s.weights @ e


@pytest.mark.parametrize("shading", SHADINGS)
def test_frame_shape_mask_and_background(shading):
    frame = ex.render(sphere_scene(), shading=shading, window_size=(96, 64))
    assert isinstance(frame, Frame)
    assert frame.rgb.shape == (64, 96, 3) and frame.rgb.dtype == np.float64
    assert frame.mask.shape == (64, 96) and frame.mask.dtype == bool
    assert frame.window_size == (96, 64) and frame.shading == shading and frame.model == "phong"
    assert (frame.rgb[~frame.mask] == 0).all()                  # background exactly 0
    assert (frame.rgb[frame.mask].sum(axis=1) > 0).all()        # ambient at least, everywhere on the mesh
    assert not frame.mask[0, 0] and frame.mask[32, 48]          # corner background, centre covered
    for stage in ("raster", "reconstruct", "shade", "total"):
        assert frame.timings[stage] >= 0
    assert frame.plan.model == "phong"


def test_sphere_coverage_is_the_projected_disc():
    # camera at distance 5 with a 30° field of view: the sphere's outline has angular radius asin(1/5)
    frame = ex.render(sphere_scene(96, camera=ex.Camera(position=(0, 0, 5))), window_size=(200, 200))
    radius_px = np.tan(np.arcsin(1 / 5)) / np.tan(np.radians(15)) * 100
    assert frame.mask.sum() == pytest.approx(np.pi * radius_px ** 2, rel=0.02)
    rows, cols = np.nonzero(frame.mask)
    assert rows.mean() == pytest.approx(99.5, abs=0.3) and cols.mean() == pytest.approx(99.5, abs=0.3)


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("viewer", ["local", "infinite"])
@pytest.mark.parametrize("model", ["phong", "blinn-phong"])
def test_pixel_sample_reproduces_the_pixel(shading, viewer, model):
    """A pixel's sample (its points, normals and weights) shaded again by ``ex.shade`` gives the
    pixel's colour.  The expected colour comes from the same core ``shade`` the renderer uses, so
    this tests the geometry — which points, normals and weights a pixel is made of, and that the
    probe and the image agree — not the lighting (that is tests/core/test_shading.py,
    tests/core/test_hard_cases.py and tests/core/test_properties.py, against values computed apart)."""
    scene = sphere_scene(24, viewer=viewer, view=ex.ViewOptions(blinn_exponent="matched"))
    frame = ex.render(scene, shading=shading, model=model, window_size=(80, 80))
    rng = np.random.default_rng(3)
    rows, cols = np.nonzero(frame.mask)
    for i in rng.choice(rows.size, 12, replace=False):
        s = frame.sample(int(rows[i]), int(cols[i]))
        assert isinstance(s, PixelSample)
        k = 3 if shading == "vertex" else 1
        assert s.points.shape == (k, 3) and s.normals.shape == (k, 3) and s.weights.shape == (k,)
        assert s.weights.sum() == pytest.approx(1.0)
        np.testing.assert_allclose(np.linalg.norm(s.normals, axis=1), 1.0)
        assert s.triangle == frame.ids[rows[i], cols[i]]
        np.testing.assert_allclose(shade_sample(frame, s), frame.rgb[rows[i], cols[i]], atol=1e-12)
    assert frame.sample(0, 0) is None                           # background
    with pytest.raises(ValueError, match="row, col"):
        frame.sample(80, 0)


def test_pixel_samples_lie_on_their_triangle():
    frame = ex.render(sphere_scene(24), shading="vertex", window_size=(64, 64))
    s = frame.sample(32, 32)
    tri = ex.build_mesh(frame.scene.mesh).faces.reshape(-1, 4)[s.triangle, 1:]
    np.testing.assert_allclose(s.points, np.asarray(ex.build_mesh(frame.scene.mesh).points)[tri])
    assert (s.weights > -1e-9).all()
    p = ex.render(frame.scene, shading="pixel", window_size=(64, 64)).sample(32, 32)
    np.testing.assert_allclose(p.points[0], s.weights @ s.points, atol=1e-12)   # same barycentrics


def test_flat_shading_is_constant_per_triangle():
    frame = ex.render(sphere_scene(16), shading="flat", window_size=(96, 96))
    ids = frame.ids[frame.mask]
    rgb = frame.rgb[frame.mask]
    for t in np.unique(ids)[:40]:
        same = rgb[ids == t]
        assert np.ptp(same, axis=0).max() == 0.0
    vertex = ex.render(frame.scene, shading="vertex", window_size=(96, 96))
    big = np.bincount(ids).argmax()
    assert np.ptp(vertex.rgb[frame.mask][ids == big], axis=0).max() > 0   # Gouraud varies inside


@pytest.mark.parametrize("shading", ["flat", "vertex", "pixel"])
def test_every_pixel_blends_its_samples_as_documented(shading):
    """The compiled blending equals numpy's Σ_j w_j·E_j, (w₀E₀ + w₁E₁) + w₂E₂, bit for bit at
    every covered pixel (flat: the face's colour; pixel: its own sample's colour, shaded in
    bands and written block by block); the background stays exactly 0.

    The colours E_j are the core's own (``shade_columns_models``, as the renderer calls it): this
    tests how the renderer spreads and writes them — geometry and bookkeeping — not the lighting."""
    from explorer.core.integrated import shade_columns_models

    renderer = Renderer(workers=2)
    try:
        scene = sphere_scene(20)
        # per pixel at 512²: ~120k covered pixels, two bands of two blocks each
        size = (512, 512) if shading == "pixel" else (120, 90)
        frame = renderer.render(scene, shading=shading, window_size=size)
        (raster,) = renderer._rasters.values()
        if shading == "pixel":
            assert raster.cover.pixel.size > 2 * bands.BAND_BLOCK   # each band has 2 blocks
        samples, cover = raster._samples[shading], raster.cover
        (e,) = shade_columns_models([scene.plan("phong")], samples.points, samples.normals)
        if shading == "pixel":
            expected = e
        elif shading == "flat":
            expected = e[samples.corners[cover.local][:, 0]]
        else:
            corners = samples.corners[cover.local]
            w1, w2 = samples.weights
            w0 = (1.0 - w1) - w2
            expected = (e[corners[:, 0]] * w0[:, None] + e[corners[:, 1]] * w1[:, None]) \
                + e[corners[:, 2]] * w2[:, None]
        rgb = frame.rgb.reshape(-1, 3)
        assert np.array_equal(rgb[cover.pixel], expected)
        assert (np.delete(rgb, cover.pixel, axis=0) == 0).all()
    finally:
        renderer.close()


def coarse_plane_scene(**kw):
    # the classic: 2 triangles, a point light close above the middle, the highlight between vertices
    kw.setdefault("lights", (ex.PointLight((0.0, 0.0, 0.6)),))
    kw.setdefault("camera", ex.Camera(position=(0, 0, 6), view_angle=45))
    return ex.Scene(mesh=ex.MeshSpec("plane", 1), material=ex.Material(color=(0.5, 0.5, 0.5), ka=0.1,
                                                                       kd=0.4, ks=0.5, shininess=100),
                    **kw)


def test_per_vertex_misses_the_highlight_per_pixel_shows_it():
    scene = coarse_plane_scene()
    size = (101, 101)
    pixel = ex.render(scene, shading="pixel", window_size=size)
    vertex = ex.render(scene, shading="vertex", window_size=size)
    flat = ex.render(scene, shading="flat", window_size=size)
    centre = pixel.sample(50, 50).points[0]
    exact = ex.shade(centre[None], np.array([[0.0, 0.0, 1.0]]), scene.material, scene.lights,
                     eye=scene.camera.position)[0]
    np.testing.assert_allclose(pixel.rgb[50, 50], exact, atol=1e-9)
    assert pixel.rgb[50, 50].min() > 0.6                        # E_s at its peak
    assert vertex.rgb[50, 50].max() < 0.2                       # corners are dark: no highlight at all
    assert vertex.rgb[vertex.mask].max() < 0.3
    assert pixel.rgb[pixel.mask].max() > 3 * vertex.rgb[vertex.mask].max()
    assert np.ptp(flat.rgb[flat.mask], axis=0).max() < 0.2      # two faces, two colours


@pytest.mark.parametrize("shading", SHADINGS)
def test_plane_lit_from_behind_is_lit_on_its_back(shading):
    # pv.Plane's normals point to +z; camera and light both on the −z side
    back = coarse_plane_scene(camera=ex.Camera(position=(0, 0, -6), view_angle=45),
                              lights=(ex.DirectionalLight((0, 0, 1)),))
    back = back.with_(material=back.material.with_(ks=0.0))
    frame = ex.render(back, shading=shading, window_size=(64, 64))
    ambient = 0.1 * 0.5
    assert frame.rgb[32, 32, 0] == pytest.approx(ambient + 0.4 * 0.5, abs=1e-9)   # E_a + E_d, n·l = 1
    s = frame.sample(32, 32)
    np.testing.assert_allclose(s.normals, np.tile([0.0, 0.0, -1.0], (len(s.weights), 1)), atol=1e-12)
    # the light on the other side: only the ambient term reaches the camera's side
    dark = ex.render(back.with_(lights=(ex.DirectionalLight((0, 0, -1)),)), shading=shading,
                     window_size=(64, 64))
    assert dark.rgb[32, 32, 0] == pytest.approx(ambient, abs=1e-9)


@pytest.mark.parametrize("shading", SHADINGS)
def test_camera_inside_the_mesh_gives_a_frame_not_an_error(shading):
    inside = sphere_scene(camera=ex.Camera(position=(0, 0, 0.1), focal_point=(0, 0, -1)))
    frame = ex.render(inside, shading=shading, window_size=(48, 48))
    assert frame.rgb.shape == (48, 48, 3) and frame.rgb.dtype == np.float64
    assert frame.mask.shape == (48, 48) and frame.mask.dtype == bool
    assert frame.window_size == (48, 48) and frame.shading == shading
    assert np.isfinite(frame.rgb).all()
    assert (frame.rgb[~frame.mask] == 0).all()                  # background exactly 0
    ambient = 0.1 * np.array(MATERIAL.color)                    # E_a at least wherever it sees the mesh
    assert (frame.rgb[frame.mask] >= ambient - 1e-12).all()
    assert frame.sample(24, 24) is None or frame.mask[24, 24]


@pytest.mark.parametrize("shading", SHADINGS)
def test_camera_inside_the_sphere_sees_its_inside_as_the_reference_does(shading):
    """reference.py: normals turned towards the camera, "a camera inside the sphere sees its
    inside" — every pixel, lit by E_a at least.  The renderer should agree with it."""
    inside = sphere_scene(camera=ex.Camera(position=(0, 0, 0.1), focal_point=(0, 0, -1)))
    ref = ex.reference(inside, window_size=(48, 48))
    assert ref.mask.all()                                       # the reference: the inside, everywhere
    frame = ex.render(inside, shading=shading, window_size=(48, 48))
    assert frame.mask.mean() > 0.99
    assert ex.compare(frame, ref).mean < 0.05


@pytest.mark.parametrize("shading", SHADINGS)
def test_mesh_behind_the_camera_gives_an_empty_frame(shading):
    behind = sphere_scene(camera=ex.Camera(position=(0, 0, 5), focal_point=(0, 0, 10)))
    frame = ex.render(behind, shading=shading, window_size=(48, 48))
    assert not frame.mask.any() and (frame.rgb == 0).all()
    assert frame.sample(24, 24) is None
    half = sphere_scene(camera=ex.Camera(position=(0, 0, 0), focal_point=(0, 0, 1)))
    assert ex.render(half, shading=shading, window_size=(48, 48)).rgb.shape == (48, 48, 3)


@pytest.mark.parametrize("shading", SHADINGS)
def test_parallel_projection_and_infinite_viewer(shading):
    camera = ex.Camera(position=(0, 0, 5), parallel_projection=True, parallel_scale=1.25)
    scene = sphere_scene(32, camera=camera, viewer="infinite")
    frame = ex.render(scene, shading=shading, window_size=(100, 100))
    assert frame.mask.sum() == pytest.approx(np.pi * 40 ** 2, rel=0.03)   # radius 1 of half-height 1.25
    assert frame.plan.viewer == "infinite"
    s = frame.sample(50, 50)
    np.testing.assert_allclose(shade_sample(frame, s), frame.rgb[50, 50], atol=1e-12)


def test_a_300k_triangle_mesh_renders_with_exact_ids():
    scene = sphere_scene().with_(mesh=ex.MeshSpec("icosphere", 7))        # 327 680 triangles
    renderer = Renderer()
    try:
        frame = renderer.render(scene, shading="pixel", window_size=(256, 256))
        assert frame.ids.max() > 2 ** 16                        # the third colour byte is used
        # every decoded id is the triangle the pixel's ray really crosses: barycentrics in [0, 1]
        (raster,) = renderer._rasters.values()
        assert raster.table.n_triangles == 327680
        rec = raster._reconstruction
        w_min = np.minimum(np.minimum(rec.w0, rec.w1), rec.w2)
        # only ties on shared edges (VTK's sub-pixel precision, triangles < 1 px here) fall outside
        assert (w_min < -1e-6).mean() < 0.01 and w_min.min() > -0.1
    finally:
        renderer.close()
    ref = ex.reference(scene, window_size=(256, 256))
    assert ex.compare(frame, ref).mean < 1e-4


def test_render_models_share_the_raster():
    renderer = Renderer()
    try:
        frames = renderer.render_models(sphere_scene(24), ("phong", "blinn-phong"), "pixel", (64, 64))
        assert set(frames) == {"phong", "blinn-phong"}
        assert renderer.counters["raster"] == 1 and renderer.counters["reconstruct"] == 1
        assert renderer.counters["shade"] == 2
        assert (frames["phong"].mask == frames["blinn-phong"].mask).all()
        assert not np.allclose(frames["phong"].rgb, frames["blinn-phong"].rgb)
        assert frames["blinn-phong"].plan.model == "blinn-phong"
    finally:
        renderer.close()


def test_defaults_come_from_the_scene_view():
    scene = sphere_scene(16, view=ex.ViewOptions(shading="vertex", models=("blinn-phong",), size=(40, 30)))
    frame = ex.render(scene)
    assert (frame.shading, frame.model, frame.window_size, frame.rgb.shape) == \
        ("vertex", "blinn-phong", (40, 30), (30, 40, 3))


def test_a_pyvista_mesh_and_a_pyvista_camera():
    pl = pv.Plotter(off_screen=True)
    pl.camera.position, pl.camera.focal_point, pl.camera.up = (0, 0, 3), (0, 0, 0), (0, 1, 0)
    cube = pv.Cube()
    cube.clear_data()            # pv.Cube() carries smooth corner normals; without, they are computed
    scene = ex.Scene(mesh=cube, material=MATERIAL, lights=(ex.DirectionalLight((0, 0, -1)),),
                     camera=pl.camera, viewer="infinite")
    pl.close()
    frame = ex.render(scene, shading="vertex", window_size=(64, 64))
    # the cube's front face is flat-faced: one colour, E_a + E_d + E_s with n·l = r·v = 1
    expected = 0.1 * np.array(MATERIAL.color) + 0.6 * np.array(MATERIAL.color) + 0.3
    np.testing.assert_allclose(frame.rgb[32, 32], expected, atol=1e-9)
    np.testing.assert_allclose(frame.rgb[20, 40], expected, atol=1e-9)


def test_effective_material_matched_exponent():
    scene = sphere_scene(view=ex.ViewOptions(blinn_exponent="matched"))
    assert effective_material(scene, "phong") == scene.material
    h = effective_material(scene, "blinn-phong").shininess
    assert h == pytest.approx(ex.matched_blinn_exponent(MATERIAL.shininess))
    assert effective_material(scene.with_(view=ex.ViewOptions()), "blinn-phong") == scene.material


@pytest.mark.parametrize("kwargs, message", [
    ({"shading": "gouraud"}, "shading"),
    ({"model": "cook-torrance"}, "model"),
    ({"window_size": (0, 10)}, "window_size"),
    ({"window_size": (10,)}, "window_size"),
])
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ex.render(sphere_scene(8), **kwargs)


@pytest.mark.parametrize("mesh, message", [
    (pv.PolyData(), "empty"),
    (pv.Line(), "no surface cells"),
    (pv.PolyData(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0.0]]), faces=[3, 0, 1, 2]).copy(), None),
])
def test_bad_meshes_through_render(mesh, message):
    scene = sphere_scene().with_(mesh=mesh)
    if message is None:                                         # one triangle is a fine mesh
        assert ex.render(scene, window_size=(32, 32)).mask.any()
        mesh.points[1] = np.nan
        mesh.Modified()
        message = "NaN"
    with pytest.raises(ValueError, match=message):
        ex.render(scene, window_size=(32, 32))


def test_to_uint8_clamp_tonemap_and_clipped():
    bright = sphere_scene(32, lights=(ex.PointLight((2, 2, 5), intensity=3.0),))
    frame = ex.render(bright, window_size=(64, 64))
    assert frame.clipped.any() and not frame.clipped[~frame.mask].any()
    np.testing.assert_array_equal(frame.clipped, frame.mask & (frame.rgb > 1).any(axis=2))
    clamp = frame.to_uint8("clamp")
    assert clamp.dtype == np.uint8 and clamp.shape == (64, 64, 3)
    np.testing.assert_array_equal(clamp, np.rint(np.clip(frame.rgb, 0, 1) * 255).astype(np.uint8))
    tone = frame.to_uint8("tonemap")
    assert tone.max() == 255 and (tone[~frame.mask] == 0).all()
    w = frame.rgb[frame.mask].max()
    e = frame.rgb
    np.testing.assert_array_equal(tone, np.rint(np.clip(e * (1 + e / w ** 2) / (1 + e), 0, 1) * 255))
    assert (tone[frame.clipped].astype(int) <= 255).all()
    order = np.argsort(e[frame.mask][:, 0])                     # monotone: brighter stays brighter
    assert (np.diff(tone[frame.mask][order, 0].astype(int)) >= 0).all()
    dim = ex.render(sphere_scene(32, lights=(ex.PointLight((2, 2, 5), intensity=0.5),)), window_size=(64, 64))
    assert not dim.clipped.any()
    np.testing.assert_array_equal(dim.to_uint8("tonemap"), dim.to_uint8("clamp"))   # W = 1: identity
    with pytest.raises(ValueError, match="display"):
        frame.to_uint8("gamma")


def test_closed_meshes_wound_either_way_render_alike():
    from explorer.renderer.reconstruct import triangle_table

    sphere = pv.Sphere(theta_resolution=24, phi_resolution=24)
    faces = np.asarray(sphere.faces).reshape(-1, 4)[:, [0, 3, 2, 1]]     # every triangle reversed
    inward = pv.PolyData(sphere.points, faces=faces.ravel())
    inward.point_data["Normals"] = sphere.point_data["Normals"]          # the same (outward) normals
    assert triangle_table(ex.build_mesh(sphere)).cull == "back"
    assert triangle_table(ex.build_mesh(inward)).cull == "front"        # culling follows the winding
    assert triangle_table(ex.build_mesh("plane")).cull == "none"        # open: never culled
    scenes = [sphere_scene().with_(mesh=m) for m in (sphere, inward)]
    for shading in SHADINGS:
        a, b = (ex.render(s, shading=shading, window_size=(64, 64)) for s in scenes)
        np.testing.assert_array_equal(a.mask, b.mask)
        np.testing.assert_allclose(a.rgb, b.rgb, atol=1e-6)
