"""The web explorer end to end: ``explorer serve`` in a subprocess, driven by headless Chromium.

One server is shared by the tests (one trame process = one state for all tabs), so every test
opens the page with a scene link (``?scene=…``) that sets every control, and waits until the
views show exactly that scene (``shown_seq == scene_seq``) before looking at pixels (the
``page`` fixture of tests/conftest.py, the helpers of tests/helpers/browser.py).
"""

from __future__ import annotations

import dataclasses
import io
import subprocess
import sys
import time

import numpy as np
import pytest
from helpers.browser import (
    BASE,
    assert_screen_shows,
    drag,
    non_blank,
    numbers,
    on_screen,
    pixels,
    set_state,
    settle,
    settle_on_server_scene,
    shown_as,
    shown_scene,
    slide,
    state,
    table_rows,
)
from PIL import Image

import explorer as ex
from explorer.io.scenelink import scene_from_url_param, scene_to_url_param

pytestmark = pytest.mark.browser


def test_page_loads_with_both_views_painted(page):
    side = state(page, "view_full")                            # the size the page shows them at
    assert side >= 420
    for view in ("a", "b"):
        assert page.evaluate(f"document.querySelector('#img-{view}').naturalWidth") == side
        image = pixels(page, f"img_{view}")
        assert image.shape == (side, side, 3)
        covered = image.sum(axis=2) > 30
        assert 0.3 < covered.mean() < 0.9                      # the sphere, on a black background
        assert page.inner_text(f"#time-{view}").endswith("ms")
        assert "terms: E_a + E_d + E_s" in page.inner_text(f"#plan-{view}")
    assert page.locator("[data-tip]").count() >= 30            # every control carries its tooltip
    assert "k_s — specular coefficient, 0…1" in page.get_attribute("#ctl-ks", "data-tip")


def test_the_screen_shows_the_cores_pixels_at_their_size(page):
    """What is on the screen — an element screenshot of each view, not the state's data URL — is
    the core's frame of the shown scene, one screen pixel per image pixel (JPEG's error allowed)."""
    from explorer.renderer.render import render_models

    side = state(page, "view_full")
    frames = render_models(shown_scene(page), window_size=(side, side))
    for view, model in (("a", "phong"), ("b", "blinn-phong")):
        assert_screen_shows(page, view, frames[model])


def test_a_view_shows_any_registered_model_picked_in_its_menu(page):
    """The second view's menu lists every registered model; picking Phong with W(α) there titles
    the view with it and puts the core's frame of that model on the screen; "none" leaves one view."""
    from explorer.core.models import REFLECTION_MODELS
    from explorer.renderer.render import render_models

    page.locator("#ctl-model_b .v-field").click()
    options = page.get_by_role("option")
    titles = [options.nth(i).inner_text().strip() for i in range(options.count())]
    assert titles == [m.title for m in REFLECTION_MODELS.values()] + ["none (one view)"]
    page.get_by_role("option", name="Phong with W(α)").click()
    scene = settle(page, until=lambda s: s.view.models == ("phong", "phong-fresnel"))
    assert page.inner_text("#view-b .view-title") == "Phong with W(α)"
    assert "W(α)·(r·v)^h" in page.inner_text("#view-b .view-formula")
    assert page.get_attribute("#img-b", "aria-label") == "Phong with W(α) view"
    side = state(page, "view_full")
    assert_screen_shows(page, "b", render_models(scene, window_size=(side, side))["phong-fresnel"])
    page.locator("#ctl-model_b .v-field").click()
    page.get_by_role("option", name="none (one view)").click()
    settle(page, until=lambda s: s.view.models == ("phong",))
    page.wait_for_selector("#view-b", state="detached")
    assert page.locator("#view-a").is_visible()


def test_keyboard_slider_changes_the_image(page):
    before = on_screen(page)
    thumb = page.locator("#ctl-kd [role=slider]")
    thumb.focus()
    for _ in range(20):
        page.keyboard.press("ArrowRight")
    settle(page, lambda scene: scene.material.kd >= 0.8 - 1e-9)
    assert shown_scene(page).material.kd == pytest.approx(0.8)
    assert on_screen(page).sum() > before.sum() * 1.2          # more diffuse light


def test_ks_zero_removes_the_highlight(page):
    # C_d = (0.8, 0.4, 0.2): blue comes (almost) only from the white highlight E_s
    assert pixels(page)[..., 2].max() > 90
    page.locator("#ctl-ks [role=slider]").focus()
    page.keyboard.press("Home")
    settle(page, lambda scene: scene.material.ks == 0.0)
    for view in ("img_a", "img_b"):
        assert pixels(page, view)[..., 2].max() < 60
    assert "E_s" not in page.inner_text("#plan-a").split("\n")[0]


def test_drag_rotates_both_views(page):
    phong, blinn = pixels(page), pixels(page, "img_b")
    drag(page, "#img-a")
    camera = settle(page, lambda scene: scene.camera != BASE.camera).camera
    assert camera != BASE.camera
    assert np.linalg.norm(camera.position) == pytest.approx(np.linalg.norm(BASE.camera.position))
    assert not np.array_equal(pixels(page), phong) and not np.array_equal(pixels(page, "img_b"), blinn)
    assert state(page, "probe") is None                        # a drag is not a click


def test_wheel_zooms_in(page):
    covered = (pixels(page).sum(axis=2) > 30).sum()
    page.locator("#img-b").hover()
    page.mouse.wheel(0, -400)
    distance = np.linalg.norm(settle(page, lambda scene: scene.camera != BASE.camera).camera.position)
    assert distance < np.linalg.norm(BASE.camera.position)
    assert (pixels(page).sum(axis=2) > 30).sum() > 1.3 * covered
    # keyboard alone: a focused view orbits with the arrow keys, 0 resets the camera
    zoomed = shown_scene(page).camera
    page.focus("#img-a")
    page.keyboard.press("ArrowLeft")
    turned = settle(page, lambda scene: scene.camera != zoomed).camera
    assert np.linalg.norm(turned.position) == pytest.approx(distance)
    page.keyboard.press("0")
    settle(page, lambda scene: scene.camera == BASE.camera)


def test_adding_a_light_changes_the_image(page):
    before = pixels(page)
    page.click("#add-light")
    page.wait_for_selector("#light-1")
    settle(page, lambda scene: len(scene.lights) == 2)
    assert pixels(page).sum() > before.sum()
    page.click("#remove-light-1")
    page.wait_for_selector("#light-1", state="detached")
    settle(page, lambda scene: scene == BASE)


def test_probe_numbers_match_the_core(page):
    """The numbers the probe table shows (its cells' text, not the state) are the core's probe of
    the core's frame of the shown scene at the clicked pixel, to the 4 digits shown; E matches an
    independent ex.shade at that pixel's point, and the screen shows that colour there."""
    from explorer.insight.probe import probe
    from explorer.renderer.render import render_models

    box = page.locator("#img-a").bounding_box()
    page.mouse.click(box["x"] + 0.55 * box["width"], box["y"] + 0.4 * box["height"])
    page.wait_for_selector("#probe-table")
    non_blank(page, "#probe-table")                               # on the screen, not just in the DOM
    rows = {row[0]: row[1] for row in table_rows(page, "#probe-table") if len(row) == 2}
    row, col = (int(x) for x in numbers(rows["pixel"]))
    side = state(page, "view_full")
    assert abs(row - 0.4 * side) <= 1 and abs(col - 0.55 * side) <= 1      # where it was clicked
    scene = shown_scene(page)
    frame = render_models(scene, window_size=(side, side))["phong"]
    core = probe(frame, row, col)
    s, lp = core.sample, core.sample.lights[0]
    assert rows["model"].startswith("Phong")
    assert shown_as(rows["model"].split("h = ")[1], scene.material.shininess)
    assert rows["shading"] == "per pixel (Phong shading)"
    expected = {"p": s.point, "n": s.normal, "v": s.v, "E_a = I_a·C_d·k_a": s.E_a, "l₁": lp.l, "d₁": lp.d,
                "r₁·v": lp.r_dot_v, "n·h⃗₁": lp.n_dot_h, "f_att,1 = 1/(c1+c2·d+c3·d²)": lp.f_att,
                "E_d,1": lp.E_d, "E_s,1": lp.E_s, "E = E_a + Σ (E_d + E_s)·f_att": s.total}
    for symbol, value in expected.items():
        assert shown_as(rows[symbol], value), (symbol, rows[symbol], value)
    assert shown_as(rows["n·l₁ = cos α₁"].split(" (")[0], lp.n_dot_l)
    assert shown_as(rows["r₁ = 2n(n·l₁) − l₁"], lp.r)
    # independently of the probe: the lecture's E at that pixel's point and normal, by ex.shade
    sample = frame.sample(row, col)
    exact = ex.shade(sample.points, sample.normals, scene.material, scene.lights, ambient=scene.ambient,
                     **scene.view_kwargs(), model="phong")[0]
    assert shown_as(rows["E = E_a + Σ (E_d + E_s)·f_att"], exact)
    assert lp.n_dot_l > 0 and max(lp.E_d) > 0                     # a lit pixel: the numbers mean something
    # and the screen (an element screenshot) shows that colour at that pixel
    shot = np.asarray(Image.open(io.BytesIO(page.locator("#img-a").screenshot())).convert("RGB")).astype(int)
    on_screen = frame.to_uint8(display=BASE.view.display)[row, col].astype(int)
    assert np.abs(shot[row, col] - on_screen).max() < 16, (shot[row, col], on_screen)


def test_screenshot_png_has_the_scene_and_renders_again_identically(page, tmp_path):
    with page.expect_download() as download:
        page.click("#screenshot")
    shot = tmp_path / "shot.png"
    download.value.save_as(shot)
    image = Image.open(shot)
    image.load()
    from explorer.export.pngmeta import read_scene

    side = state(page, "view_full")                 # the PNG carries the scene at its pixels' size
    shown = BASE.with_(view=dataclasses.replace(BASE.view, size=(side, side)))
    assert image.size[0] >= 2 * side
    assert read_scene(shot) == shown
    again = tmp_path / "again.png"
    subprocess.run([sys.executable, "-m", "explorer", "render", str(shot), "-o", str(again)], check=True,
                   capture_output=True, timeout=120)
    assert np.array_equal(np.asarray(image.convert("RGB")), np.asarray(Image.open(again).convert("RGB")))
    # and loading the PNG as a scene file brings its scene back
    slide(page, "ks", "End")
    settle(page, lambda scene: scene.material.ks == 1.0)
    page.set_input_files("#scene-upload input[type=file]", str(shot))
    settle(page, lambda scene: scene == shown)
    assert state(page, "ks") == BASE.material.ks
    # and the screen shows it
    from explorer.renderer.render import render_models

    frames = render_models(shown, window_size=(side, side))
    assert_screen_shows(page, "a", frames["phong"])
    assert_screen_shows(page, "b", frames["blinn-phong"])


def test_bad_upload_shows_an_error_and_the_app_keeps_working(page, tmp_path):
    bad = tmp_path / "broken.stl"
    bad.write_bytes(b"solid nothing\nthis is not a mesh\n")
    page.set_input_files("#mesh-upload input[type=file]", str(bad))
    page.wait_for_selector("#error:has-text('cannot be used')")
    assert "broken.stl" in page.inner_text("#error")
    assert shown_scene(page) == BASE and state(page, "mesh_name") == "sphere"
    before = non_blank(page, "#img-a")                         # the view on the screen
    slide(page, "ka", *["PageUp"] * 4)                         # k_a 0.1 → 0.5 by the keyboard
    settle(page, lambda scene: scene.material.ka == pytest.approx(0.5))
    assert non_blank(page, "#img-a").mean() > before.mean() + 5     # brighter where the sphere is
    # a good mesh file is shown
    import pyvista as pv

    good = tmp_path / "cube.stl"
    pv.Cube().triangulate().save(good)
    page.set_input_files("#mesh-upload input[type=file]", str(good))
    settle(page, lambda scene: scene.mesh.path is not None)
    assert state(page, "mesh_name") == "file" and state(page, "mesh_file_name") == "cube.stl"
    assert state(page, "error") == ""


def test_garbage_state_is_refused_with_a_message(page):
    # set_state on purpose: a client sending values no widget can produce is what this tests
    set_state(page, ks="lots")
    page.wait_for_selector("#error:has-text('k_s (specular coefficient) must be a number')")
    page.wait_for_function("() => window.trame.state.get('ks') === 0.3")
    set_state(page, l0_c1=0, l0_c2=0, l0_c3=0)
    page.wait_for_selector("#error:has-text('must not all be zero')")
    page.evaluate("window.trame.trigger('orbit', ['left', null])")
    page.wait_for_selector("#error:has-text('dx must be a finite number')")
    slide(page, "ks", "PageUp", "PageUp")                      # and the widgets still work
    settle(page, lambda scene: scene.material.ks == pytest.approx(0.5))
    for view in ("#img-a", "#img-b"):                          # and the views are still painted
        non_blank(page, view)


def test_projector_mode_folds_the_controls_and_widens_the_views(page):
    width = page.locator("#img-a").bounding_box()["width"]
    page.click("#projector-toggle")
    page.wait_for_function("() => window.trame.state.get('projector') === true")
    settle(page)
    views = page.locator("#img-a").bounding_box()
    assert views["width"] > 1.25 * width
    assert page.locator(".view-title").first.evaluate("e => parseFloat(getComputedStyle(e).fontSize)") >= 32
    assert not page.locator("#drawer").is_visible() or page.locator("#drawer").bounding_box()["x"] < -100
    page.click("#projector-toggle")
    page.wait_for_function("() => window.trame.state.get('drawer') === true")


ACCURACY_MESSAGE = "#accuracy-run ~ .note"          # the card's line next to its buttons


def test_accuracy_panel_measures_with_progress_and_views_stay_live(page):
    """The accuracy table the page shows (its cells' text) holds, per shading mode and model, the
    error against the analytic reference that this test computes itself from ex.render and
    ex.reference of the measured scene — mean, p99 and max of |ΔE| in 8-bit levels, to the two
    digits shown — and times that are ordered min ≤ median ≤ max."""
    page.click("#accuracy-run")
    page.wait_for_selector("#accuracy-progress")
    slide(page, "ks", "PageUp", "PageUp", "PageUp")            # the views answer while it measures
    live = settle(page, lambda scene: scene.material.ks == pytest.approx(0.6))
    from explorer.renderer.render import render_models  # the screen shows the new k_s

    side = state(page, "view_full")
    assert_screen_shows(page, "a", render_models(live, window_size=(side, side))["phong"])
    page.wait_for_selector("#accuracy-progress", state="detached", timeout=300_000)
    page.wait_for_selector("#accuracy-table")
    non_blank(page, "#accuracy-table")                         # on the screen, not just in the DOM
    header, *rows = table_rows(page, "#accuracy-table")
    assert header[0] == "shading" and header[4].startswith("error mean / p99 / max")
    message = page.inner_text(ACCURACY_MESSAGE)                # "1234 triangles, 256×256 pixels"
    width, height = (int(x) for x in message.split(", ")[1].split(" ")[0].split("×"))
    measured = BASE                                            # the scene when "measure" was clicked
    cases = [(shading, model) for shading in ("flat", "vertex", "pixel")
             for model in ("phong", "blinn-phong")]
    names = {"flat": "flat", "vertex": "per-vertex", "pixel": "per-pixel", "phong": "Phong",
             "blinn-phong": "Blinn-Phong"}
    assert [(r[0], r[1]) for r in rows] == [(names[s], names[m]) for s, m in cases]
    errors = []
    for (shading, model), row in zip(cases, rows, strict=True):
        median, low, high = numbers(row[2])
        assert 0 < low <= median <= high and numbers(row[3])[0] > 0, row
        assert row[5] == "analytic", row
        frame = ex.render(measured, shading=shading, model=model, window_size=(width, height))
        ref = ex.reference(measured, model=model, window_size=(width, height))
        both = frame.mask & ref.mask
        levels = 255.0 * np.abs(frame.rgb - ref.rgb).mean(axis=2)[both]    # |ΔE| = mean over R, G, B
        expected = (levels.mean(), np.percentile(levels, 99), levels.max())
        shown = numbers(row[4])
        assert all(abs(g - w) <= 0.051 * w + 1e-9 for g, w in zip(shown, expected, strict=True)), \
            (shading, model, shown, expected)
        errors.append(expected[0])
    assert errors[4] < errors[2] and errors[5] < errors[3]    # per-pixel is closer to the exact sphere


def test_every_column_of_the_accuracy_table_is_inside_its_card(page):
    page.click("#accuracy-run")
    page.wait_for_selector("#accuracy-progress")
    page.wait_for_selector("#accuracy-progress", state="detached", timeout=300_000)
    page.wait_for_selector("#accuracy-table")
    card = page.locator("#panel-accuracy").bounding_box()
    cells = page.evaluate("() => Array.from(document.querySelectorAll('#accuracy-table th, "
                          "#accuracy-table td')).map(c => [c.innerText, c.getBoundingClientRect().right])")
    outside = [text for text, right in cells if right > card["x"] + card["width"] + 0.5]
    assert outside == [], f"cut off by the card: {outside}"


@pytest.mark.slow
def test_stopping_a_measurement_ends_it_and_a_new_one_can_start(page, explorer_server):
    """"stop" ends the measurement: the progress bar and the stop button go, the card says
    "stopped", the table the page showed before stays as it was (a stopped run publishes no
    partial rows) and "measure" starts a new one."""
    # a scene that takes seconds to measure (the torus's quartic reference at 1024²; BASE: ~1 s)
    slow = BASE.with_(mesh=ex.MeshSpec("torus", resolution=128),
                      view=dataclasses.replace(BASE.view, size=(1024, 1024)))
    page.goto(explorer_server.teacher_url + "&scene=" + scene_to_url_param(slow))
    settle(page, lambda scene: scene == slow)
    table = "#accuracy-table"
    before = table_rows(page, table) if page.locator(table).count() else []
    for _ in range(2):                                          # stopped, and started again
        page.click("#accuracy-run")
        page.wait_for_selector("#accuracy-progress")
        assert page.locator("#accuracy-run").is_disabled()
        page.wait_for_function("() => Number(document.querySelector('#accuracy-progress')"
                               ".getAttribute('aria-valuenow')) > 0", timeout=120_000)
        assert page.inner_text(ACCURACY_MESSAGE) not in ("", "stopped")       # what it measures now
        bar = page.locator("#accuracy-progress").bounding_box()
        assert bar["width"] > 100 and bar["height"] > 2
        page.click("#accuracy-stop")
        page.wait_for_selector("#accuracy-progress", state="detached", timeout=120_000)
        page.wait_for_selector(f"{ACCURACY_MESSAGE}:text-is('stopped')")
        assert page.locator(f"{ACCURACY_MESSAGE}").is_visible()
        page.wait_for_selector("#accuracy-stop", state="detached")
        assert page.locator("#accuracy-run").is_enabled()
        assert (table_rows(page, table) if page.locator(table).count() else []) == before
    non_blank(page, "#accuracy-run >> xpath=../..")             # the card shows its button and words


def test_a_lesson_opens_and_its_task_is_marked_done_with_the_sliders(page):
    page.evaluate("window.trame.trigger('lesson_close')")
    page.wait_for_selector("#panel-lessons", state="detached")     # no lesson: no card
    page.click("#lesson-picker")                                   # the app bar's menu
    page.locator("#lesson-list .v-list-item", has_text="Ambient light").click()
    page.wait_for_selector(".lesson-task[data-state=open]")
    start = settle(page, lambda scene: scene.material.kd == 0.0 and scene.material.ks == 0.0)
    assert "Ambient light" in page.inner_text("#lesson")
    thumb = page.locator("#ctl-ka [role=slider]")
    thumb.focus()
    for _ in range(round(start.material.ka / 0.01)):          # k_a doubled, with the keyboard
        page.keyboard.press("ArrowRight")
    settle(page, lambda scene: scene.material.ka == pytest.approx(2 * start.material.ka))
    page.wait_for_selector(".lesson-task[data-state=done]", timeout=30_000)
    page.click("#lesson-next")
    page.wait_for_function("() => window.trame.state.get('lesson').step_index === 1")
    page.click("#projector-toggle")                           # the class sees the lesson too
    page.wait_for_function("() => window.trame.state.get('projector') === true")
    settle(page)
    lesson, views = page.locator("#lesson").bounding_box(), page.locator("#img-a").bounding_box()
    width, height = page.viewport_size["width"], page.viewport_size["height"]
    assert lesson is not None and lesson["x"] >= views["x"] + views["width"]   # beside the views,
    assert lesson["x"] + lesson["width"] <= width and lesson["y"] < 0.3 * height  # on the first screen
    assert page.locator(".lesson-text").first.evaluate("e => parseFloat(getComputedStyle(e).fontSize)") >= 20
    page.click("#projector-toggle")
    page.wait_for_function("() => window.trame.state.get('drawer') === true")
    page.click("#lesson-close")
    page.wait_for_selector("#lesson", state="detached")
    page.wait_for_selector("#panel-lessons", state="detached")


def test_the_share_link_opens_the_same_scene(page, browser, explorer_server):
    slide(page, "ks", *["ArrowRight"] * 12)
    shown = settle(page, lambda scene: scene.material.ks == pytest.approx(0.42))
    link = page.locator("#share-link").input_value()
    assert "?scene=" in link and "index.html" not in link        # trame serves /index.html
    assert "token" not in link and explorer_server.token not in link
    slide(page, "ks", "End")                                     # the teacher moves on
    settle(page, lambda scene: scene.material.ks == 1.0)
    other = browser.new_context(viewport={"width": 1500, "height": 1100})
    try:
        pg = other.new_page()
        pg.goto(link)                                            # without the token: a follower,
        pg.wait_for_function("() => document.documentElement.dataset.role === 'follower'")
        assert settle(pg).material.ks == 1.0                     # who sees the teacher's scene
        pg.goto(explorer_server.teacher_url)                     # the teacher's second browser
        pg.goto(link)
        assert settle(pg, lambda scene: scene == shown) == shown
        from explorer.renderer.render import render_models  # on the screen, too

        side = state(pg, "view_full")
        frames = render_models(shown, window_size=(side, side))
        assert_screen_shows(pg, "a", frames["phong"])
        assert_screen_shows(pg, "b", frames["blinn-phong"])
    finally:
        other.close()


@pytest.mark.slow
def test_copy_link_copies_the_link_that_opens_the_same_scene(page, browser, explorer_server):
    """The copy button puts the share link on the clipboard; that link, opened in the teacher's
    other browser, shows the same scene on the screen."""
    from explorer.renderer.render import render_models

    page.context.grant_permissions(["clipboard-read", "clipboard-write"],
                                   origin=explorer_server.url.rstrip("/"))
    page.evaluate("navigator.clipboard.writeText('')")
    slide(page, "ks", *["ArrowRight"] * 7)
    shown = settle(page, lambda scene: scene.material.ks == pytest.approx(0.37))
    non_blank(page, "#copy-link", least=(24, 24))               # the button is there to be seen
    page.locator("#copy-link").click()
    page.wait_for_function("() => navigator.clipboard.readText().then(t => t !== '')", timeout=5000)
    copied = page.evaluate("navigator.clipboard.readText()")
    assert copied == page.locator("#share-link").input_value()
    assert copied.startswith(explorer_server.url + "?scene=") and explorer_server.token not in copied
    assert scene_from_url_param(copied.split("?scene=", 1)[1]) == shown
    slide(page, "ks", "End")                                     # the teacher moves on
    settle(page, lambda scene: scene.material.ks == 1.0)
    other = browser.new_context(viewport={"width": 1500, "height": 1100})
    try:
        pg = other.new_page()
        pg.goto(explorer_server.teacher_url)                     # the teacher's second browser
        pg.goto(copied)
        side = state(pg, "view_full") if settle(pg, lambda scene: scene == shown) else 0
        frames = render_models(shown, window_size=(side, side))
        assert_screen_shows(pg, "a", frames["phong"])
        assert_screen_shows(pg, "b", frames["blinn-phong"])
    finally:
        other.close()


# --- the classroom: a follower's page and pages of other origins -----------------------------------

@pytest.fixture
def follower(browser, explorer_server, page):
    """A second browser (no cookie: a student's laptop) on the plain address, next to ``page``."""
    context = browser.new_context(viewport={"width": 1366, "height": 768})
    pg = context.new_page()
    pg.goto(explorer_server.url)
    pg.wait_for_function("() => document.documentElement.dataset.role === 'follower' && window.trame "
                         "&& window.trame.state && window.trame.state.get('img_a')")
    yield pg
    context.close()


def same_frame(follower, page) -> None:
    """Wait until the follower's views show exactly the teacher's frames (same JPEG data URLs)."""
    want = {key: state(page, key) for key in ("img_a", "img_b", "shown_seq")}
    follower.wait_for_function(
        """want => { const s = window.trame.state, src = id => document.querySelector(id).getAttribute('src');
          return s.get('shown_seq') === want.shown_seq && src('#img-a') === want.img_a
                 && src('#img-b') === want.img_b; }""", arg=want, timeout=30_000)


def test_a_follower_sees_the_teachers_frames_and_cannot_change_them(page, follower, tmp_path):
    slide(page, "ks", *["PageUp"] * 5)                         # the teacher's keyboard: k_s 0.3 → 0.8
    shown = settle(page, lambda scene: scene.material.ks == pytest.approx(0.8))
    same_frame(follower, page)
    for view in ("#img-a", "#img-b"):                  # painted and on screen, at full size
        box = follower.locator(view).bounding_box()
        assert box["width"] >= 400 and box["height"] >= 400 and follower.locator(view).is_visible()
        natural = follower.evaluate(f"document.querySelector('{view}').naturalWidth")
        assert natural == state(page, "view_full") >= box["width"]   # the teacher's frame, never upscaled
        non_blank(follower, view)                                     # painted on the screen
    assert follower.evaluate("document.documentElement.dataset.viewFit") is None   # it sends no size
    assert follower.locator("#follower-banner").is_visible()
    assert "view only" in follower.inner_text("#follower-banner")
    assert not page.locator("#follower-banner").is_visible()
    page.wait_for_selector("#follower-count:has-text('1 following')")
    assert page.locator("#follower-count").is_visible()
    assert not follower.locator("#follower-count").is_visible()

    # keys on a slider, a click on a button, a drag on a view, an upload, the console: all refused
    follower.evaluate("document.querySelector('#ctl-kd [role=slider]').focus()")
    for _ in range(5):
        follower.keyboard.press("ArrowRight")
    follower.locator("#add-light").dispatch_event("click")    # the CSS keeps pointers off: force it
    drag(follower, "#img-a")
    follower.mouse.wheel(0, -400)
    import pyvista as pv

    cube = tmp_path / "cube.stl"
    pv.Cube().triangulate().save(cube)
    follower.set_input_files("#mesh-upload input[type=file]", str(cube))
    other_scene = tmp_path / "other.toml"
    other_scene.write_text('[material]\nks = 0.05\n')
    follower.set_input_files("#scene-upload input[type=file]", str(other_scene))
    follower.evaluate("window.trame.state.set('ks', 0.1)")
    follower.evaluate("window.trame.state.update({n_lights: 0, mesh_name: 'torus'})")
    refused = follower.evaluate("window.trame.trigger('reset_camera')"
                                ".then(() => 'done', e => JSON.stringify(e))")
    assert "view only" in refused
    follower.wait_for_timeout(1500)
    assert settle(page) == shown                                # the teacher's scene did not move
    assert state(page, "n_lights") == 1 and state(page, "mesh_name") == "sphere"
    follower.wait_for_function("() => window.trame.state.get('ks') === 0.8 && window.trame.state.get('kd') "
                               "=== 0.6 && window.trame.state.get('n_lights') === 1")
    same_frame(follower, page)
    # and the teacher's next change still reaches the follower
    slide(page, "ks", *["PageDown"] * 3)
    settle(page, lambda scene: scene.material.ks == pytest.approx(0.5))
    same_frame(follower, page)


def test_a_page_from_another_origin_cannot_connect(browser, explorer_server, follower):
    ws_url = explorer_server.url.replace("http://", "ws://") + "ws"
    probe = """url => new Promise(done => { const ws = new WebSocket(url);
        ws.onopen = () => { ws.close(); done('open'); }; ws.onerror = () => done('refused');
        setTimeout(() => done('timeout'), 15000); })"""
    assert follower.evaluate(probe, ws_url) == "open"           # the server's own page: allowed
    site = OtherSite()                                          # a real page on another port
    context = browser.new_context()
    try:
        other = context.new_page()
        other.goto(site.url)
        before = sum("another origin" in line for line in explorer_server.lines)
        assert other.evaluate(probe, ws_url) == "refused"
        posted = other.evaluate("""url => fetch(url, {method: 'POST', body: '{}'})
            .then(r => r.text()).catch(() => 'blocked')""", explorer_server.url + "paraview/")
        assert "secret" not in posted                             # the browser or the server stops it
        deadline = time.monotonic() + 10
        while sum("another origin" in line for line in explorer_server.lines) <= before:
            assert time.monotonic() < deadline, "the server did not log the refused websocket"
            time.sleep(0.1)
    finally:
        context.close()
        site.close()


class OtherSite:
    """Another web site on this machine (127.0.0.1, its own port): a different origin."""

    def __init__(self) -> None:
        import http.server
        import threading

        class Page(http.server.BaseHTTPRequestHandler):
            def do_GET(self) -> None:  # noqa: N802 - the http.server API
                body = b"<!doctype html><title>another site</title><p>another site"
                self.send_response(200)
                self.send_header("Content-Type", "text/html")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *_) -> None:
                pass

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Page)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/"
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


# --- every card and button shows something and does something ------------------------------------


def test_the_cards_show_their_plots_and_the_difference_view(page):
    page.wait_for_selector("#lobe-plot")
    non_blank(page, "#lobe-plot")
    page.wait_for_function("() => window.trame.state.get('formula_img')")
    non_blank(page, "#formula-img")
    non_blank(page, "#att-plot-0")
    page.locator("#ctl-show_diff input").check()                # the widget, not set_state
    page.wait_for_selector("#img-diff")
    settle(page)
    page.wait_for_function("() => document.querySelector('#img-diff').naturalWidth > 0")
    non_blank(page, "#img-diff")


def test_save_scene_downloads_the_shown_scene_and_reset_camera_brings_it_home(page, tmp_path):
    drag(page, "#img-a")
    moved = settle_on_server_scene(page)
    assert moved.camera != BASE.camera
    with page.expect_download() as download:
        page.click("#save-scene")
    saved = tmp_path / "scene.toml"
    download.value.save_as(saved)
    assert ex.load_scene(saved) == moved                       # what the views show, camera included
    page.click("#reset-camera")
    settle(page, lambda scene: scene.camera == BASE.camera)


def test_the_lock_buttons_hold_the_rule_while_a_slider_moves(page):
    page.locator("#ctl-lock button", has_text="k_a+k_d+k_s = 1").click()
    page.wait_for_function("() => window.trame.state.get('lock') === 'sum-to-one'")
    # the server's answer (k_a, k_d, k_s put on the rule) before the keys: a key step sent while
    # it is on its way would be overwritten by it on the page (a trigger's answer comes after it)
    page.evaluate("window.trame.trigger('scene_link')")
    thumb = page.locator("#ctl-ks [role=slider]")
    thumb.focus()
    for _ in range(5):
        page.keyboard.press("ArrowRight")
    scene = settle(page, lambda s: s.material.ks > BASE.material.ks)
    m = scene.material
    assert m.ka + m.kd + m.ks == pytest.approx(1.0, abs=1e-12)
    # the page's k_a and k_d are the server's answers to the last step: they may still be on their way
    page.wait_for_function("() => document.querySelector('#lock-sum').innerText.includes('= 1.00')",
                           timeout=10_000)
    page.locator("#ctl-lock button", has_text="off").click()
    page.wait_for_function("() => window.trame.state.get('lock') === 'off'")
