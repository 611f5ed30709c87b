"""Cards for how the scene is shown: shading & mesh, viewer & camera, display, scene files."""

from __future__ import annotations

from trame.widgets import html
from trame.widgets import vuetify3 as v3

from ...core.limits import VIEW_SIDE_RANGE
from ..session.files import MAX_MESH_BYTES, MESH_EXTENSIONS
from ..session.state import NO_MODEL
from .controls import attrs, icon_button, note, select, slider, switch, tip, toggle

#: The page's address with the scene; trame serves the page as /index.html, the link says "/"
LINK = ("window.location.origin + window.location.pathname.replace(/index\\.html$/, '') "
        "+ '?scene=' + share_param")
SHADING_ITEMS = [("flat", "flat"), ("vertex", "per-vertex (Gouraud)"), ("pixel", "per-pixel (Phong shading)")]


def mesh_card() -> None:
    """Shading frequency, the mesh and its resolution, or an uploaded mesh file."""
    toggle("shading", SHADING_ITEMS,
           "Where lighting is evaluated: flat = once per face; per-vertex (Gouraud) = at the vertices, "
           "colours interpolated; per-pixel (Phong shading) = normals interpolated, lighting per pixel",
           label="shading frequency")
    note("“Phong” names two things: the reflection model (r·v)^h and per-pixel "
         "Phong shading (interpolated normals) — any reflection model can be shaded either way.")
    select("mesh_name", "mesh", "A built-in mesh (centred at the origin) or your uploaded file",
           items=("mesh_items",))
    with html.Div(v_if="res_used"):
        slider("mesh_resolution", "resolution", "Mesh resolution: coarse meshes show Gouraud's artefacts "
               "(a highlight between vertices vanishes per-vertex)", ("res_min",), ("res_max",), 1,
               digits=0)
    with html.Div(classes="control", id="mesh-upload", raw_attrs=['data-tip="Upload a mesh file"']):
        v3.VFileInput(v_model=("mesh_upload",), label="upload mesh file", density="compact",
                      accept=",".join(MESH_EXTENSIONS), prepend_icon="mdi-upload", hide_details="auto",
                      show_size=True, clearable=True,
                      rules=(f"[f => !f || (Array.isArray(f) ? f : [f]).every(x => x.size <= "
                             f"{MAX_MESH_BYTES}) || 'at most {MAX_MESH_BYTES // 2**20} MB']",))
        tip(f"Upload a mesh ({', '.join(MESH_EXTENSIONS)}, up to {MAX_MESH_BYTES // 2**20} MB); "
            "a file that is not a usable mesh changes nothing")
    note("mesh file: {{ mesh_file_name }}", v_if="mesh_file_name")
    note("{{ upload_note }}", v_if="upload_note", id="upload-note")


def viewer_card() -> None:
    """Local viewer (v per point, perspective) or viewer at infinity (v constant, parallel projection)."""
    toggle("viewer", [("local", "local"), ("infinite", "at infinity")],
           "local: v points from each surface point to the eye (perspective); at infinity: parallel "
           "projection, v constant in the whole scene (Blinn's second condition)", label="viewer")
    with html.Div(classes="d-flex ga-2 my-2"):
        with v3.VBtn("reset camera", prepend_icon="mdi-camera-retake-outline", size="small",
                     click="trigger('reset_camera')", id="reset-camera"):
            tip("Back to the scene's camera (keys on a focused view: arrows orbit, + / − zoom, 0 resets)")
    select("view_max", "largest view size", "The views are rendered at the size the teacher's screen shows "
           "them (× its pixel ratio), at most this many pixels a side; smaller is faster. Scene files "
           f"and links keep the scene's own size ({VIEW_SIDE_RANGE[0]} … {VIEW_SIDE_RANGE[1]}) for "
           "'explorer render'", items=("max_side_items",))
    note("drag a view to orbit, wheel to zoom, click a pixel to probe it")


def display_card() -> None:
    """The views' reflection models and |Δ|; clamp (the lecture's overflow), tone-map or sRGB; Blinn's h."""
    select("model_a", "first view", "The reflection model of the first view (same mesh, camera and "
           "lights as the second)", items=("model_items",))
    select("model_b", "second view", "The reflection model of the second view, or none: one view only",
           items=("model_b_items",))
    with html.Div(v_if=f"model_b !== '{NO_MODEL}'"):
        switch("show_diff", "difference view |first − second|",
               "a third view: the per-pixel difference of the two views (largest over R, G, B), with "
               "its scale")
    display_toggle()
    with html.Div(v_if="display === 'clamp' || display === 'srgb'"):
        switch("show_clipped", "mark clipped pixels",
               "paint pixels where some channel exceeds 1 (overflow) magenta — clamp and sRGB both cut "
               "them to 1")
    toggle("blinn_exponent", [("same", "same h"), ("matched", "matched")],
           "Blinn-Phong exponent: the same h as Phong (its highlight is larger), or h′ fitted so the "
           "highlight has Phong's size", label="Blinn exponent")
    note("{{ blinn_factor }}", id="blinn-factor")


#: The display choices: (value, button text, what it does — the button's tooltip).
DISPLAY_ITEMS = [
    ("clamp", "clamp", "clamp: E cut to 1 and sent to 8 bits as it is (code = 255·E, no sRGB "
     "encoding): the monitor shows about E^2.2, darker than E. The lecture's overflow; the default"),
    ("tonemap", "tone-map", "tone-map: the HDR range compressed (Reinhard, white point = the "
     "largest value) so that nothing clips; no sRGB encoding"),
    ("srgb", "sRGB", "sRGB: E cut to 1, then sRGB-encoded (12.92·E or 1.055·E^(1/2.4) − 0.055) "
     "before 8 bits: the monitor emits light in proportion to E (E = 0.28 → code 144, raw 71)"),
    ("exposure", "exposure", "exposure: the tone map with a fixed white point, E = 4 → 255, in "
     "every frame: a scene that reflects more light looks brighter (for comparing); E > 4 is cut"),
    ("tonemap-srgb", "tone-map + sRGB", "tone-map, then sRGB: the range compressed to the frame's "
     "white point, then encoded for the screen — as a renderer for photographs does"),
]


def display_toggle() -> None:
    """clamp / tone-map / sRGB, each button with its own tooltip (the card says what all three do)."""
    summary = ("How linear E becomes 8-bit codes: clamp = E itself (the screen shows ≈ E^2.2), "
               "tone-map = compressed so nothing clips, sRGB = encoded so the screen shows E")
    with html.Div(classes="control", id="ctl-display", raw_attrs=attrs(data_tip=summary)):
        html.Div("display", classes="control-label")
        with v3.VBtnToggle(v_model=("display",), mandatory=True, density="compact", divided=True,
                           variant="outlined", color="primary", classes="flex-wrap"):
            for value, text, tooltip in DISPLAY_ITEMS:
                # slot content replaces VBtn's text prop: the text goes in the slot with the tooltip
                with v3.VBtn(value=value, size="small", classes="text-none", id=f"display-{value}",
                             raw_attrs=attrs(aria_label=f"display {text}")):
                    html.Span(text)
                    tip(tooltip)


def files_card() -> None:
    """Save / load the scene, the share link, the screenshot (at a width of its own)."""
    select("export_width", "screenshot width", "The screenshot is rendered anew at this width "
           "(the views side by side), whatever the window shows", items=("export_items",))
    with html.Div(classes="d-flex flex-wrap ga-2"):
        with v3.VBtn("screenshot PNG", prepend_icon="mdi-camera", size="small", id="screenshot",
                     click="utils.download('lighting-explorer.png', trigger('screenshot', [export_width]), "
                           "'image/png')"):
            tip("Download the views side by side with a caption, rendered at the chosen width; the "
                "scene is embedded, so 'explorer render shot.png' reproduces it")
        with v3.VBtn("save scene", prepend_icon="mdi-content-save", size="small", id="save-scene",
                     click="utils.download('scene.toml', trigger('scene_toml'), 'application/toml')"):
            tip("Download the scene as a TOML scene file")
    note("{{ export_note }}", v_if="export_note", id="export-note")
    with html.Div(classes="control", id="scene-upload", raw_attrs=['data-tip="Load a scene file"']):
        v3.VFileInput(v_model=("scene_upload",), label="load scene (TOML or PNG)", density="compact",
                      accept=".toml,.png", prepend_icon="mdi-folder-open", hide_details=True,
                      clearable=True)
        tip("Load a scene file (.toml) or a screenshot PNG that carries its scene")
    with html.Div(classes="d-flex align-center ga-1"):
        v3.VTextField(model_value=(LINK,),
                      label="link to this scene", readonly=True, density="compact", hide_details=True,
                      id="share-link")
        icon_button("mdi-content-copy", "copy the link", "Copy the link: opening it restores this scene",
                    size="small", variant="text", id="copy-link",
                    click="window.explorerCopyLink()")     # static/explorer.js: with a fallback
