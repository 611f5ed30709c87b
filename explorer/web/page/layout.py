"""The page, built once: the app bar, the controls drawer, the two views with their readouts and
the insight cards, and wherever the panels ask to sit (drawer, beside, below, app bar).

The layout only places widgets bound to page keys; what they do is the server's
(:mod:`explorer.web.server.app` turns their events into calls of the session).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from trame.ui.vuetify3 import VAppLayout
from trame.widgets import client, html
from trame.widgets import vuetify3 as v3

from ..session.pagekeys import TITLE
from . import views
from .controls import attrs, icon_button
from .lights import ambient_card, lights_card
from .material import material_card
from .panel import Panel
from .view import display_card, files_card, mesh_card, viewer_card

STATIC = Path(__file__).with_name("static")
#: The narrowest window (CSS px) whose controls drawer sits beside the views rather than over them:
#: 390 px of drawer, a lesson column and two views of 300 px.
DRAWER_BESIDE = 1200


def builtin_panels() -> list[Panel]:
    """The drawer's own cards, in order."""
    return [Panel("material", "Material  C_d, k_a, k_d, k_s, h", material_card, "mdi-palette", order=10,
                  open=True),
            Panel("lights", "Lights  I, d, 1/(c1+c2·d+c3·d²)", lights_card, "mdi-lightbulb", order=20,
                  open=True),
            Panel("ambient", "Ambient light  I_a", ambient_card, "mdi-weather-sunny", order=30),
            Panel("mesh", "Shading & mesh", mesh_card, "mdi-triangle-outline", order=40),
            Panel("viewer", "Viewer & camera", viewer_card, "mdi-eye", order=50),
            Panel("display", "Views & display", display_card, "mdi-monitor", order=60),
            Panel("files", "Screenshot, scene files, link", files_card, "mdi-share-variant", order=70)]


def build_page(server: Any, panels: Sequence[Panel]) -> Any:
    """The whole page on ``server`` (trame's), with ``panels`` in their places; returns the layout."""
    server.enable_module({"serve": {"__explorer": str(STATIC)},
                          "styles": ["__explorer/explorer.css", "__explorer/seatend.css"],
                          "scripts": ["__explorer/explorer.js", "__explorer/tint_gl.js", "__explorer/tint.js",
                                      "__explorer/preview.js", "__explorer/seatend.js"]})
    with VAppLayout(server, full_height=True) as layout:
        html.A("skip to the views", href="#views", classes="skip-link", id="skip-link",
               click="window.explorerSkipToViews($event)")      # static/explorer.js
        toolbar(panels)
        # beside the views on a wide screen; over them (a click outside closes it) in projector
        # mode and below DRAWER_BESIDE px, so that opening the controls never squeezes the views
        with v3.VNavigationDrawer(v_model=("drawer",), width=390, temporary=("projector",),
                                  mobile_breakpoint=(str(DRAWER_BESIDE),), id="drawer"):
            panel_cards(panels, "drawer")
        with v3.VMain(classes=("{'explorer-projector': projector}",), id="main"):
            html.Div("Following the teacher's screen — view only: the controls here change nothing.",
                     classes="follower-banner follower-only", id="follower-banner", role="status")
            views.error_banner()
            with html.Div(classes="content-row"):
                with html.Div(classes="content-main"):
                    views.views_row()
                    with html.Div(classes="insights"):
                        for card in views.INSIGHT_CARDS:
                            card()
                    panel_cards(panels, "below")
                side = [p.show or "true" for p in panels if p.where == "side"]
                if side:
                    # beside the views (in projector mode too) only while there is something: an open lesson
                    with html.Div(classes="content-side", id="content-side",
                                  v_if=" || ".join(f"({s})" for s in side)):
                        panel_cards(panels, "side")
        client.ClientTriggers(mounted="trigger('open_link', [window.location.search])")
    return layout


def toolbar(panels: Sequence[Panel]) -> None:
    """The app bar: the controls' button, title, progress, followers, the toolbar panels, screenshot,
    camera, projector."""
    with v3.VAppBar(density="compact", color="primary", id="toolbar"):
        icon_button("mdi-menu", "controls", "Show or hide the controls", click="drawer = !drawer",
                    id="toolbar-drawer", variant="text")
        v3.VToolbarTitle(TITLE, classes="toolbar-title")
        html.Span("the Phong reflection model", classes="toolbar-subtitle")
        v3.VProgressLinear(indeterminate=True, absolute=True, location="bottom", color="amber",
                           classes=("{'busy-bar': true, active: busy}",), id="busy",
                           raw_attrs=attrs(aria_label="rendering"))
        html.Span("{{ busy_message }}", classes="busy-message mx-2", id="busy-message", role="status")
        with v3.VChip(v_show="follower_count > 0", classes="teacher-only mx-2", id="follower-count",
                      prepend_icon="mdi-account-multiple", variant="elevated", color="white"):
            html.Span("{{ follower_count }} following")
        for panel in (p for p in panels if p.where == "toolbar"):
            panel.build()
        icon_button("mdi-camera", "screenshot", "Screenshot: the views side by side with a caption, "
                    "scene embedded (PNG)", id="toolbar-screenshot", variant="text",
                    click="utils.download('lighting-explorer.png', trigger('screenshot', [export_width]), "
                          "'image/png')")
        icon_button("mdi-camera-retake-outline", "reset camera", "Reset the camera (key 0 on a view)",
                    id="toolbar-reset-camera", variant="text", click="trigger('reset_camera')")
        icon_button(("projector ? 'mdi-projector-off' : 'mdi-projector'",), "projector mode",
                    "Projector mode: the views fill the screen, large labels; the controls one click "
                    "away (the menu button)", id="projector-toggle", variant="text",
                    click="projector = !projector",
                    raw_attrs=[':aria-pressed="projector ? \'true\' : \'false\'"'])


def panel_cards(panels: Sequence[Panel], where: str) -> None:
    """The panels that sit ``where``: expansion panels in the drawer, cards elsewhere."""
    mine = [p for p in panels if p.where == where]
    if not mine:
        return
    if where != "drawer":
        for panel in mine:
            with v3.VCard(variant="outlined", classes="insight", id=f"panel-{panel.key}",
                          v_if=panel.show or "true"):
                v3.VCardTitle(panel.title, classes="text-subtitle-1 py-1")
                with v3.VCardText():
                    panel.build()
        return
    with v3.VExpansionPanels(v_model=("open_panels",), multiple=True, variant="accordion", id="panels"):
        for panel in mine:
            with v3.VExpansionPanel(value=panel.key, id=f"panel-{panel.key}"):
                v3.VExpansionPanelTitle(panel.title, classes="panel-title")
                with v3.VExpansionPanelText():
                    panel.build()
