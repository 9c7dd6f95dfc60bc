"""Robustness of a steering control: applied unchanged to perturbed groups (3 % on the
mobility blocks, the magnetisation turned by 3 deg) and under thermal noise (Langevin dynamics
of :mod:`symswim.noise`, each swimmer at its own Langevin number)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..noise import Model, default_dt
from ..swimmer import Swimmer
from .members import Group
from .simulation import simulate_group
from .steering import SteerResult

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["perturbed_group", "GroupRobustness", "steering_robustness", "perturbed",
           "langevin_numbers", "NoisyRobustness", "noisy_robustness"]


def perturbed(swimmer: Swimmer, rng: np.random.Generator, *, rel: float = 0.03,
              angle_deg: float = 3.0) -> Swimmer:
    """One perturbed copy: ``M12``, ``M22`` entrywise times ``1 + rel xi`` (``M22``
    re-symmetrised), the magnetisation turned by exactly ``angle_deg`` about a random axis
    perpendicular to it (the perturbation of :func:`symswim.transition.perturbed_swimmers`).
    ``M11`` (which the deterministic dynamics do not use; the thermal noise does) is kept
    when the perturbed 6 x 6 mobility is still positive definite.

    Parameters
    ----------
    swimmer : Swimmer
    rng : numpy.random.Generator
    rel : float
        Relative size of the entrywise perturbations.
    angle_deg : float
        Angle by which the magnetisation is turned.

    Returns
    -------
    Swimmer
        Named ``swimmer.name + "~"``.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> B = perturbed(A, np.random.default_rng(0))
    >>> B.name, round(float(np.degrees(np.arccos(A.magnetisation @ B.magnetisation))), 6)
    ('A~', 3.0)
    """
    M12 = np.asarray(swimmer.M12) * (1 + rel * rng.standard_normal((3, 3)))
    E = rng.standard_normal((3, 3))
    M22 = np.asarray(swimmer.M22) * (1 + rel * 0.5 * (E + E.T))
    m = np.asarray(swimmer.magnetisation)
    a = rng.standard_normal(3)
    a -= a.dot(m) * m
    a /= np.linalg.norm(a)
    ang = math.radians(angle_deg)
    m1 = math.cos(ang) * m + math.sin(ang) * a
    if swimmer.M11 is not None:
        try:
            return Swimmer.from_mobility(M12, M22, m1, M11=swimmer.M11,
                                         name=swimmer.name + "~", source="perturbed")
        except InputError:          # the perturbed 6 x 6 mobility is not positive definite
            pass
    return Swimmer.from_mobility(M12, M22, m1, name=swimmer.name + "~", source="perturbed")


def perturbed_group(group: Group, rng: np.random.Generator, *, rel: float = 0.03,
                    angle_deg: float = 3.0) -> Group:
    """The group with every swimmer :func:`perturbed` (same labels and scalings).

    Examples
    --------
    >>> from symswim.group import load_group
    >>> g = perturbed_group(load_group("A_pair"), np.random.default_rng(0))
    >>> [m.swimmer.name for m in g.members], g.labels
    (['A~', 'A~'], ['A1', 'A2'])
    """
    members = tuple(dataclasses.replace(m, swimmer=perturbed(m.swimmer, rng, rel=rel,
                                                             angle_deg=angle_deg))
                    for m in group.members)
    return dataclasses.replace(group, members=members)


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class GroupRobustness:
    """Success of one steering control on perturbed groups.

    ``errors`` (trials, n): ``|z_i(T) - X_i|`` (``l_0``); ``success_rate``: fraction of
    trials with every swimmer within ``tol``; ``tol``, ``rel``, ``angle_deg``.

    Examples
    --------
    >>> import numpy as np
    >>> from symswim.group import GroupRobustness
    >>> r = GroupRobustness(success=True, message="hand-made", trials=2, success_rate=0.5,
    ...                     errors=np.array([[0.1, 0.2], [0.3, 0.9]]), tol=0.5, rel=0.03,
    ...                     angle_deg=3.0)
    >>> d = r.as_dict()
    >>> d["median_error"], d["max_error"]
    (0.25, 0.9)
    """

    success: bool
    message: str
    trials: int
    success_rate: float
    errors: np.ndarray
    tol: float
    rel: float
    angle_deg: float

    def as_dict(self) -> dict:
        return {"trials": self.trials, "success_rate": self.success_rate,
                "errors": self.errors.tolist(), "tol": self.tol, "rel": self.rel,
                "angle_deg": self.angle_deg, "median_error": float(np.median(self.errors)),
                "max_error": float(np.max(self.errors))}


def steering_robustness(group: Group, result: SteerResult, *, trials: int = 10,
                        seed: int | Sequence[int] = 0,
                        rel: float = 0.03, angle_deg: float = 3.0) -> GroupRobustness:
    """Apply ``result``'s control unchanged to ``trials`` perturbed groups (every swimmer
    perturbed independently, same start orientations) and simulate.

    Parameters
    ----------
    group : Group
    result : SteerResult
        Its ``t``, ``Ma``, ``cos_psi``, ``q0``, ``z0``, ``targets`` and ``tol`` are used.
    trials : int
    seed : int or seed sequence
        Seed of :func:`numpy.random.default_rng`.
    rel, angle_deg : float
        Size of the perturbations (:func:`perturbed`).

    Returns
    -------
    GroupRobustness

    Notes
    -----
    On a real steering control (thousands of ``t_c``) this takes seconds; the example uses
    a hand-made result holding one driving for 400 ``t_c``.

    Examples
    --------
    >>> from symswim.group import load_group, start_states
    >>> g = load_group("A_pair")
    >>> q0 = start_states(g, Ma=0.009, cos_psi=0.0)
    >>> res = SteerResult(success=True, message="hand-made", T=400.0, t=np.array([0.0, 400.0]),
    ...                   Ma=np.array([0.02]), cos_psi=np.array([0.0]), verified=True,
    ...                   x_final=np.zeros(2), x_ocp=np.zeros(2), targets=np.zeros(2),
    ...                   z0=np.zeros(2), q0=q0, tol=0.5, baselines={}, baseline_T=400.0,
    ...                   solve_time=0.0, iterations=0, start=(0.009, 0.0), labels=g.labels)
    >>> rob = steering_robustness(g, res, trials=2)
    >>> rob.success_rate, np.round(rob.errors, 2).tolist()
    (1.0, [[0.18, 0.2], [0.19, 0.21]])
    """
    rng = np.random.default_rng(seed)
    errs = np.zeros((int(trials), len(group)))
    for k in range(int(trials)):
        g = perturbed_group(group, rng, rel=rel, angle_deg=angle_deg)
        sim = simulate_group(g, result.t, result.Ma, result.cos_psi, result.q0, z0=result.z0,
                             t_eval=result.t[-1:], rtol=1e-8, atol=1e-10)
        errs[k] = np.abs(sim.z_final - result.targets)
    ok = np.all(errs <= result.tol, axis=1)
    return GroupRobustness(success=True, message="ok", trials=int(trials),
                           success_rate=float(np.mean(ok)), errors=errs, tol=result.tol,
                           rel=rel, angle_deg=angle_deg)


# ----------------------------------------------------------------------------------------
# robustness under thermal noise (symswim.noise)
# ----------------------------------------------------------------------------------------
def langevin_numbers(group: Group, xi: float) -> np.ndarray:
    """Each swimmer's Langevin number ``xi_i = |m_i| B / (k_B T)`` from the reference's
    ``xi`` (same field and temperature: ``xi_i = xi |m_i| / |m_0|`` with physical data; the
    same ``xi`` for all without, as the swimmers then share one scaling).

    Parameters
    ----------
    group : Group
    xi : float
        The reference swimmer's Langevin number (``> 0``).

    Returns
    -------
    ndarray (n,)

    Raises
    ------
    symswim.errors.InputError
        ``xi <= 0`` or NaN.

    Examples
    --------
    >>> from symswim.group import load_group
    >>> langevin_numbers(load_group("A_pair"), 50.0).tolist()
    [50.0, 50.0]
    >>> langevin_numbers(load_group("A_pair"), 0.0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: the Langevin number must be > 0, got 0.0
    """
    xi = float(xi)
    if not (xi > 0) or math.isnan(xi):
        raise InputError(f"the Langevin number must be > 0, got {xi}")
    if not group.physical:
        return np.full(len(group), xi)
    m0 = group.members[0].swimmer.physical.moment
    return np.array([xi * m.swimmer.physical.moment / m0 for m in group.members])


def _noisy_member(member, xi, t, Ma, cp, q0, z0, trials, rng, dt_factor):
    """End positions (group units) of ``trials`` Langevin trajectories of one swimmer under
    the piecewise-constant control (geometric Heun of :class:`symswim.noise.Model`, own
    units; step ``dt_factor`` times :func:`symswim.noise.default_dt` at the leg's
    driving)."""
    model = Model(member.swimmer, xi)
    r = member.ratio
    q = np.tile(np.asarray(q0, dtype=float)[:, None], (1, trials))
    x = np.zeros((3, trials))
    x[2] = z0 / member.length_ratio
    phase = np.zeros(trials)
    for k in range(Ma.size):
        dur = (t[k + 1] - t[k]) / r
        steps = max(1, int(math.ceil(dur / (dt_factor * default_dt(model, r * Ma[k])))))
        h = dur / steps
        for _ in range(steps):
            Z = rng.standard_normal((model.n_noise, trials))
            q, x, phase, _, _ = model.step(q, x, phase, h, Z, r * Ma[k], cp[k])
    return x[2] * member.length_ratio


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class NoisyRobustness:
    """Success of one steering control under thermal noise.

    ``langevin`` (K,): the reference swimmer's Langevin numbers ``xi = |m| B/(k_B T)``
    (``inf``: no noise, the same Heun scheme); ``z_final`` (K, trials, n) end positions;
    ``success_rate`` (K,): fraction of trials with every swimmer within ``tol``;
    ``mean_error`` (K, n) of ``|z_i(T) - X_i|``; ``dt_factor`` the step relative to
    :func:`symswim.noise.default_dt`.

    Examples
    --------
    >>> import numpy as np
    >>> from symswim.group import NoisyRobustness
    >>> r = NoisyRobustness(success=True, message="hand-made",
    ...                     langevin=np.array([100.0, np.inf]), trials=2,
    ...                     z_final=np.zeros((2, 2, 2)), success_rate=np.array([0.5, 1.0]),
    ...                     mean_error=np.zeros((2, 2)), tol=0.5, seed=0, dt_factor=1.0)
    >>> r.as_dict()["langevin"], r.as_dict()["success_rate"]
    ([100.0, None], [0.5, 1.0])
    """

    success: bool
    message: str
    langevin: np.ndarray
    trials: int
    z_final: np.ndarray
    success_rate: np.ndarray
    mean_error: np.ndarray
    tol: float
    seed: int
    dt_factor: float

    def as_dict(self) -> dict:
        return {"langevin": [None if math.isinf(x) else x for x in self.langevin.tolist()],
                "trials": self.trials, "success_rate": self.success_rate.tolist(),
                "mean_error": self.mean_error.tolist(), "tol": self.tol, "seed": self.seed,
                "dt_factor": self.dt_factor}


def noisy_robustness(group: Group, result: SteerResult, langevin: ArrayLike, *,
                     trials: int = 20, seed: int = 0,
                     dt_factor: float = 1.0) -> NoisyRobustness:
    """Apply ``result``'s control (``t``, ``Ma``, ``cos_psi``, ``q0``, ``z0``, ``targets``,
    ``tol``) unchanged to ``trials`` noisy copies of every swimmer for each Langevin number
    in ``langevin`` (:func:`langevin_numbers` converts it to each swimmer's; ``inf`` is the
    deterministic limit of the same scheme) and report how many end within ``tol``. The
    noise of one ``(seed, xi)`` is the same whatever the other Langevin numbers.

    Parameters
    ----------
    group : Group
    result : SteerResult or similar
        Anything with the attributes listed above.
    langevin : float or sequence of float
        Reference Langevin numbers (``inf`` allowed).
    trials : int
    seed : int
    dt_factor : float
        Step relative to :func:`symswim.noise.default_dt`.

    Returns
    -------
    NoisyRobustness

    Raises
    ------
    symswim.errors.InputError
        ``trials < 1``, ``dt_factor <= 0`` or a Langevin number ``<= 0``.

    Notes
    -----
    On a real steering control this takes seconds to minutes; the example holds one driving
    for 400 ``t_c`` with two trials.

    Examples
    --------
    >>> from symswim.group import load_group, start_states
    >>> g = load_group("A_pair")
    >>> q0 = start_states(g, Ma=0.009, cos_psi=0.0)
    >>> res = SteerResult(success=True, message="hand-made", T=400.0, t=np.array([0.0, 400.0]),
    ...                   Ma=np.array([0.02]), cos_psi=np.array([0.0]), verified=True,
    ...                   x_final=np.zeros(2), x_ocp=np.zeros(2), targets=np.zeros(2),
    ...                   z0=np.zeros(2), q0=q0, tol=0.5, baselines={}, baseline_T=400.0,
    ...                   solve_time=0.0, iterations=0, start=(0.009, 0.0), labels=g.labels)
    >>> nr = noisy_robustness(g, res, [100.0, np.inf], trials=2)
    >>> nr.success_rate.tolist(), np.round(nr.mean_error, 2).tolist()
    ([0.5, 1.0], [[0.05, 0.51], [0.19, 0.2]])
    >>> noisy_robustness(g, res, [100.0], trials=0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: trials must be >= 1
    """
    xis = np.atleast_1d(np.asarray(langevin, dtype=float))
    if int(trials) < 1:
        raise InputError("trials must be >= 1")
    if not (dt_factor > 0 and math.isfinite(dt_factor)):
        raise InputError(f"dt_factor must be > 0, got {dt_factor}")
    t, Ma, cp = (np.asarray(a, dtype=float) for a in (result.t, result.Ma, result.cos_psi))
    q0, z0 = np.asarray(result.q0, dtype=float), np.asarray(result.z0, dtype=float)
    X = np.asarray(result.targets, dtype=float)
    Z = np.zeros((xis.size, int(trials), len(group)))
    for a, xi in enumerate(xis):
        # the stream depends on (seed, xi), not on xi's place in the list
        rng = np.random.default_rng([int(seed), int(np.float64(xi).view(np.uint64))])
        for i, (m, xi_i) in enumerate(zip(group.members, langevin_numbers(group, xi))):
            Z[a, :, i] = _noisy_member(m, xi_i, t, Ma, cp, q0[i], z0[i], int(trials), rng,
                                       dt_factor)
    err = np.abs(Z - X)
    rate = np.mean(np.all(err <= result.tol, axis=2), axis=1)
    return NoisyRobustness(success=True, message="ok", langevin=xis, trials=int(trials),
                           z_final=Z, success_rate=rate, mean_error=err.mean(axis=1),
                           tol=float(result.tol), seed=int(seed), dt_factor=float(dt_factor))
