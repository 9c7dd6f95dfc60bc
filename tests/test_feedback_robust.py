"""The closed loop's robust terminal set (issue 27 item 5, session 7): the error ball
(symswim.transition.ErrorBall) and the MPC's use of it (symswim.feedback.ShrinkingHorizonMPC
``robust=``). The 30-swimmer study is bench/bench_feedback.py (results/transition/)."""

import json

import numpy as np
import pytest

import symswim
from symswim import feedback as fb
from symswim import transition as tr
from symswim.cli import main
from symswim.dynamics import PiecewiseConstant, integrate

OP = dict(Ma=0.015, cos_psi=0.01)


@pytest.fixture(scope="module")
def A():
    return symswim.load_swimmer("A")


@pytest.fixture(scope="module")
def ball(A):
    return tr.error_ball(A, to="faster", n=4, rel=0.03, angle_deg=3.0, seed=9, **OP)


@pytest.fixture(scope="module")
def design(A):
    return tr.design_transition(A, N=10, **OP)   # T = 35.09, half a second


def test_ball_models_are_the_nominal_and_bistable_perturbed_ones(A, ball):
    assert ball.swimmers[0] is A and len(ball.swimmers) == 5
    assert all(e.equilibria.stable_count == 2 for e in ball.ends)
    # each model's certificate is its own target's
    for e, c in zip(ball.ends, ball.certs):
        assert abs(abs(float(e.target.quaternion @ c.q_star)) - 1) < 1e-12
    assert ball.success and ball.as_dict()["models"] == 5


def test_final_orientations_match_the_dynamics_integrator(ball):
    """One CVODES integration of the stacked models against symswim.dynamics.integrate
    (Dormand-Prince, each model alone, tight tolerances): a push and a hold."""
    e = ball.ends[0]
    push = PiecewiseConstant([0.0, 30.0], [0.0333], [0.16])
    Q = ball.final_orientations(e.source.quaternion, settle=400.0, control=push)
    full = tr.with_hold(push, e, hold=400.0)
    for s, q in zip(ball.swimmers, Q):
        r = integrate(s, e.source.quaternion, Ma=full, cos_psi=None, t_end=430.0,
                      position=False, rtol=1e-10, atol=1e-12)
        angle = 2 * np.arccos(min(1.0, abs(float(r.q_final[0] @ q))))
        assert angle < 1e-4, angle


def test_lands_is_the_own_certificate_of_every_model(ball):
    e = ball.ends[0]
    assert ball.lands(e.target.quaternion, settle=10.0)       # inside every certified region
    assert not ball.lands(e.source.quaternion, settle=2000.0)  # the source stays
    # a model's own target held for a while is inside its region, the test says so directly
    q = ball.final_orientations(e.target.quaternion, settle=1000.0)
    for c, qk in zip(ball.certs, q):
        assert tr.in_certified_region(c, qk)


def test_mpc_holds_in_the_ball_and_replans_outside_it(design, ball):
    """After the main steering (the first plan ends within the 40-long sample) the
    controller holds, without a re-solve, where every model of the ball lands, and re-plans
    on the nominal model where they do not."""
    mpc = fb.ShrinkingHorizonMPC(design, sample=40.0, symbolic=None, robust=ball)
    e = design.endpoints
    first = mpc.step(e.source.quaternion, 0.0)
    assert first.success and 0 < first.T_plan < 40.0
    held = mpc.step(e.target.quaternion, 40.0)
    assert held.T_plan == 0.0 and "every model of the error ball lands" in held.message
    again = mpc.step(e.source.quaternion, 80.0)
    assert again.T_plan > 0.0 and "error ball lands" not in again.message


def test_without_a_ball_the_controller_is_the_previous_one(A, design):
    """robust=None: the trial of the base commit 892f38d (values recorded there with this
    script: T, steps, the planned durations)."""
    sw = tr.perturbed_swimmers(A, 1, rel=0.03, angle_deg=3.0, seed=5, bistable_at=(0.015,
                                                                                   0.01))[0]
    mpc = fb.ShrinkingHorizonMPC(design, sample=10.0, symbolic=None)
    r = fb.closed_loop(mpc, sw, noise=0.01, seed=3, max_time=300.0)
    assert r.success and r.steps == 30
    assert r.T == pytest.approx(40.65620164301279, rel=1e-6)
    np.testing.assert_allclose(r.T_plans[:5], [33.80847929033886, 24.556355831602946,
                                               14.83034861047105, 3.872137092938857,
                                               0.6562016430127949], rtol=1e-5)


def test_cli_feedback_reports_the_ball_and_its_message(capsys):
    code = main(["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster", "--N=10",
                 "--no-retry", "--feedback", "--sample=40", "--trials=1", "--robust-models=2",
                 "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert d["robust_models"] == 2 and "robust terminal set of 3 models" in d[
        "feedback_message"]
    # the design's own success and message are not overwritten by the study's
    assert d["message"] != d["feedback_message"] and d["success"] is True
