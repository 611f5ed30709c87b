"""Upload quotas: bytes on disk per explorer and across a class, oldest first out, the page told
which files went; a bad upload costs no good one (explorer.web.session.files)."""

from __future__ import annotations

import os

import pytest
import pyvista as pv

from explorer.web.session import files
from explorer.web.session.state import StateError


@pytest.fixture
def uploads(tmp_path, monkeypatch):
    """A fresh upload folder and store for each test (the module keeps them per process)."""
    monkeypatch.setattr(files, "_UPLOAD_DIR", None)
    monkeypatch.setattr(files, "_CLASS_UPLOADS", None)
    monkeypatch.setattr(files, "_STORED", type(files._STORED)())
    return tmp_path


def mesh_bytes(tmp_path, nsub: int) -> bytes:
    source = tmp_path / f"ico{nsub}.stl"
    pv.Icosphere(nsub=nsub).save(source)
    return source.read_bytes()


def upload(name: str, content: bytes) -> tuple[str, list[str]]:
    path, shown = files.save_mesh_upload({"name": name, "content": content})
    evicted: list[str] = []
    files.check_mesh_file(path, shown, evicted)
    return path, evicted


@pytest.mark.slow
def test_the_oldest_uploads_go_when_an_explorer_passes_its_quota(uploads, monkeypatch):
    content = mesh_bytes(uploads, 2)
    monkeypatch.setattr(files, "MAX_UPLOAD_BYTES", int(2.5 * len(content)))
    a, _ = upload("a.stl", content)
    b, _ = upload("b.stl", content)
    c, evicted = upload("c.stl", content)
    assert evicted == ["a.stl"] and not os.path.exists(a) and os.path.exists(b) and os.path.exists(c)
    note = files.evicted_note(evicted)
    assert "a.stl" in note and "upload them again" in note
    folder = files.upload_dir()
    on_disk = sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder))
    assert on_disk <= files.MAX_UPLOAD_BYTES


def test_a_bad_upload_evicts_nothing(uploads, monkeypatch):
    content = mesh_bytes(uploads, 2)
    monkeypatch.setattr(files, "MAX_UPLOAD_BYTES", int(1.5 * len(content)))
    good, _ = upload("good.stl", content)
    with pytest.raises(StateError, match="cannot be used"):
        upload("junk.stl", b"solid junk\n" + b"x" * len(content))
    assert os.path.exists(good)
    assert os.listdir(files.upload_dir()) == [os.path.basename(good)]


@pytest.mark.slow
def test_a_class_keeps_its_uploads_within_its_quota_across_students(uploads, monkeypatch):
    content = mesh_bytes(uploads, 2)
    shared = uploads / "class-uploads"
    files.share_uploads_in(str(shared))
    other_seat = shared / "explorer-uploads-other"
    other_seat.mkdir()
    (other_seat / "old.stl").write_bytes(content)            # another student's, older
    os.utime(other_seat / "old.stl", (1, 1))
    monkeypatch.setattr(files, "MAX_CLASS_UPLOAD_BYTES", int(2.5 * len(content)))
    mine, _ = upload("mine.stl", content)
    assert os.path.dirname(os.path.dirname(mine)) == str(shared)
    assert (other_seat / "old.stl").exists()                  # 2 files: within the class's quota
    newest, evicted = upload("newest.stl", content)
    assert not (other_seat / "old.stl").exists()              # the class's oldest went first
    assert os.path.exists(mine) and os.path.exists(newest) and evicted == []
    _, evicted = upload("third.stl", content)
    assert evicted == ["mine.stl"] and not os.path.exists(mine)
