"""The floor: a no-slip wall below the swimmer, as the wall object of :mod:`symswim.environment`.

The lab's floor is the plane ``z = Z`` (normal along the lab ``z``, the fluid above). Above it
the body-frame mobility of a rigid body depends on two things only: the height ``H = x_3 - Z``
of its reference point and the direction of the wall's normal in body axes, ``n = R^T e_z``
(a point on the unit sphere: two angles; turning the body about the normal changes nothing in
body axes). Three pieces:

* :class:`FloorTable` tabulates the wall's **correction** ``dM(g, n) = M_wall - M_free`` of
  the rigid-multiblob model (:mod:`symswim.fluid.blobs`), in body axes, over the gap
  ``g = H - H_c(n)`` (``H_c`` the contact height, exact at every call) and the direction
  ``n``; :class:`Floor` adds it to the swimmer's own free-space mobility, so that far from the
  wall the mobility is exactly the swimmer's (the blob model's error in free space cancels).
  Interpolation: a not-a-knot cubic spline in ``log g`` (C2, error ``O(step^4)``), and on the
  sphere the double Fourier sphere (Merilees 1973): the polar angle ``theta`` is extended to a
  period ``2 pi`` by ``f(2 pi - theta, phi + pi) = f(theta, phi)``, which makes every
  body-axes component a smooth doubly periodic function, interpolated trigonometrically on
  nodes that avoid the poles. Above the largest gap the correction decays with the far-field
  orders of a wall (``1/H`` translation, ``1/H^2`` coupling, ``1/H^3`` rotation).
* :class:`Repulsion`: a soft steric layer. The documented potential is the surface integral
  ``U = strength * integral_S exp(-z/range) dA`` (``z`` the height of the surface element
  above the floor): an exponential double-layer-like repulsion per unit area, smooth in the
  pose, whose force on a convex contact of radius of curvature ``rho`` is about
  ``2 pi rho strength exp(-g/range)``. ``strength`` is an energy per unit area in units of
  ``m B / l^2`` (the torque unit over ``l^2``), ``range`` a length in units of ``l``.
* :class:`Floor`: ``mobility(x, R)``, ``wrench(x, R)`` and ``check_pose(x, R)`` (the protocol
  of :mod:`symswim.environment`), for :func:`symswim.navigation.simulate_moving_axis`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import time
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from ..cache import KeyCache
from ..errors import InputError
from ..files import save_npz
from ..hydro import mobility_blocks
from ..mobility import rigid_motion_matrix, rotate_blocks
from ..progress import scaled
from ..shapes import shape_from_geometry
from ..swimmer import Swimmer
from .blobs import BlobBody, blob_body, blob_resistance, reference_of, rpb_mobility
from .table import one_blas_thread, trigonometric_weights

__all__ = ["frame_with_normal", "direction_nodes", "correction_at", "FloorTable",
           "floor_table", "cache_directory", "cached_path", "SHIPPED_TABLES",
           "cached_floor_table", "Repulsion", "Floor", "floor_for", "surface_points",
           "ContactPoints", "DEFAULT_TABLE"]



def frame_with_normal(n: ArrayLike) -> np.ndarray:
    """A rotation ``R0`` (body -> wall axes) whose third row is the unit vector ``n``: the body
    placed so that ``n`` (body components) points along the wall's normal.

    Parameters
    ----------
    n : array_like (3,)

    Returns
    -------
    ndarray (3, 3)

    Examples
    --------
    >>> R0 = frame_with_normal([0.0, 0.6, 0.8])
    >>> (R0 @ [0.0, 0.6, 0.8]).round(12).tolist(), bool(np.allclose(R0 @ R0.T, np.eye(3)))
    ([0.0, 0.0, 1.0], True)
    """
    n = np.asarray(n, float)
    n = n / np.linalg.norm(n)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(a, n)
    e1 /= np.linalg.norm(e1)
    return np.array([e1, np.cross(n, e1), n])


def direction_nodes(n_theta: int, n_phi: int) -> np.ndarray:
    """The double-Fourier-sphere nodes: unit vectors (n_theta, n_phi, 3) at the polar angles
    ``(j + 1/2) pi / n_theta`` (no node on a pole) and the azimuths ``2 pi k / n_phi``.

    Parameters
    ----------
    n_theta, n_phi : int
        ``n_phi`` even (the extension pairs ``phi`` with ``phi + pi``).

    Returns
    -------
    ndarray (n_theta, n_phi, 3)

    Examples
    --------
    >>> d = direction_nodes(2, 4)
    >>> d.shape, d[0, 0].round(4).tolist()
    ((2, 4, 3), [0.7071, 0.0, 0.7071])
    """
    th = (np.arange(n_theta) + 0.5) * math.pi / n_theta
    ph = np.arange(n_phi) * 2.0 * math.pi / n_phi
    T, F = np.meshgrid(th, ph, indexing="ij")
    return np.stack([np.sin(T) * np.cos(F), np.sin(T) * np.sin(F), np.cos(T)], axis=-1)


class ContactPoints(NamedTuple):
    """Panel centres ``offsets`` (P, 3) relative to the reference point (body axes) and their
    ``areas`` (P,)."""

    offsets: np.ndarray
    areas: np.ndarray


#: Contact points of recent shapes (a helix's fine surface takes seconds to build)
_POINTS = KeyCache(max_entries=8)


def surface_points(shape: Any, *, spacing: float = 0.05,
                   reference_point: ArrayLike | None = None) -> ContactPoints:
    """Panel centres relative to the reference point (body axes) and their areas: the points
    at which :class:`Floor` measures the gap and applies the repulsion (kept for the last
    few shapes, as read-only arrays).

    Parameters
    ----------
    shape
        A shape of :mod:`symswim.shapes`.
    spacing : float
        Mean panel size (units of l).
    reference_point : array_like (3,) or None
        Default the volume centroid (the reference point of the swimmer files).

    Returns
    -------
    ContactPoints

    Examples
    --------
    >>> from symswim.shapes import Sphere
    >>> d, w = surface_points(Sphere(1.0), spacing=0.2)
    >>> round(float(w.sum() / (4 * np.pi)), 2), round(float(-d[:, 2].min()), 2)
    (1.0, 0.99)
    """
    ref = None if reference_point is None else tuple(np.asarray(reference_point, float))

    def build():
        surf = shape.surface(float(spacing))
        x, _, w = surf.quadrature(1)
        d, a = x[:, 0, :] - reference_of(shape, surf, ref), w[:, 0].copy()
        d.flags.writeable = a.flags.writeable = False  # shared between floors
        return ContactPoints(d, a)

    try:
        return _POINTS.get((shape, float(spacing), ref), build)
    except TypeError:  # an unhashable shape (a mesh): no cache
        return build()


def _contact_heights(offsets, normals):
    """``H_c(n) = max_p (-n . d_p)`` for the directions ``normals`` (..., 3)."""
    return -(np.asarray(normals) @ offsets.T).min(axis=-1)


def correction_at(body: BlobBody, height: float, normal: ArrayLike, *,
                  free: np.ndarray | None = None) -> np.ndarray:
    """One direct evaluation of the wall's correction ``M_wall - M_free`` (6x6, body axes,
    about the body's reference point) of a multiblob body whose reference point is ``height``
    above the wall and whose body-axes vector ``normal`` points along the wall's normal.

    Parameters
    ----------
    body : BlobBody
    height : float
    normal : array_like (3,)
    free : ndarray (6, 6) or None
        The body's free-space blob mobility (computed when not given).

    Returns
    -------
    ndarray (6, 6)

    Raises
    ------
    InputError
        A blob lies less than a blob radius above the wall.

    Examples
    --------
    A sphere of 394 blobs two radii above the wall: the parallel mobility drops by about
    28 % of Stokes' (O'Neill's exact factor 1/1.38275), whatever the normal's direction:

    >>> from symswim.shapes import Sphere
    >>> b = blob_body(Sphere(1.0), spacing=0.5)
    >>> dM = correction_at(b, 2.0, [0.0, 0.0, 1.0]) * 6 * np.pi
    >>> dM2 = correction_at(b, 2.0, [1.0, 0.0, 0.0]) * 6 * np.pi
    >>> round(float(dM[0, 0]), 2), round(float(dM2[1, 1]), 2)
    (-0.28, -0.28)
    """
    R0 = frame_with_normal(normal)
    x0 = np.array([0.0, 0.0, float(height)])
    x = (body.positions - body.reference_point) @ R0.T + x0
    if not np.all(x[:, 2] >= body.radius):
        raise InputError(f"a blob lies less than a blob radius above the wall (lowest centre "
                         f"z = {float(x[:, 2].min()):.3g}, radius {body.radius:.3g})")
    K = rigid_motion_matrix(x, x0).reshape(-1, 6)
    D = K.T @ scipy.linalg.cho_solve(scipy.linalg.cho_factor(rpb_mobility(x, body.radius)), K)
    D = (D + D.T) / 2
    d11, d12, d22 = rotate_blocks(D[:3, :3], D[:3, 3:], D[3:, 3:], R0)
    M11, M12, M22 = mobility_blocks(d11, d12, d22)
    if free is None:
        free = _free_blob_mobility(body)
    return np.block([[M11, M12], [M12.T, M22]]) - free


def _free_blob_mobility(body):
    M11, M12, M22 = blob_resistance(body).mobility()
    return np.block([[M11, M12], [M12.T, M22]])


def _dfs_extend(values):
    """(n_g, n_t, n_p, 6, 6) -> (n_g, 2 n_t, n_p, 6, 6): the double-Fourier-sphere extension
    ``f(2 pi - theta, phi + pi) = f(theta, phi)``."""
    n_p = values.shape[2]
    mirrored = np.roll(values[:, ::-1], -n_p // 2, axis=2)
    return np.concatenate([values, mirrored], axis=1)


@dataclasses.dataclass(frozen=True, eq=False)
class FloorTable:
    """The wall's correction to the mobility over gap and direction (see the module docstring).

    Attributes
    ----------
    success : bool
    message : str
    gaps : ndarray (n_g,)
        Gap nodes, log-uniform (units of l).
    n_theta, n_phi : int
        Direction nodes (:func:`direction_nodes`).
    values : ndarray (n_g, n_theta, n_phi, 6, 6)
        ``M_wall - M_free`` in body axes at the nodes.
    stats : mapping
        ``spacing``, ``n_blobs``, ``blob_radius``, ``seconds``, ``evaluations``.

    Examples
    --------
    See :func:`floor_table`.
    """

    success: bool
    message: str
    gaps: np.ndarray
    n_theta: int
    n_phi: int
    values: np.ndarray
    stats: Mapping[str, Any]

    def __post_init__(self):
        ext = _dfs_extend(np.asarray(self.values, float))
        lg = np.log(np.asarray(self.gaps, float))
        object.__setattr__(self, "_ext", ext.reshape(len(lg), -1, 36))
        object.__setattr__(self, "_spline", CubicSpline(lg, np.eye(len(lg))))

    def correction(self, gap: float, normal: ArrayLike, height: float | None = None
                   ) -> np.ndarray:
        """The interpolated correction (6x6, body axes) at ``gap`` and the unit body-axes
        ``normal``. Above the largest gap it decays from the table's last value with the
        far-field orders in ``height`` (the reference point's height; default: the gap);
        below the smallest it is held at half the smallest gap (the cubic's extrapolation in
        between: the repulsion keeps a body out of that range).

        Returns
        -------
        ndarray (6, 6)
        """
        n = np.asarray(normal, float)
        th = math.acos(max(-1.0, min(1.0, float(n[2]))))
        ph = math.atan2(float(n[1]), float(n[0])) % (2.0 * math.pi)
        wt = trigonometric_weights(th / (math.pi / self.n_theta) - 0.5, 2 * self.n_theta)
        wp = trigonometric_weights(ph / (2.0 * math.pi / self.n_phi), self.n_phi)
        g_hi = float(self.gaps[-1])
        g = min(max(float(gap), 0.5 * float(self.gaps[0])), g_hi)
        wg = self._spline(math.log(g))
        M = (wg @ (self._ext.transpose(0, 2, 1) @ np.outer(wt, wp).ravel())).reshape(6, 6)
        if float(gap) > g_hi:
            M = _far_decay(M, float(gap) if height is None else float(height),
                           g_hi + (0.0 if height is None else float(height) - float(gap)))
        return M

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the values as nested lists)."""
        return {"success": self.success, "message": self.message, "gaps": self.gaps.tolist(),
                "n_theta": self.n_theta, "n_phi": self.n_phi, "values": self.values.tolist(),
                "stats": dict(self.stats)}


def _far_decay(M, height, height_hi):
    """The correction ``M`` at ``height_hi`` carried to ``height > height_hi`` with the
    far-field orders of a wall: ``1/H`` (translation), ``1/H^2`` (coupling), ``1/H^3``
    (rotation) (Faxen; Swan & Brady's single-blob forms, :func:`single_blob_mobility`)."""
    r = height_hi / height
    out = M.copy()
    out[:3, :3] *= r
    out[:3, 3:] *= r * r
    out[3:, :3] *= r * r
    out[3:, 3:] *= r**3
    return out


def _check_table_options(gap_range, n_gaps, n_theta, n_phi):
    lo, hi = (float(x) for x in gap_range)
    if not (0 < lo < hi and math.isfinite(hi)):
        raise InputError(f"gap_range must be 0 < lo < hi, got {gap_range!r}")
    if int(n_gaps) < 4 or int(n_theta) < 3 or int(n_phi) < 6 or int(n_phi) % 2:
        raise InputError("a floor table needs at least 4 gaps, 3 polar and 6 azimuthal nodes "
                         "(even: the extension pairs phi with phi + pi); the wall's far field "
                         "alone has the harmonics 2 of the direction")
    return lo, hi


def floor_table(shape: Any, *, gap_range: tuple[float, float] = (0.07, 3.0), n_gaps: int = 7,
                n_theta: int = 6, n_phi: int = 12, spacing: float = 0.4,
                reference_point: ArrayLike | None = None, progress=None) -> FloorTable:
    """Tabulate the wall's correction to the mobility of ``shape`` (see :class:`FloorTable`),
    from the rigid-multiblob model with blobs from a surface of panel size ``spacing``.

    Parameters
    ----------
    shape
        A shape of :mod:`symswim.shapes`, in the swimmer's body axes.
    gap_range : (float, float)
        Smallest and largest gap (units of l); the smallest must leave every blob a blob
        radius above the wall.
    n_gaps, n_theta, n_phi : int
        Nodes (``n_gaps >= 4``, ``n_theta >= 2``, even ``n_phi >= 4``).
    spacing : float
    reference_point : array_like (3,) or None
        Default the volume centroid.
    progress : optional
        The progress protocol of :mod:`symswim.progress` (``None``: silent); advanced once
        per tabulated pose.

    Returns
    -------
    FloorTable

    Examples
    --------
    A sphere (every direction alike): the table reproduces the direct value off the nodes,
    and far above it the correction tends to zero:

    >>> from symswim.shapes import Sphere
    >>> t = floor_table(Sphere(1.0), gap_range=(0.3, 4.0), n_gaps=4, n_theta=3, n_phi=6,
    ...                 spacing=1.0)
    >>> b = blob_body(Sphere(1.0), spacing=1.0)
    >>> n = np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81])
    >>> d = correction_at(b, 2.5, n)
    >>> bool(np.linalg.norm(t.correction(1.5, n) - d) < 0.02 * np.linalg.norm(d))
    True
    >>> bool(np.abs(t.correction(1e4, n)).max() < 1e-4)
    True
    """
    lo, hi = _check_table_options(gap_range, n_gaps, n_theta, n_phi)
    t0 = time.perf_counter()
    body = blob_body(shape, spacing=spacing, reference_point=reference_point)
    offsets, _ = surface_points(shape, reference_point=reference_point)
    free = _free_blob_mobility(body)
    gaps = lo * (hi / lo) ** np.linspace(0.0, 1.0, int(n_gaps))
    dirs = direction_nodes(int(n_theta), int(n_phi))
    contact = _contact_heights(offsets, dirs)
    values = np.empty((len(gaps), int(n_theta), int(n_phi), 6, 6))
    step = scaled(progress, units=values[..., 0, 0].size)
    with one_blas_thread():
        for i, g in enumerate(gaps):
            for j in range(int(n_theta)):
                for k in range(int(n_phi)):
                    values[i, j, k] = correction_at(body, contact[j, k] + g, dirs[j, k],
                                                    free=free)
                    step.advance()
    stats = {"spacing": float(spacing), "n_blobs": len(body.positions),
             "blob_radius": body.radius, "seconds": time.perf_counter() - t0,
             "evaluations": int(values[..., 0, 0].size)}
    return FloorTable(True, "", gaps, int(n_theta), int(n_phi), values, MappingProxyType(stats))


def cache_directory() -> Path:
    """Where :func:`floor_for` keeps its tables: ``$SYMSWIM_CACHE`` if set, else
    ``$XDG_CACHE_HOME/symswim`` (default ``~/.cache/symswim``).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> cache_directory().name
    'symswim'
    """
    if os.environ.get("SYMSWIM_CACHE"):
        return Path(os.environ["SYMSWIM_CACHE"]) / "symswim"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "symswim"


#: Tables shipped with symswim (swimmer A's default floor table and its floor map at the fastest
#: driving along the floor): built by ``bench/bench_walls_floor.py`` and
#: ``bench/bench_navigation_floor.py`` exactly as :func:`cached_floor_table` and
#: :func:`symswim.navigation.floor.cached_floor_map` build them, under the same keys, so that a
#: fresh installation does not spend minutes of blob solves on the shipped swimmer.
SHIPPED_TABLES = Path(__file__).with_name("tables")


def cached_path(name: str) -> Path:
    """Where the cached file ``name`` is read from: the user's :func:`cache_directory` if it holds
    it, else the copy shipped in :data:`SHIPPED_TABLES` if there is one, else the user's cache
    (where it will be written).

    Parameters
    ----------
    name : str
        The file name (a key made by :func:`cached_floor_table` or ``cached_floor_map``).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import tempfile
    >>> shipped = sorted(p.name for p in SHIPPED_TABLES.glob("floor-*.npz"))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     os.environ["SYMSWIM_CACHE"] = d
    ...     found = cached_path(shipped[0]).parent == SHIPPED_TABLES
    ...     missing = cached_path("floor-none.npz").parent == cache_directory()
    ...     del os.environ["SYMSWIM_CACHE"]
    >>> found, missing
    (True, True)
    """
    user = cache_directory() / name
    if user.exists():
        return user
    shipped = SHIPPED_TABLES / name
    return shipped if shipped.exists() else user


def cached_floor_table(shape: Any, *, progress=None, **options: Any) -> FloorTable:
    """:func:`floor_table`, kept on disk (:func:`cache_directory`) under a key made of the
    shape's geometry and the options: built once per shape and options, read back after.

    Parameters
    ----------
    shape
        A shape with ``geometry()``.
    progress : optional
        Passed to :func:`floor_table` when the table is built (the cache holds it after).
    **options
        Those of :func:`floor_table`.

    Returns
    -------
    FloorTable

    Examples
    --------
    >>> import tempfile
    >>> from symswim.shapes import Sphere
    >>> with tempfile.TemporaryDirectory() as d:
    ...     os.environ["SYMSWIM_CACHE"] = d
    ...     opts = dict(gap_range=(0.3, 4.0), n_gaps=4, n_theta=3, n_phi=6, spacing=1.0)
    ...     a = cached_floor_table(Sphere(1.0), **opts)
    ...     b = cached_floor_table(Sphere(1.0), **opts)
    ...     del os.environ["SYMSWIM_CACHE"]
    >>> bool(np.array_equal(a.values, b.values)), b.message
    (True, 'read from the cache')
    """
    key = json.dumps({"geometry": shape.geometry(), "options": options, "version": 1},
                     sort_keys=True, default=lambda v: np.asarray(v).tolist())
    path = cached_path(f"floor-{hashlib.sha256(key.encode()).hexdigest()[:20]}.npz")
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            stats = json.loads(str(z["stats"]))
            return FloorTable(True, "read from the cache", z["gaps"], int(z["n_theta"]),
                              int(z["n_phi"]), z["values"], MappingProxyType(stats))
    table = floor_table(shape, progress=progress, **options)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_npz(path, gaps=table.gaps, n_theta=table.n_theta, n_phi=table.n_phi,
             values=table.values, stats=json.dumps(dict(table.stats)))
    return table


@dataclasses.dataclass(frozen=True)
class Repulsion:
    """The floor's soft steric repulsion: ``U = strength * integral_S exp(-z/range) dA``.

    Attributes
    ----------
    strength : float
        Energy per unit area at contact, units ``m B / l^2`` (> 0).
    range : float
        Decay length, units ``l`` (> 0).

    Examples
    --------
    The force on a flat patch of area 1 at height 0.1 (range 0.05): ``strength/range
    exp(-2)``:

    >>> f = Repulsion(0.1, 0.05).forces(np.array([0.1]), np.array([1.0]))
    >>> round(float(f[0]), 6), round(0.1 / 0.05 * math.exp(-2), 6)
    (0.270671, 0.270671)
    """

    strength: float = 0.1
    range: float = 0.05

    def __post_init__(self):
        for name in ("strength", "range"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                    or not (math.isfinite(float(v)) and float(v) > 0):
                raise InputError(f"the repulsion {name} must be a finite number > 0, got {v!r}")
            object.__setattr__(self, name, float(v))

    def forces(self, heights: np.ndarray, areas: np.ndarray) -> np.ndarray:
        """Normal forces ``-dU/dz`` on surface elements of ``areas`` at ``heights``."""
        return self.strength / self.range * areas * np.exp(-np.maximum(heights, 0.0)
                                                          / self.range)

    def as_dict(self) -> dict[str, float]:
        """``{"strength": ..., "range": ...}``."""
        return {"strength": self.strength, "range": self.range}


class Floor:
    """A no-slip floor ``z = Z`` (lab frame, fluid above): the wall object of
    :mod:`symswim.environment` (``mobility``, ``wrench``, ``check_pose``).

    Parameters
    ----------
    swimmer : Swimmer
        Needs ``M11`` (its free-space mobility is the far limit) and, unless ``shape`` is
        given, a ``[geometry]`` table.
    table : FloorTable
        The wall's correction for the swimmer's shape (:func:`floor_table`).
    z : float
        The floor's height in the lab frame (units of l).
    repulsion : Repulsion
    shape : optional
        The shape in the swimmer's body axes (default from its geometry).
    spacing : float
        Panel size of the surface points that measure the gap and carry the repulsion.

    Examples
    --------
    A sphere swimmer far above the floor has its free-space mobility, near it a smaller one:

    >>> from symswim.mobility import sphere_swimmer
    >>> from symswim.shapes import Sphere
    >>> sw = sphere_swimmer()
    >>> t = floor_table(Sphere(1.0), gap_range=(0.3, 4.0), n_gaps=4, n_theta=3, n_phi=6,
    ...                 spacing=1.0)
    >>> fl = Floor(sw, t, z=0.0, shape=Sphere(1.0))
    >>> far = fl.mobility(np.array([0.0, 0.0, 1e5]), np.eye(3))
    >>> bool(np.allclose(far[:3, :3], sw.M11, rtol=1e-4)), round(fl.gap([0, 0, 2.0], np.eye(3)), 2)
    (True, 1.0)
    >>> bool(fl.mobility(np.array([0.0, 0.0, 2.0]), np.eye(3))[0, 0] < sw.M11[0, 0])
    True
    """

    def __init__(self, swimmer: Swimmer, table: FloorTable, *, z: float = 0.0,
                 repulsion: Repulsion | None = None, shape: Any = None, spacing: float = 0.05):
        if not isinstance(swimmer, Swimmer):
            raise InputError(f"expected a Swimmer, got {type(swimmer).__name__}")
        if swimmer.M11 is None:
            raise InputError("a floor needs the swimmer's translational mobility M11 (give "
                             "the swimmer by its drag)")
        if isinstance(z, bool) or not isinstance(z, (int, float, np.floating, np.integer)) \
                or not math.isfinite(float(z)):
            raise InputError(f"the floor height must be a finite number, got {z!r}")
        if shape is None:
            geometry = swimmer.metadata.get("geometry")
            if geometry is None:
                raise InputError(f"swimmer {swimmer.name!r} has no [geometry]: give its shape")
            shape = shape_from_geometry(dict(geometry))
        self.swimmer, self.table, self.z = swimmer, table, float(z)
        self.repulsion = Repulsion() if repulsion is None else repulsion
        self.offsets, self.areas = surface_points(shape, spacing=spacing)
        self.free = np.block([[swimmer.M11, swimmer.M12], [swimmer.M12.T, swimmer.M22]])

    def heights(self, x: ArrayLike, R: np.ndarray) -> np.ndarray:
        """Heights above the floor of the surface points at the pose ``(x, R)``."""
        return float(x[2]) - self.z + self.offsets @ R[2]

    def gap(self, x: ArrayLike, R: np.ndarray) -> float:
        """The lowest surface point's height above the floor."""
        return float(self.heights(x, R).min())

    def mobility(self, x: ArrayLike, R: np.ndarray) -> np.ndarray:
        """Body-frame 6x6 mobility (force first) at the pose: the swimmer's own plus the
        floor's correction."""
        H = float(x[2]) - self.z
        return self.free + self.table.correction(self.gap(x, R), R[2], H)

    def wrench(self, x: ArrayLike, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The repulsion ``(f_b, tau_b)`` (body components, torque about the reference
        point): normal forces on the surface points, along ``n = R^T e_z``."""
        n = R[2]
        f = self.repulsion.forces(self.heights(x, R), self.areas)
        return f.sum() * n, np.cross(f @ self.offsets, n)

    def check_pose(self, x: ArrayLike, R: np.ndarray) -> None:
        """Raise :class:`InputError` if the body cuts the floor at the pose."""
        g = self.gap(x, R)
        if not g > 0:
            raise InputError(f"the body would cut the wall: its lowest point is {-g:.3g} l "
                             f"below the floor z = {self.z:g} (start higher or lower the "
                             "floor)")

    def as_dict(self) -> dict[str, Any]:
        """``{"z": ..., "repulsion": ..., "table": stats}``."""
        return {"z": self.z, "repulsion": self.repulsion.as_dict(),
                "table": dict(self.table.stats)}


#: Table options :func:`floor_for` uses by default (blobs of panel size 0.4: 410 blobs of
#: radius 0.087 for swimmer A; gaps 0.07 to 3 l; 7 x 6 x 12 = 504 blob solves, about 0.6 s
#: each on one core; the measured error is in docs/walls.md: a 6 x 4 x 8 table had errors of
#: up to 54 % in the coupling block near contact, this one up to 15 %)
DEFAULT_TABLE = MappingProxyType({"gap_range": (0.07, 3.0), "n_gaps": 7, "n_theta": 6,
                                  "n_phi": 12, "spacing": 0.4})


def floor_for(swimmer: Swimmer, *, z: float = 0.0, repulsion: Repulsion | None = None,
              table: Mapping[str, Any] | None = None, progress=None) -> Floor:
    """The :class:`Floor` for a swimmer with a ``[geometry]``: its table built once and kept
    on disk (:func:`cached_floor_table`).

    Parameters
    ----------
    swimmer : Swimmer
    z : float
        Floor height (lab frame, units of l).
    repulsion : Repulsion or None
    table : mapping or None
        Options of :func:`floor_table` (default :data:`DEFAULT_TABLE`).
    progress : optional
        Progress of building the table the first time (:mod:`symswim.progress`).

    Returns
    -------
    Floor

    Examples
    --------
    Building swimmer A's default table takes a few minutes once (``bench/bench_walls_floor.py``);
    a swimmer without a shape is refused:

    >>> from symswim.mobility import sphere_swimmer
    >>> floor_for(sphere_swimmer())
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: swimmer ... has no [geometry]: a floor needs its shape
    """
    geometry = swimmer.metadata.get("geometry")
    if geometry is None:
        raise InputError(f"swimmer {swimmer.name!r} has no [geometry]: a floor needs its shape")
    shape = shape_from_geometry(dict(geometry))
    opts = dict(DEFAULT_TABLE if table is None else table)
    return Floor(swimmer, cached_floor_table(shape, progress=progress, **opts), z=z,
                 repulsion=repulsion, shape=shape)
