"""What accuracy costs in time: the ``explorer bench`` study and the live accuracy panel.

- :mod:`explorer.study.runner` — the fixed study: which scenes, meshes and window sizes;
- :mod:`explorer.study.timing` — how a frame is timed (fresh cameras, re-shades, medians with
  min and max, round-robin cases compared by paired per-round ratios);
- :mod:`explorer.study.baseline` — the same scene lit by VTK's own OpenGL lighting;
- :mod:`explorer.study.report` and :mod:`explorer.study.plots` — the Markdown and CSV tables,
  the PNG plots, and the header that says on which machine, with which versions and by which
  command the numbers were measured (:mod:`explorer.study.machine`);
- :mod:`explorer.study.live` — :func:`~explorer.study.live.accuracy_panel`, the computation
  behind the web UI's "what accuracy costs" card;
- :mod:`explorer.study.cli` — ``explorer bench [--quick] [--out DIR]`` with a progress bar
  (:mod:`explorer.study.progress`).

The committed outputs of the full study are in ``explorer/study/results/``.  Nothing here is
imported by ``import explorer``; VTK and matplotlib load on first use.
"""
