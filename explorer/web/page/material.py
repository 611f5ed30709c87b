"""Material card: C_d, k_a, k_d, k_s, C_s, the exponent h (log slider), Fresnel W(α), the lock."""

from __future__ import annotations

import math

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from ..session.controls import CONTROLS
from .controls import colour_for, describe, note, slider_for, switch_for, tip, toggle

#: Marks on the log slider of h (position log10 h → label); the lecture's range is 5 … 500.
#: One key step of the h slider in log10 h: h changes by 2.3 % (0.001 left most steps invisible).
H_STEP = 0.01
H_TICKS = {0: "1", round(math.log10(5), 3): "5", 1: "10", 2: "100", round(math.log10(500), 3): "500"}


def material_card() -> None:
    """E = E_a + E_d + E_s with E_a = C_d·k_a, E_d = I·C_d·k_d·cos α, E_s = I·C_s·k_s·(cos β)^h."""
    colour_for("color")
    for key in ("ka", "kd", "ks"):
        slider_for(key)
    colour_for("spec_color")
    exponent_control()
    for key in ("fresnel", "normalized", "brdf_cos"):
        switch_for(key)
    consistency_lock()


def exponent_control() -> None:
    """h on a log slider 1 … 1000 with the lecture's 5 … 500 marked, and the exact value."""
    text = CONTROLS["h"].tooltip
    with html.Div(classes="control", id="ctl-h", raw_attrs=describe("h", text, "'h = ' + h")):
        with v3.VSlider(v_model=("h_log",), label="h", min=0, max=3, step=H_STEP, ticks=(H_TICKS,),
                        show_ticks="always", tick_size=3, density="compact", hide_details=True,
                        color="primary", classes="h-slider lecture-range", name="h, highlight exponent"):
            with v3.Template(v_slot_append=True):
                v3.VTextField(v_model_number=("h",), type="number", min=0, density="compact",
                              hide_details=True, variant="outlined", classes="h-field ctl-h-exact",
                              raw_attrs=['aria-label="h, exact value"'])
        html.Span(text + "; the slider is logarithmic: one step multiplies h by 1.023",
                  id="desc-h", classes="sr-only")
        tip(text)
    note("log scale 1 … 1000; the lecture's range 5 … 500 is shaded")


def consistency_lock() -> None:
    """The lecture's consistency rule as a lock on the three sliders (via explorer.core.balance)."""
    toggle("lock", [("off", "off"), ("sum-to-one", "k_a+k_d+k_s = 1"), ("kd+ks-constant", "k_d+k_s const")],
           "Consistency: “k_a + k_d + k_s = 1” avoids overflow; for HDR it is enough to keep "
           "k_d + k_s constant. Moving one slider adjusts the others.",
           label="consistency lock")
    note("k_a + k_d + k_s = {{ (Number(ka) + Number(kd) + Number(ks)).toFixed(2) }}"
         "{{ lock === 'kd+ks-constant' ? ' · k_d + k_s held at ' + lock_total : '' }}", id="lock-sum")
