"""PNG files that carry their scene: write the picture with the scene as a text chunk, read it back.

The scene (after every command-line override) is stored as an uncompressed iTXt chunk with the
key :data:`SCENE_KEY`, its value the scene file text of :func:`explorer.scenefile.scene_to_string`;
how the picture was composed (difference panel, clipped marks, scale) goes into a second iTXt
chunk :data:`OPTIONS_KEY` as a small JSON object.  ``explorer render shot.png -o again.png`` reads
both and renders the same picture again.

Reading looks at the text chunks only (after Pillow has checked every chunk's CRC); nothing from
the file is executed — the scene text goes through the scene-file parser, the options through
``json`` and a check of each value.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from PIL import Image, PngImagePlugin

from ..scene import Scene

SCENE_KEY = "lighting-explorer-scene"
OPTIONS_KEY = "lighting-explorer-render"
SOFTWARE = "Lighting Explorer"

#: Composition options stored in :data:`OPTIONS_KEY`, with their types and defaults.
OPTION_DEFAULTS: dict[str, Any] = {"diff": False, "mark_clipped": False, "scale": 1}

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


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
    from ..scenefile import scene_to_string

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
    """Write :func:`png_bytes` to ``path`` (via a temporary file: never a half-written PNG)."""
    data = png_bytes(image, scene, options=options)
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent or ".")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def is_png(path_or_bytes: str | os.PathLike[str] | bytes) -> bool:
    """Whether the file (or bytes) starts with the PNG signature."""
    if isinstance(path_or_bytes, (bytes, bytearray)):
        return bytes(path_or_bytes[:8]) == PNG_SIGNATURE
    with open(path_or_bytes, "rb") as fh:
        return fh.read(8) == PNG_SIGNATURE


def _read(path_or_bytes: str | os.PathLike[str] | bytes) -> tuple[bytes, str]:
    if isinstance(path_or_bytes, (bytes, bytearray)):
        return bytes(path_or_bytes), "PNG data"
    name = os.fspath(path_or_bytes)
    try:
        return Path(name).read_bytes(), name
    except OSError as exc:
        raise PngSceneError(f"{name}: cannot read the file ({exc.strerror or exc})") from None


def read_text_chunks(path_or_bytes: str | os.PathLike[str] | bytes) -> dict[str, str]:
    """The PNG's text chunks (tEXt, zTXt, iTXt before the image data) as key → text.

    Raises :class:`PngSceneError` if the data is not a PNG or any chunk is damaged (bad CRC,
    truncated file).
    """
    data, name = _read(path_or_bytes)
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


def read_scene(path_or_bytes: str | os.PathLike[str] | bytes) -> Scene:
    """The scene embedded by :func:`png_bytes`.

    Raises :class:`PngSceneError` (a ``ValueError``) naming the file if it is not a PNG, is
    damaged, has no embedded scene, or the scene text is not a valid scene.
    """
    return read_embedded(path_or_bytes)[0]


def read_options(path_or_bytes: str | os.PathLike[str] | bytes) -> dict[str, Any]:
    """The composition options stored by :func:`png_bytes` (defaults if that chunk is absent)."""
    return read_embedded(path_or_bytes)[1]


def read_embedded(path_or_bytes: str | os.PathLike[str] | bytes) -> tuple[Scene, dict[str, Any]]:
    """(scene, composition options) from one reading of the file; see :func:`read_scene`."""
    text = read_text_chunks(path_or_bytes)
    name = _read_name(path_or_bytes)
    return _scene(text, name), _options(text, name)


def _scene(text: Mapping[str, str], name: str) -> Scene:
    from ..scenefile import scene_from_string

    if SCENE_KEY not in text:
        raise PngSceneError(f"{name}: this PNG has no embedded scene (no {SCENE_KEY!r} text chunk); "
                            "only PNGs written by 'explorer render' or the web explorer's "
                            "screenshot button carry one")
    try:
        return scene_from_string(text[SCENE_KEY])
    except ValueError as exc:
        raise PngSceneError(f"{name}: the embedded scene is not valid: {exc}") from None


def _options(text: Mapping[str, str], name: str) -> dict[str, Any]:
    if OPTIONS_KEY not in text:
        return dict(OPTION_DEFAULTS)
    try:
        options = json.loads(text[OPTIONS_KEY])
    except ValueError as exc:
        raise PngSceneError(f"{name}: the {OPTIONS_KEY!r} text chunk is not JSON ({exc})") from None
    if not isinstance(options, dict):
        raise PngSceneError(f"{name}: the {OPTIONS_KEY!r} text chunk must hold a JSON object")
    return _check_options(options, name)


def _read_name(path_or_bytes: str | os.PathLike[str] | bytes) -> str:
    return "PNG data" if isinstance(path_or_bytes, (bytes, bytearray)) else os.fspath(path_or_bytes)
