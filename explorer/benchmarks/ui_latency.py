"""Latency of the web explorer as a user feels it: slider change → both views repainted in Chromium.

    python -m explorer.benchmarks.ui_latency [--repeat N] [--size 512] [--drags N]
    python -m explorer.benchmarks.ui_latency --size 1024     # large views: 512² while moving, then refined

Starts ``explorer serve --port 0`` (a subprocess), opens the page in headless Chromium (Debian's
``/usr/bin/chromium`` through Playwright) on this machine, and measures, in the page's own clock:

- **slider**: a key press on a slider (the slider's own keyboard handling, ArrowRight /
  ArrowLeft in turn) until *both* views' ``<img>`` show a new image, decoded and painted (the
  next animation frame).  Per-pixel shading, both 512² views, a ~8k-triangle sphere, one light.
  In turn: the k_s slider (a colour: the renderer re-uses the terms' weights and re-colours)
  and h typed as 30 or 60 (the lighting is evaluated again).
- **drag**: a 1-second drag on a view at 60 Hz (pointer events every 16.7 ms, orbiting), from the
  release until the views show the camera of the last pointer event (decoded and painted).

The views are rendered at the size the page shows them (``explorer.web.fit``): the window is made
large enough and the "largest view size" menu set to ``--size``.  Above 512² a change is first
shown at 512² (scaled) and refined to the full size once changes pause; the "→ full size" lines
time that refined frame.

Goal (issue 4): slider median ≤ 80 ms and p95 ≤ 150 ms; a 60 Hz drag settles ≤ 200 ms after
release.  Prints medians, p95, min/max and the machine.  Never run as a test (timings on a shared
machine are noisy); the test suite checks behaviour, this script measures speed.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence

import numpy as np

from ..web.fit import INTERACTIVE_SIDE, MAX_SIDES

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]
GOAL = "slider: median <= 80 ms, p95 <= 150 ms; 60 Hz drag settles <= 200 ms after release"

# both images decoded; img.decode() rejects when a newer src replaces the one being decoded (a
# newer frame arrived meanwhile, as when frames come quickly): then wait for that one instead
DECODED_JS = """const decoded = async (a, b) => {
    for (let tries = 0; ; tries++) {
      try { await Promise.all([a.decode(), b.decode()]); return; }
      catch (e) { if (tries > 100) throw e; }
    }
  };"""

# one change → ms until both views show a new, decoded, painted image: [control id, key] is a key
# press on that slider; [null, null, name, value] sets the page state ``name`` (as typing a value)
SLIDER_JS = """async ([control, key, name, value]) => {
  """ + DECODED_JS + """
  const a = document.querySelector('#img-a'), b = document.querySelector('#img-b');
  const thumb = control && document.querySelector('#' + control + ' [role=slider]');
  const old = [a.getAttribute('src'), b.getAttribute('src')];
  const changed = () => a.getAttribute('src') !== old[0] && b.getAttribute('src') !== old[1];
  const t0 = performance.now();
  const done = new Promise(resolve => {
    const obs = new MutationObserver(() => { if (changed()) { obs.disconnect(); resolve(); } });
    obs.observe(a, {attributes: true}); obs.observe(b, {attributes: true});
  });
  if (thumb) {
    thumb.dispatchEvent(new KeyboardEvent('keydown', {key, code: key, bubbles: true, cancelable: true}));
  } else {
    window.trame.state.set(name, value);
  }
  await done;
  await decoded(a, b);
  await new Promise(r => requestAnimationFrame(() => r()));
  const first = performance.now() - t0;
  const full = window.trame.state.get('view_full');
  while (a.naturalWidth !== full || b.naturalWidth !== full || window.trame.state.get('refining')) {
    await new Promise(r => setTimeout(r, 2));
  }
  await decoded(a, b);
  await new Promise(r => requestAnimationFrame(() => r()));
  return [first, performance.now() - t0];
}"""

# a 60 Hz drag of `moves` pointer events; → ms from release until the last camera is painted
DRAG_JS = """async (moves) => {
  """ + DECODED_JS + """
  const a = document.querySelector('#img-a'), b = document.querySelector('#img-b');
  const s = window.trame.state, box = a.getBoundingClientRect();
  const at = (i) => ({clientX: box.left + box.width / 2 + 3 * i, clientY: box.top + box.height / 2 + i,
                      pointerId: 1, bubbles: true, isPrimary: true, button: 0, buttons: 1});
  a.dispatchEvent(new PointerEvent('pointerdown', at(0)));
  for (let i = 1; i <= moves; i++) {
    await new Promise(r => setTimeout(r, 1000 / 60));
    a.dispatchEvent(new PointerEvent('pointermove', at(i)));
  }
  a.dispatchEvent(new PointerEvent('pointerup', at(moves)));
  const released = performance.now();
  // the camera of the last pointer event: ask until the answer no longer changes (page events
  // sent just before may reach the server after the question); time the first paint of it
  let target = await window.trame.trigger('scene_link');
  for (let k = 1; ; k++) {
    if (s.get('shown_param') === target && a.getAttribute('src') === s.get('img_a')
        && b.getAttribute('src') === s.get('img_b')) {
      await decoded(a, b);
      await new Promise(r => requestAnimationFrame(() => r()));
      const painted = performance.now();
      const again = await window.trame.trigger('scene_link');
      if (again === target) return painted - released;
      target = again;
    } else {
      await new Promise(r => setTimeout(r, 2));
      if (k % 20 === 0) target = await window.trame.trigger('scene_link');
    }
  }
}"""

SETTLED_JS = """() => { const s = window.trame && window.trame.state;
  return s && s.get('shown_param') && s.get('shown_param') === s.get('share_param') && !s.get('busy')
         && !s.get('refining'); }"""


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


def summary(name: str, ms: Sequence[float]) -> str:
    a = np.asarray(ms)
    return (f"{name:<34} median {np.median(a):6.1f} ms   p95 {np.percentile(a, 95):6.1f} ms   "
            f"min {a.min():6.1f}   max {a.max():6.1f}   (n = {a.size})")


def machine_line(browser_version: str) -> str:
    from importlib import metadata

    from .shade import machine

    return f"{machine()}, Chromium {browser_version}, trame {metadata.version('trame')}"


def run(repeat: int, size: int, drags: int, warmup: int = 5) -> dict[str, list[float]]:
    """Measure; returns {"slider": [ms…] (k_s), "h slider": [ms…], "drag": [ms…]} and prints the table."""
    from playwright.sync_api import sync_playwright

    import explorer as ex
    from explorer.io.scenelink import scene_to_url_param

    scene = ex.Scene(lights=(ex.PointLight(position=(3.0, 3.0, 3.0)),),
                     view=ex.ViewOptions(shading="pixel", size=(size, size)))
    proc, url = start_server()
    results: dict[str, list[float]] = {"slider": [], "h slider": [], "drag": [], "slider full": [],
                                       "h slider full": []}
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 2 * size + 520, "height": size + 500})
            page.goto(url + "&scene=" + scene_to_url_param(scene))
            page.wait_for_function(SETTLED_JS, timeout=120_000)
            page.evaluate("size => window.trame.state.set('view_max', size)", size)
            page.wait_for_function(f"() => window.trame.state.get('view_full') === {size}", timeout=60_000)
            page.wait_for_function(SETTLED_JS, timeout=120_000)
            page.wait_for_selector("#ctl-ks [role=slider]")
            for i in range(warmup + repeat):
                # k_s by its slider's keyboard step; h typed (a key step of the log slider can
                # leave the 8-bit image unchanged, and then there is no new image to wait for)
                changes = (("slider", ["ctl-ks", "ArrowRight" if i % 2 == 0 else "ArrowLeft", None, None]),
                           ("h slider", [None, None, "h", 30.0 if i % 2 == 0 else 60.0]))
                for name, change in changes:
                    first, full = page.evaluate(SLIDER_JS, change)
                    if i >= warmup:
                        results[name].append(first)
                        results[name + " full"].append(full)
                    page.wait_for_function(SETTLED_JS, timeout=60_000)
                    page.wait_for_timeout(60)
            frames0 = page.evaluate("window.trame.state.get('frame_count')")
            for _ in range(drags):
                results["drag"].append(page.evaluate(DRAG_JS, 60))
                page.wait_for_function(SETTLED_JS, timeout=60_000)
                page.wait_for_timeout(200)
            frames = page.evaluate("window.trame.state.get('frame_count')") - frames0
            version = browser.version
            browser.close()
    finally:
        stop_server(proc)
    print(f"Lighting Explorer UI latency — {size}² per-pixel views, Phong | Blinn-Phong, "
          f"{scene.mesh.name} (default resolution), 1 point light")
    print(summary("k_s slider → both views painted", results["slider"]))
    print(summary("h typed → both views painted", results["h slider"]))
    if size > INTERACTIVE_SIDE:
        print(summary("k_s slider → full size painted", results["slider full"]))
        print(summary("h typed → full size painted", results["h slider full"]))
    print(summary("60 Hz drag: release → settled", results["drag"]))
    print(f"{'frames shown per 1 s drag (of 60 moves)':<34} {frames / max(drags, 1):.1f} "
          "(latest wins: moves that arrive while a frame computes replace each other)")
    print(f"goal: {GOAL}")
    print(f"machine: {machine_line(version)}")
    return results


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.ui_latency", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=40,
                        help="changes measured per slider (default 40)")
    parser.add_argument("--size", type=int, default=512, help="pixels per side of each view (default 512)")
    parser.add_argument("--drags", type=int, default=5, help="60 Hz drags measured (default 5)")
    args = parser.parse_args(argv)
    if not 1 <= args.repeat <= 1000 or args.size not in MAX_SIDES or not 1 <= args.drags <= 50:
        parser.error(f"--repeat in 1…1000, --size one of {' '.join(map(str, MAX_SIDES))}, --drags in 1…50")
    t0 = time.perf_counter()
    run(args.repeat, args.size, args.drags)
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
