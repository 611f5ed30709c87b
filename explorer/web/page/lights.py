"""Lights card: up to four point or directional lights, their attenuation, and the ambient light.

The number of lights and the largest distance are the core's (:mod:`explorer.core.limits`).
"""

from __future__ import annotations

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from ..session.state import LIGHT_SLOTS, MAX_DISTANCE
from .controls import colour, describe, icon_button, note, slider, switch, tip, toggle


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
            colour(p + "color", "colour", "the light's colour C_l; I = intensity · colour")
            slider(p + "intensity", "I", "I — light intensity (scales the colour), 0…5", 0.0, 5.0, 0.05,
                   name=f"I, intensity of light {i + 1}")
            slider(p + "azimuth", "azimuth", "direction towards the light: angle around the vertical axis, "
                   "degrees (0 = towards the camera at the start)", -180.0, 180.0, 1.0, digits=0,
                   name=f"azimuth of light {i + 1}")
            slider(p + "elevation", "elevation", "direction towards the light: angle above the horizontal, "
                   "degrees", -90.0, 90.0, 1.0, digits=0, name=f"elevation of light {i + 1}")
            with html.Div(v_if=f"{p}kind === 'point'"):
                distance_control(i)
                attenuation_card(i)


def distance_control(i: int) -> None:
    """The light's distance d₀ from the origin: a slider for 0.5 … 20 and the exact value up to the limit."""
    key = f"l{i}_distance"
    text = (f"distance of the point light from the origin: the slider covers 0.5 … 20, the field "
            f"takes any distance 0 … {MAX_DISTANCE:g}")
    with html.Div(classes="control", id=f"ctl-{key}", raw_attrs=describe(key, text, f"'d₀ = ' + {key}")):
        with v3.VSlider(v_model=(key,), label="d₀", min=0.5, max=20.0, step=0.1, density="compact",
                        hide_details=True, color="primary", name=f"d₀, distance of light {i + 1}"):
            with v3.Template(v_slot_append=True):
                v3.VTextField(v_model_number=(key,), type="number", min=0, max=MAX_DISTANCE,
                              density="compact", hide_details=True, variant="outlined",
                              classes="h-field", raw_attrs=[f'aria-label="d₀ of light {i + 1}, exact"'])
        html.Span(text, id=f"desc-{key}", classes="sr-only")
        tip(text)


def attenuation_card(i: int) -> None:
    """c1, c2, c3 of 1/(c1 + c2·d + c3·d²) and the plot against d with the mesh's distances marked."""
    p = f"l{i}_"
    with html.Div(classes="attenuation"):
        note("distance compensation f_att = 1/(c1 + c2·d + c3·d²) — 1/d² alone is too harsh for a monitor")
        slider(p + "c1", "c1", "c1 — constant term of 1/(c1 + c2·d + c3·d²); (1, 0, 0) = no attenuation",
               0.0, 2.0, 0.01, name=f"c1, constant term, light {i + 1}")
        slider(p + "c2", "c2", "c2 — linear term: grows with the distance d", 0.0, 1.0, 0.005, digits=3,
               name=f"c2, linear term, light {i + 1}")
        slider(p + "c3", "c3", "c3 — quadratic term: c3 = 1 with c1 = c2 = 0 is the physical 1/d²",
               0.0, 1.0, 0.005, digits=3, name=f"c3, quadratic term, light {i + 1}")
        html.Img(src=(f"{p}att_plot",), v_if=f"{p}att_plot", classes="att-plot", id=f"att-plot-{i}",
                 alt=f"attenuation of light {i + 1} against distance")
        note(f"{{{{ {p}att_text }}}}")


def ambient_card() -> None:
    """E_a = I_a·C_d·k_a: "globally constant lighting", an omnidirectional constant source."""
    colour("ambient_color", "ambient colour", "colour of the ambient light (omnidirectional, constant)")
    slider("ambient_intensity", "I_a", "I_a — ambient intensity: E_a = I_a·C_d·k_a, globally constant "
           "lighting that replaces indirect light", 0.0, 2.0, 0.05)
    note("ambient light flattens the object: the same E_a at every point")
