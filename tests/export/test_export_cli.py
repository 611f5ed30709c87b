"""``explorer render``: scene file → labelled PNG with the scene inside → the same PNG again."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from explorer.cli import main
from explorer.export import compose
from explorer.export.pngmeta import read_embedded, read_scene
from explorer.io.scenefile import example_path, load_scene
from explorer.renderer.render import Renderer

SPHERE = str(example_path("sphere"))
W, H = 96, 80
SIZE = f"{W}x{H}"
MAGENTA = np.array([255, 0, 255], np.uint8)


def render(*args: str) -> int:
    return main(["render", *map(str, args)])


def pixels(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def panel(image: np.ndarray, n_panels: int, i: int, footer: bool = False) -> np.ndarray:
    left, top, right, bottom = compose.layout(n_panels, (W, H), footer=footer).panel_box(i)
    return image[top:bottom, left:right]


@pytest.fixture(scope="module")
def shot(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("render") / "sphere.png"
    assert render(SPHERE, "-o", out, "--size", SIZE) == 0
    return out


def test_panels_hold_the_renderers_images_in_a_defined_layout(shot) -> None:
    image = pixels(shot)
    lay = compose.layout(2, (W, H))
    assert image.shape[1] == 2 * W + 3 * lay.margin
    assert image.shape[0] > 2 * lay.margin + lay.label_height + H    # + the caption strip
    scene = load_scene(SPHERE)
    frames = Renderer().render_models(scene, window_size=(W, H))
    for i, model in enumerate(("phong", "blinn-phong")):
        np.testing.assert_array_equal(panel(image, 2, i), frames[model].to_uint8("clamp"))
    assert frames["phong"].mask.mean() > 0.2               # the sphere is in the picture


def test_the_png_carries_the_scene_after_overrides(shot) -> None:
    scene = load_scene(SPHERE)
    expected = scene.with_(view=replace(scene.view, size=(W, H)))
    assert read_scene(shot) == expected
    assert read_embedded(shot)[1] == {"diff": False, "mark_clipped": False, "scale": 1}


def test_rendering_the_png_again_gives_identical_pixels(shot, tmp_path, capsys) -> None:
    again = tmp_path / "again.png"
    assert render(shot, "-o", again) == 0
    np.testing.assert_array_equal(pixels(again), pixels(shot))
    assert again.read_bytes() == shot.read_bytes()
    assert f"wrote {again}" in capsys.readouterr().out


def test_shading_override_changes_pixels_and_is_recorded(shot, tmp_path) -> None:
    flat = tmp_path / "flat.png"
    assert render(SPHERE, "-o", flat, "--size", SIZE, "--shading", "flat") == 0
    assert read_scene(flat).view.shading == "flat"
    a, b = panel(pixels(shot), 2, 0), panel(pixels(flat), 2, 0)
    assert a.shape == b.shape and (a != b).any(axis=-1).mean() > 0.05
    again = tmp_path / "flat-again.png"
    assert render(flat, "-o", again) == 0
    np.testing.assert_array_equal(pixels(again), pixels(flat))


def test_diff_adds_a_heat_map_panel_and_is_remembered(tmp_path) -> None:
    out = tmp_path / "diff.png"
    assert render(SPHERE, "-o", out, "--size", SIZE, "--diff") == 0
    image = pixels(out)
    lay = compose.layout(3, (W, H), footer=True)
    assert image.shape[1] == 3 * W + 4 * lay.margin
    heat = panel(image, 3, 2, footer=True)
    assert (heat.max(axis=-1) > 60).any()             # the highlights differ between the models
    assert read_embedded(out)[1]["diff"] is True
    again = tmp_path / "again.png"
    assert render(out, "-o", again) == 0
    np.testing.assert_array_equal(pixels(again), image)
    without = tmp_path / "without.png"
    assert render(out, "-o", without, "--no-diff") == 0
    assert pixels(without).shape[1] == 2 * W + 3 * compose.layout(2, (W, H)).margin


def test_model_option_picks_and_orders_panels(shot, tmp_path) -> None:
    one = tmp_path / "one.png"
    assert render(SPHERE, "-o", one, "--size", SIZE, "--model", "blinn-phong") == 0
    assert read_scene(one).view.models == ("blinn-phong",)
    assert pixels(one).shape[1] == W + 2 * compose.layout(1, (W, H)).margin
    np.testing.assert_array_equal(panel(pixels(one), 1, 0), panel(pixels(shot), 2, 1))
    swapped = tmp_path / "swapped.png"
    assert render(SPHERE, "-o", swapped, "--size", SIZE, "--model", "blinn-phong", "--model", "phong") == 0
    assert read_scene(swapped).view.models == ("blinn-phong", "phong")
    np.testing.assert_array_equal(panel(pixels(swapped), 2, 0), panel(pixels(shot), 2, 1))
    listed = tmp_path / "listed.png"
    assert render(SPHERE, "-o", listed, "--size", SIZE, "--model", "phong,blinn") == 0
    assert read_scene(listed).view.models == ("phong", "blinn-phong")


def bright_scene(tmp_path: Path) -> Path:
    """The sphere scene with a key light 2.5× as bright: the highlight overflows (E > 1)."""
    text = Path(SPHERE).read_text(encoding="utf-8")
    assert "intensity = 1.0\nattenuation" in text
    path = tmp_path / "bright.toml"
    path.write_text(text.replace("intensity = 1.0\nattenuation", "intensity = 2.5\nattenuation"),
                    encoding="utf-8")
    return path


def test_mark_clipped_paints_overflow_only_on_request(tmp_path) -> None:
    scene_file = bright_scene(tmp_path)
    plain, marked = tmp_path / "plain.png", tmp_path / "marked.png"
    assert render(scene_file, "-o", plain, "--size", SIZE) == 0
    assert render(scene_file, "-o", marked, "--size", SIZE, "--mark-clipped") == 0
    frames = Renderer().render_models(read_scene(plain), window_size=(W, H))
    clipped = frames["phong"].clipped
    assert clipped.any()
    assert not (panel(pixels(plain), 2, 0) == MAGENTA).all(axis=-1).any()
    np.testing.assert_array_equal((panel(pixels(marked), 2, 0, footer=True) == MAGENTA).all(axis=-1),
                                  clipped)
    assert read_embedded(marked)[1]["mark_clipped"] is True


def test_tonemap_override_is_recorded_and_changes_overflowing_pixels(tmp_path) -> None:
    scene_file = bright_scene(tmp_path)
    clamp, tone = tmp_path / "clamp.png", tmp_path / "tone.png"
    assert render(scene_file, "-o", clamp, "--size", SIZE) == 0
    assert render(scene_file, "-o", tone, "--size", SIZE, "--display", "tonemap") == 0
    assert read_scene(tone).view.display == "tonemap"
    assert (panel(pixels(clamp), 2, 0) != panel(pixels(tone), 2, 0)).any()
    # both panels share one white point, the larger: equal values look equal side by side
    frames = Renderer().render_models(read_scene(tone), window_size=(W, H))
    whites = [f.white_point() for f in frames.values()]
    assert max(whites) > 1.0 and whites[0] != whites[1]
    for i, frame in enumerate(frames.values()):
        np.testing.assert_array_equal(panel(pixels(tone), 2, i),
                                      frame.to_uint8("tonemap", white=max(whites)))


def test_save_scene_writes_the_overridden_scene(shot, tmp_path) -> None:
    toml = tmp_path / "extracted.toml"
    assert render(shot, "-o", tmp_path / "x.png", "--shading", "vertex", "--save-scene", toml) == 0
    assert load_scene(toml) == read_scene(shot).with_(view=replace(read_scene(shot).view, shading="vertex"))


def test_a_mesh_file_beside_the_scene_renders_again_from_anywhere(tmp_path, monkeypatch) -> None:
    import pyvista as pv

    folder = tmp_path / "scenes"
    folder.mkdir()
    pv.Sphere(theta_resolution=12, phi_resolution=12).save(folder / "ball.stl")
    text = Path(SPHERE).read_text(encoding="utf-8").replace(
        'name = "sphere"\nresolution = 64', 'path = "ball.stl"')
    (folder / "ball.toml").write_text(text, encoding="utf-8")
    out = tmp_path / "ball.png"
    assert render(folder / "ball.toml", "-o", out, "--size", SIZE) == 0
    assert read_scene(out).mesh.path == str(folder / "ball.stl")
    monkeypatch.chdir(tmp_path.parent)
    again = tmp_path / "ball-again.png"
    assert render(out, "-o", again) == 0
    np.testing.assert_array_equal(pixels(again), pixels(out))


def error_of(capsys, *args: str) -> str:
    code = render(*args)
    captured = capsys.readouterr()
    assert code == 2, captured
    assert "Traceback" not in captured.err
    return captured.err


def test_bad_input_exits_2_with_a_message_naming_the_file(tmp_path, capsys, shot) -> None:
    out = tmp_path / "out.png"
    assert "nowhere.toml" in error_of(capsys, tmp_path / "nowhere.toml", "-o", out)
    bad = tmp_path / "bad.toml"
    bad.write_text("[material\nks = 0.3\n", encoding="utf-8")
    assert "bad.toml: TOML syntax error" in error_of(capsys, bad, "-o", out)
    wrong = tmp_path / "wrong.toml"
    wrong.write_text("[material]\nks = 5\n", encoding="utf-8")
    assert "wrong.toml: material.ks" in error_of(capsys, wrong, "-o", out)
    plain = tmp_path / "plain.png"
    Image.new("RGB", (10, 10)).save(plain)
    assert "plain.png: this PNG has no embedded scene" in error_of(capsys, plain, "-o", out)
    broken = tmp_path / "broken.png"
    broken.write_bytes(shot.read_bytes()[:300])
    assert "broken.png: damaged PNG file" in error_of(capsys, broken, "-o", out)
    assert "--diff needs two models" in error_of(capsys, SPHERE, "-o", out, "--model", "phong", "--diff")
    assert "--model must be one of" in error_of(capsys, SPHERE, "-o", out, "--model", "cook-torrance")
    assert "--scale" in error_of(capsys, SPHERE, "-o", out, "--scale", "0")
    assert "cannot write" in error_of(capsys, SPHERE, "-o", tmp_path / "no" / "dir.png", "--size", SIZE)
    assert not out.exists()


@pytest.mark.parametrize("size", ["12x", "512", "8x8", "axb"])
def test_bad_size_exits_2(capsys, tmp_path, size) -> None:
    with pytest.raises(SystemExit) as exc:
        render(SPHERE, "-o", tmp_path / "x.png", "--size", size)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--size" in err and "Traceback" not in err


def test_the_command_runs_as_a_program(tmp_path) -> None:
    out = tmp_path / "prog.png"
    ok = subprocess.run([sys.executable, "-m", "explorer", "render", SPHERE, "-o", str(out),
                         "--size", "48x48"], capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert read_scene(out).view.size == (48, 48)
    bad = subprocess.run([sys.executable, "-m", "explorer", "render", str(tmp_path / "none.toml"),
                          "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert "none.toml" in bad.stderr and "Traceback" not in bad.stderr



def test_raster_option_picks_the_rasteriser_and_both_draw_the_same_picture(tmp_path, monkeypatch) -> None:
    from explorer.renderer import render as render_module
    from explorer.renderer.zbuffer import RASTER_VARIABLE

    monkeypatch.delenv(RASTER_VARIABLE, raising=False)
    used: list[str] = []
    make = render_module.rasterizer
    monkeypatch.setattr(render_module, "rasterizer", lambda name, n: used.append(name) or make(name, n))
    images = {}
    for option in ([], ["--raster", "vtk"], ["--raster", "numba"]):
        out = tmp_path / f"{'-'.join(option) or 'default'}.png"
        assert render(SPHERE, "-o", out, "--size", SIZE, *option) == 0
        images[tuple(option)] = pixels(out)
    assert used == ["numba", "vtk", "numba"]
    same = (images[()] == images[("--raster", "vtk")]).all(axis=-1)
    assert same.mean() >= 0.999


def test_the_render_options_load_no_heavy_library() -> None:
    code = ("import sys, argparse, explorer.export.cli as c; c.add_arguments(argparse.ArgumentParser()); "
            "print(sorted(m for m in ('PIL', 'matplotlib', 'vtk', 'pyvista') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


# ------------------------------------------------------------------ the written file and its errors

@pytest.fixture
def umask_027():
    old = os.umask(0o027)
    yield
    os.umask(old)


def test_output_gets_the_usual_mode_and_an_existing_file_keeps_its_mode(shot, tmp_path, umask_027) -> None:
    new = tmp_path / "new.png"
    assert render(shot, "-o", new, "--size", "48x48") == 0
    assert oct(new.stat().st_mode & 0o777) == oct(0o640)              # 0666 less the umask, not 0600
    existing = tmp_path / "existing.png"
    existing.write_bytes(b"old")
    existing.chmod(0o644)
    assert render(shot, "-o", existing, "--size", "48x48") == 0
    assert oct(existing.stat().st_mode & 0o777) == oct(0o644)         # was turned into 0600
    assert read_scene(existing).view.size == (48, 48)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["existing.png", "new.png"]


def test_an_output_folder_is_named_as_given_never_as_a_temporary_file(shot, tmp_path, capsys) -> None:
    folder = tmp_path / "shots"
    folder.mkdir()
    err = error_of(capsys, shot, "-o", folder, "--size", "48x48")
    assert err == (f"explorer render: cannot write {folder}: it is a folder; give the name of a file "
                   "to write\n")
    missing = tmp_path / "no" / "dir.png"
    err = error_of(capsys, shot, "-o", missing, "--size", "48x48")
    assert err == f"explorer render: cannot write {missing}: the folder {missing.parent} does not exist\n"
    err = error_of(capsys, shot, "-o", tmp_path / "ok.png", "--size", "48x48",
                   "--save-scene", tmp_path / "no" / "s.toml")
    assert f"{tmp_path / 'no' / 's.toml'}: cannot write the file" in err
    assert ".tmp" not in err and not list(folder.iterdir())


def test_a_named_pipe_as_the_scene_is_refused_without_blocking(tmp_path, capsys) -> None:
    import signal

    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    signal.signal(signal.SIGALRM, lambda *a: pytest.fail("explorer render blocked on a named pipe"))
    signal.alarm(10)
    try:
        err = error_of(capsys, fifo, "-o", tmp_path / "out.png")
    finally:
        signal.alarm(0)
    assert err == (f"explorer render: {fifo}: is a named pipe (FIFO), not a scene file or a PNG (only "
                   "regular files are read)\n")


def test_a_png_with_hostile_chunks_exits_2_with_a_message(tmp_path, capsys) -> None:
    from PIL import PngImagePlugin

    for key, text, words in (("lighting-explorer-render", "[" * 4000, "nested 4000 deep"),
                             ("lighting-explorer-scene", "a" + ".a" * 29_999 + " = 1",
                              "a key 30000 levels deep")):
        info = PngImagePlugin.PngInfo()
        info.add_itxt("lighting-explorer-scene", "", zip=True)
        info.add_itxt(key, text, zip=True)
        path = tmp_path / "hostile.png"
        Image.new("RGB", (8, 8)).save(path, pnginfo=info)
        assert words in error_of(capsys, path, "-o", tmp_path / "out.png")


def test_load_source_names_what_is_not_a_path_by_its_type() -> None:
    import io

    from explorer.export.cli import load_source

    with pytest.raises(ValueError) as err:
        load_source(io.BytesIO(b"[material]"))
    assert str(err.value) == "expected the path of a scene file or a PNG, got BytesIO"
