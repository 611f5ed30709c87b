"""What the page does, without a browser: explorer.web.session (session, files) on real
renders."""

from __future__ import annotations

import base64
import io

import numpy as np
import pytest
from helpers.session import Page, small_scene
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

import explorer as ex
from explorer.core import limits
from explorer.web.session import files
from explorer.web.session.session import OPTION_KEYS
from explorer.web.session.state import LOCKS, SCENE_KEYS, StateError, scene_from_state, state_from_scene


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
    assert any("E_s" in line for line in page.values["plan_a"])     # k_s > 0: the plan has E_s
    updates = page.change(ks=0.0)
    assert updates["error"] == ""
    assert page.session.scene.material.ks == 0.0
    assert not np.array_equal(page.pixels(), old)
    assert page.values["time_a"].endswith("ms") and "shade" in page.values["time_a"]
    # k_s = 0: the shown plan drops E_s from its terms and from every light (no line names it)
    plan_lines = page.values["plan_a"]
    assert plan_lines[0].startswith("model: phong; terms: ") and "E_d" in plan_lines[0]
    assert not any("E_s" in line for line in plan_lines), plan_lines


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
    updates = page.session.probe("a", 32, 30)
    probe = updates["probe"]
    frame = page.session.frames["phong"]
    assert np.allclose(probe["total"], frame.rgb[32, 30], rtol=1e-9, atol=1e-12)
    sample = probe["samples"][0]
    scene = page.session.scene
    expected = ex.shade(np.array([sample["point"]]), np.array([sample["normal"]]), scene.material,
                        scene.lights, ambient=scene.ambient, **scene.view_kwargs())[0]
    assert np.allclose(probe["total"], expected, rtol=1e-9)
    assert "error" in page.session.probe("a", 64, 0)
    assert page.session.probe("b", 0, 0)["probe"]["background"]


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
    link = "?scene=" + page.session.share_param()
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


# --- mesh files and the page: opaque ids, never a server path (issue 12, items 3 and 6) ----------

def _link(scene: ex.Scene) -> str:
    from explorer.io.scenelink import scene_to_url_param

    return "?scene=" + scene_to_url_param(scene)


def _unpacked(param: str) -> str:
    import zlib

    return zlib.decompress(base64.urlsafe_b64decode(param + "=" * (-len(param) % 4))).decode()


def _upload(tmp_path, name: str, mesh=None) -> tuple[str, str]:
    import pyvista as pv

    source = tmp_path / f"source{name[name.rindex('.'):]}"
    (mesh if mesh is not None else pv.Icosphere(nsub=1)).save(source)
    return files.save_mesh_upload({"name": name, "content": source.read_bytes()})


def test_a_scene_from_the_page_may_not_name_a_server_file_nor_tell_if_it_exists(tmp_path, monkeypatch):
    import builtins
    import os

    import pyvista as pv

    secret = tmp_path / "secret.stl"
    pv.Sphere().save(secret)
    paths = ["/etc/hostname", str(secret), str(tmp_path / "missing.stl"), "secret.stl", "~/x.stl"]
    files.scene_from_upload({"name": "s.toml", "content": b"[mesh]\nname = 'cube'\n"})   # lazy imports
    files.scene_from_link(_link(small_scene()))
    touched = []

    def spy(real):
        def wrapper(file, *args, **kwargs):
            touched.append(str(file))
            return real(file, *args, **kwargs)
        return wrapper

    for owner, attr in ((os, "stat"), (os, "lstat"), (os, "open"), (builtins, "open"), (io, "open")):
        monkeypatch.setattr(owner, attr, spy(getattr(owner, attr)))
    messages = set()
    links = [_link(ex.Scene(mesh=ex.MeshSpec(path=path))) for path in paths]
    for path, link in zip(paths, links, strict=True):
        with pytest.raises(StateError) as from_file:
            files.scene_from_upload({"name": "s.toml", "content": f"[mesh]\npath = '{path}'\n".encode()})
        with pytest.raises(StateError) as from_link:
            files.scene_from_link(link)
        messages |= {str(from_file.value), str(from_link.value)}
    monkeypatch.undo()
    assert messages == {files.NAMES_A_PATH}              # one answer, whether the file exists or not
    assert not [t for t in touched if any(os.path.basename(p) in t for p in paths)]


def test_an_uploaded_mesh_goes_to_the_page_by_id_and_comes_back(tmp_path):
    path, name = _upload(tmp_path, "ball.stl")
    spec = files.check_mesh_file(path, name)
    scene = small_scene(mesh=spec)
    shown = files.page_scene(scene).mesh.path
    assert shown.startswith("upload:") and len(shown) > len("upload:") + 12
    for text in (_unpacked(files.link_param(scene)), files.scene_toml(scene)):
        assert shown in text and path not in text and files.upload_dir() not in text
    assert files.scene_from_link("?scene=" + files.link_param(scene)) == scene
    assert files.scene_from_upload({"name": "s.toml", "content": files.scene_toml(scene).encode()}) == scene
    assert files.mesh_file_name(path) == "ball.stl"
    assert files.public_message(f"cannot open {path}") == "cannot open ball.stl"
    with pytest.raises(StateError, match="not on this server") as info:
        files.scene_from_link(_link(ex.Scene(mesh=ex.MeshSpec(path="upload:no-such-id"))))
    assert files.upload_dir() not in str(info.value)


def test_a_forged_mesh_upload_is_refused_by_its_name_and_removed(tmp_path):
    import os

    far = (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
           b"element face 1\nproperty list uchar int vertex_indices\nend_header\n"
           b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2000000000\n")
    huge = far.replace(b"vertex 3", b"vertex 4000000000")
    for content, reason in ((far, "crashed the file reader"), (huge, "declares 4000000000 vertices")):
        path, name = files.save_mesh_upload({"name": "far.ply", "content": content})
        with pytest.raises(StateError, match=f"mesh file 'far.ply' cannot be used: {reason}") as info:
            files.check_mesh_file(path, name)
        assert files.upload_dir() not in str(info.value) and os.path.basename(path) not in str(info.value)
        assert not os.path.exists(path)
        reference = "upload:" + os.path.splitext(os.path.basename(path))[0]
        with pytest.raises(StateError, match="not on this server"):
            files.scene_from_link(_link(ex.Scene(mesh=ex.MeshSpec(path=reference))))


def test_only_the_latest_uploads_are_kept(tmp_path, monkeypatch):
    import os

    monkeypatch.setattr(files, "MAX_UPLOADS", 2)
    stored = []
    for i in range(3):                     # as the page's upload goes: stored, then read as a mesh
        path, name = _upload(tmp_path, f"m{i}.stl")
        files.check_mesh_file(path, name)
        stored.append(path)
    assert [os.path.exists(p) for p in stored] == [False, True, True]
    references = [files.page_scene(ex.Scene(mesh=ex.MeshSpec(path=p))).mesh.path for p in stored[1:]]
    assert [files.scene_from_link(_link(ex.Scene(mesh=ex.MeshSpec(path=r)))).mesh.path
            for r in references] == stored[1:]
    gone = files.page_scene(ex.Scene(mesh=ex.MeshSpec(path=stored[0]))).mesh.path
    assert gone == "upload:" + os.path.basename(stored[0]).removesuffix(".stl")
    with pytest.raises(StateError, match="not on this server"):
        files.scene_from_link(_link(ex.Scene(mesh=ex.MeshSpec(path=gone))))


# --- one set of limits, and handlers that fail cleanly --------------------------------------------

def test_a_scene_at_the_edge_of_the_limits_loads_and_the_next_change_renders():
    """Sphere 512, a light at the largest distance, a 1000 × 300 view that is not in the menu:
    every control is in range, so k_s = 0.5 is accepted and drawn (before: refused and reset)."""
    d = limits.MAX_LIGHT_DISTANCE
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=limits.RESOLUTION_RANGES["sphere"][1]),
                     lights=(ex.PointLight(position=(0.0, 0.0, d)), ex.PointLight(position=(2, 2, 4))),
                     view=ex.ViewOptions(size=(1000, 300), shading="flat"))
    page = Page(scene)
    try:
        assert page.values["size"] == "1000x300" and page.values["l0_distance"] == d
        assert page.values["res_max"] == 512
        updates = page.change(ks=0.5)
        assert updates["error"] == "" and page.session.scene == scene.with_(
            material=scene.material.with_(ks=0.5))
        page.settle()
        assert page.session.frames["phong"].rgb.shape == (300, 1000, 3)
        assert page.session.frames["phong"].scene.material.ks == 0.5
    finally:
        page.session.close()


def quiet_page(scene: ex.Scene | None = None) -> Page:
    """A page whose session never renders (the checks are about values, not pixels)."""
    page = Page(scene)
    page.session.request_render = lambda **_: None
    return page


@pytest.fixture
def quiet():
    p = quiet_page()
    yield p
    p.session.close()


def assert_restored(page: Page, updates: dict, scene: ex.Scene, lock: str) -> None:
    """A refused change: a message, the scene and the lock as they were, every control set back."""
    assert updates["error"] and page.session.scene == scene and page.session.lock == lock
    assert {k: updates[k] for k in state_from_scene(scene)} == state_from_scene(scene)
    assert updates["lock"] == lock


def test_lock_with_a_bad_kd_changes_nothing_and_the_next_change_works(quiet):
    before = quiet.session.scene
    updates = quiet.change(lock="kd+ks-constant", kd="abc")
    assert "k_d (diffuse coefficient) must be a number in [0, 1], got 'abc'" in updates["error"]
    assert_restored(quiet, updates, before, "off")
    assert quiet.values["kd"] == before.material.kd and quiet.values["lock"] == "off"
    updates = quiet.change(ks=0.5)
    assert updates["error"] == "" and quiet.session.scene.material.ks == 0.5


def test_an_unhashable_mesh_name_is_refused_and_the_next_change_works(quiet):
    before = quiet.session.scene
    updates = quiet.change(mesh_name=[1, 2])
    assert "mesh must be one of" in updates["error"] and "[1, 2]" in updates["error"]
    assert_restored(quiet, updates, before, "off")
    assert quiet.change(ks=0.5)["error"] == "" and quiet.session.scene.material.ks == 0.5


def test_a_refused_change_under_the_lock_keeps_the_lock_and_its_total(quiet):
    quiet.change(lock="kd+ks-constant")
    total = quiet.session.lock_total
    before = quiet.session.scene
    updates = quiet.change(lock="sum-to-one", ks=float("nan"))
    assert_restored(quiet, updates, before, "kd+ks-constant")
    assert quiet.session.lock_total == total and updates["lock_total"] == round(total, 4)
    quiet.change(ks=0.25)
    m = quiet.session.scene.material
    assert m.ks == 0.25 and m.kd + m.ks == total


HOSTILE_CALLS = [
    ("orbit", ("far", 0), "dx"), ("orbit", (0, float("nan")), "dy"), ("orbit", (10 ** 400, 0), "digits"),
    ("orbit", ([1], {}), "dx"), ("zoom", (None,), "wheel delta"), ("zoom", (True,), "wheel delta"),
    ("zoom", (float("inf"),), "wheel delta"), ("probe", ([1, 2], 0, 0), "probe view"),
    ("probe", ("a", 10 ** 400, 0), "probe row"), ("probe", ("a", 0, float("nan")), "probe column"),
    ("probe", ({"a": 1}, 0, 0), "probe view"), ("remove_light", ("0",), "light index"),
    ("remove_light", (10 ** 400,), "light index"), ("remove_light", ([0],), "light index"),
]


@pytest.mark.parametrize(("method", "args", "named"), HOSTILE_CALLS,
                         ids=[f"{m}{a!r:.30}" for m, a, _ in HOSTILE_CALLS])
def test_every_handler_refuses_garbage_with_a_message_and_restores_the_controls(quiet, method, args, named):
    before = quiet.session.scene
    updates = getattr(quiet.session, method)(*args)
    assert named in updates["error"] and len(updates["error"]) < 300
    assert_restored(quiet, updates, before, "off")


def test_the_camera_cannot_be_moved_past_the_coordinate_limit():
    c = limits.MAX_SCENE_COORDINATE
    page = quiet_page(small_scene(camera=ex.Camera(position=(0.0, 0.0, c), focal_point=(0.0, 0.0, c - 5))))
    try:
        before = page.session.scene
        updates = page.session.zoom(2000)                 # farther away: beyond z = 10⁴
        assert "camera cannot go there" in updates["error"] and "camera position[2]" in updates["error"]
        assert page.session.scene == before
        assert "error" not in page.session.zoom(-100)     # closer is fine
    finally:
        page.session.close()


def test_a_scene_the_page_cannot_show_is_refused_with_a_state_error(quiet):
    import pyvista as pv

    for bad in (ex.Scene(mesh=pv.Sphere()), "scene.toml", None):
        with pytest.raises(StateError):
            quiet.session.apply_scene(bad)
    with pytest.raises(StateError):
        quiet.session.use_mesh(ex.MeshSpec("sphere"), "x")


# --- hostile values at random page keys --------------------------------------------------------------

PAGE_KEYS = sorted({*SCENE_KEYS, *OPTION_KEYS})
plausible = st.sampled_from([0, 1, 0.5, 3.0, 1e4, 512, "1000x300", "sphere", "torus", "file", "point",
                             "directional", "#ff0000", "kd+ks-constant", "sum-to-one", "off", "both",
                             "infinite", "flat", True, False])
scalars = (st.none() | st.booleans() | st.integers() | st.integers(min_value=10 ** 300).map(lambda n: n * n)
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12)
           | st.just("x" * 100_000) | plausible)
hostile = st.recursive(scalars, lambda inner: st.lists(inner, max_size=3)
                       | st.dictionaries(st.text(max_size=4), inner, max_size=3), max_leaves=6)


@pytest.fixture(scope="module")
def shared_page():
    p = quiet_page()
    yield p
    p.session.close()


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.dictionaries(st.sampled_from(PAGE_KEYS), hostile, min_size=1, max_size=3),
       st.sampled_from(LOCKS), st.sampled_from([0.25, 0.75]))
def test_hostile_values_at_random_keys_never_break_the_session(shared_page, changes, lock, ks):
    page, session = shared_page, shared_page.session
    page.values.update(session.apply_scene(small_scene()))
    page.change(lock=lock)
    old, old_lock, old_total = session.scene, session.lock, session.lock_total
    updates = page.change(**changes)                       # the only way out is the returned error
    assert isinstance(session.scene, ex.Scene)
    if updates.get("error"):
        assert_restored(page, updates, old, old_lock)
        assert session.lock_total == old_total
    else:
        assert session.scene == scene_from_state(state_from_scene(session.scene), session.scene)
    assert isinstance(session.scene.with_(), ex.Scene)     # a valid Scene: it validates again
    ks = 0.5 if session.scene.material.ks == ks else ks
    updates = page.change(ks=ks)                           # and the next valid change is applied
    assert updates.get("error", "") == "", updates.get("error")
    m = session.scene.material
    if session.lock == "off":
        assert m.ks == ks
    elif session.lock == "sum-to-one":
        assert m.ka + m.kd + m.ks == 1.0
    else:
        assert m.kd + m.ks == session.lock_total
