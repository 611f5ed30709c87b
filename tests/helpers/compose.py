"""Colour changes composed in the page, in Chromium (explorer.web.session.tint, static/tint.js and
static/tint_gl.js): open a teacher's page and count what its websocket brought (:class:`Wire`), wait
until it holds the views' weights, read a composed canvas back, compare it with the core's pixels.

The page composes with WebGL2 where a GPU draws it (``window.explorerTint.path == "webgl2"``), else
on a 2D canvas.  Headless Chromium has SwiftShader's WebGL2, drawn on the CPU, which the page leaves
alone; :data:`AS_IF_GPU`, a page init script, gives it a GPU's name so the WebGL2 path runs on it;
:data:`NO_WEBGL2` takes WebGL2 away as a machine without it would."""

from __future__ import annotations

import base64
import io
import math
from collections.abc import Sequence

import numpy as np
from PIL import Image

import explorer as ex
from explorer.io.scenelink import scene_to_url_param
from helpers.browser import BASE, in_middle

HELD = "n => window.explorerTint && window.explorerTint.weights >= n"
COMPOSED = "n => window.explorerTint.composed >= n"
#: A page init script: the page's WebGL2 names a GPU as what draws it (UNMASKED_RENDERER_WEBGL).
AS_IF_GPU = """(() => {
  const get = WebGL2RenderingContext.prototype.getParameter;
  WebGL2RenderingContext.prototype.getParameter = function (name) {
    return name === 0x9246 ? "Test GPU (renamed by the test)" : get.call(this, name);
  };
})()"""
#: A page init script: the page gets no WebGL2 context (a browser or machine without it).
NO_WEBGL2 = """(() => {
  const get = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, ...rest) {
    return kind === "webgl2" ? null : get.call(this, kind, ...rest);
  };
})()"""


class Wire:
    """What the server sent one page over its websocket (frames holding a JPEG, weights messages),
    and what the page wrote to its console (``console``: the texts, in order)."""

    def __init__(self, page) -> None:
        self.frames: list[bytes] = []
        self.console: list[str] = []
        page.on("websocket", lambda ws: ws.on("framereceived", self._got))
        page.on("console", lambda message: self.console.append(message.text))

    def _got(self, payload) -> None:
        self.frames.append(payload if isinstance(payload, bytes) else payload.encode())

    def count(self, marker: bytes) -> int:
        return sum(marker in f for f in self.frames)

    def images(self) -> int:
        return self.count(b"data:image/jpeg")

    def weights(self) -> int:
        return self.count(b"explorer.weights")


def open_page(browser, url: str, scene: ex.Scene | None = BASE, init_scripts: Sequence[str] = ()):
    """A new context's page at ``url`` showing ``scene`` (None: no link); ``init_scripts`` run in
    it before the page's own scripts.  Returns (context, page, wire)."""
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    for script in init_scripts:
        context.add_init_script(script)
    page = context.new_page()
    wire = Wire(page)
    link = "" if scene is None else ("&" if "?" in url else "?") + "scene=" + scene_to_url_param(scene)
    page.goto(url + link)
    page.wait_for_function("() => window.trame && window.trame.state "
                           "&& window.trame.state.get('scene_seq')")
    return context, page, wire


def hold_weights(page) -> None:
    """Wait until the page holds the weights of the frame it shows and the server knows it."""
    n = page.evaluate("window.explorerTint.weights")
    page.wait_for_function(HELD, arg=max(n, 1), timeout=30_000)
    page.wait_for_timeout(400)                       # a frame after settling sends new weights
    page.wait_for_function(HELD, arg=page.evaluate("window.explorerTint.weights"), timeout=30_000)
    page.evaluate("window.trame.trigger('scene_link')")   # after the page's "held" (calls keep order)


def canvas_pixels(page, view: str) -> np.ndarray:
    """The canvas of view ``view`` ("a", "b", "diff") as (H, W, 3) int."""
    url = page.evaluate(f"document.getElementById('cv-{view}').toDataURL('image/png')")
    return decoded(url).astype(int)


def decoded(url: str) -> np.ndarray:
    """A data URL's image as (H, W, 3) uint8."""
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB"))


def assert_like_core(shown: np.ndarray, core: np.ndarray, mask: np.ndarray, what: str) -> None:
    """Within 1 level on ≥ 99 % of the covered pixels, and black elsewhere."""
    close = (np.abs(shown - core.astype(int)) <= 1).all(axis=-1)
    assert close[mask].mean() >= 0.99, (what, close[mask].mean())
    assert not shown[~mask].any(), what


def assert_on_screen(page, view: str, image: np.ndarray) -> None:
    """The screen shows ``image`` where view ``view`` is: visible, at its size, its pixels."""
    page.evaluate("document.activeElement && document.activeElement.blur()")   # no slider tooltip
    box = page.locator(f"#view-{view} .view-box")
    in_middle(box)
    canvas = page.locator(f"#cv-{view}")
    assert canvas.is_visible()
    h, w = image.shape[:2]
    size = canvas.bounding_box()
    assert round(size["width"]) == w and round(size["height"]) == h
    # the screen pixels wholly inside the canvas (its box may start between two: the views' titles)
    x, y = math.ceil(size["x"]), math.ceil(size["y"])
    col, row = math.floor(x + 0.5 - size["x"]), math.floor(y + 0.5 - size["y"])   # their first image pixel
    shot = page.screenshot(clip={"x": x, "y": y, "width": w - col, "height": h - row})
    shot = np.asarray(Image.open(io.BytesIO(shot)).convert("RGB")).astype(int)
    part = image[row:, col:]
    assert shot.shape == part.shape and np.abs(shot - part).mean() < 1.0, (view, np.abs(shot - part).mean())
