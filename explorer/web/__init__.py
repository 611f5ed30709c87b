"""The web explorer: a trame page with Phong | Blinn-Phong side by side and every control of the lecture.

- :mod:`explorer.web.cli`      ``explorer serve`` (binds 127.0.0.1 unless ``--host`` says otherwise)
- :mod:`explorer.web.app`      the trame app: layout, handlers that only delegate
- :mod:`explorer.web.session`  what the page does, without trame (testable in plain Python)
- :mod:`explorer.web.state`    page state ⇄ Scene, every value validated
- :mod:`explorer.web.worker`   rendering off the event loop, "latest wins"
- :mod:`explorer.web.orbit`    camera orbit / zoom / projection from mouse and keys
- :mod:`explorer.web.present`  frames → JPEG data URLs, |Δ| heat-map, readouts
- :mod:`explorer.web.files`    screenshot PNG, scene TOML, links, uploads (checked)
- :mod:`explorer.web.panels`   one small function per drawer card; the plug-in registry

Importing this package imports nothing heavy; trame loads with :mod:`explorer.web.app`.
"""
