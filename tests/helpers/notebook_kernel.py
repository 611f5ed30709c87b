"""A real Jupyter kernel for the notebook tests: ipykernel on this interpreter, driven by nbclient.

The kernel spec is written to a temporary folder that only this kernel manager reads
(``sys.executable -m ipykernel_launcher``): nothing is installed for the user, and the kernel is
this test run's Python whatever ``python3`` kernel a machine has.  nbclient runs on a
thread of its own: its event loop never meets Playwright's (which owns the test's thread).
"""

from __future__ import annotations

import json
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

KERNEL_NAME = "lighting-explorer-test"
ROOT = Path(__file__).resolve().parents[2]


def write_kernel_spec(folder: Path) -> Path:
    """``folder/kernels/KERNEL_NAME/kernel.json`` running this interpreter's ipykernel."""
    spec = folder / "kernels" / KERNEL_NAME
    spec.mkdir(parents=True, exist_ok=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Lighting Explorer tests", "language": "python"}))
    return folder


def notebook_client(nb: Any, spec_folder: Path, timeout: int = 300) -> Any:
    """An nbclient ``NotebookClient`` for ``nb`` on the test kernel, run in the repository."""
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import AsyncKernelManager
    from nbclient import NotebookClient

    specs = KernelSpecManager(kernel_dirs=[str(write_kernel_spec(spec_folder) / "kernels")])
    km = AsyncKernelManager(kernel_name=KERNEL_NAME, kernel_spec_manager=specs)
    return NotebookClient(nb, km=km, kernel_name=KERNEL_NAME, timeout=timeout, startup_timeout=120,
                          resources={"metadata": {"path": str(ROOT)}})


class Kernel:
    """A kernel that runs cells one at a time (``run(code)`` → the cell's outputs) until ``close()``."""

    def __init__(self, spec_folder: Path) -> None:
        import nbformat

        self.nb = nbformat.v4.new_notebook()
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="nbclient")
        self._cm: Any = None
        self.client = self._pool.submit(notebook_client, self.nb, spec_folder).result()
        self._pool.submit(self._start).result()

    def _start(self) -> None:
        self._cm = self.client.setup_kernel()
        self._cm.__enter__()

    def run(self, code: str) -> list[Any]:
        """Execute ``code`` as a new cell; its outputs (a failing cell raises CellExecutionError)."""
        import nbformat

        def go() -> list[Any]:
            cell = nbformat.v4.new_code_cell(code)
            self.nb.cells.append(cell)
            self.client.execute_cell(cell, len(self.nb.cells) - 1)
            return cell.outputs

        return self._pool.submit(go).result()

    def text(self, code: str) -> str:
        """What ``code`` prints (its stdout) and its value's text."""
        parts = []
        for out in self.run(code):
            if out.output_type == "stream":
                parts.append(out.text)
            elif "text/plain" in out.get("data", {}):
                parts.append(out.data["text/plain"])
        return "".join(parts).strip()

    def close(self) -> None:
        if self._cm is not None:
            self._pool.submit(self._cm.__exit__, None, None, None).result()
            self._cm = None
        self._pool.shutdown()


def html_outputs(outputs: list[Any]) -> list[str]:
    """The text/html of a cell's displayed outputs."""
    return [out.data["text/html"] for out in outputs if "text/html" in out.get("data", {})]
