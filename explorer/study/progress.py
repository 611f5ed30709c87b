"""A text progress bar on stderr (no dependency): ``[#########.........]  12/40  frontier sphere …``.

On a terminal the bar redraws itself on one line; into a file or a pipe it writes one line per
tenth of the work, so CI logs stay short.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """Count ``total`` steps; :meth:`advance` after each, :meth:`close` at the end.

    >>> import io
    >>> out = io.StringIO()
    >>> bar = ProgressBar(4, stream=out, width=8)
    >>> bar.advance("one"); bar.advance("two")
    >>> out.getvalue().splitlines()[-1].startswith("[####....]   2/4")
    True
    """

    def __init__(self, total: int, *, stream: TextIO | None = None, width: int = 30) -> None:
        if total < 1:
            raise ValueError(f"a progress bar needs at least one step, got total={total!r}")
        self.total = total
        self.done = 0
        self.width = width
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()
        self._last_tenth = -1

    def advance(self, label: str = "") -> None:
        """One more step finished; ``label`` says which (shown next to the bar)."""
        self.done = min(self.done + 1, self.total)
        self._draw(label)

    def _draw(self, label: str) -> None:
        filled = round(self.width * self.done / self.total)
        bar = "#" * filled + "." * (self.width - filled)
        elapsed = time.perf_counter() - self.start
        line = f"[{bar}] {self.done:3d}/{self.total}  {elapsed:5.1f} s  {label}"
        if self.tty:
            self.stream.write("\r" + line[:118].ljust(118))
        else:
            tenth = 10 * self.done // self.total
            if tenth == self._last_tenth and self.done != self.total:
                return
            self._last_tenth = tenth
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line (on a terminal)."""
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
