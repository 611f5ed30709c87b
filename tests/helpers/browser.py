"""Driving the page in headless Chromium: wait until the views show a scene, read and set trame
state, read what the screen shows.

The ``page`` fixture (tests/conftest.py) opens the shared server's page with :data:`BASE`'s scene
link (``?scene=…``), which sets every control; :func:`settle` waits until the views show exactly
the page's scene (``shown_seq == scene_seq``) before a test looks at pixels.
"""

from __future__ import annotations

import base64
import io
import time

import numpy as np
from PIL import Image

import explorer as ex
from explorer.io.scenelink import scene_from_url_param

BASE = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=48),
                lights=(ex.PointLight(position=(2.0, 2.0, 4.0)),),
                view=ex.ViewOptions(size=(256, 256)))
ALL_PANELS = "['material', 'lights', 'ambient', 'mesh', 'viewer', 'display', 'files']"

SETTLED = """() => {
  const s = window.trame && window.trame.state;
  if (!s) return false;
  const ok = (id, key) => { const i = document.querySelector(id);   // a hidden view has no image
    return i ? i.complete && i.naturalWidth > 0 && i.getAttribute('src') === s.get(key) : !s.get(key); };
  // a teacher's page waits until the server renders at the size this page measured (explorer.js)
  const role = document.documentElement.dataset.role, fit = document.documentElement.dataset.viewFit;
  if (!role || (role === 'teacher' && (!fit || s.get('view_fit_shown') !== fit))
      || document.documentElement.dataset.layoutPending) return false;
  // a colour change composed in the page (explorer.web.session.tint): painted, unless a newer image came
  const tint = s.get('tint'), mine = window.explorerTint && window.explorerTint.last;
  const painted = !tint || tint.seq <= s.get('img_seq') || (mine && mine.seq === tint.seq);
  return s.get('shown_seq') > 0 && s.get('shown_seq') === s.get('scene_seq') && !s.get('busy')
         && !s.get('refining') && painted
         && ok('#img-a', 'img_a') && ok('#img-b', 'img_b');
}"""

FACTS = """() => { const s = window.trame.state, src = id => document.querySelector(id)?.getAttribute('src');
  return {busy: s.get('busy'), error: s.get('error'), same: s.get('shown_seq') === s.get('scene_seq'),
          phong: src('#img-a') === s.get('img_a'), blinn: src('#img-b') === s.get('img_b'),
          models: [s.get('model_a'), s.get('model_b')]}; }"""


def settle(page, until=None, timeout: float = 60.0) -> ex.Scene:
    """Wait until the views show the page's current scene (and, if given, ``until(scene)`` holds)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            page.wait_for_function(SETTLED, timeout=timeout * 1000)
        except Exception as exc:
            facts = page.evaluate(FACTS)
            raise AssertionError(f"the views did not settle: {facts}") from exc
        scene = shown_scene(page)
        if until is None or until(scene):
            return scene
        if time.monotonic() > deadline:
            raise AssertionError(f"the views never showed the expected scene; they show {scene}")
        page.wait_for_timeout(100)


def state(page, key: str):
    return page.evaluate("key => window.trame.state.get(key)", key)


def set_state(page, **values) -> None:
    """Set trame state directly — for a test's setup only (what a user does goes through the widgets)."""
    page.evaluate("values => window.trame.state.update(values)", values)


def slide(page, key: str, *keys: str) -> None:
    """Press ``keys`` on the thumb of slider ``#ctl-{key}`` (what a keyboard user does)."""
    page.locator(f"#ctl-{key} [role=slider]").focus()
    for k in keys:
        page.keyboard.press(k)


def table_rows(page, selector: str) -> list[list[str]]:
    """The text of every cell of the table ``selector``, row by row, as the page shows it."""
    return page.evaluate("sel => Array.from(document.querySelectorAll(sel + ' tr'))"
                         ".map(tr => Array.from(tr.children).map(c => c.innerText.trim()))", selector)


def numbers(text: str) -> list[float]:
    """The numbers in a cell's text: "(0.1, -2, 3e-05)" → [0.1, -2.0, 3e-05]."""
    import re

    return [float(x) for x in re.findall(r"[-−]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text.replace("−", "-"))]


def shown_as(text: str, value, digits: int = 4) -> bool:
    """``text`` shows ``value`` (a number or a vector) rounded to ``digits`` significant digits."""
    got, want = numbers(text), np.atleast_1d(np.asarray(value, dtype=float))
    tol = 0.51 * 10.0 ** (1 - digits)
    return len(got) == len(want) and all(abs(g - w) <= tol * abs(w) + 1e-12
                                         for g, w in zip(got, want, strict=False))


def pixels(page, key: str = "img_a") -> np.ndarray:
    url = state(page, key)
    assert url.startswith("data:image/jpeg;base64,")
    image = Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1])))
    return np.asarray(image.convert("RGB")).astype(int)


def on_screen(page, view: str = "a") -> np.ndarray:
    """What the screen shows of view ``view`` (an element screenshot of its box): the server's
    image, or the page's own composition of a colour change over it (explorer.web.session.tint)."""
    box = page.locator(f"#view-{view} .view-box")
    in_middle(box)
    return np.asarray(Image.open(io.BytesIO(box.screenshot())).convert("RGB")).astype(int)


def drag(page, selector: str, dx: float = 80, dy: float = 20) -> None:
    """Press the mouse in the middle of ``selector`` and move it by (dx, dy) in small steps."""
    box = page.locator(selector).bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + dx, y + dy, steps=8)
    page.mouse.up()


def settle_on_server_scene(page) -> ex.Scene:
    """Settle on the scene the server has now: a trigger's answer comes after every event the page
    sent before it (a drag's last move included), so the views show the end of what was done."""
    target = page.evaluate("window.trame.trigger('scene_link')")
    target = scene_from_url_param(target)
    return settle(page, lambda scene: scene == target)


def shown_scene(page) -> ex.Scene:
    """The scene the views show: the server's last frames, once the page shows them (the page knows
    their sequence number only)."""
    for _ in range(200):
        shown, seq = page.evaluate(SHOWN)
        if shown["seq"] == seq:
            return scene_from_url_param(shown["link"])
        page.wait_for_timeout(50)
    raise AssertionError(f"the page never showed the server's last frames ({shown['seq']}, page {seq})")


#: The server's last frames (number, link) and the number of those the page shows.
SHOWN = """async () => { const shown = await window.trame.trigger('shown_link');
  return [shown, window.trame.state.get('shown_seq')]; }"""


def in_middle(locator) -> None:
    """Scroll the element to the middle of the window: after a click further down (the accuracy
    card) a view's top may sit under the fixed app bar, which a screenshot would then show."""
    locator.evaluate("e => e.scrollIntoView({block: 'center', inline: 'nearest'})")


def assert_screen_shows(page, view: str, frame) -> None:
    """The element screenshot of view ``view`` is ``frame``'s image, one screen pixel per image
    pixel (JPEG's error allowed)."""
    side = frame.rgb.shape[0]
    locator = page.locator(f"#img-{view}")
    in_middle(locator)
    box = locator.bounding_box()
    assert locator.is_visible() and round(box["width"]) == side and round(box["height"]) == side
    shot = np.asarray(Image.open(io.BytesIO(locator.screenshot())).convert("RGB")).astype(int)
    core = frame.to_uint8(display=BASE.view.display).astype(int)
    h, w = core.shape[:2]
    assert shot.shape[0] - h in (0, 1) and shot.shape[1] - w in (0, 1)   # a fractional position
    diff = min((np.abs(shot[dy:dy + h, dx:dx + w] - core) for dy in (0, shot.shape[0] - h)
                for dx in (0, shot.shape[1] - w)), key=lambda d: d.mean())
    assert diff.mean() < 2.0 and np.percentile(diff, 99.9) < 40, (view, diff.mean())


def non_blank(page, selector: str, least: tuple[float, float] = (100, 40)) -> np.ndarray:
    """The element's pixels on the screen, checked to be visible, at least ``least`` (width,
    height) CSS pixels and not one colour."""
    locator = page.locator(selector)
    in_middle(locator)
    box = locator.bounding_box()
    assert locator.is_visible() and box["width"] >= least[0] and box["height"] >= least[1], (selector, box)
    shot = np.asarray(Image.open(io.BytesIO(locator.screenshot())).convert("L")).astype(float)
    assert shot.std() > 10, f"{selector} shows (almost) one colour"
    return shot


# --- the page in a frame of its own (the notebook's iframe) ---------------------------------------

#: Every view shows a complete image that is the page's latest frame (the views' own class).
PAINTED = """() => { const s = window.trame && window.trame.state;
  const imgs = Array.from(document.querySelectorAll('img.view-img'));
  return !!s && document.documentElement.dataset.role === 'teacher' && imgs.length >= 2
    && !s.get('busy') && !s.get('refining') && s.get('shown_seq') === s.get('scene_seq')
    && imgs.every(i => i.complete && i.naturalWidth > 0 && i.getBoundingClientRect().width > 50); }"""


def views(frame) -> list[np.ndarray]:
    """Each view as it is on the screen (an element screenshot), checked to be a real picture."""
    shots = []
    for i in range(frame.locator("img.view-img").count()):
        view = frame.locator("img.view-img").nth(i)
        box = view.bounding_box()
        assert view.is_visible() and box["width"] > 50 and box["height"] > 50, box
        shot = np.asarray(Image.open(io.BytesIO(view.screenshot())).convert("RGB")).astype(float)
        lit = shot.sum(axis=2) > 30
        assert shot.std() > 10 and 0.02 < lit.mean() < 0.98, "a view is blank or one colour"
        shots.append(shot)
    return shots
