"""``import explorer`` must give the core without loading VTK, PyVista or trame (numba it does
load: the core's per-point lighting is compiled, issue "Instant sliders"); the compiled loops —
the core's and the renderer's — must load even where numba cannot keep a cache."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import explorer


def test_core_import_needs_no_gl_or_web():
    code = ("import sys, explorer as ex; ex.shade; "
            "bad = [m for m in ('vtk', 'pyvista', 'trame', 'matplotlib') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_compiled_loops_work_without_a_writable_cache(tmp_path):
    """A read-only install with no writable home: numba finds no place for its cache, and the
    loops are compiled in the process instead of failing on import."""
    package = tmp_path / "explorer"
    shutil.copytree(Path(explorer.__file__).parent, package,
                    ignore=shutil.ignore_patterns("__pycache__", "study", "web", "scenes"))
    (package / "__pycache__").write_text("not a directory: no cache next to the source")
    code = ("import numpy as np, explorer as ex, explorer.renderer.kernels as k; "
            "print(k.coverage(np.array([-1, 0, 2, 2], np.int32), 3)[0].tolist()); "
            "print(ex.shade(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), "
            "ex.Material(color=(1, 1, 1), ka=0.0, kd=0.5, ks=0.0), "
            "[ex.DirectionalLight(direction=(0, 0, -1))], view_direction=(0, 0, -1)).tolist())")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(HOME=os.devnull, PYTHONPATH=str(tmp_path))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split("\n")[:2] == ["[1, 2, 3]", "[[0.5, 0.5, 0.5]]"]   # E_d = k_d·cos 0
