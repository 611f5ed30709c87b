"""PNG files that carry their scene: write the picture with the scene as a text chunk, read it back.

The scene (after every command-line override) is stored as an uncompressed iTXt chunk with the
key :data:`SCENE_KEY`, its value the scene file text of :func:`explorer.io.scenefile.scene_to_string`;
how the picture was composed (difference panel, clipped marks, scale) goes into a second iTXt
chunk :data:`OPTIONS_KEY` as a small JSON object.  ``explorer render shot.png -o again.png`` reads
both and renders the same picture again.

Reading looks at the text chunks only (after Pillow has checked every chunk's CRC); nothing from
the file is executed — the scene text goes through the scene-file parser (whose size, key-depth
and nesting checks run before tomllib), the options through :func:`explorer.io.textlimits.check_json`
(at most :data:`MAX_OPTIONS_CHARS` characters, one flat object), ``json`` and a check of each
value.  A path is read only if it is a regular file of at most :data:`MAX_PNG_BYTES`.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Mapping
from typing import Any

from PIL import Image, PngImagePlugin

from ..core.scene import Scene
from ..io.textlimits import TextLimitError, check_json
from ..io.userfiles import UserFileError, open_regular, read_user_file, write_atomic

SCENE_KEY = "lighting-explorer-scene"
OPTIONS_KEY = "lighting-explorer-render"
SOFTWARE = "Lighting Explorer"

#: Composition options stored in :data:`OPTIONS_KEY`, with their types and defaults.
OPTION_DEFAULTS: dict[str, Any] = {"diff": False, "mark_clipped": False, "scale": 1}

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: Largest PNG file read (the explorer's largest picture, three 1024² panels at scale 8, is less).
MAX_PNG_BYTES = 256 << 20
#: Longest render-options chunk read (the explorer writes about 50 characters).
MAX_OPTIONS_CHARS = 4096

Source = str | os.PathLike[str] | bytes | bytearray | memoryview | io.BufferedIOBase


class PngSceneError(ValueError):
    """A PNG that has no (valid) embedded scene, or a file that is not a readable PNG."""


def _check_options(options: Mapping[str, Any], where: str) -> dict[str, Any]:
    out = dict(OPTION_DEFAULTS)
    for key, value in options.items():
        if key not in OPTION_DEFAULTS:
            raise PngSceneError(f"{where}: unknown render option {key!r} "
                                f"(allowed: {', '.join(OPTION_DEFAULTS)})")
        default = OPTION_DEFAULTS[key]
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        else:
            ok = isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= 8
        if not ok:
            allowed = "true or false" if isinstance(default, bool) else "a whole number in [1, 8]"
            raise PngSceneError(f"{where}: render option {key!r} must be {allowed}, got {value!r}")
        out[key] = value
    return out


def png_bytes(image: Image.Image, scene: Scene, *, options: Mapping[str, Any] | None = None) -> bytes:
    """``image`` as PNG bytes with ``scene`` (and the composition ``options``) embedded.

    ``options``: any of ``diff``, ``mark_clipped`` (bool) and ``scale`` (1…8), as passed to
    :func:`explorer.export.compose.side_by_side`.
    """
    from ..io.scenefile import scene_to_string

    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an explorer.Scene, got {type(scene).__name__}")
    opts = _check_options(options or {}, "png_bytes")
    info = PngImagePlugin.PngInfo()
    info.add_text("Software", SOFTWARE)
    info.add_itxt(SCENE_KEY, scene_to_string(scene), zip=False)
    info.add_itxt(OPTIONS_KEY, json.dumps(opts, sort_keys=True), zip=False)
    buffer = io.BytesIO()
    image.convert("RGB").save(buffer, format="PNG", pnginfo=info)
    return buffer.getvalue()


def save_png(image: Image.Image, path: str | os.PathLike[str], scene: Scene, *,
             options: Mapping[str, Any] | None = None) -> None:
    """Write :func:`png_bytes` to ``path`` whole or not at all (a temporary file renamed over it);
    a new file gets the usual mode (0666 less the umask), an existing one keeps its mode.

    ``OSError`` names ``path`` (never the temporary file).
    """
    write_atomic(path, png_bytes(image, scene, options=options))


def is_png(source: Source) -> bool:
    """Whether the file (bytes, binary file) starts with the PNG signature; only a regular file is
    opened (:class:`PngSceneError` otherwise), a binary file is left where it was."""
    if isinstance(source, (bytes, bytearray, memoryview)):
        return bytes(source[:8]) == PNG_SIGNATURE
    if hasattr(source, "read"):
        start = source.tell()
        head = source.read(8)
        source.seek(start)
        return head == PNG_SIGNATURE
    try:
        with open_regular(source, "a PNG file") as fh:
            return fh.read(8) == PNG_SIGNATURE
    except UserFileError as exc:
        raise PngSceneError(str(exc)) from None


def read_bytes(source: Source, name: str | None = None) -> tuple[bytes, str]:
    """(the bytes, the name for messages) of a path, bytes or a binary file.

    A path names itself; bytes are "PNG data", a file object its ``name`` (else its type).

    >>> read_bytes(io.BytesIO(b"abc"))
    (b'abc', 'PNG data (BytesIO)')
    """
    if isinstance(source, (bytes, bytearray, memoryview)):
        return bytes(source), name or "PNG data"
    if hasattr(source, "read"):
        label = getattr(source, "name", None)
        name = name or (label if isinstance(label, str) else f"PNG data ({type(source).__name__})")
        data = source.read(MAX_PNG_BYTES + 1)
        if not isinstance(data, bytes):
            raise PngSceneError(f"{name}: not a binary file (open it with 'rb')")
    elif isinstance(source, (str, os.PathLike)):
        name = name or os.fspath(source)
        try:
            return read_user_file(source, limit=MAX_PNG_BYTES, what="a PNG file"), name
        except UserFileError as exc:
            raise PngSceneError(f"{name}: {exc.reason}") from None
    else:
        raise PngSceneError(f"expected a PNG file's path, its bytes or a binary file, got "
                            f"{type(source).__name__}")
    if len(data) > MAX_PNG_BYTES:
        raise PngSceneError(f"{name}: larger than {MAX_PNG_BYTES >> 20} MiB")
    return data, name


def read_text_chunks(source: Source, name: str | None = None) -> dict[str, str]:
    """The PNG's text chunks (tEXt, zTXt, iTXt before the image data) as key → text.

    Raises :class:`PngSceneError` if the data is not a PNG or any chunk is damaged (bad CRC,
    truncated file).  ``name`` names the source in messages (default: the path, or "PNG data").
    """
    return _text_chunks(*read_bytes(source, name))


def _text_chunks(data: bytes, name: str) -> dict[str, str]:
    if data[:8] != PNG_SIGNATURE:
        raise PngSceneError(f"{name}: not a PNG file (no PNG signature)")
    try:
        with Image.open(io.BytesIO(data), formats=["PNG"]) as im:
            im.verify()                    # every chunk's CRC, up to IEND; no pixels decoded
        with Image.open(io.BytesIO(data), formats=["PNG"]) as im:
            text = {str(k): str(v) for k, v in im.info.items() if isinstance(v, str)}
    except PngSceneError:
        raise
    except Exception as exc:             # Pillow raises OSError, SyntaxError, ValueError, zlib.error…
        raise PngSceneError(f"{name}: damaged PNG file ({exc})") from None
    return text


def read_scene(source: Source, name: str | None = None) -> Scene:
    """The scene embedded by :func:`png_bytes`, from a path, the bytes or a binary file.

    Raises :class:`PngSceneError` (a ``ValueError``) naming the file if it is not a PNG, is
    damaged, has no embedded scene, or the scene text is not a valid scene.
    """
    return read_embedded(source, name)[0]


def read_embedded(source: Source, name: str | None = None) -> tuple[Scene, dict[str, Any]]:
    """(scene, composition options) from one reading of the file; see :func:`read_scene`."""
    data, name = read_bytes(source, name)
    text = _text_chunks(data, name)
    return _scene(text, name), _options(text, name)


def _scene(text: Mapping[str, str], name: str) -> Scene:
    from ..io.scenefile import SceneFileError, scene_from_string

    if SCENE_KEY not in text:
        raise PngSceneError(f"{name}: this PNG has no embedded scene (no {SCENE_KEY!r} text chunk); "
                            "only PNGs written by 'explorer render' or the web explorer's "
                            "screenshot button carry one")
    try:
        return scene_from_string(text[SCENE_KEY], source=name)
    except SceneFileError as exc:
        detail = f"{exc.field}: {exc.reason}" if exc.field else exc.reason
        raise PngSceneError(f"{name}: the embedded scene is not valid: {detail}") from None


def _options(text: Mapping[str, str], name: str) -> dict[str, Any]:
    if OPTIONS_KEY not in text:
        return dict(OPTION_DEFAULTS)
    chunk = f"the {OPTIONS_KEY!r} text chunk"
    try:
        check_json(text[OPTIONS_KEY], name, what=f"{chunk} (one flat JSON object)",
                   max_chars=MAX_OPTIONS_CHARS, max_nesting=1)
        options = json.loads(text[OPTIONS_KEY])
    except TextLimitError as exc:        # before json: nesting 100000 deep is a RecursionError
        raise PngSceneError(f"{name}: {exc.reason}") from None
    except ValueError as exc:
        raise PngSceneError(f"{name}: {chunk} is not JSON ({exc})") from None
    if not isinstance(options, dict):
        raise PngSceneError(f"{name}: {chunk} must hold a JSON object")
    return _check_options(options, name)
