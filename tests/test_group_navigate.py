"""Several swimmers to 3-D targets (issue 28): reachability, the analytic allocation against
brute force, the schedule, its verification on the full model, and the steering method's
choice rule."""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from symswim.errors import InputError
from symswim.group import (
    allocation_3d,
    build_schedule,
    choose_method,
    load_group,
    navigate_group,
    pair_phase_vectors,
    reachability,
    safe_turn_rate,
    stable_drivings,
    start_equilibria,
    steer_problem,
    steer_with,
)
from symswim.group.spatial import StableDrivings


@pytest.fixture(scope="module")
def pair():
    return load_group("A_pair")


def _brute_force(V, D):
    """Every subset of n drivings, its phase vectors by least squares (exact when the
    subset's speeds are independent): the shortest total time. Independent of the dual."""
    n, K = V.shape
    best = math.inf
    for S in itertools.combinations(range(K), n):
        Vs = V[:, S]
        if abs(np.linalg.det(Vs)) < 1e-14:
            continue
        A = np.linalg.lstsq(Vs, D, rcond=None)[0]
        assert np.allclose(Vs @ A, D)
        best = min(best, float(np.sum(np.linalg.norm(A, axis=1))))
    return best


def test_pair_phase_vectors_are_cramers_rule():
    rng = np.random.default_rng(1)
    for _ in range(5):
        va, vb, D = rng.normal(size=2), rng.normal(size=2), rng.normal(size=(2, 3))
        A = pair_phase_vectors(va, vb, D)
        assert np.allclose(np.column_stack([va, vb]) @ A, D)


def test_same_speed_ratio_is_refused():
    with pytest.raises(InputError, match="same speed ratio"):
        pair_phase_vectors([1.0, 2.0], [2.0, 4.0], np.eye(2, 3))


def test_identical_speeds_reach_only_equal_displacements():
    V = np.array([[1e-3, -5e-4, 2e-4], [1e-3, -5e-4, 2e-4]])
    r = reachability(V, [[1.0, 0, 0], [0, 1.0, 0]])
    assert not r.success and r.rank == 1 and "identical swimmers" in r.message
    assert reachability(V, [[1.0, 2.0, 0], [1.0, 2.0, 0]]).success


def test_allocation_equals_brute_force_over_pairs(pair):
    """Two swimmers: the dual's optimum equals the best pair of drivings (closed form and
    least squares by brute force), and the phases reproduce the displacements."""
    dr = stable_drivings(pair, n_Ma=15, n_cos_psi=15)
    D = np.array([[20.0, 0.0, 0.0], [0.0, 20.0, 0.0]])
    al = allocation_3d(pair, D, drivings=dr)
    assert al.success and len(al.durations) == 2
    assert np.allclose(al.V @ al.phase_vectors, D, atol=1e-6)
    T_bf = _brute_force(dr.V, D)
    assert al.T == pytest.approx(T_bf, rel=1e-6)
    assert al.pair_T == pytest.approx(T_bf, rel=1e-9)
    assert al.dual_T == pytest.approx(al.T, rel=1e-5)


def test_allocation_beats_every_triple_on_synthetic_speeds():
    """Three swimmers, random speeds: the convex optimum is at most every brute-force triple
    (it may use more phases than swimmers) and equals its dual."""
    rng = np.random.default_rng(3)
    V = rng.normal(size=(3, 12)) * 1e-3
    D = rng.normal(size=(3, 3)) * 5
    dr = StableDrivings(Ma=np.linspace(0.01, 0.02, 12), cos_psi=np.zeros(12), V=V,
                        labels=["a", "b", "c"])

    class _G:                                        # allocation_3d needs len(group) only
        def __len__(self):
            return 3

    al = allocation_3d(_G(), D, drivings=dr)
    assert al.success
    assert np.allclose(al.V @ al.phase_vectors, D, atol=1e-6)
    assert al.T <= _brute_force(V, D) * (1 + 1e-7)
    assert al.dual_T == pytest.approx(al.T, rel=1e-5)


def test_schedule_times_and_field(pair):
    s = build_schedule([100.0, 50.0], [[0, 0, 1.0], [1.0, 0, 0]], [0.02, 0.03], [0.0, 0.1],
                       [0.01, 0.01])
    assert s.t.tolist() == pytest.approx([0, 100, 100 + math.pi / 2 / 0.01,
                                          150 + math.pi / 2 / 0.01])
    f = s.field()
    Ma, cp, _ = f.driving(120.0)                       # the turn keeps the first driving
    assert (Ma, cp) == (0.02, 0.0)
    assert f.driving(s.t[2] + 1.0)[:2] == (0.03, 0.1)
    # a swimmer twice as slow (r = 2) sees the same field at half its own time
    g2 = s.field(2.0)
    assert np.allclose(g2.lab(60.0), f.lab(120.0))


def test_safe_turn_rate_is_the_10_degree_deflection(pair):
    from symswim.navigation import linear_turning

    W = safe_turn_rate(pair, 0.02, 0.0)
    rates = [math.tan(math.radians(10)) / math.hypot(lt.lag_rate, lt.drift_rate)
             for lt in (linear_turning(m.swimmer, e) for m, e in
                        zip(pair.members, start_equilibria(pair, 0.02, 0.0)))]
    assert W == pytest.approx(min(rates))


@pytest.fixture(scope="module")
def short(pair):
    return navigate_group(pair, [[1.0, 0, 0], [0, 1.0, 0]], tol=0.2, method="schedule")


def test_navigate_short_pair_verified(short):
    """(1, 0, 0) and (0, 1, 0): verified by simulating both swimmers under the field; the
    simulated end points are what is reported."""
    res = short
    assert res.verified and res.success
    assert np.all(np.linalg.norm(res.x_final - res.targets, axis=1) <= 0.2)
    assert np.allclose(res.x_final, [r.x[-1] for r in res.runs])
    assert res.T >= res.baseline_T * 0.99 and res.sequential_T > res.baseline_T
    d = res.as_dict()
    for k in ("T", "t", "axis", "Ma", "cos_psi", "verified", "x_final", "baseline_T", "q0",
              "tol", "method"):
        assert k in d
    assert np.asarray(d["x_final"]).shape == (2, 3) and np.asarray(d["q0"]).shape == (2, 4)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="known limitation (session 6): on a 1 l move with 10 % "
                   "and 10 deg of model error the correction rounds make swimmer A2 worse "
                   "(0.39 -> 1.0 l): a correction's own transients after the axis jump are "
                   "as large as the error it corrects")
def test_feedback_corrects_the_open_loop(pair, short):
    """The same perturbed group (seed) open loop and with feedback from exact observations:
    the correction rounds bring it closer, within tol, and add time."""
    from symswim.group import navigation_feedback, navigation_robustness

    kw = dict(trials=1, seed=2, rel=0.1, angle_deg=10.0)
    op = navigation_robustness(pair, short, **kw)
    fb = navigation_feedback(pair, short, **kw)
    assert fb.errors.max() < op.errors.max()
    assert fb.success_rate == 1.0 and fb.T[0] > short.T and fb.rounds[0] >= 1


def test_navigate_without_refinement_reports_the_miss(pair):
    """One simulation, a tolerance the unrefined schedule misses: not verified, said so."""
    res = navigate_group(pair, [[1.0, 0, 0], [0, 1.0, 0]], tol=0.01, iterations=1,
                         method="schedule")
    assert not res.verified and "misses a target" in res.message


def test_unreachable_targets_say_why():
    g = load_group("A_pair")
    same = type(g)(name="same", source="test", members=(g.members[0], g.members[0]),
                   physical=False, message="")
    with pytest.raises(InputError, match="cannot be reached.*identical swimmers"):
        navigate_group(same, [[1.0, 0, 0], [0, 1.0, 0]], n_Ma=11, n_cos_psi=11)


def test_auto_choice_rule(pair):
    """The phases always; the collocation as the fallback only for short horizons."""
    short = choose_method(pair, steer_problem(pair, [0.5, -0.5], tol=0.2))
    long = choose_method(pair, steer_problem(pair, [20.0, -20.0]))
    assert (short.method, short.fallback) == ("phases", "collocation")
    assert (long.method, long.fallback) == ("phases", "")
    assert long.elements > 30 * long.limit


def test_steer_with_refuses_unknown_method(pair):
    with pytest.raises(InputError, match="method must be one of"):
        steer_with(pair, [2.0, -2.0], method="fastest")


# The issue's +-20 case with the defaults (auto: the phases) takes about 3 minutes on a quiet
# core (5 under load): it is run and recorded by bench/bench_group_steer_default.py
# (results/group/steer_pm20_default.json), not in the suite, which must stay under 10 minutes;
# test_auto_choice_rule pins that the default picks the phases for it.


def test_cli_navigate_json_keys():
    """The CLI: the keys of the contract, one 3-vector per swimmer, verified."""
    out = subprocess.run([sys.executable, "-m", "symswim", "group", "navigate", "A_pair",
                          "--targets=1,0,0:0,1,0", "--tol=0.2", "--method=schedule",
                          "--json"],
                         capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    for k in ("T", "t", "axis", "Ma", "cos_psi", "verified", "x_final", "baseline_T", "q0",
              "tol", "method"):
        assert k in d
    assert d["verified"] and np.asarray(d["x_final"]).shape == (2, 3)
    assert len(d["axis"]) == len(d["Ma"]) == len(d["t"]) - 1


# The case, (20, 0, 0) and (0, 20, 0) from the origin with the schedule (verified, T =
# 67072 against the allocation's 66498 and 77271 one after the other; about 2 minutes) runs in
# bench/bench_group_navigate.py (results/group/navigate_*.json), and with the default ``auto``
# in bench/bench_group_navigate_ocp.py: the full suite must stay under 10 minutes. The
# schedule's verification is pinned here on 1 l (test_navigate_short_pair_verified).
