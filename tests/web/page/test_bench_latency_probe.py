"""The latency benchmark's probe (``explorer/benchmarks/ui_latency.js``) times what a person sees:
from a real input event to both views painted with content made after it.

A stand-in page with the explorer's view elements (``img-a``/``cv-a``, ``img-b``/``cv-b``) answers
key presses as the test tells it (draw the canvases, swap the images, only one view, nothing),
after a known delay; Playwright's keyboard gives the input.  No speed is asserted: a measurement
must never be shorter than the delay the page took, and must be missing when the views did not
both change.
"""

from __future__ import annotations

import pytest

from explorer.benchmarks.ui_latency import MEASURE_JS, PROBE

pytestmark = pytest.mark.browser

URL = "http://probe.test/"
#: What the stand-in page does on a key press, after `delay` ms: per view "canvas" (draw it and
#: show it), "img" (a new image, canvas hidden), "hidden-canvas" (draw it but keep it hidden) or
#: "" (nothing); `small` first shows 8 px wide images, then 16 px after `later` ms.
PAGE = """<!doctype html><html><body>
<img id="img-a"><canvas id="cv-a" hidden></canvas><img id="img-b"><canvas id="cv-b" hidden></canvas>
<script>
  window.plan = {a: "", b: "", delay: 0, later: 0};
  let n = 0;
  const picture = (side, value) => { const c = document.createElement("canvas"); c.width = c.height = side;
    const x = c.getContext("2d"); x.fillStyle = `rgb(${value}, 0, 0)`; x.fillRect(0, 0, side, side);
    return c.toDataURL(); };
  const change = (v, side) => {
    const what = plan[v], cv = document.getElementById("cv-" + v), img = document.getElementById("img-" + v);
    n += 1;
    if (what === "canvas" || what === "hidden-canvas") {
      cv.width = cv.height = 16;
      const pixels = new ImageData(16, 16);          // as tint.js paints: putImageData
      for (let i = 0; i < pixels.data.length; i += 4) {
        pixels.data[i + 1] = n * 10 % 256; pixels.data[i + 3] = 255;
      }
      cv.getContext("2d").putImageData(pixels, 0, 0);
      cv.hidden = what === "hidden-canvas";
    } else if (what === "img") {
      cv.hidden = true;
      img.src = picture(side, n * 10 % 256);
    }
  };
  window.changeNow = () => { for (const v of ["a", "b"]) change(v, 16); };
  document.addEventListener("keydown", () => setTimeout(() => {
    for (const v of ["a", "b"]) change(v, plan.later ? 8 : 16);
    if (plan.later) setTimeout(() => { for (const v of ["a", "b"]) change(v, 16); }, plan.later);
  }, plan.delay));
</script></body></html>"""


@pytest.fixture
def page(browser):
    """The stand-in page in the session's Chromium (tests/conftest.py)."""
    context = browser.new_context()
    page = context.new_page()
    page.route(URL, lambda route: route.fulfill(status=200, content_type="text/html", body=PAGE))
    page.add_init_script(path=str(PROBE))
    page.goto(URL)
    page.focus("body")
    yield page
    context.close()


def measure(page, plan: dict, full: int = 16, timeout: int = 1500) -> dict:
    """Set the page's answer, press a key through the input pipeline, measure."""
    page.evaluate("p => Object.assign(window.plan, p)", plan)
    page.evaluate("window.explorerLatency.arm()")
    page.keyboard.press("x")
    return page.evaluate(MEASURE_JS, ["keydown", full, timeout, None, False])


def test_both_canvases_drawn_are_timed_from_the_key_to_their_paint(page):
    result = measure(page, {"a": "canvas", "b": "canvas", "delay": 120})
    assert result["stamp"] is not None
    assert 120 <= result["first"] < 1500
    assert result["sources"] == ["canvas", "canvas"] and result["full"] == result["first"]


def test_new_images_are_timed_once_decoded_and_painted(page):
    result = measure(page, {"a": "img", "b": "img", "delay": 80})
    assert 80 <= result["first"] < 1500 and result["sources"] == ["img", "img"]


def test_one_view_alone_or_a_hidden_canvas_is_not_a_change_of_both(page):
    assert measure(page, {"a": "canvas", "b": "", "delay": 0})["first"] is None
    assert measure(page, {"a": "canvas", "b": "hidden-canvas", "delay": 0})["first"] is None


def test_content_made_before_the_key_does_not_count(page):
    page.evaluate("p => Object.assign(window.plan, p)", {"a": "canvas", "b": "canvas", "delay": 0})
    page.evaluate("window.explorerLatency.arm()")
    page.evaluate("window.changeNow()")             # drawn after arm(), before the key
    page.wait_for_timeout(100)
    page.evaluate("p => Object.assign(window.plan, p)", {"a": "", "b": ""})
    page.keyboard.press("x")
    assert page.evaluate(MEASURE_JS, ["keydown", 16, 1500, None, False])["first"] is None


def test_an_event_made_inside_the_page_is_not_an_input(page):
    page.evaluate("p => Object.assign(window.plan, p)", {"a": "canvas", "b": "canvas", "delay": 0})
    page.evaluate("window.explorerLatency.arm()")
    page.evaluate("document.dispatchEvent(new KeyboardEvent('keydown', {key: 'x'}))")
    result = page.evaluate(MEASURE_JS, ["keydown", 16, 500, None, False])
    assert result["stamp"] is None and result["first"] is None


def test_first_paint_and_full_size_are_timed_apart(page):
    result = measure(page, {"a": "img", "b": "img", "delay": 0, "later": 250})
    assert result["widths"] == [8, 8]
    assert result["full"] - result["first"] >= 200


def test_the_pixel_hash_tells_a_change_from_none(page):
    page.evaluate("p => Object.assign(window.plan, p)", {"a": "canvas", "b": "canvas", "delay": 0})
    page.keyboard.press("x")
    page.wait_for_timeout(100)
    before = page.evaluate("window.explorerLatency.look()")
    assert page.evaluate("window.explorerLatency.look()") == before
    page.keyboard.press("x")
    page.wait_for_timeout(100)
    after = page.evaluate("window.explorerLatency.look()")
    assert after[0] != before[0] and after[1] != before[1]


#: A stand-in for the page's transport: on a key it sends after 80 ms (the page's handling); the
#: routed "server" answers at once with its `served` stamps; the page makes its picture 120 ms
#: after the answer arrives (decoding, composing).
STAGED_PAGE = """<!doctype html><html><body>
<img id="img-a"><canvas id="cv-a" hidden></canvas><img id="img-b"><canvas id="cv-b" hidden></canvas>
<script>
  const store = {};
  window.trame = {state: {get: (k) => store[k]}};
  const ws = new WebSocket("ws://probe.test/ws");
  ws.addEventListener("message", (m) => { store.tint = JSON.parse(m.data); setTimeout(() => {
    for (const v of ["a", "b"]) {
      const cv = document.getElementById("cv-" + v);
      cv.width = cv.height = 16;
      const pixels = new ImageData(16, 16);
      for (let i = 0; i < pixels.data.length; i += 4) { pixels.data[i] = 200; pixels.data[i + 3] = 255; }
      cv.getContext("2d").putImageData(pixels, 0, 0);
      cv.hidden = false;
    } }, 120); });
  document.addEventListener("keydown", () => setTimeout(() => ws.send("change"), 80));
</script></body></html>"""


def test_the_stages_of_a_change_add_up_to_its_first_paint(browser):
    import json
    import time

    context = browser.new_context()
    page = context.new_page()

    def server(ws):
        def answer(message):
            now = time.time() * 1000                # the server's clock: epoch ms
            ws.send(json.dumps({"served": [now, now + 0.0]}))
        ws.on_message(answer)

    try:
        page.route("http://probe.test/", lambda r: r.fulfill(status=200, content_type="text/html",
                                                              body=STAGED_PAGE))
        page.route_web_socket("ws://probe.test/ws", server)
        page.add_init_script(path=str(PROBE))
        page.goto("http://probe.test/")
        page.focus("body")
        page.wait_for_timeout(300)                  # the socket open
        page.evaluate("window.explorerLatency.arm()")
        page.keyboard.press("x")
        result = page.evaluate(MEASURE_JS, ["keydown", 16, 3000, None, False])
    finally:
        context.close()
    stages = result["stages"]
    assert set(stages) == {"page_in", "to_server", "server", "to_page", "page_out", "paint"}
    assert all(v is not None for v in stages.values()), stages
    assert stages["page_in"] >= 80 and stages["page_out"] >= 120, stages    # the page's own delays
    assert stages["server"] == 0.0                  # served[1] − served[0]
    assert -5 < stages["to_server"] < 1000 and -5 < stages["to_page"] < 1000, stages   # one clock
    assert stages["paint"] > 0
    assert sum(stages.values()) == pytest.approx(result["first"], abs=0.01)
