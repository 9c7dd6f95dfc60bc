"""Linear background flows and a free body's orbit in them.

A linear flow ``u(x) = U + Omega x (x - x0) + E (x - x0)`` (``Omega`` half the vorticity,
``E`` the symmetric trace-free strain) carries a force- and torque-free rigid body with
``V = u(x0) + G : E`` and ``omega = Omega + H : E`` about its reference point ``x0``; ``G`` and
``H`` are its strain couplings (:class:`symswim.hydro.StrainCouplings`, computed by
``resistance(..., strain=True)`` and carried in the swimmer file's ``[strain]`` table).
Without a field that is all the body does: :func:`flow_orbit` integrates its orientation and
its drift relative to the flow (``docs/flows.md``). The flow objects and :func:`parse_flow`
live in :mod:`symswim.fluid.flows` (imported here, as before).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from ..errors import InputError
from ..files import read_text
from ..hydro import STRAIN_BASIS, StrainCouplings
from ..linalg import hat
from ..swimmer import swimmer_names
from ..tomlio import loads
from .flows import (
    FLOW_KINDS,
    STRAIN_HOW,
    LinearFlow,
    parse_flow,
    simple_shear,
    strain_from_table,
    strain_table,
)
from .jeffery import bretherton_from_couplings, bretherton_from_period

__all__ = ["FLOW_KINDS", "LinearFlow", "Orbit", "flow_orbit", "parse_flow", "read_strain",
           "simple_shear", "strain_from_table", "strain_table"]


def read_strain(spec: str | Path) -> StrainCouplings:
    """The strain couplings of a swimmer file (or shipped swimmer name).

    Parameters
    ----------
    spec : str or Path
        A TOML file, or a shipped name (:func:`symswim.swimmer_names`; none of them carries
        couplings yet).

    Returns
    -------
    StrainCouplings

    Raises
    ------
    InputError
        The file cannot be read or has no ``[strain]`` table (the message says how to make
        one: ``symswim hydro ... --strain``).

    Examples
    --------
    >>> read_strain("A")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: A: no strain couplings (no [strain] table); make them with ...
    """
    path = Path(spec)
    if not path.is_file() and str(spec) in swimmer_names():
        raise InputError(f"{spec}: no strain couplings (no [strain] table); make them with "
                         f"{STRAIN_HOW}")
    data = loads(read_text(path))
    if "strain" not in data:
        raise InputError(f"{spec}: no strain couplings (no [strain] table); make them with "
                         f"{STRAIN_HOW}")
    return strain_from_table(data["strain"], where=f"{spec}: [strain]")


# -- orbits ---------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class Orbit:
    """A free body's orbit in a linear flow (no field).

    Attributes
    ----------
    success : bool
        False if fewer than two turns were seen (``message`` says so).
    message : str
    period : float
        Mean time of one turn of the body axis's projection on the plane normal to the
        vorticity.
    bretherton : float
        Bretherton's constant from the couplings (least squares, about the body axis).
    bretherton_period : float
        ``|B|`` the period implies (simple shear; NaN otherwise).
    residual : float
        The relative part of the rotational coupling that is not Jeffery's.
    drift : ndarray (3,)
        Mean velocity relative to the flow over whole turns (lab frame).
    times : ndarray (n,)
    axis : ndarray (n, 3)
        The body axis in the lab frame.
    flow : LinearFlow

    Examples
    --------
    See :func:`flow_orbit`.
    """

    success: bool
    message: str
    period: float
    bretherton: float
    bretherton_period: float
    residual: float
    drift: np.ndarray
    times: np.ndarray
    axis: np.ndarray
    flow: LinearFlow

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (without the time series)."""
        return {"success": self.success, "message": self.message, "period": self.period,
                "bretherton": self.bretherton, "bretherton_period": self.bretherton_period,
                "residual": self.residual, "drift": self.drift.tolist(), **self.flow.as_dict()}


def _rhs(couplings, flow):
    """The ODE of ``(Q (9), s (3))``: orientation and the displacement relative to the flow."""
    C = np.asarray(couplings.matrix, float)

    def f(_t, y):
        Q = y[:9].reshape(3, 3)
        comps = np.einsum("ajk,jk->a", STRAIN_BASIS, Q.T @ flow.E @ Q)
        q = C @ comps
        omega = flow.Omega + Q @ q[3:]
        return np.concatenate([(hat(omega) @ Q).ravel(), Q @ q[:3]])

    return f


def flow_orbit(couplings: StrainCouplings, flow: LinearFlow, *, turns: int = 4,
               axis: ArrayLike = (0.0, 0.0, 1.0), initial: ArrayLike | None = None,
               samples: int = 400) -> Orbit:
    """Follow a force- and torque-free body (no field) in a linear flow for ``turns`` turns.

    Parameters
    ----------
    couplings : StrainCouplings
        The body's strain couplings (body frame).
    flow : LinearFlow
        Must rotate (``Omega != 0``).
    turns : int
        Turns to follow (at least 2); the period is their mean.
    axis : array_like (3,)
        The body axis whose turns are counted (body frame; default z).
    initial : array_like (3, 3) or None
        Initial orientation (body to lab); default: the body axis along lab x.
    samples : int
        Output samples per turn.

    Returns
    -------
    Orbit

    Examples
    --------
    A 2:1 spheroid in unit shear: Jeffery's period is ``5 pi`` (coarse mesh):

    >>> from symswim.hydro import resistance
    >>> from symswim.fluid.jeffery import AxialSpheroid
    >>> c = resistance(AxialSpheroid(2.0), panels=200, strain=True).strain
    >>> o = flow_orbit(c, simple_shear(1.0))
    >>> o.success, round(o.period / np.pi, 1), round(o.bretherton, 2)
    (True, 5.0, 0.6)
    """
    w = float(np.linalg.norm(flow.Omega))
    if not (w > 0):
        raise InputError("an orbit needs a rotating flow (shear or rotation with a positive "
                         "rate)")
    if not (isinstance(turns, (int, np.integer)) and turns >= 2):
        raise InputError(f"turns must be an integer >= 2, got {turns!r}")
    p = np.asarray(axis, float) / np.linalg.norm(axis)
    fit = bretherton_from_couplings(couplings, p)
    B = fit["bretherton"]
    t_est = 2 * math.pi / w / math.sqrt(max(1.0 - B * B, 1e-4))
    Q0 = _initial(p) if initial is None else np.asarray(initial, float)
    n = np.asarray(flow.Omega, float) / w
    t_end = (turns + 0.5) * t_est
    t = np.linspace(0.0, t_end, int(samples * (turns + 0.5)) + 1)
    sol = solve_ivp(_rhs(couplings, flow), (0.0, t_end), np.r_[Q0.ravel(), np.zeros(3)],
                    method="DOP853", t_eval=t, rtol=1e-10, atol=1e-12)
    Qs = sol.y[:9].T.reshape(-1, 3, 3)
    pl = Qs @ p
    period, t0, t1, k = _turns(sol.t, pl, n)
    ok = k >= 2
    msg = "" if ok else f"fewer than two turns in {t_end:.3g} time units"
    drift = np.full(3, math.nan)
    if ok:
        s = sol.y[9:].T
        drift = (np.array([np.interp(t1, sol.t, s[:, i]) - np.interp(t0, sol.t, s[:, i])
                           for i in range(3)]) / (t1 - t0))
    bp = _period_constant(period, flow) if ok else math.nan
    return Orbit(success=ok, message=msg, period=period, bretherton=B, bretherton_period=bp,
                 residual=fit["residual"], drift=drift, times=sol.t, axis=pl, flow=flow)


def _initial(p):
    """A rotation taking the body axis ``p`` to lab x."""
    ex = np.array([1.0, 0.0, 0.0])
    v = np.cross(p, ex)
    s, c = float(np.linalg.norm(v)), float(p @ ex)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([-1.0, -1.0, 1.0])
    K = hat(v / s)
    return np.eye(3) + s * K + (1 - c) * K @ K


def _turns(t, pl, n):
    """Mean period of the unwrapped angle of ``pl`` about ``n``; first and last turn times
    and the number of turns."""
    a = np.cross(n, [1.0, 0.0, 0.0])
    if np.linalg.norm(a) < 1e-9:
        a = np.cross(n, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    phi = np.unwrap(np.arctan2(pl @ b, pl @ a))
    # monotone for a Jeffery orbit; a body that is not of revolution may wobble back a little
    turned = np.maximum.accumulate(np.abs(phi - phi[0]) / (2 * math.pi))
    k = int(math.floor(turned[-1]))
    if k < 1:
        return math.nan, math.nan, math.nan, 0
    times = [float(np.interp(j, turned, t)) for j in range(k + 1)]
    return (times[-1] - times[0]) / k, times[0], times[-1], k


def _period_constant(period, flow):
    """``|B|`` of the period in simple shear (NaN in flows that are not)."""
    rate = 2.0 * float(np.linalg.norm(flow.Omega))
    strain = float(np.linalg.norm(flow.E)) * math.sqrt(2.0)
    if not math.isclose(rate, strain, rel_tol=1e-9):
        return math.nan
    return bretherton_from_period(period, rate)
