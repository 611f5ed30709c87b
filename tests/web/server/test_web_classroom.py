"""Sessions mode without a browser: the class's private folder, the teacher's scene messages, the
student's ticket and origin rules, the launcher's configuration, and the renderer's trim."""

from __future__ import annotations

import json
import os
import stat

import pytest

import explorer as ex
from explorer.web.server.access import Access
from explorer.web.server.classroom import (
    STUDENT_APP,
    ClassDir,
    free_port_range,
    read_scene_message,
    scene_message,
    shareable,
)
from explorer.web.server.student import closed_grace, student_access, take_ticket


@pytest.fixture
def class_dir():
    d = ClassDir()
    yield d
    d.close()
    assert not d.path.exists()


def test_the_class_folder_is_private_and_written_whole(class_dir):
    assert stat.S_IMODE(os.stat(class_dir.path).st_mode) == 0o700
    assert stat.S_IMODE(os.stat(class_dir.path / "tickets").st_mode) == 0o700
    class_dir.write("sent.json", "x" * 10)
    assert stat.S_IMODE(os.stat(class_dir.path / "sent.json").st_mode) == 0o600
    assert class_dir.read("sent.json") == "x" * 10
    assert class_dir.read("missing.json") is None
    class_dir.write("big.json", "x" * 300_000)
    with pytest.raises(ValueError, match="longer than"):
        class_dir.read("big.json")
    assert not [p for p in class_dir.path.iterdir() if p.name.startswith(".tmp-")]


def test_a_symlink_in_the_folder_is_not_followed(class_dir, tmp_path):
    (tmp_path / "secret").write_text("not for students")
    os.symlink(tmp_path / "secret", class_dir.path / "sent.json")
    with pytest.raises(OSError):
        class_dir.read("sent.json")


def test_the_teachers_scene_goes_through_the_scene_format():
    scene = ex.Scene(material=ex.Material(ks=0.05, shininess=7.0),
                     camera=ex.Scene().camera.orbit(40, 10))
    version, back, lesson, step = read_scene_message(scene_message(3, scene, "02-diffuse", 1))
    assert (version, lesson, step) == (3, "02-diffuse", 1)
    assert back.material.ks == 0.05 and back.camera == scene.camera


@pytest.mark.parametrize("text", ["[]", '{"version": "1"}', '{"version": 1, "lesson": "", "step": 0}',
                                  json.dumps({"version": 1, "lesson": "", "step": 0, "scene": "junk = ["}),
                                  json.dumps({"version": 1, "lesson": "x" * 300, "step": 0, "scene": ""})])
def test_a_malformed_message_is_refused(text):
    with pytest.raises(ValueError):
        read_scene_message(text)


def test_a_teachers_own_mesh_file_is_not_passed_on(tmp_path):
    scene = ex.Scene(mesh=ex.MeshSpec(path=str(tmp_path / "upload.ply")))
    shared, note = shareable(scene)
    assert shared.mesh == ex.MeshSpec() and "mesh" in note
    assert shareable(ex.Scene()) == (ex.Scene(), "")


def test_a_ticket_is_a_plain_name_read_once(class_dir):
    class_dir.write("tickets/abc123", "s3cret")
    assert take_ticket(class_dir, "abc123") == "s3cret"
    assert not (class_dir.path / "tickets" / "abc123").exists()
    for bad in ("../sent", "abc123", "", "a/b"):
        with pytest.raises(ValueError):
            take_ticket(class_dir, bad)


def test_a_students_process_admits_its_secret_and_the_class_servers_pages_only():
    access = student_access("the-launchers-secret", 8080)
    assert access.role_of_secret("the-launchers-secret") == "teacher"       # their own explorer
    assert access.role_of_secret("wslink-secret") is None
    assert not access.admit("c1", "follower")                               # nobody follows a student
    assert access.origin_allowed("http://10.0.0.5:8080", "10.0.0.5:25001")
    assert not access.origin_allowed("http://10.0.0.5:9999", "10.0.0.5:25001")
    assert not access.origin_allowed("http://evil.example:8080", "10.0.0.5:25001")
    assert not Access("s3cret-token-value").origin_allowed("http://10.0.0.5:8080", "10.0.0.5:25001")


def test_ports_and_grace():
    low, high = free_port_range("127.0.0.1", 4)
    assert high - low == 3
    assert closed_grace(600) == 15 and closed_grace(6) == 6 and closed_grace(1) == 3


def test_the_launchers_command_holds_nothing_a_browser_sends():
    from explorer.web.server.classroom import Classroom

    config = Classroom._config(type("C", (), {"idle_timeout": 60, "_extra": [], "dir": ClassDir("/x"),
                                              "ports": (20000, 20001)})(), "127.0.0.1")
    cmd = config["apps"][STUDENT_APP]["cmd"]
    variables = {part.split("}")[0] for arg in cmd for part in arg.split("${")[1:]}
    assert variables == {"port", "ticket", "class_port"}            # all three made by the server
    assert config["configuration"]["fields"] == ["secret"]


def test_trim_keeps_the_most_recent_visibility_buffers():
    from explorer.renderer.render import Renderer

    renderer = Renderer()
    try:
        scene = ex.Scene(view=ex.ViewOptions(size=(32, 32)))
        for azimuth in (0, 20, 40):
            renderer.render(scene.with_(camera=scene.camera.orbit(azimuth, 0)))
        assert renderer.counters["raster"] == 3
        renderer.trim(1)
        renderer.render(scene.with_(camera=scene.camera.orbit(40, 0)))      # the newest: kept
        assert renderer.counters["raster"] == 3
        renderer.render(scene.with_(camera=scene.camera.orbit(20, 0)))      # dropped: drawn again
        assert renderer.counters["raster"] == 4
    finally:
        renderer.close()
