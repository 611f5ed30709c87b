"""What one JupyterHub user's explorer costs in memory:
``python tests/web/server/jupyterhub_memory.py [--users N]``.

Runs the test's hub (:mod:`jupyterhub_harness`) with N users; each user's kernel runs
``v = ex.show()`` and their page paints in headless Chromium through the hub's proxy; then each
page changes the scene a few times (as a student would) and the kernel sets ``v.scene``.  For each
user's single-user server and kernel it prints RSS, PSS and private memory from
``/proc/PID/smaps_rollup`` (and the peak RSS, ``VmHWM`` of ``/proc/PID/status``) after the first
paint and after that use, and the node's shared part (the hub and its proxy).  ``--prefix`` adds
what ``pip install --prefix`` put there to the single-user servers (JupyterLab, as an image has
it); ``--numba-cache`` sets their NUMBA_CACHE_DIR.  A measurement, never asserted:
docs/classroom.md quotes it.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))     # tests/: the shared helpers
from helpers.jupyterhub_harness import Hub  # noqa: E402
from helpers.server import CHROMIUM, CHROMIUM_ARGS  # noqa: E402
from test_jupyterhub import PAINTED, SPHERE, SRC, TORUS, Shown, open_notebook  # noqa: E402

FIELDS = ("Rss", "Pss", "Private_Clean", "Private_Dirty")


def memory(pid: int) -> dict[str, float]:
    """RSS, PSS, private memory (clean + dirty) and peak RSS of process ``pid`` in MB (10⁶ bytes)."""
    values = {}
    with open(f"/proc/{pid}/smaps_rollup") as rollup, open(f"/proc/{pid}/status") as status:
        for line in [*rollup, *status]:
            name, _, rest = line.partition(":")
            if name in (*FIELDS, "VmHWM"):
                values[name] = int(rest.split()[0]) * 1024 / 1e6
    return {"RSS": values["Rss"], "PSS": values["Pss"],
            "private": values["Private_Clean"] + values["Private_Dirty"], "peak": values["VmHWM"]}


def cpu_model() -> str:
    """The CPU's name from /proc/cpuinfo (or the machine's architecture)."""
    with open("/proc/cpuinfo") as info:
        names = [line.split(":", 1)[1].strip() for line in info if line.startswith("model name")]
    return names[0] if names else platform.machine()


def prefix_environment(prefix: Path | None) -> dict[str, str]:
    """The variables that make the single-user server load what ``pip install --prefix`` put there."""
    if prefix is None:
        return {}
    (site,) = prefix.glob("lib/python3*/site-packages")
    return {"PYTHONPATH": str(site), "JUPYTER_CONFIG_PATH": str(prefix / "etc" / "jupyter"),
            "JUPYTER_PATH": str(prefix / "share" / "jupyter")}


def row(label: str, pids: list[int]) -> str:
    total = {key: sum(memory(pid)[key] for pid in pids) for key in ("RSS", "PSS", "private", "peak")}
    return (f"| {label} | {total['RSS']:.0f} | {total['PSS']:.0f} | {total['private']:.0f} "
            f"| {total['peak']:.0f} |")


def use(seen, kernel) -> None:
    """A few changes on the page, then one from the kernel, each waited for until painted."""
    for ks in (0.1, 0.5, 0.8):
        before = seen.frame.evaluate("window.trame.state.get('scene_seq')")
        seen.frame.evaluate("ks => window.trame.state.update({ks})", ks)
        seen.frame.wait_for_function(f"b => window.trame.state.get('scene_seq') !== b && ({PAINTED})()",
                                     arg=before, timeout=60_000)
    kernel.run(f"v.scene = ex.load_scene({TORUS!r})")
    seen.frame.wait_for_function(f"() => ({PAINTED})() && window.trame.state.get('mesh_name') === 'torus'",
                                 timeout=60_000)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--users", type=int, default=2)
    parser.add_argument("--numba-cache", type=Path, help="NUMBA_CACHE_DIR for the kernels (an empty "
                        "folder: they compile the loops themselves, as an image without a warmed cache)")
    parser.add_argument("--prefix", type=Path, help="a pip --prefix with more for the single-user "
                        "server (e.g. jupyterlab, as a single-user image has it)")
    args = parser.parse_args()
    users = [f"student{i}" for i in range(1, args.users + 1)]
    from playwright.sync_api import sync_playwright

    folder = Path(tempfile.mkdtemp(prefix="explorer-hub-"))
    environment = prefix_environment(args.prefix)
    if args.numba_cache is not None:
        environment["NUMBA_CACHE_DIR"] = str(args.numba_cache.resolve())
    hub = Hub(folder, users, environment=environment)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            shown, pages, servers = {}, {}, {}
            for user in users:
                kernel = hub.kernel(user)
                servers[user] = hub.spawn(user)
                start = time.monotonic()
                cell = f"import explorer as ex\nv = ex.show(ex.load_scene({SPHERE!r}))"
                (html,) = kernel.html(kernel.run(cell))
                path, _, port, token = SRC.search(html).groups()
                shown[user] = Shown(kernel, html, path, int(port), token)
                pages[user] = open_notebook(browser, hub, user, shown[user])
                print(f"{user}: ex.show() → painted: {time.monotonic() - start:.1f} s", flush=True)
            time.sleep(5)
            print(f"{cpu_model()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}; "
                  f"{len(users)} users, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
            print("| process (MB) | RSS | PSS | private | peak RSS |\n|---|---|---|---|---|")
            for user in users:
                print(row(f"{user}: server + kernel, painted", [servers[user], shown[user].kernel.pid]))
            for user in users:
                use(pages[user], shown[user].kernel)
            time.sleep(5)
            for user in users:
                print(row(f"{user}: server + kernel, after use", [servers[user], shown[user].kernel.pid]))
                print(row(f"{user}: kernel alone", [shown[user].kernel.pid]))
            others = sorted(hub.pids - set(servers.values()) - {s.kernel.pid for s in shown.values()})
            print(row("the hub and its proxy (once per node)", others))
            browser.close()
    finally:
        hub.stop()
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
