"""The reduced planning model: the swimmer on its branch, its velocity deflected by the turn.

Model (derived from the turning analysis, ``docs/navigation.md`` sections 4 and 5)
---------------------------------------------------------------------------------
The state is the position ``x`` and the axis ``n`` (unit); the control is the axis' angular
velocity ``Omega`` (perpendicular to ``n``, ``|Omega| <= W_safe``):

    dn/dt = Omega x n,
    dx/dt = v_ax (1 - k |Omega|^2) (n + d Omega - g Omega x n) / sqrt(1 + (d^2 + g^2) |Omega|^2)

with ``g`` the lag rate and ``d`` the drift rate of :func:`~symswim.navigation.turning.
linear_turning` (for a turn at rate ``W`` about ``a`` the swimming velocity lags behind ``n``
in the turning plane by ``g W`` and drifts along ``a`` by ``d W``; ``Omega x n`` is the
direction in which ``n`` moves, so ``-g Omega x n`` points behind it), and ``k`` the speed lost
at the safe rate, ``1 - k W_safe^2`` = the orbit's ``|V| / v_ax`` there
(:meth:`~symswim.navigation.turning.TurningProblem.orbit`). The direction is normalised, so the
speed never exceeds ``v_ax`` (the linear terms alone would add speed). The safe rate is the one
at which the deflection ``atan(sqrt(d^2 + g^2) W)`` reaches the allowed angle (10 degrees by
default; the linear estimate of
:func:`~symswim.navigation.turning.rate_for_deflection`), capped by a given ``turn_rate_max``.
The transient of the orientation when the rate changes (relaxation times ``1 / |Re lambda|``
of ``A``) is neglected: the verification on the full model measures what that costs.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np

from ..dynamics import quaternion_distance
from ..equilibria import solve
from ..errors import InputError, SolverError
from ..optimise import optimal_driving
from ..swimmer import Swimmer
from .field import default_frame, rotation_about
from .turning import TurningProblem, linear_turning

__all__ = ["ReducedModel", "reduced_model", "branch_threshold", "propagate_axis"]


@dataclasses.dataclass(frozen=True, eq=False)
class ReducedModel:
    """The reduced planning model of one swimmer on one branch (module docstring).

    Attributes
    ----------
    success : bool
    message : str
    equilibrium : symswim.equilibria.Equilibrium
        The branch's relative equilibrium at the driving ``(Ma, cos_psi)``.
    v_ax : float
        Its axial speed (``l / t_c``, > 0 along ``n``).
    lag_rate, drift_rate : float
        ``g`` and ``d`` (units ``t_c``).
    speed_loss : float
        ``k`` (units ``t_c^2``).
    W_safe : float
        The largest turning rate allowed (``1/t_c``).
    deflection : float
        The deflection angle [rad] that set it.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> m = reduced_model(load_swimmer("A"), Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0, 0))
    >>> round(m.Ma, 4), round(m.W_safe, 5), round(m.drift_rate, 1)
    (0.026, 0.00213, -82.1)
    >>> m.velocity([0, 0, 1.0], [0, 0, 0]).tolist() == [0.0, 0.0, m.v_ax]
    True
    """

    success: bool
    message: str
    equilibrium: object
    v_ax: float
    lag_rate: float
    drift_rate: float
    speed_loss: float
    W_safe: float
    deflection: float

    @property
    def Ma(self) -> float:
        return float(self.equilibrium.Ma)

    @property
    def cos_psi(self) -> float:
        return float(self.equilibrium.cos_psi)

    def velocity(self, n, omega) -> np.ndarray:
        """``dx/dt`` for the axis ``n`` turning at ``omega`` (numpy; the part of ``omega``
        along ``n``, which does not turn it, is dropped)."""
        n, om = np.asarray(n, dtype=float), np.asarray(omega, dtype=float)
        om = om - (om @ n) * n
        w2 = float(om @ om)
        d = n + self.drift_rate * om - self.lag_rate * np.cross(om, n)
        scale = self.v_ax * (1.0 - self.speed_loss * w2) / math.sqrt(
            1.0 + (self.drift_rate ** 2 + self.lag_rate ** 2) * w2)
        return scale * d

    def casadi_rhs(self, *, flow=None) -> ca.Function:
        """``f(s, u)`` with ``s = (x, n)``, ``u = Omega`` (its part across ``n``): the model for
        the OCP builder; with a ``flow``, ``flow.lab_velocity(x)`` (symbolic) is added to
        ``dx/dt`` (the swimmer is carried with the flow at its reference point)."""
        s, u = ca.SX.sym("s", 6), ca.SX.sym("u", 3)
        n = s[3:6] / ca.norm_2(s[3:6])      # the collocated axis drifts from unit length
        up = u - ca.dot(u, n) * n           # the part across the axis (the OCP keeps u . n = 0)
        w2 = ca.sumsqr(up)
        d = n + self.drift_rate * up - self.lag_rate * ca.cross(up, n)
        scale = self.v_ax * (1.0 - self.speed_loss * w2) / ca.sqrt(
            1.0 + (self.drift_rate ** 2 + self.lag_rate ** 2) * w2)
        v = scale * d
        if flow is not None:
            v = v + ca.reshape(flow.lab_velocity(s[:3]), 3, 1)
        return ca.Function("reduced", [s, u], [ca.vertcat(v, ca.cross(u, s[3:6]))])

    def propagate(self, x0, n0, omegas, dt: float, *, substeps: int = 20,
                  flow=None) -> np.ndarray:
        """Positions at the interval ends for piecewise-constant ``omegas (K, 3)`` on
        intervals of length ``dt`` (RK4; the axis turned exactly), ``(K + 1, 3)``; with a
        ``flow``, its ``lab_velocity(x)`` is added.

        Examples
        --------
        >>> from symswim import load_swimmer
        >>> m = reduced_model(load_swimmer("A"), Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0))
        >>> x = m.propagate([0, 0, 0], [0, 0, 1.0], [[0, 0, 0]], 100.0)
        >>> bool(np.allclose(x[-1], [0, 0, 100 * m.v_ax]))
        True
        """
        if flow is None:
            def vel(x, n, om):
                return self.velocity(n, om)
        else:
            def vel(x, n, om):
                return self.velocity(n, om) + np.asarray(flow.lab_velocity(x), float)
        return propagate_axis(vel, x0, n0, omegas, dt, substeps=substeps)

    @property
    def transient(self) -> float:
        """An estimate of the position error of one abrupt change of the turning rate (the
        orientation relaxes to its new orbit in ``1 / min |Re lambda(A)|`` while the velocity
        is deflected by up to ``deflection``): ``v_ax tan(deflection) / min |Re lambda|``."""
        rate = float(np.min(np.abs(np.real(self.equilibrium.eigenvalues))))
        return self.v_ax * math.tan(self.deflection) / rate

    @property
    def u_bounds(self):
        """The scaled control's bounds (``Omega / W_safe`` in the unit box)."""
        return [-1.0] * 3, [1.0] * 3

    def axis_frame(self, n0) -> np.ndarray:
        """The axis frame ``F0 = [u w n0]`` a plan starts from (:func:`~symswim.navigation.
        field.default_frame`)."""
        return default_frame(n0)

    def reference(self, x) -> np.ndarray:
        """The field-frame orientation the swimmer starts on and is checked against at ``x``:
        the branch's equilibrium (anywhere)."""
        return np.asarray(self.equilibrium.quaternion, dtype=float)

    def guess_axes(self, tangents, x) -> np.ndarray:
        """The axes that make the model swim along the unit ``tangents (K, 3)`` at the points
        ``x (K, 3)``: the tangents themselves."""
        return np.asarray(tangents, dtype=float)

    def with_rate(self, W_safe: float) -> ReducedModel:
        """The same model with another safe turning rate."""
        return dataclasses.replace(self, W_safe=float(W_safe))

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "Ma": self.Ma,
                "cos_psi": self.cos_psi, "v_ax": self.v_ax, "lag_rate": self.lag_rate,
                "drift_rate": self.drift_rate, "speed_loss": self.speed_loss,
                "W_safe": self.W_safe, "deflection_deg": math.degrees(self.deflection),
                "transient": self.transient}


def propagate_axis(vel, x0, n0, omegas, dt: float, *, substeps: int = 20) -> np.ndarray:
    """Positions at the interval ends of ``dx/dt = vel(x, n, omega)``, ``dn/dt = omega x n``
    for piecewise-constant ``omegas (K, 3)`` on intervals of length ``dt``: RK4 in ``x`` with
    ``substeps`` steps per interval, the axis turned exactly; ``(K + 1, 3)``.

    Examples
    --------
    A unit speed along the axis, a quarter turn about ``e_z`` from ``e_x``: a quarter circle of
    radius ``1 / W``:

    >>> x = propagate_axis(lambda x, n, om: n, [0, 0, 0], [1.0, 0, 0], [[0, 0, 0.5]],
    ...                    math.pi)
    >>> x[-1].round(6).tolist()
    [2.0, 2.0, 0.0]
    """
    x, n, out = np.asarray(x0, float), np.asarray(n0, float), [np.asarray(x0, float)]
    h = float(dt) / substeps
    for om in np.atleast_2d(omegas):
        W = float(np.linalg.norm(om))
        step = np.eye(3) if W == 0 else rotation_about(om / W, W * h / 2)
        for _ in range(substeps):
            nm = step @ n
            n2 = step @ nm
            k1 = vel(x, n, om)
            k2 = vel(x + h / 2 * k1, nm, om)
            k3 = vel(x + h / 2 * k2, nm, om)
            k4 = vel(x + h * k3, n2, om)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            n = n2
        out.append(x)
    return np.array(out)


def _fastest(swimmer, Ma_bounds, cos_psi_bounds, margin):
    """The fastest stable equilibrium swimming along ``+n`` within the bounds."""
    lo, hi = (float(b) for b in cos_psi_bounds)
    kw = dict(cos_psi=lo) if lo == hi else dict(cos_psi_bounds=(lo, hi))
    res = optimal_driving(swimmer, margin=margin, Ma_bounds=tuple(Ma_bounds), sign=1, **kw)
    if not res.success:
        raise SolverError(f"no stable driving within the bounds: {res.message}")
    return res.best.equilibrium


def reduced_model(swimmer: Swimmer, *, Ma_bounds=(0.0, math.inf), cos_psi_bounds=(-1.0, 1.0),
                  equilibrium=None, deflection: float = math.radians(10.0),
                  turn_rate_max: float | None = None, margin: float = 0.0) -> ReducedModel:
    """The reduced model at the fastest stable driving within the bounds (or on a given
    ``equilibrium``), with the safe rate of ``deflection`` [rad] capped by ``turn_rate_max``.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> m = reduced_model(load_swimmer("A"), Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0, 0),
    ...                   turn_rate_max=0.001)
    >>> m.W_safe, m.success
    (0.001, True)
    """
    _check_bounds(Ma_bounds, cos_psi_bounds)
    if not (math.isfinite(deflection) and 0 < deflection < math.pi / 2):
        raise InputError(f"the deflection must lie in (0, pi/2) rad, got {deflection!r}")
    if turn_rate_max is not None and not (math.isfinite(turn_rate_max) and turn_rate_max > 0):
        raise InputError(f"the turning rate must be positive and finite, got {turn_rate_max!r}")
    eq = _fastest(swimmer, Ma_bounds, cos_psi_bounds, margin) if equilibrium is None \
        else equilibrium
    if not eq.stable or eq.v_ax <= 0:
        raise InputError("the planning branch must be stable and swim along +n (v_ax > 0)")
    lt = linear_turning(swimmer, eq)
    W = math.tan(deflection) / math.hypot(lt.lag_rate, lt.drift_rate)
    if turn_rate_max is not None:
        W = min(W, float(turn_rate_max))
    orbit = TurningProblem(swimmer, eq).orbit(W)
    if not orbit.stable:
        raise SolverError(f"the branch has no stable orbit at the turning rate {W:.4g}: "
                          f"{orbit.message}")
    k = max(0.0, (1.0 - orbit.speed / eq.v_ax) / W ** 2)
    return ReducedModel(True, f"v_ax = {eq.v_ax:.5g} at Ma = {eq.Ma:.5g}, cos psi = "
                        f"{eq.cos_psi:.3g}; safe turning rate {W:.4g} (orbit speed "
                        f"{orbit.speed / eq.v_ax:.4f} v_ax)", eq, float(eq.v_ax),
                        float(lt.lag_rate), float(lt.drift_rate), float(k), float(W),
                        float(math.atan(math.hypot(lt.lag_rate, lt.drift_rate) * W)))


def _check_bounds(Ma_bounds, cos_psi_bounds):
    try:
        (a, b), (c, d) = (tuple(float(v) for v in Ma_bounds),
                          tuple(float(v) for v in cos_psi_bounds))
    except (TypeError, ValueError):
        raise InputError("Ma_bounds and cos_psi_bounds must be pairs (LO, HI)") from None
    if not (0 <= a <= b and not math.isnan(b)):
        raise InputError(f"Ma bounds must satisfy 0 <= LO <= HI, got ({a:g}, {b:g})")
    if not (-1 <= c <= d <= 1):
        raise InputError(f"cos psi bounds must satisfy -1 <= LO <= HI <= 1, got ({c:g}, {d:g})")


def branch_threshold(swimmer: Swimmer, eq) -> float:
    """Half the quaternion distance from ``eq`` to the nearest other equilibrium at its
    driving (capped at 0.5): the verification's test of staying on the branch.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> round(branch_threshold(A, solve(A, Ma=0.026, cos_psi=0.0).stable[1]), 3)
    0.339
    """
    others = [e.quaternion for e in solve(swimmer, Ma=eq.Ma, cos_psi=eq.cos_psi).equilibria
              if quaternion_distance(np.array([e.quaternion]), eq.quaternion)[0] > 1e-6]
    if not others:
        return 0.5
    return float(min(0.5, 0.5 * quaternion_distance(np.array(others), eq.quaternion).min()))
