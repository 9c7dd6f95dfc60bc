"""Phases of an optimal-control problem: control intervals, elements per interval, a fixed or
free duration, free controls or a hold."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import InputError

__all__ = ["Phase"]


@dataclasses.dataclass(frozen=True)
class Phase:
    """One phase of the time axis.

    Attributes
    ----------
    N : int
        Control intervals (the control is constant on each).
    substeps : int
        Collocation elements per control interval (equal lengths).
    duration : float or None
        The phase's fixed duration, or ``None`` for a free one: one decision variable ``D``
        with ``duration = scale D`` (``free_intervals``: one per interval).
    scale : float or str
        Scale of the duration variable(s): a number, or the name of a scalar parameter of
        the builder (for example a reference duration re-set for every solve).
    bounds : (float, float)
        Bounds of the duration variable(s) (scaled units).
    free_intervals : bool
        Every control interval has its own free duration ``scale D_k`` (``duration`` must be
        ``None``).
    hold : sequence of float or None
        A hold: the control is fixed to these values on the whole phase (no control
        variables); ``None``: free controls, one per interval and component.
    lengths : sequence of float or None
        Relative element lengths of a fixed-duration phase with ``substeps = 1`` (a graded
        mesh); default uniform.
    chain : bool
        Per-element copies of the control and the element length, chained within each
        interval (a banded KKT matrix for long horizons; see ``OCPBuilder``).
    h_max : float or None
        Longest control interval of a ``chain`` phase: its element-length copies are bounded
        by ``h_max / substeps`` (default unbounded).
    name : str

    Examples
    --------
    >>> Phase(N=10, substeps=2).n_elements, Phase(N=4, duration=8.0, hold=(0.0,)).is_hold
    (20, True)
    >>> Phase(N=3, duration=6.0, lengths=(1, 2, 3)).element_lengths().tolist()
    [1.0, 2.0, 3.0]
    """

    N: int = 1
    substeps: int = 1
    duration: float | None = None
    scale: float | str = 1.0
    bounds: tuple = (0.0, math.inf)
    free_intervals: bool = False
    hold: tuple | None = None
    lengths: tuple | None = None
    chain: bool = False
    h_max: float | None = None
    name: str = ""

    def __post_init__(self):
        for key in ("N", "substeps"):
            v = getattr(self, key)
            if isinstance(v, bool) or int(v) != v or int(v) < 1:
                raise InputError(f"phase {key} must be an integer >= 1, got {v!r}")
        if self.duration is not None and not (math.isfinite(self.duration)
                                              and self.duration > 0):
            raise InputError(f"phase duration must be positive and finite, got "
                             f"{self.duration!r}")
        if self.h_max is not None and not (self.chain and self.h_max > 0):
            raise InputError(f"h_max needs a chain phase and a positive value, got "
                             f"{self.h_max!r}")
        if self.free_intervals and self.duration is not None:
            raise InputError("a phase with free intervals has no fixed duration")
        if self.lengths is not None and (self.duration is None or self.substeps != 1
                                         or len(self.lengths) != self.N
                                         or min(self.lengths) <= 0):
            raise InputError("element lengths need a fixed duration, substeps 1 and N "
                             "positive entries")

    @property
    def n_elements(self) -> int:
        return int(self.N) * int(self.substeps)

    @property
    def is_hold(self) -> bool:
        return self.hold is not None

    @property
    def n_duration(self) -> int:
        """Number of duration variables: 0 (fixed), 1 (free) or ``N`` (free intervals)."""
        if self.duration is not None:
            return 0
        return int(self.N) if self.free_intervals else 1

    def element_lengths(self) -> np.ndarray:
        """Element lengths of a fixed-duration phase."""
        if self.duration is None:
            raise InputError("a free phase has no fixed element lengths")
        if self.lengths is None:
            return np.full(self.n_elements, float(self.duration) / self.n_elements)
        ell = np.asarray(self.lengths, dtype=float)
        return float(self.duration) * ell / float(np.sum(ell))
