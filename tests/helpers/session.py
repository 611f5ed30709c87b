"""A page without a browser: :class:`Page` drives an :class:`explorer.web.session.session.Session`
and keeps what it published, as a page would; :func:`small_scene` is a quick scene to render."""

from __future__ import annotations

import base64
import io

import numpy as np
from PIL import Image

import explorer as ex
from explorer.web.session.session import Session

SIZE = (64, 64)


def small_scene(**changes) -> ex.Scene:
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=24), lights=(ex.PointLight(position=(2, 2, 4)),),
                     view=ex.ViewOptions(size=SIZE))
    return scene.with_(**changes) if changes else scene


class Page:
    """A session plus everything it published, as a page would hold it (``values``) and in the
    order it came (``published``); ``send_weights`` as the web app's (None: the page composes nothing)."""

    def __init__(self, scene: ex.Scene | None = None, *, send_weights=None) -> None:
        self.values: dict = {}
        self.published: list[dict] = []
        self.session = Session(scene or small_scene(), publish=self._publish, send_weights=send_weights)
        self.values.update(self.session.state())

    def _publish(self, updates: dict) -> None:
        self.published.append(dict(updates))
        self.values.update(updates)

    def change(self, **changes):
        self.values.update(changes)
        updates = self.session.on_change(dict(self.values), set(changes))
        self.values.update(updates)
        return updates

    def settle(self):
        assert self.session.worker.wait_idle(60)
        return self.values

    def pixels(self, key="img_a") -> np.ndarray:
        url = self.settle()[key]
        assert url.startswith("data:image/jpeg;base64,")
        return np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB"))


class Composing(Page):
    """A session whose page composes: the weights it was sent (``sent``), besides what was published."""

    def __init__(self, scene: ex.Scene | None = None) -> None:
        self.sent: list[dict] = []
        super().__init__(scene, send_weights=self.sent.append)
