"""One table of limits (explorer.core.limits): every route refuses what it refuses, and the project
fits in it."""

from __future__ import annotations

import pytest

import explorer as ex
from explorer.core import limits
from explorer.io.scenefile import scene_from_string

# --- crafted scene files: refused with the field, the value and the allowed range -------------------

REFUSED = [
    ("[mesh]\nname = 'sphere'\nresolution = 2048\n[view]\nsize = [4096, 4096]",
     ["mesh.resolution", "sphere resolution", "[1, 512]", "got 2048"]),
    ("[view]\nsize = [4096, 4096]", ["view.size", "[16, 2048]", "got [4096, 4096]"]),
    ("[view]\nsize = [2049, 300]", ["view.size", "[16, 2048]"]),
    ("[mesh]\nname = 'icosphere'\nresolution = 8", ["mesh", "icosphere resolution", "[1, 7]", "got 8"]),
    ("[camera]\nposition = [0.0, 0.0, 1e308]", ["camera", "camera position[2]", "[-10000, 10000]", "1e+308"]),
    ("[camera]\nfocal_point = [-2e4, 0.0, 0.0]", ["camera", "focal_point[0]", "[-10000, 10000]"]),
    ("[[lights]]\nkind = 'point'\nposition = [0.0, 2e4, 0.0]",
     ["lights[0]", "at most 10000 from the origin", "distance 20000"]),
    ("lights = [" + "{kind = 'point'}, " * 5 + "]", ["lights", "at most 4", "got 5"]),
]


@pytest.mark.parametrize(("text", "words"), REFUSED, ids=[w[0] for _, w in REFUSED])
def test_a_scene_file_beyond_the_limits_is_refused_with_a_clear_message(text, words):
    with pytest.raises(ValueError) as info:
        scene_from_string(text)
    for word in words:
        assert word in str(info.value), f"{word!r} not in {str(info.value)!r}"


def test_the_same_scene_through_an_upload_is_refused_too():
    from explorer.web.session import files
    from explorer.web.session.state import StateError

    text = b"[mesh]\nname = 'sphere'\nresolution = 2048\n"
    with pytest.raises(StateError, match=r"sphere resolution .*\[1, 512\], got 2048"):
        files.scene_from_upload({"name": "big.toml", "content": text})


def test_a_scene_file_at_the_edge_of_every_limit_loads():
    text = """
        [mesh]
        name = "sphere"
        resolution = 512
        [camera]
        position = [0.0, 0.0, 10000.0]
        focal_point = [0.0, 0.0, -10000.0]
        [view]
        size = [1000, 300]
        [[lights]]
        kind = "point"
        position = [0.0, 10000.0, 0.0]
        [[lights]]
        kind = "point"
        [[lights]]
        kind = "directional"
        [[lights]]
        kind = "point"
        position = [-6000.0, 0.0, 8000.0]
    """
    scene = scene_from_string(text)
    assert scene.mesh.resolution == 512 and scene.view.size == (1000, 300) and len(scene.lights) == 4


# --- the numbers fit what the project does ------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(limits.RESOLUTION_RANGES))
def test_every_builtin_at_its_largest_resolution_stays_below_the_triangle_limit(name):
    assert limits.builtin_triangles(name, limits.RESOLUTION_RANGES[name][1]) <= limits.MAX_TRIANGLES


SMALL = [("sphere", 3), ("sphere", 17), ("torus", 3), ("torus", 21), ("plane", 1), ("plane", 9),
         ("cylinder", 3), ("cylinder", 40), ("icosphere", 1), ("icosphere", 3)]


@pytest.mark.parametrize(("name", "resolution"), SMALL)
def test_the_triangle_counts_are_those_of_the_built_meshes(name, resolution):
    from explorer.renderer.meshes import build_mesh

    built = build_mesh(ex.MeshSpec(name, resolution=resolution))
    assert built.n_cells == limits.builtin_triangles(name, resolution)


def test_the_study_and_the_accuracy_reference_fit_in_the_limits():
    from explorer.study.live import REFERENCE_RESOLUTION
    from explorer.study.runner import QUICK, StudyConfig

    for config in (StudyConfig(), QUICK):
        for name, resolution in config.frontier_meshes():
            assert ex.MeshSpec(name, resolution=resolution).resolution == resolution
        for side in config.growth_sizes:
            assert ex.ViewOptions(size=(side, side)).size == (side, side)
        ex.ViewOptions(size=config.size)
    for name, resolution in REFERENCE_RESOLUTION.items():
        assert ex.MeshSpec(name, resolution=resolution).resolution == resolution


def test_the_example_scenes_fit_in_the_limits():
    from importlib import resources

    for path in (resources.files("explorer") / "scenes").iterdir():
        if path.name.endswith(".toml"):
            scene = scene_from_string(path.read_text(encoding="utf-8"), source=path.name)
            assert len(scene.lights) <= limits.MAX_LIGHTS


def test_the_page_uses_the_same_numbers():
    from explorer.web.session import state

    assert state.LIGHT_SLOTS == limits.MAX_LIGHTS
    assert state.MAX_DISTANCE == limits.MAX_LIGHT_DISTANCE
    low, high = limits.VIEW_SIDE_RANGE
    assert all(low <= side <= high for side in state.SIZES)


