"""Verification of a navigation plan on the full lab-frame model.

The plan's field (a :class:`~symswim.navigation.field.MovingAxisField`: the axis path of the
plan, the driving of its branch) is the one :func:`~symswim.navigation.export.to_protocol`
exports. It is simulated with :func:`~symswim.navigation.model.simulate_moving_axis` from the
start position, the body on the branch's relative equilibrium for the start axis; the plan is
*verified* when the simulated end lies within the tolerance of the target, the clearance is
kept at every output (``outputs`` per control interval) and the swimmer stays on its branch:
at every field period the orientation ``Q = R^T G`` stays within
:func:`~symswim.navigation.reduced.branch_threshold` of the branch's equilibrium (a stable
orbit at the safe rate lies much closer; another branch lies farther).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..dynamics import quaternion_distance
from ..linalg import quat_to_rot
from .field import MovingAxisField
from .model import MovingAxisModel, field_orientation, lab_orientation, simulate_moving_axis
from .obstacles import Obstacles
from .reduced import branch_threshold

__all__ = ["Verification", "verify_field"]


@dataclasses.dataclass(frozen=True, eq=False)
class Verification:
    """The full-model check of a plan.

    Attributes
    ----------
    success : bool
        All three checks passed (and the integration succeeded).
    message : str
    x_final : ndarray (3,)
    miss : float
        ``|x_final - target|``.
    min_clearance : float
        Smallest signed clearance over the simulated path (inf without obstacles).
    branch_distance : float
        Largest distance of ``Q`` to the equilibrium at the field periods.
    branch_threshold : float
    t : ndarray, x : ndarray (T, 3)
        The simulated path.
    gap_min : float or None
        With a wall that measures it (``gap(x, R)``): the smallest gap between the body and
        the wall at the outputs (verified only when positive: the body stays above contact).
    """

    success: bool
    message: str
    x_final: np.ndarray
    miss: float
    min_clearance: float
    branch_distance: float
    branch_threshold: float
    t: np.ndarray
    x: np.ndarray
    gap_min: float | None = None

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message,
                "x_final": self.x_final.tolist(), "miss": self.miss,
                "min_clearance": self.min_clearance, "branch_distance": self.branch_distance,
                "branch_threshold": self.branch_threshold, "gap_min": self.gap_min}


def verify_field(swimmer, field: MovingAxisField, equilibrium, *, start, target, T: float,
                 tol: float, obstacles: Obstacles, outputs: int = 400,
                 rtol: float = 1e-8, atol: float = 1e-10, flow=None,
                 wall=None, reference=None) -> Verification:
    """Simulate ``field`` on the full model for ``T`` and check the plan (module docstring);
    with a ``flow`` and a ``wall`` (:mod:`symswim.environment`) the full model carries them,
    and a wall with ``gap(x, R)`` must keep a positive gap. ``reference(x)``, when given, is
    the field-frame orientation the swimmer starts on and is checked against at the position
    ``x`` (default ``equilibrium``'s everywhere; along a floor the periodic response's at the
    height, :meth:`~symswim.navigation.floor.FloorModel.reference`).

    Examples
    --------
    A straight run along a fixed axis reaches a target 0.1 ahead (within the helix of radius
    ``eq.radius`` that the reference point runs on about its mean path, 0.015 here):

    >>> from symswim import load_swimmer, solve
    >>> from symswim.navigation.field import AxisPath
    >>> A = load_swimmer("A")
    >>> eq = solve(A, Ma=0.026, cos_psi=0.0).stable[1]
    >>> f = MovingAxisField(AxisPath.fixed(), Ma=eq.Ma, cos_psi=eq.cos_psi)
    >>> v = verify_field(A, f, eq, start=[0, 0, 0], target=[0, 0, 0.1], T=0.1 / eq.v_ax,
    ...                  tol=0.05, obstacles=Obstacles(), outputs=10)
    >>> v.success, bool(v.miss < 2 * eq.radius)
    (True, True)
    """
    model = MovingAxisModel(swimmer, flow=flow, wall=wall)
    Ma = float(equilibrium.Ma)
    per = max(1, int(math.ceil(T * Ma / (2 * math.pi))))
    t_eval = np.union1d(np.linspace(0.0, T, int(outputs) + 1),
                        np.minimum(np.arange(per + 1) * 2 * math.pi / Ma, T))
    if reference is None:
        def reference(x):
            return equilibrium.quaternion
    run = simulate_moving_axis(model, field, t_end=T, t_eval=t_eval, x0=start,
                               q0=lab_orientation(reference(start), field), rtol=rtol,
                               atol=atol)
    period_idx = np.searchsorted(run.t, np.minimum(np.arange(per + 1) * 2 * math.pi / Ma, T))
    period_idx = period_idx[period_idx < run.t.size]
    dist = max(float(quaternion_distance(np.array([field_orientation(run.q[k], field,
                                                                     run.t[k])]),
                                         reference(run.x[k]))[0]) for k in period_idx)
    thr = branch_threshold(swimmer, equilibrium)
    x_final = run.x[-1]
    miss = float(np.linalg.norm(x_final - np.asarray(target, float)))
    cl = float(obstacles.clearance_at(run.x).min())
    checks = [(run.success, run.message),
              (miss <= tol, f"end {miss:.4g} from the target (tol {tol:.4g})"),
              (cl >= obstacles.clearance * (1 - 1e-9) or math.isinf(cl),
               f"clearance {cl:.4g} (required {obstacles.clearance:.4g})"),
              (dist <= thr, f"distance to the branch {dist:.3g} (threshold {thr:.3g})")]
    gap = _gap_min(wall, run) if run.success else None
    if gap is not None:
        checks.append((gap > 0, f"smallest gap to the wall {gap:.3g}"))
    failed = [m for ok, m in checks if not ok]
    msg = ("verified: " + "; ".join(m for _, m in checks[1:])) if not failed else \
        "not verified: " + "; ".join(failed)
    return Verification(not failed, msg, x_final, miss, cl, dist, thr, run.t, run.x, gap)


def _gap_min(wall, run):
    """The smallest gap of the run's outputs to a wall that measures it, else None."""
    if not callable(getattr(wall, "gap", None)):
        return None
    return float(min(wall.gap(x, quat_to_rot(q)) for x, q in zip(run.x, run.q)))
