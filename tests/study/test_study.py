"""The cost-of-accuracy study: ``explorer bench --quick`` end to end, its report, and the live panel.

No test here asserts a wall-clock time: only that times were measured (finite, positive, min ≤
median ≤ max) and that the accuracy ordering the lecture predicts holds.
"""

from __future__ import annotations

import csv
import io
import math
import os
import subprocess
import sys
import types

import pytest

import explorer as ex
from explorer.study.progress import ProgressBar
from explorer.study.report import COLUMNS, crossover, markdown, write_csv
from explorer.study.timing import Timing

EXPECTED_FILES = ("report.md", "results.csv", "frontier.png", "models.png", "savings.png",
                  "growth.png", "vtk.png")
NUMBER_COLUMNS = [c for c in COLUMNS if c not in ("section", "surface", "variant", "shading", "model", "vs")]


# --- explorer bench --quick, run once as a real command ------------------------------------------

@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "out"
    proc = subprocess.run([sys.executable, "-m", "explorer", "bench", "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with open(out / "results.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return types.SimpleNamespace(out=out, proc=proc, rows=rows,
                                 report=(out / "report.md").read_text(encoding="utf-8"))


def test_bench_writes_report_csv_and_plots(bench):
    from PIL import Image

    for name in EXPECTED_FILES:
        path = bench.out / name
        assert path.is_file() and path.stat().st_size > 0, name
    for name in EXPECTED_FILES[2:]:
        with Image.open(bench.out / name) as im:
            assert im.format == "PNG" and im.width >= 300 and im.height >= 200, name
    for name in EXPECTED_FILES[2:]:
        assert f"]({name})" in bench.report, f"report.md does not show {name}"
    # stdout lists the files written; stderr shows the progress bar reaching its end
    assert str(bench.out / "report.md") in bench.proc.stdout
    assert "[" + "#" * 30 + "]" in bench.proc.stderr


def test_bench_report_states_machine_versions_and_command(bench):
    import numpy
    import pyvista
    import vtk

    text = bench.report
    assert "`explorer bench --quick --out " in text
    for lib, version in (("numpy", numpy.__version__), ("vtk", vtk.__version__),
                         ("pyvista", pyvista.__version__)):
        assert f"{lib} {version}" in text
    assert f"python {sys.version.split()[0]}" in text
    assert "cores" in text and "Machine:" in text


def test_bench_numbers_are_finite_and_every_section_measured(bench):
    sections = {r["section"] for r in bench.rows}
    assert sections == {"frontier", "models", "savings", "growth", "vtk"}
    for r in bench.rows:
        for c in NUMBER_COLUMNS:
            if r[c] != "":
                assert math.isfinite(float(r[c])), (r["section"], c, r[c])
        lo, med, hi = (float(r[k]) for k in ("frame_ms_min", "frame_ms", "frame_ms_max"))
        assert 0 < lo <= med <= hi, r
    frontier = [r for r in bench.rows if r["section"] == "frontier"]
    assert {r["surface"] for r in frontier} == {"sphere", "torus"}
    assert all(r["err_mean"] != "" and r["reshade_ms"] != "" for r in frontier)


def test_bench_frontier_per_pixel_beats_per_vertex_at_equal_resolution(bench):
    frontier = [r for r in bench.rows if r["section"] == "frontier"]
    keys = {(r["surface"], r["resolution"]) for r in frontier}
    assert len(keys) >= 6
    for surface, res in keys:
        rows = [r for r in frontier if (r["surface"], r["resolution"]) == (surface, res)]
        err = {r["shading"]: float(r["err_mean"]) for r in rows}
        assert err["pixel"] < err["vertex"], (surface, res, err)
        if int(rows[0]["triangles"]) >= 100:
            assert err["pixel"] < err["flat"], (surface, res, err)
        else:
            # a 42-triangle torus: the camera sees front faces whose interpolated normals face away
            # (their side is the triangle's, so they are not flipped): per-pixel ties with flat
            assert err["pixel"] < 1.05 * err["flat"], (surface, res, err)


def test_bench_errors_fall_as_the_mesh_gets_finer(bench):
    for surface in ("sphere", "torus"):
        rows = sorted((r for r in bench.rows if r["section"] == "frontier" and r["surface"] == surface
                       and r["shading"] == "pixel"), key=lambda r: int(r["triangles"]))
        errors = [float(r["err_mean"]) for r in rows]
        assert errors[-1] < errors[0] / 4, (surface, errors)


def test_bench_vtk_baseline_agrees_with_our_per_pixel_phong(bench):
    vtk_rows = [r for r in bench.rows if r["section"] == "vtk" and r["variant"].startswith("VTK")]
    assert vtk_rows
    for r in vtk_rows:   # VTK's per-fragment Phong is the same model: a few levels at most
        assert float(r["err_mean"]) < 2.0 and float(r["err_p99"]) <= 4.0, r


def test_bench_savings_rows_match_what_the_plan_skips(bench):
    variants = [r["variant"] for r in bench.rows if r["section"] == "savings"]
    assert variants[0] == "full computation"
    assert {"k_s = 0", "attenuation (1, 0, 0)", "light 2 at zero intensity"} <= set(variants)


def test_bench_refuses_an_out_path_that_is_a_file(tmp_path):
    from explorer.cli import main

    f = tmp_path / "taken"
    f.write_text("x")
    assert main(["bench", "--quick", "--out", str(f)]) == 2


def test_bench_ratios_are_paired_against_the_named_base(bench):
    for r in bench.rows:
        if r["section"] == "frontier" and r["shading"] == "pixel":
            assert r["vs"] == "pixel" and float(r["frame_ratio"]) == 1.0
        if r["section"] == "savings" and r["variant"] == "full computation":
            assert float(r["shade_ratio"]) == 1.0 and float(r["reshade_ratio"]) == 1.0
    models = [r for r in bench.rows if r["section"] == "models"]
    assert {r["vs"] for r in models} == {"phong"}
    assert all(float(r["shade_ratio"]) == 1.0 for r in models if r["model"] == "phong")


# --- how frames are timed ------------------------------------------------------------------------

def test_a_timed_frame_must_rasterize_and_a_reshade_must_not(monkeypatch):
    """The honesty checks of the timing: a 'frame after a camera move' that hit the renderer's
    cache, or a 're-shade' that rasterized, would time the wrong thing — both raise."""
    from explorer.renderer.render import Renderer
    from explorer.study import timing

    renderer = Renderer()
    try:
        scene = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=8), lights=[ex.PointLight()])
        wall, shade = timing.frame_sample(renderer, scene, "pixel", "phong", (48, 48))
        assert wall >= shade > 0
        monkeypatch.setattr(timing, "next_orbit_step", lambda: 5)     # the same camera twice
        timing.frame_sample(renderer, scene, "pixel", "phong", (48, 48))
        with pytest.raises(RuntimeError, match="cached"):
            timing.frame_sample(renderer, scene, "pixel", "phong", (48, 48))
        renderer.render(scene, shading="pixel", model="phong", window_size=(48, 48))
        assert timing.reshade_sample(renderer, scene, "pixel", "phong", (48, 48), 0) > 0
        moved = scene.with_(camera=scene.camera.orbit(30.0, 0.0))
        with pytest.raises(RuntimeError, match="rasterized"):
            timing.reshade_sample(renderer, moved, "pixel", "phong", (48, 48), 0)
    finally:
        renderer.close()


def test_paired_ratio_survives_a_slow_round():
    from explorer.study.timing import paired_ratio

    base = [10.0, 10.0, 50.0, 10.0, 10.0]     # round 3: the machine was busy for both
    case = [5.0, 5.0, 25.0, 5.0, 5.0]
    assert paired_ratio(case, base) == 0.5
    with pytest.raises(ValueError):
        paired_ratio([1.0], [1.0, 2.0])


def test_orbit_keeps_distance_and_turns_about_view_up():
    import numpy as np

    cam = ex.Camera(position=(0, 0, 4), focal_point=(0, 0, 0), view_up=(0, 1, 0))
    turned = cam.orbit(90.0, 0.0)                       # what the study's timed frames use
    assert np.allclose(turned.position, (4, 0, 0), atol=1e-12)
    assert turned.focal_point == cam.focal_point and np.allclose(turned.view_up, cam.view_up, atol=1e-15)


# --- the report writer, on records made up here ------------------------------------------------

def _row(**kw):
    t = Timing.of([0.010, 0.012, 0.020])
    return {"section": "frontier", "surface": "sphere", "shading": "pixel", "model": "phong",
            "resolution": 8, "triangles": 100, "vertices": 60, "width": 64, "height": 64,
            "covered_pixels": 900, "shaded_points": 900, "repeats": 3, **t.as_columns("frame"),
            **t.as_columns("shade"), **t.as_columns("reshade"), "err_mean": 1.0, "err_p99": 2.0,
            "err_max": 3.0, **kw}


def test_timing_is_median_min_max_and_refuses_nothing():
    t = Timing.of([0.3, 0.1, 0.2, 0.4])
    assert (t.median, t.min, t.max, t.n) == (0.25, 0.1, 0.4, 4)
    assert t.as_columns("x") == {"x_ms": 250.0, "x_ms_min": 100.0, "x_ms_max": 400.0}
    with pytest.raises(ValueError, match="at least one"):
        Timing.of([])


def test_csv_refuses_unknown_columns(tmp_path):
    with pytest.raises(ValueError, match="colour"):
        write_csv([_row(colour="red")], str(tmp_path / "x.csv"))
    path = write_csv([_row()], str(tmp_path / "ok.csv"))
    with open(path, newline="", encoding="utf-8") as f:
        (row,) = list(csv.DictReader(f))
    assert row["frame_ms"] == "12.0" and row["variant"] == ""


def test_crossover_found_where_per_vertex_overtakes_per_pixel():
    rows = [_row(shading=s, triangles=t, frame_ms=ms) for s, t, ms in
            [("vertex", 100, 1.0), ("pixel", 100, 8.0), ("vertex", 1000, 4.0), ("pixel", 1000, 8.0),
             ("vertex", 10000, 16.0), ("pixel", 10000, 8.0)]]
    x = crossover(rows)
    assert 1000 < x < 10000
    never = [r for r in rows if r["triangles"] < 10000]
    assert crossover(never) is None


def test_markdown_has_every_section_and_the_key_table():
    recs = [_row(shading=s, err_mean=e) for s, e in (("flat", 9.0), ("vertex", 3.0), ("pixel", 1.0))]
    meta = {"command": "explorer bench --out x", "date": "2026-01-01", "cpu": "Test CPU", "cores": 2,
            "versions": {"python": "3.11", "numpy": "2.4"}, "width": 64, "height": 64, "repeats": 3}
    text = markdown(types.SimpleNamespace(records=recs, meta=meta), files=["frontier.png"])
    assert "`explorer bench --out x`" in text and "Test CPU, 2 cores" in text
    assert "![1. The accuracy–time frontier](frontier.png)" in text
    assert "![" not in text.split("## 2.")[1]        # no plot file → no broken image link
    key = text.split("## Key table")[1].split("##")[0]
    assert "| sphere | 100 | 9 / 2 lv · 12.0 ms | 3 / 2 lv · 12.0 ms | 1 / 2 lv · 12.0 ms |" in key
    for n in range(1, 6):
        assert f"## {n}. " in text


def test_progress_bar_counts_to_the_end():
    out = io.StringIO()
    bar = ProgressBar(3, stream=out, width=6)
    for label in ("a", "b", "c"):
        bar.advance(label)
    bar.close()
    last = out.getvalue().splitlines()[-1]
    assert last.startswith("[######]   3/3") and last.endswith("c")
    with pytest.raises(ValueError):
        ProgressBar(0)


# --- the live panel ---------------------------------------------------------------------------

SIZE = (96, 96)


def _scene(mesh, lights, camera=None):
    return ex.Scene(mesh=mesh, material=ex.Material(color=(0.9, 0.5, 0.3), ka=0.1, kd=0.6, ks=0.3,
                                                    shininess=40),
                    lights=lights, camera=camera or ex.Camera(position=(0, 0, 4.2)), viewer="local")


def _check_rows(rows, models=("phong", "blinn-phong")):
    assert [(r["shading"], r["model"]) for r in rows] == [(s, m) for s in ("flat", "vertex", "pixel")
                                                          for m in models]
    for r in rows:
        for k, v in r.items():
            if isinstance(v, float):
                assert math.isfinite(v), (r["shading"], k, v)
        assert 0 < r["frame_ms_min"] <= r["frame_ms"] <= r["frame_ms_max"]
        assert r["reshade_ms"] > 0 and r["err_max"] >= r["err_p99"] >= 0
        assert r["covered_pixels"] > 0 and (r["width"], r["height"]) == SIZE
    return {(r["shading"], r["model"]): r for r in rows}


def test_live_panel_on_a_sphere_uses_the_analytic_reference():
    from explorer.study.live import accuracy_panel

    seen = []
    scene = _scene(ex.MeshSpec("sphere", resolution=16), [ex.PointLight(position=(2.5, 2.5, 4.0))])
    rows = accuracy_panel(scene, window_size=SIZE, repeats=2,
                          progress=lambda f, msg: seen.append(f))
    by = _check_rows(rows)
    assert {r["reference"] for r in rows} == {"analytic"}
    for m in ("phong", "blinn-phong"):
        assert by["pixel", m]["err_mean"] < by["vertex", m]["err_mean"] < by["flat", m]["err_mean"]
    assert seen == sorted(seen) and seen[0] == 0.0 and seen[-1] == 1.0


def test_live_panel_on_a_plane_uses_a_supersampled_reference():
    """The lecture's case: a coarse plane under a close point light — per-vertex misses the
    highlight that per-pixel shows, so its error is far larger."""
    from explorer.study.live import accuracy_panel

    camera = ex.Camera(position=(0, -3.0, 3.0), focal_point=(0, 0, 0), view_up=(0, 0, 1))
    scene = _scene(ex.MeshSpec("plane", resolution=2), [ex.PointLight(position=(0.2, 0.3, 0.8))],
                   camera)
    rows = accuracy_panel(scene, window_size=SIZE, models=("phong",), repeats=1)
    by = _check_rows(rows, models=("phong",))
    assert {r["reference"] for r in rows} == {"supersampled"}
    assert "plane at resolution" in rows[0]["reference_note"]
    assert by["pixel", "phong"]["err_mean"] < by["vertex", "phong"]["err_mean"] / 3


def test_live_panel_stops_when_progress_says_so():
    from explorer.study.live import PanelCancelled, accuracy_panel

    calls = []

    def stop_after_three(fraction, message):
        calls.append(message)
        return len(calls) < 3

    scene = _scene(ex.MeshSpec("cube"), [ex.PointLight()])
    with pytest.raises(PanelCancelled):
        accuracy_panel(scene, window_size=SIZE, repeats=1, progress=stop_after_three)
    assert len(calls) == 3


@pytest.mark.parametrize("kwargs, match", [({"repeats": 0}, "repeats"), ({"models": ("gouraud",)}, "model"),
                                           ({"window_size": (0, 10)}, "window_size")])
def test_live_panel_refuses_bad_arguments(kwargs, match):
    from explorer.study.live import accuracy_panel

    with pytest.raises(ValueError, match=match):
        accuracy_panel(_scene(ex.MeshSpec("cube"), [ex.PointLight()]), **kwargs)


def test_study_is_not_imported_by_the_core():
    code = "import sys, explorer; print([m for m in sys.modules if m.startswith('explorer.study')])"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ})
    assert proc.stdout.strip() == "[]", proc.stdout + proc.stderr
