"""Screenshots of what a class sees, to look at: the page on a laptop, on a projector, in use.

    python -m explorer.benchmarks.screens --out DIR [--only NAME ...]

Starts ``explorer serve --port 0`` (a subprocess), opens the teacher's page in headless Chromium
(Debian's ``/usr/bin/chromium`` through Playwright) at each screen size, brings the page into a
state and saves ``DIR/<name>.png``: the first view at 1366×768 and 1920×1080, projector mode at
1280×720, 1920×1080 and 3840×2160, a lesson open at 1366×768, 1920×1080, at 200 % zoom of a
1366×768 laptop (683×384 CSS px at 2 device pixels each), in projector mode at 1920×1080 and at
1280×720 (also with the controls opened over it), the probe after a click, the difference view, four
lights, an error message, and a student's laptop following.
Every shot starts from the same scene link, so the images differ only in what each shows.
Prints one line per image (its size and where the views are).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .ui_latency import CHROMIUM, CHROMIUM_ARGS, start_server, stop_server

#: The views show the page's current scene at their full size, and nothing waits.
SETTLED_JS = """() => { const s = window.trame && window.trame.state;
  if (!s || !(s.get('shown_seq') > 0) || s.get('shown_seq') !== s.get('scene_seq') || s.get('busy')
      || s.get('refining')) return false;
  const role = document.documentElement.dataset.role, fit = document.documentElement.dataset.viewFit;
  if (!role || (role === 'teacher' && (!fit || s.get('view_fit_shown') !== fit))
      || document.documentElement.dataset.layoutPending) return false;
  return ['#img-a', '#img-b'].every(id => { const i = document.querySelector(id);
    return !i || (i.complete && i.naturalWidth > 0 && i.getAttribute('src') === s.get(id === '#img-a'
      ? 'img_a' : 'img_b') && i.naturalWidth === s.get('view_full')); }); }"""

#: Where the views are on the screen (CSS pixels) and how many pixels their images have.
BOXES_JS = """() => ['#img-a', '#img-b', '#img-diff'].map(id => document.querySelector(id))
  .filter(Boolean).map(i => { const r = i.getBoundingClientRect();
    return {id: i.id, x: r.x, y: r.y, width: r.width, height: r.height, natural: i.naturalWidth}; })"""


@dataclass(frozen=True)
class Shot:
    """One screenshot: its file name, the window (CSS pixels), what to do before it."""

    name: str
    width: int
    height: int
    action: Callable[[Any], None] | None = None
    follower: bool = False      #: a student's page (plain address) next to the teacher's at 1920×1080
    dpr: float = 1.0            #: device pixels per CSS pixel (2: a laptop zoomed to 200 %)


def settle(page: Any, timeout: float = 90.0) -> None:
    """Wait until the views show the current scene at full size (the insight cards a little later)."""
    page.wait_for_function(SETTLED_JS, timeout=timeout * 1000)
    page.wait_for_timeout(700)            # the insight cards follow a pause of 0.3 s
    page.wait_for_function(SETTLED_JS, timeout=timeout * 1000)


def projector(page: Any) -> None:
    page.click("#projector-toggle")
    page.wait_for_function("() => window.trame.state.get('projector') === true")
    page.wait_for_timeout(400)


def lesson(page: Any) -> None:
    """Lesson 7 (Blinn-Phong: the halfway vector), the one that shows both views."""
    page.click("#lesson-picker")
    page.locator("#lesson-list .v-list-item", has_text="the halfway vector").first.click()
    page.wait_for_selector("#lesson .lesson-task")


def controls(page: Any) -> None:
    """The controls opened from the menu button (in projector mode: over the views)."""
    page.click("#toolbar-drawer")
    page.wait_for_function("() => window.trame.state.get('drawer') === true")
    page.wait_for_timeout(400)


def probe(page: Any) -> None:
    box = page.locator("#img-a").bounding_box()
    page.mouse.click(box["x"] + 0.42 * box["width"], box["y"] + 0.38 * box["height"])
    page.wait_for_selector("#probe-table")
    page.wait_for_function("() => window.trame.state.get('formula_note').includes('numbers of pixel')")


def difference(page: Any) -> None:
    page.evaluate("window.trame.state.set('show_diff', true)")
    page.wait_for_selector("#img-diff")


def fresnel_model(page: Any) -> None:
    """Phong beside Phong with W(α), the view menus open in the drawer, at grazing light."""
    page.evaluate("window.trame.state.update({open_panels: ['display'], l0_elevation: 5, fresnel: false})")
    page.locator("#ctl-model_b .v-field").click()
    page.get_by_role("option", name="Phong with W(α)").click()
    page.wait_for_function("() => window.trame.state.get('model_b') === 'phong-fresnel'")


def srgb_display(page: Any) -> None:
    """The display card open in the drawer and its sRGB choice clicked."""
    page.evaluate("window.trame.state.update({open_panels: ['display']})")
    page.click("#display-srgb")
    page.wait_for_function("() => window.trame.state.get('display') === 'srgb'")


def four_lights(page: Any) -> None:
    for n in (2, 3, 4):
        page.click("#add-light")
        page.wait_for_function(f"() => window.trame.state.get('n_lights') === {n}")


def error(page: Any) -> None:
    page.evaluate("window.trame.state.set('ks', 'lots')")
    page.wait_for_selector("#error")


SHOTS: tuple[Shot, ...] = (
    Shot("main-1366x768", 1366, 768), Shot("main-1920x1080", 1920, 1080),
    Shot("projector-1280x720", 1280, 720, projector), Shot("projector-1920x1080", 1920, 1080, projector),
    Shot("projector-3840x2160", 3840, 2160, projector),
    Shot("lesson-1366x768", 1366, 768, lesson), Shot("lesson-1920x1080", 1920, 1080, lesson),
    Shot("lesson-zoom200-1366x768", 683, 384, lesson, dpr=2.0),
    Shot("lesson-projector-1920x1080", 1920, 1080, lambda page: (lesson(page), projector(page))),
    Shot("lesson-projector-1280x720", 1280, 720, lambda page: (lesson(page), projector(page))),
    Shot("lesson-projector-controls-1280x720", 1280, 720,
         lambda page: (lesson(page), projector(page), controls(page))),
    Shot("probe-1366x768", 1366, 768, probe), Shot("difference-1920x1080", 1920, 1080, difference),
    Shot("four-lights-1920x1080", 1920, 1080, four_lights),
    Shot("fresnel-model-1366x768", 1366, 768, fresnel_model),
    Shot("fresnel-model-1920x1080", 1920, 1080, fresnel_model),
    Shot("fresnel-model-projector-1920x1080", 1920, 1080,
         lambda page: (fresnel_model(page), projector(page))), Shot("error-1366x768", 1366, 768, error),
    Shot("follower-1366x768", 1366, 768, follower=True),
    Shot("srgb-display-1366x768", 1366, 768, srgb_display),
)


def scene_link() -> str:
    """The scene every shot starts from: the default sphere, per-pixel shading, one light."""
    import explorer as ex
    from explorer.io.scenelink import scene_to_url_param

    scene = ex.Scene(lights=(ex.PointLight(position=(3.0, 3.0, 3.0)),), view=ex.ViewOptions(shading="pixel"))
    return "&scene=" + scene_to_url_param(scene)


def _open(context: Any, url: str) -> Any:
    """A new page of ``context`` at ``url``, once trame's state has arrived."""
    page = context.new_page()
    page.goto(url)
    page.wait_for_function("() => window.trame && window.trame.state "
                           "&& window.trame.state.get('scene_seq')")
    return page


def _save(page: Any, path: Path) -> dict[str, Any]:
    """The page's screenshot into ``path``; the file and the views' boxes."""
    page.screenshot(path=str(path))
    return {"path": path, "boxes": page.evaluate(BOXES_JS)}


def take(browser: Any, url: str, shot: Shot, out: Path) -> dict[str, Any]:
    """One screenshot into ``out``; returns its file and the views' boxes."""
    if shot.follower:
        return take_follower(browser, url, shot, out)
    context = browser.new_context(viewport={"width": shot.width, "height": shot.height},
                                  device_scale_factor=shot.dpr)
    try:
        page = _open(context, url)
        page.evaluate("window.trame.trigger('lesson_close')")
        page.evaluate("window.trame.state.update({projector: false, show_diff: false})")
        page.evaluate("window.trame.trigger('scene_link')")   # after the server's answer to projector,
        # which opens the drawer: closed on a narrow window, as a page opened there starts
        page.evaluate(f"window.trame.state.set('drawer', {'true' if shot.width >= 1200 else 'false'})")
        settle(page)
        if shot.action is not None:
            shot.action(page)
            formula = page.locator(".view-formula").last.bounding_box()   # no tooltip left open
            page.mouse.move(formula["x"] + 4, formula["y"] + 4)
            settle(page)
        return _save(page, out / f"{shot.name}.png")
    finally:
        context.close()


def take_follower(browser: Any, url: str, shot: Shot, out: Path) -> dict[str, Any]:
    """A follower's page at the shot's size while the teacher's page is open at 1920×1080."""
    teacher = browser.new_context(viewport={"width": 1920, "height": 1080})
    student = browser.new_context(viewport={"width": shot.width, "height": shot.height})
    try:
        page = _open(teacher, url)
        settle(page)
        follower = student.new_page()
        follower.goto(url.split("?", 1)[0])                  # the plain address: no token
        follower.wait_for_function("() => document.documentElement.dataset.role === 'follower'")
        settle(follower)
        return _save(follower, out / f"{shot.name}.png")
    finally:
        student.close()
        teacher.close()


def run(out: Path, only: Sequence[str] = ()) -> list[dict[str, Any]]:
    """Take the screenshots (all, or those named in ``only``) into ``out``."""
    from playwright.sync_api import sync_playwright

    out.mkdir(parents=True, exist_ok=True)
    shots = [s for s in SHOTS if not only or s.name in only]
    proc, teacher_url = start_server()
    results = []
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            for shot in shots:
                result = take(browser, teacher_url + scene_link(), shot, out)
                boxes = ", ".join(f"{b['id']} {b['width']:.0f}×{b['height']:.0f} at ({b['x']:.0f}, "
                                  f"{b['y']:.0f}) of {b['natural']} px" for b in result["boxes"])
                print(f"{result['path']}: {shot.width}×{shot.height}; {boxes}", flush=True)
                results.append(result)
            browser.close()
    finally:
        stop_server(proc)
    return results


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.screens", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, type=Path, help="folder for the PNG files")
    parser.add_argument("--only", nargs="*", default=[], choices=[s.name for s in SHOTS], metavar="NAME",
                        help="only these shots: " + ", ".join(s.name for s in SHOTS))
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    run(args.out, args.only)
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
