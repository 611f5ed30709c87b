"""What the scene-file format is, for the modules that read it, write it and pack it into links.

:mod:`explorer.io.scenefile` (reading, and the format's documentation), :mod:`explorer.io.scenewriter`
(writing) and :mod:`explorer.io.scenelink` (links) share these: the version, the size limits,
the tables and the one error type.
"""

from __future__ import annotations

from ..core.lights import AmbientLight
from ..core.material import Material
from ..core.scene import Camera, MeshSpec, ViewOptions

FORMAT_VERSION = 1
#: Largest scene file (and decompressed link) accepted; a real scene is a few kilobytes.
MAX_SCENE_BYTES = 1 << 20
#: Longest scene text handed to the TOML parser (from a file, a link, an upload or a PNG chunk).
#: A scene file with every field and comment is under 3 kB; tomllib reads 64 KiB of the worst
#: flat TOML (one long array) in about 45 ms, 1 MiB in 0.7 s.
MAX_SCENE_CHARS = 64 * 1024
#: The scene's tables, in the order they are written: [name] → the value type it holds.
TABLES: dict[str, type] = {"mesh": MeshSpec, "material": Material, "ambient": AmbientLight,
                           "camera": Camera, "view": ViewOptions}


class SceneFileError(ValueError):
    """A scene file, text or link that cannot be read (or a scene that cannot be saved).

    ``source`` names the file (or ``"<string>"``, ``"<url>"``), ``field`` the dotted path of the
    field (``"lights[1].attenuation"``, None for the file as a whole), ``reason`` what is wrong
    and what is allowed; ``line``/``column`` are set for TOML syntax errors.
    """

    def __init__(self, source: str, field: str | None, reason: str, *, line: int | None = None,
                 column: int | None = None) -> None:
        self.source, self.field, self.reason, self.line, self.column = source, field, reason, line, column
        super().__init__(f"{source}: {field}: {reason}" if field else f"{source}: {reason}")
