"""The page's two paths for a colour change, in Chromium: WebGL2 (static/tint_gl.js) where a GPU draws
it, the 2D canvas (static/tint.js) where the page gets no WebGL2, where software draws it, where the
context is lost or a shader does not compile.  Both must show the core's pixels
(explorer.web.session.present.view_pixels, explorer.export.compose.heatmap) and each other's, within
one 8-bit level, in every display.  Each case is made from outside the page, by init scripts: the
WebGL2 path runs on SwiftShader renamed as a GPU (helpers.compose.AS_IF_GPU)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.browser import ALL_PANELS, set_state, settle, shown_scene, state
from helpers.compose import (
    AS_IF_GPU,
    COMPOSED,
    NO_WEBGL2,
    assert_like_core,
    assert_on_screen,
    canvas_pixels,
    hold_weights,
    open_page,
)

import explorer as ex
from explorer.core.scene import DISPLAYS
from explorer.export.compose import difference, heatmap, nice_scale
from explorer.renderer.render import render_models
from explorer.web.session.present import view_pixels

pytestmark = pytest.mark.browser

#: A light bright enough to clip ("clamp", "srgb") and to give "tonemap" a white point W > 1.
BRIGHT = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=48),
                  lights=(ex.PointLight(position=(2.0, 2.0, 4.0), intensity=2.5),),
                  view=ex.ViewOptions(size=(256, 256), shading="pixel"))
FELL_BACK = "composes colour changes on a 2D canvas"
#: A page init script: every WebGL2 context the page makes is kept in ``window.testContexts``.
KEEP_CONTEXTS = """(() => {
  const get = HTMLCanvasElement.prototype.getContext;
  window.testContexts = [];
  HTMLCanvasElement.prototype.getContext = function (kind, ...rest) {
    const context = get.call(this, kind, ...rest);
    if (kind === "webgl2" && context) window.testContexts.push(context);
    return context;
  };
})()"""
#: A page init script: every shader the page compiles has a line that is not GLSL.
BROKEN_SHADERS = """(() => {
  const source = WebGL2RenderingContext.prototype.shaderSource;
  WebGL2RenderingContext.prototype.shaderSource = function (shader, text) {
    return source.call(this, shader, text + "\\nthis is not GLSL;");
  };
})()"""


def ready(browser, server, init_scripts: tuple[str, ...] = ()):
    """A teacher's page on BRIGHT with clipped pixels and |Δ| shown, holding the weights."""
    context, page, wire = open_page(browser, server.teacher_url, BRIGHT, init_scripts)
    set_state(page, lock="off", show_diff=True, show_clipped=True, view_max=1024)   # setup
    page.evaluate(f"window.trame.state.set('open_panels', {ALL_PANELS})")
    settle(page, lambda scene: scene == BRIGHT)
    page.wait_for_selector("#img-diff")
    hold_weights(page)
    return context, page, wire


def brighter(page) -> ex.Scene:
    """One step up of light 1's intensity by the keyboard, composed in the page: the scene shown."""
    n, before = page.evaluate("window.explorerTint.composed"), shown_scene(page).lights[0].intensity
    page.locator("#ctl-l0_intensity [role=slider]").focus()
    page.keyboard.press("ArrowRight")
    settle(page, lambda s: s.lights[0].intensity > before)
    page.wait_for_function(COMPOSED, arg=n + 1, timeout=30_000)
    page.evaluate("document.activeElement && document.activeElement.blur()")
    return shown_scene(page)


def show(page, display: str) -> None:
    """Press the display's button and wait until the page composed the views with it."""
    n = page.evaluate("window.explorerTint.composed")
    page.click(f"#display-{display}")
    settle(page, lambda s: s.view.display == display)
    page.wait_for_function("([n, d]) => window.explorerTint.composed > n "
                           "&& window.explorerTint.last.display === d", arg=[n, display], timeout=30_000)


def composed_in_every_display(browser, server, init_scripts: tuple[str, ...]):
    """The path the page took, the scene, and each display's canvases {display: {view: pixels}}."""
    context, page, wire = ready(browser, server, init_scripts)
    try:
        scene, images, shown = brighter(page), wire.images(), {}
        for display in DISPLAYS:
            if display != state(page, "display"):
                show(page, display)
            assert page.locator("#cv-a").is_visible() and page.locator("#cv-diff").is_visible()
            shown[display] = {view: canvas_pixels(page, view) for view in ("a", "b", "diff")}
        assert wire.images() == images                     # every change was composed in the page
        return page.evaluate("window.explorerTint.path"), scene, state(page, "view_full"), shown
    finally:
        context.close()


def core_views(scene: ex.Scene, side: int) -> tuple[dict, np.ndarray]:
    """The core's frames of the two views and its |Δ| heat map."""
    frames = render_models(scene, window_size=(side, side))
    a, b = frames["phong"], frames["blinn-phong"]
    d = difference(a.rgb, b.rgb)
    return {"a": a, "b": b}, heatmap(d, nice_scale(d[a.mask].max()), a.mask)


def test_both_paths_show_the_cores_pixels_and_each_others_in_every_display(browser, explorer_server):
    gl_path, scene, side, gl = composed_in_every_display(browser, explorer_server, (AS_IF_GPU,))
    cpu_path, cpu_scene, cpu_side, cpu = composed_in_every_display(browser, explorer_server, (NO_WEBGL2,))
    assert (gl_path, cpu_path) == ("webgl2", "2d")
    assert (cpu_scene, cpu_side) == (scene, side)
    frames, heat = core_views(scene, side)
    assert frames["a"].clipped.sum() > 100 and frames["a"].white_point() > 1.5   # the cases are there
    for display in DISPLAYS:
        for view, frame in frames.items():
            core = view_pixels(frame, display, True)
            for path, shown in (("webgl2", gl), ("2d", cpu)):
                assert_like_core(shown[display][view], core, frame.mask, (path, display, view))
            assert np.abs(gl[display][view] - cpu[display][view]).max() <= 1, (display, view)
        for path, shown in (("webgl2", gl), ("2d", cpu)):
            assert_like_core(shown[display]["diff"], heat, frames["a"].mask, (path, display, "diff"))
        assert np.abs(gl[display]["diff"] - cpu[display]["diff"]).max() <= 1, display


def assert_composes_like_core(page) -> None:
    scene = brighter(page)
    frames, heat = core_views(scene, state(page, "view_full"))
    for view, frame in frames.items():
        assert_like_core(canvas_pixels(page, view), view_pixels(frame, "clamp", True), frame.mask, view)
    assert_like_core(canvas_pixels(page, "diff"), heat, frames["a"].mask, "diff")


def test_a_lost_context_leaves_the_2d_canvas_which_shows_the_same_and_says_so_once(browser, explorer_server):
    context, page, wire = ready(browser, explorer_server, (AS_IF_GPU, KEEP_CONTEXTS))
    try:
        assert_composes_like_core(page)
        assert page.evaluate("window.explorerTint.path") == "webgl2"
        for view in ("a", "diff"):                                     # the GPU's pictures, on the screen
            assert_on_screen(page, view, canvas_pixels(page, view))
        before = canvas_pixels(page, "a")
        n = page.evaluate("window.explorerTint.composed")
        page.evaluate("window.testContexts[0].getExtension('WEBGL_lose_context').loseContext()")
        page.wait_for_function("() => window.explorerTint.path === '2d'", timeout=30_000)
        page.wait_for_function(COMPOSED, arg=n + 1, timeout=30_000)   # the last tint, on the 2D canvas
        assert np.abs(canvas_pixels(page, "a") - before).max() <= 1
        assert_composes_like_core(page)
        said = [text for text in wire.console if FELL_BACK in text]
        assert len(said) == 1 and "lost" in said[0], wire.console
    finally:
        context.close()


@pytest.mark.parametrize(("init_scripts", "why"),
                         [((), "drawn on the CPU here"), ((NO_WEBGL2,), "no WebGL2"),
                          ((AS_IF_GPU, BROKEN_SHADERS), "did not compile")],
                         ids=["software WebGL2", "no WebGL2", "a broken shader"])
def test_without_a_gpu_or_webgl2_or_with_a_shader_that_fails_the_page_composes_on_the_2d_canvas(
        browser, explorer_server, init_scripts, why):
    context, page, wire = ready(browser, explorer_server, init_scripts)
    try:
        assert page.evaluate("window.explorerTint.path") == "2d"
        assert_composes_like_core(page)
        said = [text for text in wire.console if FELL_BACK in text]
        assert len(said) == 1 and why in said[0], wire.console
    finally:
        context.close()
