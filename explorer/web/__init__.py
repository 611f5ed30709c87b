"""The web explorer: a trame page with Phong | Blinn-Phong side by side and every control of the lecture.

Three rooms:

- :mod:`explorer.web.session`  what the page does, in plain Python (no trame, aiohttp or wslink):
  the session's actions return page-state updates; frames are drawn on one render thread
- :mod:`explorer.web.page`     the page's widgets, layout and static assets
- :mod:`explorer.web.server`   the bridge (:mod:`explorer.web.server.app`, the only writer of page
  state), access and the transport's guards, the classroom, the notebook, ``explorer serve``

Importing this package imports nothing heavy; trame loads with :mod:`explorer.web.server.app`.
"""
