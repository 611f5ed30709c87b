"""The content area: two views (each a reflection model of the registry) and |Δ|, their readouts,
and the insight cards.

Each view is a plain ``<img>`` bound to a JPEG data URL, with a ``<canvas>`` over it where the page
composes a colour change itself (:mod:`explorer.web.session.tint`, ``static/tint.js``).  Pointer events on
the image are turned into camera moves in Python (:mod:`explorer.web.session.orbit`): a drag orbits both
views, the wheel zooms, a click without drag probes the pixel; on a focused view the arrow keys
orbit, + / − zoom, 0 resets.
"""

from __future__ import annotations

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from ...core.models import REFLECTION_MODELS
from .controls import attrs, icon_button


def _lookup(table: dict[str, str], key: str) -> str:
    """A template expression: ``table[key]``, the table written in as an object literal with
    single-quoted strings (so that it also fits inside a double-quoted attribute)."""
    for text in (*table, *table.values()):
        if any(c in text for c in "'\"\\<>&{}"):
            raise ValueError(f"{text!r} cannot be written into a page template")
    return "({" + ", ".join(f"'{k}': '{v}'" for k, v in table.items()) + "})[" + key + "]"


#: Each registered model's title, and its formula line, as template expressions of a model key.
MODEL_TITLE = {m.name: m.title for m in REFLECTION_MODELS.values()}
MODEL_FORMULA = {m.name: f"reflection model {m.weight}·{m.lobe}, {m.definition}"
                 for m in REFLECTION_MODELS.values()}
#: What a view does, for assistive technology (its name is short: "Phong view").
VIEW_HELP = ("drag or arrow keys to orbit, wheel or + and − to zoom, 0 resets the camera; click a pixel, "
             "or Enter, to probe it; Shift + arrows move the probe one pixel, Shift + Alt + arrows "
             "ten pixels")
#: What the page says (to a screen reader) after each probe: the pixel, and the probe's own last
#: row "E = …" (the pixel's result, as the core computed it).
PROBE_SAID = ("{{ !probe ? '' : 'probe at row ' + probe.row + ', column ' + probe.col + ': ' + "
              "(probe.background ? 'background' : probe.rows.filter(r => r[0].startsWith('E = '))"
              ".slice(-1).map(r => r[0] + ' = ' + r[1]).join('')) }}")
SHADING_TEXT = ("{{ {flat: 'flat shading (one normal per face)', vertex: 'per-vertex shading (Gouraud)', "
                "pixel: 'per-pixel shading (Phong shading)'}[shading] }}")

# client-side pointer handling: the drag's last position lives in the client-only ``orbit_drag``
_DOWN = ("orbit_drag = {{x: $event.clientX, y: $event.clientY, moved: 0}}; "
         "$event.target.setPointerCapture($event.pointerId)")
_MOVE = ("orbit_drag && (trigger('orbit', [$event.clientX - orbit_drag.x, $event.clientY - orbit_drag.y]), "
         "orbit_drag = {{x: $event.clientX, y: $event.clientY, moved: orbit_drag.moved + "
         "Math.abs($event.clientX - orbit_drag.x) + Math.abs($event.clientY - orbit_drag.y)}})")
_UP = ("orbit_drag && orbit_drag.moved < 4 && trigger('probe', ['{view}', "
       "Math.floor($event.offsetY * $event.target.naturalHeight / $event.target.clientHeight), "
       "Math.floor($event.offsetX * $event.target.naturalWidth / $event.target.clientWidth)]); "
       "orbit_drag = null")
_KEYS = ("['ArrowLeft','ArrowRight','ArrowUp','ArrowDown','+','=','-','0'].includes($event.key) && "
         "($event.preventDefault(), trigger('view_key', [$event.key]))")


def _events(view: str) -> list[str]:
    return [f'@pointerdown="{_DOWN.format()}"', f'@pointermove="{_MOVE.format()}"',
            f'@pointerup="{_UP.format(view=view)}"', '@pointercancel="orbit_drag = null"',
            '@wheel.prevent="trigger(\'zoom\', [$event.deltaY])"', f'@keydown="{_KEYS}"']


def model_view(view: str) -> None:
    """One view slot ("a" first, "b" second): title (its model, from ``model_<view>``) and
    shading, the image with the probe marker, timings, plan.  The second is hidden for "none"."""
    title = _lookup(MODEL_TITLE, f"model_{view}")
    with html.Div(classes="view", id=f"view-{view}", v_if=f"model_{view} !== 'none'"):
        model_menu(view, title)
        html.Div(f"{{{{ {_lookup(MODEL_FORMULA, f'model_{view}')} }}}}", classes="view-formula")
        html.Div(SHADING_TEXT, classes="view-shading")
        with html.Div(classes="view-box"):
            placeholder(view)
            html.Img(src=(f"img_{view}",), id=f"img-{view}", classes="view-img", draggable="false",
                     tabindex="0", v_show=f"img_{view}", raw_attrs=[f':alt="{title} + \' view\'"',
                                              f':aria-label="{title} + \' view\'"',
                                              *attrs(aria_describedby="view-help"), *_events(view)])
            html.Canvas(id=f"cv-{view}", classes="view-canvas", hidden=True, aria_hidden="true")
            html.Div(v_if=f"probe && probe.view === '{view}'", classes="probe-marker",
                     style=("{left: (100 * (probe.col + 0.5) / view_w) + '%', "
                            "top: (100 * (probe.row + 0.5) / view_h) + '%'}",))
        html.Div(f"{{{{ time_{view} }}}}", classes="readout timing", id=f"time-{view}")
        html.Div(classes="readout page-time", id=f"page-time-{view}")
        with html.Div(classes="readout plan", id=f"plan-{view}"):
            html.Div("{{ line }}", v_for=f"line in plan_{view}", key="line")
        html.Div(f"{{{{ clipped_{view} }}}}", classes="readout",
                 v_if="(display === 'clamp' || display === 'srgb') && show_clipped")


def model_menu(view: str, title: str) -> None:
    """The view's title, a button: its menu picks the view's reflection model (the drawer's
    "Views & display" card has the same two menus)."""
    items = "model_items" if view == "a" else "model_b_items"
    with v3.VMenu(location="bottom start", id=f"model-menu-{view}"):
        with v3.Template(v_slot_activator="{ props }"):
            with html.Button(v_bind="props", classes="view-title view-title-menu", id=f"title-{view}",
                             type="button",
                             raw_attrs=[f':aria-label="{title} + \', the reflection model of this view: '
                                        f'change it\'"']):
                html.Span(f"{{{{ {title} }}}}")
                v3.VIcon("mdi-menu-down", classes="view-title-icon", raw_attrs=['aria-hidden="true"'])
        with v3.VList(density="compact", id=f"model-list-{view}"):
            v3.VListItem(v_for=f"item in {items}", key="item.value", title=("item.title",),
                         active=(f"model_{view} === item.value",), click=f"model_{view} = item.value")


def placeholder(view: str) -> None:
    """Where the view's image will be, until its first frame: the box at its size, "warming up"."""
    with html.Div(v_if=f"!img_{view}", classes="view-placeholder", id=f"placeholder-{view}",
                  raw_attrs=['aria-hidden="true"']):
        html.Span("{{ busy_message || 'rendering …' }}")


def diff_view() -> None:
    """|first − second| per pixel, max over R, G, B, as a heat-map with its scale."""
    with html.Div(classes="view", id="view-diff", v_if="show_diff && img_diff && model_b !== 'none'"):
        html.Div(f"{{{{ '|' + {_lookup(MODEL_TITLE, 'model_a')} + ' − ' + "
                 f"{_lookup(MODEL_TITLE, 'model_b')} + '|' }}}}", classes="view-title")
        html.Div("difference per pixel, largest over R, G, B (linear units)", classes="view-formula")
        html.Div("\u00a0", classes="view-shading")
        with html.Div(classes="view-box"):
            html.Img(src=("img_diff",), id="img-diff", classes="view-img", draggable="false",
                     alt="difference")
            html.Canvas(id="cv-diff", classes="view-canvas", hidden=True, aria_hidden="true")
        with html.Div(classes="diff-scale"):
            html.Span("0")
            html.Img(src=("diff_bar",), classes="diff-bar", alt="colour scale")
            html.Span("{{ diff_scale }}")
        html.Div("largest difference {{ Number(diff_max).toPrecision(3) }}", classes="readout")


def views_row() -> None:
    """The views side by side (wrap on narrow screens; fill the width in projector mode)."""
    html.Span(VIEW_HELP, id="view-help", classes="sr-only")
    html.Div(PROBE_SAID, id="probe-said", classes="sr-only", role="status",
             raw_attrs=attrs(aria_live="polite"))
    with html.Div(classes="views", id="views"):
        model_view("a")
        model_view("b")
        diff_view()


def error_banner() -> None:
    """Refused input and failed work are reported here, in words (the server keeps running)."""
    v3.VAlert(v_if="error", text=("error",), type="warning", variant="tonal", closable=True,
              density="compact", id="error", classes="ma-2", click_close="error = ''")


def probe_card() -> None:
    """The pixel probe: every quantity of the lecture at the clicked pixel, computed by the core."""
    with v3.VCard(variant="outlined", classes="insight", id="probe-card"):
        with v3.VCardTitle(classes="text-subtitle-1 py-1 d-flex align-center"):
            html.Span("pixel probe")
            v3.VSpacer()
            icon_button("mdi-close", "clear the probe", "Clear the probe", size="small", variant="text",
                        v_if="probe", click="trigger('clear_probe')", id="clear-probe")
        with v3.VCardText():
            html.Div("click a pixel of a view: n, l, v, r, h, n·l, r·v, n·h, d, f_att and E_a, E_d, E_s "
                     "per light, computed by the core for that pixel", v_if="!probe", classes="note")
            html.Div("background pixel: nothing is shaded here", v_if="probe && probe.background",
                     classes="note")
            # a vector is one line (its symbol may wrap); a card narrower than that scrolls sideways
            with html.Div(v_if="probe && !probe.background", classes="table-scroll", tabindex="0",
                          raw_attrs=['role="region"', 'aria-label="pixel probe: every term at the pixel"']), \
                    html.Table(classes="probe-table", id="probe-table"):
                with html.Tr(v_for="row in probe.rows"):
                    html.Th("{{ row[0] }}")
                    html.Td("{{ row[1] }}")


def lobe_card() -> None:
    """The shown models' specular lobes in the plane of incidence, live."""
    with v3.VCard(variant="outlined", classes="insight", id="lobe-card"):
        v3.VCardTitle("specular lobes", classes="text-subtitle-1 py-1")
        with v3.VCardText():
            html.Img(src=("lobe_plot",), v_if="lobe_plot", classes="insight-img", id="lobe-plot",
                     alt="polar plot of the specular lobes")
            html.Div("{{ lobe_text }}", classes="note")


def albedo_card() -> None:
    """The fraction of incoming light the material reflects against the angle of incidence, with
    the consistency rule's k_d + k_s: where the lecture's forms gain or lose light."""
    with v3.VCard(variant="outlined", classes="insight", id="albedo-card"):
        v3.VCardTitle("reflected fraction ρ(α)", classes="text-subtitle-1 py-1")
        with v3.VCardText():
            html.Img(src=("albedo_plot",), v_if="albedo_plot", classes="insight-img", id="albedo-plot",
                     alt=("albedo_text",))
            html.Div("{{ albedo_text }}", classes="note", id="albedo-text")


def formula_card() -> None:
    """The integrated formula of the configuration, the live numbers substituted (rendered offline
    at the card's width × the screen's pixel ratio, ``card_fit``: static/explorer.js); wider than
    the card at the smallest text size, it scrolls in the card."""
    with v3.VCard(variant="outlined", classes="insight", id="formula-card"):
        v3.VCardTitle("formula", classes="text-subtitle-1 py-1")
        with v3.VCardText(id="formula-box"):
            with html.Div(v_if="formula_img", classes="table-scroll", tabindex="0",
                          raw_attrs=['role="region"', 'aria-label="formula"']):
                html.Img(src=("formula_img",), classes="insight-img formula-img", id="formula-img",
                         alt=("formula_text",), style=("{width: formula_width + 'px'}",))
            html.Div("{{ formula_note }}", classes="note")


#: The cards under the views, in order: probe, lobes, formula, the reflected fraction ρ(α).
INSIGHT_CARDS = (probe_card, lobe_card, formula_card, albedo_card)
