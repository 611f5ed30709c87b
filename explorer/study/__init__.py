"""What accuracy costs in time: the ``explorer bench`` study and the live accuracy panel.

- :mod:`explorer.study.runner` — the fixed study: which scenes, which resolutions, how frames are
  timed (median, min and max over repeated frames);
- :mod:`explorer.study.baseline` — the same scene lit by VTK's own OpenGL lighting;
- :mod:`explorer.study.report` — the Markdown and CSV tables, the PNG plots and the header that
  says on which machine, with which versions and by which command the numbers were measured;
- :mod:`explorer.study.live` — :func:`accuracy_panel`, the computation behind the web UI's
  "what accuracy costs" panel (time and error per shading mode for the current scene);
- :mod:`explorer.study.cli` — the ``explorer bench [--quick] [--out DIR]`` sub-command.

Nothing here is imported by ``import explorer``; VTK and matplotlib load on first use.
"""
