"""The UI's slider path: what a Renderer reuses between two scenes, and calls from other threads."""

from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np
import pytest
import pyvista as pv

import explorer as ex
from explorer.renderer.render import Renderer

SIZE = (64, 48)


@pytest.fixture
def renderer():
    r = Renderer(max_meshes=2, max_rasters=3)
    yield r
    r.close()


def scene(**kw):
    kw.setdefault("mesh", ex.MeshSpec("sphere", 24))
    kw.setdefault("lights", (ex.PointLight((2, 3, 4)),))
    return ex.Scene(**kw)


@pytest.mark.parametrize("shading", ["flat", "vertex", "pixel"])
def test_material_light_and_ambient_changes_only_reshade(renderer, shading):
    s = scene()
    first = renderer.render(s, shading=shading, window_size=SIZE)
    assert first.timings["raster"] > 0
    counts = dict(renderer.counters)
    changed = [s.with_(material=s.material.with_(ks=0.9, shininess=5.0)),
               s.with_(lights=(ex.PointLight((-2, 1, 4), color=(1, 0.5, 0.5)),)),
               s.with_(ambient=ex.AmbientLight(intensity=0.3)),
               s.with_(viewer="infinite")]
    for other in changed:
        frame = renderer.render(other, shading=shading, window_size=SIZE)
        assert frame.timings["raster"] == 0.0 and frame.timings["reconstruct"] == 0.0
        assert not np.array_equal(frame.rgb, first.rgb)       # it did re-shade
    assert renderer.counters["raster"] == counts["raster"]
    assert renderer.counters["reconstruct"] == counts["reconstruct"]
    assert renderer.counters["mesh"] == counts["mesh"] == 1
    assert renderer.counters["shade"] == counts["shade"] + len(changed)


def test_a_re_rendered_scene_equals_a_fresh_render(renderer):
    s = scene()
    renderer.render(s, window_size=SIZE)
    again = renderer.render(s.with_(material=s.material.with_(kd=0.2)), window_size=SIZE)
    fresh = Renderer()
    try:
        np.testing.assert_array_equal(again.rgb, fresh.render(again.scene, window_size=SIZE).rgb)
    finally:
        fresh.close()


def test_moving_the_camera_rasterizes_again_but_keeps_the_mesh(renderer):
    s = scene()
    renderer.render(s, window_size=SIZE)
    moved = renderer.render(s.with_(camera=s.camera.with_(position=(1, 0, 5))), window_size=SIZE)
    assert renderer.counters["raster"] == 2 and renderer.counters["mesh"] == 1
    assert moved.timings["raster"] > 0
    renderer.render(s, window_size=SIZE)                      # back to the first camera: cached
    assert renderer.counters["raster"] == 2
    renderer.render(s, window_size=(32, 32))                  # another size: a new buffer
    assert renderer.counters["raster"] == 3


def test_shading_frequencies_share_one_visibility_buffer(renderer):
    s = scene()
    for shading in ("pixel", "vertex", "flat"):
        renderer.render(s, shading=shading, window_size=SIZE)
    assert renderer.counters["raster"] == 1 and renderer.counters["reconstruct"] == 1


def test_caches_are_bounded(renderer):
    for res in (8, 12, 16, 20):
        renderer.render(scene(mesh=ex.MeshSpec("sphere", res)), window_size=SIZE)
    assert len(renderer._meshes) <= 2 and len(renderer._rasters) <= 3
    renderer.render(scene(mesh=ex.MeshSpec("sphere", 8)), window_size=SIZE)   # evicted: built again
    assert renderer.counters["mesh"] == 5


def test_cached_visibility_buffers_are_bounded_in_pixels():
    big = Renderer(max_rasters=10)
    try:
        s = scene()
        for x in (0.0, 0.5, 1.0):                               # 1024² buffers: one at a time fits
            big.render(s.with_(camera=s.camera.with_(position=(x, 0.0, 5.0))), window_size=(1024, 1024))
        assert len(big._rasters) == 1
        for x in (0.0, 0.5, 1.0):
            big.render(s.with_(camera=s.camera.with_(position=(x, 0.0, 5.0))), window_size=SIZE)
        assert len(big._rasters) == 4                           # small ones are kept
    finally:
        big.close()


def test_pyvista_meshes_are_cached_by_identity_and_modification(renderer):
    mesh = pv.Sphere(theta_resolution=16, phi_resolution=16)
    s = scene(mesh=mesh)
    a = renderer.render(s, window_size=SIZE)
    renderer.render(s.with_(material=s.material.with_(ks=0.0)), window_size=SIZE)
    assert renderer.counters["mesh"] == 1 and renderer.counters["raster"] == 1
    mesh.translate((0.3, 0, 0), inplace=True)                  # modified in place: rebuilt
    b = renderer.render(s, window_size=SIZE)
    assert renderer.counters["mesh"] == 2
    assert not np.array_equal(a.mask, b.mask)


def test_render_from_worker_threads(renderer):
    s = scene()
    main = renderer.render(s, window_size=SIZE)
    variants = [s.with_(material=s.material.with_(kd=k)) for k in (0.1, 0.3, 0.5, 0.7)]
    variants += [s.with_(camera=s.camera.with_(position=(x, 0.0, 5.0))) for x in (0.5, 1.0)]
    with ThreadPoolExecutor(max_workers=3) as pool:
        frames = list(pool.map(lambda sc: renderer.render(sc, window_size=SIZE), variants))
    for sc, frame in zip(variants, frames, strict=True):
        assert frame.scene is sc and frame.mask.any()
    np.testing.assert_array_equal(frames[0].mask, main.mask)
    # the shared module-level renderer works from a thread too
    with ThreadPoolExecutor(max_workers=1) as pool:
        assert pool.submit(ex.render, s, window_size=SIZE).result().mask.any()


@pytest.mark.parametrize(("raster", "prefix"), [("vtk", "explorer-vtk"), ("numba", "explorer-zbuffer")])
def test_renderers_dropped_without_close_release_their_threads(raster, prefix):
    import gc
    import threading

    def raster_threads():
        return {t for t in threading.enumerate() if t.name.startswith(prefix)}

    for _ in range(3):
        before = raster_threads()
        r = Renderer(raster=raster)
        r.render(scene(), window_size=SIZE)
        (mine,) = raster_threads() - before                    # this renderer's rasteriser thread
        del r
        gc.collect()
        mine.join(timeout=2.0)                                 # it ends after freeing the window
        assert not mine.is_alive()


# --- re-colouring: a change of colours only re-uses the term weights ---------------------------

def _recolour_scene():
    return scene(lights=(ex.PointLight((2, 3, 4), attenuation=(1, 0.2, 0.05)),
                         ex.PointLight((-3, 1, 3), attenuation=(2, 0, 0)),
                         ex.DirectionalLight((-1, -0.5, -1), intensity=0.5)),
                 material=ex.Material(shininess=30.0),
                 view=ex.ViewOptions(blinn_exponent="matched"))


def _colour_changes(s):
    m, (a, b, c) = s.material, s.lights
    return {"k_d": s.with_(material=m.with_(kd=0.25)),
            "k_a": s.with_(material=m.with_(ka=0.3)),
            "k_s": s.with_(material=m.with_(ks=0.7)),
            "C_d": s.with_(material=m.with_(color=(0.2, 0.9, 0.4))),
            "C_s": s.with_(material=m.with_(specular_color=(1.0, 0.8, 0.2))),
            "I_a": s.with_(ambient=ex.AmbientLight(color=(0.5, 0.5, 1.0), intensity=0.4)),
            "light intensity": s.with_(lights=(a.with_(intensity=0.3), b, c)),
            "light colour": s.with_(lights=(a, b, c.with_(color=(1.0, 0.2, 0.2)))),
            "constant c1": s.with_(lights=(a, b.with_(attenuation=(3, 0, 0)), c))}


def _geometry_changes(s):
    m, (a, b, c) = s.material, s.lights
    return {"h": s.with_(material=m.with_(shininess=31.0)),
            "Fresnel": s.with_(material=m.with_(fresnel=True)),
            "k_s to 0": s.with_(material=m.with_(ks=0.0)),
            "light position": s.with_(lights=(a.with_(position=(2, 3, 4.5)), b, c)),
            "light direction": s.with_(lights=(a, b, c.with_(direction=(-1, -0.4, -1)))),
            "attenuation c3": s.with_(lights=(a.with_(attenuation=(1, 0.2, 0.06)), b, c)),
            "light off": s.with_(lights=(a, b.with_(enabled=False), c)),
            "viewer": s.with_(viewer="infinite"),
            "Blinn exponent": s.with_(view=replace(s.view, blinn_exponent="same"))}


@pytest.mark.parametrize("shading", ["flat", "vertex", "pixel"])
def test_a_colour_change_recolours_with_the_same_weights_and_equals_a_fresh_render(renderer, shading):
    """k_a, k_d, k_s (no Fresnel), C_d, C_s, I_a, a light's colour or intensity, a constant
    attenuation's c1: the renderer re-uses the term weights (no "weights" work, its time 0) —
    and the frames equal, bit for bit, those of a renderer that shades everything afresh."""
    s = _recolour_scene()
    fresh = Renderer(workers=1)
    try:
        renderer.render_models(s, shading=shading, window_size=SIZE)
        for name, other in _colour_changes(s).items():
            before = renderer.counters["weights"]
            frames = renderer.render_models(other, shading=shading, window_size=SIZE)
            assert renderer.counters["weights"] == before, name
            expected = fresh.render_models(other, shading=shading, window_size=SIZE)
            for model, frame in frames.items():
                assert frame.timings["weights"] == 0.0, name
                assert np.array_equal(frame.rgb, expected[model].rgb), (name, model)
    finally:
        fresh.close()


@pytest.mark.parametrize("shading", ["vertex", "pixel"])
def test_a_change_of_the_lightings_geometry_computes_the_weights_again(renderer, shading):
    """h, Fresnel, k_s = 0 (no E_s), a light moved, turned or switched off, its distance
    compensation, the viewer, Blinn's exponent: new weights, equal to a fresh render."""
    s = _recolour_scene()
    fresh = Renderer(workers=1)
    try:
        renderer.render_models(s, shading=shading, window_size=SIZE)
        for name, other in _geometry_changes(s).items():
            renderer.render_models(s, shading=shading, window_size=SIZE)          # back to s
            before = renderer.counters["weights"]
            frames = renderer.render_models(other, shading=shading, window_size=SIZE)
            assert renderer.counters["weights"] == before + 1, name
            expected = fresh.render_models(other, shading=shading, window_size=SIZE)
            for model, frame in frames.items():
                assert frame.timings["weights"] > 0.0, name
                assert np.array_equal(frame.rgb, expected[model].rgb), (name, model)
    finally:
        fresh.close()


def test_weights_are_not_reused_across_cameras_or_shadings(renderer):
    s = _recolour_scene()
    renderer.render(s, shading="pixel", window_size=SIZE)
    before = renderer.counters["weights"]
    renderer.render(s.with_(material=s.material.with_(kd=0.3)), shading="vertex", window_size=SIZE)
    moved = s.with_(camera=s.camera.with_(position=(0.1, 0.2, 5.0)))
    renderer.render(moved.with_(material=s.material.with_(kd=0.3)), shading="vertex", window_size=SIZE)
    assert renderer.counters["weights"] == before + 2


@pytest.mark.parametrize("shading", ["vertex", "pixel"])
def test_a_frame_too_large_to_keep_its_weights_is_shaded_block_by_block_the_same(monkeypatch, shading):
    import explorer.renderer.render as render_module

    s = _recolour_scene()
    kept = Renderer()
    unkept = Renderer()
    try:
        scenes = (s, _colour_changes(s)["k_d"])
        kept_frames = [kept.render_models(other, shading=shading, window_size=SIZE) for other in scenes]
        assert "weights" in kept_frames[0]["phong"].timings
        monkeypatch.setattr(render_module, "MAX_CACHED_WEIGHT_BYTES", 0)
        for other, expected in zip(scenes, kept_frames, strict=True):
            before = unkept.counters["weights"]
            frames = unkept.render_models(other, shading=shading, window_size=SIZE)
            assert unkept.counters["weights"] == before + 1      # nothing kept: computed again
            for model, frame in frames.items():
                assert "weights" not in frame.timings
                assert np.array_equal(frame.rgb, expected[model].rgb)
    finally:
        kept.close()
        unkept.close()
