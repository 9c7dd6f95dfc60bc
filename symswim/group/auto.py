"""Choosing the steering formulation from the request (``method="auto"``, issue 28 item 4).

What decides it
---------------
The collocation of every instant (:func:`symswim.group.steer`) sizes its mesh from the
horizon: an element spans at most ``element_rate`` over the bound of the orientation rates
(:func:`~symswim.group.steering.rate_bound`), so a horizon ``T`` needs about
``h_max_factor T rate_bound / element_rate`` elements per swimmer, each with its state
variables and equations. Measured (``docs/group.md``, A pair): 70 elements (targets +-0.5)
converge in ~15 s; 260 elements (+-2) end on ``Error_In_Step_Computation`` after 240 s or
unverified; 2600 elements (+-20) did not finish in 15 minutes. The phase formulation
(:func:`symswim.group.steer_phases`) collocates only the transients and is verified on every
one of those cases (+-2 in 12 s, +-20 in ~4 min).

The horizon is not known before solving, but it is bounded below by the time the slowest
swimmer needs at its fastest stable speed to come within ``tol``, ``T_lb = max_i (|X_i -
z0_i| - tol) / v_max,i`` (speeds over a 41 x 41 grid of constant drivings within the bounds,
equilibria only: a fraction of a second). The baselines' horizons (the meshes' actual sizes)
were about 2.9 times ``T_lb`` on the A pair (+-0.5: 1373 against 475; +-2: 5220 against
2375). The collocation is *possible* when ``T_lb`` needs at most :data:`COLLOCATION_ELEMENTS`
elements per swimmer (about 145 at the baseline's horizon, between the measured 70 that work
and 260 that do not): +-0.5 (24 elements at ``T_lb``) and +-1 (40), not +-2 (119), +-20
(1543) or the three swimmers of ``A_B_cluster`` to (+1, -2, 0) (182).

Where both are possible the phases are still better: +-0.5 with ``tol = 0.2`` (session 6,
load ~2 on 2 cores) gave T = 550.8 verified in 20 s with the phases and T = 561.2 verified
in 57 s with the collocation (N = 6). So ``auto`` runs the phases, and falls back to the
collocation only when the phases cannot start (their pulsed baseline fails:
:class:`~symswim.errors.SolverError`) and the collocation is possible.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError, SolverError
from .collocation import steer
from .maps import joint_map
from .members import Group
from .phases import steer_phases
from .steering import SteerProblem, SteerResult, rate_bound, steer_problem

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["COLLOCATION_ELEMENTS", "METHODS", "MethodChoice", "fastest_speeds",
           "choose_method", "steer_with"]

#: Largest number of collocation elements per swimmer (estimated at the horizon's lower
#: bound) for which ``auto`` takes the collocation of every instant.
COLLOCATION_ELEMENTS = 50

#: The formulations of :func:`steer_with`.
METHODS = ("auto", "collocation", "phases")


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class MethodChoice:
    """The formulation ``auto`` chose and why.

    Attributes
    ----------
    success : bool
    message : str
    method : str
        ``"phases"`` (or ``"collocation"`` when the phases are ruled out).
    fallback : str
        ``"collocation"`` when the horizon allows it (used if the phases fail to start),
        else ``""``.
    horizon : float
        ``T_lb``, the lower bound of the horizon (group units ``t_c,0``).
    elements : float
        Collocation elements per swimmer at ``T_lb``.
    limit : float
        :data:`COLLOCATION_ELEMENTS` (or the given limit).
    v_max : ndarray (n,)
        Every swimmer's fastest stable axial speed (group units).

    Examples
    --------
    >>> c = MethodChoice(success=True, message="m", method="phases", fallback="",
    ...                  horizon=3000.0, elements=150.0, limit=50.0,
    ...                  v_max=np.array([1e-3, 7e-4]))
    >>> c.as_dict()["method"], c.as_dict()["v_max"]
    ('phases', [0.001, 0.0007])
    """

    success: bool
    message: str
    method: str
    fallback: str
    horizon: float
    elements: float
    limit: float
    v_max: np.ndarray

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "method": self.method,
                "fallback": self.fallback, "horizon": self.horizon,
                "elements": self.elements, "limit": self.limit, "v_max": self.v_max.tolist()}


def fastest_speeds(group: Group, *, Ma_bounds, cos_psi_bounds, n_Ma: int = 41,
                   n_cos_psi: int = 41) -> np.ndarray:
    """Every swimmer's largest ``|v|`` over its stable equilibria on a grid of constant
    drivings within the bounds (group units; 0 for a swimmer never stable there).

    Examples
    --------
    >>> from symswim.group import load_group
    >>> v = fastest_speeds(load_group("A_pair"), Ma_bounds=(0.0, 0.0333),
    ...                    cos_psi_bounds=(-0.3, 0.3))
    >>> np.round(v * 1e4, 2).tolist()
    [9.49, 6.63]
    """
    lo, hi = (float(b) for b in Ma_bounds)
    Ma = np.linspace(max(lo, 0.02 * hi), hi, int(n_Ma))
    gm = joint_map(group, Ma, np.linspace(*cos_psi_bounds, int(n_cos_psi)), drift=False)
    v = np.fmax(np.abs(gm.v_lo), np.abs(gm.v_hi)).reshape(len(group), -1)
    return np.nan_to_num(np.nanmax(np.where(np.isfinite(v), v, -np.inf), axis=1),
                         neginf=0.0)


def choose_method(group: Group, prob: SteerProblem, *, element_rate: float = 3.0,
                  h_max_factor: float = 1.5,
                  limit: float = COLLOCATION_ELEMENTS) -> MethodChoice:
    """The formulation for a steering problem (module docstring): the phases, with the
    collocation as the fallback when the horizon's lower bound needs at most ``limit``
    elements per swimmer.

    Parameters
    ----------
    group : Group
    prob : SteerProblem
    element_rate, h_max_factor : float
        As in :func:`symswim.group.steer` (they size its mesh).
    limit : float

    Returns
    -------
    MethodChoice

    Examples
    --------
    >>> from symswim.group import load_group, steer_problem
    >>> g = load_group("A_pair")
    >>> c = choose_method(g, steer_problem(g, [0.5, -0.5], tol=0.2))
    >>> c.method, c.fallback, round(c.elements)
    ('phases', 'collocation', 24)
    >>> c = choose_method(g, steer_problem(g, [20.0, -20.0]))
    >>> c.method, c.fallback, round(c.elements)
    ('phases', '', 1543)
    """
    v = fastest_speeds(group, Ma_bounds=prob.Ma_bounds, cos_psi_bounds=prob.cos_psi_bounds)
    d = np.abs(prob.X - prob.z0) - prob.tol
    moving = d > 0
    if np.any(moving & (v <= 0)):
        lab = group.labels[int(np.argmax(moving & (v <= 0)))]
        raise InputError(f"swimmer {lab!r} has no stable driving within the bounds: it cannot "
                         "be steered")
    T_lb = float(np.max(np.where(moving, d / np.where(v > 0, v, 1.0), 0.0)))
    E = h_max_factor * T_lb * rate_bound(group, prob.Ma_bounds[1]) / element_rate
    fallback = "collocation" if E <= limit else ""
    msg = (f"auto: phases (the horizon is at least {T_lb:.4g} t_c, {E:.0f} collocation "
           f"elements per swimmer against the limit {limit:g}: collocation "
           + ("possible as the fallback)" if fallback else "ruled out)"))
    return MethodChoice(success=True, message=msg, method="phases", fallback=fallback,
                        horizon=T_lb, elements=E, limit=float(limit), v_max=v)


def steer_with(group: Group, targets: ArrayLike, *, method: str = "auto", N: int = 6,
               max_iter: int | None = None, start=None, tol: float = 0.5, Ma_bounds=None,
               cos_psi_bounds=(-1.0, 1.0)) -> SteerResult:
    """Steer with the named formulation, or as :func:`choose_method` decides (``"auto"``:
    the phases, the collocation if they cannot start and the horizon allows it); the
    result's ``method`` says which was used, and with ``auto`` its message starts with the
    reason.

    Parameters
    ----------
    group, targets, start, tol, Ma_bounds, cos_psi_bounds
        As in :func:`symswim.group.steer`.
    method : {"auto", "collocation", "phases"}
    N : int
        Control intervals of the collocation (unused by the phases).
    max_iter : int, optional
        Ipopt's iteration cap (default 200 with the collocation, 300 with the phases).

    Returns
    -------
    SteerResult

    Examples
    --------
    A solve takes seconds to minutes; the checks are cheap:

    >>> from symswim.group import load_group
    >>> steer_with(load_group("A_pair"), [2.0, -2.0], method="fastest")
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: method must be one of auto, collocation, phases; got 'fastest'
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    kw = dict(start=start, tol=tol, Ma_bounds=Ma_bounds, cos_psi_bounds=cos_psi_bounds)
    note, fallback = "", ""
    if method == "auto":
        choice = choose_method(group, steer_problem(group, targets, **kw))
        method, fallback, note = choice.method, choice.fallback, choice.message + "; "
    if method == "phases":
        try:
            res = steer_phases(group, targets, max_iter=max_iter or 300, **kw)
        except SolverError as e:
            if not fallback:
                raise
            method, note = fallback, note + f"the phases fail ({e}): collocation; "
    if method == "collocation":
        res = steer(group, targets, N=N, max_iter=max_iter or 200, **kw)
    return dataclasses.replace(res, method=method, message=note + res.message)
