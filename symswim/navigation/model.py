"""The full lab-frame dynamics of position and orientation under a moving-axis field.

Model (derivation and the frame change in ``docs/navigation.md``)
------------------------------------------------------------------
With ``R`` the body-to-lab rotation (quaternion ``p``, ``p4`` scalar, ``R = Q(p)`` of
eq. paramQ), ``B_lab(t)`` the unit field of :class:`~symswim.navigation.field.MovingAxisField`
and ``up`` the lab upward unit vector of the loads:

    B_b = R^T B_lab,  g_b = R^T up,
    omega = P B_b + K g_b,       v = C B_b + H g_b,          (body frame)
    dR/dt = R [omega]x  <=>  dp/dt = 1/2 p * (omega, 0),     dx/dt = R v,

with ``P = M22 [m]x``, ``C = M12 [m]x`` and ``(K, H)`` of
:func:`symswim.loads.gravity_matrices` (zero without loads). Time is in units ``t_c`` at the
field's magnitude, lengths in ``l``. With the magnetic frame ``G = F R3(chi)`` of the field,
``Q = R^T G`` obeys ``dQ/dt = [Ma e3 - omega + Q G^T Omega_F]x Q``: for a fixed axis
(``Omega_F = 0``, ``G = R3(chi)``) it is the rotating-frame model of :mod:`symswim.dynamics`
(``dQ/dt = [Ma e3 - P B - K g]x Q``), and ``R = R3(chi) Q^T`` (the tests compare the two).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.integrate import solve_ivp

from ..environment import BodyRates, Environment
from ..errors import InputError
from ..linalg import quat_to_rot
from ..loads import Loads
from ..swimmer import Swimmer
from ..symbolic import rot_to_quat
from .field import MovingAxisField

__all__ = ["BodyRates", "MovingAxisModel", "MovingAxisRun", "simulate_moving_axis",
           "lab_orientation",
           "field_orientation"]


def lab_orientation(q, field: MovingAxisField, t: float = 0.0) -> np.ndarray:
    """The body-to-lab quaternion ``p`` of ``R = G(t) Q(q)^T`` for an orientation ``q`` in the
    convention of :mod:`symswim.dynamics` and :mod:`symswim.equilibria` (``Q = R^T G``, the
    magnetic frame ``G`` of ``field``), ``p4 >= 0``.

    Examples
    --------
    >>> from symswim.navigation.field import AxisPath
    >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.02, cos_psi=0.0)
    >>> lab_orientation([0, 0, 0, 1], f).tolist()
    [0.0, 0.0, 0.0, 1.0]
    """
    G = field.magnetic_frame(float(t))[0]
    return _positive(rot_to_quat(G @ quat_to_rot(q).T))


def field_orientation(p, field: MovingAxisField, t: float) -> np.ndarray:
    """The inverse of :func:`lab_orientation`: ``q`` of ``Q = R(p)^T G(t)``, ``q4 >= 0``.

    Examples
    --------
    >>> from symswim.navigation.field import AxisPath
    >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.02, cos_psi=0.0)
    >>> q = [0.1, -0.2, 0.3, 0.9]
    >>> p = lab_orientation(q, f, 7.0)
    >>> bool(np.allclose(field_orientation(p, f, 7.0), np.array(q) / np.linalg.norm(q)))
    True
    """
    G = field.magnetic_frame(float(t))[0]
    return _positive(rot_to_quat(quat_to_rot(p).T @ G))


def _positive(q):
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q)
    return -q if q[3] < 0 else q


class MovingAxisModel:
    """The lab-frame right-hand side for one swimmer in its environment.

    The body rates come from :class:`symswim.environment.Environment`, the one place where the
    field, gravity, a flow and a wall act on the body.

    Parameters
    ----------
    swimmer : Swimmer
    loads : symswim.loads.Loads, optional
        Gravity and buoyancy (default none).
    flow, wall : optional
        An ambient flow and a wall (see :mod:`symswim.environment`).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.navigation.field import AxisPath
    >>> m = MovingAxisModel(load_swimmer("A"))
    >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.015, cos_psi=0.01)
    >>> m.rhs(0.0, np.array([0, 0, 0, 0, 0, 0, 1.0]), f).round(6).tolist()
    [-0.000553, 1e-06, 0.000622, -0.001507, 0.00021, 0.011829, -0.0]
    """

    def __init__(self, swimmer: Swimmer, *, loads: Loads | None = None, flow=None, wall=None):
        self.environment = Environment(swimmer, loads=loads, flow=flow, wall=wall)
        env = self.environment
        self.swimmer, self.loads = env.swimmer, env.loads
        self.P, self.C, self.K, self.H, self.up = env.P, env.C, env.K, env.H, env.up

    def body_rates(self, R: np.ndarray, B_lab: np.ndarray, *, x: np.ndarray | None = None,
                   t: float = 0.0) -> BodyRates:
        """``(omega, v)`` in the body frame for the body-to-lab rotation ``R``, the lab field
        ``B_lab`` and (with a wall or a non-uniform flow) the position ``x`` at time ``t``."""
        return self.environment.body_rates(R, B_lab, x=x, t=t)

    def rhs(self, t: float, y: np.ndarray, field: MovingAxisField) -> np.ndarray:
        """``dy/dt`` for ``y = (x[3], p[4])``
        (:meth:`symswim.environment.Environment.lab_rhs` in the field at ``t``)."""
        state = y.tolist() if isinstance(y, np.ndarray) else [float(c) for c in y]
        return self.environment.lab_rhs(t, state, field.lab_xyz(t))


@dataclasses.dataclass(frozen=True, eq=False)
class MovingAxisRun:
    """A trajectory of the full lab-frame model.

    Attributes
    ----------
    success : bool
    message : str
    t : ndarray (T,)
        Output times (units ``t_c``).
    x : ndarray (T, 3)
        Lab position (units ``l``).
    q : ndarray (T, 4)
        Body-to-lab quaternions ``p`` (``R = Q(p)``), unit, sign-continuous.
    field : MovingAxisField
    nfev : int

    Examples
    --------
    Returned by :func:`simulate_moving_axis`:

    >>> from symswim import load_swimmer
    >>> from symswim.navigation.field import AxisPath
    >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.015, cos_psi=0.01)
    >>> r = simulate_moving_axis(load_swimmer("A"), f, t_end=10.0, n_out=3)
    >>> r.success, r.t.tolist(), sorted(r.as_dict())[:3]
    (True, [0.0, 5.0, 10.0], ['message', 'nfev', 'q'])
    """

    success: bool
    message: str
    t: np.ndarray
    x: np.ndarray
    q: np.ndarray
    field: MovingAxisField
    nfev: int = 0

    @property
    def axis(self) -> np.ndarray:
        """``n(t)`` at the output times, ``(T, 3)``."""
        return np.array([self.field.axis.axis(s) for s in self.t])

    def field_orientations(self) -> np.ndarray:
        """``Q = R^T G`` at the output times, ``(T, 4)``, ``q4 >= 0``: the orientation in the
        convention of :mod:`symswim.dynamics`, to compare with the equilibria."""
        return np.array([field_orientation(p, self.field, s) for p, s in zip(self.q, self.t)])

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "t": self.t.tolist(),
                "x": self.x.tolist(), "q": self.q.tolist(), "nfev": self.nfev}


def simulate_moving_axis(swimmer, field: MovingAxisField, *, t_end: float, q0=None, x0=None,
                         n_out: int = 201, t_eval=None, loads: Loads | None = None,
                         flow=None, wall=None, rtol: float = 1e-10,
                         atol: float = 1e-12) -> MovingAxisRun:
    """Integrate the lab-frame model from ``(x0, q0)`` to ``t_end`` (scipy's DOP853, restarted
    at every breakpoint of the field).

    Parameters
    ----------
    swimmer : Swimmer or MovingAxisModel
    field : MovingAxisField
    t_end : float
    q0 : sequence of 4 floats, optional
        Start body-to-lab quaternion (default identity); see :func:`lab_orientation` to start
        from an equilibrium of :func:`symswim.solve`.
    x0 : sequence of 3 floats, optional
        Start position (default the origin).
    n_out : int
        Number of equally spaced outputs on ``[0, t_end]`` (ignored with ``t_eval``).
    t_eval : array_like, optional
        Output times in ``[0, t_end]`` (``0`` and ``t_end`` are added).
    loads : Loads, optional
        With a :class:`Swimmer` (a model carries its own).
    flow, wall : optional
        An ambient flow and a wall (:mod:`symswim.environment`), with a :class:`Swimmer`.
    rtol, atol : float

    Returns
    -------
    MovingAxisRun
    """
    if isinstance(swimmer, MovingAxisModel):
        if loads is not None or flow is not None or wall is not None:
            raise InputError("pass loads, flow and wall to MovingAxisModel(...) or to this "
                             "function, not both")
        model = swimmer
    else:
        model = MovingAxisModel(swimmer, loads=loads, flow=flow, wall=wall)
    if not isinstance(field, MovingAxisField):
        raise InputError(f"field must be a MovingAxisField, got {type(field).__name__}")
    t_end = float(t_end)
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"t_end must be finite and > 0, got {t_end}")
    ts = _output_times(t_end, n_out, t_eval)
    y0 = _start_state(q0, x0)
    if model.environment.wall is not None:
        model.environment.wall.check_pose(y0[:3], quat_to_rot(y0[3:7]))
    bp = field.breakpoints
    bp = np.union1d(bp[(bp > 0) & (bp < t_end)], [0.0, t_end])
    y, out, nfev = y0, [y0], 0
    for a, b in zip(bp[:-1], bp[1:]):
        inside = ts[(ts > a) & (ts < b)]
        sol = solve_ivp(model.rhs, (a, b), y, method="DOP853", t_eval=np.append(inside, b),
                        rtol=rtol, atol=atol, args=(field,))
        nfev += int(sol.nfev)
        if not sol.success:
            return _run(out, ts, False, f"the integration stopped at t = {sol.t[-1]:.6g}: "
                        f"{sol.message}", field, nfev)
        y = sol.y[:, -1]
        out.extend(sol.y[:, :-1].T if b not in ts else sol.y.T)
    return _run(out, ts, True, "reached t_end", field, nfev)


def _output_times(t_end, n_out, t_eval):
    if t_eval is None:
        if not (isinstance(n_out, (int, np.integer)) and n_out >= 2):
            raise InputError(f"n_out must be an integer >= 2, got {n_out!r}")
        return np.linspace(0.0, t_end, int(n_out))
    t_eval = np.asarray(t_eval, dtype=float).reshape(-1)
    if not np.all(np.isfinite(t_eval)) or np.any((t_eval < 0) | (t_eval > t_end)):
        raise InputError(f"t_eval must lie in [0, {t_end:g}]")
    return np.union1d(t_eval, [0.0, t_end])


def _start_state(q0, x0):
    q0 = np.array([0.0, 0.0, 0.0, 1.0] if q0 is None else q0, dtype=float).reshape(-1)
    x0 = np.zeros(3) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    if q0.shape != (4,) or not np.all(np.isfinite(q0)) or np.linalg.norm(q0) == 0:
        raise InputError("q0 must be 4 finite numbers, not all zero")
    if x0.shape != (3,) or not np.all(np.isfinite(x0)):
        raise InputError("x0 must be 3 finite numbers")
    return np.concatenate([x0, q0 / np.linalg.norm(q0)])


def _run(out, ts, ok, msg, field, nfev):
    Y = np.array(out)
    q = Y[:, 3:7] / np.linalg.norm(Y[:, 3:7], axis=1, keepdims=True)
    return MovingAxisRun(success=ok, message=msg, t=ts[:len(Y)], x=Y[:, :3], q=q, field=field,
                         nfev=nfev)
