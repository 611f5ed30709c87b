"""The wheel works outside the repository: built from the files a release carries, installed in a
clean venv, and run from a folder that is not the repository.

The wheel is built (``pip wheel --no-deps``, verbose, so the build backend's warnings are shown)
from a copy of ``pyproject.toml``, ``README.md``, ``LICENSE``, ``explorer/`` and ``lessons/``, so no
stray file of the work tree can leak in, and installed with its dependencies from the index (pip's
cache makes the second time quick).  Then the installed ``explorer`` command -- never the
repository's code -- prints its version, lists the packaged course, renders a packaged scene and
serves a page whose views paint in headless Chromium.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
import time
import tomllib
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from helpers.server import ROOT, Server
from PIL import Image

pytestmark = pytest.mark.slow

PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
LESSONS = sorted(p.name for p in (ROOT / "lessons").glob("*.md") if p.name != "README.md")
SCENES = sorted(p.name for p in (ROOT / "explorer" / "scenes").glob("*.toml"))
STATIC = sorted(p.name for p in (ROOT / "explorer" / "web" / "page" / "static").iterdir())
#: What a source release carries (see pyproject.toml); explorer/course links to lessons/.
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "explorer", "lessons")


@dataclass
class Installed:
    wheel: Path
    build_log: str
    venv: Path
    outside: Path                      # a folder that is not the repository, to run from
    seconds: float                     # building and installing

    def run(self, *args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
        """``explorer ARGS`` of the venv, run from ``outside`` with no PYTHONPATH."""
        return subprocess.run([str(self.venv / "bin" / "explorer"), *args], cwd=self.outside,
                              env=_clean_env(), capture_output=True, text=True, timeout=timeout)


def _clean_env() -> dict[str, str]:
    """This process's environment without what would point Python at the repository or our venv."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}


def _copy_sources(dest: Path) -> Path:
    dest.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in SOURCES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, symlinks=True, ignore=ignore)
        else:
            shutil.copy2(src, dest / name)
    return dest


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Installed]:
    base = tmp_path_factory.mktemp("wheel")
    start = time.monotonic()
    src = _copy_sources(base / "src")
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "-v", "--no-deps", "-w", str(base / "dist"),
                            str(src)], capture_output=True, text=True, timeout=600, env=_clean_env())
    log = build.stdout + build.stderr
    assert build.returncode == 0, log[-3000:]
    (wheel,) = (base / "dist").glob("lighting_explorer-*.whl")
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    pip = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "-q", str(wheel)],
                         capture_output=True, text=True, timeout=1200, env=_clean_env())
    assert pip.returncode == 0, pip.stdout[-2000:] + pip.stderr[-2000:]
    outside = base / "elsewhere"
    outside.mkdir()
    yield Installed(wheel, log, venv, outside, time.monotonic() - start)


def test_the_build_prints_no_deprecation_warning(installed):
    assert "Building wheel for lighting-explorer" in installed.build_log      # the backend's own output
    assert "deprecat" not in installed.build_log.lower(), installed.build_log[-3000:]
    print(f"built and installed in {installed.seconds:.0f} s")


def test_the_wheel_carries_the_course_scenes_assets_and_license(installed):
    with zipfile.ZipFile(installed.wheel) as whl:
        names = set(whl.namelist())
        meta = next(n for n in names if n.endswith(".dist-info/METADATA"))
        metadata = whl.read(meta).decode()
    assert {f"explorer/course/{name}" for name in LESSONS} <= names
    assert {f"explorer/scenes/{name}" for name in SCENES} <= names
    assert {f"explorer/web/page/static/{name}" for name in STATIC} <= names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert "License-Expression: MIT" in metadata
    assert f"Version: {PROJECT['version']}" in metadata


def test_the_installed_command_is_the_wheels_and_prints_its_version(installed):
    where = subprocess.run([str(installed.venv / "bin" / "python"), "-c",
                            "import explorer; print(explorer.__file__)"],
                           cwd=installed.outside, env=_clean_env(), capture_output=True, text=True,
                           check=True)
    assert Path(where.stdout.strip()).is_relative_to(installed.venv), where.stdout
    version = installed.run("--version")
    assert version.returncode == 0, version.stderr
    assert version.stdout.strip() == f"explorer {PROJECT['version']}"


def test_the_installed_explorer_lists_the_packaged_course(installed):
    listing = installed.run("lessons", "list")
    assert listing.returncode == 0, listing.stderr
    ids = [line.rsplit("[", 1)[1].rstrip("]") for line in listing.stdout.splitlines()
           if line[:3].strip().rstrip(".").isdigit() and line.endswith("]")]
    assert ids == [name.removesuffix(".md") for name in LESSONS]
    assert f"{len(LESSONS)} lesson(s)" in listing.stdout


def test_the_installed_explorer_renders_a_packaged_scene(installed):
    site = next((installed.venv / "lib").glob("python3*/site-packages"))
    out = installed.outside / "sphere.png"
    done = installed.run("render", str(site / "explorer" / "scenes" / "sphere.toml"), "-o", str(out),
                         "--size", "128x128")
    assert done.returncode == 0, done.stderr
    image = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert image.shape[0] >= 128 and image.shape[1] >= 2 * 128          # two labelled views side by side
    lit = image.sum(axis=2) > 30
    assert 0.05 < lit.mean() < 0.9                                      # a sphere on a dark background
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200           # shaded, not a flat fill


PAINTED = """() => ['#img-a', '#img-b'].every(id => { const i = document.querySelector(id);
  return i && i.complete && i.naturalWidth > 0
         && (i.getAttribute('src') || '').startsWith('data:image/'); })"""


@pytest.mark.browser
def test_the_installed_explorer_serves_a_page_whose_views_paint(installed, browser, monkeypatch):
    for name in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME"):
        monkeypatch.delenv(name, raising=False)
    server = Server(explorer=[str(installed.venv / "bin" / "explorer")], cwd=installed.outside, timeout=180)
    try:
        context = browser.new_context(viewport={"width": 1366, "height": 768})
        page = context.new_page()
        page.goto(server.teacher_url)
        page.wait_for_function(PAINTED, timeout=180_000)
        for view in ("a", "b"):
            png = page.locator(f"#img-{view}").screenshot()
            shot = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
            lit = shot.astype(int).sum(axis=2) > 30
            assert 0.05 < lit.mean() < 0.95, f"view {view} is blank or flat"
        context.close()
    finally:
        code = server.stop()
    assert code is not None
    assert "Traceback" not in "".join(server.lines), "".join(server.lines)[-3000:]
