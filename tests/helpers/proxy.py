"""A real configurable-http-proxy (JupyterHub's, from npm) on 127.0.0.1, for tests behind a proxy.

:class:`Proxy` starts ``configurable-http-proxy`` on free loopback ports with an API token of its
own and no default target; :meth:`Proxy.route` adds a route through its REST API (the proxy keeps
the path prefix by default, as JupyterHub uses it).  :meth:`Proxy.stop` ends that process only.
The command is found as :func:`helpers.jupyterhub_harness.configurable_http_proxy` finds it.
"""

from __future__ import annotations

import json
import os
import secrets
import subprocess
import time
import urllib.error
import urllib.request

from helpers.jupyterhub_harness import configurable_http_proxy, free_port


class Proxy:
    """configurable-http-proxy at :attr:`url` (``http://127.0.0.1:PORT/``), driven by its API."""

    def __init__(self, timeout: float = 60.0) -> None:
        self.port, self.api_port = free_port(), free_port()
        self.url = f"http://127.0.0.1:{self.port}/"
        self._token = secrets.token_hex(16)
        self.proc = subprocess.Popen(
            [configurable_http_proxy(), "--ip", "127.0.0.1", "--port", str(self.port),
             "--api-ip", "127.0.0.1", "--api-port", str(self.api_port), "--log-level", "warn"],
            env={**os.environ, "CONFIGPROXY_AUTH_TOKEN": self._token},
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + timeout
        while True:
            try:
                self._api("GET", "routes")
                return
            except OSError:
                if self.proc.poll() is not None or time.monotonic() > deadline:
                    self.stop()
                    raise RuntimeError("configurable-http-proxy did not start") from None
                time.sleep(0.2)

    def _api(self, method: str, path: str, body: object = None) -> object:
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(f"http://127.0.0.1:{self.api_port}/api/{path}", data=data,
                                         method=method, headers={"Authorization": f"token {self._token}"})
        with urllib.request.urlopen(request, timeout=10) as response:
            text = response.read()
        return json.loads(text) if text else None

    def route(self, prefix: str, target: str) -> None:
        """Send ``prefix`` (e.g. ``/class/``) and everything below it to ``target``, path kept."""
        self._api("POST", f"routes/{prefix.strip('/')}", {"target": target})

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
