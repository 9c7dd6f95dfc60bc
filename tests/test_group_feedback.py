"""The navigated group in closed loop (issue 28 item 3): the true group's simulation against
the navigation's own, the thermal scheme's deterministic limit against the full model, the
speed filter against a batch least squares, and the re-planning controller on a 1 l move."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symswim.errors import InputError
from symswim.group import (
    GroupMPC,
    GroupTruth,
    group_closed_loop,
    group_feedback,
    load_group,
    navigate_group,
    schedule_plan,
    simulate_schedule,
)
from symswim.group.feedback import SpeedFilter, exposure


@pytest.fixture(scope="module")
def pair():
    return load_group("A_pair")


@pytest.fixture(scope="module")
def short(pair):
    return navigate_group(pair, [[1.0, 0, 0], [0, 1.0, 0]], tol=0.2, method="schedule")


@pytest.fixture(scope="module")
def mpc(pair, short):
    return GroupMPC(pair, short, sample=200.0)


def test_open_loop_truth_is_the_navigations_simulation(pair, short, mpc):
    """The schedule applied unchanged by the closed loop's truth (its own field, frame and
    phase) ends where :func:`simulate_schedule` (one field for the whole schedule) does."""
    tr = group_closed_loop(mpc, pair, open_loop=True)
    ref = np.array([r.x[-1] for r in simulate_schedule(pair, short.schedule,
                                                       start=short.start)])
    assert np.allclose(tr.x_final, ref, atol=1e-6)
    assert tr.T == pytest.approx(short.T)


def test_plan_applied_in_chunks_is_the_whole(pair, mpc, short):
    """Sample by sample (the frame and the field angle carried on) is the same field."""
    plan = schedule_plan(short.schedule, mpc.Ma, mpc.cos_psi)
    whole, chunks = GroupTruth(pair, mpc), GroupTruth(pair, mpc)
    whole.apply(plan, plan.T)
    s = 0.0
    for L in (700.0, 1500.0, 1000.0, 5000.0):      # cuts inside a hold, the turn, the last
        L = min(L, plan.T - s)
        chunks.apply(plan.after(s), L)
        s += L
    assert chunks.t == pytest.approx(plan.T)
    assert np.allclose(chunks.x, whole.x, atol=1e-6)
    assert np.allclose(np.abs(np.sum(chunks.p * whole.p, axis=1)), 1.0, atol=1e-8)


def test_langevin_scheme_without_noise_is_the_full_model(pair, mpc, short):
    """xi = inf: symswim.brownian's lab-frame predictor-corrector steps (the thermal truth's
    integrator) follow the full model (DOP853) through a hold and part of the turn; the
    reference is independent (the lab-frame ODE, adaptive)."""
    plan = schedule_plan(short.schedule, mpc.Ma, mpc.cos_psi)
    det = GroupTruth(pair, mpc)
    heun = GroupTruth(pair, mpc, langevin=math.inf, rng=np.random.default_rng(0))
    for truth in (det, heun):
        truth.apply(plan, 1800.0)
    moved = np.linalg.norm(det.x - short.start, axis=1)
    assert np.all(moved > 0.5)
    # measured 4.9e-7 l here and 2.8e-5 l over the whole schedule (4248 t_c) at the default
    # step (1/50 of the turning time); the magnetic-frame Heun scheme it replaced: 2.8e-4 l
    assert np.max(np.linalg.norm(heun.x - det.x, axis=1)) < 1e-5


def test_exposure_of_a_turn_against_quadrature():
    """``int n dt`` over part of a turn: closed form against the trapezoidal rule."""
    u, p, W = np.array([0, 0, 1.0]), np.array([0.6, 0.8, 0]), 0.01
    C = exposure([(10.0, 200.0, u, p, W, 1)], 50.0, 150.0, 2)
    s = np.linspace(40.0, 140.0, 20001)                   # time into the turn
    n = np.cos(W * s)[:, None] * u + np.sin(W * s)[:, None] * p
    assert np.allclose(C[:, 1], np.trapezoid(n, s, axis=0), atol=1e-6)
    assert np.all(C[:, 0] == 0)


def test_speed_filter_is_the_batch_least_squares():
    """Exact positions on a known axis history: the filter's speeds equal the least squares
    of the positions on the exposures (with the same prior), an independent computation."""
    rng = np.random.default_rng(4)
    v_true, v0, se = np.array([4e-4, -3e-4]), np.array([3.5e-4, -3.5e-4]), 0.2
    pieces, t = [], 0.0
    for k, n in ((0, [1.0, 0, 0]), (1, [0, 1.0, 0]), (0, [0, 0.6, 0.8]), (1, [0.8, 0, 0.6])):
        pieces.append((t, t + 500.0, np.array(n), np.zeros(3), 0.0, k))
        t += 500.0
    f = SpeedFilter(np.zeros(3), v0, speed_error=se, q_rate=0.0, noise=0.01)
    times = np.arange(100.0, 2001.0, 100.0)
    Z = [exposure(pieces, 0.0, tm, 2) @ v_true + 0.01 * rng.standard_normal(3) for tm in times]
    for tm, z in zip(times, Z):
        f.update(pieces, z, tm)
    # batch: minimise sum |z - C(t) v|^2 / 0.01^2 + sum ((v - v0) / (se v0))^2
    H = np.vstack([exposure(pieces, 0.0, tm, 2) / 0.01 for tm in times] +
                  [np.diag(1 / (se * np.abs(v0)))])
    b = np.concatenate([z / 0.01 for z in Z] + [v0 / (se * np.abs(v0))])
    v_ls = np.linalg.lstsq(H, b, rcond=None)[0]
    assert np.allclose(f.s[3:], v_ls, rtol=1e-6)
    assert np.allclose(f.s[3:], v_true, rtol=0.02)


def test_first_plan_lands_the_nominal_group(pair, short, mpc):
    """The re-plan from the start on the nominal speeds (its own turn model), applied whole
    to the nominal group on the full model, lands: the turn displacement model is good to
    a fraction of the tolerance."""
    plan = mpc.step(short.start, mpc.V, 0, short.schedule.axis[0])
    assert plan.success and plan.miss <= 0.25 * short.tol
    assert abs(plan.T / short.T - 1) < 0.1
    truth = GroupTruth(pair, mpc)
    truth.apply(plan, plan.T)
    assert np.max(np.linalg.norm(truth.x - short.targets, axis=1)) < short.tol


def test_bad_options():
    g = load_group("A_pair")
    with pytest.raises(InputError, match="trials must be an integer"):
        group_feedback(g, None, sample=100.0, trials=0)
    with pytest.raises(InputError, match="noise must be finite"):
        group_feedback(g, None, sample=100.0, noise=-1.0)
    with pytest.raises(InputError, match="sample must be finite"):
        GroupMPC(g, None, sample=-1.0)
    with pytest.raises(InputError, match="aim must be"):
        GroupMPC(g, None, sample=1.0, aim=2.0)

