"""``import explorer`` must give the numpy core without loading VTK, PyVista or trame."""

import subprocess
import sys


def test_core_import_needs_no_gl_or_web():
    code = ("import sys, explorer as ex; ex.shade; "
            "bad = [m for m in ('vtk', 'pyvista', 'trame', 'matplotlib') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
