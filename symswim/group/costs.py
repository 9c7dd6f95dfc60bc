"""Estimates of what the group commands' expensive requests cost, checked before they start
(issue 32: a request that would not finish is refused up front, naming the option that lowers
it). The rates are measured on this machine (2 cores shared, load ~2, session 6):

* :data:`SIMULATION_RATE`: :func:`symswim.group.simulate_group` at ``rtol = 1e-10`` (the
  verification of both steering formulations and every robustness trial), 1.85-1.90 s per
  swimmer per 1000 ``t_c`` (A pair, 3000 and 10000 ``t_c`` at ``Ma = 0.02``);
* :data:`MOVING_AXIS_RATE`: the full lab-frame model of the 3-D navigation, 0.65 s per
  swimmer per 1000 ``t_c`` (A pair to (20, 0, 0) and (0, 20, 0): 85 s for both, 66000 t_c);
* :data:`DRIFT_RATE`: the drift simulations of :func:`symswim.group.joint_map`, 2.4e-3 s per
  tumbling grid point per 1000 own ``t_c`` (a 40 x 40 grid of the A pair, 1445 tumbling
  points, ``t_drift = 1000``: 3.47 s including the equilibria);
* :data:`MAP_POINT_BYTES`: the map's arrays per swimmer and grid point (``solve_batch`` with
  eigenvalues: 8 equilibria x (theta, phi, index, stable, v_ax: 33 bytes, eigenvalues 48
  bytes), the map's own arrays and temporaries), rounded up to 2 kB.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..limits import check_memory
from .auto import choose_method
from .maps import joint_map
from .members import Group
from .steering import steer_problem

__all__ = ["MOVING_AXIS_RATE", "SIMULATION_RATE", "DRIFT_RATE", "MAP_POINT_BYTES", "TIME_LIMIT",
           "check_seconds", "map_cost", "NOISE_TRIAL_BYTES", "steer_cost", "MAX_INTERVALS"]

#: Most control intervals of the collocation (each has at least two elements: 2000 elements
#: per swimmer, where 2600 did not finish in 15 minutes, ``docs/group.md``).
MAX_INTERVALS = 1000

#: Seconds per swimmer per 1000 ``t_c`` of :func:`symswim.group.simulate_group` (rtol 1e-10).
SIMULATION_RATE = 1.9

#: Seconds per swimmer per 1000 ``t_c`` of :func:`symswim.group.simulate_schedule` (the
#: moving-axis model at ``rtol = 1e-7``; A pair, 66000 ``t_c``: 85 s for both swimmers).
MOVING_AXIS_RATE = 0.65

#: Seconds per tumbling grid point per 1000 own ``t_c`` of a map's drift simulations.
DRIFT_RATE = 2.4e-3

#: Bytes per swimmer and grid point of :func:`symswim.group.joint_map`.
MAP_POINT_BYTES = 2048.0

#: Bytes per swimmer, trial and Langevin number of :func:`symswim.group.noisy_robustness`
#: (its end positions, 8 bytes, and the batch's states and noise increments, ~100 doubles).
NOISE_TRIAL_BYTES = 808.0

#: Requests estimated to take longer than this many seconds are refused.
TIME_LIMIT = 3600.0


def check_seconds(need: float, what: str, option: str, *, limit: float = TIME_LIMIT) -> None:
    """Refuse (one-line :class:`~symswim.errors.InputError`) a request estimated at ``need``
    seconds above ``limit``, naming the option that lowers it.

    Examples
    --------
    >>> check_seconds(10.0, "a small map", "--n-Ma")
    >>> check_seconds(1e9, "a map of 1e10 points", "--n-Ma / --n-cos-psi")
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: a map of 1e10 points would take about 1e+09 s (estimated from \
measured rates), more than the limit of 3600 s: lower --n-Ma / --n-cos-psi
    """
    if not need <= limit:                 # NaN and inf refused too
        raise InputError(f"{what} would take about {need:.3g} s (estimated from measured "
                         f"rates), more than the limit of {limit:.4g} s: lower {option}")


def map_cost(group, n_Ma: int, n_cos_psi: int, *, Ma_range, cos_psi_range, drift: bool,
             t_drift: float | None, limit: float = 600.0) -> float:
    """Check a joint map's memory and time before it starts; returns the estimated seconds.

    The tumbling fraction of every swimmer comes from an 11 x 11 map of the same ranges
    (equilibria only, a fraction of a second); the drift length is ``t_drift`` or the map's
    default (``min(60 pi / Ma_low, 2e4)``).

    Examples
    --------
    >>> from symswim.group import load_group
    >>> g = load_group("A_pair")
    >>> map_cost(g, 61, 41, Ma_range=(0.0007, 0.04), cos_psi_range=(-0.2, 0.2), drift=True,
    ...          t_drift=None) < 600
    True
    >>> map_cost(g, 400, 400, Ma_range=(0.0007, 0.04), cos_psi_range=(-0.2, 0.2),
    ...          drift=True, t_drift=None)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: a joint map of 400 x 400 points with drift simulations of \
2e+04 t_c would take about 7.43e+03 s (estimated from measured rates), more than the limit \
of 600 s: lower --n-Ma / --n-cos-psi, --t-drift, or give --no-drift
    """
    pts = float(n_Ma) * float(n_cos_psi)
    check_memory(MAP_POINT_BYTES * pts * len(group), f"a joint map of {n_Ma} x {n_cos_psi} "
                 f"points", "--n-Ma / --n-cos-psi")
    seconds = 2.0 * DRIFT_RATE * pts * len(group) / 1000.0     # the equilibria alone
    if drift:
        coarse = joint_map(group, np.linspace(*Ma_range, 11), np.linspace(*cos_psi_range, 11),
                           drift=False)
        frac = float(np.mean(coarse.stable_count == 0))
        Ma_low = float(Ma_range[0]) if Ma_range[0] > 0 else float(Ma_range[1]) / 10
        T = t_drift if t_drift is not None else min(60 * math.pi / Ma_low, 2e4)
        seconds += DRIFT_RATE * frac * pts * len(group) * T / 1000.0
        what = f"a joint map of {n_Ma} x {n_cos_psi} points with drift simulations of {T:.3g} t_c"
        check_seconds(seconds, what, "--n-Ma / --n-cos-psi, --t-drift, or give --no-drift",
                      limit=limit)
    else:
        check_seconds(seconds, f"a joint map of {n_Ma} x {n_cos_psi} points",
                      "--n-Ma / --n-cos-psi", limit=limit)
    return seconds


def steer_cost(group: Group, targets, *, N: int = 6, robustness: int = 0,
               noise_trials: int = 0, langevin: int = 0, **problem) -> float:
    """Check a steering request before it starts; returns the estimated seconds of its
    simulations (at least three of the horizon's lower bound for the verifications, one per
    robustness trial), refused above :data:`TIME_LIMIT`; the thermal-noise trials' memory is
    checked too.

    Examples
    --------
    >>> from symswim.group import load_group
    >>> g = load_group("A_pair")
    >>> steer_cost(g, [20.0, -20.0]) < 600
    True
    >>> steer_cost(g, [1e6, -1e6])
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: steering to targets 1e+06 l away ...: lower --targets (closer...)
    """
    if int(N) > MAX_INTERVALS:
        raise InputError(f"--N must be at most {MAX_INTERVALS} (each collocation interval "
                         f"has at least two elements), got {int(N)}")
    prob = steer_problem(group, targets, **problem)
    T = choose_method(group, prob).horizon
    one = SIMULATION_RATE * len(group) * T / 1000.0
    far = float(np.max(np.abs(prob.X - prob.z0)))
    check_seconds(3 * one, f"steering to targets {far:.3g} l away (a horizon of at least "
                  f"{T:.3g} t_c)", "--targets (closer targets)")
    if robustness:
        check_seconds(float(robustness) * one, f"{int(robustness)} robustness trials of at "
                      f"least {T:.3g} t_c", "--robustness")
    if noise_trials and langevin:
        check_memory(NOISE_TRIAL_BYTES * float(noise_trials) * len(group) * langevin,
                     f"{int(noise_trials)} noisy trials per swimmer and Langevin number",
                     "--noise-trials")
    return 3 * one + float(robustness) * one
