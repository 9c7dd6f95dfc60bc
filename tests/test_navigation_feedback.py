"""Navigation in closed loop (issue 27 item 5, symswim.navigation.feedback): the filter, the
re-planning controller against the planner, the closed loop on the full model, thermal noise,
the CLI's --feedback and its refusals. The 30-trial "Must show" is bench/bench_navigation_
feedback.py (results/navigation/feedback.json)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from symswim import InputError, load_swimmer
from symswim import feedback as fb
from symswim.cli import main
from symswim.navigation import feedback as F
from symswim.navigation.obstacles import Box, Obstacles, Sphere
from symswim.navigation.planner import plan_navigation

A = load_swimmer("A")
KW = dict(Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0.0, 0.0))


@pytest.fixture(scope="module")
def plan():
    """Two body lengths straight ahead, tolerance 0.3 (planned, not verified)."""
    return plan_navigation(A, start=[0, 0, 0], target=[2, 0, 0], tol=0.3, N=10, verify=False,
                           **KW)


def test_backoff_is_three_sigma_of_the_filters_fixed_point(plan):
    """Reference: iterate the Kalman recursion P <- (P + Q) R / (P + Q + R) to its fixed
    point (independent of the closed form in NavigationMPC)."""
    mpc = F.NavigationMPC(plan, sample=100.0, N=10, noise=0.5, model_error=0.1)
    Q, R, P = mpc.q_step, 0.25, 0.0
    for _ in range(200000):
        P = (P + Q) * R / (P + Q + R)
    assert mpc.backoff == pytest.approx(3 * math.sqrt(P), rel=1e-6)
    assert F.NavigationMPC(plan, sample=100.0, N=10).backoff == 0.0


def test_first_replan_is_the_planners_plan(plan):
    """With aim = 1 and the plan's N the controller's first plan is the planner's OCP solved
    from the start: the same T (the controller's duration bounds differ, not the optimum)."""
    mpc = F.NavigationMPC(plan, sample=100.0, N=10, aim=1.0)
    assert mpc.T_sol == pytest.approx(plan.T, rel=1e-4)


def test_nominal_closed_loop_without_noise_lands_in_the_plans_time(plan):
    trial = F.navigation_closed_loop(F.NavigationMPC(plan, sample=200.0, N=10), A)
    assert trial.success, trial.message
    assert trial.miss <= 0.5 * plan.tol
    # the controller aims at half the tolerance: a little longer than the plan
    assert plan.T <= trial.T <= 1.1 * plan.T
    assert trial.solver_failures == 0 and trial.steps >= 5


def test_closed_loop_keeps_off_the_obstacle_under_model_error():
    """A perturbed swimmer (10 %, 10 degrees) with camera noise around a sphere: the back-off
    keeps the true path clear of the obstacle."""
    obs = Obstacles(spheres=(Sphere((1.5, 0.0, 0.0), 0.6),), clearance=0.1,
                    box=Box((-2.0, -3.0, -3.0), (5.0, 3.0, 3.0)))
    p = plan_navigation(A, start=[0, 0, 0], target=[3, 0, 0], obstacles=obs, tol=0.5, N=12,
                        verify=False, **KW)
    r = F.navigation_feedback(p, A, sample=160.0, trials=1, rel=0.1, deg=10.0, noise=0.3,
                              delay=80.0, seed=3)
    t = r.trials[0]
    assert t.success, t.message
    assert t.min_clearance >= obs.clearance and t.miss <= p.tol
    assert r.solve_time_mean < 0.5 and r.as_dict()["trials"] == 1


def test_langevin_without_noise_is_the_deterministic_model(plan):
    """xi = inf: the geometric Heun steps (order 2) against DOP853 over one field period of a
    turning axis, from the branch's equilibrium."""
    eq = plan.model.equilibrium
    Tp = 2 * math.pi / eq.Ma
    runs = []
    for xi in (None, math.inf):
        tr = F._Truth(A, eq, plan, langevin=xi, rng=np.random.default_rng(0))
        assert tr.apply(np.array([0.0, 0.0, plan.model.W_safe]), Tp)
        runs.append(tr.y)
    assert np.linalg.norm(runs[1][:3] - runs[0][:3]) < 1e-4 * np.linalg.norm(runs[0][:3])
    assert abs(abs(runs[1][3:] @ runs[0][3:]) - 1) < 1e-6


def test_langevin_truth_is_the_brownian_model(plan):
    """The closed loop's thermal noise is symswim.brownian's (its free-sphere, Boltzmann and
    rotating-frame checks are in tests/test_brownian.py): a truth held on its axis under noise
    takes the same path as brownian() with the same generator, default step (the field's rate
    included), start and field."""
    from symswim.brownian import EnvironmentDynamics, brownian, step_limits
    from symswim.navigation.field import AxisPath, MovingAxisField

    eq = plan.model.equilibrium
    tr = F._Truth(A, eq, plan, langevin=300.0, rng=np.random.default_rng(5))
    y0 = tr.y.copy()
    assert tr.apply(np.zeros(3), 40.0, outputs=4)
    n0 = np.asarray(plan.axis_nodes[0], float)
    field = MovingAxisField(AxisPath(t=[0.0, 40.0], axes=[n0, n0],
                                     frame0=AxisPath.fixed(n0).frame0),
                            Ma=plan.model.Ma, cos_psi=plan.model.cos_psi)
    dyn = EnvironmentDynamics(A, field=field)   # the default step includes the field's rate
    n = max(4, math.ceil(40.0 / step_limits(dyn, 300.0, None) - 1e-9))
    run = brownian(dyn, xi=300.0, t_end=40.0, dt=40.0 / n,
                   x0=y0[:3], q0=y0[3:7], seed=np.random.default_rng(5), n_out=5)
    assert np.allclose(tr.y[:3], run.x[0, -1], atol=1e-12)
    assert np.linalg.norm(tr.y[:3] - y0[:3]) > 1e-3   # it moved (swimming and noise)


@pytest.mark.parametrize("kw, fragment", [
    (dict(sample=0.0), "--sample must be finite and > 0"),
    (dict(sample=math.inf), "--sample must be finite and > 0"),
    (dict(sample=10.0, noise=-1.0), "--noise must be finite and >= 0"),
    (dict(sample=10.0, delay=math.nan), "--delay must be finite and >= 0"),
    (dict(sample=10.0, trials=0), "--trials must be an integer in [1, 10000]"),
    (dict(sample=10.0, trials=10 ** 9), "--trials must be an integer in [1, 10000]"),
    (dict(sample=10.0, rel=0.6), "--perturb must be REL in [0, 0.5]"),
    (dict(sample=10.0, langevin=0.0), "--langevin must be > 0"),
])
def test_bad_options_are_one_line(kw, fragment):
    with pytest.raises(InputError) as e:
        fb.check_feedback_options(**kw)
    assert fragment in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("kw, fragment", [
    (dict(sample=1e-6), "re-plans per trial"),
    (dict(sample=1e9), "longer than the closed loop's time limit"),
    (dict(sample=100.0, delay=1e9), "no measurement would arrive"),
])
def test_expensive_or_pointless_studies_are_refused_up_front(plan, kw, fragment):
    with pytest.raises(InputError, match=fragment):
        F.navigation_feedback(plan, A, trials=1, **kw)


def test_cli_feedback_keys(capsys):
    code = main(["navigate", "A", "--to=2,0,0", "--tol=0.3", "--Ma-bounds=0,0.026", "--N=10",
                 "--no-baseline", "--feedback", "--sample=300", "--noise=0.1", "--delay=100",
                 "--trials=1", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    for key in ("success_rate", "T_mean", "solve_time_mean", "trials", "feedback_message"):
        assert key in d, key
    assert d["trials"] == 1 and d["success_rate"] == 1.0 and d["success"] is True
