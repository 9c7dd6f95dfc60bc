"""Robustness of a designed control: perturbed swimmers, the success rate on them, and the
axial speed along a control.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..cache import ObjectCache
from ..dynamics import (
    Dynamics,
    PiecewiseConstant,
    integrate,
    quaternion_rhs,
    wilson_interval,
)
from ..errors import InputError
from ..swimmer import Swimmer
from .baselines import verify, with_hold
from .endpoints import (
    Certificate,
    Endpoints,
    basin_certificate,
    endpoints,
    in_certified_region,
)

__all__ = [
    "perturbed_swimmers", "RobustnessResult", "robustness", "v_ax_history", "VaxHistory",
    "ErrorBall", "error_ball",
]


def perturbed_swimmers(swimmer: Swimmer, n: int, *, rel: float = 0.03,
                       angle_deg: float = 3.0, seed: int | np.random.SeedSequence | None = None,
                       bistable_at: tuple[float, float] | None = None) -> list[Swimmer]:
    """``n`` swimmers with ``M12``, ``M22`` multiplied entrywise by ``1 + rel * xi``
    (``xi`` standard normal; ``M22`` re-symmetrised, ``rel`` is the relative standard deviation
    of each entry) and the magnetisation turned by ``angle_deg`` (exactly) about a random axis
    perpendicular to it.

    ``bistable_at = (Ma, cos_psi)``: draw until ``n`` swimmers bistable there are found (for
    the scenarios of a robust design; at most ``20 n`` draws).

    Each copy keeps the swimmer's name, source, ``M11`` (not perturbed), metadata, alternative
    magnetisations and ``[physical]`` data (so a perturbed copy can be simulated with its
    position and in SI units); the drag blocks are dropped.

    Parameters
    ----------
    swimmer : Swimmer
    n : int
    rel : float
        Relative standard deviation of the drag entries.
    angle_deg : float
        Rotation of the magnetisation.
    seed : int, SeedSequence or None
    bistable_at : (Ma, cos_psi), optional

    Returns
    -------
    list of Swimmer
        Fewer than ``n`` if ``bistable_at`` is given and the draws ran out.

    Examples
    --------
    >>> from symswim.transition import endpoints
    >>> import math
    >>> import numpy as np
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> sws = perturbed_swimmers(A, 2, seed=1, bistable_at=(0.015, 0.01))
    >>> len(sws), [endpoints(s, Ma=0.015, cos_psi=0.01).equilibria.stable_count for s in sws]
    (2, [2, 2])
    >>> m = perturbed_swimmers(A, 1, seed=0)[0].magnetisation
    >>> round(math.degrees(math.acos(float(np.dot(m, A.magnetisation)))), 9)
    3.0

    A copy keeps the name, ``M11`` and the physical data:

    >>> from symswim.swimmer import Physical
    >>> Ap = A.with_physical(Physical(length=10e-6, moment=1e-12))
    >>> s = perturbed_swimmers(Ap, 1, seed=0)[0]
    >>> s.name, bool(np.array_equal(s.M11, A.M11)), s.physical == Ap.physical, s.drag
    ('A', True, True, None)
    """
    if bistable_at is not None:
        out, k = [], 0
        rng_seed = np.random.SeedSequence(seed)
        while len(out) < int(n) and k < 20 * int(n):
            s = perturbed_swimmers(swimmer, 1, rel=rel, angle_deg=angle_deg,
                                   seed=rng_seed.spawn(1)[0])[0]
            k += 1
            try:
                endpoints(s, Ma=bistable_at[0], cos_psi=bistable_at[1])
            except InputError:
                continue
            out.append(s)
        return out
    rng = np.random.default_rng(seed)
    M12 = np.asarray(swimmer.M12, dtype=float)
    M22 = np.asarray(swimmer.M22, dtype=float)
    m = np.asarray(swimmer.magnetisation, dtype=float)
    out = []
    for _ in range(int(n)):
        A = M12 * (1 + rel * rng.standard_normal((3, 3)))
        E = rng.standard_normal((3, 3))
        B = M22 * (1 + rel * 0.5 * (E + E.T))
        a = rng.standard_normal(3)
        a -= a.dot(m) * m / m.dot(m)
        a /= np.linalg.norm(a)
        ang = math.radians(angle_deg)
        mp = math.cos(ang) * m / np.linalg.norm(m) + math.sin(ang) * a
        out.append(_perturbed_copy(swimmer, A, B, mp))
    return out


def _perturbed_copy(swimmer: Swimmer, M12: np.ndarray, M22: np.ndarray,
                    magnetisation: np.ndarray) -> Swimmer:
    """``swimmer`` with the perturbed blocks and magnetisation (validated as in
    :meth:`Swimmer.from_mobility`), keeping what the perturbation does not touch: the name,
    the source, ``M11``, the metadata, the alternative magnetisations and the ``[physical]``
    data; the drag blocks as given are dropped (they are no longer the mobility's)."""
    s = Swimmer.from_mobility(M12, M22, magnetisation, name=swimmer.name, source=swimmer.source,
                              magnetisations=swimmer.magnetisations, metadata=swimmer.metadata)
    return dataclasses.replace(s, M11=swimmer.M11, physical=swimmer.physical)


@dataclasses.dataclass(frozen=True, eq=False)
class RobustnessResult:
    """Success of one control on perturbed swimmers.

    Attributes
    ----------
    success : bool
        Some perturbed swimmer was bistable at ``(Ma0, cos psi0)`` (so the rate is defined).
    message : str
        ``"k/n landed ..."``.
    n : int
        Perturbed swimmers tried.
    n_bistable : int
        Those still bistable at ``(Ma0, cos psi0)`` (the others are skipped).
    successes : int
    rate : float
        ``successes / n_bistable``.
    ci : (float, float)
        95% Wilson interval.
    rel, angle_deg : float
    seed : int or None

    Examples
    --------
    Returned by :func:`robustness` (see there); on the nominal swimmer itself:

    >>> from symswim import load_swimmer
    >>> from symswim.dynamics import PiecewiseConstant
    >>> A = load_swimmer("A")
    >>> r = robustness(A, PiecewiseConstant([0.0, 40.0], [0.015], [1.0]), Ma=0.015,
    ...                cos_psi=0.01, to="faster", swimmers=[A])
    >>> r.n, r.successes, r.rate, r.rel, r.success
    (1, 1, 1.0, 0.03, True)
    >>> r.message
    '1/1 bistable perturbed swimmers landed (1 tried; rel 0.03, 3 deg)'
    >>> r.as_dict()["ci"] == list(r.ci)
    True
    """

    success: bool
    message: str
    n: int
    n_bistable: int
    successes: int
    rate: float
    ci: tuple
    rel: float
    angle_deg: float
    seed: object

    def as_dict(self) -> dict:
        """JSON-ready: every field (``ci`` as a list; ``seed`` only if an int or None)."""
        return {"success": self.success, "message": self.message, "n": self.n,
                "n_bistable": self.n_bistable, "successes": self.successes, "rate": self.rate,
                "ci": list(self.ci), "rel": self.rel, "angle_deg": self.angle_deg,
                "seed": self.seed if self.seed is None or isinstance(self.seed, int) else
                str(self.seed)}


def robustness(swimmer: Swimmer, control: PiecewiseConstant, *, Ma: float, cos_psi: float,
               to: str, n: int = 20, rel: float = 0.03, angle_deg: float = 3.0,
               seed: int | None = 0,
               swimmers: Sequence[Swimmer] | None = None) -> RobustnessResult:
    """Apply ``control`` to ``n`` perturbed swimmers (:func:`perturbed_swimmers`) starting at
    their own source equilibrium (the one matching the nominal source by ``|v_ax|`` order);
    count those settling on their target.

    Parameters
    ----------
    swimmer : Swimmer
        The nominal swimmer.
    control : PiecewiseConstant
    Ma, cos_psi : float
    to : {"faster", "slower"}
    n : int
    rel, angle_deg : float
        As in :func:`perturbed_swimmers`.
    seed : int or None
    swimmers : sequence of Swimmer, optional
        Use these instead of drawing.

    Returns
    -------
    RobustnessResult

    Examples
    --------
    The 40-long jump on four perturbed copies of A (one is no longer bistable; the jump, just
    long enough for A itself, lands none of the others):

    >>> from symswim import load_swimmer
    >>> from symswim.dynamics import PiecewiseConstant
    >>> r = robustness(load_swimmer("A"), PiecewiseConstant([0.0, 40.0], [0.015], [1.0]),
    ...                Ma=0.015, cos_psi=0.01, to="faster", n=4, seed=0)
    >>> r.n, r.n_bistable, r.successes, round(r.rate, 4), [round(x, 4) for x in r.ci]
    (4, 3, 0, 0.0, [0.0, 0.5615])
    """
    sws = perturbed_swimmers(swimmer, n, rel=rel, angle_deg=angle_deg, seed=seed) \
        if swimmers is None else list(swimmers)
    nb = ok = 0
    for s in sws:
        try:
            e = endpoints(s, Ma=Ma, cos_psi=cos_psi, to=to)
        except InputError:
            continue
        nb += 1
        ok += int(verify(s, control, e).verified)
    lo, hi = wilson_interval(ok, max(nb, 1))
    msg = (f"{ok}/{nb} bistable perturbed swimmers landed ({len(sws)} tried; rel {rel:g}, "
           f"{angle_deg:g} deg)" if nb else f"none of {len(sws)} perturbed swimmers is "
           "bistable at the operating point")
    return RobustnessResult(success=nb > 0, message=msg, n=len(sws), n_bistable=nb,
                            successes=ok,
                            rate=ok / nb if nb else float("nan"), ci=(float(lo), float(hi)),
                            rel=float(rel), angle_deg=float(angle_deg), seed=seed)


class VaxHistory(NamedTuple):
    """What :func:`v_ax_history` returns: times ``t`` (n,), orientations ``q`` (n, 4) and the
    axial speed ``v_ax`` (n,).

    Examples
    --------
    >>> import numpy as np
    >>> h = VaxHistory(t=np.zeros(2), q=np.zeros((2, 4)), v_ax=np.ones(2))
    >>> h.v_ax.tolist()
    [1.0, 1.0]
    """

    t: np.ndarray
    q: np.ndarray
    v_ax: np.ndarray


def v_ax_history(swimmer: Swimmer, control: PiecewiseConstant, ends: Endpoints, *, hold: float,
                 n_out: int = 600) -> VaxHistory:
    """``(t, q, v_ax)`` along ``control`` followed by ``hold``: ``v_ax = e_z . dx/dt`` (lab
    frame, the instantaneous axial velocity; equals the equilibrium's ``v_ax`` at rest).

    Parameters
    ----------
    swimmer : Swimmer
    control : PiecewiseConstant
    ends : Endpoints
        Start (the source) and the operating point held after the control.
    hold : float
    n_out : int
        Equally spaced output times.

    Returns
    -------
    VaxHistory
        ``t`` (n_out,), ``q`` (n_out, 4), ``v_ax`` (n_out,).

    Examples
    --------
    After the 40-long jump the speed settles on the target's:

    >>> from symswim.transition import endpoints
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> e = endpoints(A, Ma=0.015, cos_psi=0.01)
    >>> from symswim.dynamics import PiecewiseConstant
    >>> t, q, v = v_ax_history(A, PiecewiseConstant([0.0, 40.0], [0.015], [1.0]), e, hold=6000.0,
    ...                        n_out=50)
    >>> t.shape, q.shape, round(float(t[-1]), 6)
    ((50,), (50, 4), 6040.0)
    >>> round(float(v[-1]) * 1e4, 4), round(e.target.v_ax * 1e4, 4)
    (4.1756, 4.1756)
    """
    full = with_hold(control, ends, hold=hold)
    t_end = float(full.t[-1])
    tev = np.linspace(0.0, t_end, n_out)
    r = integrate(swimmer, ends.source.quaternion, Ma=full, cos_psi=None, t_end=t_end,
                  t_eval=tev, position=False, rtol=1e-8, atol=1e-10)
    q = r.q[0]
    _, cp = full(tev)
    dyn = Dynamics(swimmer)
    v = dyn.lab_velocity_numpy(q.T, cp, np.zeros_like(tev))[2]
    return VaxHistory(r.t, q, v)


@dataclasses.dataclass(frozen=True, eq=False)
class ErrorBall:
    """Sampled models of a model-error ball at an operating point, each with its own endpoints
    and certified region: the robust terminal set of the closed loop
    (:class:`symswim.feedback.ShrinkingHorizonMPC`'s ``robust``).

    An orientation ``q`` is *robustly landing* (:meth:`lands`) if every sampled model, held
    at the operating point ``(Ma0, cos psi0)`` from ``q`` for ``settle``, ends inside its *own*
    certified region (:func:`~symswim.transition.basin_certificate` of its own target, at
    ``fraction`` of its level): a sublevel set of a Lyapunov function of that model, so it
    then converges to its own target branch. The models are drawn by
    :func:`perturbed_swimmers` with their own seed, not the simulated swimmers'.

    Attributes
    ----------
    swimmers : tuple of Swimmer
        The nominal swimmer first, then the sampled perturbed ones (bistable at the point).
    ends : tuple of Endpoints
    certs : tuple of Certificate
    rel, angle_deg : float
        The ball (:func:`perturbed_swimmers`).
    seed : int or None

    Examples
    --------
    Built by :func:`error_ball` (see there).
    """

    swimmers: tuple
    ends: tuple
    certs: tuple
    rel: float
    angle_deg: float
    seed: object

    @property
    def success(self) -> bool:
        """Some model (at least the nominal one) is bistable with a certified target."""
        return len(self.swimmers) > 0

    @property
    def message(self) -> str:
        """The number of models and the ball."""
        return (f"{len(self.swimmers)} models (the nominal and {len(self.swimmers) - 1} "
                f"sampled at rel {self.rel:g}, {self.angle_deg:g} deg) with their own "
                "certified regions")

    def as_dict(self) -> dict:
        """JSON-ready summary (the certificates' levels, not the models)."""
        return {"success": self.success, "message": self.message,
                "models": len(self.swimmers), "rel": self.rel, "angle_deg": self.angle_deg,
                "seed": self.seed if self.seed is None or isinstance(self.seed, int) else
                str(self.seed), "rho": [float(c.rho) for c in self.certs]}

    def integrator(self) -> ca.Function:
        """CasADi integrator (CVODES) of every model's orientation at once: the models'
        right-hand sides (:func:`symswim.dynamics.quaternion_rhs`) stacked, on ``[0, 1]`` with
        parameters ``p = (Ma, cos psi, duration)`` (time scaled by the duration); built once
        per ball."""
        def build():
            x, p = ca.SX.sym("x", 4 * len(self.swimmers)), ca.SX.sym("p", 3)
            f = [quaternion_rhs(s)(x[4 * k:4 * k + 4], p[0], p[1])
                 for k, s in enumerate(self.swimmers)]
            return ca.integrator("error_ball", "cvodes",
                                 {"x": x, "p": p, "ode": p[2] * ca.vertcat(*f)}, 0.0, 1.0,
                                 dict(_BALL_TOL))
        return _BALL_INTEGRATORS.get(self, "cvodes", build)

    def final_orientations(self, q: ArrayLike, *, settle: float,
                           control: PiecewiseConstant | None = None) -> np.ndarray:
        """Every model's orientation (rows, unit, ``q4 >= 0``) after ``control`` (if given)
        from ``q`` and then ``settle`` at the operating point (:meth:`integrator`)."""
        F, n = self.integrator(), len(self.swimmers)
        q = np.asarray(q, dtype=float)
        x = np.tile(q / np.linalg.norm(q), n)
        e = self.ends[0]
        pieces = [] if control is None else [
            (float(b - a), float(M), float(C))
            for a, b, M, C in zip(control.t[:-1], control.t[1:], control.Ma, control.cos_psi)]
        for dur, M, C in pieces + [(float(settle), e.Ma, e.cos_psi)]:
            if dur > 0:
                x = np.asarray(F(x0=x, p=[M, C, dur])["xf"], dtype=float).ravel()
        Q = x.reshape(n, 4)
        Q /= np.linalg.norm(Q, axis=1, keepdims=True)
        return Q * np.where(Q[:, 3:] < 0, -1.0, 1.0)

    def lands(self, q: ArrayLike, *, settle: float, fraction: float = 1.0,
              control: PiecewiseConstant | None = None) -> bool:
        """Whether every model, driven from ``q`` by ``control`` (if given) and then held at
        the operating point for ``settle``, ends in ``fraction`` of its own certified region.

        Without a control, ``q`` inside that region of every model lands without simulation
        (each region is a sublevel set on which its model's Lyapunov function decreases).
        """
        if control is None and all(in_certified_region(c, q, fraction=fraction)
                                   for c in self.certs):
            return True
        Q = self.final_orientations(q, settle=settle, control=control)
        return all(bool(in_certified_region(c, Qk, fraction=fraction))
                   for c, Qk in zip(self.certs, Q))


#: The integrator of each ball (:meth:`ErrorBall.integrator`).
_BALL_INTEGRATORS = ObjectCache()
#: CVODES tolerances of :meth:`ErrorBall.integrator` (a landing test, as the dwell guesses').
_BALL_TOL = dict(reltol=1e-6, abstol=1e-9)


def error_ball(swimmer: Swimmer, *, Ma: float, cos_psi: float, to: str, n: int = 8,
               rel: float = 0.03, angle_deg: float = 3.0,
               seed: int | None = 12345) -> ErrorBall:
    """The nominal swimmer and ``n`` perturbed ones bistable at ``(Ma, cos_psi)``
    (:func:`perturbed_swimmers` with ``bistable_at``), each with its endpoints and the
    certificate of its own target (:func:`~symswim.transition.basin_certificate`).

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : float
    to : {"faster", "slower"}
    n : int
        Sampled models besides the nominal one (``0``: the nominal one only).
    rel, angle_deg : float
        The ball.
    seed : int or None
        Of the samples (default 12345: not the seeds the closed-loop studies draw their
        simulated swimmers with).

    Returns
    -------
    ErrorBall

    Examples
    --------
    A's ball at 3 %, 3 degrees: the nominal target lands every model, the source none:

    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> ball = error_ball(A, Ma=0.015, cos_psi=0.01, to="faster", n=3)
    >>> len(ball.swimmers), ball.success, ball.as_dict()["models"]
    (4, True, 4)
    >>> e = ball.ends[0]
    >>> ball.lands(e.target.quaternion, settle=500.0), ball.lands(e.source.quaternion, settle=500.0)
    (True, False)

    From the source, a 40-long push at ``(0.015, 1)`` (the jump of
    :func:`~symswim.transition.robustness`) lands A but not every model of the ball:

    >>> from symswim.dynamics import PiecewiseConstant
    >>> jump = PiecewiseConstant([0.0, 40.0], [0.015], [1.0])
    >>> ball.lands(e.source.quaternion, settle=900.0, control=jump)
    False
    """
    sws = [swimmer] + (perturbed_swimmers(swimmer, int(n), rel=rel, angle_deg=angle_deg,
                                          seed=seed, bistable_at=(Ma, cos_psi))
                       if n > 0 else [])
    ends = [endpoints(s, Ma=Ma, cos_psi=cos_psi, to=to) for s in sws]
    certs: list[Certificate] = [basin_certificate(s, e.target) for s, e in zip(sws, ends)]
    return ErrorBall(swimmers=tuple(sws), ends=tuple(ends), certs=tuple(certs), rel=float(rel),
                     angle_deg=float(angle_deg), seed=seed)
