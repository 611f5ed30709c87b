"""Image export: Phong | Blinn-Phong side by side as one labelled PNG with the scene inside.

- :mod:`explorer.export.compose` — panels, labels, the difference heat-map with its colour bar,
  the caption strip (:func:`~explorer.export.compose.side_by_side`,
  :func:`~explorer.export.compose.caption_for`);
- :mod:`explorer.export.pngmeta` — PNG bytes with the scene embedded as an iTXt text chunk, and
  reading it back (:func:`~explorer.export.pngmeta.png_bytes`,
  :func:`~explorer.export.pngmeta.save_png`, :func:`~explorer.export.pngmeta.read_scene`);
- :mod:`explorer.export.cli` — the ``explorer render`` command.

Importing this package loads nothing heavy; Pillow and matplotlib load with the modules above.
"""
