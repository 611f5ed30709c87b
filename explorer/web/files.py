"""Files in and out of the page: screenshot PNG, scene TOML, scene links, uploaded meshes and scenes.

Everything that arrives from the browser is checked before use: a size limit, the file type, and
then the project's own parsers (:mod:`explorer.scenefile`, :mod:`explorer.export.pngmeta`,
:func:`explorer.meshes.build_mesh`) — nothing in a file is executed.  A refused file leaves the
session exactly as it was and the reason is shown in the page.

An uploaded mesh is written to a private temporary folder under a generated name (never the
browser's file name) and removed when the server exits.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from collections.abc import Mapping
from typing import Any
from urllib.parse import parse_qs

from ..scene import MeshSpec, Scene
from .state import StateError

#: Largest mesh file accepted from the browser.
MAX_MESH_BYTES = 20 * 1024 * 1024
#: Largest triangle count of an uploaded mesh (keeps per-vertex shading interactive).
MAX_MESH_TRIANGLES = 1_000_000
#: Mesh file types accepted (all read by PyVista's data readers, no code involved).
MESH_EXTENSIONS = (".stl", ".ply", ".obj", ".vtk", ".vtp", ".vtu")
#: Largest scene file (TOML or PNG with an embedded scene) accepted.
MAX_SCENE_BYTES = 8 * 1024 * 1024

_UPLOAD_DIR: str | None = None


def upload_dir() -> str:
    """The private folder for uploaded meshes (created on first use, removed at exit)."""
    global _UPLOAD_DIR
    if _UPLOAD_DIR is None:
        _UPLOAD_DIR = tempfile.mkdtemp(prefix="explorer-uploads-")
        atexit.register(shutil.rmtree, _UPLOAD_DIR, ignore_errors=True)
    return _UPLOAD_DIR


def file_content(file: Any, what: str, limit: int) -> tuple[str, bytes]:
    """(name, bytes) of a file from the page (a trame file-input value), checked against ``limit``."""
    if isinstance(file, list) and len(file) == 1:
        file = file[0]
    if not isinstance(file, Mapping):
        raise StateError(f"{what}: expected one file, got {type(file).__name__}")
    name, content = file.get("name"), file.get("content")
    if isinstance(content, list):
        content = b"".join(bytes(c) for c in content)
    if not isinstance(name, str) or not isinstance(content, (bytes, bytearray)):
        raise StateError(f"{what}: the upload carried no file content")
    if len(content) > limit:
        raise StateError(f"{what} {name!r} is {len(content) / 2**20:.1f} MB; the limit is "
                         f"{limit / 2**20:.0f} MB")
    if not content:
        raise StateError(f"{what} {name!r} is empty")
    return name, bytes(content)


# --- out ----------------------------------------------------------------------------------------

def screenshot_png(frames: Mapping[str, Any], *, show_diff: bool, show_clipped: bool) -> bytes:
    """The side-by-side PNG with caption strip and the scene embedded, exactly as ``explorer render``
    composes it (so ``explorer render shot.png -o again.png`` gives the same pixels)."""
    from ..export.compose import caption_for, side_by_side
    from ..export.pngmeta import png_bytes

    scene = next(iter(frames.values())).scene
    diff = show_diff and len(frames) >= 2
    options = {"diff": diff, "mark_clipped": show_clipped, "scale": 1}
    image = side_by_side(frames, display=scene.view.display, diff=diff, caption=caption_for(scene),
                         mark_clipped=show_clipped, scale=1)
    return png_bytes(image, scene, options=options)


def scene_toml(scene: Scene) -> str:
    """The scene as a TOML scene file."""
    from ..scenefile import scene_to_string

    return scene_to_string(scene)


# --- in -----------------------------------------------------------------------------------------

def scene_from_upload(file: Any) -> Scene:
    """A scene from an uploaded TOML scene file or a PNG that carries one."""
    from ..export.pngmeta import is_png, read_scene
    from ..scenefile import scene_from_string

    name, content = file_content(file, "scene file", MAX_SCENE_BYTES)
    try:
        if is_png(content):
            return read_scene(content)
        try:
            text = content.decode("utf-8")
        except UnicodeDecodeError:
            raise StateError(f"scene file {name!r} is neither a TOML scene (UTF-8 text) nor a PNG "
                             "with an embedded scene") from None
        return scene_from_string(text, source=name)
    except StateError:
        raise
    except ValueError as exc:            # SceneFileError, PngSceneError
        raise StateError(str(exc)) from exc


def scene_from_link(search: Any) -> Scene | None:
    """The scene in a page address's query (``?scene=…``), or None if there is none."""
    from ..scenefile import scene_from_url_param

    if not isinstance(search, str) or len(search) > 70_000:
        raise StateError("the page address is not a scene link")
    values = parse_qs(search.removeprefix("?")).get("scene")
    if not values:
        return None
    try:
        return scene_from_url_param(values[0])
    except ValueError as exc:
        raise StateError(f"the scene link cannot be read: {exc}") from exc


def save_mesh_upload(file: Any) -> tuple[str, str]:
    """Check an uploaded mesh file (size, type) and store it; (stored path, the browser's name)."""
    name, content = file_content(file, "mesh file", MAX_MESH_BYTES)
    ext = os.path.splitext(name)[1].lower()
    if ext not in MESH_EXTENSIONS:
        raise StateError(f"mesh file {name!r}: the type {ext or '(none)'!r} is not accepted; "
                         f"allowed: {', '.join(MESH_EXTENSIONS)}")
    fd, path = tempfile.mkstemp(prefix="mesh-", suffix=ext, dir=upload_dir())
    with os.fdopen(fd, "wb") as fh:
        fh.write(content)
    return path, name


def check_mesh_file(path: str, name: str) -> MeshSpec:
    """Read and validate a stored mesh (worker thread); remove the file and raise if it is no good."""
    from ..meshes import build_mesh

    spec = MeshSpec(path=path)
    try:
        mesh = build_mesh(spec)
        if mesh.n_cells > MAX_MESH_TRIANGLES:
            raise ValueError(f"it has {mesh.n_cells} triangles; the limit is {MAX_MESH_TRIANGLES}")
    except Exception as exc:   # noqa: BLE001 - VTK readers fail in many ways; all mean "not a mesh"
        os.unlink(path)
        message = str(exc).replace(repr(path), repr(name)).replace(path, name)
        raise StateError(f"mesh file {name!r} cannot be used: {message}") from None
    return spec
