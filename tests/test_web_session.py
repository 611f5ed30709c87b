"""What the page does, without a browser: explorer.web.session and explorer.web.files on real renders."""

from __future__ import annotations

import base64
import io

import numpy as np
import pytest
from PIL import Image

import explorer as ex
from explorer.web import files
from explorer.web.session import Session
from explorer.web.state import StateError, state_from_scene

SIZE = (64, 64)


def small_scene(**changes) -> ex.Scene:
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=24), lights=(ex.PointLight(position=(2, 2, 4)),),
                     view=ex.ViewOptions(size=SIZE))
    return scene.with_(**changes) if changes else scene


class Page:
    """A session plus everything it published, as a page would hold it."""

    def __init__(self, scene: ex.Scene | None = None) -> None:
        self.values: dict = {}
        self.session = Session(scene or small_scene(), publish=self.values.update)
        self.values.update(self.session.state())

    def change(self, **changes):
        self.values.update(changes)
        updates = self.session.on_change(dict(self.values), set(changes))
        self.values.update(updates)
        return updates

    def settle(self):
        assert self.session.worker.wait_idle(60)
        return self.values

    def pixels(self, key="img_phong") -> np.ndarray:
        url = self.settle()[key]
        assert url.startswith("data:image/jpeg;base64,")
        return np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB"))


@pytest.fixture
def page():
    p = Page()
    p.session.request_render()
    p.settle()
    yield p
    p.session.close()


def test_garbage_is_refused_the_scene_kept_and_the_controls_restored(page):
    before, frames = page.session.scene, page.session.worker.completed
    updates = page.change(ks="lots")
    assert "k_s (specular coefficient)" in updates["error"] and "'lots'" in updates["error"]
    assert updates["ks"] == before.material.ks                    # the control is set back
    assert page.session.scene == before
    page.settle()
    assert page.session.worker.completed == frames                # nothing was rendered


def test_a_slider_change_renders_new_views_and_clears_the_error(page):
    page.change(ks="lots")
    old = page.pixels()
    updates = page.change(ks=0.0)
    assert updates["error"] == ""
    assert page.session.scene.material.ks == 0.0
    assert not np.array_equal(page.pixels(), old)
    assert page.values["time_phong"].endswith("ms") and "shade" in page.values["time_phong"]
    assert any("E_s" not in line for line in page.values["plan_phong"])


def test_log_slider_of_h_and_blinn_factor(page):
    updates = page.change(h_log=2.0)
    assert updates["h"] == 100.0 and page.session.scene.material.shininess == 100.0
    assert "× h" in updates["blinn_factor"]
    page.change(h=500.0)
    assert page.values["h_log"] == pytest.approx(np.log10(500), abs=1e-3)


def test_consistency_lock_sum_to_one_and_kd_ks_constant(page):
    """The rules hold exactly, not just to display precision: with k_a + k_d + k_s = 1.0000005
    a fully lit pixel would overflow by a hair and be marked clipped."""
    page.change(lock="sum-to-one")
    m = page.session.scene.material
    assert m.ka + m.kd + m.ks == 1.0
    for kd in (0.8, 1 / 3, 0.123456789):
        page.change(kd=kd)
        m = page.session.scene.material
        assert m.kd == kd and m.ka + m.kd + m.ks == 1.0
    page.change(lock="kd+ks-constant")
    total = m.kd + m.ks
    for ks in (0.05, 2 / 7):
        page.change(ks=ks)
        m = page.session.scene.material
        assert m.ks == ks and m.kd + m.ks == total


def test_orbit_zoom_reset_move_the_camera(page):
    home = page.session.scene.camera
    page.session.orbit(40, 0)
    assert page.session.scene.camera != home
    assert "error" in page.session.orbit("far", 0)
    page.session.zoom(-300)
    page.session.reset_camera()
    assert page.session.scene.camera == home


def test_probe_equals_the_rendered_pixel_and_the_core(page):
    page.settle()
    updates = page.session.probe("phong", 32, 30)
    probe = updates["probe"]
    frame = page.session.frames["phong"]
    assert np.allclose(probe["total"], frame.rgb[32, 30], rtol=1e-9, atol=1e-12)
    sample = probe["samples"][0]
    scene = page.session.scene
    expected = ex.shade(np.array([sample["point"]]), np.array([sample["normal"]]), scene.material,
                        scene.lights, ambient=scene.ambient, **scene.view_kwargs())[0]
    assert np.allclose(probe["total"], expected, rtol=1e-9)
    assert "error" in page.session.probe("phong", 64, 0)
    assert page.session.probe("blinn", 0, 0)["probe"]["background"]


def test_add_and_remove_lights(page):
    updates = page.session.add_light()
    assert updates["n_lights"] == 2 and len(page.session.scene.lights) == 2
    page.session.remove_light(0)
    assert len(page.session.scene.lights) == 1
    assert "error" in page.session.remove_light(3)


def test_screenshot_embeds_the_scene_and_renders_again_identically(page):
    page.change(show_diff=True)
    page.settle()
    png = files.screenshot_png(page.session.frames, **page.session.options)
    from explorer.export.cli import render_frames
    from explorer.export.compose import caption_for, side_by_side
    from explorer.export.pngmeta import read_embedded

    scene, options = read_embedded(png)
    assert scene == page.session.scene and options["diff"] is True
    again = side_by_side(render_frames(scene), display=scene.view.display, diff=True,
                         caption=caption_for(scene), mark_clipped=options["mark_clipped"])
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(png)).convert("RGB")), np.asarray(again))


def test_scene_files_and_links_in_and_out(page):
    text = files.scene_toml(small_scene(viewer="infinite"))
    scene = files.scene_from_upload({"name": "s.toml", "content": text.encode()})
    assert scene.viewer == "infinite"
    page.session.apply_scene(scene)
    assert page.session.scene == scene and page.session.state()["viewer"] == "infinite"
    link = "?scene=" + page.session.state()["share_param"]
    assert files.scene_from_link(link) == scene
    assert files.scene_from_link("") is None
    for bad in ({"name": "s.toml", "content": b"[material]\nks = 7"},
                {"name": "x.png", "content": b"\xff\xfe"},
                {"name": "big.toml", "content": b"#" * (files.MAX_SCENE_BYTES + 1)}, "not a file"):
        with pytest.raises(StateError):
            files.scene_from_upload(bad)
    with pytest.raises(StateError, match="link"):
        files.scene_from_link("?scene=!!!")


def test_mesh_upload_checked_bad_file_changes_nothing(tmp_path, page):
    import pyvista as pv

    before = page.session.scene
    for name, content, reason in (("evil.py", b"import os", "not accepted"),
                                  ("broken.stl", b"solid x\nthis is not a mesh\n", "cannot be used"),
                                  ("huge.stl", b"0" * (files.MAX_MESH_BYTES + 1), "limit")):
        with pytest.raises(StateError, match=reason):
            path, shown = files.save_mesh_upload({"name": name, "content": content})
            files.check_mesh_file(path, shown)
    assert page.session.scene == before
    stl = tmp_path / "ball.stl"
    pv.Icosphere(nsub=2).save(stl)
    path, shown = files.save_mesh_upload({"name": "ball.stl", "content": stl.read_bytes()})
    spec = files.check_mesh_file(path, shown)
    updates = page.session.use_mesh(spec, shown)
    assert updates["mesh_name"] == "file" and updates["mesh_file_name"] == "ball.stl"
    assert page.session.scene.mesh.path == path
    assert page.pixels().max() > 0


def test_state_of_a_session_is_what_the_scene_says():
    page = Page(small_scene(material=ex.Material(ks=0.7)))
    try:
        assert page.values["ks"] == 0.7
        assert {k: page.values[k] for k in state_from_scene(page.session.scene)} \
            == state_from_scene(page.session.scene)
    finally:
        page.session.close()
