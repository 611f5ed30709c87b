"""The live views' size, without a browser: fitted to the teacher's box, smaller while moving, then
refined; the probe follows the frames' size; the warm-up; the screenshot embeds the size it has."""

from __future__ import annotations

import threading

import pytest

import explorer as ex
from explorer.core.limits import VIEW_SIDE_RANGE
from explorer.web.session import files
from explorer.web.session.fit import (
    INTERACTIVE_SIDE,
    MAX_SIDES,
    check_fit,
    check_max_side,
    fitted_size,
    interactive_size,
)
from explorer.web.session.session import Session
from explorer.web.session.state import StateError


class Recorder:
    """A session whose every published update is kept in order (a page that sees each message)."""

    def __init__(self, scene: ex.Scene | None = None) -> None:
        self.log: list[dict] = []
        self.values: dict = {}
        self.lock = threading.Lock()
        scene = scene or ex.Scene(mesh=ex.MeshSpec("sphere", resolution=24),
                                  lights=(ex.PointLight(position=(2, 2, 4)),),
                                  view=ex.ViewOptions(size=(64, 64)))
        self.session = Session(scene, publish=self.publish)
        self.values.update(self.session.state())

    def publish(self, updates: dict) -> None:
        with self.lock:
            self.log.append(dict(updates))
            self.values.update(updates)

    def frames(self) -> list[tuple[int, bool]]:
        """(view_full side, refining) of each frame published, and the natural sizes seen."""
        return [(u["view_w"], u["refining"]) for u in self.log if "img_a" in u]

    def settle(self) -> dict:
        assert self.session.worker.wait_idle(60)
        return self.values


@pytest.fixture
def rec():
    r = Recorder()
    yield r
    r.session.close()


def test_the_fitted_size_is_square_within_the_core_limits_and_the_menu():
    assert fitted_size((900, 700), 1024) == (700, 700)
    assert fitted_size((5000, 4000), 4096) == (VIEW_SIDE_RANGE[1],) * 2 == (2048, 2048)   # 4K fills
    assert fitted_size((5000, 4000), 1024) == (1024, 1024)
    assert fitted_size((900, 700), 512) == (512, 512)
    assert fitted_size((0, 0), 1024) == (VIEW_SIDE_RANGE[0],) * 2
    assert interactive_size((1024, 1024)) == (INTERACTIVE_SIDE, INTERACTIVE_SIDE)
    assert MAX_SIDES[-1] == VIEW_SIDE_RANGE[1]


@pytest.mark.parametrize("bad", [None, "700x700", [700], [700, 700, 1], [True, 700], [700.5, 700],
                                 [float("nan"), 700], [-1, 700], [10 ** 9, 700], {"w": 700}])
def test_a_bad_fit_is_refused(bad):
    with pytest.raises(StateError, match="view_fit"):
        check_fit(bad)


@pytest.mark.parametrize("bad", [None, 500, "512", True, 4096, 512.5])
def test_a_bad_max_side_is_refused(bad):
    with pytest.raises(StateError, match="largest view size"):
        check_max_side(bad)


def test_frames_follow_the_teachers_box_and_refuse_nonsense(rec):
    rec.session.request_render()
    rec.settle()
    assert rec.values["view_w"] == 64                   # no page measured yet: the scene's size
    assert rec.session.set_fit([300, 280], 1024) == {}            # a new size: frames follow
    assert rec.settle()["view_fit_shown"] == "300x280"
    assert rec.session.set_fit([290, 280], 1024) == {"view_fit_shown": "290x280"}   # the same size
    assert rec.settle()["view_w"] == 280 and rec.values["view_full"] == 280 and not rec.values["refining"]
    updates = rec.session.set_fit([300, "x"], 1024)
    assert "view_fit" in updates["error"] and rec.session.render_size() == (280, 280)
    rec.session.set_fit([300, 280], 256)                  # the menu caps it
    assert rec.settle()["view_w"] == 256


def test_moving_renders_at_most_512_then_refines_to_the_full_size(rec):
    rec.session.set_fit([900, 900], 1024)
    rec.settle()
    assert rec.frames()[-1] == (900, False)
    rec.log.clear()
    rec.values.update(rec.session.on_change({**rec.values, "ks": 0.6}, {"ks"}))
    rec.settle()
    assert rec.frames() == [(512, True), (900, False)]   # interactive, then still
    rec.log.clear()
    rec.session.orbit(10, 0)
    rec.settle()
    assert rec.frames() == [(512, True), (900, False)]
    assert rec.values["shown_seq"] == rec.session.rendering.seq
    assert rec.session.shown_param() == {"seq": rec.session.rendering.seq,
                                         "link": files.link_param(rec.session.scene)}


def test_a_probe_stays_on_its_spot_when_the_frame_size_changes(rec):
    rec.session.set_fit([200, 200], 1024)
    rec.settle()
    probe = rec.session.probe("a", 100, 60)["probe"]
    assert (probe["row"], probe["col"]) == (100, 60)
    rec.session.set_fit([400, 400], 1024)
    values = rec.settle()
    assert (values["probe"]["row"], values["probe"]["col"]) == (201, 121)   # the same spot, 2× the pixels
    assert "error" in rec.session.probe("a", 400, 0)                    # outside the shown frame


def test_the_screenshot_embeds_the_size_of_its_pixels(rec, tmp_path):
    from explorer.export.pngmeta import read_scene

    rec.session.set_fit([120, 120], 1024)
    rec.settle()
    shot = tmp_path / "shot.png"
    shot.write_bytes(files.screenshot_png(rec.session.frames, show_diff=False, show_clipped=False))
    scene = read_scene(shot)
    assert scene.view.size == (120, 120)
    assert scene.with_(view=rec.session.scene.view) == rec.session.scene   # otherwise the page's scene


def test_warm_up_renders_every_shading_without_publishing_frames(rec):
    rec.session.worker.call(rec.session.warm_up).result(timeout=120)
    assert not any("img_a" in u for u in rec.log)
    counters = rec.session.rendering._renderer.counters
    assert counters["shade"] >= 6                       # 3 shadings × 2 models
    rec.session.request_render()
    assert rec.settle()["img_a"].startswith("data:image/jpeg;base64,")


def test_a_refine_of_a_replaced_change_asks_for_nothing(rec):
    """The full size follows a smaller frame only while no newer change came: a late refine of
    change N never replaces change N+1's waiting request (it would show the older scene)."""
    rec.session.set_fit([900, 900], 1024)
    rec.settle()
    hold = threading.Event()
    rec.session.worker.call(hold.wait)                  # the render thread is busy
    rec.session.on_change({**rec.values, "ks": 0.6}, {"ks"})
    replaced = rec.session.rendering.seq
    rec.session.on_change({**rec.values, "ks": 0.2}, {"ks"})
    submitted = rec.session.worker.submitted
    rec.session.rendering.refine(replaced)              # the refine of the older change, late
    assert rec.session.worker.submitted == submitted
    hold.set()
    values = rec.settle()
    assert values["shown_seq"] == values["scene_seq"] == rec.session.rendering.seq
    assert rec.session.rendering.shown_scene()[1].material.ks == pytest.approx(0.2)


def test_requests_from_two_threads_wait_in_the_order_of_their_numbers(rec):
    """The render thread (a refine) and the event loop (a slider) ask at once: the request left
    waiting is always the newest number, so the views end on the newest change."""
    rendering, seen = rec.session.rendering, []
    submit = rendering.worker.submit

    def slow_submit(job, delay=0.0):
        threading.Event().wait(0.0005)                  # widen the window between number and submit
        seen.append(job.seq)
        submit(job, delay)

    rendering.worker.submit = slow_submit
    scene = rec.session.scene

    def ask():
        for _ in range(100):
            rendering.request(scene, rec.session.options, None, size=(64, 64))

    threads = [threading.Thread(target=ask) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert seen == sorted(seen) and len(seen) == 200
    assert rec.settle()["shown_seq"] == rendering.seq
