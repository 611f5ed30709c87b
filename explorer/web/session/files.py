"""Files in and out of the page: screenshot PNG, scene TOML, scene links, uploaded meshes and scenes.

Everything that arrives from the browser is checked before use: a size limit, the file type, and
then the project's own parsers (:mod:`explorer.io.scenefile`, :mod:`explorer.export.pngmeta`,
:func:`explorer.renderer.meshes.build_mesh`) — nothing in a file is executed.  A refused file leaves the
session exactly as it was and the reason is shown in the page.

An uploaded mesh is written to a private temporary folder as ``<id><ext>``, where ``id`` is a
random opaque token, and removed when the server exits (or when :data:`MAX_UPLOADS` newer ones
push it out).  The page never sees that folder: a scene going to the page (:func:`link_param`,
:func:`page_scene`) names an uploaded mesh ``upload:<id>`` — an ordinary mesh path to the scene
file parser, so neither scene files nor links change format — and a scene coming from the page
(:func:`scene_from_upload`, :func:`scene_from_link`) may name only built-in meshes and such
references; any other path is refused before the file system is touched, with one message
whether or not the file exists.  Messages about an uploaded file use the browser's file name.
"""

from __future__ import annotations

import atexit
import os
import secrets
import shutil
import tempfile
import threading
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any
from urllib.parse import parse_qs

from ...core.scene import MeshSpec, Scene

# the caps live with the reader, so that `explorer render` refuses the same files (re-exported here)
from ...io.meshfile import MAX_MESH_BYTES, MAX_MESH_TRIANGLES, MESH_EXTENSIONS  # noqa: F401
from .state import StateError

#: Largest scene file (TOML or PNG with an embedded scene) accepted.
MAX_SCENE_BYTES = 8 * 1024 * 1024
#: How many uploaded meshes the server keeps, and how many bytes of them on disk; the least
#: recently used beyond either is removed (the page is told which).
MAX_UPLOADS = 32
MAX_UPLOAD_BYTES = 100 * 2**20
#: Bytes of uploads on disk across every explorer of a class (sessions mode: every student's
#: folder is under the class's ``uploads/``, :func:`share_uploads_in`); the oldest go first.
MAX_CLASS_UPLOAD_BYTES = 2**30
#: How a scene for the page names a stored mesh: ``upload:<id>``.
UPLOAD_PREFIX = "upload:"
#: The one answer to a scene from the page that names a file path (existing or not).
NAMES_A_PATH = ("a scene from the page may use a built-in mesh or a mesh uploaded to this server; "
                "this one names a file path")

_UPLOAD_DIR: str | None = None
_CLASS_UPLOADS: str | None = None


@dataclass(frozen=True)
class _Stored:
    """A mesh file the page may refer to by id: where it is, what the browser called it, and
    whether it is ours to delete (an upload) or the server's own (``explorer serve --scene``)."""

    path: str
    name: str
    owned: bool
    size: int = 0               # bytes on disk that count against the quotas (uploads only)


_STORED: OrderedDict[str, _Stored] = OrderedDict()     # id → file, least recently used first
_STORED_LOCK = threading.Lock()                        # the page thread and the render worker


def share_uploads_in(folder: str) -> None:
    """Keep this process's uploads in ``folder`` (a class's, shared by every student's process),
    so that :data:`MAX_CLASS_UPLOAD_BYTES` holds across them."""
    global _CLASS_UPLOADS
    os.makedirs(folder, mode=0o700, exist_ok=True)
    _CLASS_UPLOADS = folder


def upload_dir() -> str:
    """The private folder for uploaded meshes (created on first use, removed at exit)."""
    global _UPLOAD_DIR
    if _UPLOAD_DIR is None:
        _UPLOAD_DIR = tempfile.mkdtemp(prefix="explorer-uploads-", dir=_CLASS_UPLOADS)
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
    from ...export.compose import caption_for, side_by_side
    from ...export.pngmeta import png_bytes

    scene = page_scene(next(iter(frames.values())).scene)
    diff = show_diff and len(frames) >= 2
    options = {"diff": diff, "mark_clipped": show_clipped, "scale": 1}
    image = side_by_side(frames, display=scene.view.display, diff=diff, caption=caption_for(scene),
                         mark_clipped=show_clipped, scale=1)
    return png_bytes(image, scene, options=options)


def scene_toml(scene: Scene) -> str:
    """The scene as a TOML scene file (an uploaded mesh named by its reference, see :func:`page_scene`)."""
    from ...io.scenefile import scene_to_string

    return scene_to_string(page_scene(scene))


def link_param(scene: Scene) -> str:
    """The ``?scene=`` parameter of the share link (and the page's ``shown_param``) for ``scene``:
    :func:`explorer.io.scenelink.scene_to_url_param` of :func:`page_scene`, so no server path leaves.

    >>> from explorer.io.scenelink import scene_to_url_param
    >>> link_param(Scene()) == scene_to_url_param(Scene())
    True
    """
    from ...io.scenelink import scene_to_url_param

    return scene_to_url_param(page_scene(scene))


def page_scene(scene: Scene) -> Scene:
    """``scene`` as the page may see it: a mesh file is named ``upload:<id>``, never by its path.

    An uploaded file has its id since :func:`save_mesh_upload`; a file the server was given
    itself (``explorer serve --scene``, a lesson) gets one here, so its link works too.  Only the
    server puts file paths into its scenes (the page cannot, see :func:`scene_from_link`).

    >>> page_scene(Scene()) == Scene()
    True
    """
    path = scene.mesh.path if isinstance(scene.mesh, MeshSpec) else None
    if path is None or path.startswith(UPLOAD_PREFIX):
        return scene
    with _STORED_LOCK:
        upload_id = _id_of(path)
    if upload_id is None and os.path.dirname(path) == _UPLOAD_DIR:   # an upload pushed out since:
        upload_id = os.path.splitext(os.path.basename(path))[0]       # a reference that is refused
    elif upload_id is None:
        upload_id = secrets.token_urlsafe(12)
        _remember(upload_id, _Stored(path, os.path.basename(path), owned=False))
    return scene.with_(mesh=MeshSpec(path=UPLOAD_PREFIX + upload_id, resolution=scene.mesh.resolution))


def mesh_file_name(path: str) -> str:
    """The name the page shows for a mesh file: the browser's file name of an upload, else the
    file's base name."""
    with _STORED_LOCK:
        upload_id = _id_of(path)
        return _STORED[upload_id].name if upload_id is not None else os.path.basename(path)


def public_message(text: str) -> str:
    """``text`` (an error for the page) with every stored mesh's path replaced by its browser name
    and the upload folder by "(uploads)": the page never learns where the server keeps files."""
    with _STORED_LOCK:
        stored = list(_STORED.values())
    for item in stored:
        text = text.replace(repr(item.path), repr(item.name)).replace(item.path, item.name)
    if _UPLOAD_DIR is not None:
        text = text.replace(_UPLOAD_DIR, "(uploads)")
    return text


# --- in -----------------------------------------------------------------------------------------

def scene_from_upload(file: Any) -> Scene:
    """A scene from an uploaded TOML scene file or a PNG that carries one (mesh: see :func:`_from_page`)."""
    from ...export.pngmeta import is_png, read_scene
    from ...io.scenefile import scene_from_string

    name, content = file_content(file, "scene file", MAX_SCENE_BYTES)
    try:
        if is_png(content):
            return _from_page(read_scene(content, name))
        try:
            text = content.decode("utf-8")
        except UnicodeDecodeError:
            raise StateError(f"scene file {name!r} is neither a TOML scene (UTF-8 text) nor a PNG "
                             "with an embedded scene") from None
        return _from_page(scene_from_string(text, source=name))
    except StateError:
        raise
    except ValueError as exc:            # SceneFileError, PngSceneError
        raise StateError(str(exc)) from exc


def scene_from_link(search: Any) -> Scene | None:
    """The scene in a page address's query (``?scene=…``), or None if there is none."""
    from ...io.scenelink import scene_from_url_param

    if not isinstance(search, str) or len(search) > 70_000:
        raise StateError("the page address is not a scene link")
    values = parse_qs(search.removeprefix("?")).get("scene")
    if not values:
        return None
    try:
        scene = scene_from_url_param(values[0])
    except ValueError as exc:
        raise StateError(f"the scene link cannot be read: {exc}") from exc
    return _from_page(scene)


def _from_page(scene: Scene) -> Scene:
    """``scene`` with its ``upload:<id>`` mesh mapped to the stored file; any other mesh path is
    refused without looking at the file system (the answer must not tell whether a file exists)."""
    path = scene.mesh.path if isinstance(scene.mesh, MeshSpec) else None
    if path is None:
        return scene
    if not path.startswith(UPLOAD_PREFIX):
        raise StateError(NAMES_A_PATH)
    with _STORED_LOCK:
        stored = _STORED.get(path.removeprefix(UPLOAD_PREFIX))
    if stored is None:
        raise StateError("a scene from the page may use a built-in mesh or a mesh uploaded to this "
                         f"server; its mesh {path[:60]!r} is not on this server (any more): upload "
                         "the mesh file again")
    return scene.with_(mesh=MeshSpec(path=stored.path, resolution=scene.mesh.resolution))


def save_mesh_upload(file: Any) -> tuple[str, str]:
    """Check an uploaded mesh file (size, type) and store it as ``<id><ext>``; (stored path, the
    browser's name).  Its id is what :func:`link_param` puts in the link."""
    name, content = file_content(file, "mesh file", MAX_MESH_BYTES)
    ext = os.path.splitext(name)[1].lower()
    if ext not in MESH_EXTENSIONS:
        raise StateError(f"mesh file {name!r}: the type {ext or '(none)'!r} is not accepted; "
                         f"allowed: {', '.join(MESH_EXTENSIONS)}")
    upload_id = secrets.token_urlsafe(12)
    path = os.path.join(upload_dir(), upload_id + ext)
    try:
        with os.fdopen(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600), "wb") as fh:
            fh.write(content)
    except OSError as exc:
        _unlink(path)
        raise StateError(f"mesh file {name!r} cannot be stored on the server ({exc.strerror})") from None
    _remember(upload_id, _Stored(path, name, owned=True, size=len(content)), evict=False)
    return path, name


def evicted_note(names: list[str]) -> str:
    """What the page says when older uploads were removed to make room.

    >>> evicted_note(["a.stl", "b.obj"])
    'removed older uploads to stay within 100 MB: a.stl, b.obj (upload them again to use them)'
    """
    if not names:
        return ""
    shown = ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")
    return (f"removed older uploads to stay within {MAX_UPLOAD_BYTES // 2**20} MB: {shown} "
            "(upload them again to use them)")


def check_mesh_file(path: str, name: str, evicted: list[str] | None = None) -> MeshSpec:
    """Read and validate a stored mesh (worker thread); forget and remove the file and raise if it
    is no good.  The message names the file by ``name`` (the browser's), never by ``path``.  Once it
    is good, older uploads beyond the quotas are removed (a bad file costs no good one) and their
    browser's names appended to ``evicted``."""
    from ...renderer.meshes import build_mesh

    spec = MeshSpec(path=path)
    try:
        build_mesh(spec)          # parsed in a child process (explorer.io.meshfile); cached for rendering
    except Exception as exc:   # noqa: BLE001 - VTK readers fail in many ways; all mean "not a mesh"
        message = public_message(str(exc)).replace(repr(path), repr(name)).replace(path, name)
        _forget(path)
        for prefix, short in ((f"cannot read mesh file {name!r}: ", "cannot read it: "),
                              (f"mesh file {name!r} ", "")):
            message = short + message.removeprefix(prefix) if message.startswith(prefix) else message
        raise StateError(f"mesh file {name!r} cannot be used: {message}") from None
    gone = _evict() + _keep_class_quota(path)
    if evicted is not None:
        evicted.extend(gone)
    return spec


# --- the stored meshes ------------------------------------------------------------------------------

def _id_of(path: str) -> str | None:
    """The id of a stored path (caller holds the lock), marked as just used."""
    for upload_id, stored in _STORED.items():
        if stored.path == path:
            _STORED.move_to_end(upload_id)
            return upload_id
    return None


def _remember(upload_id: str, stored: _Stored, *, evict: bool = True) -> None:
    """Keep ``stored`` under ``upload_id`` (and, with ``evict``, within the quotas: :func:`_evict`)."""
    with _STORED_LOCK:
        _STORED[upload_id] = stored
    if evict:
        _evict()


def _evict() -> list[str]:
    """Beyond :data:`MAX_UPLOADS` files or :data:`MAX_UPLOAD_BYTES` bytes, forget the least
    recently used (and remove them if they were uploaded); the browser's names of those removed."""
    with _STORED_LOCK:
        dropped = []
        while len(_STORED) > 1 and (len(_STORED) > MAX_UPLOADS
                                    or sum(s.size for s in _STORED.values()) > MAX_UPLOAD_BYTES):
            dropped.append(_STORED.popitem(last=False)[1])
    for old in dropped:
        if old.owned:
            _unlink(old.path)
    return [old.name for old in dropped if old.owned]


def _keep_class_quota(newest: str) -> list[str]:
    """Remove the oldest uploads of the whole class (any student's) while the class's folder holds
    more than :data:`MAX_CLASS_UPLOAD_BYTES`; never ``newest``.  The names of this process's own."""
    if _CLASS_UPLOADS is None:
        return []
    files = []
    for folder in os.scandir(_CLASS_UPLOADS):
        if folder.is_dir(follow_symlinks=False):
            files += [(f.stat().st_mtime, f.stat().st_size, f.path) for f in os.scandir(folder.path)
                      if f.is_file(follow_symlinks=False)]
    total, gone = sum(size for _, size, _ in files), []
    for _, size, path in sorted(files):
        if total <= MAX_CLASS_UPLOAD_BYTES:
            break
        if path == newest:
            continue
        with _STORED_LOCK:
            upload_id = _id_of(path)
            mine = _STORED.pop(upload_id) if upload_id is not None else None
        _unlink(path)
        total -= size
        if mine is not None:
            gone.append(mine.name)
    return gone


def _forget(path: str) -> None:
    """Forget a stored path and remove the file if it was uploaded."""
    with _STORED_LOCK:
        upload_id = _id_of(path)
        stored = _STORED.pop(upload_id) if upload_id is not None else None
    if (stored.owned if stored is not None else os.path.dirname(path) == _UPLOAD_DIR):
        _unlink(path)


def _unlink(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass
