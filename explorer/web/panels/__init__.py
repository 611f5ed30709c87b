"""The drawer's cards, one small function each, and the registry other parts plug into.

A :class:`Panel` is a titled card: the explorer builds the built-in ones (material, lights,
shading & mesh, viewer, display, scene files) and then every panel that an optional module offers
(:data:`PLUGIN_MODULES`: a module with a function ``panels(app) -> list[Panel]``), so the
lessons and the accuracy panel plug in without editing the web UI.  ``where="drawer"`` puts a
panel in the controls drawer, ``where="side"`` beside the views, ``where="below"`` under them.

The helpers here (:func:`slider`, :func:`toggle`, :func:`colour`, :func:`tip`) give every control
a label in the lecture's symbols and a tooltip with its meaning and range.
"""

from __future__ import annotations

import html as _html
import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from trame.widgets import html
from trame.widgets import vuetify3 as v3

#: Modules that may offer panels: ``panels(app) -> list[Panel]`` (missing modules are skipped).
PLUGIN_MODULES = ("explorer.web.panels.lessons", "explorer.web.panels.accuracy", "explorer.lessons.web",
                  "explorer.study.web")


@dataclass(frozen=True)
class Panel:
    """A card of the page: ``build(app)`` adds its widgets (it runs inside the card)."""

    key: str
    title: str
    build: Callable[[Any], None]
    icon: str = "mdi-tune"
    where: Literal["drawer", "side", "below"] = "drawer"
    order: int = 100
    open: bool = False          #: expanded when the page opens


def plugin_panels(app: Any, modules: Sequence[str] = PLUGIN_MODULES) -> list[Panel]:
    """Panels offered by the optional modules (a module that is not there offers none)."""
    out: list[Panel] = []
    for name in modules:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name and (name == exc.name or name.startswith(exc.name + ".")):
                continue
            raise
        out.extend(module.panels(app))
    return out


# --- control helpers ------------------------------------------------------------------------------

def attrs(**values: str) -> list[str]:
    """Raw HTML attributes (``data_tip`` → ``data-tip="…"``), escaped, for ``raw_attrs=``."""
    return [f'{k.replace("_", "-")}="{_html.escape(str(v), quote=True)}"' for k, v in values.items()]


def tip(text: str) -> None:
    """A tooltip for the enclosing element (hover or keyboard focus shows it)."""
    v3.VTooltip(activator="parent", text=text, location="end", max_width=340, open_delay=350)


def slider(key: str, label: str, tooltip: str, low: float, high: float, step: float, *,
           digits: int = 2, **kwargs: Any) -> None:
    """A labelled slider bound to ``key`` with its value shown and a tooltip."""
    with html.Div(classes="control", id=f"ctl-{key}", raw_attrs=attrs(data_tip=tooltip)):
        with v3.VSlider(v_model=(key,), label=label, min=low, max=high, step=step,
                        density="compact", hide_details=True, color="primary",
                        raw_attrs=attrs(aria_label=f"{label}: {tooltip}"), **kwargs):
            with v3.Template(v_slot_append=True):
                html.Span(f"{{{{ Number({key}).toFixed({digits}) }}}}", classes="value")
        tip(tooltip)


def toggle(key: str, items: Sequence[tuple[str, str]], tooltip: str, *, label: str | None = None) -> None:
    """Exclusive buttons (value, text) bound to ``key``."""
    with html.Div(classes="control", id=f"ctl-{key}", raw_attrs=attrs(data_tip=tooltip)):
        if label:
            html.Div(label, classes="control-label")
        with v3.VBtnToggle(v_model=(key,), mandatory=True, density="compact", divided=True,
                           variant="outlined", color="primary", classes="flex-wrap"):
            for value, text in items:
                v3.VBtn(text, value=value, size="small", classes="text-none")
        tip(tooltip)


def switch(key: str, label: str, tooltip: str) -> None:
    """An on/off switch bound to ``key``."""
    with html.Div(classes="control", id=f"ctl-{key}", raw_attrs=attrs(data_tip=tooltip)):
        v3.VSwitch(v_model=(key,), label=label, density="compact", hide_details=True, color="primary")
        tip(tooltip)


def colour(key: str, label: str, tooltip: str) -> None:
    """A native colour picker (keyboard operable, no extra assets) bound to '#rrggbb' ``key``."""
    with html.Label(classes="control colour", id=f"ctl-{key}", raw_attrs=attrs(data_tip=tooltip)):
        html.Span(label, classes="control-label")
        html.Input(type="color", v_model=(key,), raw_attrs=attrs(aria_label=f"{label}: {tooltip}"))
        tip(tooltip)


def select(key: str, label: str, tooltip: str, items: Any, **kwargs: Any) -> None:
    """A drop-down bound to ``key``."""
    with html.Div(classes="control", id=f"ctl-{key}", raw_attrs=attrs(data_tip=tooltip)):
        v3.VSelect(v_model=(key,), label=label, items=items, density="compact", hide_details=True, **kwargs)
        tip(tooltip)


def note(text: str, **kwargs: Any) -> None:
    """A short explanatory line in the lecture's words."""
    html.Div(text, classes="note", **kwargs)
