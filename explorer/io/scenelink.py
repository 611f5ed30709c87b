"""A scene packed into a link: compact scene-file TOML, zlib-compressed, URL-safe base64.

``scene_to_url_param(scene)`` gives the value of a ``?scene=`` parameter and
``scene_from_url_param(param)`` reads it back.
Reading refuses a parameter longer than :data:`MAX_URL_PARAM_CHARS`, never inflates more than
:data:`~explorer.io.sceneformat.MAX_SCENE_BYTES` (a zip bomb stops there), and hands the text to
:func:`explorer.io.scenefile.scene_from_string`, whose size, key-depth and nesting checks
(:mod:`explorer.io.textlimits`) run before the TOML parser: a short link cannot hold a scene that
takes long to parse.

>>> from explorer.core.scene import Scene
>>> s = Scene(viewer="infinite"); scene_from_url_param(scene_to_url_param(s)) == s
True
"""

from __future__ import annotations

import base64
import binascii
import re
import zlib

from ..core.scene import Scene
from .scenefile import scene_from_bytes
from .sceneformat import MAX_SCENE_BYTES, SceneFileError
from .scenewriter import scene_to_string

#: Longest link parameter accepted by :func:`scene_from_url_param`.
MAX_URL_PARAM_CHARS = 64 * 1024
SOURCE = "<url>"


def scene_to_url_param(scene: Scene) -> str:
    """The scene packed for a link: compact TOML, zlib-compressed, URL-safe base64 without padding."""
    raw = scene_to_string(scene, compact=True).encode("utf-8")
    return base64.urlsafe_b64encode(zlib.compress(raw, 9)).rstrip(b"=").decode("ascii")


def scene_from_url_param(param: str) -> Scene:
    """Unpack :func:`scene_to_url_param`; refuses anything longer than a scene could be."""
    return scene_from_bytes(unpack(param), SOURCE)


def unpack(param: str) -> bytes:
    """The scene-file bytes in a link parameter (checked: characters, length, zlib stream)."""
    if not isinstance(param, str):
        raise SceneFileError(SOURCE, None, f"a scene link parameter is a str, got {type(param).__name__}")
    if len(param) > MAX_URL_PARAM_CHARS:
        raise SceneFileError(SOURCE, None, f"scene link parameter longer than {MAX_URL_PARAM_CHARS} "
                                           "characters")
    if not re.fullmatch(r"[A-Za-z0-9_-]*", param):
        raise SceneFileError(SOURCE, None, "not a scene link: allowed characters are A-Z a-z 0-9 - _")
    try:
        packed = base64.urlsafe_b64decode(param + "=" * (-len(param) % 4))
        unpacker = zlib.decompressobj()
        raw = unpacker.decompress(packed, MAX_SCENE_BYTES + 1)
    except (binascii.Error, zlib.error):
        raise SceneFileError(SOURCE, None, "not a scene link (damaged or cut short)") from None
    if len(raw) > MAX_SCENE_BYTES or unpacker.unconsumed_tail:
        raise SceneFileError(SOURCE, None, f"scene link unpacks to more than {MAX_SCENE_BYTES} bytes")
    if not unpacker.eof or unpacker.unused_data:
        raise SceneFileError(SOURCE, None, "not a scene link (damaged or cut short)")
    return raw
