"""Reduced dynamics of a magnetic swimmer: the quaternion ODE, batched integration, the
lab-frame path, classification of end states and basins of attraction.

Model (paper sections 2.7 and 4.2, checked here rather than copied)
-------------------------------------------------------------------
``Q`` maps magnetic-frame components to body components (``Q = R^T R3(phi_B)``, ``R`` the
body-to-lab rotation, ``phi_B`` the angle of the field about ``e_z``, ``dphi_B/dt = Ma``). Then

* ``dQ/dt = [u]x Q`` with ``u = Ma e3 - P B``, ``e3 = Q e_z``, ``B = Q b(psi)``,
  ``b = (sin psi, 0, cos psi)``, ``P = M22 [m]x`` (paper eq. ode Q closed);
* with ``Q = Q(q)`` of eq. (paramQ), ``q = (q1, q2, q3, q4)``, ``q4`` scalar, this is
  ``dq/dt = 1/2 F(q)^T u - 1/2 (|q|^2 - 1) q`` (eq. ode quat corrected). ``1/2 F^T u`` is the
  quaternion product ``1/2 (u, 0) * q``; since ``F q = 0`` it leaves ``|q|`` unchanged and the
  last term makes ``|q| = 1`` attracting with rate 1;
* the lab velocity is ``dx/dt = R v = R3(phi_B) Q^T v``, ``v = M12 [m]x B`` (the paper's
  eq. (ode x) prints ``R3 Q`` instead of ``R3 Q^T``: with ``Q`` it is not the helix of
  section 3.6, see the tests).

Gravity and buoyancy (:class:`symswim.loads.Loads`, ``docs/gravity.md``) enter as terms of the
same right-hand side: with the upward unit vector ``g_hat = Q R3(-phi_B) up`` in body components
(``up = -gravity`` in the lab frame), ``omega = P B + K g_hat`` and ``v = M12 [m]x B + H g_hat``
(``K``, ``H`` from :func:`symswim.loads.gravity_matrices`). For gravity along ``e_z``,
``g_hat = +-e3`` and the orientation ODE is autonomous as before; otherwise it depends on the
field angle ``phi_B``, which is then always integrated.

``Ma`` and ``cos psi`` may vary in time (the field then turns at the instantaneous rate
``Ma(t)``; ``phi_B = int Ma dt`` is integrated as an extra state), either as callables or as a
:class:`PiecewiseConstant` control held at its last value.

Integration
-----------
A vectorised Dormand–Prince 5(4) method with the error control of ``scipy``'s ``RK45``
(RMS norm of the error scaled by ``atol + rtol max(|y|, |y_new|)``, safety 0.9, step factor
in ``[0.2, 10]``) runs the whole batch at once, each trajectory with its own step size;
finished trajectories leave the working set. ``bench/bench_dynamics.py`` compares it with
``scipy.integrate.solve_ivp`` one trajectory at a time and with a CasADi integrator.

Classification
--------------
Orientations are compared sign-free: ``d(q, q') = min(|q - q'|, |q + q'|)`` for unit
quaternions (``d ~ rotation angle / 2`` for small angles). A trajectory has *converged* to
stable equilibrium ``k`` when both its final orientation and its orientation a window
``window`` earlier are within ``tol`` of equilibrium ``k`` (and of no other); otherwise it is
*unconverged* (label ``-1``): still travelling, near an unstable equilibrium (a slow passage
along a heteroclinic connection), or on a periodic orbit. Equilibria are indexed as in
``symswim.solve(swimmer, Ma, cos_psi).stable`` at the final parameters.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from .cache import ObjectCache
from .equilibria import Parameters, solve, validate_parameters
from .errors import InputError
from .kinematics import (
    hat,
    normalise_quaternion,
    quat_rate,
    quat_rate_matrix,
    quat_to_rot,
    quaternion_distance,
)
from .loads import LoadedSet, Loads, gravity_matrices, solve_loaded
from .progress import check, part
from .swimmer import Swimmer

__all__ = ["Dynamics", "quaternion_rhs", "lab_velocity", "PiecewiseConstant", "BatchResult",
           "integrate", "Simulation", "simulate", "random_quaternions", "quaternion_distance",
           "Classification", "classify", "BasinResult", "basins", "Interval", "wilson_interval",
           "rate_interval", "DEFAULT_RTOL", "DEFAULT_ATOL", "DEFAULT_TOL"]

#: Default relative and absolute tolerances of the integrator.
DEFAULT_RTOL = 1e-6
DEFAULT_ATOL = 1e-9
#: Default classification tolerance on the sign-free quaternion distance.
DEFAULT_TOL = 1e-2

# Dormand–Prince 5(4) tableau (as in scipy.integrate.RK45).
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
]
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0


# ---------------------------------------------------------------------------------------------
# The model
# ---------------------------------------------------------------------------------------------

class Dynamics:
    """The reduced dynamics of one swimmer, frozen into CasADi Functions and numpy kernels.

    Parameters
    ----------
    swimmer : Swimmer
    loads : symswim.loads.Loads, optional
        Gravity and buoyancy (default none: the neutrally buoyant model of the paper).

    Attributes
    ----------
    swimmer : Swimmer
    loads : Loads or None
        ``None`` when no load acts (``gamma = 0`` or no force and no torque arm).
    needs_phase : bool
        The orientation ODE depends on the field angle (gravity not along ``e_z``).
    norm_gain : float
        Gain ``k`` of the norm-restoring term ``-k/2 (|q|^2 - 1) q`` of the CasADi functions
        (``k = 1`` in the paper's eq. ode quat corrected). The orientation ``Q(q(t))`` does not
        depend on ``k`` (``q = |q| p`` gives ``p' = 1/2 F(p)^T u`` for every ``k``); ``k`` only
        sets the rate ``k`` at which ``|q| -> 1`` (the extra Jacobian eigenvalue ``-k``).
    sigma1 : float
        Largest singular value of ``P``.
    rhs : casadi.Function or None
        ``(q[4], Ma, cos_psi) -> dq``: the quaternion ODE with the norm-restoring term
        (``None`` when :attr:`needs_phase`; use :attr:`rhs_phase`).
    rhs_phase : casadi.Function
        ``(q[4], Ma, cos_psi, phase) -> dq``, valid with every load.
    lab_velocity : casadi.Function
        ``(q[4], cos_psi, phase) -> dx``: lab-frame velocity ``R3(phase) Q(q)^T v`` (units
        ``m B/(eta l^2)``); ``phase`` is the field angle about ``e_z`` (``Ma t`` for constant
        ``Ma``).
    full_rhs : casadi.Function
        ``(y[8], Ma, cos_psi) -> dy`` for ``y = (q, x, phase)``, ``dphase/dt = Ma``.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> d = Dynamics(load_swimmer("A"))
    >>> round(d.sigma1, 4), d.needs_phase, d.loads is None
    (0.0333, False, True)
    """

    def __init__(self, swimmer: Swimmer, *, norm_gain: float = 1.0, loads=None):
        if not isinstance(swimmer, Swimmer):
            raise InputError(f"expected a Swimmer, got {type(swimmer).__name__}")
        norm_gain = float(norm_gain)
        if not (math.isfinite(norm_gain) and norm_gain >= 0):
            raise InputError(f"norm_gain must be finite and >= 0, got {norm_gain}")
        self.swimmer = swimmer
        self.norm_gain = norm_gain
        self._P = np.array(swimmer.P, dtype=float)
        self._C = np.array(swimmer.M12 @ hat(swimmer.magnetisation), dtype=float)
        #: largest singular value of P: the rates of the orientation dynamics are <= Ma + sigma1
        self.sigma1 = float(np.linalg.norm(self._P, 2))
        self.loads, self._K, self._H, self._up, self.needs_phase = _load_terms(swimmer, loads)

        q = ca.SX.sym("q", 4)
        Ma, cp, phase = ca.SX.sym("Ma"), ca.SX.sym("cos_psi"), ca.SX.sym("phase")
        sp = ca.sqrt(ca.fmax(1 - cp**2, 0))
        Q = quat_to_rot(q)
        e3 = Q[:, 2]
        B = Q @ ca.vertcat(sp, 0, cp)
        u = Ma * e3 - ca.DM(self._P) @ B
        R3 = ca.vertcat(ca.horzcat(ca.cos(phase), -ca.sin(phase), 0),
                        ca.horzcat(ca.sin(phase), ca.cos(phase), 0),
                        ca.horzcat(0, 0, 1))
        g_hat = None
        if self.loads is not None:
            g_hat = Q @ R3.T @ ca.DM(self._up)   # upward unit vector, body frame
            u = u - ca.DM(self._K) @ g_hat
        dq = 0.5 * quat_rate_matrix(q).T @ u - 0.5 * norm_gain * (ca.dot(q, q) - 1) * q
        self.rhs_phase = ca.Function("quaternion_rhs_phase", [q, Ma, cp, phase], [dq],
                                     ["q", "Ma", "cos_psi", "phase"], ["dq"])
        if self.needs_phase:
            self.rhs = None
        else:
            dq0 = ca.substitute(dq, phase, 0)
            self.rhs = ca.Function("quaternion_rhs", [q, Ma, cp], [dq0],
                                   ["q", "Ma", "cos_psi"], ["dq"])
        v = ca.DM(self._C) @ B
        if g_hat is not None:
            v = v + ca.DM(self._H) @ g_hat
        dx = R3 @ Q.T @ v
        self.lab_velocity = ca.Function("lab_velocity", [q, cp, phase], [dx],
                                        ["q", "cos_psi", "phase"], ["dx"])
        y = ca.SX.sym("y", 8)
        dy = ca.vertcat(self.rhs_phase(y[:4], Ma, cp, y[7]), self.lab_velocity(y[:4], cp, y[7]),
                        Ma)
        self.full_rhs = ca.Function("rhs", [y, Ma, cp], [dy], ["y", "Ma", "cos_psi"], ["dy"])

    # -- numpy kernels (vectorised over the last axis) ----------------------------------------

    def rhs_numpy(self, q, Ma, cos_psi, *, norm_gain=None, phase=None):
        """``dq/dt`` for ``q`` of shape ``(4, N)`` and ``Ma``, ``cos_psi`` scalars or ``(N,)``
        (``norm_gain`` default :attr:`norm_gain`; ``phase``, the field angle, is needed when
        :attr:`needs_phase`)."""
        k = self.norm_gain if norm_gain is None else float(norm_gain)
        if self.needs_phase and phase is None:
            raise InputError("gravity not along e_z: rhs_numpy needs the field angle phase")
        return self._rhs(np.asarray(q, dtype=float), Ma, cos_psi, position=False, phase=phase,
                         gain=k)[0]

    def lab_velocity_numpy(self, q, cos_psi, phase):
        """Lab velocity ``(3, N)`` for ``q`` ``(4, N)``; see :attr:`lab_velocity`."""
        q = np.asarray(q, dtype=float)
        return self._rhs(q, 0.0, cos_psi, position=True, phase=phase, gain=0.0)[1]

    def _rhs(self, q, Ma, cp, *, position, phase=None, gain):
        """``(dq/dt, dx/dt or None)`` for ``q`` of shape ``(4, ...)`` (the numpy twin of
        :attr:`rhs_phase` and :attr:`lab_velocity`)."""
        n2 = np.add.reduce(q * q, axis=0)                # np.sum without its Python wrapper
        # n2 Q(q), (3, 3, ...), column j is S[:, j]; divided by n2 where used (q is near unit
        # here: no overflow-safe scaling needed)
        S = quat_to_rot(q, axis=0, unit=True)
        sp = np.sqrt(np.maximum(1.0 - cp * cp, 0.0))
        B = (sp * S[:, 0] + cp * S[:, 2]) / n2            # the field, body frame
        u = Ma * S[:, 2] / n2 - _apply(self._P, B)        # body angular velocity
        g = self._up_body(S, phase, n2)
        if g is not None:
            u = u - _apply(self._K, g)
        r = 0.5 * gain * (n2 - 1.0)
        dq = 0.5 * _rate(q, u) - r * q
        if not position:
            return dq, None
        v = _apply(self._C, B)
        if g is not None:
            v = v + _apply(self._H, g)
        w = np.einsum("ij...,i...->j...", S, v) / n2      # Q^T v: magnetic-frame components
        cph, sph = np.cos(phase), np.sin(phase)
        return dq, np.stack([cph * w[0] - sph * w[1], sph * w[0] + cph * w[1], w[2]])

    def _rhs_rows(self, q, Ma, cp, gain):
        """``dq/dt`` without loads (:func:`_rate_rows`) for one quaternion (4,), on Python
        floats, or for a batch (4, N), on its rows."""
        if q.ndim == 1:
            return _rate_rows(self._P, q.tolist(), float(Ma), float(cp), gain)
        return _rate_rows(self._P, q, Ma, cp, gain)

    def _up_body(self, S, phase, n2):
        """Body components of the upward unit vector, ``Q R3(-phase) up`` with ``Q = S / n2``
        (``None`` without loads)."""
        if self.loads is None:
            return None
        up = self._up
        if not self.needs_phase:                          # up = +-e_z: g_hat = +-e3
            return up[2] * S[:, 2] / n2
        cph, sph = np.cos(phase), np.sin(phase)
        return (S[:, 0] * (cph * up[0] + sph * up[1]) + S[:, 1] * (-sph * up[0] + cph * up[1])
                + S[:, 2] * up[2]) / n2

    def _state_rhs(self, y, Ma, cp, position, gain):
        """RHS of the integrator's state: ``q`` (4 rows), then ``x`` and ``phase`` if
        ``position``."""
        if not position and self.needs_phase:
            raise InputError("with gravity not along e_z the field angle must be integrated "
                             "(position=True)")
        if not position:
            if self.loads is None:
                return self._rhs_rows(y, Ma, cp, gain)
            return self._rhs(y, Ma, cp, position=False, gain=gain)[0]
        dq, dx = self._rhs(y[:4], Ma, cp, position=True, phase=y[7], gain=gain)
        out = np.empty_like(y)
        out[:4] = dq
        out[4:7] = dx
        out[7] = Ma
        return out


def _rate_rows(P, q, Ma, cp, gain):
    """``dq/dt`` of :meth:`Dynamics._rhs` without loads, written out entry by entry: the same
    operations in the same order, hence the same numbers to the bit (a test). ``q`` is one
    quaternion as four Python floats (then ``Ma``, ``cp`` are floats: 5.5 us a call against
    the array expression's 53 us on a 4-vector), or the four rows of a batch (4, N) (76
    against 227 us on the basins' 400 trajectories: no 3 x 3 x N rotation is formed). How the
    transition baselines and designs verify their controls one trajectory at a time, and how
    basins integrate their batches."""
    q1, q2, q3, q4 = q[0], q[1], q[2], q[3]
    s11, s22, s33, s44 = q1 * q1, q2 * q2, q3 * q3, q4 * q4
    n2 = s11 + s22 + s33 + s44
    sp = (math.sqrt(max(1.0 - cp * cp, 0.0)) if isinstance(cp, float)
          else np.sqrt(np.maximum(1.0 - cp * cp, 0.0)))
    # columns 0 and 2 of n2 Q(q) (kinematics.quat_to_rot): the body components of e1 and e3
    a1, a2, a3 = s11 - s22 - s33 + s44, 2 * (q1 * q2 + q3 * q4), 2 * (q1 * q3 - q2 * q4)
    c1, c2, c3 = 2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4), -s11 - s22 + s33 + s44
    B = np.array([(sp * a1 + cp * c1) / n2, (sp * a2 + cp * c2) / n2, (sp * a3 + cp * c3) / n2])
    # P B by numpy's matmul, as the array expression: the same sums to the bit (written out
    # they differ at round-off, enough to move an Ipopt run of 500 iterations elsewhere)
    PB = P @ B
    u1, u2, u3 = Ma * c1 / n2 - PB[0], Ma * c2 / n2 - PB[1], Ma * c3 / n2 - PB[2]
    if not isinstance(u1, np.ndarray):
        u1, u2, u3 = float(u1), float(u2), float(u3)
    r = 0.5 * gain * (n2 - 1.0)
    # F(q)^T u / 2 (kinematics.quat_rate_matrix's rows) minus the norm correction; a (4, N)
    # stack of rows for a batch
    return np.array([0.5 * (q4 * u1 + q3 * u2 - q2 * u3) - r * q1,
                     0.5 * (-q3 * u1 + q4 * u2 + q1 * u3) - r * q2,
                     0.5 * (q2 * u1 - q1 * u2 + q4 * u3) - r * q3,
                     0.5 * (-q1 * u1 - q2 * u2 - q3 * u3) - r * q4])


def _rate(q, u):
    """``F(q)^T u`` (:func:`symswim.kinematics.quat_rate`) for ``q`` (4, ...), ``u`` (3, ...);
    for one quaternion (4,) from the matrix ``F(q)``: the same products summed in the same
    order, at a third of the cost on a vector."""
    if q.ndim > 1:
        return quat_rate(q, u, axis=0)
    F = quat_rate_matrix(q, axis=0)
    return F[0] * u[0] + F[1] * u[1] + F[2] * u[2]


def _apply(M, x):
    """``M x`` for a 3x3 ``M`` and vectors ``x`` of shape ``(3, ...)``."""
    return M @ x if np.ndim(x) <= 2 else np.einsum("ij,j...->i...", M, x)


def _load_terms(swimmer, loads):
    """``(loads or None, K, H, up, needs_phase)`` for :class:`Dynamics`."""
    if loads is None:
        return None, None, None, None, False
    if not isinstance(loads, Loads):
        raise InputError(f"loads must be a symswim.loads.Loads, got {type(loads).__name__}")
    if not loads.active:
        return None, None, None, None, False
    K, H = gravity_matrices(swimmer, loads)
    return loads, K, H, np.asarray(loads.up, dtype=float), not loads.vertical


def _loads_key(loads):
    if loads is None or not loads.active:
        return None
    return (loads.gamma, loads.eps_b, loads.com_offset, loads.cov_offset, loads.gravity)


#: Dynamics per swimmer and loads (the CasADi functions take about 0.1 s to build).
_DYN_CACHE = ObjectCache(max_objects=32)


def _as_dynamics(sw, loads=None) -> Dynamics:
    if isinstance(sw, Dynamics):
        if loads is not None and _loads_key(loads) != _loads_key(sw.loads):
            raise InputError("pass the loads to Dynamics(...) or to this function, not both")
        return sw
    lkey = _loads_key(loads)
    return _DYN_CACHE.get(sw, lkey,
                          lambda: Dynamics(sw, loads=loads if lkey is not None else None))


def quaternion_rhs(swimmer) -> ca.Function:
    """CasADi Function ``(q[4], Ma, cos_psi) -> dq/dt`` of the reduced dynamics (eq. ode quat
    corrected, with ``Q = Q(q)`` of eq. paramQ). Accepts SX/MX symbols (collocation) and
    numbers; ``Ma``, ``cos_psi`` are inputs, so time-varying controls work.

    Examples
    --------
    >>> import numpy as np
    >>> from symswim import load_swimmer
    >>> f = quaternion_rhs(load_swimmer("A"))
    >>> np.asarray(f([0, 0, 0, 1], 0.015, 0.01)).ravel().round(6).tolist()
    [0.001507, -0.00021, -0.004329, -0.0]
    """
    return _as_dynamics(swimmer).rhs


def lab_velocity(swimmer) -> ca.Function:
    """CasADi Function ``(q[4], cos_psi, phase) -> dx/dt`` in the lab frame (see
    :class:`Dynamics`).

    Examples
    --------
    >>> import numpy as np
    >>> from symswim import load_swimmer
    >>> v = lab_velocity(load_swimmer("A"))
    >>> np.asarray(v([0, 0, 0, 1], 0.01, 0.0)).ravel().round(6).tolist()
    [-0.000553, 1e-06, 0.000622]
    """
    return _as_dynamics(swimmer).lab_velocity


# ---------------------------------------------------------------------------------------------
# Controls
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class PiecewiseConstant:
    """A piecewise-constant control ``(Ma, cos psi)`` on the time grid ``t``.

    ``t`` has ``K + 1`` increasing boundaries, ``Ma`` and ``cos_psi`` ``K`` values each;
    value ``k`` holds on ``[t[k], t[k+1])``. Before ``t[0]`` the first value holds, after
    ``t[K]`` the last one (the control is held at its end).

    Examples
    --------
    >>> u = PiecewiseConstant(t=[0, 10, 20], Ma=[0.01, 0.02], cos_psi=[0.0, 0.5])
    >>> Ma, cp = u([5.0, 15.0, 25.0])     # held at its last value after t = 20
    >>> Ma.tolist(), cp.tolist(), u.final
    ([0.01, 0.02, 0.02], [0.0, 0.5, 0.5], Parameters(Ma=0.02, cos_psi=0.5))
    """

    t: np.ndarray
    Ma: np.ndarray
    cos_psi: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float).reshape(-1)
        Ma = np.asarray(self.Ma, dtype=float).reshape(-1)
        cp = np.asarray(self.cos_psi, dtype=float).reshape(-1)
        if t.size < 2 or Ma.size != t.size - 1 or cp.size != t.size - 1:
            raise InputError("PiecewiseConstant needs K+1 boundaries and K values of Ma, cos psi")
        if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
            raise InputError("PiecewiseConstant boundaries must be finite and increasing")
        validate_parameters(Ma, cp)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "Ma", Ma)
        object.__setattr__(self, "cos_psi", cp)

    def __call__(self, t):
        """``(Ma, cos_psi)`` at times ``t`` (vectorised)."""
        k = np.clip(np.searchsorted(self.t, np.asarray(t, dtype=float), side="right") - 1,
                    0, self.Ma.size - 1)
        return self.Ma[k], self.cos_psi[k]

    @property
    def final(self) -> Parameters:
        """The value held at the end, ``(Ma, cos_psi)`` by name (floats)."""
        return Parameters(float(self.Ma[-1]), float(self.cos_psi[-1]))


class _Control:
    """Internal view of (Ma, cos psi): constants, a piecewise-constant control, or callables.

    ``segments(t0, t1)`` yields ``(a, b, params)`` where ``params`` is ``(Ma, cp)`` (constant
    on ``[a, b]``) or a callable ``t -> (Ma, cp)``."""

    def __init__(self, Ma, cos_psi):
        self.pwc = None
        self.fn = None
        if isinstance(Ma, PiecewiseConstant):
            if cos_psi is not None:
                raise InputError("pass cos_psi=None with a PiecewiseConstant control")
            self.pwc = Ma
        elif callable(Ma) or callable(cos_psi):
            fMa = Ma if callable(Ma) else (lambda t, v=float(Ma): np.full(np.shape(t), v))
            fcp = cos_psi if callable(cos_psi) else (
                lambda t, v=float(cos_psi): np.full(np.shape(t), v))

            def fn(t):
                a = np.asarray(fMa(t), dtype=float)
                c = np.asarray(fcp(t), dtype=float)
                validate_parameters(a, c)
                return a, c

            self.fn = fn
        else:
            if cos_psi is None:
                raise InputError("cos_psi is required")
            validate_parameters(Ma, cos_psi)
            self.const = (np.asarray(Ma, dtype=float), np.asarray(cos_psi, dtype=float))

    def breakpoints(self, t0, t1):
        if self.pwc is None:
            return []
        return [float(b) for b in self.pwc.t if t0 < b < t1]

    def params_on(self, a, b):
        if self.pwc is not None:
            Ma, cp = self.pwc(0.5 * (a + b))
            return float(Ma), float(cp)
        if self.fn is not None:
            return self.fn
        return self.const

    def final(self, t_end):
        if self.pwc is not None:
            Ma, cp = self.pwc(t_end)
            return float(Ma), float(cp)
        if self.fn is not None:
            Ma, cp = self.fn(np.array([t_end]))
            return float(Ma[0]), float(cp[0])
        Ma, cp = self.const
        if Ma.ndim or cp.ndim:
            return None
        return float(Ma), float(cp)


# ---------------------------------------------------------------------------------------------
# Batched Dormand–Prince integration
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class BatchResult:
    """Trajectories of a batch of initial orientations.

    Attributes
    ----------
    success : ndarray (N,) bool
        Each trajectory reached ``t_end`` (else it stopped at the step limit or a step-size
        underflow; its last state is kept).
    message : str
    t : ndarray (T,)
        Output times (``t_eval``, always ending with ``t_end``).
    q : ndarray (N, T, 4)
        Quaternions at ``t`` (not renormalised; ``|q| -> 1`` by the norm-restoring term).
    x : ndarray (N, T, 3) or None
        Lab-frame positions (units ``l``), if ``position``.
    phase : ndarray (N, T) or None
        Field angle about ``e_z`` (``int Ma dt``), if ``position``.
    q_final, x_final : ndarray (N, 4), (N, 3) or None
        States at ``t_end``; ``q_final`` normalised with ``q4 >= 0``.
    stats : dict
        ``nfev``, ``nsteps``, ``nrejected`` (arrays (N,)), ``rtol``, ``atol``.
    t_end : float

    Examples
    --------
    Returned by :func:`integrate`:

    >>> from symswim import load_swimmer
    >>> r = integrate(load_swimmer("A"), [0, 0, 0, 1], Ma=0.015, cos_psi=0.01, t_end=10.0)
    >>> r.t.tolist(), r.q.shape, r.message
    ([10.0], (1, 1, 4), 'reached t_end')
    >>> d = r.as_dict()
    >>> d["success"], len(d["q_final"]), d["stats"]["rtol"] == r.stats["rtol"]
    ([True], 1, True)
    """

    success: np.ndarray
    message: str
    t: np.ndarray
    q: np.ndarray
    x: np.ndarray | None
    phase: np.ndarray | None
    q_final: np.ndarray
    x_final: np.ndarray | None
    stats: dict
    t_end: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: every field (arrays as nested lists, absent ones ``None``); ``success``
        is the per-trajectory list."""
        out: dict[str, Any] = {"success": np.asarray(self.success, bool).tolist(),
                               "message": self.message, "t_end": float(self.t_end)}
        for name in ("t", "q", "x", "phase", "q_final", "x_final"):
            v = getattr(self, name)
            out[name] = None if v is None else np.asarray(v, float).tolist()
        out["stats"] = {k: np.asarray(v).tolist() for k, v in self.stats.items()}
        return out


def _rms(a):
    """Root mean square over axis 0 (``np.mean`` written out: the same sum and division,
    without its Python wrapper)."""
    return np.sqrt(np.add.reduce(a * a, axis=0) / a.shape[0])


def _eval(fun, y, t, params):
    if callable(params):
        Ma, cp = params(t)
    else:
        Ma, cp = params
    return fun(y, Ma, cp)


def _take(params, idx):
    if callable(params):
        return params
    Ma, cp = params
    return (Ma[idx] if np.ndim(Ma) else Ma, cp[idx] if np.ndim(cp) else cp)


def _initial_step(fun, y, f, t, params, rtol, atol, t_span):
    """Hairer's starting step (as scipy's ``select_initial_step``), vectorised."""
    scale = atol + np.abs(y) * rtol
    d0, d1 = _rms(y / scale), _rms(f / scale)
    h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.maximum(d1, 1e-300))
    h0 = np.minimum(h0, t_span)
    f1 = _eval(fun, y + h0 * f, t + h0, params)
    d2 = _rms((f1 - f) / scale) / h0
    dm = np.maximum(d1, d2)
    h1 = np.where(dm <= 1e-15, np.maximum(1e-6, h0 * 1e-3),
                  (0.01 / np.maximum(dm, 1e-300)) ** (1 / 5))
    return np.minimum(np.minimum(100 * h0, h1), t_span)


def _dopri_step(fun, K, f, yw, tw, hs, t_new, pw, rtol, atol):
    """One Dormand–Prince step of size ``hs`` from ``(tw, yw)`` (``f`` the derivative there):
    the stages fill ``K`` (``K[6]`` is the derivative at the new point); returns the new
    state and the RMS norm of the scaled error estimate."""
    K[0] = f
    for s in range(1, 6):
        dy = _A[s][0] * K[0]
        for j in range(1, s):
            dy = dy + _A[s][j] * K[j]
        K[s] = _eval(fun, yw + hs * dy, tw + _C[s] * hs, pw)
    dy = _B[0] * K[0]
    for j in range(2, 6):
        dy = dy + _B[j] * K[j]
    y_new = yw + hs * dy
    K[6] = _eval(fun, y_new, t_new, pw)
    err = _E[0] * K[0]
    for j in range(2, 7):
        err = err + _E[j] * K[j]
    err = hs * err
    scale = atol + rtol * np.maximum(np.abs(yw), np.abs(y_new))
    return y_new, _rms(err / scale)


def _next_step(en, accept, hw, hs, clipped, rejected_last):
    """The next proposed step from the error norm ``en`` of the step ``hs`` (as scipy's
    RK45): grown after an accepted step (at most 1x right after a rejection), shrunk after a
    rejected one; a step clipped to the segment's end keeps the unclipped proposal ``hw``."""
    # en < 6e-6 gives the largest factor: en = 0 (no error) is raised to a tiny norm instead
    # of dividing by zero (NaN stays NaN)
    factor = np.minimum(_MAX_FACTOR, _SAFETY * np.maximum(en, 1e-300) ** -0.2)
    fa = np.where(rejected_last, np.minimum(1.0, factor), factor)
    h_acc = np.where(clipped & (fa >= _MAX_FACTOR), np.maximum(hw, hs * fa), hs * fa)
    h_rej = hs * np.maximum(_MIN_FACTOR, factor)
    return np.where(accept, h_acc, h_rej)


def _dopri_segment(fun, y, t0, t1, h, params, rtol, atol, max_steps, stats, alive,
                   progress_cb):
    """Advance every trajectory of ``y`` (shape ``(n, N)``) from ``t0`` to ``t1``.

    ``h`` (N,) holds the proposed step sizes (updated in place); ``alive`` (N,) is cleared for
    trajectories that fail. Returns the states at ``t1`` (failed ones: their last state).
    """
    N = y.shape[1]
    out = y.copy()
    idx = np.flatnonzero(alive)
    if idx.size == 0 or t1 <= t0:
        return out
    if idx.size == 1:
        cb = None if progress_cb is None else (lambda frac: progress_cb(frac / N))
        out[:, idx[0]] = _dopri_single(fun, y[:, idx[0]], t0, t1, h, idx[0], params, rtol, atol,
                                       max_steps, stats, alive, cb)
        return out
    yw = y[:, idx].copy()
    pw = _take(params, idx)
    tw = np.full(idx.size, float(t0))
    f = _eval(fun, yw, tw, pw)
    stats["nfev"][idx] += 1
    hw = h[idx].copy()
    fresh = ~np.isfinite(hw) | (hw <= 0)
    if np.any(fresh):
        hw[fresh] = _initial_step(fun, yw[:, fresh], f[:, fresh], tw[fresh], _take(pw, fresh),
                                  rtol, atol, t1 - t0)
        stats["nfev"][idx[fresh]] += 1
    rejected_last = np.zeros(idx.size, dtype=bool)
    nsteps = np.zeros(idx.size, dtype=np.int64)
    K = np.empty((7,) + yw.shape)
    span = t1 - t0
    while idx.size:
        remaining = t1 - tw
        hs = np.minimum(hw, remaining)
        clipped = hw >= remaining
        t_new = np.where(clipped, t1, tw + hs)
        y_new, en = _dopri_step(fun, K, f, yw, tw, hs, t_new, pw, rtol, atol)
        stats["nfev"][idx] += 6
        nsteps += 1
        accept = en < 1
        hw = _next_step(en, accept, hw, hs, clipped, rejected_last)
        rejected_last = ~accept
        yw = np.where(accept, y_new, yw)
        f = np.where(accept, K[6], f)
        t_prev = tw
        tw = np.where(accept, t_new, tw)
        stats["nsteps"][idx] += accept
        stats["nrejected"][idx] += ~accept
        bad = (~np.all(np.isfinite(yw), axis=0)) | (hw < 10 * np.finfo(float).eps
                                                      * np.maximum(np.abs(tw), 1.0))
        bad |= nsteps >= max_steps
        done = (accept & clipped) | bad
        if progress_cb is not None:
            progress_cb(float(np.sum(tw - t_prev)) / span / N)
        if np.any(done):
            out[:, idx[done]] = yw[:, done]
            h[idx[done]] = hw[done]
            if np.any(bad):
                alive[idx[bad & ~(accept & clipped)]] = False
            keep = ~done
            idx, yw, f, tw, hw = idx[keep], yw[:, keep], f[:, keep], tw[keep], hw[keep]
            rejected_last, nsteps = rejected_last[keep], nsteps[keep]
            pw = _take(pw, keep)
            K = np.empty((7,) + yw.shape)
    return out


def _dopri_single(fun, y, t0, t1, h, i, params, rtol, atol, max_steps, stats, alive,
                  progress_cb):
    """:func:`_dopri_segment` for its one live trajectory ``i``, on the 1-D state ``y`` (n,).

    The same steps (the same helpers, the same numbers to the bit) without the index
    bookkeeping of a batch: the right-hand side on a vector costs about an eighth of one on an
    ``(n, 1)`` column (``bench/bench_dynamics.py --single``), and one trajectory at a time is
    how the transition designs and baselines verify their controls. Returns the state at
    ``t1`` (its last state if it failed; ``h``, ``alive`` and ``stats`` updated at ``i``)."""
    pw = _single_params(params, i)
    tw = np.float64(t0)
    f = _eval(fun, y, tw, pw)
    nfev = 1
    hw = h[i]
    if not (np.isfinite(hw) and hw > 0):
        hw = _initial_step(fun, y, f, tw, pw, rtol, atol, t1 - t0)
        nfev += 1
    K = np.empty((7,) + y.shape)
    counts = [0, 0]                                   # accepted, rejected
    span, accept, rejected_last = t1 - t0, False, False
    while True:
        remaining = t1 - tw
        hs = np.minimum(hw, remaining)
        clipped = hw >= remaining
        t_new = t1 if clipped else tw + hs
        y_new, en = _dopri_step(fun, K, f, y, tw, hs, t_new, pw, rtol, atol)
        nfev += 6
        accept = en < 1
        hw = _next_step(en, accept, hw, hs, clipped, rejected_last)
        rejected_last = not accept
        t_prev = tw
        if accept:
            y, f, tw = y_new, K[6].copy(), t_new
        counts[0 if accept else 1] += 1
        bad = (not np.all(np.isfinite(y)) or hw < 10 * np.finfo(float).eps * max(abs(tw), 1.0)
               or sum(counts) >= max_steps)
        if progress_cb is not None:
            progress_cb(float(tw - t_prev) / span)
        if (accept and clipped) or bad:
            break
    h[i] = hw
    if bad and not (accept and clipped):
        alive[i] = False
    for key, n in (("nfev", nfev), ("nsteps", counts[0]), ("nrejected", counts[1])):
        stats[key][i] += n
    return y


def _single_params(params, i):
    """The control of trajectory ``i`` for :func:`_dopri_single`: scalars, or a callable of a
    scalar time (the user's callable still sees an array of times, here of one)."""
    if not callable(params):
        return _take(params, i)

    def at(t):
        return tuple(np.reshape(v, -1)[0] for v in params(np.reshape(t, 1)))

    return at


def integrate(swimmer, q0, *, Ma, cos_psi=None, t_end: float, t_eval=None, x0=None,
              position: bool = True, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
              max_steps: int = 1_000_000, norm_gain: float | None = None,
              progress=None, loads=None) -> BatchResult:
    """Integrate the quaternion ODE (and the lab position) for a batch of initial orientations.

    Parameters
    ----------
    swimmer : Swimmer or Dynamics
    q0 : array_like (N, 4) or (4,)
        Initial quaternions ``(q1, q2, q3, q4)`` (``q4`` scalar); normalised first.
    Ma, cos_psi : float, array (N,), callables ``t -> value`` (vectorised over an array of
        times), or ``Ma=PiecewiseConstant(...)`` with ``cos_psi=None``.
    t_end : float
        Final time (units ``t_c = eta l^3/(m B)``), > 0; integration starts at ``t = 0``.
    t_eval : array_like, optional
        Output times in ``[0, t_end]`` (``t_end`` is appended if missing); the integrator
        lands exactly on them (no interpolation).
    x0 : array_like (N, 3) or (3,), optional
        Initial lab positions (default 0). The field angle starts at 0 (``B`` in the
        ``(e_x, e_z)`` plane at ``t = 0``).
    position : bool
        Also integrate the lab position (three extra states and the field angle).
    rtol, atol : float
        Tolerances of the error control (scipy's RMS norm, per trajectory).
    max_steps : int
        Per trajectory and per output interval.
    norm_gain : float, optional
        Gain ``k`` of the norm-restoring term (see :class:`Dynamics`). Default ``sigma1``
        (the fastest rate of the orientation dynamics, ``<< 1`` for slow swimmers): with the
        paper's ``k = 1`` the radial mode ``-k`` is the stiffest of the system and limits
        the explicit step size (18 times more steps for swimmer A, see
        ``bench/bench_dynamics.py``), while ``Q(q(t))`` is exactly the same for every ``k``.
    progress : symswim.progress.Progress, optional
        Advanced in proportion to the integration time done, by its whole ``total`` (hand
        a share with :func:`symswim.progress.part`).
    loads : symswim.loads.Loads, optional
        Gravity and buoyancy (or pass a :class:`Dynamics` built with them). With gravity not
        along ``e_z`` the field angle is integrated even if ``position`` is false.

    Returns
    -------
    BatchResult

    Examples
    --------
    Two starts of swimmer A at the paper's marked point, with an output at ``t = 50``:

    >>> from symswim import load_swimmer
    >>> r = integrate(load_swimmer("A"), [[0, 0, 0, 1], [1, 0, 0, 0]], Ma=0.015,
    ...               cos_psi=0.01, t_end=100.0, t_eval=[50.0])
    >>> r.t.tolist(), r.q.shape, r.x_final.shape, bool(r.success.all())
    ([50.0, 100.0], (2, 2, 4), (2, 3), True)
    """
    run = _check_integrate(swimmer, q0, Ma=Ma, cos_psi=cos_psi, t_end=t_end, t_eval=t_eval,
                           rtol=rtol, atol=atol, norm_gain=norm_gain, loads=loads)
    internal = position or run.dyn.needs_phase   # the field angle drives the orientation
    y = np.zeros((8 if internal else 4, run.N))
    y[:4] = run.q0.T
    if internal and x0 is not None:
        y[4:7] = np.broadcast_to(np.asarray(x0, dtype=float), (run.N, 3)).T
    march = _march(run, y, internal=internal, max_steps=max_steps,
                   progress=_progress_callback(progress))
    Y = march.Y
    q = np.transpose(Y[:, :4, :], (2, 0, 1))
    x = np.transpose(Y[:, 4:7, :], (2, 0, 1)) if position else None
    phase = Y[:, 7, :].T if position else None
    N, alive = run.N, march.alive
    nfail = int(np.sum(~alive))
    message = ("reached t_end" if nfail == 0 else
               f"{nfail} of {N} trajectories stopped early (step limit or step-size underflow)")
    stats = dict(march.stats, rtol=run.rtol, atol=run.atol, norm_gain=run.gain)
    return BatchResult(success=alive, message=message, t=run.t_out, q=q, x=x, phase=phase,
                       q_final=normalise_quaternion(q[:, -1]),
                       x_final=None if x is None else x[:, -1], stats=stats, t_end=run.t_end)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Run:
    """Checked inputs of :func:`integrate`: the dynamics and its norm gain, the ``N`` unit
    initial quaternions, the control, the output times ``t_out`` (ending at ``t_end``) and
    the tolerances."""

    dyn: Dynamics
    gain: float
    q0: np.ndarray
    N: int
    control: _Control
    t_end: float
    t_out: np.ndarray
    rtol: float
    atol: float


def _check_integrate(swimmer, q0, *, Ma, cos_psi, t_end, t_eval, rtol, atol, norm_gain,
                     loads) -> _Run:
    """Validate the arguments of :func:`integrate` (:class:`InputError` on the first bad one)."""
    dyn = _as_dynamics(swimmer, loads)
    gain = min(1.0, dyn.sigma1) if norm_gain is None else float(norm_gain)
    if not (math.isfinite(gain) and gain >= 0):
        raise InputError(f"norm_gain must be finite and >= 0, got {gain}")
    q0 = np.atleast_2d(np.asarray(q0, dtype=float))
    if q0.ndim != 2 or q0.shape[1] != 4 or q0.shape[0] < 1:
        raise InputError(f"q0 must have shape (4,) or (N, 4), got {np.shape(q0)}")
    nq = np.linalg.norm(q0, axis=1)
    if not np.all(np.isfinite(q0)) or np.any(nq == 0):
        raise InputError("q0 must be finite and non-zero")
    t_end = float(t_end)
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"t_end must be finite and > 0, got {t_end}")
    if not (rtol > 0 and atol > 0 and math.isfinite(rtol) and math.isfinite(atol)):
        raise InputError("rtol and atol must be finite and > 0")
    N = q0.shape[0]
    control = _Control(Ma, cos_psi)
    if not callable(control.params_on(0, 1)) and control.pwc is None:
        for v in control.const:
            if v.ndim and v.shape != (N,):
                raise InputError(f"array Ma / cos psi must have shape ({N},)")
    return _Run(dyn=dyn, gain=gain, q0=q0 / nq[:, None], N=N, control=control, t_end=t_end,
                t_out=_output_times(t_eval, t_end), rtol=rtol, atol=atol)


def _output_times(t_eval, t_end: float) -> np.ndarray:
    """Sorted distinct output times in ``[0, t_end]``, ending with ``t_end``."""
    if t_eval is None:
        return np.array([t_end])
    t_out = np.unique(np.asarray(t_eval, dtype=float).reshape(-1))
    if t_out.size and (not np.all(np.isfinite(t_out)) or t_out[0] < 0 or t_out[-1] > t_end):
        raise InputError("t_eval must lie in [0, t_end]")
    if t_out.size == 0 or t_out[-1] < t_end:
        t_out = np.append(t_out, t_end)
    return t_out


def _progress_callback(progress):
    """``frac -> progress.advance(frac * progress.total)``, or ``None`` without a progress
    object."""
    if check(progress) is None:
        return None
    units = float(progress.total)

    def cb(frac):
        progress.advance(frac * units)

    return cb


@dataclasses.dataclass(frozen=True, kw_only=True)
class _March:
    """States ``Y`` (T, nstate, N) at the output times, the trajectories still ``alive`` and
    the step counters (``nfev``, ``nsteps``, ``nrejected``, each (N,))."""

    Y: np.ndarray
    alive: np.ndarray
    stats: dict


def _march(run: _Run, y, *, internal: bool, max_steps: int, progress) -> _March:
    """Integrate from ``y`` at ``t = 0`` node to node (output times and control breakpoints),
    recording the state at every output time."""
    dyn, gain, N, t_end, control = run.dyn, run.gain, run.N, run.t_end, run.control

    def fun(y, Ma, cp):
        return dyn._state_rhs(y, Ma, cp, internal, gain)

    nodes = np.unique(np.concatenate([[0.0], run.t_out, control.breakpoints(0.0, t_end)]))
    record = {float(t): k for k, t in enumerate(run.t_out)}
    Y = np.empty((run.t_out.size,) + y.shape)
    if 0.0 in record:
        Y[record[0.0]] = y
    h = np.full(N, np.nan)
    alive = np.ones(N, dtype=bool)
    stats = {"nfev": np.zeros(N, np.int64), "nsteps": np.zeros(N, np.int64),
             "nrejected": np.zeros(N, np.int64)}
    with np.errstate(over="ignore", invalid="ignore"):
        for a, b in zip(nodes[:-1], nodes[1:]):
            params = control.params_on(a, b)
            if not callable(params) and control.pwc is not None:
                params = (np.float64(params[0]), np.float64(params[1]))
            seg_cb = None if progress is None else (
                lambda fr, w=(b - a) / t_end: progress(fr * w))
            y = _dopri_segment(fun, y, a, b, h, params, run.rtol, run.atol, max_steps, stats,
                               alive, seg_cb)
            if float(b) in record:
                Y[record[float(b)]] = y
    return _March(Y=Y, alive=alive, stats=stats)


# ---------------------------------------------------------------------------------------------
# Classification
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class Classification:
    """End states of a batch of trajectories.

    Attributes
    ----------
    labels : ndarray (N,) int
        Index of the stable equilibrium reached (order of ``solve(...).stable``) or ``-1``
        (unconverged).
    distance : ndarray (N, S)
        Sign-free distance of the final orientation to each stable equilibrium.
    nearest : ndarray (N,) int
        Index of the nearest equilibrium of any stability (order of ``solve(...)``), ``-1`` if
        there are none; a diagnostic for unconverged trajectories.
    nearest_distance : ndarray (N,)
    tol, window : float
        The criterion: within ``tol`` of the same stable equilibrium at ``t_end - window`` and
        at ``t_end``.

    Examples
    --------
    Returned by :func:`classify`:

    >>> import numpy as np
    >>> from symswim import load_swimmer, solve
    >>> eqs = solve(load_swimmer("A"), Ma=0.015, cos_psi=0.01)
    >>> c = classify(np.array([[0.0, 0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, 0.0, 1.0]]), eqs)
    >>> c.labels.tolist(), c.distance.shape
    ([-1], (1, 2))
    >>> c.success, c.message, c.as_dict()["window"]
    (False, '0 of 1 end states at a stable equilibrium', None)
    """

    labels: np.ndarray
    distance: np.ndarray
    nearest: np.ndarray
    nearest_distance: np.ndarray
    tol: float
    window: float

    @property
    def success(self) -> bool:
        """Every trajectory settled at a stable equilibrium (no label ``-1``)."""
        return bool(np.all(self.labels >= 0))

    @property
    def message(self) -> str:
        """How many end states were classified."""
        return (f"{int(np.sum(self.labels >= 0))} of {self.labels.size} end states at a "
                f"stable equilibrium")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: the arrays as nested lists, ``tol`` and ``window`` (NaN as ``None``)."""
        return {"success": self.success, "message": self.message,
                "labels": self.labels.tolist(), "distance": self.distance.tolist(),
                "nearest": self.nearest.tolist(),
                "nearest_distance": self.nearest_distance.tolist(),
                "tol": _finite_or_none(self.tol), "window": _finite_or_none(self.window)}


def _finite_or_none(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def classify(q_final, q_before, equilibria, *, tol: float = DEFAULT_TOL,
             window: float = float("nan")) -> Classification:
    """Classify end states against the stable equilibria of ``equilibria``.

    Parameters
    ----------
    q_final, q_before : array_like (N, 4)
        Orientations at ``t_end`` and at ``t_end - window``.
    equilibria : EquilibriumSet
        From ``symswim.solve`` at the final parameters.
    tol : float
        Tolerance on the sign-free quaternion distance.

    Examples
    --------
    A stable equilibrium of swimmer A, seen at both times, is classified as itself:

    >>> import numpy as np
    >>> from symswim import load_swimmer, solve
    >>> eqs = solve(load_swimmer("A"), Ma=0.015, cos_psi=0.01)
    >>> q = np.array([eqs.stable[1].quaternion])
    >>> c = classify(q, q, eqs)
    >>> c.labels.tolist(), round(float(c.distance[0, 1]), 12)
    ([1], 0.0)
    """
    qf = np.atleast_2d(np.asarray(q_final, dtype=float))
    qb = np.atleast_2d(np.asarray(q_before, dtype=float))
    stable = [e.quaternion for e in equilibria.stable]
    allq = [e.quaternion for e in equilibria]
    n = qf.shape[0]
    if stable:
        S = np.array(stable)
        df = quaternion_distance(qf[:, None, :], S[None])
        db = quaternion_distance(qb[:, None, :], S[None])
        close = (df < tol) & (db < tol)
        labels = np.where(close.sum(axis=1) == 1, np.argmax(close, axis=1), -1)
    else:
        df = np.zeros((n, 0))
        labels = np.full(n, -1)
    if allq:
        dall = quaternion_distance(qf[:, None, :], np.array(allq)[None])
        nearest = np.argmin(dall, axis=1)
        nd = dall[np.arange(n), nearest]
    else:
        nearest, nd = np.full(n, -1), np.full(n, np.nan)
    ok = np.all(np.isfinite(qf), axis=1) & np.all(np.isfinite(qb), axis=1)
    labels = np.where(ok, labels, -1)
    return Classification(labels=labels, distance=df, nearest=nearest, nearest_distance=nd,
                          tol=float(tol), window=float(window))


def _window(t_end, window):
    if window is None:
        window = 0.1 * t_end
    window = float(window)
    if not (0 <= window < t_end):
        raise InputError(f"window must lie in [0, t_end), got {window}")
    return window


# ---------------------------------------------------------------------------------------------
# Single simulation
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class Simulation:
    """One trajectory, its end state and its classification.

    Attributes
    ----------
    success : bool
        Reached ``t_end``.
    message : str
    t : ndarray (T,)
    q : ndarray (T, 4)
        Unit quaternions (``Q(q)`` maps magnetic to body components), not sign-normalised.
    x : ndarray (T, 3)
        Lab-frame position (units ``l``; ``e_z`` the field's rotation axis).
    t_end : float
    q_final : ndarray (4,)
        Normalised, ``q4 >= 0``.
    x_final : ndarray (3,)
    converged_to : int or None
        Index into ``equilibria.stable`` or ``None`` (see :func:`classify`).
    distance : float
        Distance to the nearest stable equilibrium (NaN if none).
    equilibria : EquilibriumSet
        At the final parameters (with loads: a :class:`symswim.loads.LoadedSet`, empty when
        gravity is not along ``e_z``).
    stats : dict
    loads : Loads or None

    Examples
    --------
    Returned by :func:`simulate`:

    >>> from symswim import load_swimmer
    >>> s = simulate(load_swimmer("A"), [0, 0, 0, 1], Ma=0.015, cos_psi=0.01, t_end=10.0,
    ...              n_out=3)
    >>> float(s.t[0]), float(s.t[-1]), s.x.shape[1], s.as_dict()["t_end"]
    (0.0, 10.0, 3, 10.0)
    """

    success: bool
    message: str
    t: np.ndarray
    q: np.ndarray
    x: np.ndarray
    t_end: float
    q_final: np.ndarray
    x_final: np.ndarray
    converged_to: int | None
    distance: float
    equilibria: object
    stats: dict
    loads: object = None

    def as_dict(self) -> dict:
        """JSON-ready (contract keys of ``symswim simulate --json``)."""
        return {
            "swimmer": self.equilibria.swimmer.name, "Ma": self.equilibria.Ma,
            "cos_psi": self.equilibria.cos_psi, "t_end": self.t_end,
            "q_final": self.q_final.tolist(), "x_final": self.x_final.tolist(),
            "converged_to": self.converged_to, "distance": self.distance,
            "stable_equilibria": [e.quaternion.tolist() for e in self.equilibria.stable],
            "success": self.success, "message": self.message,
            "nfev": int(self.stats["nfev"].sum()), "nsteps": int(self.stats["nsteps"].sum()),
        } | ({} if self.loads is None else self.loads.as_dict())


def _equilibria_with(swimmer, Ma, cp, loads):
    """The equilibria the end states are compared with: neutral, loaded (vertical gravity),
    or none (gravity at an angle: no relative equilibrium exists)."""
    if loads is None or not loads.active:
        return solve(swimmer, Ma=Ma, cos_psi=cp)
    if loads.vertical:
        return solve_loaded(swimmer, Ma=Ma, cos_psi=cp, loads=loads)
    validate_parameters(Ma, cp)
    return LoadedSet(swimmer=swimmer, Ma=float(Ma), cos_psi=float(cp), loads=loads,
                     equilibria=(), degenerate=False,
                     message="gravity is not along the rotation axis: no relative equilibrium")


def _final_equilibria(swimmer, control, t_end, loads=None):
    fin = control.final(t_end)
    if fin is None:
        raise InputError("classification needs scalar final Ma and cos psi")
    return _equilibria_with(swimmer, fin[0], fin[1], loads)


def simulate(swimmer: Swimmer, q0, *, Ma, cos_psi=None, t_end: float, n_out: int = 501,
             x0=None, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
             tol: float = DEFAULT_TOL, window: float | None = None,
             progress=None, loads=None) -> Simulation:
    """Integrate one trajectory from ``q0`` with its lab path, and classify its end state.

    ``Ma``, ``cos_psi`` as in :func:`integrate`; the end state is compared with the stable
    equilibria at the final parameters (window default ``0.1 t_end``). Output at ``n_out``
    equally spaced times plus ``t_end - window``. ``loads``: gravity and buoyancy
    (:class:`symswim.loads.Loads`); the equilibria are then those of
    :func:`symswim.loads.solve_loaded` (none if gravity is not along ``e_z``).

    Examples
    --------
    Started on the first stable equilibrium of swimmer A at the marked point, it stays there:

    >>> from symswim import load_swimmer, solve
    >>> A = load_swimmer("A")
    >>> eq = solve(A, Ma=0.015, cos_psi=0.01).stable[0]
    >>> s = simulate(A, eq.quaternion, Ma=0.015, cos_psi=0.01, t_end=200.0, n_out=11)
    >>> s.success, s.converged_to, s.q.shape
    (True, 0, (11, 4))
    """
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (4,):
        raise InputError(f"q0 must have 4 components, got shape {q0.shape}")
    t_end = float(t_end)
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"t_end must be finite and > 0, got {t_end}")
    window = _window(t_end, window)
    control = _Control(Ma, cos_psi)
    if not (isinstance(n_out, (int, np.integer)) and n_out >= 2):
        raise InputError(f"n_out must be an integer >= 2, got {n_out!r}")
    t_eval = np.union1d(np.linspace(0, t_end, int(n_out)), [t_end - window])
    res = integrate(swimmer, q0, Ma=Ma, cos_psi=cos_psi, t_end=t_end, t_eval=t_eval, x0=x0,
                    rtol=rtol, atol=atol, progress=progress, loads=loads)
    eqs = _final_equilibria(swimmer, control, t_end, loads)
    k = int(np.searchsorted(res.t, t_end - window))
    cls = classify(res.q_final, res.q[:, k], eqs, tol=tol, window=window)
    label = int(cls.labels[0])
    dist = float(cls.distance[0].min()) if cls.distance.shape[1] else float("nan")
    return Simulation(success=bool(res.success[0]), message=res.message, t=res.t,
                      q=res.q[0], x=res.x[0], t_end=t_end, q_final=res.q_final[0],
                      x_final=res.x_final[0], converged_to=None if label < 0 else label,
                      distance=dist, equilibria=eqs, stats=res.stats,
                      loads=loads if loads is not None and loads.active else None)


# ---------------------------------------------------------------------------------------------
# Basins of attraction
# ---------------------------------------------------------------------------------------------

def random_quaternions(n: int, *, seed=None) -> np.ndarray:
    """``n`` uniformly distributed unit quaternions (Haar measure on SO(3)), shape ``(n, 4)``,
    ``q4 >= 0``: normalised standard Gaussian 4-vectors from ``numpy.random.default_rng(seed)``.

    Examples
    --------
    >>> import numpy as np
    >>> q = random_quaternions(3, seed=0)
    >>> q.shape, np.allclose(np.linalg.norm(q, axis=1), 1)
    ((3, 4), True)
    """
    if not (isinstance(n, (int, np.integer)) and n >= 0):
        raise InputError(f"n must be an integer >= 0, got {n!r}")
    rng = np.random.default_rng(seed)
    return normalise_quaternion(rng.standard_normal((int(n), 4)))


class Interval(NamedTuple):
    """A confidence interval ``(low, high)`` (floats or arrays of one shape); unpacks as a
    pair.

    Examples
    --------
    >>> lo, hi = Interval(0.1, 0.6)
    >>> Interval(0.1, 0.6).high
    0.6
    """

    low: Any
    high: Any


def wilson_interval(k, n, *, z: float = 1.959963984540054) -> Interval:
    """Wilson score interval for a proportion ``k/n`` (default 95%).

    Returns
    -------
    Interval
        ``(low, high)``, arrays of the shape of ``k``.

    Examples
    --------
    >>> lo, hi = wilson_interval(3, 10)
    >>> round(float(lo), 4), round(float(hi), 4)
    (0.1078, 0.6032)
    >>> round(float(wilson_interval(0, 10).high), 4)
    0.2775
    """
    k = np.asarray(k, dtype=float)
    n = float(n)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z / den * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo = np.where(k == 0, 0.0, np.clip(centre - half, 0, 1))
    hi = np.where(k == n, 1.0, np.clip(centre + half, 0, 1))
    return Interval(lo, hi)


def rate_interval(count, exposure, *, level: float = 0.95) -> Interval:
    """Exact (Garwood) interval of a Poisson rate with ``count`` events in ``exposure``:
    ``[chi2(a/2, 2k) / 2T, chi2(1 - a/2, 2k + 2) / 2T]`` (lower bound 0 if ``k = 0``), as
    a :class:`Interval` of floats (NaN for an empty exposure).

    Examples
    --------
    10 events in 100 time units, and none:

    >>> [round(x, 6) for x in rate_interval(10, 100.0)]
    [0.047954, 0.183904]
    >>> [round(x, 6) for x in rate_interval(0, 100.0)]
    [0.0, 0.036889]
    >>> round(rate_interval(10, 100.0).high, 6)
    0.183904
    """
    # chi2.ppf(p, 2k) / 2 = gammaincinv(k, p)
    from scipy.special import gammaincinv

    k = float(count)
    T = float(exposure)
    if not T > 0:
        return Interval(float("nan"), float("nan"))
    a = 1.0 - level
    lo = 0.0 if k == 0 else gammaincinv(k, a / 2) / T
    hi = gammaincinv(k + 1, 1 - a / 2) / T
    return Interval(float(lo), float(hi))


@dataclasses.dataclass(frozen=True, eq=False)
class BasinResult:
    """Basins of attraction estimated from uniformly random initial orientations.

    Attributes
    ----------
    n, seed : int
    fractions : ndarray (S,)
        Fraction of trajectories reaching each stable equilibrium (order of
        ``equilibria.stable``).
    counts : ndarray (S,) int
    ci_low, ci_high : ndarray (S,)
        95% Wilson score intervals of the fractions.
    unconverged : float
        Fraction of unconverged trajectories (``unconverged_count`` of them).
    unconverged_count : int
    unconverged_ci : tuple (low, high)
    labels : ndarray (N,) int
    q0, q_final : ndarray (N, 4)
    classification : Classification
    equilibria : EquilibriumSet
    t_end, tol, window : float
    success : bool
        Every trajectory reached ``t_end``.
    message : str
    stats : dict
    trajectories : BatchResult or None
        Dense trajectories of the first ``n_plot`` initial orientations (for the phase
        portrait).

    Examples
    --------
    Returned by :func:`basins`; fractions, unconverged fraction and counts agree:

    >>> from symswim import load_swimmer
    >>> b = basins(load_swimmer("A"), Ma=0.015, cos_psi=0.01, n=8, seed=0, t_end=2000.0)
    >>> int(b.counts.sum()) + b.unconverged_count == b.n
    True
    """

    n: int
    seed: int | None
    fractions: np.ndarray
    counts: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    unconverged: float
    unconverged_count: int
    unconverged_ci: tuple
    labels: np.ndarray
    q0: np.ndarray
    q_final: np.ndarray
    classification: Classification
    equilibria: object
    t_end: float
    tol: float
    window: float
    success: bool
    message: str
    stats: dict
    trajectories: BatchResult | None

    def as_dict(self) -> dict:
        """JSON-ready (contract keys of ``symswim basins --json``)."""
        return {
            "swimmer": self.equilibria.swimmer.name, "Ma": self.equilibria.Ma,
            "cos_psi": self.equilibria.cos_psi, "n": self.n, "seed": self.seed,
            "t_end": self.t_end, "tol": self.tol, "window": self.window,
            "fractions": self.fractions.tolist(), "counts": self.counts.tolist(),
            "ci_low": self.ci_low.tolist(), "ci_high": self.ci_high.tolist(),
            "unconverged": self.unconverged, "unconverged_count": self.unconverged_count,
            "unconverged_ci": list(self.unconverged_ci),
            "stable_equilibria": [e.quaternion.tolist() for e in self.equilibria.stable],
            "success": self.success, "message": self.message,
        }


def basins(swimmer: Swimmer, *, Ma: float, cos_psi: float, n: int, seed=None,
           t_end: float = 5000.0, tol: float = DEFAULT_TOL, window: float | None = None,
           rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, n_plot: int = 0,
           n_out: int | None = None, q0=None, progress=None, loads=None) -> BasinResult:
    """Fractions of uniformly random orientations attracted by each stable equilibrium.

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : float
        Constant driving.
    n : int
        Number of initial orientations (ignored if ``q0`` is given).
    seed : int, optional
        Seed of :func:`random_quaternions` (reproducible).
    t_end, tol, window : float
        Integration time and the classification criterion of :func:`classify` (window
        default ``0.1 t_end``).
    rtol, atol : float
        Integrator tolerances.
    n_plot, n_out : int
        Also return dense trajectories (``n_out`` equally spaced times, default about 5 per
        unit of ``1/(Ma + sigma1)``, between 400 and 3000) of the first ``n_plot``
        orientations.
    q0 : array_like (N, 4), optional
        Explicit initial orientations instead of random ones.
    progress : Progress, optional
    loads : symswim.loads.Loads, optional
        Gravity and buoyancy along ``e_z`` (basins need relative equilibria).

    Examples
    --------
    Eight random starts of swimmer A at the paper's marked point:

    >>> from symswim import load_swimmer
    >>> b = basins(load_swimmer("A"), Ma=0.015, cos_psi=0.01, n=8, seed=0, t_end=2000.0)
    >>> b.n, b.fractions.shape, round(float(b.fractions.sum() + b.unconverged), 12)
    (8, (2,), 1.0)
    """
    if q0 is None:
        if int(n) < 1:
            raise InputError("n must be >= 1")
        q0 = random_quaternions(int(n), seed=seed)
    else:
        q0 = np.atleast_2d(np.asarray(q0, dtype=float))
    n = q0.shape[0]
    t_end = float(t_end)
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"t_end must be finite and > 0, got {t_end}")
    window = _window(t_end, window)
    validate_parameters(Ma, cos_psi)
    if loads is not None and loads.active and not loads.vertical:
        raise InputError("gravity is not along the rotation axis: there is no relative "
                         "equilibrium, hence no basin; use `simulate`")
    eqs = _equilibria_with(swimmer, float(Ma), float(cos_psi), loads)
    dyn = _as_dynamics(swimmer, loads)
    n_plot = min(int(n_plot), n)
    # progress: the plotted trajectories cost about half as much per trajectory (no window)
    share = 1.0 / (1.0 + 0.5 * n_plot / n)
    res = integrate(dyn, q0, Ma=Ma, cos_psi=cos_psi, t_end=t_end, t_eval=[t_end - window],
                    position=False, rtol=rtol, atol=atol, progress=part(progress, share))
    cls = classify(res.q_final, res.q[:, 0], eqs, tol=tol, window=window)
    S = len(eqs.stable)
    counts = np.array([int(np.sum(cls.labels == k)) for k in range(S)], dtype=int)
    unc = int(np.sum(cls.labels < 0))
    lo, hi = wilson_interval(counts, n)
    ulo, uhi = wilson_interval(unc, n)
    traj = None
    if n_plot:
        if n_out is None:
            n_out = int(np.clip(5 * t_end * (float(Ma) + dyn.sigma1), 400, 3000))
        t_eval = np.linspace(0.0, t_end, max(int(n_out), 2))
        traj = integrate(dyn, q0[:n_plot], Ma=Ma, cos_psi=cos_psi, t_end=t_end, t_eval=t_eval,
                         position=False, rtol=rtol, atol=atol,
                         progress=part(progress, 0.5 * share * n_plot / n))
    nfail = int(np.sum(~res.success))
    msg = res.message
    if eqs.degenerate:
        msg += f"; {eqs.message}"
    return BasinResult(n=n, seed=seed, fractions=counts / n, counts=counts,
                       ci_low=np.atleast_1d(lo), ci_high=np.atleast_1d(hi),
                       unconverged=unc / n, unconverged_count=unc,
                       unconverged_ci=(float(ulo), float(uhi)), labels=cls.labels, q0=q0,
                       q_final=res.q_final, classification=cls, equilibria=eqs, t_end=t_end,
                       tol=float(tol), window=window, success=nfail == 0, message=msg,
                       stats=res.stats, trajectories=traj)
