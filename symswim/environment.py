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
the wrench and the flow's free-space response (the flow's couplings near a wall are not modelled;
the flow object may refuse a wall).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import InputError
from .linalg import hat
from .loads import Loads, gravity_matrices
from .swimmer import Swimmer

__all__ = ["BodyRates", "Environment"]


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
        return self.wall is not None or bool(getattr(self.flow, "needs_position", False))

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
        Bb = R.T @ B_lab
        if self.wall is None:
            omega, v = self.P @ Bb, self.C @ Bb
            if self.loads is not None:
                g = R.T @ self.up
                omega, v = omega + self.K @ g, v + self.H @ g
        else:
            omega, v = self._wall_rates(R, Bb, self._position(x))
        if self.flow is not None:
            vf, wf = self.flow.body_rates(self._position(x) if self.needs_position else x, R, t)
            omega, v = omega + wf, v + vf
        return BodyRates(omega, v)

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
