"""Colour changes composed in the page, without a browser: the weights the server sends, when it
sends only colours, and what its own frames then publish (explorer.web.session: tint, session)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers.session import Composing

import explorer as ex
from explorer.core.evaluate import term_colors
from explorer.renderer.render import render_models
from explorer.web.session.tint import FLOAT16_MAX, MAX_WEIGHT_PIXELS, Composer, geometry, weights_message

SIZE = (48, 40)
TWO_LIGHTS = (ex.PointLight(position=(2.0, 2.0, 4.0)),
              ex.DirectionalLight(direction=(1.0, -0.5, -1.0), color=(1.0, 0.8, 0.6), intensity=0.7))


def scene(**changes) -> ex.Scene:
    base = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=24), lights=TWO_LIGHTS,
                    view=ex.ViewOptions(size=SIZE))
    return base.with_(**changes) if changes else base


def material(**changes) -> ex.Material:
    return dataclasses.replace(scene().material, **changes)


@pytest.mark.parametrize("shading", ["flat", "vertex", "pixel"])
def test_the_weights_times_the_colours_are_the_frame(shading):
    """Frame.term_weights: Σ_t W_t·C_t is the frame's image (float32 weights), 0 off the surface,
    C the core's term colours — in every shading and for both models."""
    frames = render_models(scene(), shading=shading)
    for model, frame in frames.items():
        w, c = frame.term_weights()
        assert w.dtype == np.float32 and w.shape == (5, SIZE[1], SIZE[0])   # E_a, (E_d, E_s) × 2
        assert np.array_equal(c, term_colors(frame.plan))
        e = np.einsum("thw,tc->hwc", w.astype(np.float64), c)
        assert np.abs(e - frame.rgb).max() < 1e-6 * max(1.0, frame.rgb.max()), model
        assert not w[:, ~frame.mask].any()
        assert (w[0][frame.mask] == 1).all()                                  # the weight of E_a


@pytest.mark.parametrize("change, same", [
    (dict(material=material(kd=0.2)), True), (dict(material=material(ka=0.3)), True),
    (dict(material=material(color=(0.1, 0.9, 0.3))), True),
    (dict(material=material(specular_color=(1.0, 0.5, 0.5))), True),
    (dict(material=material(ks=0.6)), True),
    (dict(lights=(dataclasses.replace(TWO_LIGHTS[0], intensity=2.0), TWO_LIGHTS[1])), True),
    (dict(material=material(shininess=80.0)), False),
    (dict(material=material(ks=0.0)), False),                       # no E_s term any more
    (dict(material=material(fresnel=True)), False),
    (dict(lights=(dataclasses.replace(TWO_LIGHTS[0], position=(2.0, 2.5, 4.0)), TWO_LIGHTS[1])), False),
    (dict(camera=dataclasses.replace(scene().camera, position=(0.0, 1.0, 5.0))), False),
])
def test_geometry_changes_exactly_when_the_weights_do(change, same):
    """A change keeps the views' geometry iff the renderer's weights stay the same numbers."""
    a, b = scene(), scene(**change)
    assert (geometry(a, SIZE) == geometry(b, SIZE)) is same
    fa, fb = render_models(a), render_models(b)
    for model in fa:
        assert np.array_equal(fa[model].term_weights()[0], fb[model].term_weights()[0]) is same
    assert geometry(a, SIZE) != geometry(a, (SIZE[0], SIZE[1] + 1))


@pytest.mark.parametrize("before, after, same", [
    ((1.0, 0.78, 0.34), (0.95, 0.64, 0.54), True),                   # one tint for another: colours
    ((1.0, 1.0, 1.0), (1.0, 0.78, 0.34), False),                     # white → tinted: W(α) per channel
])
def test_with_fresnel_a_tinted_c_s_has_its_own_weights_but_not_the_tints(before, after, same):
    """W(α) per channel adds a term (of colour I·(1 − C_s)) where C_s is tinted: the geometry — the
    weights the page holds — changes when C_s turns from white to a tint, never between tints."""
    a = scene(material=material(fresnel=True, specular_color=before))
    b = scene(material=material(fresnel=True, specular_color=after))
    assert (geometry(a, SIZE) == geometry(b, SIZE)) is same
    fa, fb = render_models(a), render_models(b)
    for model in fa:
        wa, wb = fa[model].term_weights()[0], fb[model].term_weights()[0]
        assert (wa.shape == wb.shape and np.array_equal(wa, wb)) is same
        w, c = fb[model].term_weights()
        assert np.abs(np.einsum("thw,tc->hwc", w.astype(np.float64), c) - fb[model].rgb).max() < 1e-6


def test_the_weights_message_is_binary_and_exact_to_float16():
    frames = render_models(scene())
    message = weights_message(frames, {"phong": "a", "blinn-phong": "b"}, wid=7)
    assert message["wid"] == 7 and (message["width"], message["height"]) == SIZE
    mask = np.unpackbits(np.frombuffer(message["mask"], np.uint8))[:SIZE[0] * SIZE[1]]
    mask = mask.reshape(SIZE[1], SIZE[0]).astype(bool)
    assert np.array_equal(mask, frames["phong"].mask) and 0.2 < mask.mean() < 0.8
    assert len(message["heat"]) == 256 * 3
    for slot, model in (("a", "phong"), ("b", "blinn-phong")):
        view = message["views"][slot]
        assert view["dtype"] == "float16" and isinstance(view["w"], bytes)
        sent = np.frombuffer(view["w"], "<f2").reshape(view["terms"], -1)
        w = frames[model].term_weights()[0][:, mask]
        assert np.allclose(sent, w, rtol=2.0 ** -11, atol=2.0 ** -25)    # subnormals: absolute


def test_weights_beyond_float16_go_as_float32():
    """f_att = 1/(c3·d²) with a tiny c3 is larger than float16 can hold (a constant 1/c1 would be
    a colour, not a weight)."""
    near = ex.PointLight(position=(2.0, 2.0, 4.0), attenuation=(0.0, 0.0, 1e-6))
    frames = render_models(scene(lights=(near,)))
    assert frames["phong"].term_weights()[0].max() > FLOAT16_MAX
    view = weights_message(frames, {"phong": "a", "blinn-phong": "b"}, wid=1)["views"]["a"]
    assert view["dtype"] == "float32"
    sent = np.frombuffer(view["w"], "<f4").reshape(view["terms"], -1)
    assert np.array_equal(sent, frames["phong"].term_weights()[0][:, frames["phong"].mask])


def test_frames_larger_than_1024_squared_send_no_weights():
    """At 2048² (a 4K screen) two views' weights would overflow a page's send queue: images only."""
    sent: list[dict] = []
    composer = Composer(sent.append)
    small = scene(view=ex.ViewOptions(size=(1024, 1024)))
    composer.push(small, render_models(small), {"phong": "a", "blinn-phong": "b"})
    assert len(sent) == 1 and sent[0]["width"] * sent[0]["height"] == MAX_WEIGHT_PIXELS
    large = scene(view=ex.ViewOptions(size=(1025, 1024)))
    composer.push(large, render_models(large), {"phong": "a", "blinn-phong": "b"})
    assert len(sent) == 1 and not composer.can_tint(large, (1025, 1024))


@pytest.fixture
def composing():
    c = Composing(scene())
    c.session.request_render()
    c.settle()
    yield c
    c.session.close()


def test_a_colour_change_sends_colours_only_once_the_page_holds_the_weights(composing):
    c = composing
    assert len(c.sent) == 1                                   # after the first frame, once idle
    assert c.change(kd=0.25).get("tint") is None              # not held yet: images as always
    c.settle()
    c.session.composer.held(c.sent[-1]["wid"] + 1)            # a wid never sent counts for nothing
    assert c.change(kd=0.3).get("tint") is None
    c.settle()
    c.session.composer.held(c.sent[-1]["wid"])
    before = len(c.published)
    tint = c.change(kd=0.35)["tint"]
    assert tint["wid"] == c.sent[-1]["wid"] and tint["display"] == "clamp"
    for slot, model in (("a", "phong"), ("b", "blinn-phong")):
        want = term_colors(c.session.scene.plan(model)).ravel()
        assert np.array_equal(tint["views"][slot], want)
    c.settle()                                                # the server's own frame, later
    later = c.published[before:]
    assert any("time_a" in u for u in later)
    assert not any(k in u for u in later for k in ("img_a", "img_b", "img_diff", "img_seq"))
    assert c.session.frames["phong"].scene.material.kd == 0.35   # the probe and saving see it
    assert len(c.sent) == 1                                   # colours never need new weights


def test_followers_still_get_images_and_a_geometry_change_round_trips(composing):
    c = composing
    c.session.composer.held(c.sent[-1]["wid"])
    c.session.set_followers(1)
    tint = c.change(kd=0.4)["tint"]
    c.settle()
    shown = [u for u in c.published if "img_a" in u][-1]
    assert shown["img_seq"] == tint["seq"]                    # the same change: not newer than the tint
    c.session.set_followers(0)
    updates = c.change(h=90.0)                                # geometry: no tint, a new image
    assert "tint" not in updates
    c.settle()
    shown = [u for u in c.published if "img_a" in u][-1]
    assert shown["img_seq"] > tint["seq"] and shown["img_a"].startswith("data:image/jpeg")
    assert c.sent[-1]["wid"] == tint["wid"] + 1               # the new geometry's weights follow
    assert c.change(kd=0.45).get("tint") is None              # … but the page has not said it holds them


def test_a_page_missing_the_weights_gets_images_again(composing):
    c = composing
    c.session.composer.held(c.sent[-1]["wid"])
    assert "tint" in c.change(ks=0.5)
    c.settle()
    count = len([u for u in c.published if "img_a" in u])
    c.session.weights_missing()
    c.settle()
    assert len([u for u in c.published if "img_a" in u]) == count + 1
    assert c.change(ks=0.55).get("tint") is None
    assert len(c.sent) == 2                                   # and the weights again
