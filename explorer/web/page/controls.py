"""The page's controls: one helper per kind of widget, each labelled in the lecture's symbols.

The helpers here (:func:`slider`, :func:`toggle`, :func:`colour`, :func:`tip`) give every control
a label in the lecture's symbols and a tooltip with its meaning and range.
"""

from __future__ import annotations

import html as _html
import re
from collections.abc import Sequence
from typing import Any

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from ..session.controls import CONTROLS

# --- control helpers ------------------------------------------------------------------------------

def attrs(**values: str) -> list[str]:
    """Raw HTML attributes (``data_tip`` → ``data-tip="…"``), escaped, for ``raw_attrs=``."""
    return [f'{k.replace("_", "-")}="{_html.escape(str(v), quote=True)}"' for k, v in values.items()]


def tip(text: str) -> None:
    """A tooltip for the enclosing element (hover or keyboard focus shows it)."""
    # the tooltip's own element has role=tooltip and stays in the page: it needs a name too
    v3.VTooltip(activator="parent", text=text, location="end", max_width=340, open_delay=350,
                raw_attrs=attrs(aria_label=text))


def icon_button(icon: str | tuple[str], label: str, tooltip: str, **kwargs: Any) -> None:
    """A round icon button: its glyph (a ``VIcon`` in the slot — in Vuetify 3 slot content replaces
    ``VBtn(icon=…)``'s own icon, so a tooltip there would leave the button blank), a short
    accessible name ``label`` and a ``tooltip``.  ``icon`` may be a binding ``("expression",)``."""
    extra = kwargs.pop("raw_attrs", [])
    with v3.VBtn(icon=True, raw_attrs=[*attrs(aria_label=label), *extra], **kwargs):
        v3.VIcon(icon=icon, raw_attrs=['aria-hidden="true"'])
        tip(tooltip)


def short_name(label: str, tooltip: str) -> str:
    """A control's accessible name: its symbol and a few words ("k_d, diffuse coefficient"), taken
    from a tooltip "k_d — diffuse coefficient, 0…1: …" (the tooltip itself is its description).

    >>> short_name("k_d", "k_d — diffuse coefficient, 0…1: E_d = I·C_d·k_d·cos α")
    'k_d, diffuse coefficient'
    >>> short_name("C_d", "C_d — diffuse (material) colour, RGB; used by E_a and E_d")
    'C_d, diffuse colour'
    >>> short_name("azimuth", "direction towards the light: angle around the vertical axis")
    'azimuth'
    """
    symbol, sep, rest = tooltip.partition(" — ")
    if not sep or symbol != label:
        return label
    rest = re.sub(r"\s*\([^)]*\)", "", rest)          # "(material)", "(scales the colour)"
    words = re.split(r"[,:;]", rest, maxsplit=1)[0].strip()
    return f"{label}, {words}" if words else label


def describe(key: str, tooltip: str, valuetext: str | None = None) -> list[str]:
    """Attributes of a control's wrapper that ``static/explorer.js`` hands to the slider's thumb
    (which Vuetify renders): the description (an element ``desc-<key>``) and ``aria-valuetext``."""
    out = attrs(data_tip=tooltip, data_desc=f"desc-{key}")
    if valuetext is not None:
        out.append(f':data-valuetext="{_html.escape(valuetext, quote=True)}"')
    return out


def slider(key: str, label: str, tooltip: str, low: float, high: float, step: float, *,
           digits: int = 2, name: str | None = None, **kwargs: Any) -> None:
    """A labelled slider bound to ``key`` with its value shown and a tooltip; its accessible name
    is ``name`` (default :func:`short_name`), it announces "label = value", its tooltip is its
    description."""
    value = f"Number({key}).toFixed({digits})"
    with html.Div(classes="control", id=f"ctl-{key}",
                  raw_attrs=describe(key, tooltip, f"'{label} = ' + {value}")):
        with v3.VSlider(v_model=(key,), label=label, min=low, max=high, step=step,
                        density="compact", hide_details=True, color="primary",
                        name=name or short_name(label, tooltip), **kwargs):
            with v3.Template(v_slot_append=True):
                html.Span(f"{{{{ {value} }}}}", classes="value", raw_attrs=['aria-hidden="true"'])
        html.Span(tooltip, id=f"desc-{key}", classes="sr-only")
        tip(tooltip)


def slider_for(key: str) -> None:
    """The slider of control ``key`` as the control table has it
    (:data:`explorer.web.session.controls.CONTROLS`): its symbol, tooltip, range and step; a slider
    that covers only part of what the core accepts gets a typed-in field for the rest."""
    c = CONTROLS[key]
    if c.slider is None:
        raise ValueError(f"control {key!r} has no slider in the control table")
    low, high, step = c.slider
    if not c.typed:
        slider(key, c.symbol, c.tooltip, low, high, step, digits=c.digits, name=c.name or None)
        return
    name = c.name or short_name(c.symbol, c.tooltip)
    with html.Div(classes="control", id=f"ctl-{key}",
                  raw_attrs=describe(key, c.tooltip, f"'{c.symbol} = ' + {key}")):
        with v3.VSlider(v_model=(key,), label=c.symbol, min=low, max=high, step=step, density="compact",
                        hide_details=True, color="primary", name=name):
            with v3.Template(v_slot_append=True):
                v3.VTextField(v_model_number=(key,), type="number", min=c.limit[0], max=c.limit[1],
                              density="compact", hide_details=True, variant="outlined", classes="h-field",
                              raw_attrs=attrs(aria_label=f"{name}, exact"))
        html.Span(c.tooltip, id=f"desc-{key}", classes="sr-only")
        tip(c.tooltip)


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
        html.Input(type="color", v_model=(key,),
                   raw_attrs=attrs(aria_label=short_name(label, tooltip), aria_describedby=f"desc-{key}"))
        html.Span(tooltip, id=f"desc-{key}", classes="sr-only")
        tip(tooltip)


def switch_for(key: str) -> None:
    """The on/off switch of control ``key`` as the control table has it (symbol, tooltip)."""
    c = CONTROLS[key]
    switch(key, c.symbol, c.tooltip)


def colour_for(key: str) -> None:
    """The colour picker of control ``key`` as the control table has it (symbol, tooltip)."""
    c = CONTROLS[key]
    colour(key, c.symbol, c.tooltip)


def select(key: str, label: str, tooltip: str, items: Any, **kwargs: Any) -> None:
    """A drop-down bound to ``key``."""
    with html.Div(classes="control", id=f"ctl-{key}", raw_attrs=attrs(data_tip=tooltip)):
        v3.VSelect(v_model=(key,), label=label, items=items, density="compact", hide_details=True, **kwargs)
        tip(tooltip)


def note(text: str, **kwargs: Any) -> None:
    """A short explanatory line in the lecture's words."""
    html.Div(text, classes="note", **kwargs)
