"""Fast mobility near a wall: a table over the pose (gap and tilt) with interpolation.

The 6x6 mobility of a body above the wall (wall axes, about the reference point) depends on
the height ``H`` of the reference point and on the orientation; turning the body about the
wall's normal only rotates it, so one tilt angle and the height are tabulated here (the
:class:`~symswim.fluid.Wall` pose). The height is tabulated through the gap
``g = H - H_contact(tilt)`` on a grid uniform in ``log g`` (the mobility changes fastest near
contact), interpolated by the four-point Lagrange rule (error ``O(step^4)``), and the tilt on a
uniform periodic grid, interpolated trigonometrically (periodic sinc: exact for the harmonics
below half the number of nodes; the far-field wall correction has harmonics up to 2). The
table holds the mobility in body axes, so that only the wall's effect is interpolated, not the
rotation of the axes with the tilt (which would need a far finer tilt grid); a look-up turns
the result into the wall's axes. :func:`table_error` measures the error against direct
solves at the cell centres, where the interpolation error is largest.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from threadpoolctl import threadpool_limits

from ..errors import InputError
from ..mobility import rotate_blocks
from .blobs import blob_body, blob_resistance, reference_of
from .wall import Wall, wall_resistance

__all__ = ["contact_height", "evaluator", "mobility_at", "to_body_axes", "PoseTable",
           "pose_table", "TableError", "table_error", "trigonometric_weights", "one_blas_thread"]


def contact_height(shape: Any, tilt: float, *, spacing: float | None = None,
                   reference_point: ArrayLike | None = None) -> float:
    """The height of the reference point at which the body, turned by ``tilt``, touches the
    wall (the lowest quadrature point of its surface at mean panel size ``spacing``).

    Parameters
    ----------
    shape
        A shape of :mod:`symswim.shapes`.
    tilt : float
        Degrees (see :class:`~symswim.fluid.Wall`).
    spacing : float or None
        Panel size (default a fiftieth of the square root of the area).
    reference_point : array_like (3,) or None
        Default the volume centroid.

    Returns
    -------
    float

    Examples
    --------
    >>> from symswim.shapes import Spheroid
    >>> s = Spheroid(2.0, 1.0)
    >>> round(contact_height(s, 0.0), 3), round(contact_height(s, 90.0), 3)
    (1.0, 2.0)
    """
    return float(_lowest(_offsets(shape, spacing, reference_point), [float(tilt)])[0])


def _offsets(shape, spacing, reference_point):
    """Surface quadrature points relative to the reference point (body axes), (P, 3)."""
    surf = shape.surface(spacing or math.sqrt(float(shape.area)) / 50.0)
    x, _, _ = surf.quadrature(4)
    return x.reshape(-1, 3) - reference_of(shape, surf, reference_point)


def to_body_axes(M: ArrayLike, tilt: float, *, inverse: bool = False) -> np.ndarray:
    """A 6x6 mobility from the wall's axes into body axes at ``tilt`` (``inverse``: back).

    Parameters
    ----------
    M : array_like (6, 6)
    tilt : float
        Degrees.
    inverse : bool

    Returns
    -------
    ndarray (6, 6)

    Examples
    --------
    >>> M = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    >>> np.diag(to_body_axes(M, 90.0)).round(12).tolist()
    [3.0, 2.0, 1.0, 6.0, 5.0, 4.0]
    >>> bool(np.allclose(to_body_axes(to_body_axes(M, 30.0), 30.0, inverse=True), M))
    True
    """
    Q = Wall(1.0, tilt).rotation  # columns: the body axes in wall components
    M = np.asarray(M, float)
    b = rotate_blocks(M[:3, :3], M[:3, 3:], M[3:, 3:], Q.T if inverse else Q)
    return np.block([[b[0], b[1]], [b[1].T, b[2]]])


def evaluator(shape: Any, *, method: str = "blobs", spacing: float = 0.3, panels: int = 600,
              reference_point: ArrayLike | None = None) -> Callable[[float, float], np.ndarray]:
    """A function ``(height, tilt) -> 6x6 mobility`` (wall axes, about the reference point):
    one direct evaluation per call (the blob body is built once).

    Parameters
    ----------
    shape
        A shape of :mod:`symswim.shapes`.
    method : {"blobs", "bem"}
        Rigid multiblobs (:func:`~symswim.fluid.blobs.blob_resistance`, blobs from a surface
        of panel size ``spacing``) or the boundary integral with Blake's image system
        (:func:`~symswim.fluid.wall.wall_resistance` with ``panels``).
    spacing : float
    panels : int
    reference_point : array_like (3,) or None

    Returns
    -------
    callable

    Raises
    ------
    InputError
        An unknown method; a call raises it for a pose that cuts the wall or leaves a blob
        below its radius.

    Examples
    --------
    >>> from symswim.shapes import Sphere
    >>> f = evaluator(Sphere(1.0), spacing=0.5)
    >>> f(2.0, 0.0).shape
    (6, 6)
    """
    if method == "blobs":
        body = blob_body(shape, spacing=spacing, reference_point=reference_point)

        def drag(height, tilt):
            res = blob_resistance(body, wall=Wall(height, tilt))
            if not res.success:
                raise InputError(res.message)
            return res
    elif method == "bem":
        def drag(height, tilt):
            return wall_resistance(shape, height=height, tilt=tilt, panels=panels,
                                   reference_point=reference_point)
    else:
        raise InputError(f"method must be 'blobs' or 'bem', got {method!r}")

    def evaluate(height: float, tilt: float = 0.0) -> np.ndarray:
        M11, M12, M22 = drag(height, tilt).mobility()
        return np.block([[M11, M12], [M12.T, M22]])

    return evaluate


def mobility_at(shape: Any, height: float, tilt: float = 0.0, **options: Any) -> np.ndarray:
    """One direct evaluation of the 6x6 mobility ``[[M11, M12], [M12^T, M22]]`` at a pose
    (wall axes, about the reference point).

    Parameters
    ----------
    shape
        A shape of :mod:`symswim.shapes`.
    height, tilt : float
        The pose (:class:`~symswim.fluid.Wall`).
    **options
        ``method``, ``spacing``, ``panels``, ``reference_point`` of :func:`evaluator`.

    Returns
    -------
    ndarray (6, 6)

    Examples
    --------
    >>> from symswim.shapes import Sphere
    >>> M = mobility_at(Sphere(1.0), 2.0, spacing=0.5)  # exact: 0.7232 (O'Neill), 0.4705 (Brenner)
    >>> round(float(M[0, 0] * 6 * np.pi), 2), round(float(M[2, 2] * 6 * np.pi), 2)
    (0.72, 0.47)
    """
    return evaluator(shape, **options)(height, tilt)


#: Tilt nodes of a table's contact height (0.5 deg apart)
CONTACT_NODES = 720


def _lowest(d, tilts):
    """Contact heights of the offsets ``d`` (P, 3) at the tilts (degrees): minus the lowest
    ``z`` of ``Q(t) d``, ``Q`` the tilt about ``y`` (``z = -sin(t) d_x + cos(t) d_z``)."""
    t = np.radians(np.asarray(tilts, float))
    z = -np.sin(t)[:, None] * d[None, :, 0] + np.cos(t)[:, None] * d[None, :, 2]
    return -z.min(axis=1)


def _height(contact, tilt):
    u = (float(tilt) % 360.0) / (360.0 / len(contact))
    idx, w = _lagrange(u, len(contact), True)
    return float(w @ contact[idx])


def one_blas_thread():
    """A context in which the BLAS runs on one thread (:func:`threadpoolctl.threadpool_limits`):
    the tables' solves are many small dense ones, and a threaded BLAS on a shared machine spends
    more time spinning than computing (measured on this 2-core machine at a load of 8.7: a
    410-blob floor solve of swimmer A 2.24-2.48 s threaded, 0.41-0.44 s on one thread).

    Examples
    --------
    >>> with one_blas_thread():
    ...     float(np.ones(3) @ np.ones(3))
    3.0
    """
    return threadpool_limits(limits=1, user_api="blas")


def trigonometric_weights(u: float, n: int) -> np.ndarray:
    """Weights (n,) of trigonometric interpolation on ``n`` uniform periodic nodes (at the grid
    coordinates ``0, 1, ..., n-1``, period ``n``) at the grid coordinate ``u``: the periodic
    sinc, with the symmetric Nyquist term for even ``n``; exact for the harmonics below
    ``n/2``.

    Parameters
    ----------
    u : float
    n : int

    Returns
    -------
    ndarray (n,)

    Examples
    --------
    On a node the weights pick that node; in between they reproduce a low harmonic exactly:

    >>> trigonometric_weights(2.0, 6).tolist()
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    >>> f = np.cos(2 * np.pi * np.arange(6) / 6)
    >>> bool(abs(trigonometric_weights(0.5, 6) @ f - np.cos(np.pi / 6)) < 1e-12)
    True
    """
    d = 2.0 * math.pi * (u - np.arange(n)) / n
    s = np.sin(d / 2)
    hit = np.abs(s) < 1e-12
    if np.any(hit):
        return hit.astype(float)
    c = np.cos(d / 2) / s if n % 2 == 0 else 1.0 / s
    return np.sin(n * d / 2) * c / n


def _lagrange(u, n, periodic):
    """Indices (4,) and weights (4,) of the four-point Lagrange rule at the grid coordinate
    ``u`` (nodes at 0, 1, ..., n-1; periodic with period n)."""
    if periodic:
        k = math.floor(u) - 1
        idx = [(k + m) % n for m in range(4)]
    else:
        k = min(max(math.floor(u) - 1, 0), n - 4)
        idx = [k + m for m in range(4)]
    t = u - k
    nodes = (0.0, 1.0, 2.0, 3.0)
    w = []
    for m in range(4):
        p = 1.0
        for q in range(4):
            if q != m:
                p *= (t - nodes[q]) / (nodes[m] - nodes[q])
        w.append(p)
    return idx, np.array(w)


@dataclasses.dataclass(frozen=True, eq=False)
class PoseTable:
    """Tabulated mobility over gap (log-uniform) and tilt (uniform, periodic in 360 deg).

    Attributes
    ----------
    success : bool
    message : str
    gaps : ndarray (n_g,)
        Gap nodes ``H - H_contact(tilt)`` (units of l), log-uniform.
    tilts : ndarray (n_t,)
        Tilt nodes, degrees, uniform over ``[0, 360)``.
    contact : ndarray (n_c,)
        Contact heights on a fine uniform tilt grid of its own (:data:`CONTACT_NODES` nodes
        over 360 deg; interpolated in between, periodic): the gap must be exact, it is the
        variable the mobility depends on most.
    values : ndarray (n_g, n_t, 6, 6)
        The mobility at the nodes, in body axes (see :func:`to_body_axes`).
    stats : mapping
        ``method``, ``seconds`` and the evaluation options.

    Examples
    --------
    See :func:`pose_table`.
    """

    success: bool
    message: str
    gaps: np.ndarray
    tilts: np.ndarray
    contact: np.ndarray
    values: np.ndarray
    stats: Mapping[str, Any]

    def contact_height(self, tilt: float) -> float:
        """Contact height at ``tilt`` (interpolated)."""
        return _height(self.contact, tilt)

    def mobility(self, height: float, tilt: float = 0.0) -> np.ndarray:
        """The interpolated 6x6 mobility at a pose.

        Raises
        ------
        InputError
            The gap lies outside the table's range.
        """
        if not (math.isfinite(height) and math.isfinite(tilt)):
            raise InputError("the height and the tilt must be finite")
        gap = float(height) - self.contact_height(tilt)
        lo, hi = float(self.gaps[0]), float(self.gaps[-1])
        if not lo * (1 - 1e-9) <= gap <= hi * (1 + 1e-9):
            raise InputError(f"the gap {gap:.3g} lies outside the table's [{lo:.3g}, {hi:.3g}]")
        ug = math.log(gap / lo) / math.log(hi / lo) * (len(self.gaps) - 1)
        ut = (float(tilt) % 360.0) / (360.0 / len(self.tilts))
        ig, wg = _lagrange(ug, len(self.gaps), False)
        it = np.arange(len(self.tilts))
        wt = trigonometric_weights(ut, len(self.tilts))
        block = self.values[np.ix_(ig, it)]
        return to_body_axes(np.einsum("i,j,ijkl->kl", wg, wt, block), tilt, inverse=True)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the values as nested lists)."""
        return {"success": self.success, "message": self.message, "gaps": self.gaps.tolist(),
                "tilts": self.tilts.tolist(), "contact": self.contact.tolist(),
                "values": self.values.tolist(), "stats": dict(self.stats)}


def pose_table(shape: Any, *, gap_range: tuple[float, float], n_gaps: int = 8,
               n_tilts: int = 12, method: str = "blobs", spacing: float = 0.3,
               panels: int = 600, reference_point: ArrayLike | None = None) -> PoseTable:
    """Tabulate the mobility of ``shape`` over the pose (see :class:`PoseTable`).

    Parameters
    ----------
    shape
        A shape of :mod:`symswim.shapes`.
    gap_range : (float, float)
        Smallest and largest gap, ``0 < lo < hi``.
    n_gaps, n_tilts : int
        Nodes (at least 4 and 6: in body axes even a sphere's mobility has harmonics 2 of the
        tilt, which need more than 4 nodes).
    method, spacing, panels, reference_point
        As in :func:`mobility_at`.

    Returns
    -------
    PoseTable

    Examples
    --------
    A sphere from 0.3 to 4 radii of gap:

    >>> from symswim.shapes import Sphere
    >>> t = pose_table(Sphere(1.0), gap_range=(0.3, 4.0), n_gaps=5, n_tilts=6, spacing=1.0)
    >>> t.values.shape, round(t.contact_height(30.0), 3)
    ((5, 6, 6, 6), 1.0)
    >>> M = t.mobility(2.0, 10.0)
    >>> bool(M[2, 2] < M[0, 0] < 1 / (6 * np.pi))
    True
    """
    lo, hi = (float(x) for x in gap_range)
    if not (0 < lo < hi and math.isfinite(hi)):
        raise InputError(f"gap_range must be 0 < lo < hi, got {gap_range!r}")
    if n_gaps < 4 or n_tilts < 6:
        raise InputError("a table needs at least 4 gaps (four-point rule) and 6 tilts (the "
                         "body-axes values carry harmonics 2 of the tilt)")
    t0 = time.perf_counter()
    gaps = lo * (hi / lo) ** np.linspace(0.0, 1.0, int(n_gaps))
    tilts = np.arange(int(n_tilts)) * 360.0 / int(n_tilts)
    contact = _lowest(_offsets(shape, None, reference_point),
                      np.arange(CONTACT_NODES) * 360.0 / CONTACT_NODES)
    values = np.empty((len(gaps), len(tilts), 6, 6))
    evaluate = evaluator(shape, method=method, spacing=spacing, panels=panels,
                         reference_point=reference_point)
    with one_blas_thread():
        for j, t in enumerate(tilts):
            for i, g in enumerate(gaps):
                values[i, j] = to_body_axes(evaluate(_height(contact, t) + g, t), t)
    stats = {"method": method, "spacing": spacing, "panels": panels,
             "seconds": time.perf_counter() - t0, "evaluations": int(values.shape[0]
                                                                     * values.shape[1])}
    return PoseTable(True, "", gaps, tilts, contact, values, MappingProxyType(stats))


@dataclasses.dataclass(frozen=True, eq=False)
class TableError:
    """Measured interpolation error of a :class:`PoseTable`.

    Attributes
    ----------
    success : bool
    message : str
    max_error : float
        Largest relative error ``|M_table - M| / |M|`` (Frobenius, 6x6) over the test poses.
    errors : ndarray
        The error at each test pose.
    poses : ndarray (n, 2)
        ``(height, tilt)`` of the test poses.
    seconds_direct, seconds_table : float
        Mean time of one direct evaluation and of one table look-up.

    Examples
    --------
    See :func:`table_error`.
    """

    success: bool
    message: str
    max_error: float
    errors: np.ndarray
    poses: np.ndarray
    seconds_direct: float
    seconds_table: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {"success": self.success, "message": self.message, "max_error": self.max_error,
                "errors": self.errors.tolist(), "poses": self.poses.tolist(),
                "seconds_direct": self.seconds_direct, "seconds_table": self.seconds_table}


def table_error(table: PoseTable, shape: Any, *, max_poses: int | None = None,
                evaluate: Callable[..., np.ndarray] | None = None) -> TableError:
    """The table's error at the centres of its cells (half-way in ``log gap`` and in tilt),
    against direct evaluations with the table's own method and options.

    Parameters
    ----------
    table : PoseTable
    shape
        The shape the table was made of.
    max_poses : int or None
        Test at most this many cell centres (evenly spread); default all.
    evaluate : callable or None
        ``evaluate(height, tilt) -> (6, 6)``; default :func:`mobility_at` with the table's
        options.

    Returns
    -------
    TableError

    Examples
    --------
    >>> from symswim.shapes import Sphere
    >>> t = pose_table(Sphere(1.0), gap_range=(0.3, 4.0), n_gaps=5, n_tilts=6, spacing=1.0)
    >>> e = table_error(t, Sphere(1.0), max_poses=2)
    >>> e.success, round(e.max_error, 3)
    (True, 0.001)
    """
    st = table.stats
    if evaluate is None:
        evaluate = evaluator(shape, method=st["method"], spacing=st["spacing"],
                             panels=st["panels"])
    lg = np.log(table.gaps)
    gmid = np.exp((lg[:-1] + lg[1:]) / 2)
    tmid = table.tilts + 180.0 / len(table.tilts)
    poses = [(g, t) for t in tmid for g in gmid]
    if max_poses is not None and max_poses < len(poses):
        poses = [poses[k] for k in np.linspace(0, len(poses) - 1, int(max_poses)).astype(int)]
    errs, t_direct, t_table, out = [], 0.0, 0.0, []
    for g, t in poses:
        H = table.contact_height(t) + g
        a = time.perf_counter()
        M = evaluate(H, t)
        b = time.perf_counter()
        Mt = table.mobility(H, t)
        c = time.perf_counter()
        t_direct, t_table = t_direct + b - a, t_table + c - b
        errs.append(float(np.linalg.norm(Mt - M) / np.linalg.norm(M)))
        out.append((H, t))
    n = len(poses)
    return TableError(True, "", max(errs), np.array(errs), np.array(out), t_direct / n,
                      t_table / n)
