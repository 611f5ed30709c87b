"""Latency of the web explorer as a user feels it: slider change → both views repainted in Chromium.

    python -m explorer.benchmarks.ui_latency [--repeat N] [--size 512] [--drags N]
    python -m explorer.benchmarks.ui_latency --size 1024     # large views: 512² while moving, then refined

Starts ``explorer serve --port 0`` (a subprocess), opens the page in headless Chromium (Debian's
``/usr/bin/chromium`` through Playwright) on this machine, and measures, in the page's own clock:

- **slider**: a key press on a slider (the slider's own keyboard handling, ArrowRight /
  ArrowLeft in turn) until *both* views are repainted — composed in the page from the weights
  it holds (:mod:`explorer.web.session.tint`), or both ``<img>`` showing a new image, decoded — and
  painted (the next animation frame).  Per-pixel shading, both 512² views, a ~8k-triangle
  sphere, one light.  In turn: the k_s slider (a colour: composed in the page), h typed as 30
  or 60 (the lighting is evaluated again), the first light's azimuth slider (a light moves) and
  one step of a camera drag (a single pointer move on a view).
- **drag**: a 1-second drag on a view at 60 Hz (pointer events every 16.7 ms, orbiting), from the
  release until the views show the camera of the last pointer event (decoded and painted), and
  how many frames the page showed during it.

The views are rendered at the size the page shows them (``explorer.web.session.fit``): the window is made
large enough and the "largest view size" menu set to ``--size``.  Above 512² a change is first
shown at 512² (scaled) and refined to the full size once changes pause; the "→ full size" lines
time that refined frame.

Goals: a colour slider median ≤ 50 ms and p95 ≤ 80 ms; an h step, a light step and a camera
step median ≤ 80 ms; a 60 Hz drag shows ≥ 20 frames per second.  Prints medians, p95, min/max
and the machine.  Never run as a test (timings on a shared machine are noisy); the test suite
checks behaviour, this script measures speed.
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

from ..web.session.fit import INTERACTIVE_SIDE, MAX_SIDES

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]
GOAL = ("colour slider: median <= 50 ms, p95 <= 80 ms; h, light and camera steps: median <= 80 ms; "
        "60 Hz drag: >= 20 frames/s")

# both images decoded; img.decode() rejects when a newer src replaces the one being decoded (a
# newer frame arrived meanwhile, as when frames come quickly): then wait for that one instead
DECODED_JS = """const decoded = async (a, b) => {
    for (let tries = 0; ; tries++) {
      try { await Promise.all([a.decode(), b.decode()]); return; }
      catch (e) { if (tries > 100) throw e; }
    }
  };"""

# one change → [ms until both views are repainted, ms until full size, composed in the page?]:
# [control id, key] is a key press on that slider; [null, null, name, value] sets the page state
# ``name`` (as typing a value); [null, "drag"] is one pointer move of a camera drag on a view
SLIDER_JS = """async ([control, key, name, value]) => {
  """ + DECODED_JS + """
  const a = document.querySelector('#img-a'), b = document.querySelector('#img-b');
  const thumb = control && document.querySelector('#' + control + ' [role=slider]');
  const old = [a.getAttribute('src'), b.getAttribute('src')];
  const changed = () => a.getAttribute('src') !== old[0] && b.getAttribute('src') !== old[1];
  let composed = false;
  const done = new Promise(resolve => {
    const obs = new MutationObserver(() => { if (changed()) { obs.disconnect(); resolve(); } });
    obs.observe(a, {attributes: true}); obs.observe(b, {attributes: true});
    document.addEventListener('explorer-composed', () => { composed = true; obs.disconnect(); resolve(); },
                              {once: true});
  });
  const box = a.getBoundingClientRect();
  const at = (dx) => ({clientX: box.left + box.width / 2 + dx, clientY: box.top + box.height / 2,
                       pointerId: 1, bubbles: true, isPrimary: true, button: 0, buttons: 1});
  if (key === 'drag') a.dispatchEvent(new PointerEvent('pointerdown', at(0)));
  const t0 = performance.now();
  if (thumb) {
    thumb.dispatchEvent(new KeyboardEvent('keydown', {key, code: key, bubbles: true, cancelable: true}));
  } else if (key === 'drag') {
    a.dispatchEvent(new PointerEvent('pointermove', at(value)));
  } else {
    window.trame.state.set(name, value);
  }
  await done;
  if (key === 'drag') a.dispatchEvent(new PointerEvent('pointerup', at(value)));
  if (!composed) await decoded(a, b);
  await new Promise(r => requestAnimationFrame(() => r()));
  const first = performance.now() - t0;
  if (composed) return [first, first, true];
  const full = window.trame.state.get('view_full');
  while (a.naturalWidth !== full || b.naturalWidth !== full || window.trame.state.get('refining')) {
    await new Promise(r => setTimeout(r, 2));
  }
  await decoded(a, b);
  await new Promise(r => requestAnimationFrame(() => r()));
  return [first, performance.now() - t0, false];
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

#: ms between a geometry change settling and the next colour change (moving to another slider).
PICK_UP = 500

SETTLED_JS = """() => { const s = window.trame && window.trame.state;
  return s && s.get('shown_seq') > 0 && s.get('shown_seq') === s.get('scene_seq') && !s.get('busy')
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


#: What is measured, and how the table names it.
LABELS = {"slider": "k_s slider → both views painted", "slider images": "k_s slider, as images (A/B)",
          "h slider": "h typed → both views painted", "light": "light azimuth key → painted",
          "camera": "camera drag step → painted"}
#: The page's A/B switch (static/tint.js): hold no weights, so that colours come as images.
COMPOSE_JS = "on => { window.explorerTint.enabled = on; window.trame.trigger('weights_missing'); }"


def run(repeat: int, size: int, drags: int, warmup: int = 5) -> dict[str, list[float]]:
    """Measure; returns {"slider": [ms…] (k_s), "slider images", "h slider", "light", "camera",
    "drag": [ms…], …} and prints the table."""
    from playwright.sync_api import sync_playwright

    import explorer as ex
    from explorer.io.scenelink import scene_to_url_param

    scene = ex.Scene(lights=(ex.PointLight(position=(3.0, 3.0, 3.0)),),
                     view=ex.ViewOptions(shading="pixel", size=(size, size)))
    proc, url = start_server()
    results: dict[str, list[float]] = {"drag": [], "drag frames": [], "composed": [],
                                       **{n: [] for n in LABELS}, **{n + " full": [] for n in LABELS}}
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
                for name, measured in _steps(page, i):
                    if i >= warmup:
                        first, full, composed = measured
                        results[name].append(first)
                        results[name + " full"].append(full)
                        if name == "slider":
                            results["composed"].append(float(composed))
            for _ in range(drags):
                frames0 = page.evaluate("window.trame.state.get('frame_count')")
                results["drag"].append(page.evaluate(DRAG_JS, 60))
                frames = page.evaluate("window.trame.state.get('frame_count')") - frames0
                results["drag frames"].append(frames)
                page.wait_for_function(SETTLED_JS, timeout=60_000)
                page.wait_for_timeout(200)
            version = browser.version
            browser.close()
    finally:
        stop_server(proc)
    _report(results, size, scene.mesh.name, version)
    return results


def _steps(page: object, i: int) -> list[tuple[str, list[float]]]:
    """One round: h typed, a light key, a camera step, then k_s composed in the page and k_s as
    images (the page's switch off, paired with the composed step before it)."""
    step = "ArrowRight" if i % 2 == 0 else "ArrowLeft"
    back = "ArrowLeft" if i % 2 == 0 else "ArrowRight"
    # h typed: a key step of the log slider can leave the 8-bit image unchanged (no new image).
    # The colours last: a user who moved the light or the camera reaches for the k_s slider
    # more than PICK_UP later, when the page holds the new geometry's weights.
    changes = (("h slider", [None, None, "h", 30.0 if i % 2 == 0 else 60.0]),
               ("light", ["ctl-l0_azimuth", step, None, None]),
               ("camera", [None, "drag", None, 12 if i % 2 == 0 else -12]),
               ("slider", ["ctl-ks", step, None, None]),
               ("slider images", ["ctl-ks", back, None, None]))
    out = []
    for name, change in changes:
        if name == "slider":
            page.wait_for_timeout(PICK_UP)  # type: ignore[attr-defined]
        if name == "slider images":
            page.evaluate(COMPOSE_JS, False)  # type: ignore[attr-defined]
            page.wait_for_function(SETTLED_JS, timeout=60_000)  # type: ignore[attr-defined]
        out.append((name, page.evaluate(SLIDER_JS, change)))  # type: ignore[attr-defined]
        page.wait_for_function(SETTLED_JS, timeout=60_000)  # type: ignore[attr-defined]
        page.wait_for_timeout(60)  # type: ignore[attr-defined]
    page.evaluate(COMPOSE_JS, True)  # type: ignore[attr-defined]
    # the page asks for the weights again: a frame and their message, which the next round's
    # first step must not wait behind
    page.wait_for_function(SETTLED_JS, timeout=60_000)  # type: ignore[attr-defined]
    page.wait_for_timeout(PICK_UP)  # type: ignore[attr-defined]
    return out


def _report(results: dict[str, list[float]], size: int, mesh: str, version: str) -> None:
    print(f"Lighting Explorer UI latency — {size}² per-pixel views, Phong | Blinn-Phong, "
          f"{mesh} (default resolution), 1 point light")
    for name, label in LABELS.items():
        print(summary(label, results[name]))
    share = 100 * float(np.mean(results["composed"])) if results["composed"] else 0.0
    print(f"{'k_s steps composed in the page':<34} {share:.0f} % (the rest came as images)")
    pairs = np.asarray(results["slider"]) / np.asarray(results["slider images"])
    print(f"{'k_s composed / as images, paired':<34} median {np.median(pairs):.2f}×")
    if size > INTERACTIVE_SIDE:
        for name in ("h slider", "light", "camera"):
            print(summary(LABELS[name].replace("painted", "full size"), results[name + " full"]))
    print(summary("60 Hz drag: release → settled", results["drag"]))
    print(f"{'frames shown per 1 s drag (of 60 moves)':<34} median {np.median(results['drag frames']):.0f} "
          "(latest wins: moves that arrive while a frame computes replace each other)")
    print(f"goal: {GOAL}")
    print(f"machine: {machine_line(version)}")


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
