"""A card of the page: where it sits and how it is built.

The explorer builds its own cards (material, lights, shading & mesh, viewer, display, scene files)
and those the server's plug-ins offer (:mod:`explorer.web.server.plugins`: the lessons, the
accuracy card, the class bars), so a part of the explorer plugs in without editing the layout.
``where="drawer"`` puts a panel in the controls drawer, ``where="side"`` beside the views,
``where="below"`` under them, ``where="toolbar"`` in the app bar (no card: ``build`` adds a
button or a menu).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class Panel:
    """A card of the page: ``build()`` adds its widgets (it runs inside the card)."""

    key: str
    title: str
    build: Callable[[], None]
    icon: str = "mdi-tune"
    where: Literal["drawer", "side", "below", "toolbar"] = "drawer"
    order: int = 100
    open: bool = False          #: expanded when the page opens
    show: str | None = None     #: a page expression: the card is there only while it is true
