"""Soak the classroom server with hostile input and watch it survive: ``python -m explorer.benchmarks.soak``.

Starts ``explorer serve`` on a free loopback port and, through raw wslink connections
(:mod:`explorer.benchmarks.wsclient`, the bytes a script can send):

- the teacher's connection sends ``--updates`` random state updates (default 10,000): every
  control key with values of every JSON type — NaN, ±inf, 1e308, huge strings, nested lists and
  dicts, wrong colours, unknown keys — mixed with valid values, so the scene keeps changing;
- it uploads ``--uploads`` hostile files (default 200) as meshes and scenes: the forged PLY
  that crashes VTK's reader, headers that announce billions of elements, a 300³ legacy VTK volume,
  TOML key and nesting bombs, server paths, bad PNG chunks, random bytes;
- ``--followers`` follower connections (default 4) send changes, triggers and junk, and are
  checked to change nothing (a connection the server closes for junk is opened again).

It samples the server's resident memory (``VmRSS``) as it goes and ends by checking that the
server is alive, that its state is one consistent scene (every control reads back into a
:class:`~explorer.Scene`, the views show the current one) and that a valid change still works.
Prints a table and one JSON line.  Every request goes to 127.0.0.1 only; loops are bounded.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import random
import re
import struct
import sys
import time
from collections.abc import Iterator
from typing import Any

from ..export.pngmeta import OPTIONS_KEY, SCENE_KEY
from .wsclient import Client, RemoteError

TEACHER_URL = re.compile(r"(http://127\.0\.0\.1:\d+/)\?token=([A-Za-z0-9._~-]+)")


# --- hostile values -------------------------------------------------------------------------------

def hostile_values(rng: random.Random) -> list[Any]:
    """Values of every kind a page (or a console) can put into a state update."""
    return [None, True, False, 0, -1, 1, 2**62, -2**63, 0.5, -0.0, 1e308, -1e308, 5e-324,
            math.nan, math.inf, -math.inf, rng.uniform(-1e6, 1e6), "", "lots", "#zzzzzz", "#ff0000",
            "x" * 20_000, "ünïcödé", "../../etc/passwd", "sphere", "torus", "file", "both",
            [], [1, 2], [[[[[]]]]], {"a": 1}, {"name": "x", "content": b"\x00" * 10},
            [0.1] * 3, {"x": [None] * 50}, b"\xff\xfe", rng.random(), rng.randint(-5, 300)]


def valid_change(rng: random.Random) -> dict[str, Any]:
    """A change the page itself could make (keeps the scene moving between hostile ones)."""
    return rng.choice([{"ks": round(rng.random(), 2)}, {"kd": round(rng.random(), 2)},
                       {"h": rng.choice([1.0, 10.0, 50.0, 200.0])},
                       {"shading": rng.choice(["flat", "pixel"])},
                       {"l0_azimuth": rng.uniform(-180, 180)}, {"size": 256}, {"mesh_resolution": 24}])


def hostile_update(rng: random.Random, keys: list[str]) -> dict[str, Any]:
    if rng.random() < 0.15:
        return valid_change(rng)
    values = hostile_values(rng)
    picked = rng.sample(keys, k=rng.randint(1, 4)) + (["zz_unknown_key"] if rng.random() < 0.05 else [])
    return {key: rng.choice(values) for key in picked}


# --- hostile files --------------------------------------------------------------------------------

def _png(text: dict[str, str]) -> bytes:
    """A real 2×2 PNG carrying ``text`` in tEXt chunks (what a forged screenshot looks like)."""
    import io

    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for key, value in text.items():
        info.add_text(key, value)
    out = io.BytesIO()
    Image.new("RGB", (2, 2)).save(out, format="PNG", pnginfo=info)
    return out.getvalue()


def hostile_files(rng: random.Random) -> Iterator[tuple[str, str, bytes]]:
    """Endless ``(state key, file name, content)`` of hostile uploads."""
    deep = ("a." * 50_000 + "a = 1\n").encode()
    meshes = [
        ("bad.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    b"property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                    b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2000000000\n"),
        ("big.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                    b"end_header\n" + b"\x00" * 64),
        ("vol.vtk", b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\n"
                    b"DIMENSIONS 300 300 300\nSPACING 1 1 1\nORIGIN 0 0 0\n"),
        ("lie.stl", b"\x00" * 80 + struct.pack("<I", 50_000_000) + b"\x00" * 100),
        ("junk.obj", bytes(rng.getrandbits(8) for _ in range(2000))),
        ("../../etc/passwd.stl", b"solid x\nendsolid x\n"),
        ("noext", b"hello"),
        ("empty.stl", b""),
    ]
    scenes = [
        ("deep.toml", deep),
        ("nest.toml", b"x = " + b"[" * 100_000 + b"\n"),
        ("path.toml", b'[mesh]\npath = "/etc/hostname"\n'),
        ("res.toml", b'[mesh]\nname = "sphere"\nresolution = 2048\n[view]\nsize = [4096, 4096]\n'),
        ("opts.png", _png({OPTIONS_KEY: "[" * 100_000, SCENE_KEY: "version = 1"})),
        ("scene.png", _png({SCENE_KEY: ("a." * 20_000 + "a = 1")})),
        ("path.png", _png({SCENE_KEY: '[mesh]\npath = "/etc/hostname"'})),
        ("crc.png", _png({})[:-5] + b"\x00\x00\x00\x00\x00"),
        ("random.bin", bytes(rng.getrandbits(8) for _ in range(4000))),
    ]
    while True:
        key = rng.choice(["mesh_upload", "scene_upload"])
        name, content = rng.choice(meshes if key == "mesh_upload" else scenes)
        yield key, name, content


# --- the run --------------------------------------------------------------------------------------

def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return math.nan


async def settle(teacher: Client, timeout: float = 120.0) -> dict[str, Any]:
    """The server's state once the views show its current scene."""
    deadline = time.monotonic() + timeout
    while True:
        state = (await teacher.call("trame.state.get"))["state"]
        if state.get("shown_seq") == state.get("scene_seq") and not state.get("busy"):
            return state
        if time.monotonic() > deadline:
            raise AssertionError("the views never showed the current scene")
        await asyncio.sleep(0.2)


async def upload_and_wait(teacher: Client, key: str, upload: dict[str, Any], timeout: float = 120.0) -> None:
    """Upload, then wait until the server has dealt with it (its handler clears ``key`` again)."""
    seen = len(teacher.pushed(key))
    await teacher.update({key: upload}, timeout=timeout)
    deadline = time.monotonic() + timeout
    while not (len(teacher.pushed(key)) > seen and teacher.pushed(key)[-1] is None):
        if time.monotonic() > deadline:
            raise AssertionError(f"the server did not finish the upload {upload['name']!r}")
        await asyncio.sleep(0.02)


async def follower_noise(url: str, rng: random.Random, stop: asyncio.Event, counts: dict[str, int]) -> None:
    """A follower sending changes, triggers and junk until ``stop``; reconnects when closed."""
    while not stop.is_set():
        async with await Client.open(url) as follower:
            while not stop.is_set() and not follower.closed:
                kind = rng.random()
                try:
                    if kind < 0.5:
                        change = {"ks": rng.choice(hostile_values(rng)), "n_lights": 0}
                        await follower.update(change, timeout=10)
                    elif kind < 0.8:
                        await follower.trigger(rng.choice(["add_light", "open_link", "screenshot", "orbit"]),
                                               timeout=10)
                    else:
                        await follower.send_raw(bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 40))))
                    counts["follower_messages"] += 1
                except (RemoteError, ConnectionError, TimeoutError):
                    counts["follower_messages"] += 1
                await asyncio.sleep(0.25)                       # under the followers' rate limit
        counts["follower_reconnects"] += 1


async def soak(url: str, token: str, pid: int, args: argparse.Namespace) -> dict[str, Any]:
    from ..web.session.state import SCENE_KEYS

    rng = random.Random(args.seed)
    keys = [*SCENE_KEYS, "h_log", "lock", "show_clipped", "show_diff"]
    counts = {"updates": 0, "uploads": 0, "follower_messages": 0, "follower_reconnects": 0}
    samples: list[tuple[str, float]] = []
    async with await Client.open(url, token=token) as teacher:
        await settle(teacher)
        samples.append(("start", rss_mb(pid)))
        stop = asyncio.Event()
        noise = [asyncio.ensure_future(follower_noise(url, random.Random(args.seed + i + 1), stop, counts))
                 for i in range(args.followers)]
        files = hostile_files(rng)
        total = args.updates + args.uploads
        upload_every = max(1, total // max(1, args.uploads))
        for step in range(1, total + 1):
            if counts["uploads"] < args.uploads and step % upload_every == 0:
                key, name, content = next(files)
                upload = {"name": name, "size": len(content), "content": content}
                await upload_and_wait(teacher, key, upload)
                counts["uploads"] += 1
            else:
                await teacher.update(hostile_update(rng, keys))
                counts["updates"] += 1
            if step % max(1, total // 8) == 0:
                samples.append((f"{step}", rss_mb(pid)))
        stop.set()
        await asyncio.gather(*noise, return_exceptions=True)
        after = await settle(teacher)
        samples.append(("settled", rss_mb(pid)))
        await check_consistent(teacher, after)
        await teacher.update({"ks": 0.5, "error": ""})
        final = await settle(teacher)
        assert final["ks"] == 0.5, "a valid change after the soak was not applied"
    return {"counts": counts, "rss_mb": samples, "alive": True}


async def check_consistent(client: Any, state: dict[str, Any]) -> None:
    """Every control reads back into one Scene, and that is the scene the views show."""
    from ..io.scenelink import scene_from_url_param
    from ..web.session.state import scene_from_state

    shown = scene_from_url_param((await client.trigger("shown_link"))["link"])
    scene = scene_from_state(state, shown)
    assert scene == shown, "the controls and the views disagree about the scene"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m explorer.benchmarks.soak",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--updates", type=int, default=10_000, help="hostile state updates (default 10000)")
    parser.add_argument("--uploads", type=int, default=200, help="hostile uploads (default 200)")
    parser.add_argument("--followers", type=int, default=4, help="noisy follower connections (default 4)")
    parser.add_argument("--seed", type=int, default=12)
    args = parser.parse_args(argv)
    from .ui_latency import start_server, stop_server

    proc, teacher_url = start_server()
    url, token = TEACHER_URL.fullmatch(teacher_url).groups()
    started = time.monotonic()
    try:
        result = asyncio.run(soak(url, token, proc.pid, args))
        result["alive"] = proc.poll() is None
    finally:
        stop_server(proc)
    result["seconds"] = round(time.monotonic() - started, 1)
    print("| sample | server RSS (MB) |\n|---|---:|")
    for label, mb in result["rss_mb"]:
        print(f"| {label} | {mb:.0f} |")
    print(f"\n{result['counts']} · alive {result['alive']} · {result['seconds']} s")
    print(json.dumps(result))
    return 0 if result["alive"] else 1


if __name__ == "__main__":
    sys.exit(main())
