"""A share link opened by a page that follows the teacher: never another scene silently.

The follower's views keep showing the teacher's scene; a dialog shows the link's own scene, drawn
once by the server for that page alone (explorer/web/session/preview.py, static/preview.js), or
says plainly why it cannot — and the previews are rationed, since the render thread is the
teacher's.
"""

from __future__ import annotations

import base64
import io

import numpy as np
import pytest
from helpers.browser import BASE, shown_scene
from helpers.server import start_server
from PIL import Image

import explorer as ex
from explorer.io.scenelink import scene_to_url_param
from explorer.web.session.preview import BUSY, PREVIEW_SIDE

pytestmark = pytest.mark.browser

LINKED = ex.Scene(mesh=ex.MeshSpec("torus", resolution=40),
                  lights=(ex.PointLight(position=(-3.0, 2.0, 4.0)),),
                  material=ex.Material(ks=0.9, shininess=80.0), view=ex.ViewOptions(size=(256, 256)))

DIALOG = """() => { const d = document.getElementById('link-preview'); if (!d) return null;
  const r = d.getBoundingClientRect();
  return {open: d.open, box: [r.left, r.top, r.right, r.bottom], vw: innerWidth, vh: innerHeight,
          title: d.querySelector('h2').innerText, text: d.innerText, focused: document.activeElement.id,
          images: Array.from(d.querySelectorAll('img')).map(i => { const b = i.getBoundingClientRect();
            return {src: i.src, alt: i.alt, w: b.width, h: b.height, loaded: i.complete && i.naturalWidth,
                    inside: b.top >= 0 && b.bottom <= innerHeight && b.left >= 0 && b.right <= innerWidth};
          })}; }"""


def decode(src: str) -> np.ndarray:
    assert src.startswith("data:image/jpeg;base64,")
    image = Image.open(io.BytesIO(base64.b64decode(src.split(",", 1)[1])))
    return np.asarray(image.convert("RGB")).astype(int)


def follower_opens(browser, url: str, size=(1366, 768)):
    context = browser.new_context(viewport={"width": size[0], "height": size[1]})
    follower = context.new_page()
    follower.goto(url)
    follower.wait_for_selector("#link-preview", timeout=90_000)
    follower.wait_for_function("() => Array.from(document.querySelectorAll('#link-preview img'))"
                               ".every(i => i.complete && i.naturalWidth > 0)")
    return context, follower


@pytest.mark.parametrize("size", [(1366, 768), (1920, 1080), (1280, 720)])
def test_a_follower_sees_the_links_scene_in_a_preview_and_keeps_the_teachers(page, browser, explorer_server,
                                                                            size):
    from explorer.renderer.render import render_models

    assert page.locator("#link-preview").count() == 0          # the teacher's page opened its link itself
    context, follower = follower_opens(browser, explorer_server.url + "?scene=" + scene_to_url_param(LINKED),
                                       size)
    try:
        facts = follower.evaluate(DIALOG)
        assert facts["open"] and facts["title"] == "This link's scene (a preview)"
        assert "follows the teacher's explorer" in facts["text"] and "explorer serve" in facts["text"]
        left, top, right, bottom = facts["box"]
        assert left >= 0 and top >= 0 and right <= facts["vw"] and bottom <= facts["vh"], facts["box"]
        assert facts["focused"] == "link-preview-close"
        small = LINKED.with_(view=ex.ViewOptions(size=(PREVIEW_SIDE, PREVIEW_SIDE)))
        core = render_models(small, window_size=(PREVIEW_SIDE, PREVIEW_SIDE))
        teachers = render_models(BASE.with_(view=small.view), window_size=(PREVIEW_SIDE, PREVIEW_SIDE))
        assert [i["alt"] for i in facts["images"]] == ["Phong view of the link's scene",
                                                       "Blinn-Phong view of the link's scene"]
        for image, model in zip(facts["images"], ("phong", "blinn-phong"), strict=True):
            assert image["loaded"] and image["inside"] and min(image["w"], image["h"]) >= 250, image
            shown = decode(image["src"])
            linked = core[model].to_uint8(display=LINKED.view.display).astype(int)
            theirs = teachers[model].to_uint8(display=BASE.view.display).astype(int)
            assert np.abs(shown - linked).mean() < 2.5             # the link's scene
            assert np.abs(shown - theirs).mean() > 10              # not the teacher's
        shot = np.asarray(Image.open(io.BytesIO(follower.locator("#link-preview img").first.screenshot())))
        assert shot.std() > 20                                     # drawn on the screen, not blank
        assert shown_scene(follower) == BASE                       # its views: still the teacher's scene
        follower.keyboard.press("Enter")                           # the focused Close
        follower.wait_for_selector("#link-preview", state="detached")
        assert shown_scene(page) == BASE                           # the teacher's views never changed
    finally:
        context.close()


def test_a_damaged_link_says_why_it_is_not_shown(page, browser, explorer_server):
    context, follower = follower_opens(browser, explorer_server.url + "?scene=garbage")
    try:
        facts = follower.evaluate(DIALOG)
        assert facts["title"] == "This link's scene is not shown" and facts["images"] == []
        assert "The scene link cannot be read" in facts["text"] and "damaged" in facts["text"]
        follower.keyboard.press("Escape")
        follower.wait_for_selector("#link-preview", state="detached")
    finally:
        context.close()


ASK = """async ([search, n]) => { const answers = [];
  for (let i = 0; i < n; i++) {
    const a = await window.trame.trigger('preview_link', [search]);
    answers.push(a.views ? 'drawn' : a.error);
  }
  return answers; }"""
#: Ask without waiting (the answer kept in the page), so that two pages ask at the same moment.
START = "search => { window.__asked = window.trame.trigger('preview_link', [search]); }"
ANSWER = "async () => { const a = await window.__asked; return a.views ? 'drawn' : a.error; }"


@pytest.mark.slow
def test_previews_are_rationed_one_at_a_time_and_a_few_a_minute(browser):
    server = start_server()
    context = browser.new_context()
    try:
        followers = [context.new_page() for _ in range(2)]
        for follower in followers:
            follower.goto(server.url)                              # no link: the page asks nothing itself
            follower.wait_for_function("() => window.trame && window.trame.state"
                                       " && window.trame.state.get('frame_count') !== undefined",
                                       timeout=90_000)
        # a scene the server has not drawn yet, large enough that its first drawing (the mesh made,
        # rasterized) outlasts the moment between the two pages' requests
        heavy = LINKED.with_(mesh=ex.MeshSpec("sphere", resolution=400),
                             lights=tuple(ex.PointLight(position=(x, 2.0, 4.0)) for x in (-3, -1, 1, 3)))
        search = "?scene=" + scene_to_url_param(heavy)
        for follower in followers:
            follower.evaluate(START, search)
        together = [follower.evaluate(ANSWER) for follower in followers]
        assert sorted(together) == [BUSY, "drawn"]                # one drawing at a time
        one_by_one = followers[0].evaluate(ASK, [search, 8])
        assert one_by_one[:3] == ["drawn"] * 3                    # the rest of the burst
        assert BUSY in one_by_one                                 # then a few a minute
        assert followers[0].locator("#link-preview").count() == 0
    finally:
        context.close()
        server.stop()
