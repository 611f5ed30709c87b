"""Lights card: up to four point or directional lights, their attenuation, and the ambient light.

The number of lights and the largest distance are the core's (:mod:`explorer.core.limits`).
"""

from __future__ import annotations

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from ..session.state import LIGHT_SLOTS
from .controls import colour_for, icon_button, note, slider_for, switch, tip, toggle


def lights_card() -> None:
    """E = E_a + Σ_i (E_d,i + E_s,i)/(c1 + c2·d + c3·d²): one card per light, add/remove."""
    note("E = E_a + Σᵢ (E_d,i + E_s,i) · f_att,i")
    for i in range(LIGHT_SLOTS):
        light_card(i)
    with html.Div(classes="d-flex align-center ga-2 mt-2"):
        with v3.VBtn("add light", prepend_icon="mdi-lightbulb-on-outline", size="small", id="add-light",
                     disabled=(f"n_lights >= {LIGHT_SLOTS}",), click="trigger('add_light')"):
            tip(f"Add a point light (at most {LIGHT_SLOTS})")
        html.Span(f"{{{{ n_lights }}}} of {LIGHT_SLOTS} lights", classes="note")


def light_card(i: int) -> None:
    """One light: kind, on/off, colour, intensity I, where it is (azimuth/elevation/distance)."""
    p = f"l{i}_"
    with v3.VCard(v_if=f"n_lights > {i}", variant="outlined", classes="light-card mb-2", id=f"light-{i}"):
        with v3.VCardTitle(classes="d-flex align-center py-1 text-subtitle-1"):
            html.Span(f"light {i + 1}")
            v3.VSpacer()
            icon_button("mdi-delete-outline", f"remove light {i + 1}", f"Remove light {i + 1}", size="small",
                        variant="text", id=f"remove-light-{i}", click=f"trigger('remove_light', [{i}])")
        with v3.VCardText(classes="pt-0"):
            toggle(p + "kind", [("point", "point"), ("directional", "directional")],
                   "point: at a position, shines in every direction, l = (L − p)/|L − p|, dimmed with "
                   "distance; directional: at infinity, the same l everywhere (Blinn's condition)")
            switch(p + "on", "on", f"Switch light {i + 1} on or off (a light that is off is skipped)")
            colour_for(p + "color")
            for key in ("intensity", "azimuth", "elevation"):
                slider_for(p + key)
            with html.Div(v_if=f"{p}kind === 'point'"):
                slider_for(p + "distance")
                attenuation_card(i)


def attenuation_card(i: int) -> None:
    """c1, c2, c3 of 1/(c1 + c2·d + c3·d²) and the plot against d with the mesh's distances marked."""
    p = f"l{i}_"
    with html.Div(classes="attenuation"):
        note("distance compensation f_att = 1/(c1 + c2·d + c3·d²) — 1/d² alone is too harsh for a monitor")
        for key in ("c1", "c2", "c3"):
            slider_for(p + key)
        html.Img(src=(f"{p}att_plot",), v_if=f"{p}att_plot", classes="att-plot", id=f"att-plot-{i}",
                 alt=f"attenuation of light {i + 1} against distance")
        note(f"{{{{ {p}att_text }}}}")


def ambient_card() -> None:
    """E_a = I_a·C_d·k_a: "globally constant lighting", an omnidirectional constant source."""
    colour_for("ambient_color")
    slider_for("ambient_intensity")
    note("ambient light flattens the object: the same E_a at every point")
