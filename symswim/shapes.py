"""Swimmer shapes and their surface discretisations for the Stokes resistance solver.

Every shape produces, at a requested panel size ``h``, a :class:`Surface`: a list of curved
six-node (quadratic, "P2") triangles. Parametric shapes (spheres, spheroids, the capped helical
rod of the paper's appendix A) place all six nodes exactly on the true surface, so the geometric
error is O(h^3); a triangulated mesh (STL, OBJ) is taken as the body itself (flat facets, mid-edge
nodes at the edge midpoints) and is refined by splitting each facet into four.

Conventions
-----------
* Lengths in the user's unit (the paper's ``l`` for its swimmers); no scaling is applied.
* Triangles are oriented with the outward normal ``x_xi x x_eta`` (checked on construction).
* Node order of a P2 triangle: corners 0, 1, 2, then the mid-edge nodes of edges 01, 12, 20;
  reference coordinates ``(xi, eta)`` with corners (0, 0), (1, 0), (0, 1).
* Helix (appendix A): centreline ``c(s) = (R cos s, R sin s, P s / (2 pi))`` for
  ``0 <= s <= s_max``, ``s_max = L / sqrt(R^2 + (P / 2 pi)^2)`` (``L`` the arc length of the
  centreline), circular cross-section of radius ``a``, hemispherical caps of radius ``a``.
"""

from __future__ import annotations

import dataclasses
import math
import struct
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputError
from .files import atomic_write_bytes, atomic_write_text, read_bytes

__all__ = [
    "Surface",
    "Sphere",
    "Spheroid",
    "AxialSpheroid",
    "positive_aspect",
    "Beads",
    "Helix",
    "TriangleMesh",
    "read_mesh",
    "write_stl",
    "write_obj",
    "icosphere",
    "Icosphere",
    "p2_basis",
    "P2Basis",
    "triangle_rule",
    "TriangleRule",
    "SurfacePoints",
    "Quadrature",
    "Moments",
    "Frame",
    "subdivide",
    "shape_from_geometry",
]


# -- reference element -----------------------------------------------------------------------
class P2Basis(NamedTuple):
    """``(N, dN_dxi, dN_deta)`` of :func:`p2_basis` (a tuple: ``N, dxi, deta = p2_basis(...)``).

    Examples
    --------
    >>> p2_basis(0.0, 0.0).N.tolist() == [1, 0, 0, 0, 0, 0]   # basis 0 is 1 at corner 0
    True
    """

    N: np.ndarray
    dN_dxi: np.ndarray
    dN_deta: np.ndarray


def p2_basis(xi: ArrayLike, eta: ArrayLike) -> P2Basis:
    """Quadratic Lagrange basis on the reference triangle and its derivatives.

    Returns ``(N, dN_dxi, dN_deta)``, each of shape ``xi.shape + (6,)``.

    Parameters
    ----------
    xi, eta : array_like
        Reference coordinates (same shape).

    Returns
    -------
    P2Basis
        ``N, dN_dxi, dN_deta``, ndarray (..., 6) each: the six basis functions (node order of
        the module docstring) and their derivatives.

    Examples
    --------
    A partition of unity, so the derivatives sum to zero:

    >>> N, dxi, deta = p2_basis(0.25, 0.25)
    >>> round(float(N.sum()), 12), round(float(dxi.sum()), 12), N.shape
    (1.0, 0.0, (6,))
    """
    xi = np.asarray(xi, dtype=float)
    eta = np.asarray(eta, dtype=float)
    l0, l1, l2 = 1.0 - xi - eta, xi, eta
    N = np.stack([l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1),
                  4 * l0 * l1, 4 * l1 * l2, 4 * l2 * l0], axis=-1)
    z = np.zeros_like(xi)
    # d/dxi with dl0 = -1, dl1 = 1, dl2 = 0; d/deta with dl0 = -1, dl1 = 0, dl2 = 1
    dxi = np.stack([-(4 * l0 - 1), 4 * l1 - 1, z, 4 * (l0 - l1), 4 * l2, -4 * l2], axis=-1)
    deta = np.stack([-(4 * l0 - 1), z, 4 * l2 - 1, -4 * l1, 4 * l1, 4 * (l0 - l2)], axis=-1)
    return P2Basis(N, dxi, deta)


class TriangleRule(NamedTuple):
    """``(xi, eta, w)`` of :func:`triangle_rule` (a tuple: ``xi, eta, w = triangle_rule(n)``).

    Examples
    --------
    >>> round(float(triangle_rule(2).w.sum()), 12)
    0.5
    """

    xi: np.ndarray
    eta: np.ndarray
    w: np.ndarray


def triangle_rule(n: int) -> TriangleRule:
    """Collapsed (Duffy) Gauss-Legendre rule with ``n * n`` points on the reference triangle.

    Exact for polynomials of degree ``2 n - 1``. Returns ``(xi, eta, w)`` with ``sum(w) = 1/2``.

    Parameters
    ----------
    n : int
        Gauss points per direction.

    Returns
    -------
    TriangleRule
        ``xi, eta, w``, ndarray (n * n,) each: points and weights.

    Examples
    --------
    The integral of ``xi eta`` over the reference triangle is ``1/24``:

    >>> xi, eta, w = triangle_rule(3)
    >>> round(float(w.sum()), 12), round(float(24 * (w * xi * eta).sum()), 12)
    (0.5, 1.0)
    """
    g, gw = np.polynomial.legendre.leggauss(n)
    g = (g + 1) / 2
    gw = gw / 2
    u, v = np.meshgrid(g, g, indexing="ij")
    wu, wv = np.meshgrid(gw, gw, indexing="ij")
    xi = u.ravel()
    eta = (v * (1 - u)).ravel()
    w = (wu * wv * (1 - u)).ravel()
    return TriangleRule(xi, eta, w)


# -- the discretised surface --------------------------------------------------------------------
class SurfacePoints(NamedTuple):
    """``(x, x_xi, x_eta)`` of :meth:`Surface.evaluate`: points and tangents, (K, q, 3) each.

    Examples
    --------
    >>> s = Sphere(1.0).surface(h=1.0)
    >>> s.evaluate(np.array([0.0]), np.array([0.0])).x.shape == (s.n_panels, 1, 3)
    True
    """

    x: np.ndarray
    x_xi: np.ndarray
    x_eta: np.ndarray


class Quadrature(NamedTuple):
    """``(points, normals, weights)`` of :meth:`Surface.quadrature`: (K, q, 3), (K, q, 3) and
    (K, q).

    Examples
    --------
    >>> q = Sphere(1.0).surface(h=0.5).quadrature(4)
    >>> bool(abs(q.weights.sum() - 4 * np.pi) < 0.01), q.points.shape == q.normals.shape
    (True, True)
    """

    points: np.ndarray
    normals: np.ndarray
    weights: np.ndarray


class Moments(NamedTuple):
    """``(volume, centroid)`` of :meth:`Surface.moments`.

    Examples
    --------
    >>> round(Sphere(1.0).surface(h=0.5).moments().volume, 2)
    4.19
    """

    volume: float
    centroid: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class Surface:
    """A closed surface made of curved six-node triangles.

    Attributes
    ----------
    nodes : ndarray (K, 6, 3)
        Node coordinates of each triangle (see the module docstring for the order).
    exact_geometry : bool
        True if the nodes lie on the true surface of a parametric shape (geometric error
        O(h^3)); False for a faceted mesh (the facets are the body).

    Examples
    --------
    >>> import math
    >>> s = Sphere(1.0).surface(0.5)
    >>> s.n_panels, round(s.area / (4 * math.pi), 4), round(s.volume / (4 / 3 * math.pi), 4)
    (196, 0.9998, 0.9996)
    """

    nodes: np.ndarray
    exact_geometry: bool = True

    def __post_init__(self):
        a = np.array(self.nodes, dtype=float)
        if a.ndim != 3 or a.shape[1:] != (6, 3) or a.shape[0] == 0:
            raise InputError("a surface needs an array of shape (K, 6, 3)")
        a.flags.writeable = False
        object.__setattr__(self, "nodes", a)

    @property
    def n_panels(self) -> int:
        """Number of panels ``K``."""
        return int(self.nodes.shape[0])

    def evaluate(self, xi: ArrayLike, eta: ArrayLike) -> SurfacePoints:
        """Points and tangent vectors at reference coordinates ``(xi, eta)`` (1-D arrays).

        Returns the :class:`SurfacePoints` ``(x, x_xi, x_eta)``, each of shape
        ``(K, len(xi), 3)``.
        """
        N, dxi, deta = p2_basis(xi, eta)
        x = np.matmul(N, self.nodes)
        t1 = np.matmul(dxi, self.nodes)
        t2 = np.matmul(deta, self.nodes)
        return SurfacePoints(x, t1, t2)

    def quadrature(self, n: int = 4) -> Quadrature:
        """Points ``(K, q, 3)``, outward unit normals ``(K, q, 3)`` and weights ``(K, q)`` of the
        ``n x n`` collapsed Gauss rule on every panel (weights include the surface Jacobian),
        as a :class:`Quadrature`."""
        xi, eta, w = triangle_rule(n)
        x, t1, t2 = self.evaluate(xi, eta)
        nvec = np.cross(t1, t2)
        jac = np.linalg.norm(nvec, axis=-1)
        return Quadrature(x, nvec / jac[..., None], w[None, :] * jac)

    @property
    def collocation_points(self) -> np.ndarray:
        """The image of the reference centroid ``(1/3, 1/3)`` on every panel, ``(K, 3)``."""
        x, _, _ = self.evaluate(np.array([1 / 3]), np.array([1 / 3]))
        return x[:, 0, :]

    @property
    def areas(self) -> np.ndarray:
        """Panel areas ``(K,)`` (4 x 4 Gauss, exact up to the curvature of the P2 map)."""
        _, _, w = self.quadrature(4)
        return w.sum(axis=1)

    @property
    def area(self) -> float:
        """Total area."""
        return float(self.areas.sum())

    @property
    def sizes(self) -> np.ndarray:
        """Panel radii ``(K,)``: the largest distance from a panel's collocation point to its
        nodes."""
        c = self.collocation_points
        return np.linalg.norm(self.nodes - c[:, None, :], axis=-1).max(axis=1)

    @property
    def h(self) -> float:
        """Mean panel size ``sqrt(area / K)``."""
        return math.sqrt(self.area / self.n_panels)

    def moments(self) -> Moments:
        """Enclosed volume and volume centroid by the divergence theorem (a :class:`Moments`).

        ``V = 1/3 int x . n dA``, ``V c_k = 1/2 int x_k^2 n_k dA``; the integrands are
        polynomials on P2 triangles, integrated exactly by the 5 x 5 rule.
        """
        x, nrm, w = self.quadrature(5)
        vol = float(np.sum(w * np.einsum("tqd,tqd->tq", x, nrm)) / 3)
        first = 0.5 * np.einsum("tq,tqd->d", w, x * x * nrm)
        return Moments(vol, first / vol)

    @property
    def volume(self) -> float:
        """Enclosed volume (see :meth:`moments`)."""
        return self.moments()[0]

    @property
    def centroid(self) -> np.ndarray:
        """Volume centroid (see :meth:`moments`)."""
        return self.moments()[1]

    def transformed(self, rotation: ArrayLike | None = None,
                    translation: ArrayLike | None = None) -> Surface:
        """The surface moved rigidly: ``x -> rotation @ x + translation``."""
        nodes = self.nodes
        if rotation is not None:
            Rm = np.asarray(rotation, dtype=float)
            nodes = nodes @ Rm.T
            if np.linalg.det(Rm) < 0:  # keep the outward orientation
                nodes = nodes[:, [0, 2, 1, 5, 4, 3], :]
        if translation is not None:
            nodes = nodes + np.asarray(translation, dtype=float)
        return Surface(nodes, exact_geometry=self.exact_geometry)

    def join(self, other: Surface) -> Surface:
        """The panels of both surfaces (exact geometry only if both are)."""
        return Surface(np.concatenate([self.nodes, other.nodes]),
                       exact_geometry=self.exact_geometry and other.exact_geometry)


def _orient(nodes, inside):
    """Flip triangles whose normal at the centroid points towards ``inside`` (K, 3)."""
    s = Surface(nodes)
    x, t1, t2 = s.evaluate(np.array([1 / 3]), np.array([1 / 3]))
    n = np.cross(t1[:, 0], t2[:, 0])
    flip = np.einsum("td,td->t", n, x[:, 0] - inside) < 0
    out = np.array(nodes)
    out[flip] = out[flip][:, [0, 2, 1, 5, 4, 3], :]
    return out


def _param_patch(func, u, v, *, pole_at_u0=False, return_params=False):
    """P2 triangles of the parametric patch ``func(U, V) -> (..., 3)`` on the grid ``u x v``.

    Each grid cell is split into two triangles along its shorter diagonal; mid-edge nodes are the
    images of the parameter midpoints, so every node lies on the surface. With ``pole_at_u0``
    the row ``u[0]`` is a single point (a pole) and its cells become single triangles.
    """
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    corner = {}

    def at(i, j):
        # each grid point is a corner of up to four cells: evaluated once (the same scalar
        # call as before, a quarter of the calls: the helix's mesh took 2.4 of its 3.9 s)
        if (i, j) not in corner:
            corner[i, j] = func(u[i], v[j])
        return corner[i, j]

    tris = []
    for i in range(len(u) - 1):
        for j in range(len(v) - 1):
            a, b = (u[i], v[j]), (u[i + 1], v[j])
            c, d = (u[i + 1], v[j + 1]), (u[i], v[j + 1])
            if pole_at_u0 and i == 0:
                tris.append((a, b, c))
                continue
            pa, pb, pc, pd = at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)
            if np.linalg.norm(pa - pc) <= np.linalg.norm(pb - pd):
                tris += [(a, b, c), (a, c, d)]
            else:
                tris += [(a, b, d), (b, c, d)]
    P = np.array(tris)  # (K, 3, 2) parameter corners
    mids = np.stack([(P[:, 0] + P[:, 1]) / 2, (P[:, 1] + P[:, 2]) / 2,
                     (P[:, 2] + P[:, 0]) / 2], axis=1)
    if pole_at_u0:
        # at a pole the parameter midpoint must keep the azimuth of the non-pole end
        for k, (e0, e1) in enumerate(((0, 1), (1, 2), (2, 0))):
            at_pole = np.isclose(P[:, e0, 0], u[0])
            mids[at_pole, k, 1] = P[at_pole, e1, 1]
            at_pole = np.isclose(P[:, e1, 0], u[0])
            mids[at_pole, k, 1] = P[at_pole, e0, 1]
    allp = np.concatenate([P, mids], axis=1)  # (K, 6, 2)
    nodes = func(allp[..., 0], allp[..., 1])
    return (nodes, allp) if return_params else nodes


# -- shapes ----------------------------------------------------------------------------------
def _positive(value, what):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number") from None
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{what} must be positive and finite, got {value!r}")
    return v


def _sphere_patch_nodes(n_theta, n_phi):
    """Unit sphere as a polar (theta, phi) grid with poles (P2 nodes on the sphere)."""
    def f(t, p):
        return np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=-1)

    # two hemispheres, each with its pole at u[0], meeting at the equator
    th = np.linspace(0.0, np.pi / 2, n_theta + 1)
    ph = np.linspace(0.0, 2 * np.pi, n_phi + 1)
    north = _param_patch(f, th, ph, pole_at_u0=True)
    south = north * np.array([1.0, 1.0, -1.0])
    return np.concatenate([north, south])


def _sphere_resolution(h, radius):
    n_phi = max(8, int(math.ceil(2 * math.pi * radius / h)))
    n_phi += n_phi % 2
    n_theta = max(2, int(round(n_phi / 4)))
    return n_theta, n_phi


@dataclasses.dataclass(frozen=True)
class Sphere:
    """A sphere of ``radius`` centred at ``centre``.

    Parameters
    ----------
    radius : float
        Positive.
    centre : tuple of 3 floats

    Examples
    --------
    >>> s = Sphere(2.0, (0.0, 0.0, 1.0))
    >>> round(s.area, 6), s.geometry()["kind"], s.surface(1.0).n_panels
    (50.265482, 'sphere', 196)
    """

    radius: float = 1.0
    centre: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "radius", _positive(self.radius, "the sphere radius"))
        object.__setattr__(self, "centre", tuple(float(x) for x in self.centre))

    @property
    def area(self) -> float:
        """``4 pi r^2``."""
        return 4 * math.pi * self.radius**2

    def surface(self, h: float) -> Surface:
        """Polar-grid P2 triangulation with panel size about ``h``."""
        nt, nph = _sphere_resolution(h, self.radius)
        nodes = _sphere_patch_nodes(nt, nph) * self.radius + np.array(self.centre)
        return Surface(_orient(nodes, np.array(self.centre)))

    def geometry(self) -> dict[str, Any]:
        """The ``[geometry]`` table (see :func:`shape_from_geometry`)."""
        return {"kind": "sphere", "radius": self.radius, "centre": list(self.centre)}


@dataclasses.dataclass(frozen=True)
class Spheroid:
    """Spheroid with semi-axis ``a`` along ``x`` and ``b`` along ``y`` and ``z``, centred at 0.

    Parameters
    ----------
    a, b : float
        Semi-axes (prolate if ``a > b``, oblate if ``a < b``).

    Examples
    --------
    >>> sp = Spheroid(2.0, 1.0)
    >>> round(sp.area, 4), sp.surface(0.5).n_panels
    (21.4784, 252)
    """

    a: float = 2.0
    b: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "a", _positive(self.a, "the semi-axis a"))
        object.__setattr__(self, "b", _positive(self.b, "the semi-axis b"))

    @property
    def area(self) -> float:
        """Closed-form surface area."""
        a, b = self.a, self.b
        if abs(a - b) < 1e-12 * a:
            return 4 * math.pi * a * a
        if a > b:
            e = math.sqrt(1 - b * b / (a * a))
            return 2 * math.pi * b * b * (1 + a / (b * e) * math.asin(e))
        e = math.sqrt(1 - a * a / (b * b))
        return 2 * math.pi * b * b * (1 + (1 - e * e) / e * math.atanh(e))

    def surface(self, h: float) -> Surface:
        """Polar grid with the poles on the ``x`` axis, polar angle uniform in arc length
        (approximately), P2 nodes on the spheroid."""
        a, b = self.a, self.b
        n_phi = max(8, int(math.ceil(2 * math.pi * b / h)))
        n_phi += n_phi % 2
        # meridian arc length ~ pi * sqrt((a^2 + b^2) / 2) / 2 per half
        half = math.pi / 2 * math.sqrt((a * a + b * b) / 2)
        n_t = max(2, int(math.ceil(half / h)))

        def f(t, p):
            return np.stack([a * np.cos(t), b * np.sin(t) * np.cos(p),
                             b * np.sin(t) * np.sin(p)], axis=-1)

        t = np.linspace(0.0, np.pi / 2, n_t + 1)
        p = np.linspace(0.0, 2 * np.pi, n_phi + 1)
        front = _param_patch(f, t, p, pole_at_u0=True)
        back = front * np.array([-1.0, 1.0, 1.0])
        return Surface(_orient(np.concatenate([front, back]), np.zeros(3)))

    def geometry(self) -> dict[str, Any]:
        """The ``[geometry]`` table (see :func:`shape_from_geometry`)."""
        return {"kind": "spheroid", "a": self.a, "b": self.b}


#: Body x -> z, z -> -x: the :class:`Spheroid` (axis x) turned onto body z
_X_TO_Z = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def positive_aspect(r: float) -> float:
    """The aspect ratio ``r`` as a float, or a one-line :class:`InputError` unless it is positive
    and finite.

    Examples
    --------
    >>> positive_aspect(2)
    2.0
    """
    r = float(r)
    if not (math.isfinite(r) and r > 0):
        raise InputError(f"the aspect ratio must be a positive finite number, got {r!r}")
    return r


@dataclasses.dataclass(frozen=True)
class AxialSpheroid:
    """A spheroid with semi-axis ``aspect`` along the body's z axis and 1 across.

    The panels are those of :class:`Spheroid` turned from x onto z.

    Parameters
    ----------
    aspect : float
        The semi-axis along z (> 1 prolate, < 1 oblate, 1 a unit sphere).

    Examples
    --------
    >>> s = AxialSpheroid(2.0)
    >>> s.geometry()["kind"], bool(np.ptp(s.surface(0.5).nodes[..., 2]) > 3.99)
    ('axial_spheroid', True)
    """

    aspect: float = 2.0

    def __post_init__(self):
        object.__setattr__(self, "aspect", positive_aspect(self.aspect))

    @property
    def area(self) -> float:
        """Closed-form surface area."""
        return Spheroid(self.aspect, 1.0).area

    @property
    def volume(self) -> float:
        """``4 pi r / 3``."""
        return 4.0 * math.pi * self.aspect / 3.0

    @property
    def centroid(self) -> np.ndarray:
        """The origin."""
        return np.zeros(3)

    def surface(self, h: float) -> Surface:
        """The panels of ``Spheroid(aspect, 1)`` turned onto z."""
        return Spheroid(self.aspect, 1.0).surface(h).transformed(_X_TO_Z)

    def geometry(self) -> dict[str, Any]:
        """The ``[geometry]`` table: ``kind = "axial_spheroid"`` and ``aspect`` (its own kind:
        ``kind = "spheroid"`` is the one with its axis along x)."""
        return {"kind": "axial_spheroid", "aspect": self.aspect}


@dataclasses.dataclass(frozen=True)
class Beads:
    """A rigid cluster of spheres (``centres`` (n, 3), ``radii`` (n,)); touching is allowed,
    overlap is not (the union's surface would not be the spheres').

    Parameters
    ----------
    centres : sequence of 3 floats per bead
    radii : sequence of floats, or one radius for all beads

    Examples
    --------
    >>> b = Beads([[-1, 0, 0], [1, 0, 0]], [1])
    >>> b.radii, b.geometry()["kind"]
    ((1.0, 1.0), 'beads')
    >>> Beads([[0, 0, 0], [1, 0, 0]], [1, 1])
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: beads 0 and 1 overlap (distance 1 < 2); touching is allowed, ...
    >>> [round(c[1], 4) for c in Beads.three_bead(90.0, 0.5).centres]
    [0.0, 0.7071, -0.7071]
    """

    centres: tuple
    radii: tuple

    def __post_init__(self):
        try:
            c = np.array(self.centres, dtype=float).reshape(-1, 3)
            r = np.array(self.radii, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError("bead centres must be triples of numbers and radii numbers") \
                from None
        if r.size == 1 and c.shape[0] > 1:
            r = np.full(c.shape[0], r[0])
        if c.shape[0] == 0 or c.shape[0] != r.size:
            raise InputError(f"{c.shape[0]} bead centres but {r.size} radii")
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r)) and np.all(r > 0)):
            raise InputError("bead centres must be finite and radii positive")
        for i in range(len(r)):
            for j in range(i):
                d = float(np.linalg.norm(c[i] - c[j]))
                if d < (r[i] + r[j]) * (1 - 1e-9):
                    raise InputError(f"beads {j} and {i} overlap (distance {d:.6g} < "
                                     f"{r[i] + r[j]:.6g}); touching is allowed, overlap is not")
        object.__setattr__(self, "centres", tuple(map(tuple, c.tolist())))
        object.__setattr__(self, "radii", tuple(r.tolist()))

    @classmethod
    def three_bead(cls, angle_deg: float = 90.0, radius: float = 1.0) -> Beads:
        """Three touching equal beads, the two outer ones at ``angle_deg`` about the middle one
        (Meshkati & Fu 2014; Morozov et al. 2017): middle bead at the origin, the outer ones in
        the ``x, y`` plane symmetric about the ``x`` axis."""
        angle_deg = float(angle_deg)
        if not 60.0 <= angle_deg <= 180.0:
            raise InputError(f"the three-bead vertex angle must lie in [60, 180] degrees (below "
                             f"60 the outer beads overlap), got {angle_deg:g}")
        t = math.radians(angle_deg) / 2
        d = 2 * radius
        return cls(centres=((0.0, 0.0, 0.0), (d * math.cos(t), d * math.sin(t), 0.0),
                            (d * math.cos(t), -d * math.sin(t), 0.0)),
                   radii=(radius, radius, radius))

    @property
    def area(self) -> float:
        """Sum of the spheres' areas."""
        return float(sum(4 * math.pi * r * r for r in self.radii))

    def surface(self, h: float) -> Surface:
        """Each sphere triangulated with panel size about ``h``, its poles turned away from its
        nearest neighbour so that the contact points sit in well-shaped panels."""
        c = np.array(self.centres)
        parts = []
        for i, (ci, ri) in enumerate(zip(c, self.radii)):
            nt, nph = _sphere_resolution(h, ri)
            unit = _sphere_patch_nodes(nt, nph)
            if len(c) > 1:
                others = [j for j in range(len(c)) if j != i]
                j = min(others, key=lambda k: np.linalg.norm(c[k] - ci))
                unit = unit @ _rotation_pole_away(c[j] - ci).T
            parts.append(_orient(unit * ri + ci, ci))
        return Surface(np.concatenate(parts))

    def geometry(self) -> dict[str, Any]:
        """The ``[geometry]`` table (see :func:`shape_from_geometry`)."""
        return {"kind": "beads", "centres": [list(x) for x in self.centres],
                "radii": list(self.radii)}


def _rotation_pole_away(direction):
    """A rotation taking ``z`` to a direction perpendicular to ``direction`` (so the polar grid's
    equator passes through the contact point)."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    # new z axis perpendicular to d; new x axis along d (contact on the equator at phi = 0)
    trial = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    z = np.cross(d, trial)
    z /= np.linalg.norm(z)
    y = np.cross(z, d)
    return np.column_stack([d, y, z])


class Frame(NamedTuple):
    """``(T, N, B)`` of :meth:`Helix.frame`: tangent, normal and binormal.

    Examples
    --------
    >>> h = Helix(helix_radius=0.7158, pitch=1.3789, arc_length=7.0566, section_radius=0.3343)
    >>> f = h.frame(0.0)
    >>> round(float(np.dot(f.T, f.N)), 12)
    0.0
    """

    T: np.ndarray
    N: np.ndarray
    B: np.ndarray


@dataclasses.dataclass(frozen=True)
class Helix:
    """The capped helical rod of the paper's appendix A.

    Parameters
    ----------
    helix_radius, pitch, arc_length, section_radius : float
        ``R``, ``P``, the centreline's arc length ``L`` and the cross-section radius ``a``, in
        the user's length unit. The centreline is ``(R cos s, R sin s, P s / 2 pi)``,
        ``0 <= s <= s_max``; hemispherical caps of radius ``a`` close both ends.
    aspect : float
        Panel length along the centreline divided by the panel width around it (default 1.5).

    Examples
    --------
    Swimmer A's helix (the geometry of ``A.toml``):

    >>> h = Helix(helix_radius=0.7158, pitch=1.3789, arc_length=7.0566, section_radius=0.3343)
    >>> round(h.volume, 4), round(h.area, 4), round(h.s_max, 4)
    (2.634, 16.2265, 9.4253)
    >>> Helix(helix_radius=1.0, pitch=0.5, arc_length=20, section_radius=0.4)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: the rod touches itself: ... (increase the pitch)
    """

    helix_radius: float
    pitch: float
    arc_length: float
    section_radius: float
    aspect: float = 1.5

    def __post_init__(self):
        R = _positive(self.helix_radius, "the helix radius")
        P = float(self.pitch)
        if not math.isfinite(P):
            raise InputError("the pitch must be finite")
        L = _positive(self.arc_length, "the arc length")
        a = _positive(self.section_radius, "the cross-section radius")
        object.__setattr__(self, "helix_radius", R)
        object.__setattr__(self, "pitch", P)
        object.__setattr__(self, "arc_length", L)
        object.__setattr__(self, "section_radius", a)
        object.__setattr__(self, "aspect", _positive(self.aspect, "the panel aspect ratio"))
        if a * self.curvature >= 1:
            raise InputError(f"the cross-section radius {a:g} is not below the centreline's "
                             f"radius of curvature {1 / self.curvature:g}: the tube self-"
                             "intersects")
        gap = self._min_clearance()
        if gap < 2 * a * (1 - 1e-9):
            raise InputError(f"the rod touches itself: centreline points {gap:.4g} apart are "
                             f"closer than 2 a = {2 * a:.4g} (increase the pitch)")

    @property
    def c(self) -> float:
        """``P / (2 pi)``."""
        return self.pitch / (2 * math.pi)

    @property
    def speed(self) -> float:
        """``|dc/ds| = sqrt(R^2 + c^2)``."""
        return math.hypot(self.helix_radius, self.c)

    @property
    def s_max(self) -> float:
        return self.arc_length / self.speed

    @property
    def curvature(self) -> float:
        return self.helix_radius / self.speed**2

    def centreline(self, s: ArrayLike) -> np.ndarray:
        """Centreline points ``c(s)`` (``s.shape + (3,)``)."""
        s = np.asarray(s, dtype=float)
        R, c = self.helix_radius, self.c
        return np.stack([R * np.cos(s), R * np.sin(s), c * s], axis=-1)

    def frame(self, s: ArrayLike) -> Frame:
        """Frenet frame ``(T, N, B)`` of the centreline at ``s`` (each ``s.shape + (3,)``), as
        a :class:`Frame`."""
        s = np.asarray(s, dtype=float)
        R, c, w = self.helix_radius, self.c, self.speed
        T = np.stack([-R * np.sin(s), R * np.cos(s), np.full_like(s, c)], axis=-1) / w
        N = np.stack([-np.cos(s), -np.sin(s), np.zeros_like(s)], axis=-1)
        B = np.cross(T, N)
        return Frame(T, N, B)

    def _min_clearance(self):
        """Smallest distance between centreline points more than half a turn of arc apart
        (a proxy for contact between neighbouring coils; sampled)."""
        smax = self.s_max
        if smax <= math.pi:
            return math.inf
        s = np.linspace(0.0, smax, 721)
        x = self.centreline(s)
        d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
        far = np.abs(s[:, None] - s[None, :]) * self.speed > math.pi * self.speed / 1.0
        far &= np.abs(s[:, None] - s[None, :]) > math.pi
        return float(d[far].min()) if np.any(far) else math.inf

    @property
    def volume(self) -> float:
        """Exact: ``pi a^2 L`` (Pappus, valid for ``a kappa < 1``) plus a sphere."""
        a = self.section_radius
        return math.pi * a * a * self.arc_length + 4 / 3 * math.pi * a**3

    @property
    def centroid(self) -> np.ndarray:
        """Exact volume centroid.

        Tube: the volume element is ``(1 - kappa rho cos phi) rho d rho d phi dl`` with ``N``
        the principal normal, so a slice at ``s`` has its centroid at ``c(s) - kappa a^2/4 N``.
        Caps: hemispheres with centroids ``3 a / 8`` beyond the end points along the tangent.
        """
        a, k = self.section_radius, self.curvature
        smax, R, c = self.s_max, self.helix_radius, self.c
        # int_0^smax c(s) ds and int N ds in closed form (dl = speed ds)
        ic = np.array([R * math.sin(smax), R * (1 - math.cos(smax)), c * smax**2 / 2])
        iN = np.array([-math.sin(smax), -(1 - math.cos(smax)), 0.0])
        tube = math.pi * a * a * self.speed * (ic - k * a * a / 4 * iN)
        T0, _, _ = self.frame(np.array(0.0))
        T1, _, _ = self.frame(np.array(smax))
        hv = 2 / 3 * math.pi * a**3
        caps = hv * (self.centreline(0.0) - 3 * a / 8 * T0 + self.centreline(smax) + 3 * a / 8 * T1)
        return (tube + caps) / self.volume

    @property
    def area(self) -> float:
        a = self.section_radius
        return 2 * math.pi * a * self.arc_length + 4 * math.pi * a * a

    def _tube(self, s, phi):
        T, N, B = self.frame(s)
        a = self.section_radius
        return (self.centreline(s) + a * (np.cos(phi)[..., None] * N
                                          + np.sin(phi)[..., None] * B))

    def _cap(self, end):
        s0 = 0.0 if end == 0 else self.s_max
        sign = -1.0 if end == 0 else 1.0
        T, N, B = (np.asarray(v) for v in self.frame(np.array(s0)))
        x0 = self.centreline(s0)
        a = self.section_radius

        def f(alpha, phi):
            # alpha = 0 at the pole, pi/2 on the joining circle
            ca, sa = np.cos(alpha)[..., None], np.sin(alpha)[..., None]
            return x0 + a * (sign * ca * T + sa * (np.cos(phi)[..., None] * N
                                                   + np.sin(phi)[..., None] * B))

        return f, x0

    def surface(self, h: float) -> Surface:
        """Structured P2 triangulation: ``n_phi = ceil(2 pi a / h)`` panels around, panels
        ``aspect`` times longer along the centreline, polar grids on the caps."""
        a = self.section_radius
        n_phi = max(6, int(math.ceil(2 * math.pi * a / h)))
        width = 2 * math.pi * a / n_phi
        n_s = max(2, int(math.ceil(self.arc_length / (self.aspect * width))))
        n_a = max(2, int(math.ceil(n_phi / 4)))
        s = np.linspace(0.0, self.s_max, n_s + 1)
        phi = np.linspace(0.0, 2 * np.pi, n_phi + 1)
        tube, params = _param_patch(self._tube, s, phi, return_params=True)
        inside = self.centreline(params[:, :3, 0].mean(axis=1))  # centreline point of the panel
        parts = [_orient(tube, inside)]
        alpha = np.linspace(0.0, np.pi / 2, n_a + 1)
        for end in (0, 1):
            f, x0 = self._cap(end)
            cap = _param_patch(f, alpha, phi, pole_at_u0=True)
            parts.append(_orient(cap, x0))
        return Surface(np.concatenate(parts))

    def geometry(self) -> dict[str, Any]:
        """The ``[geometry]`` table (see :func:`shape_from_geometry`)."""
        return {"kind": "helix", "helix_radius": self.helix_radius, "pitch": self.pitch,
                "arc_length": self.arc_length, "section_radius": self.section_radius}


# -- triangulated meshes ---------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class TriangleMesh:
    """A closed, consistently oriented flat triangle mesh: ``vertices`` (n, 3), ``faces`` (k, 3).

    On construction the mesh is checked to be closed (every edge in exactly two faces, with
    opposite orientations) and is oriented outward (positive enclosed volume).

    Parameters
    ----------
    vertices : array_like (n, 3)
    faces : array_like (k, 3) of int
        Vertex indices of each triangle.
    name : str

    Examples
    --------
    >>> v, f = icosphere(1)
    >>> mesh = TriangleMesh(v, f, name="ico")
    >>> round(mesh.area, 4), mesh.flat_surface().n_panels, mesh.surface(0.3).n_panels
    (11.6659, 80, 320)
    >>> TriangleMesh(v, f[:-1])
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: mesh 'mesh' is not closed: 3 edges are not shared by ...
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str = "mesh"

    def __post_init__(self):
        v = np.array(self.vertices, dtype=float)
        f = np.array(self.faces, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or len(f) < 4:
            raise InputError("a mesh needs vertices (n, 3) and at least 4 triangular faces")
        if f.min() < 0 or f.max() >= len(v):
            raise InputError("mesh faces refer to vertices that do not exist")
        if not np.all(np.isfinite(v)):
            raise InputError("mesh vertices must be finite")
        if np.max(np.abs(v)) > 1e30:
            raise InputError(f"mesh coordinates up to {np.max(np.abs(v)):.3g} exceed 1e30: give "
                             "the geometry in units of the scaling length l (--scale)")
        area2 = np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]),
                               axis=1)
        if np.any(area2 <= 1e-14 * max(float(area2.max()), 1e-300)):
            keep = area2 > 1e-14 * float(area2.max())
            f = f[keep]  # drop degenerate (zero-area) facets
        e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        key = np.sort(e, axis=1)
        _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        if np.any(counts != 2):
            raise InputError(f"mesh {self.name!r} is not closed: {int(np.sum(counts != 2))} "
                             "edges are not shared by exactly two faces")
        # consistent orientation: the two uses of each edge must run in opposite directions
        forward = (e[:, 0] < e[:, 1]).astype(int)
        s = np.zeros(counts.size, dtype=int)
        np.add.at(s, inv.ravel(), forward)
        if np.any(s != 1):
            raise InputError(f"mesh {self.name!r} is not consistently oriented")
        vol = np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6
        if vol < 0:
            f = f[:, [0, 2, 1]]
        v.flags.writeable = False
        f.flags.writeable = False
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)

    @property
    def area(self) -> float:
        """Sum of the facet areas."""
        v, f = self.vertices, self.faces
        return float(np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]),
                                    axis=1).sum() / 2)

    def flat_surface(self) -> Surface:
        """The facets as P2 triangles with mid-edge nodes at the edge midpoints."""
        v, f = self.vertices, self.faces
        c = v[f]  # (k, 3, 3)
        mids = np.stack([(c[:, 0] + c[:, 1]) / 2, (c[:, 1] + c[:, 2]) / 2,
                         (c[:, 2] + c[:, 0]) / 2], axis=1)
        return Surface(np.concatenate([c, mids], axis=1), exact_geometry=False)

    def surface(self, h: float) -> Surface:
        """The facets, each split into ``4^k`` with the smallest ``k`` making the mean panel
        size at most ``h`` (the body stays the faceted mesh)."""
        s = self.flat_surface()
        k = 0
        while s.h > h * (1 + 1e-9) and k < 8:
            s = subdivide(s)
            k += 1
        return s

    def geometry(self) -> dict[str, Any]:
        """A description of the mesh (kind, name, number of faces)."""
        return {"kind": "mesh", "name": self.name, "n_faces": int(len(self.faces))}


def subdivide(s: Surface) -> Surface:
    """Split every P2 triangle into four (nodes re-evaluated through the P2 map).

    Parameters
    ----------
    s : Surface

    Returns
    -------
    Surface
        Four times as many elements, with ``s.exact_geometry``.

    Examples
    --------
    >>> s = Sphere(1.0).surface(h=1.0)
    >>> subdivide(s).nodes.shape[0] == 4 * s.nodes.shape[0]
    True
    """
    # child corner reference coordinates
    kids = [((0, 0), (.5, 0), (0, .5)), ((.5, 0), (1, 0), (.5, .5)),
            ((0, .5), (.5, .5), (0, 1)), ((.5, .5), (0, .5), (.5, 0))]
    pts = []
    for c in kids:
        c = np.array(c, dtype=float)
        m = np.array([(c[0] + c[1]) / 2, (c[1] + c[2]) / 2, (c[2] + c[0]) / 2])
        pts.append(np.concatenate([c, m]))
    ref = np.concatenate(pts)  # (24, 2)
    x, _, _ = s.evaluate(ref[:, 0], ref[:, 1])
    return Surface(x.reshape(-1, 6, 3), exact_geometry=s.exact_geometry)


def read_mesh(path: str | Path) -> TriangleMesh:
    """Read a closed triangulated surface from STL (ASCII or binary) or OBJ.

    OBJ polygons with more than three vertices are fan-triangulated; vertices of STL files are
    merged when they coincide to 1e-9 of the bounding box.

    Parameters
    ----------
    path : str or Path
        A ``.stl`` or ``.obj`` file.

    Returns
    -------
    TriangleMesh
        Named after the file's stem.

    Raises
    ------
    InputError
        Unreadable file, unknown suffix, malformed or open mesh.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> v, f = icosphere(1)
    >>> with tempfile.TemporaryDirectory() as work:
    ...     mesh = read_mesh(write_stl(pathlib.Path(work) / "ico.stl", v, f))
    >>> mesh.name, mesh.vertices.shape, mesh.faces.shape
    ('ico', (42, 3), (80, 3))
    """
    path = Path(path)
    data = read_bytes(path)
    suffix = path.suffix.lower()
    if suffix == ".obj":
        v, f = _parse_obj(data.decode("utf-8", errors="replace"), path)
    elif suffix == ".stl":
        v, f = _parse_stl(data, path)
    else:
        raise InputError(f"unknown mesh format {suffix!r} (use .stl or .obj)")
    return TriangleMesh(v, f, name=path.stem)


def _parse_obj(text, path):
    verts, faces = [], []
    for line in text.splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            try:
                xyz = [float(x) for x in parts[1:4]]
            except ValueError:
                xyz = []
            if len(xyz) != 3:
                raise InputError(f"{path}: bad vertex line {line!r} (need x y z)")
            verts.append(xyz)
        elif parts[0] == "f":
            try:
                idx = [int(p.split("/")[0]) for p in parts[1:]]
            except ValueError:
                raise InputError(f"{path}: bad face line {line!r}") from None
            if len(idx) < 3 or 0 in idx:
                raise InputError(f"{path}: bad face line {line!r} (need 3 or more vertex "
                                 "indices, counted from 1)")
            idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
            for k in range(1, len(idx) - 1):
                faces.append([idx[0], idx[k], idx[k + 1]])
    if not verts or not faces:
        raise InputError(f"{path}: no vertices or faces found")
    return np.array(verts), np.array(faces)


def _parse_stl(data, path):
    tris = None
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * n:
            rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                      ("a", "<u2")]), count=n, offset=84)
            tris = rec["v"].astype(float)
            if n == 0:
                raise InputError(f"{path}: binary STL with 0 triangles")
    if tris is None:
        text = data.decode("ascii", errors="replace")
        if not text.lstrip().lower().startswith("solid"):
            raise InputError(f"{path}: neither binary nor ASCII STL")
        vals = []
        for line in text.splitlines():
            parts = line.split()
            if parts and parts[0].lower() == "vertex":
                try:
                    vals.append([float(x) for x in parts[1:4]])
                except ValueError:
                    raise InputError(f"{path}: bad vertex line {line!r}") from None
        if not vals or len(vals) % 3:
            raise InputError(f"{path}: no complete facets found")
        tris = np.array(vals).reshape(-1, 3, 3)
    pts = tris.reshape(-1, 3)
    if not np.all(np.isfinite(pts)):
        raise InputError(f"{path}: vertex coordinates must be finite")
    scale = float(np.ptp(pts, axis=0).max()) or 1.0
    key = np.round(pts / (scale * 1e-9)).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return pts[first], inv.reshape(-1, 3)


def write_stl(path: str | Path, vertices: ArrayLike, faces: ArrayLike, *,
              binary: bool = False) -> Path:
    """Write a triangle mesh as STL (ASCII by default).

    Parameters
    ----------
    path : str or Path
        The target (written atomically, see :mod:`symswim.files`).
    vertices : array_like (n, 3)
    faces : array_like (k, 3) of int
    binary : bool
        Binary STL (single precision) instead of ASCII.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> v, f = icosphere(0)
    >>> with tempfile.TemporaryDirectory() as work:
    ...     text = write_stl(pathlib.Path(work) / "ico.stl", v, f).read_text()
    >>> text.splitlines()[0], text.count("facet normal")
    ('solid symswim', 20)
    """
    path = Path(path)
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=int)
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    if binary:
        rec = np.zeros(len(f), dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                               ("a", "<u2")]))
        rec["n"], rec["v"] = n, tri
        return atomic_write_bytes(path, b"symswim".ljust(80, b" ") + struct.pack("<I", len(f))
                                  + rec.tobytes())
    lines = ["solid symswim"]
    for k in range(len(f)):
        lines.append(f"  facet normal {n[k, 0]:.9e} {n[k, 1]:.9e} {n[k, 2]:.9e}")
        lines.append("    outer loop")
        for p in tri[k]:
            lines.append(f"      vertex {p[0]:.12e} {p[1]:.12e} {p[2]:.12e}")
        lines.append("    endloop")
        lines.append("  endfacet")
    lines.append("endsolid symswim")
    return atomic_write_text(path, "\n".join(lines) + "\n")


def write_obj(path: str | Path, vertices: ArrayLike, faces: ArrayLike) -> Path:
    """Write a triangle mesh as OBJ.

    Parameters
    ----------
    path : str or Path
        The target (written atomically).
    vertices : array_like (n, 3)
    faces : array_like (k, 3) of int
        Zero-based (written one-based, as OBJ counts).

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> v, f = icosphere(1)
    >>> with tempfile.TemporaryDirectory() as work:
    ...     mesh = read_mesh(write_obj(pathlib.Path(work) / "ico.obj", v, f))
    >>> bool(np.allclose(mesh.vertices, v)), mesh.faces.shape
    (True, (80, 3))
    """
    path = Path(path)
    lines = [f"v {p[0]:.12e} {p[1]:.12e} {p[2]:.12e}" for p in np.asarray(vertices, float)]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(faces, int)]
    return atomic_write_text(path, "\n".join(lines) + "\n")


class Icosphere(NamedTuple):
    """``(vertices, faces)`` of :func:`icosphere` (a tuple: ``v, f = icosphere(level)``).

    Examples
    --------
    >>> icosphere(0).faces.shape
    (20, 3)
    """

    vertices: np.ndarray
    faces: np.ndarray


def icosphere(level: int = 2, radius: float = 1.0) -> Icosphere:
    """Vertices and faces of a subdivided icosahedron on a sphere (for test meshes).

    Parameters
    ----------
    level : int
        Subdivisions (each splits every face into four).
    radius : float

    Returns
    -------
    Icosphere
        ``vertices`` ndarray (n, 3) and ``faces`` ndarray (20 * 4**level, 3) of int.

    Examples
    --------
    >>> v, f = icosphere(2)
    >>> v.shape, f.shape
    ((162, 3), (320, 3))
    """
    t = (1 + math.sqrt(5)) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(p, float) / np.linalg.norm(p) for p in v]
    faces = list(f)
    for _ in range(level):
        cache = {}
        new = []

        def mid(i, j, cache=cache):
            k = (min(i, j), max(i, j))
            if k not in cache:
                p = verts[i] + verts[j]
                verts.append(p / np.linalg.norm(p))
                cache[k] = len(verts) - 1
            return cache[k]

        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return Icosphere(np.array(verts) * radius, np.array(faces))


def shape_from_geometry(geometry: Mapping[str, Any]) -> Helix | Beads | Sphere | Spheroid:
    """The shape described by a swimmer file's ``[geometry]`` table (kinds ``helix``,
    ``beads`` with ``centres`` and ``radii``, ``sphere``, ``spheroid``, ``axial_spheroid``).

    Parameters
    ----------
    geometry : mapping
        ``kind`` and the parameters of that kind (as written by the shapes' ``geometry()``).

    Returns
    -------
    Helix, Beads, Sphere or Spheroid

    Raises
    ------
    InputError
        Unknown kind or a missing parameter.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> shape_from_geometry(load_swimmer("A").metadata["geometry"])
    Helix(helix_radius=0.7158, pitch=1.3789, arc_length=7.0566, section_radius=0.3343, aspect=1.5)
    >>> shape_from_geometry(Spheroid(3.0, 1.0).geometry())
    Spheroid(a=3.0, b=1.0)
    """
    g = dict(geometry)
    kind = g.get("kind")
    try:
        if kind == "helix":
            return Helix(g["helix_radius"], g["pitch"], g["arc_length"], g["section_radius"])
        if kind == "beads":
            return Beads(g["centres"], g["radii"])
        if kind == "sphere":
            return Sphere(g["radius"], tuple(g.get("centre", (0, 0, 0))))
        if kind == "spheroid":
            return Spheroid(g["a"], g["b"])
        if kind == "axial_spheroid":
            return AxialSpheroid(g["aspect"])
    except KeyError as exc:
        raise InputError(f"geometry of kind {kind!r} lacks {exc.args[0]!r}") from None
    raise InputError(f"cannot rebuild a shape of kind {kind!r} from its geometry table")
