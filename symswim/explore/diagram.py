"""The numbers the explorer shows, computed off the event loop: the thread pools
(:data:`FAST`, :data:`PATH`, :data:`SLOW`), the regime diagram of a swimmer and its exact
curves (:func:`compute_diagram`, remembered in :data:`DIAGRAM_CACHE` by :func:`cached_diagram`),
the magnetisation angles and the swimmer of an upload.
"""

from __future__ import annotations

import dataclasses
import math
import time
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .. import regimes
from ..cache import KeyCache
from ..chart import Chart
from ..errors import InputError
from ..swimmer import Swimmer, swimmer_from_dict
from ..tomlio import loads

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["GRID", "CURVE_SAMPLE", "CHART_SAMPLE", "PATH_TURNS", "PATH_POINTS", "PATH_RTOL",
           "PATH_ATOL", "PATH_GROWTH", "BASIN_PLOT", "BASIN_SEED", "FAST", "PATH", "SLOW",
           "direction_of", "Angles", "angles_of", "DiagramData", "compute_diagram",
           "compute_regimes", "add_curves", "DIAGRAM_CACHE", "cached_diagram", "cached_curves",
           "warm_up", "swimmer_from_upload", "UPLOAD", "UPLOAD_LIMIT"]


#: Regime-diagram grid (Ma x cos psi); the fold and Hopf curves are traced exactly on top.
GRID = (120, 120)


#: Sample of the chart that fixes the curves' topology (vertices are then projected exactly).
CURVE_SAMPLE = (361, 181)


#: Stability index drawn behind the (theta, phi) chart (theta x phi samples).
CHART_SAMPLE = (241, 121)


#: Helical path: turns of the field drawn, and output points.
PATH_TURNS, PATH_POINTS = 3, 151


#: ... integrated with these tolerances; unstable ones only for PATH_GROWTH / max Re(eig).
PATH_RTOL, PATH_ATOL, PATH_GROWTH = 1e-10, 1e-12, 8.0


#: Basin portrait: trajectories drawn, seed of the random orientations.
BASIN_PLOT, BASIN_SEED = 40, 0


FAST = ThreadPoolExecutor(max_workers=1, thread_name_prefix="symswim-fast")


PATH = ThreadPoolExecutor(max_workers=1, thread_name_prefix="symswim-path")


SLOW = ThreadPoolExecutor(max_workers=2, thread_name_prefix="symswim-slow")


#: Uploads are parsed here, one at a time, never on the event loop (a 7 MB upload parsed on it
#: stalled every session for 27 s).
UPLOAD = ThreadPoolExecutor(max_workers=1, thread_name_prefix="symswim-upload")


#: The largest swimmer file an upload may be (bytes): 1 MB; a swimmer file is a few kB.
UPLOAD_LIMIT = 1_000_000


def direction_of(polar_deg: float, azimuth_deg: float) -> np.ndarray:
    """Unit vector ``(sin a cos b, sin a sin b, cos a)`` (body frame) of the two slider angles:
    polar angle ``a`` from the body ``z`` axis, azimuth ``b`` from ``x`` towards ``y``.

    Parameters
    ----------
    polar_deg, azimuth_deg : float

    Returns
    -------
    ndarray (3,)

    Examples
    --------
    >>> direction_of(90.0, 0.0).round(12).tolist(), direction_of(90.0, 90.0).round(12).tolist()
    ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    """
    a, b = math.radians(polar_deg), math.radians(azimuth_deg)
    return np.array([math.sin(a) * math.cos(b), math.sin(a) * math.sin(b), math.cos(a)])


class Angles(NamedTuple):
    """Polar angle and azimuth of a direction, in degrees (a named tuple)."""

    polar_deg: float
    azimuth_deg: float


def angles_of(m: ArrayLike) -> Angles:
    """``(polar, azimuth)`` in degrees of a body-frame direction (inverse of
    :func:`direction_of`).

    Parameters
    ----------
    m : array_like (3,)
        Any nonzero vector (normalised here).

    Returns
    -------
    (float, float)
        Polar angle in ``[0, 180]`` and azimuth in ``(-180, 180]``, degrees.

    Examples
    --------
    >>> [round(a, 9) for a in angles_of([0.0, 1.0, 1.0])]
    [45.0, 90.0]
    >>> [round(a, 9) for a in angles_of(direction_of(30.0, -120.0))]
    [30.0, -120.0]
    """
    m = np.asarray(m, dtype=float)
    m = m / np.linalg.norm(m)
    return Angles(math.degrees(math.acos(max(-1.0, min(1.0, m[2])))),
                  math.degrees(math.atan2(m[1], m[0])))


@dataclasses.dataclass(frozen=True, eq=False)
class DiagramData:
    """What the page draws of one swimmer: its chart, the extent of the parameters with
    equilibria, the regime diagram on :data:`GRID`, the exact boundaries, and timings [s].

    Attributes
    ----------
    swimmer : Swimmer
    chart : Chart
    extent : EquilibriumRange
    diagram : RegimeDiagram
    bounds : Boundaries or None
        None after :func:`compute_regimes` (the first step).
    seconds : dict
        ``range``, ``regimes``, ``curves`` (NaN before the second step), ``total``.
    surface : Surface or None

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> d = compute_regimes(load_swimmer("A"), grid=(20, 20))
    >>> d.diagram.labels.shape, d.bounds is None, sorted(d.seconds)
    ((20, 20), True, ['curves', 'range', 'regimes', 'total'])
    """

    swimmer: Swimmer
    chart: Chart
    extent: regimes.EquilibriumRange
    diagram: regimes.RegimeDiagram
    bounds: regimes.Boundaries
    seconds: dict
    surface: regimes.Surface | None = None


def compute_diagram(swimmer: Swimmer, *, grid: tuple[int, int] = GRID,
                    curve_sample: tuple[int, int] = CURVE_SAMPLE) -> DiagramData:
    """Regime diagram and exact fold / Hopf curves of ``swimmer`` over the range of parameters
    that have equilibria (``Ma`` in ``[0, 1.05 sigma1]``, ``cos psi`` 10 % beyond its extremes).
    Library calls only: :class:`Chart`, :func:`regimes.equilibrium_range`,
    :func:`regimes.regime_diagram`, :func:`regimes.boundaries`. In two steps:
    :func:`compute_regimes` then :func:`add_curves` (the page draws after each).

    Parameters
    ----------
    swimmer : Swimmer
    grid : (int, int)
        Points in ``Ma`` and ``cos psi``.
    curve_sample : (int, int)
        ``(n_theta, n_phi)`` of :func:`symswim.regimes.boundaries`.

    Returns
    -------
    DiagramData

    Examples
    --------
    Coarser than the page's grid:

    >>> from symswim import load_swimmer
    >>> d = compute_diagram(load_swimmer("A"), grid=(20, 20), curve_sample=(181, 91))
    >>> d.diagram.labels.shape, len(d.bounds.folds), len(d.bounds.hopfs), d.surface.index.shape
    ((20, 20), 6, 3, (121, 241))
    >>> bool(d.diagram.Ma[-1] == 1.05 * d.extent.Ma_max)
    True
    """
    return add_curves(compute_regimes(swimmer, grid=grid), curve_sample=curve_sample)


def compute_regimes(swimmer: Swimmer, *, grid: tuple[int, int] = GRID) -> DiagramData:
    """The first step of :func:`compute_diagram`: chart, range and regime grid (``bounds`` and
    ``surface`` are None).

    Parameters
    ----------
    swimmer : Swimmer
    grid : (int, int)

    Returns
    -------
    DiagramData

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.explore.drawing import regime_rgba
    >>> d = compute_regimes(load_swimmer("A"), grid=(20, 20))
    >>> regime_rgba(d.diagram)[1], d.surface is None
    (['0/0', '1/4', '2/4', '2/8'], True)
    """
    t0 = time.perf_counter()
    chart = Chart(swimmer)
    ext = regimes.equilibrium_range(chart)
    span = max(ext.cos_psi_max - ext.cos_psi_min, 1e-3)
    lo = max(-1.0, ext.cos_psi_min - 0.1 * span)
    hi = min(1.0, ext.cos_psi_max + 0.1 * span)
    t1 = time.perf_counter()
    diag = regimes.regime_diagram(chart, np.linspace(0.0, 1.05 * ext.Ma_max, grid[0]),
                                  np.linspace(lo, hi, grid[1]))
    t2 = time.perf_counter()
    return DiagramData(swimmer=swimmer, chart=chart, extent=ext, diagram=diag, bounds=None,
                       seconds={"range": t1 - t0, "regimes": t2 - t1, "curves": math.nan,
                                "total": t2 - t0})


def add_curves(data: DiagramData, *,
               curve_sample: tuple[int, int] = CURVE_SAMPLE) -> DiagramData:
    """The second step of :func:`compute_diagram`: the exact fold and Hopf curves, and the
    stability index over the chart (:func:`regimes.surface`).

    Parameters
    ----------
    data : DiagramData
        From :func:`compute_regimes`.
    curve_sample : (int, int)

    Returns
    -------
    DiagramData
        A copy with ``bounds``, ``surface`` and the timings completed.

    Examples
    --------
    >>> import math
    >>> from symswim import load_swimmer
    >>> first = compute_regimes(load_swimmer("A"), grid=(20, 20))
    >>> full = add_curves(first, curve_sample=(181, 91))
    >>> math.isnan(first.seconds["curves"]), full.seconds["curves"] > 0, full.chart is first.chart
    (True, True, True)
    """
    t0 = time.perf_counter()
    bounds = regimes.boundaries(data.chart, n_theta=curve_sample[0], n_phi=curve_sample[1])
    surf = regimes.surface(data.chart, n_theta=CHART_SAMPLE[0], n_phi=CHART_SAMPLE[1])
    dt = time.perf_counter() - t0
    sec = dict(data.seconds, curves=dt, total=data.seconds["range"] + data.seconds["regimes"]
               + dt)
    return dataclasses.replace(data, bounds=bounds, surface=surf, seconds=sec)


#: The diagrams of the last 16 swimmers, keyed by their lossless TOML text (shared by all
#: sessions; the least recently used goes first).
DIAGRAM_CACHE = KeyCache(max_entries=16, lru=True)


def cached_diagram(swimmer: Swimmer, *, regimes_only: bool = False) -> DiagramData:
    """:func:`compute_diagram`, remembered for the last 16 swimmers (:data:`DIAGRAM_CACHE`,
    keyed by their lossless TOML text; shared by all sessions, so returning to a magnetisation,
    or a second visitor, is instant). ``regimes_only``: on a miss, only :func:`compute_regimes`
    (not cached; complete it with :func:`cached_curves`). The chart may only be used on
    :data:`FAST`.

    Parameters
    ----------
    swimmer : Swimmer
    regimes_only : bool

    Returns
    -------
    DiagramData

    Examples
    --------
    The second call is a cache hit (the same object):

    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> d = cached_diagram(A)
    >>> d.diagram.labels.shape == GRID, cached_diagram(load_swimmer("A")) is d
    (True, True)
    """
    hit = DIAGRAM_CACHE.find(swimmer.to_toml())
    if hit is not None:
        return hit
    if regimes_only:
        return compute_regimes(swimmer)
    return cached_curves(compute_regimes(swimmer))


def cached_curves(data: DiagramData) -> DiagramData:
    """:func:`add_curves` of a partial result, stored in the cache of :func:`cached_diagram`.

    Parameters
    ----------
    data : DiagramData

    Returns
    -------
    DiagramData
        Complete; now also what :func:`cached_diagram` returns for its swimmer.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> B = load_swimmer("B")
    >>> first = cached_diagram(B, regimes_only=True)
    >>> full = cached_curves(first)
    >>> first.bounds is None, full.bounds is not None, cached_diagram(B) is full
    (True, True, True)
    """
    if data.bounds is None:
        data = add_curves(data)
    DIAGRAM_CACHE.put(data.swimmer.to_toml(), data)
    return data


def warm_up(swimmer: Swimmer) -> None:
    """Import what a session needs and compute ``swimmer``'s diagram (run on :data:`FAST`
    when the server starts, so that the first visitor does not wait for it).

    Parameters
    ----------
    swimmer : Swimmer

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> warm_up(A)
    >>> cached_diagram(A).bounds is not None
    True
    """
    import pandas  # noqa: F401  (the equilibria table)

    cached_diagram(swimmer)


def swimmer_from_upload(content: bytes, filename: str) -> Swimmer:
    """A swimmer from an uploaded TOML file, validated exactly as ``load_swimmer`` validates a
    file (the same one-line :class:`InputError` messages, with the file's name).

    Parameters
    ----------
    content : bytes
        The file's bytes.
    filename : str
        Its name, for the messages.

    Returns
    -------
    Swimmer

    Raises
    ------
    InputError
        Empty, not UTF-8, not TOML, or not a valid swimmer.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> swimmer_from_upload(load_swimmer("A").to_toml().encode(), "A.toml").name
    'A'
    >>> swimmer_from_upload(b"", "mine.toml")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: mine.toml: the file is empty
    >>> swimmer_from_upload(bytes([0xFF]), "mine.toml")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: mine.toml: not a UTF-8 text file
    >>> swimmer_from_upload(b"x = " + b"[" * 10**5 + b"]" * 10**5, "bomb.toml")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: bomb.toml: not valid TOML (nested too deeply for the parser)
    """
    where = filename or "uploaded file"
    if not content:
        raise InputError(f"{where}: the file is empty")
    if len(content) > UPLOAD_LIMIT:
        raise InputError(f"{where}: {len(content) / 1e6:.3g} MB, more than the upload limit "
                         f"of {UPLOAD_LIMIT / 1e6:.3g} MB (a swimmer file is a few kB)")
    try:
        text = content.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{where}: not a UTF-8 text file") from None
    try:  # (tomlio.loads refuses these two itself once s6-harda is merged: then a no-op)
        data = loads(text, where=where)
    except RecursionError:  # 10^5 nested arrays or inline tables
        raise InputError(f"{where}: not valid TOML (nested too deeply for the parser)") \
            from None
    except ValueError as exc:  # an integer of over 4300 digits (InputError is one too)
        if isinstance(exc, InputError):
            raise
        why = " ".join(str(exc).split(";")[0].split())
        raise InputError(f"{where}: not valid TOML ({why})") from None
    return swimmer_from_dict(data, where=where)
