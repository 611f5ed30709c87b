"""Colour changes composed in the page: the term weights W once per geometry, the colours C per change.

Every view is E = Σ_t W_t·C_t per pixel (:meth:`explorer.renderer.frame.Frame.term_weights`): the
weights W carry the lighting's geometry (n·l, the lobes, f_att — everything the lecture computes per
point), the term colours C the constants (k_a·I_a·C_d, I·k_d·C_d, I·k_s·C_s).  A change that keeps
:func:`explorer.core.evaluate.weight_key` — k_a, k_d, C_d, C_s, I_a, a light's colour or intensity, k_s
without Fresnel, the display mapping — changes only C.  So:

1. after a frame whose geometry is new, once the controls pause, the server sends the page the W of
   each view as one binary websocket message (float16, or float32 where a weight exceeds float16's
   range), to the pages that change the scene only (a follower keeps getting JPEGs);
2. the page says which weights it holds (``weights_held``);
3. a colour change then sends the page only C (:func:`tint`, a few numbers in the state), and the
   page multiplies and adds (``static/tint.js``): E, the display mapping of ``Frame.to_uint8``,
   clipped pixels, the |Δ| view.  The server still re-colours its own frame (probe, save, screenshot
   and followers stay exact), but sends no new image to a page that composes.

Nothing here evaluates lighting: W and C come from the core.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ...core.evaluate import term_colors, weight_key
from ...core.scene import Scene

#: The websocket topic of the weights messages (``static/tint.js`` subscribes to it).
WEIGHTS_TOPIC = "explorer.weights"
#: The largest finite float16: weights above it go as float32.
FLOAT16_MAX = 65504.0
#: Frames with more pixels than this (1024²) are not composed in the page: at 2048² two views'
#: weights for four lights are ~150 MB, more than a page's send queue holds; they come as images.
MAX_WEIGHT_PIXELS = 1024 * 1024


def geometry(scene: Scene, size: tuple[int, int]) -> tuple[Any, ...]:
    """Everything the views' weights W depend on: mesh, camera, shading, the models shown, the
    frame size and the plans' :func:`~explorer.core.evaluate.weight_key` (not the colours)."""
    models = scene.view.models
    return (scene.mesh, scene.camera, scene.view.shading, models, tuple(size),
            weight_key([scene.plan(m) for m in models]))


def weights_message(frames: Mapping[str, Any], keys: Mapping[str, str], wid: int) -> dict[str, Any]:
    """The binary message with every view's weights: ``{"wid", "width", "height", "mask", "heat",
    "clip", "views": {slot: {"terms", "dtype", "w"}}}`` — ``mask`` the covered pixels of any view
    (row by row, one bit each, ``np.packbits`` order), ``w`` the (terms, covered) weights of those
    pixels as little-endian bytes (off the surface every weight is 0: not sent), ``heat`` the |Δ|
    view's colour table (256 × RGB bytes), ``clip`` the colour of clipped pixels."""
    from ...export.compose import CLIPPED_COLOR, colormap_table

    first = next(iter(frames.values()))
    height, width = first.rgb.shape[:2]
    mask = np.zeros((height, width), dtype=bool)
    views = {}
    weights = {model: frame.term_weights()[0] for model, frame in frames.items()}
    for frame in frames.values():
        mask |= np.asarray(frame.mask, bool)
    for model, w in weights.items():
        w = w[:, mask]
        wide = not float(np.abs(w).max(initial=0.0)) < FLOAT16_MAX
        data = w.astype("<f4" if wide else "<f2")
        views[keys[model]] = {"terms": int(w.shape[0]), "dtype": "float32" if wide else "float16",
                              "w": data.tobytes()}
    return {"wid": int(wid), "width": int(width), "height": int(height),
            "mask": np.packbits(mask).tobytes(), "heat": colormap_table().tobytes(),
            "clip": list(CLIPPED_COLOR), "views": views}


def tint(scene: Scene, keys: Mapping[str, str], wid: int, seq: int, *, show_clipped: bool,
         show_diff: bool) -> dict[str, Any]:
    """The page-state value ``tint``: the term colours C of every view for the weights ``wid``, and
    how to display them — ``{"wid", "seq", "display", "clipped", "diff", "views": {slot: [C…]}}``,
    C row by row (terms × RGB).  ``seq`` orders it against the images (the newer one is shown)."""
    views = {keys[m]: [float(x) for x in term_colors(scene.plan(m)).ravel()] for m in scene.view.models}
    return {"wid": int(wid), "seq": int(seq), "display": scene.view.display,
            "clipped": bool(show_clipped), "diff": bool(show_diff), "views": views}


class Composer:
    """One session's side of composing in the page: which weights it sent, which the page holds,
    and whether a change can be shown by sending colours alone.

    ``send(message)`` delivers a :func:`weights_message` to the pages that compose (None: no page
    composes, e.g. a session without a browser; then every change is rendered and sent as images).
    """

    def __init__(self, send: Any = None) -> None:
        self.send = send
        self.wid = 0                                     #: the number of the last weights sent
        self._sent: tuple[int, tuple[Any, ...]] | None = None
        self._held: tuple[Any, ...] | None = None        #: the geometry of the weights the page holds

    def can_tint(self, scene: Scene, size: tuple[int, int]) -> bool:
        """Whether the page holds the weights of ``scene`` at ``size`` (then C alone shows it)."""
        return self._held is not None and geometry(scene, size) == self._held

    def push(self, scene: Scene, frames: Mapping[str, Any], keys: Mapping[str, str]) -> None:
        """Send the weights of ``frames`` (of ``scene``) unless they were the last sent (worker thread)."""
        if self.send is None or not frames:
            return
        first = next(iter(frames.values()))
        width, height = first.window_size
        if width * height > MAX_WEIGHT_PIXELS:
            return
        geo = geometry(scene, first.window_size)
        if self._sent is not None and self._sent[1] == geo:
            return
        self.wid += 1
        self._sent = (self.wid, geo)
        self.send(weights_message(frames, keys, self.wid))

    def held(self, wid: Any) -> None:
        """The page decoded the weights ``wid`` (only the last sent counts: an older one is stale)."""
        sent = self._sent
        if sent is not None and not isinstance(wid, bool) and wid == sent[0]:
            self._held = sent[1]

    def forget(self) -> None:
        """The page lacks the weights it was sent (a new tab, a reconnect): send images again, and
        the weights with the next frame."""
        self._held = self._sent = None
