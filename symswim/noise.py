"""Thermal noise: overdamped Langevin dynamics of a rigid magnetic swimmer on SE(3), batched,
with switching statistics between stable branches.

Model (derived in ``docs/noise.md``)
------------------------------------
Body-frame generalised velocity ``nu = (V, Omega)`` about the mobility's reference point, with
the 6x6 mobility ``M = [[M11, M12], [M12^T, M22]]`` (body frame, constant). In the paper's
scaling (lengths ``l``, time ``t_c = eta l^3/(|m| B)``, loads ``|m| B``) the Stratonovich SDE is

    g^{-1} o dg = M (0, m x B) dt + sqrt(2/xi) M^{1/2} o dW,      xi = |m| B / (k_B T),

``g = (R, x)`` in SE(3) (``dR = R [dtheta]x``, ``dx = R dV``): the noise covariance is
``2 M / xi`` (fluctuation–dissipation), ``M22/xi`` the rotational and ``M11/xi`` the
translational diffusivity. No drift term is needed in this left-invariant Stratonovich form
(the Smoluchowski operator is ``sum M_ij E_i E_j``); the Ito form of the position equation at a
reference point that is not the centre of mobility has the drift ``R c0 / xi``,
``c0_i = eps_ijk (M12^T)_jk`` (:func:`ito_drift`), which the SE(3) exponential below produces
by itself.

Frame: the state is the quaternion ``q`` of ``Q = R^T R3(phi_B)`` (magnetic frame to body, as
:mod:`symswim.dynamics`), the lab position ``x`` (``e_z`` the field's rotation axis) and the
field angle ``phi_B = Ma t``.

Scheme: geometric Heun on SE(3). With ``a(q) = M (0, m x B(q))`` and ``W ~ N(0, 2 M h / xi)``
(one draw per step), ``Delta* = a(q_n) h + W``, predictor ``g* = g_n exp(Delta*)``, then
``Delta = (a(q_n) + a(q*)) h / 2 + W`` and ``g_{n+1} = g_n exp(Delta)``; in the rotating frame
``q_{n+1} = e(-Delta_theta) * q_n * e(Ma h e_z)`` (exact bookkeeping of the field's rotation,
not a splitting) and ``x_{n+1} = x_n + R_n J(Delta_theta) Delta_v`` (``J`` the SE(3)
left Jacobian). Weak order 1 (measured in ``docs/noise.md``), order 2 without noise.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .brownian import left_jacobian_apply, mean_ci
from .dynamics import random_quaternions, rate_interval
from .equilibria import solve, stepout_mason, validate_parameters
from .errors import InputError
from .files import jsonable
from .kinematics import (
    hat,
    normalise_quaternion,
    quat_mul,
    quat_to_rot,
    quaternion_distance,
    rotvec_to_quat,
    vee,
)
from .mobility import (
    ito_drift,
    long_time_diffusivity,
    mobility_matrix,
    prolate_spheroid_mobility,
    sphere_swimmer,
)
from .swimmer import Swimmer

__all__ = ["mobility_matrix", "ito_drift",
           "long_time_diffusivity", "langevin_function", "prolate_spheroid_mobility",
           "sphere_swimmer", "Model", "Branch", "LangevinResult", "langevin",
           "rate_interval", "default_dt", "WeakOrder", "weak_order", "XiColumns", "XiStudy",
           "xi_study", "arrhenius_fit", "ARRHENIUS_RARE", "helix_comparison",
           "SizeLimit", "smallest_size", "K_B", "ROOM_TEMPERATURE", "MAX_TRAJECTORIES",
           "MAX_STORED_VALUES", "DEFAULT_CHUNK"]

#: Largest batch accepted (memory bound: per trajectory about 30 numbers are kept).
MAX_TRAJECTORIES = 2_000_000
#: Largest number of stored floats of dense output (``n * n_out * 8``), about 1.6 GB.
MAX_STORED_VALUES = 200_000_000
#: Trajectories advanced together (one chunk of working arrays).
DEFAULT_CHUNK = 4096


# ---------------------------------------------------------------------------------------------
# Brownian quantities (the mobility algebra, the reference bodies, sphere and prolate spheroid,
# the Ito drift and the long-time diffusivity are in symswim.mobility; re-exported here)
# ---------------------------------------------------------------------------------------------


def langevin_function(xi):
    """``L(xi) = coth(xi) - 1/xi`` (series near 0): the mean of ``m . B`` in a static field.

    Examples
    --------
    >>> langevin_function([0.0, 1.0, 100.0]).round(6).tolist()
    [0.0, 0.313035, 0.99]
    """
    xi = np.asarray(xi, dtype=float)
    small = np.abs(xi) < 1e-3
    safe = np.where(small, 1.0, xi)
    return np.where(small, xi / 3 - xi**3 / 45, 1.0 / np.tanh(safe) - 1.0 / safe)


# ---------------------------------------------------------------------------------------------
# The model
# ---------------------------------------------------------------------------------------------

class Model:
    """The Langevin model of one swimmer at one Langevin number.

    Parameters
    ----------
    swimmer : Swimmer
    xi : float
        Langevin number ``|m| B / (k_B T)`` (> 0; ``inf`` for the deterministic limit).
    field : bool
        ``False`` switches the magnetic torque off (free Brownian motion; ``xi`` then only
        names the time unit: diffusivities ``M / xi``).

    Attributes
    ----------
    M : ndarray (6, 6) or None
        Mobility (``None`` if ``M11`` is unknown: then the position carries no translational
        noise, only its mean, the drift plus the Ito drift ``R c0 / xi``).
    noise_factor : ndarray (6, 6) or (3, 3)
        Lower Cholesky factor ``L`` of ``2 M / xi`` (or of ``2 M22 / xi``); zero if ``xi`` is
        infinite.
    c0 : ndarray (3,)
        :func:`ito_drift` (body frame).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> m = Model(load_swimmer("A"), 100.0)
    >>> m.n_noise, m.noise_factor.shape, round(m.sigma1, 4)
    (6, (6, 6), 0.0333)
    """

    def __init__(self, swimmer: Swimmer, xi: float, *, field: bool = True):
        if not isinstance(swimmer, Swimmer):
            raise InputError(f"expected a Swimmer, got {type(swimmer).__name__}")
        xi = float(xi)
        if not (xi > 0) or math.isnan(xi):
            raise InputError(f"the Langevin number must be > 0, got {xi}")
        self.swimmer = swimmer
        self.xi = xi
        self.field = bool(field)
        self.m = np.array(swimmer.magnetisation, dtype=float)
        self.M12 = np.array(swimmer.M12, dtype=float)
        self.M22 = np.array(swimmer.M22, dtype=float)
        self.M = None if swimmer.M11 is None else mobility_matrix(swimmer)
        self.c0 = 2.0 * vee(self.M12)
        self._Cm = self.M12 @ hat(self.m)   # v = M12 (m x B) = Cm B
        self._Pm = self.M22 @ hat(self.m)   # omega = P B
        full = self.M if self.M is not None else self.M22
        self.noise_factor = (np.zeros_like(full) if math.isinf(xi)
                             else np.linalg.cholesky(2.0 * full / xi))
        self.sigma1 = float(np.linalg.norm(self.M22 @ hat(self.m), 2))

    def drift(self, q, cos_psi):
        """Body-frame ``(V, Omega)`` (each (3, N)) and ``Q(q)`` rows for unit ``q`` (4, N)."""
        Q = quat_to_rot(q, axis=0, unit=True)
        if not self.field:
            z = np.zeros((3,) + q.shape[1:])
            return z, z.copy(), Q
        return (*self._drift_B(Q[:, 0], Q[:, 2], cos_psi), Q)

    def _drift_B(self, col0, col2, cos_psi):
        """``(V, Omega) = (M12, M22) (m x B)`` from columns 0 and 2 of ``Q``."""
        sp = np.sqrt(np.maximum(1.0 - cos_psi * cos_psi, 0.0))
        B = col0 * sp + col2 * cos_psi
        return self._Cm @ B, self._Pm @ B

    def _drift_only(self, q, cos_psi):
        """``(V, Omega)`` without forming all of ``Q`` (the predictor's evaluation)."""
        if not self.field:
            z = np.zeros((3,) + q.shape[1:])
            return z, z.copy()
        q1, q2, q3, q4 = q
        col0 = np.array([q1 * q1 - q2 * q2 - q3 * q3 + q4 * q4, 2 * (q1 * q2 + q3 * q4),
                         2 * (q1 * q3 - q2 * q4)])
        col2 = np.array([2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4),
                         -q1 * q1 - q2 * q2 + q3 * q3 + q4 * q4])
        return self._drift_B(col0, col2, cos_psi)

    def noise(self, Z, h):
        """Body-frame increments ``(W_v, W_theta)`` from standard normals ``Z`` (6, N) (or
        (3, N) without ``M11``): ``W = L Z sqrt(h)``."""
        W = (self.noise_factor @ Z) * math.sqrt(h)
        if W.shape[0] == 6:
            return W[:3], W[3:]
        return None, W

    @property
    def n_noise(self) -> int:
        """Normals drawn per trajectory and step (6, or 3 without ``M11``)."""
        return self.noise_factor.shape[0]

    def step(self, q, x, phase, h, Z, Ma, cos_psi):
        """One geometric Heun step (see the module docstring).

        Parameters
        ----------
        q : ndarray (4, N)  unit quaternions; x : ndarray (3, N) or None; phase : ndarray (N,)
        h : float; Z : ndarray (n_noise, N) standard normals
        Ma, cos_psi : float or ndarray (N,)

        Returns
        -------
        q_new, x_new, phase_new, v_mean, w_z
            ``v_mean`` (3, N): the lab-frame conditional mean velocity of the step (drift plus
            Ito drift, ``R_n (v_bar + c0/xi)``), the low-variance estimator of the speed;
            ``w_z`` (N,): the axial component of the lab-frame mean angular velocity
            ``R_n Omega_bar`` (the noise increments have zero mean).
        """
        V0, O0, Q0 = self.drift(q, cos_psi)
        Wv, Wt = self.noise(Z, h)
        if np.ndim(Ma) == 0:
            # right multiplication by e(Ma h e_z): a constant 4x4 matrix
            half = 0.5 * float(Ma) * h
            c, s = math.cos(half), math.sin(half)
            Rz = np.array([[c, s, 0, 0], [-s, c, 0, 0], [0, 0, c, s], [0, 0, -s, c]])
            qr = Rz @ q
        else:
            half = 0.5 * np.asarray(Ma, dtype=float) * h
            zero = np.zeros(q.shape[1:])
            qr = quat_mul(q, np.array([zero, zero, np.sin(half), np.cos(half)]), axis=0)
        qs = quat_mul(rotvec_to_quat(-(O0 * h + Wt), axis=0), qr, axis=0)
        V1, O1 = self._drift_only(qs, cos_psi)
        dth = 0.5 * (O0 + O1) * h + Wt
        vbar = 0.5 * (V0 + V1)
        q_new = quat_mul(rotvec_to_quat(-dth, axis=0), qr, axis=0)
        q_new /= np.sqrt(np.sum(q_new * q_new, axis=0))
        ito = 0.0 if math.isinf(self.xi) else self.c0[:, None] / self.xi
        cph, sph = np.cos(phase), np.sin(phase)
        # body -> lab: R_n = R3(phase) Q_n^T;  Q^T w = sum_i Q[i] w_i
        vb = vbar + ito
        vm = np.einsum("ijn,in->jn", Q0, vb)
        v_mean = np.array([cph * vm[0] - sph * vm[1], sph * vm[0] + cph * vm[1], vm[2]])
        w_z = np.einsum("in,in->n", Q0[:, 2], 0.5 * (O0 + O1))  # (Q^T w)_z, R3 keeps z
        x_new = None
        if x is not None:
            if Wv is None:
                dv = left_jacobian_apply(dth, vbar * h) + ito * h
            else:
                dv = left_jacobian_apply(dth, vbar * h + Wv)
            dm = np.einsum("ijn,in->jn", Q0, dv)
            x_new = x + np.array([cph * dm[0] - sph * dm[1], sph * dm[0] + cph * dm[1], dm[2]])
        return q_new, x_new, phase + Ma * h, v_mean, w_z


def default_dt(model: Model, Ma: float) -> float:
    """Default step: ``0.02 / (Ma + sigma1)`` (deterministic rotation per step <= 0.02 rad),
    and at most ``0.0025 xi / lambda_max(M22)`` (rotational noise variance per step <=
    0.005 rad^2; see the step-size study in ``docs/noise.md``).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> round(default_dt(Model(load_swimmer("A"), 100.0), 0.015), 4)
    0.414
    """
    lam = float(np.linalg.eigvalsh(model.M22)[-1])
    h = 0.02 / (float(Ma) + (model.sigma1 if model.field else 0.0) + 1e-300)
    if not math.isinf(model.xi):
        h = min(h, 0.0025 * model.xi / lam)
    return h


# ---------------------------------------------------------------------------------------------
# Statistics
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Branch:
    """Statistics of one stable branch (a core set around one stable equilibrium).

    Attributes
    ----------
    index : int
        Index into ``solve(...).stable``.
    quaternion : ndarray (4,)
    v_ax_deterministic : float
        Axial speed of the equilibrium (noise-free).
    rate, rate_ci : float, (float, float)
        Escape rate to any other branch: ``count / exposure`` (units ``1/t_c``) with the exact
        Poisson interval (95 %).
    mfpt, mfpt_ci : float, (float, float)
        Mean first-passage time ``1/rate`` and its interval.
    count : int
        Transitions out of this branch (entries into another core after the last visit here).
    exposure : float
        Total time assigned to this branch (after burn-in, summed over trajectories).
    fraction, fraction_ci : float, (float, float)
        Long-run fraction of time on this branch (mean over trajectories, t interval).
    v_ax : float
        Mean axial velocity while assigned to this branch.

    Examples
    --------
    One entry of :attr:`LangevinResult.branches`:

    >>> from symswim import load_swimmer
    >>> r = langevin(load_swimmer("A"), Ma=0.015, cos_psi=0.01, xi=1000.0, n=8, t_end=20.0)
    >>> b = r.branches[0]
    >>> b.index, b.quaternion.shape, sorted(b.as_dict())[:3]
    (0, (4,), ['count', 'exposure', 'fraction'])
    """

    index: int
    quaternion: np.ndarray
    v_ax_deterministic: float
    rate: float
    rate_ci: tuple
    mfpt: float
    mfpt_ci: tuple
    count: int
    exposure: float
    fraction: float
    fraction_ci: tuple
    v_ax: float

    def as_dict(self) -> dict:
        return {"index": self.index, "quaternion": self.quaternion.tolist(),
                "v_ax_deterministic": self.v_ax_deterministic, "rate": self.rate,
                "rate_ci": list(self.rate_ci), "mfpt": self.mfpt, "mfpt_ci": list(self.mfpt_ci),
                "count": self.count, "exposure": self.exposure, "fraction": self.fraction,
                "fraction_ci": list(self.fraction_ci), "v_ax": self.v_ax}


@dataclasses.dataclass(frozen=True, eq=False)
class LangevinResult:
    """A batch of Langevin trajectories and their statistics.

    Attributes
    ----------
    success : bool
        Every trajectory stayed finite.
    message : str
    langevin : float
        ``xi``.
    Ma, cos_psi : float
    n : int
    t_end, dt, burn_in : float
        Units ``t_c``; statistics use ``[burn_in, t_end]``.
    seed : int or None
    q_final : ndarray (n, 4)
        Final unit quaternions, ``q4 >= 0``.
    x_final : ndarray (n, 3)
        Final lab positions (units ``l``, from 0).
    v_ax : ndarray (n,)
        Per-trajectory time-averaged axial velocity (conditional-mean estimator, see
        :meth:`Model.step`), units ``|m| B / (eta l^2)``.
    mean_v_ax, mean_v_ax_ci : float, (float, float)
        Mean over trajectories and its 95 % t interval (trajectories independent).
    v_ax_displacement : ndarray (n,)
        The same from the displacement ``(z(t_end) - z(burn_in)) / (t_end - burn_in)``
        (unbiased, noisier: includes the translational Brownian motion).
    branches : tuple of Branch
        One per stable equilibrium (empty if there is none or ``cores`` is off).
    fast : int or None
        Index of the branch with the largest deterministic ``v_ax``.
    fraction_fast : float or None
    rotation_rate, rotation_rate_ci : float, (float, float)
        Mean axial component of the lab-frame angular velocity of the body (the forced
        rotation rate; ``Ma`` in a synchronous deterministic state), with its 95 % interval.
    sin_precession, sin_precession_ci : float, (float, float)
        Time and ensemble mean of ``sin theta``, ``theta`` the angle between the body axis
        ``e3`` and the field's rotation axis (the precession or wobbling angle).
    core_radius : float
        Core-set radius (sign-free quaternion distance).
    labels : ndarray (n,) int
        Branch assigned at ``t_end`` (last core visited), ``-1`` if none yet.
    t : ndarray (T,) or None; q : ndarray (n, T, 4) or None; x : ndarray (n, T, 3) or None
        Dense output if ``n_out`` was given.
    equilibria : EquilibriumSet or None
    stats : dict
        ``steps`` per trajectory, ``chunks``, ``chunk``.

    Examples
    --------
    Returned by :func:`langevin`; its JSON (the contract keys of ``symswim noise --json``):

    >>> from symswim import load_swimmer
    >>> r = langevin(load_swimmer("A"), Ma=0.015, cos_psi=0.01, xi=1000.0, n=8, t_end=20.0)
    >>> d = r.as_dict()
    >>> [k in d for k in ("langevin", "n", "t_end", "mean_v_ax", "switching", "fraction_fast")]
    [True, True, True, True, True, True]
    """

    success: bool
    message: str
    langevin: float
    Ma: float
    cos_psi: float
    n: int
    t_end: float
    dt: float
    burn_in: float
    seed: int | None
    q_final: np.ndarray
    x_final: np.ndarray
    v_ax: np.ndarray
    mean_v_ax: float
    mean_v_ax_ci: tuple
    v_ax_displacement: np.ndarray
    branches: tuple
    fast: int | None
    fraction_fast: float | None
    rotation_rate: float
    rotation_rate_ci: tuple
    sin_precession: float
    sin_precession_ci: tuple
    core_radius: float
    labels: np.ndarray
    t: np.ndarray | None
    q: np.ndarray | None
    x: np.ndarray | None
    equilibria: object
    stats: dict

    def as_dict(self, *, states: bool = False) -> dict:
        """JSON-ready (contract keys of ``symswim noise --json``)."""
        d = {"swimmer": None if self.equilibria is None else self.equilibria.swimmer.name,
             "langevin": self.langevin, "Ma": self.Ma, "cos_psi": self.cos_psi, "n": self.n,
             "t_end": self.t_end, "dt": self.dt, "burn_in": self.burn_in, "seed": self.seed,
             "mean_v_ax": self.mean_v_ax, "mean_v_ax_ci": list(self.mean_v_ax_ci),
             "switching": [b.as_dict() for b in self.branches], "fast": self.fast,
             "fraction_fast": self.fraction_fast, "rotation_rate": self.rotation_rate,
             "rotation_rate_ci": list(self.rotation_rate_ci),
             "sin_precession": self.sin_precession,
             "sin_precession_ci": list(self.sin_precession_ci), "core_radius": self.core_radius,
             "success": self.success, "message": self.message}
        if states:
            d["q_final"] = self.q_final.tolist()
        return d


def _check_scalar(value, what, *, low=None, low_open=False, allow_inf=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number, got {value!r}") from None
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise InputError(f"{what} must be finite, got {value!r}")
    if low is not None and (v <= low if low_open else v < low):
        raise InputError(f"{what} must be {'>' if low_open else '>='} {low}, got {v}")
    return v


def langevin(swimmer: Swimmer, *, Ma: float, cos_psi: float, xi: float, n: int,
             t_end: float, dt: float | None = None, seed: int | None = 0, q0=None,
             burn_in: float | None = None, cores: bool = True,
             core_radius: float | None = None, n_out: int = 0, position: bool = True,
             field: bool = True, chunk: int = DEFAULT_CHUNK, progress=None) -> LangevinResult:
    """Integrate ``n`` independent Langevin trajectories in the rotating field.

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : float
        Constant driving (``Ma >= 0``, ``|cos psi| <= 1``); ``Ma = 0, cos psi = 1`` is a static
        field along ``e_z``.
    xi : float
        Langevin number ``|m| B/(k_B T)`` (> 0, ``inf`` allowed: deterministic).
    n : int
        Trajectories (<= :data:`MAX_TRAJECTORIES`).
    t_end : float
        Final time (units ``t_c``).
    dt : float, optional
        Step (default :func:`default_dt`; ``t_end`` is split into whole steps).
    seed : int or None
        Seed of ``numpy.random.default_rng``; chunk ``k`` uses the ``k``-th child of
        ``SeedSequence(seed)``: reproducible for the same ``seed`` and ``chunk``.
    q0 : array_like (n, 4) or (4,), optional
        Initial quaternions (default: uniformly random from the same seed).
    burn_in : float, optional
        Statistics are taken on ``[burn_in, t_end]`` (default ``0.1 t_end``).
    cores : bool
        Track core sets around the stable equilibria (switching statistics).
    core_radius : float, optional
        Sign-free quaternion distance defining a core (default: ``min(0.15, 0.4 d)``, ``d`` the
        smallest distance from a stable equilibrium to any other equilibrium).
    n_out : int
        Store ``q`` and ``x`` at ``n_out`` equally spaced times (``n * n_out`` bounded by
        :data:`MAX_STORED_VALUES`).
    position : bool
        Integrate the lab position.
    field : bool
        ``False``: no magnetic torque (free Brownian motion).
    chunk : int
        Trajectories advanced together.
    progress : symswim.progress.Progress, optional
        Advanced by ``progress.total`` in all, in proportion to the steps done.

    Returns
    -------
    LangevinResult

    Examples
    --------
    Swimmer A at the paper's marked point, a short cold run (``xi = 1000``) from random starts:

    >>> from symswim import load_swimmer
    >>> r = langevin(load_swimmer("A"), Ma=0.015, cos_psi=0.01, xi=1000.0, n=8, t_end=20.0)
    >>> r.success, r.n, r.q_final.shape, len(r.branches)
    (True, 8, (8, 4), 2)
    """
    plan = _plan(swimmer, Ma=Ma, cos_psi=cos_psi, xi=xi, n=n, t_end=t_end, dt=dt, q0=q0,
                 burn_in=burn_in, n_out=n_out, chunk=chunk, field=field, position=position)
    core = _core_sets(swimmer, plan, use=field and cores, core_radius=core_radius)
    n, chunk = plan.n, plan.chunk
    n_chunks = -(-n // chunk)
    children = np.random.SeedSequence(seed).spawn(n_chunks + 1)
    q0 = plan.q0
    if q0 is None:
        q0 = random_quaternions(n, seed=np.random.default_rng(children[-1]))
    q0 = q0 / np.linalg.norm(q0, axis=1, keepdims=True)
    tally = _Tally.empty(n, core.count)
    dense = _DenseOutput.empty(plan) if plan.n_out else None
    for c in range(n_chunks):
        _run_chunk(plan, core, slice(c * chunk, min(n, (c + 1) * chunk)),
                   np.random.default_rng(children[c]), q0, tally, dense, progress)
    return _langevin_result(plan, core, tally, dense, seed=seed, n_chunks=n_chunks)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Plan:
    """Validated inputs of :func:`langevin` and its time grid (``nsteps`` steps of ``h``;
    statistics from step ``k_burn`` on, over the time ``span``)."""

    model: Model
    Ma: float
    cos_psi: float
    n: int
    t_end: float
    q0: np.ndarray | None
    n_out: int
    chunk: int
    position: bool
    nsteps: int
    h: float
    k_burn: int
    burn_in: float
    span: float


def _plan(swimmer, *, Ma, cos_psi, xi, n, t_end, dt, q0, burn_in, n_out, chunk, field,
          position) -> _Plan:
    """Check the arguments of :func:`langevin` (in the order the errors have always come) and
    split ``[0, t_end]`` into whole steps."""
    validate_parameters(Ma, cos_psi)
    Ma, cos_psi = float(Ma), float(cos_psi)
    xi = _check_scalar(xi, "the Langevin number xi", low=0, low_open=True, allow_inf=True)
    t_end = _check_scalar(t_end, "t_end", low=0, low_open=True)
    n, q0, n_out, chunk = _check_batch(n, q0, n_out, chunk)
    model = Model(swimmer, xi, field=field)
    dt = _check_scalar(default_dt(model, Ma) if dt is None else dt, "dt", low=0, low_open=True)
    nsteps = max(1, int(math.ceil(t_end / dt - 1e-9)))
    if nsteps > 50_000_000:
        raise InputError(f"t_end/dt = {nsteps} steps is too many (at most 5e7)")
    h = t_end / nsteps
    _check_step(model, Ma, h)
    burn_in = 0.1 * t_end if burn_in is None else _check_scalar(burn_in, "burn_in", low=0)
    if burn_in >= t_end:
        raise InputError(f"burn_in must be < t_end, got {burn_in}")
    k_burn = int(round(burn_in / h))
    return _Plan(model=model, Ma=Ma, cos_psi=cos_psi, n=n, t_end=t_end, q0=q0, n_out=n_out,
                 chunk=chunk, position=bool(position), nsteps=nsteps, h=h, k_burn=k_burn,
                 burn_in=k_burn * h, span=(nsteps - k_burn) * h)


def _check_step(model: Model, Ma: float, h: float) -> None:
    """Refuse a step the scheme cannot resolve: the field turns by ``Ma h`` and the swimmer
    relaxes at rates up to ``sigma1`` (the largest singular value of ``P``), so a step above
    ``1/(Ma + sigma1)`` turns it by more than a radian; the rotational noise has the variance
    ``2 lambda_max(M22) h / xi`` per step, above one rad^2 beyond ``xi / (2 lambda_max)``.
    (:func:`default_dt` keeps 50 times below both.)"""
    rate = float(Ma) + (model.sigma1 if model.field else 0.0)
    limits = {}
    if rate > 0:
        limits["1/(Ma + sigma1), the time the field and the swimmer take to turn a radian"] = \
            1.0 / rate
    if not math.isinf(model.xi):
        lam = float(np.linalg.eigvalsh(model.M22)[-1])
        limits["xi/(2 lambda_max(M22)), the time of one rad^2 of rotational diffusion"] = \
            model.xi / (2.0 * lam)
    for what, limit in limits.items():
        if h > limit:
            default = default_dt(model, Ma)
            raise InputError(f"the step dt = {h:.3g} exceeds the resolvable time scale "
                             f"{limit:.3g} = {what}: lower dt (default {default:.3g})")


def _check_batch(n, q0, n_out, chunk):
    """``(n, q0, n_out, chunk)`` checked: ``q0`` ``None`` or ``(n, 4)`` (one row repeated)."""
    try:
        n = int(n)
    except (TypeError, ValueError):
        raise InputError(f"n must be an integer, got {n!r}") from None
    if q0 is not None:
        q0 = np.atleast_2d(np.asarray(q0, dtype=float))
        if q0.shape[1:] != (4,) or not np.all(np.isfinite(q0)) or np.any(
                np.linalg.norm(q0, axis=1) == 0):
            raise InputError("q0 must be finite non-zero quaternions of shape (4,) or (n, 4)")
        if q0.shape[0] == 1:
            q0 = np.repeat(q0, n, axis=0)
        if q0.shape[0] != n:
            raise InputError(f"q0 has {q0.shape[0]} rows, n = {n}")
    if not 1 <= n <= MAX_TRAJECTORIES:
        raise InputError(f"n must lie in [1, {MAX_TRAJECTORIES}] (memory bound), got {n}")
    n_out = int(n_out)
    if n_out < 0 or n * max(n_out, 1) * 7 > MAX_STORED_VALUES:
        raise InputError(f"n * n_out too large for dense output (n={n}, n_out={n_out})")
    chunk = int(chunk)
    if chunk < 1:
        raise InputError(f"chunk must be >= 1, got {chunk}")
    return n, q0, n_out, chunk


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Cores:
    """Core sets of the switching statistics: balls of sign-free quaternion distance
    ``radius`` around the stable equilibria (none if tracking is off or there is none)."""

    equilibria: object
    quaternions: np.ndarray
    v_ax: np.ndarray
    radius: float

    @property
    def count(self) -> int:
        return self.quaternions.shape[0]


def _core_sets(swimmer, plan: _Plan, *, use: bool, core_radius) -> _Cores:
    """The stable equilibria at the plan's driving and the core radius (see :func:`langevin`);
    a static field along ``e_z`` (``Ma = 0``, ``|cos psi| = 1``) has a circle of them: none."""
    eqs = None
    stable_q = np.zeros((0, 4))
    v_det = np.zeros(0)
    radius = float("nan")
    if use and not (plan.Ma == 0 and abs(plan.cos_psi) == 1):
        eqs = solve(swimmer, Ma=plan.Ma, cos_psi=plan.cos_psi)
        stable_q = np.array([e.quaternion for e in eqs.stable]).reshape(-1, 4)
        v_det = np.array([e.v_ax for e in eqs.stable])
        if stable_q.shape[0]:
            allq = np.array([e.quaternion for e in eqs])
            d = quaternion_distance(stable_q[:, None], allq[None])
            d = np.where(d < 1e-9, np.inf, d)
            dmin = float(np.min(d)) if np.isfinite(np.min(d)) else 1.0
            radius = min(0.15, 0.4 * dmin) if core_radius is None else float(core_radius)
            if not (0 < radius < 1.5):
                raise InputError(f"core_radius must lie in (0, 1.5), got {radius}")
    return _Cores(equilibria=eqs, quaternions=stable_q, v_ax=v_det, radius=radius)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Tally:
    """Per-trajectory sums, filled in place chunk by chunk: time integrals (after burn-in) of
    the axial velocity ``v``, rotation rate ``w`` and ``sin theta``; the height at burn-in;
    per branch the exposure, the velocity integral and the escapes (``counts``)."""

    q_final: np.ndarray
    x_final: np.ndarray
    v: np.ndarray
    w: np.ndarray
    sin: np.ndarray
    z_burn: np.ndarray
    labels: np.ndarray
    finite: np.ndarray
    exposure: np.ndarray
    v_branch: np.ndarray
    counts: np.ndarray

    @classmethod
    def empty(cls, n: int, S: int) -> _Tally:
        S = max(S, 1)
        return cls(q_final=np.empty((n, 4)), x_final=np.empty((n, 3)), v=np.zeros(n),
                   w=np.zeros(n), sin=np.zeros(n), z_burn=np.zeros(n), labels=np.full(n, -1),
                   finite=np.ones(n, dtype=bool), exposure=np.zeros((n, S)),
                   v_branch=np.zeros((n, S)), counts=np.zeros((n, S), dtype=np.int64))


@dataclasses.dataclass(frozen=True, kw_only=True)
class _DenseOutput:
    """Stored states at the steps ``steps`` (times ``t``); ``x`` is ``None`` without the
    position."""

    steps: np.ndarray
    t: np.ndarray
    q: np.ndarray
    x: np.ndarray | None

    @classmethod
    def empty(cls, plan: _Plan) -> _DenseOutput:
        steps = np.unique(np.round(np.linspace(0, plan.nsteps, plan.n_out)).astype(int))
        return cls(steps=steps, t=steps * plan.h, q=np.empty((plan.n, steps.size, 4)),
                   x=np.empty((plan.n, steps.size, 3)) if plan.position else None)

    def store(self, sl, i, q, x):
        self.q[sl, i] = q.T
        if self.x is not None:
            self.x[sl, i] = x.T


def _run_chunk(plan: _Plan, core: _Cores, sl: slice, rng, q0, tally: _Tally,
               dense: _DenseOutput | None, progress):
    """Advance the trajectories ``sl`` from ``q0[sl]`` to ``t_end``, adding to ``tally``."""
    model, h, nsteps, k_burn = plan.model, plan.h, plan.nsteps, plan.k_burn
    Ma, cos_psi = plan.Ma, plan.cos_psi
    N = sl.stop - sl.start
    q = q0[sl].T.copy()
    x = np.zeros((3, N)) if plan.position else None
    ph = np.zeros(N)
    lab = np.full(N, -1)
    oi = 0
    if dense is not None and dense.steps[0] == 0:
        dense.store(sl, 0, q, np.zeros((3, N)))
        oi = 1
    report = max(1, nsteps // 200)
    total_units = None if progress is None else float(progress.total)
    stable_T = core.quaternions.T if core.count else None
    for k in range(nsteps):
        Z = rng.standard_normal((model.n_noise, N))
        q, x, ph, vm, wz = model.step(q, x, ph, h, Z, Ma, cos_psi)
        after = k >= k_burn
        if after:
            tally.v[sl] += vm[2] * h
            tally.w[sl] += wz * h
            c22 = q[2] * q[2] + q[3] * q[3] - q[0] * q[0] - q[1] * q[1]
            tally.sin[sl] += np.sqrt(np.maximum(1.0 - c22 * c22, 0.0)) * h
        if k + 1 == k_burn and x is not None:
            tally.z_burn[sl] = x[2]
        if stable_T is not None:
            lab = _track_cores(q, lab, stable_T, core.radius, vm[2] if after else None, h,
                               tally, sl.start)
        if dense is not None and oi < dense.steps.size and k + 1 == dense.steps[oi]:
            dense.store(sl, oi, q, x)
            oi += 1
        if progress is not None and (k + 1) % report == 0:
            progress.advance(total_units * report / nsteps * N / plan.n)
    if progress is not None:
        progress.advance(total_units * (nsteps % report) / nsteps * N / plan.n)
    tally.finite[sl] = np.all(np.isfinite(q), axis=0)
    tally.q_final[sl] = q.T
    tally.x_final[sl] = x.T if x is not None else np.nan
    tally.labels[sl] = lab


def _track_cores(q, lab, stable_T, radius, vz, h, tally: _Tally, offset: int):
    """New branch labels of the quaternions ``q`` (4, N) (the core entered, else the old
    label); with ``vz`` (after burn-in) add the escapes, exposure and velocity to ``tally``
    (rows ``offset + j``)."""
    # sign-free distance to each core: |q.s| large <=> close
    dots = np.abs(stable_T.T @ q)  # (S, N)
    dist = np.sqrt(np.maximum(2.0 - 2.0 * dots, 0.0))
    inside = dist < radius
    hit = np.any(inside, axis=0)
    new = np.where(hit, np.argmax(inside, axis=0), lab)
    if vz is not None:
        moved = hit & (lab >= 0) & (new != lab)
        if np.any(moved):
            np.add.at(tally.counts, (np.flatnonzero(moved) + offset, lab[moved]), 1)
        assigned = new >= 0
        idx = np.flatnonzero(assigned) + offset
        tally.exposure[idx, new[assigned]] += h
        tally.v_branch[idx, new[assigned]] += vz[assigned] * h
    return new


def _branches(core: _Cores, tally: _Tally, span: float) -> tuple:
    """One :class:`Branch` per core: escape rate, first-passage time, time fraction, speed."""
    branches = []
    for s in range(core.count):
        cnt = int(tally.counts[:, s].sum())
        T = float(tally.exposure[:, s].sum())
        rate = cnt / T if T > 0 else float("nan")
        lo, hi = rate_interval(cnt, T)
        frac, fci = mean_ci(tally.exposure[:, s] / span)
        branches.append(Branch(
            index=s, quaternion=core.quaternions[s], v_ax_deterministic=float(core.v_ax[s]),
            rate=rate, rate_ci=(lo, hi), mfpt=1.0 / rate if rate > 0 else float("inf"),
            mfpt_ci=(1.0 / hi if hi > 0 else float("inf"), 1.0 / lo if lo > 0 else float("inf")),
            count=cnt, exposure=T, fraction=frac, fraction_ci=fci,
            v_ax=float(tally.v_branch[:, s].sum() / T) if T > 0 else float("nan")))
    return tuple(branches)


def _langevin_result(plan: _Plan, core: _Cores, tally: _Tally, dense: _DenseOutput | None,
                     *, seed, n_chunks: int) -> LangevinResult:
    """The ensemble statistics of a finished run."""
    n, span = plan.n, plan.span
    if plan.k_burn == 0:
        tally.z_burn[:] = 0.0
    v_ax = tally.v / span
    mean_v, ci = mean_ci(v_ax)
    rot, rot_ci = mean_ci(tally.w / span)
    sp_, sp_ci = mean_ci(tally.sin / span)
    v_disp = ((tally.x_final[:, 2] - tally.z_burn) / span if plan.position
              else np.full(n, np.nan))
    branches = _branches(core, tally, span)
    fast = int(np.argmax(core.v_ax)) if core.count else None
    nbad = int(np.sum(~tally.finite))
    msg = "reached t_end" if nbad == 0 else f"{nbad} of {n} trajectories became non-finite"
    return LangevinResult(
        success=nbad == 0, message=msg, langevin=plan.model.xi, Ma=plan.Ma,
        cos_psi=plan.cos_psi, n=n, t_end=plan.t_end, dt=plan.h, burn_in=plan.burn_in,
        seed=seed, q_final=normalise_quaternion(tally.q_final), x_final=tally.x_final, v_ax=v_ax,
        mean_v_ax=mean_v, mean_v_ax_ci=ci, v_ax_displacement=v_disp, branches=branches,
        fast=fast, fraction_fast=None if fast is None else branches[fast].fraction,
        rotation_rate=rot, rotation_rate_ci=rot_ci, sin_precession=sp_,
        sin_precession_ci=sp_ci, core_radius=core.radius, labels=tally.labels,
        t=None if dense is None else dense.t, q=None if dense is None else dense.q,
        x=None if dense is None else dense.x, equilibria=core.equilibria,
        stats={"steps": plan.nsteps, "chunks": n_chunks, "chunk": plan.chunk})


# ---------------------------------------------------------------------------------------------
# Weak order
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class WeakOrder:
    """Weak error of the scheme from coupled simulations (same Brownian path at every step).

    Attributes
    ----------
    dt : ndarray (L,)
        Steps, finest first (``dt[l] = dt[0] 2^l``).
    mean : ndarray (L,)
        ``E[f(X_T)]`` at each step.
    diff, diff_se : ndarray (L-1,)
        ``E[f_{2h} - f_h]`` (coupled) and its standard error.
    order : float
        Least-squares slope of ``log |diff|`` against ``log dt`` (weak order ``p``:
        ``E f_h - E f = C h^p``, so differences scale as ``h^p``).
    richardson : ndarray (L-1,)
        ``2 E f_h - E f_{2h}`` (first-order Richardson extrapolation).

    Examples
    --------
    Returned by :func:`weak_order`:

    >>> from symswim import load_swimmer
    >>> w = weak_order(load_swimmer("A"), Ma=0.015, cos_psi=0.01, xi=100.0, q0=[0, 0, 0, 1],
    ...                t_end=8.0, dt_min=0.5, levels=3, n=200)
    >>> w.dt.tolist(), w.diff.shape, w.richardson.shape, w.success
    ([0.5, 1.0, 2.0], (2,), (2,), True)
    >>> sorted(w.as_dict())[:3]
    ['diff', 'diff_se', 'dt']
    """

    dt: np.ndarray
    mean: np.ndarray
    diff: np.ndarray
    diff_se: np.ndarray
    order: float
    richardson: np.ndarray

    @property
    def success(self) -> bool:
        """The order could be fitted (finite)."""
        return math.isfinite(self.order)

    @property
    def message(self) -> str:
        """The fitted weak order over the levels."""
        return f"weak order {self.order:.3g} over {self.dt.size} steps"

    def as_dict(self) -> dict:
        """JSON-ready: the arrays as lists (NaN as ``None``), ``order``, ``success``,
        ``message``."""
        return jsonable({"success": self.success, "message": self.message, "dt": self.dt,
                         "mean": self.mean, "diff": self.diff, "diff_se": self.diff_se,
                         "order": self.order, "richardson": self.richardson})


def weak_order(swimmer: Swimmer, *, Ma: float, cos_psi: float, xi: float, q0, t_end: float,
               dt_min: float, levels: int = 4, n: int = 20000, seed: int = 0,
               observable=None, chunk: int = DEFAULT_CHUNK) -> WeakOrder:
    """Measure the weak order: ``E[f(q(t_end))]`` from ``q0`` with steps ``dt_min 2^l``,
    ``l = 0..levels-1``, all driven by the same Brownian path (the normals of a step ``2h``
    are ``(Z_1 + Z_2)/sqrt 2`` of its two half steps), so the differences have small
    variance. ``observable(q)`` maps unit quaternions (4, N) to (N,) (default ``m . B``,
    the cosine between the moment and the field).

    Examples
    --------
    Steps 0.5, 1 and 2 on one Brownian path (a small run: the measured order is noisy):

    >>> import math
    >>> from symswim import load_swimmer
    >>> w = weak_order(load_swimmer("A"), Ma=0.015, cos_psi=0.01, xi=100.0, q0=[0, 0, 0, 1],
    ...                t_end=8.0, dt_min=0.5, levels=3, n=200)
    >>> w.mean.shape, math.isfinite(w.order)
    ((3,), True)
    """
    model = Model(swimmer, xi)
    K = 2 ** (levels - 1)
    nblock = int(round(t_end / (dt_min * K)))
    if nblock < 1 or abs(nblock * dt_min * K - t_end) > 1e-9 * t_end:
        raise InputError("t_end must be a whole multiple of dt_min * 2^(levels-1)")
    sp = math.sqrt(max(1 - cos_psi**2, 0.0))
    bdir = np.array([sp, 0.0, cos_psi])

    if observable is None:
        def observable(q):
            return model.m @ np.einsum("ijn,j->in", quat_to_rot(q, axis=0, unit=True), bdir)

    rng = np.random.default_rng(seed)
    vals = [[] for _ in range(levels)]
    q0 = np.asarray(q0, dtype=float) / np.linalg.norm(q0)
    for start in range(0, n, chunk):
        N = min(chunk, n - start)
        qs = [np.repeat(q0[:, None], N, axis=1) for _ in range(levels)]
        phs = [np.zeros(N) for _ in range(levels)]
        for _ in range(nblock):
            Zf = rng.standard_normal((K, model.n_noise, N))
            for lev in range(levels):
                m = 2 ** lev
                Zl = Zf.reshape(K // m, m, model.n_noise, N).sum(axis=1) / math.sqrt(m)
                for j in range(K // m):
                    qs[lev], _, phs[lev], _, _ = model.step(qs[lev], None, phs[lev], dt_min * m,
                                                         Zl[j], Ma, cos_psi)
        for lev in range(levels):
            vals[lev].append(observable(qs[lev]))
    F = [np.concatenate(v) for v in vals]
    mean = np.array([f.mean() for f in F])
    d = np.array([F[lev + 1] - F[lev] for lev in range(levels - 1)])
    diff = d.mean(axis=1)
    se = d.std(axis=1, ddof=1) / math.sqrt(n)
    dts = dt_min * 2.0 ** np.arange(levels)
    order = float(np.polyfit(np.log(dts[:-1]), np.log(np.abs(diff)), 1)[0])
    rich = 2 * mean[:-1] - mean[1:]
    return WeakOrder(dt=dts, mean=mean, diff=diff, diff_se=se, order=order, richardson=rich)


# ---------------------------------------------------------------------------------------------
# Study over the Langevin number
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class XiColumns:
    """The per-``xi`` columns of a study over the Langevin number, one row per ``xi`` and one
    entry per stable branch (two): declared once here, inherited by :class:`XiStudy` (as its
    attributes of the same names), and the per-row keys of its JSON form.

    Attributes
    ----------
    mean_v_ax, mean_v_ax_ci : ndarray (K,), (K, 2)
        Direct ensemble mean (trajectories started half on each branch).
    rates, rates_ci, counts : ndarray (K, S), (K, S, 2), (K, S)
        Escape rates from each branch (units ``1/t_c``) with exact Poisson intervals.
    v_branch : ndarray (K, S)
        Mean axial velocity while on each branch.
    fraction_fast, fraction_fast_ci : ndarray (K,), (K, 2)
        Long-run fraction on the fast branch from the two-state balance ``pi_fast =
        k_slow / (k_slow + k_fast)`` (interval from the rate intervals' extremes; NaN when no
        switch was seen).
    v_long, v_long_ci : ndarray (K,), (K, 2)
        Long-run (surviving) mean speed ``sum_b pi_b v_b``.

    Examples
    --------
    The columns of a study (:func:`xi_study`), by name:

    >>> XiColumns.names()[:4]
    ('mean_v_ax', 'mean_v_ax_ci', 'rates', 'rates_ci')
    >>> issubclass(XiStudy, XiColumns)
    True
    """

    mean_v_ax: np.ndarray
    mean_v_ax_ci: np.ndarray
    rates: np.ndarray
    rates_ci: np.ndarray
    counts: np.ndarray
    v_branch: np.ndarray
    fraction_fast: np.ndarray
    fraction_fast_ci: np.ndarray
    v_long: np.ndarray
    v_long_ci: np.ndarray

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The column names, in the order of the JSON rows."""
        return tuple(f.name for f in dataclasses.fields(XiColumns))

    def columns(self) -> dict:
        """``{name: array}`` of the columns (to build a :class:`XiStudy` by keyword)."""
        return {name: getattr(self, name) for name in XiColumns.names()}


def _empty_columns(K: int) -> XiColumns:
    """``K`` rows before any run: no escapes (zero rates and counts), the rest NaN."""
    return XiColumns(mean_v_ax=np.full(K, np.nan), mean_v_ax_ci=np.full((K, 2), np.nan),
                     rates=np.zeros((K, 2)), rates_ci=np.zeros((K, 2, 2)),
                     counts=np.zeros((K, 2), dtype=int), v_branch=np.full((K, 2), np.nan),
                     fraction_fast=np.full(K, np.nan), fraction_fast_ci=np.full((K, 2), np.nan),
                     v_long=np.full(K, np.nan), v_long_ci=np.full((K, 2), np.nan))


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class XiStudy(XiColumns):
    """Mean axial velocity and switching rates of one swimmer at one ``(Ma, cos psi)`` over a
    range of Langevin numbers.

    Attributes
    ----------
    swimmer : str
    Ma, cos_psi : float
    xi : ndarray (K,)
        Langevin numbers (``inf``: the deterministic limit, from the equilibria).
    results : tuple
        :class:`LangevinResult` per finite ``xi`` (``None`` for ``inf``).
    v_det : ndarray (S,)
        Deterministic axial speeds of the stable branches; ``fast`` the fastest.
    mean_v_ax, mean_v_ax_ci, rates, rates_ci, counts, v_branch, fraction_fast, \
fraction_fast_ci, v_long, v_long_ci : ndarray
        The per-``xi`` columns, inherited from :class:`XiColumns` (described there).
    arrhenius : tuple of dict
        Per branch: :func:`arrhenius_fit` (points with >= 10 escapes that are rare against
        the branch's relaxation, ``k < 0.05 |Re lambda|_min``): keys ``barrier``,
        ``barrier_se``, ``prefactor``, ``xi_used``.
    relaxation : ndarray (S,)
        Slowest deterministic relaxation rate ``|Re lambda|_min`` of each stable branch.
    sizes : tuple
        ``(n, t_end, dt)`` per row when ``results`` are not kept (a study read back with
        :meth:`from_dict`; ``None`` for the deterministic row).

    Examples
    --------
    Returned by :func:`xi_study`; its JSON form round-trips (without the runs):

    >>> from symswim import load_swimmer
    >>> s = xi_study(load_swimmer("A"), Ma=0.015, cos_psi=0.01, xis=[100.0], n=8, t_end=40.0)
    >>> back = XiStudy.from_dict(s.as_dict())
    >>> back.xi.tolist(), back.results, back.table().splitlines()[0][:20]
    ([inf, 100.0], (None, None), '| xi | n x t_end | m')
    >>> list(s.as_dict()["rows"][0])[4:] == list(XiColumns.names())
    True
    """

    swimmer: str
    Ma: float
    cos_psi: float
    xi: np.ndarray
    results: tuple
    v_det: np.ndarray
    fast: int
    arrhenius: tuple
    relaxation: np.ndarray
    sizes: tuple = ()

    def _size(self, k):
        """``(n, t_end, dt)`` of row ``k`` or ``None`` (deterministic)."""
        r = self.results[k]
        if r is not None:
            return (r.n, r.t_end, r.dt)
        return self.sizes[k] if self.sizes else None

    @property
    def success(self) -> bool:
        """Every Langevin run of the study reached its end (``True`` for one read back)."""
        return all(bool(r.success) for r in self.results if r is not None)

    @property
    def message(self) -> str:
        """The swimmer, the driving and the number of Langevin numbers."""
        return (f"swimmer {self.swimmer} at Ma = {self.Ma:g}, cos psi = {self.cos_psi:g}: "
                f"{self.xi.size} Langevin numbers")

    def as_dict(self) -> dict:
        """JSON-ready: the driving, the deterministic branches and one row per ``xi``."""
        rows = []
        for k, xi in enumerate(self.xi):
            r = self._size(k)
            rows.append({"langevin": float(xi), "n": None if r is None else r[0],
                         "t_end": None if r is None else r[1], "dt": None if r is None else r[2]}
                        | {name: getattr(self, name)[k].tolist() for name in XiColumns.names()})
        return {"success": self.success, "message": self.message, "swimmer": self.swimmer,
                "Ma": self.Ma, "cos_psi": self.cos_psi, "v_det": self.v_det.tolist(),
                "fast": self.fast,
                "relaxation": self.relaxation.tolist(), "rows": rows,
                "arrhenius": list(self.arrhenius)}

    @classmethod
    def from_dict(cls, d: dict) -> XiStudy:
        """Rebuild a study from :meth:`as_dict` (``results`` are not kept: ``None``)."""
        rows = d["rows"]

        def column(key, like):  # a JSON column back to an array (null -> NaN)
            return np.array([[np.nan if v is None else v for v in np.ravel(r[key])]
                             for r in rows], dtype=float).reshape(like.shape).astype(like.dtype)

        empty = _empty_columns(len(rows))
        arrh = tuple({k: (float("nan") if v is None else v) if k != "xi_used" else v
                      for k, v in a.items()} for a in d["arrhenius"])
        return cls(swimmer=d["swimmer"], Ma=d["Ma"], cos_psi=d["cos_psi"],
                   xi=np.array([math.inf if r["langevin"] is None else r["langevin"]
                                for r in rows], dtype=float),
                   results=tuple(None for _ in rows), v_det=np.array(d["v_det"]),
                   fast=int(d["fast"]), arrhenius=arrh, relaxation=np.array(d["relaxation"]),
                   sizes=tuple(None if r["n"] is None else (r["n"], r["t_end"], r["dt"])
                               for r in rows),
                   **{name: column(name, like) for name, like in empty.columns().items()})

    def table(self) -> str:
        """Markdown table of the study."""
        slow = 1 - self.fast
        lines = ["| xi | n x t_end | mean v_ax (95 %) | escape rate slow -> fast | "
                 "escape rate fast -> slow | long-run fraction fast | surviving speed / "
                 "v_fast |", "|---|---|---|---|---|---|---|"]
        vf = self.v_det[self.fast]
        for k, xi in enumerate(self.xi):
            r = self._size(k)
            size = "deterministic" if r is None else f"{r[0]} x {r[1]:g}"

            def rate(b, k=k):
                lo, hi = self.rates_ci[k, b]
                return (f"{self.rates[k, b]:.3g} [{lo:.3g}, {hi:.3g}] "
                        f"({int(self.counts[k, b])})")

            f = self.fraction_fast[k]
            flo, fhi = self.fraction_fast_ci[k]
            fr = "n/a" if not np.isfinite(f) else f"{f:.3f} [{flo:.3f}, {fhi:.3f}]"
            vl = self.v_long[k]
            vlo, vhi = self.v_long_ci[k]
            sv = "n/a" if not np.isfinite(vl) else (f"{vl / vf:.3f} [{vlo / vf:.3f}, "
                                                    f"{vhi / vf:.3f}]")
            lo, hi = self.mean_v_ax_ci[k]
            lines.append(f"| {xi:g} | {size} | {self.mean_v_ax[k]:.3e} [{lo:.3e}, {hi:.3e}] | "
                         f"{rate(slow)} | {rate(self.fast)} | {fr} | {sv} |")
        return "\n".join(lines)


#: Escapes count as rare (Arrhenius regime) when the rate is below this fraction of the
#: branch's slowest deterministic relaxation rate.
ARRHENIUS_RARE = 0.05


def arrhenius_fit(xi, rates, counts, relaxation: float, *, branch: int = 0,
                  rare: float = ARRHENIUS_RARE, min_count: int = 10) -> dict:
    """Fit ``log k = log A - barrier xi`` (weighted least squares, weights = counts, i.e.
    ``var log k = 1/count``) on the points with at least ``min_count`` escapes and
    ``k < rare * relaxation`` (escape rare against the relaxation within the branch).

    Returns a dict with ``branch``, ``barrier``, ``barrier_se``, ``prefactor``, ``xi_used``
    (NaN values if fewer than two points qualify).

    Examples
    --------
    Rates falling tenfold per 10 units of ``xi``: the barrier is ``ln(10) / 10``:

    >>> fit = arrhenius_fit([10, 20, 30], [1e-2, 1e-3, 1e-4], [100, 50, 20], relaxation=1.0)
    >>> round(fit["barrier"], 6), round(fit["prefactor"], 6), fit["xi_used"]
    (0.230259, 0.1, [10.0, 20.0, 30.0])
    """
    xi = np.asarray(xi, dtype=float)
    rates = np.asarray(rates, dtype=float)
    counts = np.asarray(counts)
    use = np.isfinite(xi) & (counts >= min_count) & (rates < rare * relaxation)
    entry = {"branch": int(branch), "barrier": float("nan"), "barrier_se": float("nan"),
             "prefactor": float("nan"), "xi_used": xi[use].tolist()}
    if use.sum() >= 2:
        x, y, w = xi[use], np.log(rates[use]), counts[use].astype(float)
        A_ = np.vstack([np.ones_like(x), -x]).T
        W = np.sqrt(w)[:, None]
        coef, *_ = np.linalg.lstsq(A_ * W, y * W[:, 0], rcond=None)
        cov = np.linalg.inv((A_ * W).T @ (A_ * W))
        entry.update(barrier=float(coef[1]), barrier_se=float(math.sqrt(cov[1, 1])),
                     prefactor=float(math.exp(coef[0])))
    return entry


def _xi_seed(seed: int, xi: float) -> int:
    """Seed of the run at ``xi`` in a study: ``100003 seed + round(1000 log10 xi) + 50000``."""
    return int(seed) * 100003 + int(round(1000 * math.log10(xi))) + 50000


def xi_study(swimmer: Swimmer, *, Ma: float, cos_psi: float, xis, n: int, t_end,
             seed: int = 0, dt=None, include_deterministic: bool = True,
             progress=None) -> XiStudy:
    """Run :func:`langevin` at each Langevin number of ``xis`` (``t_end`` a number or one per
    ``xi``), half of the trajectories started on each stable branch (bistable points only);
    the run at ``xi`` uses the seed ``100003 seed + round(1000 log10 xi) + 50000``.
    See :class:`XiStudy`.

    Examples
    --------
    The deterministic limit and two Langevin numbers at swimmer A's bistable marked point:

    >>> from symswim import load_swimmer
    >>> s = xi_study(load_swimmer("A"), Ma=0.015, cos_psi=0.01, xis=[30.0, 100.0], n=8,
    ...              t_end=40.0)
    >>> s.xi.tolist(), s.fast, s.rates.shape
    ([inf, 30.0, 100.0], 1, (3, 2))
    """
    eqs = solve(swimmer, Ma=float(Ma), cos_psi=float(cos_psi))
    stable = eqs.stable
    if len(stable) != 2:
        raise InputError(f"xi_study needs a bistable point; ({Ma}, {cos_psi}) has "
                         f"{len(stable)} stable equilibria")
    v_det = np.array([e.v_ax for e in stable])
    fast = int(np.argmax(v_det))
    relax = np.array([float(np.min(np.abs(np.real(e.eigenvalues)))) for e in stable])
    xis = [float(x) for x in xis]
    if include_deterministic and math.inf not in xis:
        xis = [math.inf] + xis
    t_ends = np.broadcast_to(np.asarray(t_end, dtype=float),
                             (len([x for x in xis if math.isfinite(x)]),))
    q0 = np.array([stable[k % 2].quaternion for k in range(n)])
    rows = _empty_columns(len(xis))
    results = []
    j = 0
    for k, xi in enumerate(xis):
        if math.isinf(xi):
            results.append(None)
            _fill_deterministic(rows, k, v_det, fast)
            continue
        # the seed depends on xi itself, so adding a point leaves the others unchanged
        r = langevin(swimmer, Ma=Ma, cos_psi=cos_psi, xi=xi, n=n, t_end=float(t_ends[j]),
                     dt=None if dt is None else dt, seed=_xi_seed(seed, xi), q0=q0,
                     burn_in=0.0, progress=progress)
        j += 1
        results.append(r)
        _fill_measured(rows, k, r, fast)
    xi_arr = np.array(xis)
    arr = tuple(arrhenius_fit(xi_arr, rows.rates[:, b], rows.counts[:, b], relax[b],
                              branch=b) for b in range(2))
    return XiStudy(swimmer=swimmer.name, Ma=float(Ma), cos_psi=float(cos_psi), xi=xi_arr,
                   results=tuple(results), v_det=v_det, fast=fast, arrhenius=arr,
                   relaxation=relax, **rows.columns())


def _fill_deterministic(cols: XiColumns, k: int, v_det, fast: int):
    """Row ``k`` in the deterministic limit (no switching: once on the fast branch the swimmer
    keeps its speed), in place."""
    cols.mean_v_ax[k] = v_det.mean()
    cols.mean_v_ax_ci[k] = (v_det.mean(), v_det.mean())
    cols.v_branch[k] = v_det
    cols.v_long[k] = v_det[fast]
    cols.v_long_ci[k] = (v_det[fast], v_det[fast])


def _fill_measured(cols: XiColumns, k: int, r: LangevinResult, fast: int):
    """Row ``k`` from the run ``r``, in place: rates per branch, and the long-run fraction on
    the fast branch from the two-state balance (interval from the rate intervals' extremes)."""
    slow = 1 - fast
    cols.mean_v_ax[k] = r.mean_v_ax
    cols.mean_v_ax_ci[k] = r.mean_v_ax_ci
    for b in r.branches:
        cols.rates[k, b.index] = b.rate
        cols.rates_ci[k, b.index] = b.rate_ci
        cols.counts[k, b.index] = b.count
        cols.v_branch[k, b.index] = b.v_ax
    ks, kf = cols.rates[k, slow], cols.rates[k, fast]
    (ksl, ksh), (kfl, kfh) = cols.rates_ci[k, slow], cols.rates_ci[k, fast]
    if ks + kf > 0:
        pf = ks / (ks + kf)
        lo = ksl / (ksl + kfh) if ksl + kfh > 0 else 0.0
        hi = ksh / (ksh + kfl) if ksh + kfl > 0 else 1.0
        cols.fraction_fast[k], cols.fraction_fast_ci[k] = pf, (lo, hi)
        vf, vs = cols.v_branch[k, fast], cols.v_branch[k, slow]
        cols.v_long[k] = pf * vf + (1 - pf) * vs
        cols.v_long_ci[k] = sorted([lo * vf + (1 - lo) * vs, hi * vf + (1 - hi) * vs])


def helix_comparison(swimmer: Swimmer, *, xis, ratios, n: int, t_end: float,
                     cos_psi: float = 0.0, seed: int = 0, progress=None) -> list:
    """Forced rotation rate, precession angle and speed against ``Ma / Ma_stepout`` for each
    ``xi`` (the observables of Tripathi et al. 2025), from uniformly random starts with a
    burn-in of ``0.3 t_end``. Returns one dict per ``xi`` (``rotation`` is the mean
    rotation rate divided by ``Ma``).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> rows = helix_comparison(load_swimmer("A"), xis=[100.0], ratios=[0.5], n=8, t_end=40.0)
    >>> len(rows), rows[0]["ratio"], round(rows[0]["Ma_stepout"], 4)
    (1, [0.5], 0.0333)
    """
    ma_so = stepout_mason(swimmer, cos_psi=cos_psi)
    rows = []
    for j, xi in enumerate(xis):
        row = {"xi": float(xi), "ratio": [], "Ma": [], "rotation": [], "rotation_ci": [],
               "sin": [], "sin_ci": [], "v": [], "v_ci": [], "Ma_stepout": ma_so}
        for i, r in enumerate(ratios):
            Ma = float(r) * ma_so
            res = langevin(swimmer, Ma=Ma, cos_psi=cos_psi, xi=xi, n=n, t_end=t_end,
                           burn_in=0.3 * t_end, seed=seed + 100 * j + i, cores=False,
                           progress=progress)
            row["ratio"].append(float(r))
            row["Ma"].append(Ma)
            row["rotation"].append(res.rotation_rate / Ma)
            row["rotation_ci"].append([c / Ma for c in res.rotation_rate_ci])
            row["sin"].append(res.sin_precession)
            row["sin_ci"].append(list(res.sin_precession_ci))
            row["v"].append(res.mean_v_ax)
            row["v_ci"].append(list(res.mean_v_ax_ci))
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------------------------
# Physical meaning: the smallest useful swimmer
# ---------------------------------------------------------------------------------------------

#: Boltzmann constant [J/K] (exact, SI 2019).
K_B = 1.380649e-23
#: Room temperature [K] (20 °C, the temperature of the default viscosity of water).
ROOM_TEMPERATURE = 293.15


@dataclasses.dataclass(frozen=True)
class SizeLimit:
    """Smallest size at which the fast branch is still worth reaching.

    Scaling assumption: the swimmer is scaled geometrically at a fixed magnetisation per
    volume, ``|m| = mu l^3`` (``mu = moment / length^3`` of the reference data). Then at fixed
    ``Ma`` and field, ``t_c = eta / (mu B)`` and ``Ma = 2 pi f eta / (mu B)`` do not depend on
    ``l``; only ``xi = mu l^3 B / (k_B T)`` does, and speeds scale as ``l``.

    Attributes
    ----------
    field, frequency : float
        Operating field [T] (the largest the rig allows at this ``Ma``: ``B <= field_max``
        and ``f = Ma mu B / (2 pi eta) <= frequency_max``) and frequency [Hz].
    time_unit : float
        ``t_c`` [s].
    xi_required : float
        Smallest ``xi`` meeting both criteria (NaN if none does).
    length : float
        ``l_min = (xi_required k_B T / (mu B))^(1/3)`` [m].
    speed : float
        Deterministic fast-branch speed at ``l_min`` [m/s].
    criterion : str
        How ``xi_required`` was obtained (measured point or Arrhenius extrapolation).
    operation_time, speed_fraction, temperature : float
        The criteria: escape time from the fast branch ``> operation_time`` [s] and the mean
        speed on it ``>= (1 - speed_fraction)`` times the deterministic one; ``T`` [K].
    xi_speed, xi_escape : float
        ``xi`` needed by each criterion separately.

    Examples
    --------
    Returned by :func:`smallest_size` (see there):

    >>> from symswim import load_swimmer
    >>> from symswim.rig import Rig
    >>> from symswim.swimmer import Physical
    >>> study = xi_study(load_swimmer("A"), Ma=0.015, cos_psi=0.01, xis=[3.0], n=8, t_end=30.0)
    >>> rig = Rig(field_max=12e-3, frequency_max=100.0, sample_rate=1e3)
    >>> lim = smallest_size(study, Physical(length=2e-6, moment=4e-14), rig, operation_time=1.0)
    >>> lim.frequency <= 100.0 * (1 + 1e-12), lim.operation_time
    (True, 1.0)
    >>> lim.as_dict()["criterion"] == lim.criterion
    True
    """

    field: float
    frequency: float
    time_unit: float
    xi_required: float
    length: float
    speed: float
    criterion: str
    operation_time: float
    speed_fraction: float
    temperature: float
    xi_speed: float
    xi_escape: float

    @property
    def success(self) -> bool:
        """Some Langevin number meets both criteria (``xi_required`` finite)."""
        return math.isfinite(self.xi_required)

    @property
    def message(self) -> str:
        """The smallest length, or why there is none."""
        if not self.success:
            return f"no Langevin number meets the criteria ({self.criterion})"
        return f"l_min = {self.length:.3g} m at {self.field:.3g} T ({self.criterion})"

    def as_dict(self) -> dict:
        """JSON-ready: every field (NaN as ``None``), with ``success`` and ``message``."""
        return jsonable({"success": self.success, "message": self.message}
                        | dataclasses.asdict(self))


def smallest_size(study: XiStudy, physical, rig, *, operation_time: float,
                  speed_fraction: float = 0.1,
                  temperature: float = ROOM_TEMPERATURE) -> SizeLimit:
    """The smallest swimmer (same shape, same magnetisation per volume as ``physical``) whose
    fast branch survives an operation of ``operation_time`` seconds at a speed within
    ``speed_fraction`` of the deterministic one, driven by ``rig`` at the study's ``Ma``.

    The speed criterion uses the measured speed on the fast branch (the smallest measured
    ``xi`` from which on every larger one meets it); the escape criterion ``k_fast(xi) t_c
    < 1 / t_op`` uses the 95 % upper bound of the measured rates where it suffices, otherwise
    the Arrhenius fit of the fast branch (extrapolation, stated in ``criterion``).

    Examples
    --------
    The operating field is the rig's largest at which ``Ma = 0.015`` stays below its 100 Hz:

    >>> import math
    >>> from symswim import load_swimmer
    >>> from symswim.rig import Rig
    >>> from symswim.swimmer import Physical
    >>> study = xi_study(load_swimmer("A"), Ma=0.015, cos_psi=0.01, xis=[3.0], n=8, t_end=30.0)
    >>> ph = Physical(length=2e-6, moment=4e-14)
    >>> rig = Rig(field_max=12e-3, frequency_max=100.0, sample_rate=1e3)
    >>> lim = smallest_size(study, ph, rig, operation_time=1.0)
    >>> mu = 4e-14 / (2e-6) ** 3
    >>> math.isclose(lim.field, 2 * math.pi * 100.0 * ph.viscosity / (mu * 0.015))
    True
    """
    mu = physical.moment / physical.length**3
    eta = physical.viscosity
    Ma = study.Ma
    B = rig.field_max
    if Ma > 0:
        B = min(B, 2 * math.pi * rig.frequency_max * eta / (mu * Ma))
    tc = eta / (mu * B)
    f = Ma / (2 * math.pi * tc)
    fin = np.isfinite(study.xi)
    xi = study.xi[fin]
    order = np.argsort(xi)
    xi = xi[order]
    fast = study.fast
    vb = study.v_branch[fin, fast][order]
    ok_speed = vb >= (1 - speed_fraction) * study.v_det[fast]
    # smallest xi such that every larger measured xi also passes
    xi_speed = float("nan")
    for k in range(xi.size):
        if np.all(ok_speed[k:]):
            xi_speed = float(xi[k])
            break
    k_max = tc / operation_time   # largest escape rate allowed, units 1/t_c
    hi = study.rates_ci[fin, fast, 1][order]
    meets = hi < k_max
    xi_escape = float("nan")
    how = "measured"
    for k in range(xi.size):
        if np.all(meets[k:]):
            xi_escape = float(xi[k])
            break
    fit = study.arrhenius[fast]
    if math.isnan(xi_escape) and np.isfinite(fit["barrier"]) and fit["barrier"] > 0:
        xi_escape = math.log(fit["prefactor"] / k_max) / fit["barrier"]
        how = (f"Arrhenius extrapolation (barrier {fit['barrier']:.3g} +- "
               f"{fit['barrier_se']:.1g})")
    elif math.isnan(xi_escape):
        how = "not reached in the study"
    xi_req = max(xi_speed, xi_escape) if not (math.isnan(xi_speed) or math.isnan(xi_escape)) \
        else float("nan")
    length = (xi_req * K_B * temperature / (mu * B)) ** (1 / 3) if np.isfinite(xi_req) \
        else float("nan")
    speed = study.v_det[fast] * mu * B * length / eta if np.isfinite(length) else float("nan")
    crit = f"speed: measured; escape: {how}"
    return SizeLimit(field=float(B), frequency=float(f), time_unit=float(tc),
                     xi_required=float(xi_req), length=float(length), speed=float(speed),
                     criterion=crit, operation_time=float(operation_time),
                     speed_fraction=float(speed_fraction), temperature=float(temperature),
                     xi_speed=xi_speed, xi_escape=float(xi_escape))
