"""Helpers the tests share (tests/ is on pytest's ``pythonpath``: ``from helpers.browser import settle``).

``server`` (``explorer serve`` in a subprocess, :func:`run_async`), ``browser`` (the page in
Chromium), ``session`` (a page without a browser), ``numerics`` (independent evaluations of the
lecture's formulas), ``strategies`` (hypothesis scenes, the hard edges included),
``notebook_kernel`` (a real Jupyter kernel).  Fixtures are in tests/conftest.py.
"""
