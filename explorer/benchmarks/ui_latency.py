"""Latency of the web explorer as a person sees it: an input event → both views painted, in Chromium.

    python -m explorer.benchmarks.ui_latency [--repeat N] [--size 512] [--drags N] [--quick]
    python -m explorer.benchmarks.ui_latency --size 1024     # large views: 512² while moving, then refined

Starts ``explorer serve --port 0`` (a subprocess), opens the page in headless Chromium (Debian's
``/usr/bin/chromium`` through Playwright) and drives it with real input: Playwright's keyboard and
mouse, which Chromium takes through its input pipeline as it takes a person's (no event made up
inside the page).  A probe installed before the page's own scripts (``ui_latency.js``) stamps each
change at the input event's ``timeStamp`` and watches the views themselves: the ``<canvas>`` the
page composes a colour into (its 2D context's drawing calls) and, while that is hidden, the
``<img>`` (a new ``src``, decoded).  A change ends at the second animation frame after *both* views
show pixels made after the input — by then the frame holding them has been shown.  Afterwards the
probe reads each view's pixels and checks that both changed.

Each round, on a per-pixel Phong | Blinn-Phong pair of a ~8k-triangle sphere, one light:

- **h typed**: one key in the h field (Backspace on "30", or "0" after "3"): the lighting again;
- **light azimuth**: an arrow key on the first light's azimuth slider: a light moves;
- **camera drag step**: one pointer move (12 px) of a drag on the first view;
- **k_s slider**: ArrowRight / ArrowLeft on the focused slider — a colour, composed in the page
  from the weights it holds (:mod:`explorer.web.session.tint`),

each half a second after the views settled from the step before (a user moving to another
control).  Then **drags**: 60 pointer moves sent at 60 Hz (one every 16.7 ms; Chromium takes each
in before the next is sent, so on a busy machine they come slower, and the rate reached is
printed), from the release until both views show the camera of the last move, and how many
frames per second the first view showed.

The views are rendered at the size the page shows them (``explorer.web.session.fit``): the window is made
large enough and the "largest view size" menu set to ``--size``.  Above 512² a geometry change is
first shown at 512² (scaled) and rendered again at full size once changes pause: "first paint" and
"full size" are timed separately.  Never run as a test (timings on a shared machine are noisy).
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..web.session.fit import INTERACTIVE_SIDE, MAX_SIDES

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]
#: Issue 28's goals (medians on this machine; p95 for the colour step).
GOAL = ("colour step: median <= 33 ms, p95 <= 50 ms, every step composed; h, light and camera steps: "
        "first paint <= 50 ms at 512², <= 80 ms at 1024², full size <= 150 ms at 1024²; 60 Hz drag: "
        ">= 20 frames/s")
#: The probe the page gets before its own scripts.
PROBE = Path(__file__).with_name("ui_latency.js")
#: ms a measurement waits for both views at full size before it counts the step as not shown.
TIMEOUT_MS = 10_000
#: ms between the views settling and the next step (a user moving to another control): the
#: server's work after a frame (the page's weights, the insight cards 0.3 s later) is done.
PICK_UP = 500
#: What is measured, and how the table names it.
LABELS = {"k_s": "k_s slider (colour)", "h": "h typed (lighting again)", "light": "light azimuth key",
          "camera": "camera drag step", "drag": "drag: release → last camera"}

#: The stages of a change's first paint (the probe's names → the table's), in order.
STAGES = {"page_in": "input → sent", "to_server": "→ server", "server": "server", "to_page": "→ page",
          "page_out": "→ made", "paint": "→ on screen"}

SETTLED_JS = """() => { const s = window.trame && window.trame.state;
  return s && s.get('shown_seq') > 0 && s.get('shown_seq') === s.get('scene_seq') && !s.get('busy')
         && !s.get('refining'); }"""
#: The page has measured its views and the server renders at that size.
LAID_OUT_JS = """() => { const d = document.documentElement.dataset, s = window.trame && window.trame.state;
  return s && d.viewFit && !d.layoutPending && s.get('view_fit_shown') === d.viewFit; }"""
MEASURE_JS = "(args) => window.explorerLatency.measure(...args)"
#: The number of the scene now, as the server last told the page (each change numbers a new one).
SEQ_JS = "() => window.trame.state.get('scene_seq')"


def start_server(extra: Sequence[str] = ()) -> tuple[subprocess.Popen[str], str]:
    """``explorer serve --port 0``; (process, the teacher's URL with its token) once it printed it."""
    proc = subprocess.Popen([sys.executable, "-m", "explorer", "serve", "--host", "127.0.0.1", "--port", "0",
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    found: list[str] = []
    ready = threading.Event()

    def read() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            match = re.fullmatch(r"http://\S+/\?token=\S+", line.strip())    # the first line
            if match and not found:
                found.append(match[0])
                ready.set()

    threading.Thread(target=read, daemon=True).start()
    if not ready.wait(120):
        stop_server(proc)
        raise RuntimeError("explorer serve did not print its address")
    return proc, found[0]


def stop_server(proc: subprocess.Popen[str]) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()


def summary(name: str, ms: Sequence[float | None]) -> str:
    """One table line: median, p95, min, max and n of the times seen (and how many were not)."""
    seen = np.asarray([m for m in ms if m is not None], dtype=float)
    lost = len(ms) - seen.size
    missing = f", {lost} not shown within {TIMEOUT_MS / 1000:g} s" if lost else ""
    if seen.size == 0:
        return f"{name:<54} no measurement{missing}"
    return (f"{name:<54} median {np.median(seen):6.1f} ms   p95 {np.percentile(seen, 95):6.1f} ms   "
            f"min {seen.min():6.1f}   max {seen.max():6.1f}   (n = {seen.size}{missing})")


def stage_line(name: str, stages: Sequence[dict[str, float | None] | None]) -> str:
    """``name: input → sent 1.2 · → server 0.8 · …`` — each stage's median (n/a: never stamped).

    >>> stage_line("k_s", [{"server": 2.0}, {"server": 4.0}, None])
    '  k_s: input → sent n/a · → server n/a · server 3.0 · → page n/a · → made n/a · → on screen n/a'
    """
    parts = []
    for key, label in STAGES.items():
        seen = [s[key] for s in stages if s and s.get(key) is not None]
        parts.append(f"{label} {np.median(seen):.1f}" if seen else f"{label} n/a")
    return f"  {name}: " + " · ".join(parts)


def machine_line(browser_version: str, load_before: str) -> str:
    """The machine, its load average now (after the run) and ``load_before``, the browser, trame."""
    from importlib import metadata

    from .shade import machine

    return (f"{machine()} (before the run {load_before}), Chromium {browser_version}, "
            f"trame {metadata.version('trame')}")


def load_average() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"


Page = Any      # playwright.sync_api.Page (imported only when the benchmark runs)


def measure(page: Page, act: Callable[[], None], event: str, full: int) -> dict[str, Any]:
    """Arm the probe, ``act`` (real input), and time it from the first ``event`` input to both views
    painted with a scene newer than the one shown before: {"first", "full" (ms or None), "sources",
    "widths" (what each view showed first), "changed" (both views' pixels differ from before)}."""
    before = page.evaluate("window.explorerLatency.look()")
    newer = page.evaluate(SEQ_JS) + 1
    page.evaluate("window.explorerLatency.arm()")
    act()
    result = page.evaluate(MEASURE_JS, [event, full, TIMEOUT_MS, newer, False])
    after = page.evaluate("window.explorerLatency.look()")
    result["changed"] = all(a != b for a, b in zip(before, after, strict=True))
    return result


def settle(page: Page, pause: int = 60) -> None:
    """Wait until the views show the current scene at full size, then ``pause`` ms more."""
    page.wait_for_function(SETTLED_JS, timeout=60_000)
    page.wait_for_timeout(pause)


def key_step(page: Page, control: str, key: str, full: int) -> dict[str, Any]:
    """A key press on the focused thumb of slider ``control`` (the slider's own key handling)."""
    page.focus(f"#{control} [role=slider]")
    return measure(page, lambda: page.keyboard.press(key), "keydown", full)


def h_step(page: Page, i: int, full: int) -> dict[str, Any]:
    """One key typed at the end of the h field: Backspace (30 → 3) or "0" (3 → 30)."""
    page.focus("#ctl-h .h-field input")
    page.keyboard.press("End")
    return measure(page, lambda: page.keyboard.press("Backspace" if i % 2 == 0 else "0"), "keydown", full)


def camera_step(page: Page, i: int, full: int) -> dict[str, Any]:
    """One pointer move of 12 px (left or right in turn) of a drag on the first view."""
    box = page.locator("#img-a").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    result = measure(page, lambda: page.mouse.move(x + (12 if i % 2 == 0 else -12), y), "pointermove", full)
    page.mouse.up()
    return result


def round_of_steps(page: Page, i: int, full: int) -> dict[str, dict[str, Any]]:
    """One round: h typed, a light key, a camera step, k_s; each after the pick-up pause."""
    arrow = "ArrowRight" if i % 2 == 0 else "ArrowLeft"
    steps: dict[str, Callable[[], dict[str, Any]]] = {
        "h": lambda: h_step(page, i, full),
        "light": lambda: key_step(page, "ctl-l0_azimuth", arrow, full),
        "camera": lambda: camera_step(page, i, full),
        "k_s": lambda: key_step(page, "ctl-ks", arrow, full)}
    out = {}
    for name, step in steps.items():
        settle(page, PICK_UP)
        out[name] = step()
    return out


def drag(page: Page, d: int, full: int, moves: int = 60) -> dict[str, Any]:
    """A drag of ``moves`` pointer moves at 60 Hz on the first view (right and down, or back);
    from the release to both views painted with the camera of the last move."""
    box = page.locator("#img-a").bounding_box()
    x, y, sign = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2, 1 if d % 2 == 0 else -1
    page.mouse.move(x, y)
    page.mouse.down()
    page.evaluate("window.explorerLatency.arm()")
    t0 = time.perf_counter()
    for i in range(1, moves + 1):
        time.sleep(max(0.0, t0 + i / 60 - time.perf_counter()))
        page.mouse.move(x + sign * 3 * i, y + sign * i)
    page.mouse.up()
    # the last move's scene: its number once the server has handled every move (a round trip)
    page.evaluate("() => window.trame.trigger('scene_link')")
    result = page.evaluate(MEASURE_JS, ["pointerup", full, TIMEOUT_MS, page.evaluate(SEQ_JS), True])
    # Chromium takes each move in before Playwright sends the next: on a busy machine the moves
    # come slower than 60 Hz (a person's mouse does not wait), so the rate reached is measured
    seconds, frames = page.evaluate("""() => { const p = window.explorerLatency;
      const first = p.stamp('pointermove'), up = p.stamp('pointerup');
      return [(up - first) / 1000, p.frames(first, up)]; }""")
    result["moves/s"] = (moves - 1) / seconds
    result["frames/s"] = frames / seconds
    return result


def open_page(browser: Any, url: str, size: int) -> Page:
    """The teacher's page (``url``) with the probe, views of ``size``² settled, h = 30."""
    import explorer as ex
    from explorer.io.scenelink import scene_to_url_param

    scene = ex.Scene(lights=(ex.PointLight(position=(3.0, 3.0, 3.0)),),
                     material=ex.Material(shininess=30.0),
                     view=ex.ViewOptions(shading="pixel", size=(size, size)))
    page = browser.new_page(viewport={"width": 2 * size + 520, "height": size + 500})
    page.add_init_script(path=str(PROBE))
    page.goto(url + "&scene=" + scene_to_url_param(scene))
    page.wait_for_function(LAID_OUT_JS, timeout=120_000)      # (else the page's size comes later)
    page.evaluate("size => window.trame.state.set('view_max', size)", size)
    page.wait_for_function(f"() => window.trame.state.get('view_full') === {size}", timeout=60_000)
    settle(page, 1000)                       # the weights follow the full-size frame
    page.wait_for_selector("#ctl-ks [role=slider]")
    return page


def run(repeat: int, size: int, drags: int, warmup: int = 5) -> dict[str, list[dict[str, Any]]]:
    """Measure; returns {"k_s": [{"first", "full", "sources", "changed"}, …], "h", "light",
    "camera", "drag": […]} and prints the table."""
    from playwright.sync_api import sync_playwright

    results: dict[str, list[dict[str, Any]]] = {name: [] for name in LABELS}
    load_before = load_average()
    proc, url = start_server()
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = open_page(browser, url, size)
            for i in range(warmup + repeat):
                for name, measured in round_of_steps(page, i, size).items():
                    if i >= warmup:
                        results[name].append(measured)
            for d in range(drags):
                results["drag"].append(drag(page, d, size))
                settle(page, 200)
            version = browser.version
            browser.close()
    finally:
        stop_server(proc)
    report(results, size, machine_line(version, load_before))
    return results


def report(results: dict[str, list[dict[str, Any]]], size: int, machine: str) -> None:
    print(f"Lighting Explorer UI latency — {size}² per-pixel views, Phong | Blinn-Phong, sphere "
          "(default resolution), 1 point light")
    print("from the input event's timeStamp (Playwright's keyboard / mouse) to the 2nd animation frame "
          "after both views show new pixels")
    for name, label in LABELS.items():
        first = [m["first"] for m in results[name]]
        if size > INTERACTIVE_SIDE:
            sides = [m["widths"][0] for m in results[name] if m["widths"]]
            side = max(set(sides), key=sides.count) if sides else 0
            label += f", first paint ({side}²)"
        print(summary(label, first))
        if size > INTERACTIVE_SIDE:
            print(summary(f"  … full size {size}²", [m["full"] for m in results[name]]))
    composed = [m["sources"] == ["canvas", "canvas"] for m in results["k_s"]]
    print(f"{'k_s steps composed in the page':<54} {sum(composed)} of {len(composed)} "
          "(the rest came as images)")
    steps = [m for name in ("k_s", "h", "light", "camera") for m in results[name]]
    print(f"{'steps that changed both views pixels':<54} {sum(m['changed'] for m in steps)} of {len(steps)}")
    if results["drag"]:
        rate = np.median([m["moves/s"] for m in results["drag"]])
        shown = np.median([m["frames/s"] for m in results["drag"]])
        print(f"{'drag: pointer moves taken in per second':<54} median {rate:.0f} (sent at 60 Hz)")
        print(f"{'drag: frames shown per second':<54} median {shown:.0f} "
              "(latest wins: moves that arrive while a frame computes replace each other)")
    print("stages of the first paint, medians in ms (input → the page's websocket send → received by "
          "the server → sent by it → arrived in the page → picture made (decoded, composed) → on screen):")
    for name in ("k_s", "h", "light", "camera"):
        print(stage_line(LABELS[name], [m.get("stages") for m in results[name]]))
    print(f"goal: {GOAL}")
    print(f"machine: {machine}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.ui_latency", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, help="changes measured per step (default 40; --quick 8)")
    parser.add_argument("--size", type=int, default=512, help="pixels per side of each view (default 512)")
    parser.add_argument("--drags", type=int, help="60 Hz drags measured (default 5; --quick 2)")
    parser.add_argument("--quick", action="store_true",
                        help="a short run: 2 warm-up rounds, 8 measured, 2 drags")
    args = parser.parse_args(argv)
    repeat = args.repeat if args.repeat is not None else 8 if args.quick else 40
    drags = args.drags if args.drags is not None else 2 if args.quick else 5
    if not 1 <= repeat <= 1000 or args.size not in MAX_SIDES or not 1 <= drags <= 50:
        parser.error(f"--repeat in 1…1000, --size one of {' '.join(map(str, MAX_SIDES))}, --drags in 1…50; "
                     f"got --repeat {repeat} --size {args.size} --drags {drags}")
    t0 = time.perf_counter()
    run(repeat, args.size, drags, warmup=2 if args.quick else 5)
    words = sys.argv[1:] if argv is None else list(argv)
    print(f"command: python -m explorer.benchmarks.ui_latency {shlex.join(words)} "
          f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
