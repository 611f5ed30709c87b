"""The cost table tells the truth on the first click (issue 24, item 4), in headless Chromium.

A fresh server (nothing measured, nothing warmed up but the views), the teacher clicks MEASURE
twice.  The scene makes per-pixel shading clearly the dearest (four lights on 512² pixels, a
coarse sphere), so both measurements must say so, by median and in the card's ranking — the
first click as the second (a cold first click once ranked per-pixel below per-vertex); and the
card shows the machine's load while it measured.
"""

from __future__ import annotations

import re

import pytest
from helpers.browser import settle, table_rows
from helpers.server import start_server

import explorer as ex
from explorer.io.scenelink import scene_to_url_param

pytestmark = [pytest.mark.browser, pytest.mark.slow]     # a server of its own, two measurements

HEAVY = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=24),
                 lights=tuple(ex.PointLight(position=p) for p in
                              [(2.0, 2.0, 4.0), (-2.0, 2.0, 4.0), (2.0, -2.0, 4.0), (0.0, 3.0, 3.0)]),
                 view=ex.ViewOptions(size=(512, 512)))
NAMES = ("flat", "per-vertex", "per-pixel")


def measure(page) -> tuple[list[list[str]], str, str]:
    """Click MEASURE and wait: (the table's rows, the ranking line, the load line) as shown."""
    page.click("#accuracy-run")
    page.wait_for_selector("#accuracy-progress")
    page.wait_for_selector("#accuracy-progress", state="detached", timeout=300_000)
    page.wait_for_selector("#accuracy-ranking")
    _, *rows = table_rows(page, "#accuracy-table")
    return rows, page.inner_text("#accuracy-ranking"), page.inner_text("#accuracy-load")


def ranked_pairs(ranking: str) -> dict[str, set[tuple[str, str]]]:
    """model → {(faster, slower)} for every two modes a "<" of its chain separates."""
    assert ranking.startswith("fastest first — "), ranking
    out = {}
    for part in ranking.removeprefix("fastest first — ").split("; "):
        model, chain = part.split(": ")
        groups = [g.split(" ≈ ") for g in chain.split(" < ")]
        assert sorted(m for g in groups for m in g) == sorted(NAMES), chain
        out[model] = {(a, b) for i, left in enumerate(groups) for right in groups[i + 1:]
                      for a in left for b in right}
    return out


def medians(rows: list[list[str]]) -> dict[tuple[str, str], float]:
    return {(r[1], r[0]): float(r[2].split(" ")[0]) for r in rows}


def test_two_measurements_on_a_fresh_server_rank_the_modes_alike(browser):
    server = start_server()
    context = browser.new_context(viewport={"width": 1500, "height": 1100})
    try:
        page = context.new_page()
        page.goto(server.teacher_url + "&scene=" + scene_to_url_param(HEAVY))
        settle(page, lambda scene: scene == HEAVY)
        first, second = measure(page), measure(page)
        rankings = []
        for rows, ranking, load in (first, second):
            by = medians(rows)
            for model in ("Phong", "Blinn-Phong"):            # per-pixel is the dearest, by median
                assert by[model, "per-pixel"] > max(by[model, "flat"], by[model, "per-vertex"]), rows
            pairs = ranked_pairs(ranking)
            for model in ("Phong", "Blinn-Phong"):            # … and in most rounds
                assert {("flat", "per-pixel"), ("per-vertex", "per-pixel")} <= pairs[model], ranking
            rankings.append(pairs)
            numbers = [float(x) for x in re.findall(r"\d+\.\d+", load)]
            assert load.startswith("machine load while measuring: ") and len(numbers) == 2, load
            assert all(x >= 0 for x in numbers) and re.search(r"\(1-minute average, \d+ cores\)", load)
        # (flat and per-vertex cost about the same here: on a loaded machine the two clicks may order
        # them either way, so only per-pixel's place is compared — both clicks, checked above; a cold
        # first click once ranked per-pixel below per-vertex, 21.2 against 19.0 ms)
        page.screenshot(path="/tmp/test-web-accuracy.png", full_page=True)
    finally:
        context.close()
        server.stop()
