"""A minimal progress bar for long work (stderr; silent when stderr is not a terminal unless
forced). Usage::

    with Progress(total=n, label="basins") as bar:
        for chunk in chunks:
            ...
            bar.advance(len(chunk))
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """Progress of ``total`` units on stderr: ``label [#####.....] 50% 3.2 s``.

    ``enabled=None`` shows it only on a terminal; ``True`` forces it, ``False`` silences it.

    Parameters
    ----------
    total : float
        Units of work for 100 %.
    label : str
        Printed before the bar.
    enabled : bool, optional
        Force (``True``) or silence (``False``) the bar; default: only on a terminal.
    stream : file-like, optional
        Where to draw; default ``sys.stderr``.
    width : int
        Characters of the bar.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> with Progress(total=4, label="basins", enabled=True, stream=out, width=8) as bar:
    ...     bar.advance(4)
    >>> out.getvalue().splitlines()[-1].strip()[:22]
    'basins [########] 100%'
    """

    def __init__(self, total: float, label: str = "", *, enabled: bool | None = None,
                 stream: TextIO | None = None, width: int = 30) -> None:
        self.total = max(float(total), 1e-300)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = (getattr(self.stream, "isatty", lambda: False)() if enabled is None
                        else enabled)
        self.width = width
        self.done = 0.0
        self.start = time.perf_counter()
        self._last = -1.0

    def advance(self, amount: float = 1.0) -> None:
        """Record ``amount`` more units done (capped at ``total``) and redraw (at most every
        0.1 s)."""
        self.done = min(self.total, self.done + amount)
        self._draw()

    def _draw(self, final=False):
        if not self.enabled:
            return
        now = time.perf_counter()
        if not final and now - self._last < 0.1:
            return
        self._last = now
        frac = self.done / self.total
        n = int(round(frac * self.width))
        self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (self.width - n)}] "
                          f"{100 * frac:3.0f}% {now - self.start:6.1f} s")
        if final:
            self.stream.write("\n")
        self.stream.flush()

    def __enter__(self):
        self._draw()
        return self

    def __exit__(self, *exc):
        self._draw(final=True)
        return False
