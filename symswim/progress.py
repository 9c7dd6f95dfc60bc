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

__all__ = ["Progress", "scaled", "part"]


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


class _Scaled:
    """``advance(k)`` moves ``progress`` by ``k / units`` of its ``total``."""

    def __init__(self, progress, units: float) -> None:
        self._progress = progress
        self._factor = float(progress.total) / max(float(units), 1e-300)

    def advance(self, amount: float = 1.0) -> None:
        self._progress.advance(amount * self._factor)


class _Silent:
    def advance(self, amount: float = 1.0) -> None:
        pass


def scaled(progress, units: float):
    """The one progress protocol of symswim's library functions: ``progress`` is ``None``
    (silent) or an object with ``total`` and ``advance(amount)`` (a :class:`Progress`), and a
    call advances it by its whole ``total``. This adapter lets a function count in its own
    ``units`` of work.

    Examples
    --------
    >>> import io
    >>> bar = Progress(10, "work", enabled=True, stream=io.StringIO())
    >>> step = scaled(bar, units=4)
    >>> for _ in range(2):
    ...     step.advance()
    >>> bar.done
    5.0
    >>> scaled(None, 4).advance()   # silent
    """
    return _Silent() if progress is None else _Scaled(progress, units)


class _Part:
    """A share of another progress object: ``total`` is the share, ``advance`` passes on."""

    def __init__(self, progress, share: float) -> None:
        self._progress = progress
        self.total = float(progress.total) * float(share)

    def advance(self, amount: float = 1.0) -> None:
        self._progress.advance(amount)


def part(progress, share: float):
    """``share`` (0..1) of ``progress``, to hand to a sub-call that advances its whole total
    (``None`` stays ``None``).

    Examples
    --------
    >>> import io
    >>> bar = Progress(10, "work", enabled=True, stream=io.StringIO())
    >>> scaled(part(bar, 0.5), units=2).advance(2)
    >>> bar.done
    5.0
    """
    return None if progress is None else _Part(progress, share)
