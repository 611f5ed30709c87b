"""Scene files: exact round trips, defaults, and one clear error for every kind of mistake."""

from __future__ import annotations

import base64
import math
import os
import re
import textwrap
import tomllib
import zlib

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import explorer as ex
import explorer.io.scenefile as sf
from explorer.core import limits
from explorer.core.lights import MAX_LIGHTS
from explorer.core.scene import BUILTIN_MESHES, DISPLAYS, MODELS, SHADINGS, VIEWERS
from explorer.io.scenefile import (
    SceneFileError,
    load_scene,
    save_scene,
    scene_from_string,
    scene_to_string,
)
from explorer.io.scenelink import MAX_URL_PARAM_CHARS, scene_from_url_param, scene_to_url_param

# ------------------------------------------------------------------------- random valid scenes

unit = st.floats(0.0, 1.0)
coordinate = st.floats(-1e150, 1e150)
vector = st.tuples(coordinate, coordinate, coordinate)
scene_coordinate = st.floats(-limits.MAX_SCENE_COORDINATE, limits.MAX_SCENE_COORDINATE)
scene_point = st.tuples(scene_coordinate, scene_coordinate, scene_coordinate)
color = st.tuples(unit, unit, unit)
big = st.floats(0.0, 1e6)
materials = st.builds(ex.Material, color=color, ka=unit, kd=unit, ks=unit, shininess=big,
                      specular_color=color, fresnel=st.booleans())
point_lights = st.builds(ex.PointLight, color=color, intensity=big,
                         position=scene_point.filter(lambda p: math.hypot(*p) <= limits.MAX_LIGHT_DISTANCE),
                         attenuation=st.tuples(big, big, big).filter(lambda a: sum(a) > 0),
                         enabled=st.booleans())
directional_lights = st.builds(ex.DirectionalLight, direction=vector.filter(lambda d: math.hypot(*d) > 0),
                               color=color, intensity=big, enabled=st.booleans())


def resolutions(name):
    return st.none() | st.integers(*limits.resolution_range(name))


builtin_meshes = st.sampled_from(BUILTIN_MESHES).flatmap(
    lambda name: st.builds(ex.MeshSpec, name=st.just(name), resolution=resolutions(name)))
file_meshes = st.builds(lambda p, r: ex.MeshSpec(path=p, resolution=r), st.text(min_size=1),
                        resolutions("file"))
view_side = st.integers(*limits.VIEW_SIDE_RANGE)
views = st.builds(ex.ViewOptions, shading=st.sampled_from(SHADINGS),
                  models=st.lists(st.sampled_from(MODELS), min_size=1, max_size=2, unique=True).map(tuple),
                  size=st.tuples(view_side, view_side),
                  display=st.sampled_from(DISPLAYS), blinn_exponent=st.sampled_from(["same", "matched"]))


@st.composite
def cameras(draw):
    try:
        return ex.Camera(position=draw(scene_point), focal_point=draw(scene_point), view_up=draw(vector),
                         view_angle=draw(st.floats(0.0, 179.0, exclude_min=True)),
                         parallel_projection=draw(st.booleans()),
                         parallel_scale=draw(st.floats(0.0, 1e6, exclude_min=True)))
    except ValueError:       # position = focal point or view_up along the view: not a camera
        assume(False)


def scenes(meshes=builtin_meshes | file_meshes):
    return st.builds(ex.Scene, mesh=meshes, material=materials,
                     lights=st.lists(point_lights | directional_lights, max_size=MAX_LIGHTS),
                     ambient=st.builds(ex.AmbientLight, color=color, intensity=big),
                     camera=cameras(), viewer=st.sampled_from(VIEWERS), view=views)


# ----------------------------------------------------------------------------------- round trips

@pytest.mark.slow
@settings(max_examples=400, deadline=None)
@given(scenes())
def test_text_round_trip_is_exact(scene):
    text = scene_to_string(scene)
    assert scene_from_string(text) == scene
    assert scene_from_string(scene_to_string(scene, compact=True)) == scene
    assert tomllib.loads(text)["version"] == 1


@settings(max_examples=200, deadline=None)
@given(scenes())
def test_url_param_round_trip_is_exact_and_url_safe(scene):
    param = scene_to_url_param(scene)
    assert re.fullmatch(r"[A-Za-z0-9_-]+", param)
    assert scene_from_url_param(param) == scene


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(scenes(builtin_meshes | st.builds(ex.MeshSpec, path=st.text(min_size=1).map(lambda t: "/" + t))))
def test_file_round_trip_is_exact(tmp_path, scene):
    path = tmp_path / "scene.toml"
    save_scene(scene, path)
    assert load_scene(path) == scene


def test_floats_written_with_repr_and_ints_stay_ints():
    scene = ex.Scene(mesh=ex.MeshSpec("sphere", resolution=48),
                     material=ex.Material(ka=0.1 + 0.2, shininess=1e-300),
                     lights=[ex.PointLight(position=(1e3 + 1e-12, -0.0, 5e-324))],
                     view=ex.ViewOptions(size=(640, 480)))
    data = tomllib.loads(scene_to_string(scene))
    assert data["material"]["ka"] == 0.30000000000000004
    assert data["material"]["shininess"] == 1e-300
    assert data["lights"][0]["position"] == [1e3 + 1e-12, 0.0, 5e-324]
    assert math.copysign(1.0, data["lights"][0]["position"][1]) == -1.0
    assert type(data["mesh"]["resolution"]) is int and data["mesh"]["resolution"] == 48
    assert data["view"]["size"] == [640, 480] and all(type(v) is int for v in data["view"]["size"])
    back = scene_from_string(scene_to_string(scene))
    assert back.view.size == (640, 480) and isinstance(back.view.size, tuple)
    assert back.view.models == ("phong", "blinn-phong") and isinstance(back.view.models, tuple)
    assert isinstance(back.lights, tuple) and isinstance(back.lights[0].position, tuple)


NASTY_PATHS = ['my "bunny".stl', "C:\\meshes\\bunny.stl", "tab\there", "line\nbreak\r\n",
               "ünïcödé/メッシュ/🐰.ply", "nul\x00del\x7fesc\x1b", "\u2028\u00a0\ufeff",
               "'single' # not a comment",
               "trailing backslash\\", '"""', "${HOME}/$(rm -rf /)"]


@pytest.mark.parametrize("path", NASTY_PATHS)
def test_mesh_paths_with_quotes_backslashes_and_unicode_round_trip(path):
    scene = ex.Scene(mesh=ex.MeshSpec(path=path))
    text = scene_to_string(scene)
    assert tomllib.loads(text)["mesh"]["path"] == path          # tomllib reads what we meant
    assert scene_from_string(text) == scene
    assert scene_from_url_param(scene_to_url_param(scene)) == scene
    assert len(text.splitlines()) == len(scene_to_string(ex.Scene()).splitlines())   # no line break leaks


def test_lone_surrogate_in_a_path_cannot_be_saved():
    with pytest.raises(SceneFileError, match="surrogate"):
        scene_to_string(ex.Scene(mesh=ex.MeshSpec(path="bad\udcff.stl")))


# ------------------------------------------------------------------------------------- defaults

def _docstring_example() -> str:
    block = sf.__doc__.split("::\n", 1)[1].split("\nExample scenes", 1)[0]
    return textwrap.dedent(block)


def test_empty_file_is_the_default_scene():
    assert scene_from_string("") == ex.Scene()
    assert scene_from_string("version = 1\n[material]\n[view]\n") == ex.Scene()


def test_documented_example_lists_every_field_with_its_default():
    text = _docstring_example()
    assert scene_from_string(text) == ex.Scene(lights=(ex.PointLight(), ex.DirectionalLight()))
    data = tomllib.loads(text)
    for table, cls in [("material", ex.Material), ("ambient", ex.AmbientLight), ("camera", ex.Camera),
                       ("view", ex.ViewOptions)]:
        names = {f for f in cls.__dataclass_fields__}
        assert set(data[table]) == names, table
    assert set(data["lights"][0]) == set(ex.PointLight.__dataclass_fields__)
    assert set(data["lights"][1]) == set(ex.DirectionalLight.__dataclass_fields__)
    # the commented-out mesh fields are documented too
    assert "# resolution =" in text and "# path =" in text


def test_missing_fields_take_defaults_field_by_field():
    scene = scene_from_string('[material]\nks = 0.5\n[[lights]]\nkind = "point"\nintensity = 2.0\n')
    assert scene.material == ex.Material(ks=0.5)
    assert scene.lights == (ex.PointLight(intensity=2.0),)
    assert scene.camera == ex.Camera() and scene.viewer == "local" and scene.view == ex.ViewOptions()


def test_saved_file_is_commented_for_humans_and_compact_form_is_short():
    text = scene_to_string(ex.Scene(lights=[ex.PointLight()]))
    assert "# k_s specular coefficient, 0 ... 1" in text
    assert "(c1, c2, c3)" in text
    compact = scene_to_string(ex.Scene(viewer="infinite"), compact=True)
    assert compact == 'version = 1\nviewer = "infinite"\n'


# --------------------------------------------------------------------------------------- errors

# (file text, field named in the error, words that must appear: what is allowed)
BAD_FIELDS = [
    ("[material]\nks = 1.5", "material.ks", ["[0, 1]", "1.5"]),
    ("[material]\nshinyness = 80", "material.shinyness", ["did you mean 'shininess'"]),
    ("[material]\ncolor = [1, 2, 0]", "material.color", ["[0, 1]"]),
    ("[material]\ncolor = 'red'", "material.color", ["RGB"]),
    ("[material]\nfresnel = 1", "material.fresnel", ["true or false"]),
    ("[material]\nkd = '0.5'", "material.kd", ["number"]),
    ('viewer = "lokal"', "viewer", ["'local', 'infinite'", "did you mean 'local'"]),
    ("[view]\nviewer = 'local'", "view.viewer", ["top of the file"]),
    ('[view]\nshading = "gouraud"', "view.shading", ["'flat', 'vertex', 'pixel'"]),
    ('[view]\nshading = "pixle"', "view.shading", ["did you mean 'pixel'"]),
    ('[view]\nmodels = ["phong", "blin-phong"]', "view.models", ["did you mean 'blinn-phong'"]),
    ('[view]\nmodels = []', "view.models", ["one or two"]),
    ("[view]\nsize = [8, 512]", "view.size", ["[{}, {}]".format(*limits.VIEW_SIDE_RANGE)]),
    ("[view]\nsize = [512.0, 512]", "view.size", ["whole numbers"]),
    ('[mesh]\nname = "sphre"', "mesh.name", ["'sphere'", "did you mean 'sphere'"]),
    ("[mesh]\nresolution = 0", "mesh.resolution", ["[{}, {}]".format(*limits.resolution_range("sphere"))]),
    ('[mesh]\nname = "torus"\nresolution = 2', "mesh.resolution",
     ["torus", "[{}, {}]".format(*limits.resolution_range("torus"))]),
    ("[mesh]\nresolution = 64.0", "mesh.resolution", ["whole number"]),
    ('[mesh]\nname = "sphere"\npath = "x.stl"', "mesh", ["either name", "not both"]),
    ('[mesh]\npath = ""', "mesh.path", ["non-empty"]),
    ("[mesh]\nradius = 2", "mesh.radius", ["allows name, resolution, path"]),
    ("[camera]\nview_angle = 180", "camera.view_angle", ["(0, 179]"]),
    ("[camera]\nposition = [1, 2]", "camera.position", ["three"]),
    ("[camera]\nposition = [1, 1, 1]\nfocal_point = [1, 1, 1]", "camera", ["must differ"]),
    ("[camera]\nposition = [0, 5, 0]", "camera", ["view_up", "parallel"]),
    ("[camera]\nparallel_scale = 0", "camera.parallel_scale", ["> 0"]),
    ("[ambient]\nintensity = -1", "ambient.intensity", ["[0, 1e+06]"]),
    ("material = 3", "material", ["table"]),
    ("ka = 0.3", "ka", ["field of [material]"]),
    ("lihgts = []", "lihgts", ["did you mean 'lights'"]),
    ("version = 2", "version", ["version 1"]),
    ("version = '1'", "version", ["whole number"]),
    ('[[lights]]\nkind = "spot"', "lights[0].kind", ['"point" or "directional"', "'spot'"]),
    ('[[lights]]\nkind = "pont"', "lights[0].kind", ["did you mean 'point'"]),
    ("[[lights]]\nposition = [1, 2, 3]", "lights[0].kind", ["missing", "point", "directional"]),
    ('[[lights]]\nkind = "point"\n[[lights]]\nkind = "point"\nattenuation = [1, -1, 0]',
     "lights[1].attenuation", ["c2", "[0, 1e+06]", "got -1"]),
    ('[[lights]]\nkind = "point"\nattenuation = [0, 0, 0]', "lights[0].attenuation", ["all zero"]),
    ('[[lights]]\nkind = "point"\nintensity = -2', "lights[0].intensity", ["[0, 1e+06]"]),
    ('[[lights]]\nkind = "directional"\ndirection = [0, 0, 0]', "lights[0].direction", ["non-zero"]),
    ('[[lights]]\nkind = "directional"\nposition = [1, 2, 3]', "lights[0].position",
     ["point light", "direction"]),
    ('[[lights]]\nkind = "point"\nviewer = "local"', "lights[0].viewer", ["top of the file"]),
    ('[lights]\nkind = "point"', "lights", ["[[lights]]"]),
    ("lights = [1]", "lights[0]", ["[[lights]] table"]),
    ("lights = [" + '{kind = "point"}, ' * (MAX_LIGHTS + 1) + "]", "lights", [f"at most {MAX_LIGHTS}"]),
    ("[material]\nka = 1" + "0" * 400, "material.ka", ["too large"]),
]


@pytest.mark.parametrize(("text", "field", "words"), BAD_FIELDS, ids=[b[1] for b in BAD_FIELDS])
def test_bad_field_gives_one_error_naming_source_field_and_what_is_allowed(text, field, words):
    with pytest.raises(SceneFileError) as info:
        scene_from_string(text, source="lesson3.toml")
    err = info.value
    assert isinstance(err, ValueError)
    assert err.source == "lesson3.toml" and err.field == field
    message = str(err)
    assert message.startswith(f"lesson3.toml: {field}: ")
    for word in words:
        assert word in message
    assert err.__cause__ is None and (err.__context__ is None or err.__suppress_context__)  # no chain
    assert len(message) < 600


def test_syntax_error_gives_line_and_column():
    with pytest.raises(SceneFileError) as info:
        scene_from_string('version = 1\n[material]\nks = 0.3\nkd = = 0.2\n', source="typo.toml")
    err = info.value
    assert err.field is None and (err.line, err.column) == (4, 6)
    assert str(err).startswith("typo.toml: TOML syntax error:") and "line 4, column 6" in str(err)


@pytest.mark.parametrize("text", ['viewer = "local"\nviewer = "infinite"', "x = [1, 2",
                                  "[material]\nka = 1" + "0" * 5000, 'a = "\\ud800"', "\x00"])
def test_unparsable_text_gives_one_scene_file_error(text):
    with pytest.raises(SceneFileError, match=r"^s\.toml: TOML"):
        scene_from_string(text, source="s.toml")


def test_values_are_data_never_code():
    with pytest.raises(SceneFileError, match="mesh.name"):
        scene_from_string('[mesh]\nname = "__import__(\'os\').system(\'false\')"')
    scene = scene_from_string('[mesh]\npath = "$(touch /tmp/pwned).stl"')
    assert scene.mesh.path == "$(touch /tmp/pwned).stl"


# a valid field name with one letter changed, dropped or doubled must never pass silently
TABLE_FIELDS = [(t, f) for t, cls in [("material", ex.Material), ("camera", ex.Camera),
                                      ("view", ex.ViewOptions), ("ambient", ex.AmbientLight)]
                for f in cls.__dataclass_fields__]


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(TABLE_FIELDS), st.data())
def test_typos_in_field_names_are_errors(table_field, data):
    table, name = table_field
    i = data.draw(st.integers(0, len(name) - 1))
    typo = data.draw(st.sampled_from([name[:i] + name[i + 1:], name[:i] + name[i] + name[i:],
                                      name[:i] + data.draw(st.sampled_from("aeioxs_")) + name[i + 1:]]))
    assume(typo and typo not in {f for _, f in TABLE_FIELDS})
    text = scene_to_string(ex.Scene()).replace(f"\n{name} = ", f"\n{typo} = ", 1)
    assume(f"\n{typo} = " in text)
    with pytest.raises(SceneFileError) as info:
        scene_from_string(text)
    assert info.value.field.endswith(f".{typo}")


def _toml(value) -> str:
    """Any JSON-like value as TOML (inline tables), for the fuzz test below."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value == math.inf else
                                                "-inf" if value == -math.inf else repr(value))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):   # every character escaped: independent of the writer under test
        return '"' + "".join(c if c.isascii() and c.isalnum() else f"\\U{ord(c):08X}" for c in value) + '"'
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_toml(k)} = {_toml(v)}" for k, v in value.items()) + "}"
    return "[" + ", ".join(_toml(v) for v in value) + "]"


junk = st.recursive(st.none().map(lambda _: 0) | st.booleans() | st.integers(-10**30, 10**30)
                    | st.floats() | st.text(max_size=8),
                    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner,
                                                                                max_size=3),
                    max_leaves=8)


@settings(max_examples=400, deadline=None)
@given(st.data())
def test_any_wrong_value_is_a_scene_file_error_naming_its_field(data):
    table = tomllib.loads(scene_to_string(ex.Scene(lights=[ex.PointLight(), ex.DirectionalLight()])))
    section = data.draw(st.sampled_from(["material", "camera", "view", "ambient", "mesh", "lights"]))
    target = table[section] if section != "lights" else data.draw(st.sampled_from(table["lights"]))
    key = data.draw(st.sampled_from(sorted(k for k in target if k != "kind")))
    target[key] = data.draw(junk)
    text = "\n".join(f"{k} = {_toml(v)}" for k, v in table.items())
    try:
        scene = scene_from_string(text)
    except SceneFileError as err:
        assert err.field is not None and err.field.split(".")[0].split("[")[0] == section
    else:
        assert isinstance(scene, ex.Scene)


# ------------------------------------------------------------------------------------ files

def test_relative_mesh_path_is_relative_to_the_scene_file(tmp_path, monkeypatch):
    folder = tmp_path / "lessons" / "scenes"
    folder.mkdir(parents=True)
    (folder / "a.toml").write_text('[mesh]\npath = "../meshes/bunny.stl"\n', encoding="utf-8")
    (folder / "b.toml").write_text('[mesh]\npath = "/data/bunny.stl"\n', encoding="utf-8")
    (folder / "c.toml").write_text('[mesh]\npath = "~/bunny.stl"\nresolution = 3\n', encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("HOME", "/home/student")
    assert load_scene("lessons/scenes/a.toml").mesh.path == str(tmp_path / "lessons" / "meshes" / "bunny.stl")
    assert load_scene(folder / "b.toml").mesh.path == "/data/bunny.stl"
    assert load_scene(folder / "c.toml").mesh == ex.MeshSpec(path="/home/student/bunny.stl", resolution=3)
    # from a string the text stays as written, unless a folder is given
    assert scene_from_string('[mesh]\npath = "bunny.stl"').mesh.path == "bunny.stl"
    assert scene_from_string('[mesh]\npath = "bunny.stl"', base_dir="/x/y").mesh.path == "/x/y/bunny.stl"


def test_save_writes_the_mesh_path_as_written(tmp_path):
    save_scene(ex.Scene(mesh=ex.MeshSpec(path="meshes/bunny.stl")), tmp_path / "s.toml")
    assert tomllib.loads((tmp_path / "s.toml").read_text("utf-8"))["mesh"] == {"path": "meshes/bunny.stl"}
    assert load_scene(tmp_path / "s.toml").mesh.path == str(tmp_path / "meshes" / "bunny.stl")


def test_scene_with_an_in_memory_mesh_cannot_be_saved(tmp_path):
    import pyvista as pv

    scene = ex.Scene(mesh=pv.Sphere())
    target = tmp_path / "s.toml"
    target.write_text("old", encoding="utf-8")
    with pytest.raises(SceneFileError) as info:
        save_scene(scene, target)
    assert info.value.field == "mesh" and str(target) in str(info.value)
    assert "in-memory mesh cannot be saved; use a built-in name or a file path" in str(info.value)
    assert target.read_text(encoding="utf-8") == "old"               # nothing half-changed
    assert os.listdir(tmp_path) == ["s.toml"]
    with pytest.raises(SceneFileError, match="in-memory mesh"):
        scene_to_url_param(scene)


def test_save_replaces_a_file_whole_and_reports_unwritable_targets(tmp_path):
    target = tmp_path / "s.toml"
    save_scene(ex.Scene(viewer="infinite"), target)
    save_scene(ex.Scene(), target)
    assert load_scene(target) == ex.Scene()
    assert sorted(os.listdir(tmp_path)) == ["s.toml"]
    assert oct(target.stat().st_mode & 0o777) == oct(0o666 & ~current_umask())
    with pytest.raises(SceneFileError, match=r"nowhere/s\.toml: cannot write"):
        save_scene(ex.Scene(), tmp_path / "nowhere" / "s.toml")


def test_file_problems_give_one_clear_error(tmp_path):
    cases = {
        "missing.toml": (None, "file not found"),
        "latin1.toml": (b'[mesh]\npath = "caf\xe9.stl"\n', "not UTF-8 text (byte 0xe9 on line 2)"),
        "huge.toml": (b"# " + b"x" * (sf.MAX_SCENE_BYTES + 10), "larger than 1 MiB"),
        "shot.png": (b"\x89PNG\r\n\x1a\n" + b"\0" * 20, "PNG image"),
    }
    for name, (content, words) in cases.items():
        if content is not None:
            (tmp_path / name).write_bytes(content)
        with pytest.raises(SceneFileError) as info:
            load_scene(tmp_path / name)
        assert str(info.value).startswith(str(tmp_path / name) + ": ") and words in str(info.value), name
    with pytest.raises(SceneFileError, match="is a folder"):
        load_scene(tmp_path)


def test_utf8_with_byte_order_mark_and_crlf_line_ends_load(tmp_path):
    path = tmp_path / "windows.toml"
    path.write_bytes(b'\xef\xbb\xbfviewer = "infinite"\r\n[material]\r\nks = 0.5\r\n')
    assert load_scene(path) == ex.Scene(viewer="infinite", material=ex.Material(ks=0.5))


def current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@pytest.fixture
def umask_027():
    old = os.umask(0o027)
    yield
    os.umask(old)


def test_a_new_scene_file_gets_the_usual_mode_and_an_existing_one_keeps_its_mode(tmp_path, umask_027):
    new = tmp_path / "new.toml"
    save_scene(ex.Scene(), new)
    assert oct(new.stat().st_mode & 0o777) == oct(0o640)             # 0666 less the umask 027
    private = tmp_path / "private.toml"
    private.write_text("old", encoding="utf-8")
    private.chmod(0o600)
    save_scene(ex.Scene(), private)
    assert oct(private.stat().st_mode & 0o777) == oct(0o600)
    shared = tmp_path / "shared.toml"
    shared.write_text("old", encoding="utf-8")
    shared.chmod(0o664)
    save_scene(ex.Scene(), shared)
    assert oct(shared.stat().st_mode & 0o777) == oct(0o664)
    assert load_scene(shared) == ex.Scene()
    assert sorted(os.listdir(tmp_path)) == ["new.toml", "private.toml", "shared.toml"]   # no temporaries


def test_saving_onto_a_folder_names_the_folder(tmp_path):
    with pytest.raises(SceneFileError) as info:
        save_scene(ex.Scene(), tmp_path)
    assert str(info.value).startswith(f"{tmp_path}: cannot write the file") and "folder" in str(info.value)
    assert ".tmp" not in str(info.value)


def within(seconds: int, call):
    """``call()``, failing the test (instead of hanging it) if it blocks for ``seconds``."""
    import signal

    def timeout(signum, frame):
        raise TimeoutError(f"blocked for {seconds} s")

    old = signal.signal(signal.SIGALRM, timeout)
    signal.alarm(seconds)
    try:
        return call()
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are a POSIX feature")
def test_a_named_pipe_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    with pytest.raises(SceneFileError) as info:
        within(5, lambda: load_scene(fifo))
    assert str(info.value) == (f"{fifo}: is a named pipe (FIFO), not a scene file "
                               "(only regular files are read)")


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_a_device_is_refused():
    with pytest.raises(SceneFileError, match=r"^/dev/zero: is a device, not a scene file"):
        within(5, lambda: load_scene("/dev/zero"))


def test_what_is_not_a_scene_is_named_by_its_type_never_by_its_address(tmp_path):
    import io

    for call in (lambda: scene_to_string(io.BytesIO(b"x")), lambda: scene_to_url_param(io.BytesIO()),
                 lambda: save_scene(io.BytesIO(), tmp_path / "s.toml")):
        with pytest.raises(SceneFileError) as info:
            call()
        assert "BytesIO" in str(info.value) and " at 0x" not in str(info.value)


# ---------------------------------------------------------- hostile text: refused before parsing

def deep_key(levels: int) -> str:
    return "a" + ".a" * (levels - 1) + " = 1\n"


@pytest.fixture
def no_parser(monkeypatch):
    """tomllib.loads fails the test if it is called: the text must be refused before it."""
    def loads(text, *args, **kwargs):
        raise AssertionError(f"tomllib.loads was called with {len(text)} characters")

    monkeypatch.setattr(sf.tomllib, "loads", loads)


@pytest.mark.parametrize(("levels", "reason"), [
    (9, "a key 9 levels deep (a.a.a…); a scene file allows at most 8"),
    (30_000, "a key 30000 levels deep (a.a.a…); a scene file allows at most 8"),     # 60 kB, 5 s before
    (50_000, "100004 characters long; a scene file allows at most 65536"),         # too long already
    (524_000, "1048004 characters long; a scene file allows at most 65536"),
])
def test_a_deep_dotted_key_is_refused_before_the_parser(levels, reason, no_parser):
    with pytest.raises(SceneFileError) as info:
        scene_from_string(deep_key(levels), source="scene.toml")
    assert str(info.value) == f"scene.toml: {reason}"
    assert info.value.field is None


def test_a_key_of_eight_parts_is_still_handed_to_the_parser():
    with pytest.raises(SceneFileError, match=r"unknown field"):        # parsed, then refused as a field
        scene_from_string(deep_key(8), source="scene.toml")


def test_a_deep_table_header_and_deep_nesting_are_refused_before_the_parser(no_parser):
    with pytest.raises(SceneFileError, match=r"^h\.toml: a key 20000 levels deep \(x\.x\.x…\)"):
        scene_from_string("[" + ".".join(["x"] * 20_000) + "]\n", source="h.toml")
    with pytest.raises(SceneFileError, match=r"^s\.toml: arrays or tables nested 50000 deep; a scene file "
                                             r"allows at most 8$"):
        scene_from_string("a = " + "[" * 50_000, source="s.toml")
    with pytest.raises(SceneFileError, match="nested 9 deep"):
        scene_from_string("a = {b = " * 9, source="s.toml")
    assert sf.MAX_SCENE_CHARS == 65536
    with pytest.raises(SceneFileError, match=r"^s\.toml: 65537 characters long; a scene file allows at most "
                                             r"65536$"):
        scene_from_string("#" * (sf.MAX_SCENE_CHARS + 1), source="s.toml")


def test_scene_text_up_to_the_size_limit_is_parsed():
    assert scene_from_string("#" * sf.MAX_SCENE_CHARS) == ex.Scene()


def test_a_deep_key_in_a_link_is_refused_before_the_parser(no_parser):
    for levels, reason in ((30_000, "a key 30000 levels deep (a.a.a…); a scene file allows at most 8"),
                           (524_000, "1048004 characters long; a scene file allows at most 65536")):
        text = deep_key(levels).encode()                            # at most 1 MiB: what a link unpacks to
        assert len(text) <= sf.MAX_SCENE_BYTES
        param = base64.urlsafe_b64encode(zlib.compress(text, 9)).rstrip(b"=").decode("ascii")
        assert len(param) < 2_000                                   # a short link ...
        with pytest.raises(SceneFileError) as info:
            scene_from_url_param(param)                             # ... refused before tomllib
        assert str(info.value) == f"<url>: {reason}"


def test_a_mebibyte_of_flat_toml_in_a_link_is_refused_before_the_parser(no_parser):
    text = ("x = [" + "0, " * 349_000 + "]\n").encode()             # flat, but 0.7 s of tomllib
    param = base64.urlsafe_b64encode(zlib.compress(text, 9)).rstrip(b"=").decode("ascii")
    assert len(text) <= sf.MAX_SCENE_BYTES and len(param) < 3_000
    with pytest.raises(SceneFileError, match=r"^<url>: 1047007 characters long; a scene file allows"):
        scene_from_url_param(param)


def test_a_deep_key_in_a_file_is_refused_before_the_parser(tmp_path, no_parser):
    path = tmp_path / "deep.toml"
    path.write_text(deep_key(30_000), encoding="utf-8")
    with pytest.raises(SceneFileError, match=r"deep\.toml: a key 30000 levels deep"):
        load_scene(path)


def test_dots_and_brackets_in_comments_and_strings_do_not_count():
    text = textwrap.dedent("""\
        # a.b.c.d.e.f.g.h.i [[[[[[[[[[ {{{{{{{{{{
        viewer = "infinite"   # x.x.x.x.x.x.x.x.x.x
        [mesh]
        path = "[[[[[[[[[[a.b.c.d.e.f.g.h.i.j]]]]]]]]]] \\"quoted\\" #.stl"
        [material]
        color = [0.5, 0.25, 0.125]  # [[[[[[[[[
        ks = 0.5
        [[lights]]
        kind = "point"
        position = [1.5, 2.5, 3.5]
        """)
    scene = scene_from_string(text)
    assert scene.mesh.path == '[[[[[[[[[[a.b.c.d.e.f.g.h.i.j]]]]]]]]]] "quoted" #.stl'
    assert scene.viewer == "infinite" and scene.material.ks == 0.5 and len(scene.lights) == 1
    literal = "[mesh]\npath = '''\n#.a.b.c.d.e.f.g.h.i\n\"\"\"[[[[[[[[[[{{{{{{{{{'''\n"
    assert scene_from_string(literal).mesh.path == '#.a.b.c.d.e.f.g.h.i\n"""[[[[[[[[[[{{{{{{{{{'
    # dotted keys of a few parts, as people write them, still load
    scene = scene_from_string("material.ks = 0.25\ncamera.view_angle = 40.0")
    assert scene.material.ks == 0.25 and scene.camera.view_angle == 40.0


# ------------------------------------------------------------------------------------ links

def _param(raw: bytes) -> str:
    return base64.urlsafe_b64encode(raw).rstrip(b"=").decode()


def test_url_param_is_compact():
    scene = load_scene(sf.example_path("sphere"))
    assert len(scene_to_url_param(scene)) < 300
    assert len(scene_to_url_param(scene)) < len(scene_to_string(scene)) / 4


@pytest.mark.parametrize(("param", "words"), [
    ("not a scene!", "allowed characters"),
    ("abcde", "damaged"),                                             # impossible base64 length
    (_param(b"plain text, not zlib"), "damaged"),
    (_param(zlib.compress(b'viewer = "local"')[:-3]), "damaged"),     # cut short
    (_param(zlib.compress(b'viewer = "local"') + b"xx"), "damaged"),  # trailing bytes
    (_param(zlib.compress(b"\xff\xfe")), "not UTF-8"),
    (_param(zlib.compress(b'viewer = "lokal"')), "viewer"),
    ("A" * (MAX_URL_PARAM_CHARS + 1), "longer than"),
])
def test_bad_url_param_gives_one_error(param, words):
    with pytest.raises(SceneFileError) as info:
        scene_from_url_param(param)
    assert str(info.value).startswith("<url>: ") and words in str(info.value)


def test_url_param_decompression_bomb_is_refused_without_inflating_it():
    bomb = zlib.compress(b"#" * (40 * sf.MAX_SCENE_BYTES), 9)      # 40 MiB of comment in 40 kB
    param = _param(bomb)
    assert len(param) <= MAX_URL_PARAM_CHARS                     # short enough to be tried
    with pytest.raises(SceneFileError, match="unpacks to more than"):
        scene_from_url_param(param)
    with pytest.raises(SceneFileError, match="unpacks to more than"):
        scene_from_url_param(_param(bomb[:20_000]))                 # cut short, still too big


# ---------------------------------------------------------------------------- shipped scenes

SHIPPED = sorted(sf.SCENES_DIR.glob("*.toml"))


def test_the_promised_example_scenes_ship():
    assert {"sphere", "coarse_plane", "blinn_infinite", "torus_two_lights", "attenuation"} <= {
        p.stem for p in SHIPPED}


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scene_loads_and_round_trips(path, tmp_path):
    scene = load_scene(path)
    assert scene_from_string(scene_to_string(scene)) == scene
    save_scene(scene, tmp_path / path.name)
    assert load_scene(tmp_path / path.name) == scene
    assert scene_from_url_param(scene_to_url_param(scene)) == scene
    assert isinstance(scene.mesh, ex.MeshSpec) and scene.mesh.path is None   # no download, no file


def test_sphere_scene_is_what_the_readme_runs():
    scene = load_scene("explorer/scenes/sphere.toml" if os.path.exists("explorer/scenes/sphere.toml")
                       else sf.example_path("sphere"))
    assert scene.mesh.name == "sphere" and scene.viewer == "local" and scene.view.shading == "pixel"
    assert sorted(light.kind for light in scene.lights) == ["directional", "point"]
    assert scene.view.models == ("phong", "blinn-phong")


def test_blinn_infinite_scene_meets_blinns_condition():
    scene = load_scene(sf.example_path("blinn_infinite"))
    assert scene.viewer == "infinite" and all(light.kind == "directional" for light in scene.lights)
    plan = ex.plan(scene.material, scene.lights, ambient=scene.ambient, model="blinn-phong",
                   **scene.view_kwargs())
    assert plan.halfway_constant


def test_attenuation_scene_has_point_lights_at_different_distances():
    scene = load_scene(sf.example_path("attenuation"))
    heights = [light.position[2] for light in scene.lights]
    assert len(set(heights)) == len(heights) >= 3
    assert all(light.kind == "point" and light.attenuation != (1.0, 0.0, 0.0) for light in scene.lights)


def test_coarse_plane_scene_hides_the_highlight_between_vertices():
    """The claim in coarse_plane.toml, checked with the core at the built mesh's vertices."""
    from explorer.renderer.meshes import build_mesh

    scene = load_scene(sf.example_path("coarse_plane"))
    assert scene.view.shading == "vertex" and scene.lights[0].kind == "point"
    mesh = build_mesh(scene.mesh)
    vertices = np.asarray(mesh.points, dtype=np.float64)
    normals = np.asarray(mesh.point_data["Normals"], dtype=np.float64)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    g = np.linspace(0.0, 1.0, 201)
    x, y = np.meshgrid(lo[0] + g * (hi[0] - lo[0]), lo[1] + g * (hi[1] - lo[1]))
    dense = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    for model in scene.view.models:
        kw = dict(ambient=scene.ambient, model=model, **scene.view_kwargs())
        at_vertices = ex.shade(vertices, normals, scene.material, scene.lights, **kw).max()
        between = ex.shade(dense, np.tile([0.0, 0.0, 1.0], (len(dense), 1)), scene.material, scene.lights,
                           **kw).max()
        assert between > 2.5 * at_vertices, model


