"""A share link opened by a page that follows the teacher: the link's scene, drawn once, small.

A follower's views show the teacher's scene — that is what following means — so a ``?scene=…``
link opened without the teacher's token cannot take them over.  Instead of ignoring the link
silently, the page asks for a **preview**: the link's scene rendered once at
:data:`PREVIEW_SIDE`² on the session's render thread and answered to that page alone (it never
enters the shared page state).  The render thread is the teacher's, so previews are rationed:
one at a time, :data:`PREVIEW_BURST` at once and then one every ``1 / PREVIEW_RATE`` seconds for
the whole server; beyond that the page is told plainly why there is none.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

from ...core.models import REFLECTION_MODELS
from ...core.scene import Scene
from . import files
from .present import jpeg_data_url, view_pixels
from .state import StateError

#: Side of a preview's views in pixels (two fit side by side on a 1280×720 projector).
PREVIEW_SIDE = 320
#: Previews at once for the whole server, then ``PREVIEW_RATE`` per second.
PREVIEW_BURST, PREVIEW_RATE = 4.0, 0.2
#: What a follower's page says about the views beside a preview.
FOLLOWING = ("Your page follows the teacher's explorer (view only), so its views show the teacher's "
             "scene, not this link's. The link's scene, drawn once:")
BUSY = ("The link's scene is not drawn now: the teacher's explorer is busy drawing other previews. "
        "Try again in a minute (reload the page), or open the link in your own explorer.")


class Previews:
    """The server's ration of previews (any thread may ask; one renders at a time).

    >>> p = Previews(burst=1, rate=0.0)
    >>> p.take(), p.take()
    (True, False)
    """

    def __init__(self, burst: float = PREVIEW_BURST, rate: float = PREVIEW_RATE) -> None:
        self.burst, self.rate = burst, rate
        self._level, self._stamp = burst, time.monotonic()
        self._lock = threading.Lock()
        self._drawing = False

    def take(self) -> bool:
        """One preview may be drawn now (then :meth:`done` when it is); False: none for now."""
        with self._lock:
            now = time.monotonic()
            self._level = min(self.burst, self._level + (now - self._stamp) * self.rate)
            self._stamp = now
            if self._drawing or self._level < 1.0:
                return False
            self._level -= 1.0
            self._drawing = True
            return True

    def done(self) -> None:
        with self._lock:
            self._drawing = False


def preview_scene(search: Any) -> Scene:
    """The scene of a page address's ``?scene=…`` at the preview's size (refused: StateError)."""
    scene = files.scene_from_link(search)
    if scene is None:
        raise StateError("this page's address has no scene link (?scene=…) to preview")
    return scene.with_(view=replace(scene.view, size=(PREVIEW_SIDE, PREVIEW_SIDE)))


def preview(scene: Scene, draw: Callable[[Scene], Mapping[str, Any]]) -> dict[str, Any]:
    """The preview's answer: ``{"note", "views": [{"title", "src"}]}`` — each model of
    ``scene`` drawn by ``draw(scene) → {model: Frame}`` (on the render thread) as a JPEG."""
    try:
        frames = draw(scene)
    except Exception as exc:  # noqa: BLE001 - the page is told why; the render thread carries on
        return {"error": f"the link's scene could not be drawn: {files.public_message(str(exc))}"}
    views = [{"title": REFLECTION_MODELS[m].title,
              "src": jpeg_data_url(view_pixels(frames[m], scene.view.display, False))}
             for m in scene.view.models if m in frames]
    return {"note": FOLLOWING, "views": views}
