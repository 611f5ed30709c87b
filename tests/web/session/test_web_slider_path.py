"""What one slider step costs the server, without a browser: no share link unless the page shows it,
one plan per model, plots only when their inputs change, and one sequence number end to end."""

from __future__ import annotations

import pytest
from helpers.session import Composing

from explorer.core import scene as scene_module
from explorer.web.session import files


@pytest.fixture
def composing():
    c = Composing()
    c.session.request_render()
    c.settle()
    c.session.composer.held(c.sent[-1]["wid"])
    yield c
    c.session.close()


def count_calls(monkeypatch, module, name):
    calls = []
    real = getattr(module, name)
    monkeypatch.setattr(module, name, lambda *a, **k: calls.append(a) or real(*a, **k))
    return calls


def test_a_slider_step_builds_the_share_link_only_while_the_page_shows_it(composing, monkeypatch):
    c = composing
    links = count_calls(monkeypatch, files, "link_param")
    for kd in (0.31, 0.32):                                       # a colour: composed in the page
        assert "tint" in c.change(kd=kd)
    c.change(h=70.0)                                              # the lighting: a new frame
    c.settle()
    assert links == []
    assert c.session.show_link(["material", "files"]) == {"share_param": files.link_param(c.session.scene)}
    updates = c.change(kd=0.33)
    assert updates["share_param"] == files.link_param(c.session.scene)
    assert c.session.show_link(["material"]) == {} and "share_param" not in c.change(kd=0.34)


def test_a_colour_step_plans_each_model_once(composing, monkeypatch):
    """The tint, the server's own frame, the probe and the cards all read Scene.plan: a new material
    is planned once per model (it was 3–4 times)."""
    c = composing
    plans = count_calls(monkeypatch, scene_module, "plan")         # what Scene.plan computes afresh
    c.change(kd=0.41)
    c.settle()
    assert len(plans) == len(c.session.scene.view.models) == 2


def test_without_the_plan_cache_the_count_above_would_be_larger(composing, monkeypatch):
    """The test above can fail: with Scene.plan computing every time, one step plans more often."""
    c = composing
    monkeypatch.setattr(scene_module, "_plan", scene_module._plan.__wrapped__)
    plans = count_calls(monkeypatch, scene_module, "plan")
    c.change(kd=0.44)
    c.settle()
    assert len(plans) > 2


def test_plots_are_published_when_a_light_changes_and_not_for_a_colour(composing):
    c = composing
    before = len(c.published)
    c.change(kd=0.42)
    c.settle()
    assert not any("l0_att_plot" in u for u in c.published[before:])
    before = len(c.published)
    c.change(l0_c2=0.1)
    c.settle()
    assert any(u.get("l0_att_plot", "").startswith("data:image/svg+xml") for u in c.published[before:])


def test_one_sequence_number_orders_tints_images_and_what_is_shown(composing):
    c = composing
    tint = c.change(kd=0.43)["tint"]
    assert tint["seq"] == c.session.rendering.seq
    c.settle()
    assert [u["shown_seq"] for u in c.published if "shown_seq" in u][-1] == tint["seq"]
    c.change(h=80.0)                                             # new lighting: a newer number
    c.settle()
    shown = [u for u in c.published if "img_seq" in u][-1]
    assert shown["img_seq"] == shown["shown_seq"] == c.session.rendering.seq > tint["seq"]
