"""The facts a benchmark report must state: CPU model and cores, platform, versions, date."""

from __future__ import annotations

import datetime
import os
import platform
import sys
from importlib import metadata
from typing import Any


def cpu_model() -> str:
    """The CPU's marketing name (``/proc/cpuinfo`` on Linux, else :func:`platform.processor`)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown CPU"


def versions() -> dict[str, str]:
    """Python and the libraries whose speed the figures depend on."""
    out = {"python": platform.python_version()}
    for dist in ("numpy", "vtk", "pyvista", "matplotlib"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def machine_facts() -> dict[str, Any]:
    """CPU, cores, platform, versions and the date (UTC), for a report's header.

    >>> sorted(machine_facts())
    ['cores', 'cpu', 'date', 'platform', 'versions']
    """
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu": cpu_model(), "cores": cores,
            "platform": f"{platform.system()} {platform.release()}, {sys.implementation.name}",
            "versions": versions(),
            "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")}
