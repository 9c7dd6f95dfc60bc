"""The one right-hand side of the body's motion: what acts on it and how the fluid answers.

Every term of the lab-frame model joins here (issue 26: "one right-hand side that every new
term joins"), so that the moving-axis model, the navigation planner's verification, a flow and a
wall all see the same velocities.

Model
-----
In the body frame (``R`` the body-to-lab rotation, ``x`` the lab position of the reference
point, lengths in ``l``, time in ``t_c``), the body carries the wrench ``(f, tau)`` of

* the field: ``tau_m = m x B_b`` with ``B_b = R^T B_lab`` (no force in a uniform field);
* gravity and buoyancy (:class:`symswim.loads.Loads`): ``f_g = c g_b``, ``tau_g = a x g_b``
  with the upward unit vector ``g_b = R^T up`` (``c`` the force coefficient, ``a = gamma arm``);
* a wall's contact (steric) repulsion, when there is a wall;

and the rigid-body velocity of the reference point is

    [v; omega] = M(x, R) [f; tau] + [v_flow; omega_flow],

with ``M = [[M11, M12], [M12^T, M22]]`` the body-frame mobility: the swimmer's own (unbounded
fluid, independent of the pose) or, above a wall, the mobility at the pose's height and tilt;
and ``(v_flow, omega_flow)`` the force- and torque-free response to an ambient flow (the local
flow velocity, the ambient rotation and the shape's strain couplings; :mod:`symswim.fluid`).

In unbounded fluid without flow the terms reduce to the constant matrices of
:mod:`symswim.dynamics`: ``omega = P B_b + K g_b``, ``v = C B_b + H g_b`` with
``P = M22 [m]x``, ``C = M12 [m]x`` and ``(K, H)`` of :func:`symswim.loads.gravity_matrices`;
that fast path is what :class:`Environment` evaluates then (same numbers to round-off as the
rotating-frame model, tests/test_navigation.py).

The two extension points
------------------------
A **wall** is any object with

* ``mobility(x, R) -> ndarray (6, 6)``: the body-frame mobility at that pose (``[[M11, M12],
  [M21, M22]]``, force first);
* ``wrench(x, R) -> (f_b, tau_b)``: the wall's repulsion on the body, in body components;
* ``check_pose(x, R)``: raise :class:`~symswim.errors.InputError` when the body would cut the
  wall (used on the start state).

A **flow** is any object with

* ``body_rates(x, R, t) -> (v_b, omega_b)``: the force- and torque-free velocity of the
  reference point and the angular velocity the flow gives the body at that pose and time, in
  body components (it knows the swimmer's strain couplings, if it needs them);
* ``needs_position``: ``True`` when the response depends on ``x`` (every flow but a uniform one);
* ``lab_velocity(x)``: the flow's velocity at the lab point ``x``, for a numpy vector or a CasADi
  column (the planner's reduced model adds it to the swimmer's own velocity);
* optionally ``bind(swimmer)``: the flow acting on that swimmer (reading its strain couplings,
  checking its size against a channel); :class:`Environment` calls it, so a flow of
  :mod:`symswim.fluid.flows` can be given unbound (``flow=parse_flow("shear:0.01")``).

Both are added by :class:`Environment`; a wall and a flow together use the wall's mobility for
the wrench and the flow's **free-space** response: the flow's couplings near the wall are
approximated by those of unbounded fluid. A flow over a floor must vanish on it (no slip): the
flow's ``check_wall(wall)``, when it has one, refuses any other (only the floor's shear
:func:`symswim.fluid.flows.floor_shear` is exact). What the approximation costs is measured by
:func:`symswim.fluid.flows.floor_shear_response` (the blob model with and without the floor):
for a sphere the free-space response overestimates the translation ``U / (gamma h)`` and the
rotation ``Omega / gamma`` by 9 % at a gap of half a radius (``h/a = 1.5``), 3.7 % at
``h/a = 2`` and 0.25 % at ``h/a = 5``; for swimmer A's helix on its side by 4.5 % and 8 % with
its centroid 2 l above the floor, 1.4 % and 2.5 % at 3 l (``docs/flows.md``,
``results/flows/floor_shear.md``).

Cost
----
:meth:`Environment.lab_rhs` is the lab-frame right-hand side ``dy/dt`` of ``y = (x, p)`` that
every integrator of :mod:`symswim.navigation` calls thousands of times per plan. The field,
gravity and the kinematics are evaluated on Python floats (small numpy products cost a
microsecond or two each, more than the arithmetic); a flow and a wall add their own numpy
terms. Measured in ``bench/bench_environment.py`` (``results/flows/bench_environment.md``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import InputError
from .linalg import hat
from .loads import Loads, gravity_matrices
from .swimmer import Swimmer

__all__ = ["BodyRates", "Environment", "mat_t_vec", "mat_vec"]


class BodyRates(NamedTuple):
    """Angular velocity ``omega`` and velocity ``v`` of the reference point, body frame."""

    omega: np.ndarray
    v: np.ndarray


class Environment:
    """The surroundings of one swimmer: its loads, an ambient flow and a wall.

    Parameters
    ----------
    swimmer : Swimmer
    loads : symswim.loads.Loads, optional
        Gravity and buoyancy (default none).
    flow : object, optional
        An ambient flow (see the module docstring for what it provides).
    wall : object, optional
        A wall (see the module docstring).

    Examples
    --------
    Unbounded fluid at rest: ``omega = P B_b``, ``v = C B_b``.

    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> env = Environment(sw)
    >>> r = env.body_rates(np.eye(3), np.array([0.0, 0.0, 1.0]))
    >>> bool(np.allclose(r.omega, sw.P[:, 2])), env.free
    (True, True)
    """

    def __init__(self, swimmer: Swimmer, *, loads: Loads | None = None, flow=None, wall=None):
        if not isinstance(swimmer, Swimmer):
            raise InputError(f"expected a Swimmer, got {type(swimmer).__name__}")
        if loads is not None and not isinstance(loads, Loads):
            raise InputError(f"loads must be a symswim.loads.Loads, got {type(loads).__name__}")
        self.swimmer = swimmer
        self.loads = loads if loads is not None and loads.active else None
        self.flow = self._bind_flow(flow, swimmer)
        self.wall = wall
        if wall is not None and hasattr(self.flow, "check_wall"):
            self.flow.check_wall(wall)        # a flow over a floor must vanish on it
        self._x_needed = self.wall is not None or bool(getattr(self.flow, "needs_position",
                                                               False))
        # a steady flow of symswim.fluid.flows has its response on floats too
        self._flow_floats = getattr(self.flow, "body_rates_floats", None)
        self._needs_matrix = wall is not None or (flow is not None and self._flow_floats is None)
        m = np.asarray(swimmer.magnetisation, dtype=float)
        self.P = np.array(swimmer.P, dtype=float)
        self.C = np.array(swimmer.M12 @ hat(m), dtype=float)
        self._hat_m = hat(m)
        if self.loads is None:
            self.K = self.H = None
            self.up = np.zeros(3)
            self._cf, self._hat_a = 0.0, np.zeros((3, 3))
        else:
            self.K, self.H = gravity_matrices(swimmer, self.loads)
            self.up = np.asarray(self.loads.up, dtype=float)
            self._cf = float(self.loads.force_coefficient)
            self._hat_a = hat(self.loads.gamma * np.asarray(self.loads.arm, dtype=float))
        # the matrices as rows of floats, for the right-hand side's inner loop
        self._rows = tuple(tuple(M.ravel().tolist()) for M in (self.P, self.C))
        self._gravity_rows = None if self.loads is None else (
            tuple(np.asarray(self.K, float).ravel().tolist()),
            tuple(np.asarray(self.H, float).ravel().tolist()), tuple(self.up.tolist()))

    @staticmethod
    def _bind_flow(flow, swimmer):
        """The flow bound to the swimmer (``flow.bind``, when it has one), checked."""
        if flow is None:
            return None
        if hasattr(flow, "bind"):
            flow = flow.bind(swimmer)
        if not callable(getattr(flow, "body_rates", None)):
            raise InputError(f"a flow needs body_rates(x, R, t), got {type(flow).__name__}")
        return flow

    @property
    def free(self) -> bool:
        """No flow and no wall: the constant-matrix model of :mod:`symswim.dynamics`."""
        return self.flow is None and self.wall is None

    @property
    def needs_position(self) -> bool:
        """The body rates depend on the position (a wall, or a non-uniform flow)."""
        return self._x_needed

    def body_rates(self, R: np.ndarray, B_lab: np.ndarray, *, x: np.ndarray | None = None,
                   t: float = 0.0) -> BodyRates:
        """``(omega, v)`` in the body frame at the pose ``(x, R)``, time ``t``, for the lab
        field ``B_lab`` (units of its magnitude).

        Parameters
        ----------
        R : ndarray (3, 3)
            Body-to-lab rotation.
        B_lab : ndarray (3,)
        x : ndarray (3,), optional
            Lab position (needed with a wall or a non-uniform flow).
        t : float

        Returns
        -------
        BodyRates
        """
        if x is None and self._x_needed:
            self._position(x)                                   # the error: x is needed
        R = np.asarray(R, dtype=float)
        omega, v = self._rates(tuple(R.ravel().tolist()), R,
                               tuple(np.asarray(B_lab, dtype=float).tolist()), x, t)
        return BodyRates(np.array(omega), np.array(v))

    def lab_rhs(self, t: float, y, B_lab) -> np.ndarray:
        """``dy/dt`` of the lab-frame model for ``y = (x[3], p[4])`` (``p`` the body-to-lab
        quaternion, any norm: ``R = Q(p)``) in the lab field ``B_lab`` at time ``t``:
        ``dx/dt = R v``, ``dp/dt = 1/2 p * (omega, 0)`` with :meth:`body_rates`.

        Parameters
        ----------
        t : float
        y : sequence of 7 floats
        B_lab : sequence of 3 floats

        Returns
        -------
        ndarray (7,)

        Examples
        --------
        >>> from symswim import load_swimmer
        >>> env = Environment(load_swimmer("A"))
        >>> env.lab_rhs(0.0, [0, 0, 0, 0, 0, 0, 1.0], [1.0, 0, 0]).round(6).tolist()
        [-0.000558, 2e-06, 0.000621, -0.00141, 0.00029, 0.011815, -0.0]
        """
        x1, x2, x3, p1, p2, p3, p4 = y
        Rf = _rotation(p1, p2, p3, p4)
        R = np.array(Rf).reshape(3, 3) if self._needs_matrix else None
        (w1, w2, w3), v = self._rates(Rf, R, B_lab, (x1, x2, x3), t)
        dx = mat_vec(Rf, v)
        return np.array([dx[0], dx[1], dx[2],
                         0.5 * (p4 * w1 + p2 * w3 - p3 * w2),
                         0.5 * (p4 * w2 + p3 * w1 - p1 * w3),
                         0.5 * (p4 * w3 + p1 * w2 - p2 * w1),
                         -0.5 * (p1 * w1 + p2 * w2 + p3 * w3)])

    def _rates(self, Rf, R, B, x, t):
        """``(omega, v)`` as float triples (:meth:`body_rates`): ``Rf`` the rotation's nine
        entries (rows first), ``R`` the same as an array when a flow or a wall needs one."""
        Bb = mat_t_vec(Rf, B)
        if self.wall is None:
            P, C = self._rows
            omega, v = mat_vec(P, Bb), mat_vec(C, Bb)
            if self._gravity_rows is not None:
                K, H, up = self._gravity_rows
                g = mat_t_vec(Rf, up)
                omega, v = _add(omega, mat_vec(K, g)), _add(v, mat_vec(H, g))
        else:
            omega, v = (tuple(c.tolist()) for c in self._wall_rates(R, np.array(Bb),
                                                                    self._position(x)))
        if self._flow_floats is not None:
            vf, wf = self._flow_floats(x, Rf, t)
            omega, v = _add(omega, wf), _add(v, vf)
        elif self.flow is not None:
            vf, wf = self.flow.body_rates(self._position(x) if self._x_needed else x, R, t)
            omega, v = _add(omega, wf), _add(v, vf)
        return omega, v

    def wrench(self, R: np.ndarray, Bb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The field's and gravity's wrench ``(f_b, tau_b)`` in body components."""
        tau = self._hat_m @ Bb
        if self.loads is None:
            return np.zeros(3), tau
        g = R.T @ self.up
        return self._cf * g, tau + self._hat_a @ g

    def _wall_rates(self, R, Bb, x):
        f, tau = self.wrench(R, Bb)
        fw, tw = self.wall.wrench(x, R)
        M = np.asarray(self.wall.mobility(x, R), dtype=float)
        vel = M @ np.concatenate([f + fw, tau + tw])
        return vel[3:], vel[:3]

    @staticmethod
    def _position(x):
        if x is None:
            raise InputError("this environment (a wall or a non-uniform flow) needs the "
                             "position x")
        return np.asarray(x, dtype=float)


# -- 3-vectors and 3x3 matrices (nine entries, rows first) as Python floats ----------------------
def _rotation(p1, p2, p3, p4):
    """The nine entries of ``Q(p)`` (eq. paramQ, any norm: divided by ``|p|^2``)."""
    s11, s22, s33, s44 = p1 * p1, p2 * p2, p3 * p3, p4 * p4
    n = s11 + s22 + s33 + s44
    a, b, c = p1 * p2 / n, p1 * p3 / n, p1 * p4 / n
    d, e, f = p2 * p3 / n, p2 * p4 / n, p3 * p4 / n
    return ((s11 - s22 - s33 + s44) / n, 2 * (a - f), 2 * (b + e),
            2 * (a + f), (-s11 + s22 - s33 + s44) / n, 2 * (d - c),
            2 * (b - e), 2 * (d + c), (-s11 - s22 + s33 + s44) / n)


def mat_vec(M, v) -> tuple[float, float, float]:
    """``M v`` for a 3x3 matrix given as its nine entries (rows first) and a 3-vector, on
    Python floats (the right-hand side's inner loop: no arrays).

    Examples
    --------
    >>> mat_vec((1, 2, 3, 4, 5, 6, 7, 8, 9), (1, 0, -1))
    (-2, -2, -2)
    """
    a, b, c = v
    return (M[0] * a + M[1] * b + M[2] * c, M[3] * a + M[4] * b + M[5] * c,
            M[6] * a + M[7] * b + M[8] * c)


def mat_t_vec(M, v) -> tuple[float, float, float]:
    """``M^T v`` (see :func:`mat_vec`).

    Examples
    --------
    >>> mat_t_vec((1, 2, 3, 4, 5, 6, 7, 8, 9), (1, 0, -1))
    (-6, -6, -6)
    """
    a, b, c = v
    return (M[0] * a + M[3] * b + M[6] * c, M[1] * a + M[4] * b + M[7] * c,
            M[2] * a + M[5] * b + M[8] * c)


def _add(u, v):
    """``u + v`` (``v`` floats or an array)."""
    return (u[0] + float(v[0]), u[1] + float(v[1]), u[2] + float(v[2]))
