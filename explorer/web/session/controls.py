"""The page's controls, one row each: key, symbol, label, what the core accepts, the slider, the tooltip.

From this one table come the labels in messages (:data:`explorer.web.session.state.LABELS`), the
range every value from the page is checked against (:func:`explorer.web.session.state.scene_from_state`)
and the page's sliders (:func:`explorer.web.page.controls.slider_for`).  ``limit`` is the core's
own range (:mod:`explorer.core.limits`, :mod:`explorer.core.lights`, :mod:`explorer.core.material`);
a slider covers that range or a documented part of it (``slider``), and then the page gives it a
typed-in field for the rest.

>>> CONTROLS["ks"].limit, CONTROLS["ks"].slider
((0.0, 1.0), (0.0, 1.0, 0.01))
>>> CONTROLS["l0_intensity"].label, CONTROLS["l0_intensity"].typed
('light 1 intensity I', True)
"""

from __future__ import annotations

from dataclasses import dataclass

from ...core.lights import MAX_ATTENUATION, MAX_INTENSITY
from ...core.limits import MAX_LIGHT_DISTANCE, MAX_LIGHTS
from ...core.material import MAX_SHININESS


@dataclass(frozen=True)
class Control:
    """One control of the page."""

    key: str                                        #: the page key
    label: str                                      #: in messages: "k_a (ambient coefficient)"
    symbol: str = ""                                #: on the widget: "k_a"
    tooltip: str = ""                               #: its meaning and range (the widget's description)
    limit: tuple[float, float] | None = None        #: what the page accepts: the core's range
    slider: tuple[float, float, float] | None = None  #: (low, high, step) of its slider, if it has one
    digits: int = 2                                 #: decimals the slider shows
    name: str = ""                                  #: the accessible name (else symbol and words)

    @property
    def typed(self) -> bool:
        """Whether the slider covers only part of the limit: the page adds a field for the rest."""
        return self.slider is not None and self.limit is not None and self.slider[:2] != self.limit


def _light_controls(i: int) -> list[Control]:
    n, att = i + 1, (0.0, MAX_ATTENUATION)
    return [
        Control(f"l{i}_kind", f"light {n} kind"), Control(f"l{i}_on", f"light {n} on/off"),
        Control(f"l{i}_color", f"light {n} colour", "colour",
                "the light's colour C_l; I = intensity · colour"),
        Control(f"l{i}_intensity", f"light {n} intensity I", "I",
                f"I — light intensity (scales the colour); the slider covers 0…5, the field takes any "
                f"intensity up to {MAX_INTENSITY:g}", (0.0, MAX_INTENSITY), (0.0, 5.0, 0.05),
                name=f"I, intensity of light {n}"),
        Control(f"l{i}_azimuth", f"light {n} azimuth", "azimuth",
                "direction towards the light: angle around the vertical axis, degrees (0 = towards the "
                "camera at the start)", (-180.0, 180.0), (-180.0, 180.0, 1.0), 0, f"azimuth of light {n}"),
        Control(f"l{i}_elevation", f"light {n} elevation", "elevation",
                "direction towards the light: angle above the horizontal, degrees", (-90.0, 90.0),
                (-90.0, 90.0, 1.0), 0, f"elevation of light {n}"),
        Control(f"l{i}_distance", f"light {n} distance d", "d₀",
                f"distance of the point light from the origin: the slider covers 0.5 … 20, the field "
                f"takes any distance 0 … {MAX_LIGHT_DISTANCE:g}", (0.0, MAX_LIGHT_DISTANCE),
                (0.5, 20.0, 0.1), name=f"d₀, distance of light {n}"),
        Control(f"l{i}_c1", f"light {n} c1", "c1",
                "c1 — constant term of 1/(c1 + c2·d + c3·d²); (1, 0, 0) = no attenuation", att,
                (0.0, 2.0, 0.01), name=f"c1, constant term, light {n}"),
        Control(f"l{i}_c2", f"light {n} c2", "c2", "c2 — linear term: grows with the distance d", att,
                (0.0, 1.0, 0.005), 3, f"c2, linear term, light {n}"),
        Control(f"l{i}_c3", f"light {n} c3", "c3",
                "c3 — quadratic term: c3 = 1 with c1 = c2 = 0 is the physical 1/d²", att,
                (0.0, 1.0, 0.005), 3, f"c3, quadratic term, light {n}"),
    ]


_SCENE = [
    Control("mesh_name", "mesh"), Control("mesh_resolution", "mesh resolution"),
    Control("shading", "shading"),
    Control("color", "C_d (diffuse colour)", "C_d",
            "C_d — diffuse (material) colour, RGB; used by E_a and E_d"),
    Control("ka", "k_a (ambient coefficient)", "k_a", "k_a — ambient coefficient, 0…1: E_a = I_a·C_d·k_a",
            (0.0, 1.0), (0.0, 1.0, 0.01)),
    Control("kd", "k_d (diffuse coefficient)", "k_d", "k_d — diffuse coefficient, 0…1: E_d = I·C_d·k_d·cos α",
            (0.0, 1.0), (0.0, 1.0, 0.01)),
    Control("ks", "k_s (specular coefficient)", "k_s",
            "k_s — specular coefficient, 0…1: E_s = I·C_s·k_s·(cos β)^h", (0.0, 1.0), (0.0, 1.0, 0.01)),
    Control("h", "h (highlight exponent)", "h", "h — highlight/specularity exponent: (cos β)^h; lecture: 5 … "
            "500 (larger h, smaller highlight)", (0.0, MAX_SHININESS)),
    Control("spec_color", "C_s (highlight colour)", "C_s",
            "C_s — highlight colour, RGB (white: the highlight takes the light's colour)"),
    Control("fresnel", "Fresnel W(α)", "Fresnel W(α)",
            "W(α) — Phong's original weight instead of the constant C_s·k_s: reflection grows at "
            "grazing angles (Schlick: W = k_s + (1 − k_s)(1 − cos α)^5)"),
    Control("normalized", "normalised lobe N(h)", "normalised lobe N(h)",
            "N(h) — the lobe times its normalisation, (h+2)/2 for Phong, ≈ (h+8)/8 for Blinn-Phong: the "
            "highlight then reflects k_s of the light whatever h, so a sharper highlight is brighter"),
    Control("brdf_cos", "BRDF·cos form", "BRDF·cos form",
            "E_s × cos α like E_d (no step at the terminator); with W(α) also E_d × (1 − W(α)): light "
            "reflected at the surface is not scattered below it"),
    Control("display", "display"),
    Control("blinn_exponent", "Blinn exponent"), Control("viewer", "viewer"),
    Control("ambient_color", "ambient colour", "ambient colour",
            "colour of the ambient light (omnidirectional, constant)"),
    Control("ambient_intensity", "I_a (ambient intensity)", "I_a",
            f"I_a — ambient intensity: E_a = I_a·C_d·k_a, globally constant lighting that replaces indirect "
            f"light; the slider covers 0…2, the field takes any up to {MAX_INTENSITY:g}",
            (0.0, MAX_INTENSITY), (0.0, 2.0, 0.05)),
    Control("n_lights", "number of lights"), Control("size", "view size"),
    Control("model_a", "first view's reflection model"), Control("model_b", "second view's reflection model"),
]

#: Every control that changes the scene, by key, in the page's order (lights per slot last).
CONTROLS: dict[str, Control] = {c.key: c for c in [*_SCENE, *(c for i in range(MAX_LIGHTS)
                                                              for c in _light_controls(i))]}
