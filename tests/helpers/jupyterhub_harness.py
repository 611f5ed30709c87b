"""A real JupyterHub on 127.0.0.1 for the tests, and kernels of its users driven over its REST API.

:class:`Hub` runs ``python -m jupyterhub`` (JupyterHub's own configurable-http-proxy from npm in
front, DummyAuthenticator, SimpleLocalProcessSpawner: single-user servers as the current user,
homes in a temporary folder) on free loopback ports.  The test drives it as a service with its
own API token: it starts a user's server, opens a kernel there and runs cells through the
kernel's websocket (``/user/NAME/api/kernels/ID/channels``), as JupyterLab would; the kernel runs
on this test run's Python with this checkout first on ``PYTHONPATH``.  ``Hub.stop()`` stops the hub
(which stops the proxy and every single-user server, whose kernels go with them) and checks
that every process it knew of is gone, killing by pid only one that is not.

configurable-http-proxy is found on ``PATH`` or where ``tools/setup-system --test`` installs it:
:data:`CHP_FOLDER`.
"""

from __future__ import annotations

import asyncio
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
#: Where ``sh tools/setup-system --test`` installs configurable-http-proxy with npm (not /usr).
CHP_FOLDER = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "lighting-explorer" / "node"
SERVICE = "lighting-explorer-test"
PASSWORD = "explorer-test-password"

CONFIG = """\
c = get_config()  # noqa: F821 - JupyterHub's config loader defines it
c.JupyterHub.ip = "127.0.0.1"
c.JupyterHub.port = {port}
c.JupyterHub.hub_ip = "127.0.0.1"
c.JupyterHub.hub_port = {hub_port}
c.ConfigurableHTTPProxy.api_url = "http://127.0.0.1:{api_port}"
c.ConfigurableHTTPProxy.command = [{chp!r}]
c.JupyterHub.authenticator_class = "dummy"
c.DummyAuthenticator.password = {password!r}
c.Authenticator.allowed_users = set({users!r})
c.JupyterHub.spawner_class = "simple"
c.SimpleLocalProcessSpawner.home_dir_template = {homes!r} + "/{{username}}"
c.Spawner.cmd = [{python!r}, "-m", "jupyterhub.singleuser"]
c.Spawner.args = {args!r}
c.Spawner.environment = {environment!r}
c.Spawner.start_timeout = 60
c.Spawner.http_timeout = 60
c.JupyterHub.services = [{{"name": {service!r}, "api_token": {token!r}}}]
c.JupyterHub.load_roles = [{{"name": "lighting-explorer-test-driver", "services": [{service!r}],
    "scopes": ["admin:users", "admin:servers", "admin:server_state", "access:servers"]}}]
"""


def configurable_http_proxy() -> str:
    """The configurable-http-proxy command: on PATH, else in :data:`CHP_FOLDER`."""
    local = CHP_FOLDER / "node_modules" / ".bin" / "configurable-http-proxy"
    found = shutil.which("configurable-http-proxy") or (str(local) if local.exists() else None)
    if found is None:
        raise RuntimeError("configurable-http-proxy (JupyterHub's proxy, from npm) is not installed: run "
                           f"`sh tools/setup-system --test`, or `npm install --prefix {CHP_FOLDER} "
                           "configurable-http-proxy`")
    return found


def single_user_environment(extra: Mapping[str, str]) -> dict[str, str]:
    """``extra`` with this checkout first on ``PYTHONPATH`` (the kernel imports this explorer)."""
    path = os.pathsep.join(p for p in (str(ROOT), extra.get("PYTHONPATH", "")) if p)
    return {**extra, "PYTHONPATH": path}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


class Hub:
    """A running JupyterHub for ``users`` (all with :data:`PASSWORD`) in ``folder``; ``environment``
    is added to the single-user servers' (whose ``PYTHONPATH`` starts with this checkout)."""

    def __init__(self, folder: Path, users: Sequence[str], timeout: float = 60.0,
                 environment: Mapping[str, str] | None = None) -> None:
        self.folder, self.users = folder, tuple(users)
        self.token = secrets.token_hex(24)
        port = free_port()
        self.url = f"http://127.0.0.1:{port}/"
        (folder / "homes").mkdir(parents=True, exist_ok=True)
        args = ["--allow-root"] if os.geteuid() == 0 else []
        (folder / "jupyterhub_config.py").write_text(CONFIG.format(
            port=port, hub_port=free_port(), api_port=free_port(), chp=configurable_http_proxy(),
            password=PASSWORD, users=sorted(self.users), homes=str(folder / "homes"),
            python=sys.executable, args=args, environment=single_user_environment(environment or {}),
            service=SERVICE, token=self.token))
        self.log = folder / "jupyterhub.log"
        with open(self.log, "wb") as log:
            self.proc = subprocess.Popen([sys.executable, "-m", "jupyterhub", "-f", "jupyterhub_config.py"],
                                         cwd=folder, stdout=log, stderr=subprocess.STDOUT)
        self.pids: set[int] = {self.proc.pid}
        try:
            self._wait_until_up(timeout)
        except BaseException:
            self.stop()
            raise

    def _wait_until_up(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while True:
            if self.proc.poll() is not None:
                raise RuntimeError(f"jupyterhub exited ({self.proc.returncode}):\n{self.log.read_text()}")
            try:
                self.api("GET", "users")
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        pid_file = self.folder / "jupyterhub-proxy.pid"
        if pid_file.exists():
            self.pids.add(int(pid_file.read_text()))

    def api(self, method: str, path: str, body: Any = None) -> Any:
        """A call to the hub's REST API (``/hub/api/PATH``) as the test's service; its JSON."""
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(f"{self.url}hub/api/{path}", data=data, method=method,
                                         headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(request, timeout=30) as response:
            text = response.read()
        return json.loads(text) if text else None

    def spawn(self, user: str, timeout: float = 60.0) -> int:
        """Start ``user``'s single-user server and wait until it is ready; its pid."""
        try:
            self.api("POST", f"users/{user}/server")
        except urllib.error.HTTPError as e:
            if e.code != 400:                      # 400: already running
                raise
        deadline = time.monotonic() + timeout
        while True:
            server = self.api("GET", f"users/{user}")["servers"].get("", {})
            if server.get("ready"):
                pid = int(server["state"]["pid"])
                self.pids.add(pid)
                return pid
            if time.monotonic() > deadline:
                raise RuntimeError(f"{user}'s server did not start:\n{self.log.read_text()}")
            time.sleep(0.3)

    def kernel(self, user: str) -> HubKernel:
        """A new kernel in ``user``'s server (started first if needed)."""
        self.spawn(user)
        kernel = HubKernel(self, user)
        self.pids.add(kernel.pid)
        return kernel

    def stop(self) -> list[int]:
        """Stop the hub (it stops the proxy and the servers); the pids that had to be killed."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        deadline = time.monotonic() + 15
        while any(alive(pid) for pid in self.pids) and time.monotonic() < deadline:
            time.sleep(0.2)
        killed = [pid for pid in self.pids if alive(pid)]
        for pid in killed:
            os.kill(pid, signal.SIGKILL)
        return killed


class HubKernel:
    """A kernel in a user's single-user server, behind the hub's proxy: ``run(code)`` → its outputs."""

    def __init__(self, hub: Hub, user: str) -> None:
        self.hub, self.user = hub, user
        base = f"{hub.url}user/{user}/api/kernels"
        request = urllib.request.Request(base, data=b"{}", method="POST",
                                         headers={"Authorization": f"token {hub.token}"})
        with urllib.request.urlopen(request, timeout=60) as response:
            self.id = json.loads(response.read())["id"]
        self.session = uuid.uuid4().hex
        self.channels = f"ws{base[4:]}/{self.id}/channels?session_id={self.session}"
        self.pid = int(self.text("import os; print(os.getpid())"))

    def run(self, code: str, timeout: float = 120.0) -> list[dict[str, Any]]:
        """Execute ``code`` as a cell; its outputs (``output_type`` and content, as in a notebook).
        A failing cell raises ``RuntimeError`` with the kernel's traceback."""
        from helpers.server import run_async

        return run_async(self._execute(code, timeout))

    def text(self, code: str) -> str:
        """What ``code`` prints (its stdout) and its value's text."""
        parts = [out["text"] if out["output_type"] == "stream" else out["data"].get("text/plain", "")
                 for out in self.run(code) if out["output_type"] in ("stream", "execute_result")]
        return "".join(parts).strip()

    def _request(self, code: str) -> dict[str, Any]:
        return {"header": {"msg_id": uuid.uuid4().hex, "msg_type": "execute_request", "username": self.user,
                           "session": self.session, "version": "5.3"},
                "parent_header": {}, "metadata": {}, "channel": "shell", "buffers": [],
                "content": {"code": code, "silent": False, "store_history": True, "user_expressions": {},
                            "allow_stdin": False, "stop_on_error": True}}

    async def _execute(self, code: str, timeout: float) -> list[dict[str, Any]]:
        import aiohttp

        request = self._request(code)
        outputs: list[dict[str, Any]] = []
        reply: dict[str, Any] | None = None
        idle = False
        headers = {"Authorization": f"token {self.hub.token}"}
        async with aiohttp.ClientSession() as http, asyncio.timeout(timeout):
            async with http.ws_connect(self.channels, headers=headers, max_msg_size=0) as ws:
                await ws.send_json(request)
                async for frame in ws:
                    message = json.loads(frame.data)
                    if message["parent_header"].get("msg_id") != request["header"]["msg_id"]:
                        continue
                    kind, content = message["header"]["msg_type"], message["content"]
                    if message["channel"] == "iopub" and kind in ("stream", "display_data", "execute_result",
                                                                  "error"):
                        outputs.append({"output_type": kind, **content})
                    elif message["channel"] == "iopub" and kind == "status":
                        idle = content["execution_state"] == "idle"
                    elif message["channel"] == "shell" and kind == "execute_reply":
                        reply = content
                    if idle and reply is not None:
                        break
        if reply is None or reply["status"] != "ok":
            error = reply or {}
            raise RuntimeError(f"cell failed in {self.user}'s kernel: {error.get('ename')}: "
                               f"{error.get('evalue')}\n" + "\n".join(error.get("traceback", [])))
        return outputs

    def html(self, outputs: list[dict[str, Any]]) -> list[str]:
        """The text/html of displayed outputs."""
        return [out["data"]["text/html"] for out in outputs if "text/html" in out.get("data", {})]
