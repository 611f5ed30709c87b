"""The scene embedded in the PNG: written as an iTXt chunk, read back, damage refused."""

from __future__ import annotations

import io
import json
import os
import struct
import tomllib
import zlib

import numpy as np
import pytest
from PIL import Image, PngImagePlugin

import explorer as ex
from explorer.export import pngmeta
from explorer.export.pngmeta import (
    PngSceneError,
    png_bytes,
    read_embedded,
    read_scene,
    save_png,
)
from explorer.io.scenefile import example_path, load_scene, scene_to_string


@pytest.fixture(scope="module")
def scene() -> ex.Scene:
    return load_scene(example_path("sphere"))


@pytest.fixture(scope="module")
def image() -> Image.Image:
    rng = np.random.default_rng(1)
    return Image.fromarray(rng.integers(0, 256, (30, 40, 3), dtype=np.uint8), "RGB")


def chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """(type, payload) of every chunk, read with struct (independently of Pillow)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    out, pos = [], 8
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        out.append((kind, data[pos + 8:pos + 8 + length]))
        pos += 12 + length
    return out


def test_scene_is_an_uncompressed_itxt_chunk_before_the_pixels(scene, image) -> None:
    data = png_bytes(image, scene)
    kinds = [k for k, _ in chunks(data)]
    itxt = [p for k, p in chunks(data) if k == b"iTXt" and p.startswith(b"lighting-explorer-scene\0")]
    assert len(itxt) == 1
    assert kinds.index(b"iTXt") < kinds.index(b"IDAT")
    # keyword \0, compression flag 0, method 0, language \0, translated keyword \0, text
    key, rest = itxt[0].split(b"\0", 1)
    assert rest[:2] == b"\0\0"
    text = rest[2:].split(b"\0", 2)[2].decode("utf-8")
    assert text == scene_to_string(scene)


def test_pixels_are_stored_losslessly(scene, image) -> None:
    decoded = Image.open(io.BytesIO(png_bytes(image, scene)))
    np.testing.assert_array_equal(np.asarray(decoded), np.asarray(image))


def test_scene_and_options_read_back(scene, image) -> None:
    changed = scene.with_(viewer="infinite", material=scene.material.with_(ks=0.55, shininess=123.0))
    data = png_bytes(image, changed, options={"diff": True, "scale": 2})
    assert read_scene(data) == changed
    got, options = read_embedded(data)
    assert got == changed and got != scene
    assert options == {"diff": True, "mark_clipped": False, "scale": 2}


def test_save_png_writes_the_file_and_leaves_no_temporary(tmp_path, scene, image) -> None:
    path = tmp_path / "shot.png"
    save_png(image, path, scene)
    assert read_scene(path) == scene
    assert read_scene(str(path)) == scene
    assert [p.name for p in tmp_path.iterdir()] == ["shot.png"]


def test_a_png_without_the_chunk_is_refused_by_name(tmp_path, image) -> None:
    path = tmp_path / "holiday.png"
    image.save(path)
    with pytest.raises(PngSceneError, match="holiday.png: this PNG has no embedded scene"):
        read_scene(path)
    assert issubclass(PngSceneError, ValueError)


@pytest.mark.parametrize("damage", ["flip a text byte", "flip a pixel byte", "truncate"])
def test_a_damaged_png_is_refused_by_name(tmp_path, scene, image, damage) -> None:
    data = bytearray(png_bytes(image, scene))
    if damage == "flip a text byte":
        data[data.index(b"[material]") + 3] ^= 0x20
    elif damage == "flip a pixel byte":
        data[data.index(b"IDAT") + 20] ^= 0xFF
    else:
        data = data[: len(data) // 2]
    path = tmp_path / "broken.png"
    path.write_bytes(bytes(data))
    with pytest.raises(PngSceneError, match=r"broken\.png: damaged PNG file"):
        read_scene(path)


def test_not_a_png_and_missing_files_are_refused(tmp_path) -> None:
    with pytest.raises(PngSceneError, match="not a PNG file"):
        read_scene(b"GIF89a not a png")
    with pytest.raises(PngSceneError, match=r"nothere\.png: file not found"):
        read_scene(tmp_path / "nothere.png")


def png_with_text(**texts: str) -> bytes:
    info = PngImagePlugin.PngInfo()
    for key, value in texts.items():
        info.add_itxt(key.replace("_", "-"), value)
    buffer = io.BytesIO()
    Image.new("RGB", (8, 8)).save(buffer, format="PNG", pnginfo=info)
    return buffer.getvalue()


def test_an_invalid_embedded_scene_is_refused_with_the_scene_files_reason() -> None:
    data = png_with_text(lighting_explorer_scene="[material]\nks = 5\n")
    with pytest.raises(PngSceneError, match=r"embedded scene is not valid: .*material\.ks"):
        read_scene(data)
    data = png_with_text(lighting_explorer_scene="import os; os.system('touch /tmp/x')")
    with pytest.raises(PngSceneError, match="TOML syntax error"):
        read_scene(data)


def test_bad_options_are_refused_and_missing_options_take_defaults(scene) -> None:
    text = scene_to_string(scene)
    _, options = read_embedded(png_with_text(lighting_explorer_scene=text))
    assert options == pngmeta.OPTION_DEFAULTS
    for bad, reason in (("{not json", "not JSON"), ("[1, 2]", "JSON object"),
                        ('{"diff": "yes"}', "'diff' must be true or false"),
                        ('{"scale": 99}', r"'scale' must be a whole number in \[1, 8\]"),
                        ('{"colour": 1}', "unknown render option 'colour'")):
        data = png_with_text(lighting_explorer_scene=text, lighting_explorer_render=bad)
        with pytest.raises(PngSceneError, match=reason):
            read_embedded(data)
    with pytest.raises(PngSceneError, match="scale"):
        png_bytes(Image.new("RGB", (4, 4)), scene, options={"scale": 0})


def test_png_bytes_refuses_what_is_not_a_scene(image) -> None:
    with pytest.raises(ValueError, match="explorer.Scene"):
        png_bytes(image, {"mesh": "sphere"})


def test_crc_check_is_what_pillow_enforces(scene, image) -> None:
    """A chunk with a recomputed CRC but different text parses: the CRC guards against damage,
    the scene-file parser against nonsense."""
    data = png_bytes(image, scene)
    start = data.index(b"lighting-explorer-scene") - 8
    (length,) = struct.unpack(">I", data[start:start + 4])
    payload = data[start + 8:start + 8 + length].replace(b"ka = 0.1", b"ka = 0.2")
    chunk = b"iTXt" + payload
    fixed = data[:start] + struct.pack(">I", len(payload)) + chunk + \
        struct.pack(">I", zlib.crc32(chunk)) + data[start + 12 + length:]
    assert read_scene(fixed).material.ka == 0.2


# ------------------------------------------------------------- hostile chunks, refused before parsing

def deep_key(levels: int) -> str:
    return "a" + ".a" * (levels - 1) + " = 1\n"


@pytest.mark.parametrize(("levels", "reason"), [
    (30_000, "a key 30000 levels deep (a.a.a…); a scene file allows at most 8"),
    (50_000, "100004 characters long; a scene file allows at most 65536"),
])
def test_a_deep_key_in_a_compressed_scene_chunk_is_refused_before_tomllib(monkeypatch, levels,
                                                                         reason) -> None:
    info = PngImagePlugin.PngInfo()
    info.add_itxt(pngmeta.SCENE_KEY, deep_key(levels), zip=True)
    buffer = io.BytesIO()
    Image.new("RGB", (8, 8)).save(buffer, format="PNG", pnginfo=info)
    data = buffer.getvalue()
    assert len(data) < 2_000                                    # a small PNG ...
    monkeypatch.setattr(tomllib, "loads", lambda *a, **k: pytest.fail("tomllib.loads was called"))
    with pytest.raises(PngSceneError) as err:                   # ... refused before the parser
        read_scene(data)
    assert str(err.value) == f"PNG data: the embedded scene is not valid: {reason}"


def test_deeply_nested_options_are_refused_before_json(scene, monkeypatch) -> None:
    data = png_with_text(lighting_explorer_scene=scene_to_string(scene),
                         lighting_explorer_render="[" * 100_000)
    monkeypatch.setattr(json, "loads", lambda *a, **k: pytest.fail("json.loads was called"))
    with pytest.raises(PngSceneError) as err:
        read_embedded(data)
    assert str(err.value) == ("PNG data: 100000 characters long; the 'lighting-explorer-render' text "
                              "chunk (one flat JSON object) allows at most 4096")
    data = png_with_text(lighting_explorer_scene=scene_to_string(scene),
                         lighting_explorer_render="[" * 4000)
    with pytest.raises(PngSceneError) as err:
        read_embedded(data)
    assert str(err.value) == ("PNG data: arrays or objects nested 4000 deep; the 'lighting-explorer-"
                              "render' text chunk (one flat JSON object) allows at most 1")
    nested = png_with_text(lighting_explorer_scene=scene_to_string(scene),
                           lighting_explorer_render='{"diff": {"x": 1}}')
    with pytest.raises(PngSceneError, match="nested 2 deep"):
        read_embedded(nested)[1]
    long = png_with_text(lighting_explorer_scene=scene_to_string(scene),
                         lighting_explorer_render="{" + " " * 5000 + "}")
    with pytest.raises(PngSceneError, match="5002 characters long"):
        read_embedded(long)[1]


# ------------------------------------------------------------------- what is read and how it is named

def test_bytes_and_binary_files_are_read_and_named_without_an_address(scene, image, tmp_path) -> None:
    data = png_bytes(image, scene)
    assert read_scene(io.BytesIO(data)) == scene
    assert read_scene(bytearray(data)) == scene and read_scene(memoryview(data)) == scene
    with pytest.raises(PngSceneError) as err:
        read_scene(io.BytesIO(b"GIF89a not a png"))
    assert str(err.value) == "PNG data (BytesIO): not a PNG file (no PNG signature)"
    with pytest.raises(PngSceneError) as err:
        read_embedded(io.BytesIO(b"\x89PNG\r\n\x1a\n"))
    assert str(err.value).startswith("PNG data (BytesIO): damaged PNG file")
    path = tmp_path / "shot.png"
    path.write_bytes(data)
    with open(path, "rb") as fh:
        assert read_scene(fh) == scene                           # a file object names itself
    with pytest.raises(PngSceneError) as err:
        read_scene(object())
    assert str(err.value).endswith("got object") and " at 0x" not in str(err.value)


def test_a_named_pipe_or_a_folder_is_refused_without_blocking(tmp_path) -> None:
    import signal

    fifo = tmp_path / "shot.png"
    os.mkfifo(fifo)
    signal.signal(signal.SIGALRM, lambda *a: pytest.fail("reading the named pipe blocked"))
    signal.alarm(5)
    try:
        with pytest.raises(PngSceneError) as err:
            read_scene(fifo)
        assert str(err.value) == (f"{fifo}: is a named pipe (FIFO), not a PNG file "
                                  "(only regular files are read)")
        with pytest.raises(PngSceneError, match="named pipe"):
            pngmeta.is_png(fifo)
    finally:
        signal.alarm(0)
    with pytest.raises(PngSceneError, match="is a folder, not a PNG file"):
        read_scene(tmp_path)


# ------------------------------------------------------------------------------------ the file mode

@pytest.fixture
def umask_027():
    old = os.umask(0o027)
    yield
    os.umask(old)


def test_a_new_png_gets_the_usual_mode_and_an_existing_one_keeps_its_mode(tmp_path, scene, image,
                                                                          umask_027) -> None:
    new = tmp_path / "new.png"
    save_png(image, new, scene)
    assert oct(new.stat().st_mode & 0o777) == oct(0o640)              # 0666 less the umask, not 0600
    for mode in (0o644, 0o600, 0o664):
        old = tmp_path / f"old-{mode:o}.png"
        old.write_bytes(b"old")
        old.chmod(mode)
        save_png(image, old, scene)
        assert oct(old.stat().st_mode & 0o777) == oct(mode)
        assert read_scene(old) == scene
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temporaries left


def test_writing_onto_a_folder_names_the_folder_not_a_temporary_file(tmp_path, scene, image) -> None:
    with pytest.raises(OSError) as err:
        save_png(image, tmp_path, scene)
    assert err.value.filename == str(tmp_path) and "folder" in str(err.value)
    with pytest.raises(OSError) as err:
        save_png(image, tmp_path / "nowhere" / "x.png", scene)
    assert err.value.filename == str(tmp_path / "nowhere" / "x.png")
    assert err.value.strerror == f"the folder {tmp_path / 'nowhere'} does not exist"
    assert not list(tmp_path.iterdir())
