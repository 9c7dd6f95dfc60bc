"""Feedback (symswim.feedback): the measurement-noise model, the shrinking-horizon MPC in closed
loop with the dynamics module on perturbed swimmers, warm re-solves of the built OCP, and the
CLI's --feedback options (contract keys, bad inputs)."""

import json
import math

import numpy as np
import pytest

import symswim
from symswim import feedback as fb
from symswim import transition as tr
from symswim.cli import main
from symswim.dynamics import quaternion_distance

A_KW = dict(Ma=0.015, cos_psi=0.01, Ma_bounds=(0.0, 0.0333), cos_psi_bounds=(-0.16, 0.16))
A_CLI = ["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster",
         "--Ma-bounds=0,0.0333", "--cos-psi-bounds=-0.16,0.16", "--N=20"]


@pytest.fixture(scope="module")
def A():
    return symswim.load_swimmer("A")


@pytest.fixture(scope="module")
def design(A):
    return tr.design_transition(A, to="faster", N=20, **A_KW)


def test_noisy_orientation_angle_statistics():
    # w ~ N(0, s^2 I3): |w| is Maxwell distributed with mean 2 s sqrt(2/pi); the rotation
    # angle between q and the measurement is |w| (sign-free distance d = 2 sin(angle/4))
    rng = np.random.default_rng(3)
    q = np.array([0.1, -0.2, 0.3, 0.9])
    q /= np.linalg.norm(q)
    s = 0.05
    d = np.array([quaternion_distance(fb.noisy_orientation(q, s, rng), q) for _ in range(800)])
    angle = 4 * np.arcsin(d / 2)
    assert np.mean(angle) == pytest.approx(2 * s * math.sqrt(2 / math.pi), rel=0.06)
    assert np.allclose(fb.noisy_orientation(q, 0.0, rng), q)


def test_warm_resolve_from_a_neighbouring_state(design):
    # the built OCP re-solved with a new start state (1 degree away) from the previous
    # primal-dual solution: converges in a few iterations to a nearby T
    sol = design.solution
    q1 = fb.noisy_orientation(design.endpoints.source.quaternion, math.radians(1) / 3 ** .5,
                              np.random.default_rng(0))
    r = design.ocp.solve(sol.w, Tref=sol.T, q0=[q1], Ts_bounds=(1e-3, 3.0),
                         weights=(1.0, 1e-3, 0.0), warm=(sol.lam_x, sol.lam_g))
    assert r.success and r.iterations < 40
    assert abs(r.T - design.T) < 0.2 * design.T


@pytest.mark.slow
def test_closed_loop_lands_on_perturbed_swimmers(A, design):
    # 2 perturbed swimmers (3 %, 3 deg), measurement noise and a delay; simulated with the
    # dynamics module and classified against each swimmer's own equilibria
    r = fb.feedback_trials(design, sample=40.0, trials=2, rel=0.03, deg=3.0, noise=0.01,
                           delay=10.0, seed=5)
    assert len(r.trials) == 2 and r.success
    assert r.success_rate == 1.0, [t.message for t in r.trials]
    assert all(t.steps >= 2 for t in r.trials)
    assert design.T * 0.5 < r.T_mean < 3 * design.T
    assert r.solve_time_mean > 0 and np.isfinite(r.solve_time_max)


def test_nominal_closed_loop_with_a_long_sample_steers_for_the_design_time(A):
    """On the nominal model with a sample longer than the design, the first plan is the
    design (re-solved) and every later re-plan (from the target's basin, before the
    orientation enters the certified release region) returns the hold driving up to
    Ipopt's tolerance: the steering time is the plan's T (reference: the open-loop design).
    Before HOLD_TOL those re-plans, 3e-8 off the hold, counted as steering: T = 800 here."""
    design = tr.design_transition(A, Ma=0.015, cos_psi=0.01, N=10)   # T = 35.09, 0.5 s
    mpc = fb.ShrinkingHorizonMPC(design, sample=200.0, symbolic=None)
    trial = fb.closed_loop(mpc, A)
    assert trial.success, trial.message
    assert trial.steps >= 3  # it did re-plan after the design
    assert trial.T == pytest.approx(trial.T_plans[0], rel=1e-12)
    assert trial.T == pytest.approx(design.T, rel=1e-3)
    late = trial.applied[trial.applied[:, 0] >= 200.0]
    assert late.size and np.all(np.abs(late[:, 2] - design.endpoints.Ma) < 1e-6)


@pytest.mark.slow
def test_closed_loop_can_fail(A, design):
    # a sample interval longer than the whole manoeuvre on a grossly wrong model (30 %, 40
    # deg) is not rescued: the test of success is not vacuous. All three swimmers of this
    # seed settle on the source (measured); the second is simulated here, as the re-plans of
    # the first and the third run into Ipopt's iteration limit (18 and 11 s, against 0.9 s)
    sws = tr.perturbed_swimmers(A, 3, rel=0.3, angle_deg=40.0, seed=1, bistable_at=(0.015,
                                                                                   0.01))
    mpc = fb.ShrinkingHorizonMPC(design, sample=2 * design.T, symbolic=None)
    res = fb.closed_loop(mpc, sws[1], max_time=2 * design.T)
    assert not res.success and "source" in res.message


@pytest.mark.slow
def test_cli_feedback_contract(capsys):
    code = main(A_CLI + ["--feedback", "--sample=40", "--trials=2", "--noise=0.005",
                         "--delay=5", "--langevin=1000", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert {"success_rate", "T_mean", "solve_time_mean", "trials"} <= set(d)
    assert {"T", "t", "Ma", "cos_psi", "verified", "v_ax_source", "v_ax_target"} <= set(d)
    assert d["trials"] == 2 and 0 <= d["success_rate"] <= 1 and d["langevin"] == 1000


@pytest.mark.parametrize("extra, needle", [
    (["--sample=10"], "needs --feedback"),
    (["--feedback"], "needs --sample"),
    (["--feedback", "--sample=0"], "--sample"),
    (["--feedback", "--sample=-5"], "--sample"),
    (["--feedback", "--sample=nan"], "sample"),
    (["--feedback", "--sample=10", "--noise=-1"], "--noise"),
    (["--feedback", "--sample=10", "--noise=2"], "--noise"),
    (["--feedback", "--sample=10", "--delay=-1"], "--delay"),
    (["--feedback", "--sample=10", "--perturb=0.1"], "--perturb"),
    (["--feedback", "--sample=10", "--perturb=a,b"], "--perturb"),
    (["--feedback", "--sample=10", "--perturb=0.1,95"], "--perturb"),
    (["--feedback", "--sample=10", "--trials=0"], "trials"),
    (["--feedback", "--sample=10", "--trials=x"], "trials"),
    (["--langevin=100"], "needs --feedback"),
    (["--feedback", "--sample=10", "--langevin=0"], "--langevin"),
    (["--feedback", "--sample=10", "--langevin=-3"], "--langevin"),
    (["--feedback", "--sample=10", "--langevin=inf"], "langevin"),
    (["--feedback", "--sample=10", "--langevin=x"], "langevin"),
])
def test_cli_feedback_bad_input(capsys, extra, needle):
    code = main(A_CLI + extra)
    out, err = capsys.readouterr()
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and needle in err


def test_langevin_simulator_noise_free_limit_matches_dynamics(A):
    # xi = inf: the geometric Heun scheme of symswim.noise without noise agrees with
    # Dormand-Prince (symswim.dynamics.integrate) over a two-piece control (order 2, step
    # 0.41 t_c: error ~1e-4, docs/noise.md); at xi = 30 the same control ends elsewhere
    from symswim.dynamics import PiecewiseConstant, integrate

    e = tr.endpoints(A, to="faster", Ma=0.015, cos_psi=0.01)
    c = PiecewiseConstant([0.0, 150.0, 400.0], [0.0333, 0.015], [0.16, 0.01])
    q0 = e.source.quaternion
    t, qs, q_end = fb.LangevinSimulator(math.inf, seed=1)(A, q0, c, 400.0, [100.0, 300.0])
    r = integrate(A, q0, Ma=c, cos_psi=None, t_end=400.0, t_eval=[100.0, 300.0],
                  position=False, rtol=1e-10, atol=1e-12)
    assert t.tolist() == pytest.approx([100.0, 300.0], abs=0.5)
    assert quaternion_distance(q_end, r.q_final[0]) < 1e-3
    assert quaternion_distance(qs[1], r.q[0][1]) < 1e-3
    noisy = fb.LangevinSimulator(30.0, seed=1)(A, q0, c, 400.0, [])[2]
    assert quaternion_distance(noisy, r.q_final[0]) > 1e-2
    with pytest.raises(symswim.InputError):
        fb.LangevinSimulator(0.0)


@pytest.mark.slow
def test_closed_loop_thermal_noise_free_equals_deterministic(A, design):
    # the thermal closed loop at xi = inf takes the same decisions as the deterministic one
    # (same re-plans, same end of steering, same outcome)
    mpc = fb.ShrinkingHorizonMPC(design, sample=40.0)
    sw = tr.perturbed_swimmers(A, 1, rel=0.03, angle_deg=3.0, seed=5,
                               bistable_at=(0.015, 0.01))[0]
    det = fb.closed_loop(mpc, sw, seed=3)
    inf = fb.closed_loop(mpc, sw, seed=3, langevin=math.inf)
    assert det.success and inf.success
    assert inf.steps == det.steps and inf.T == pytest.approx(det.T, rel=1e-6)
    assert np.allclose(inf.applied, det.applied, rtol=1e-4, atol=1e-6)


@pytest.mark.slow
def test_closed_loop_under_strong_thermal_noise_does_not_always_land(design):
    # strong noise (xi = 10, the branches merge: escape rates ~7e-4 / t_c, docs/noise.md)
    # does not land every trial: the first trial of this seed does not (measured: 2 of 3
    # trials land, after 2000 t_c against the nominal 216; one trial takes 13 s of CPU, three
    # 86 s)
    r = fb.feedback_trials(design, sample=40.0, trials=1, rel=0.0, deg=0.0, seed=1,
                           langevin=10.0, robust_models=0)   # the noise's property, not the ball's
    assert r.success_rate < 1 and r.langevin == 10.0


def test_hold_hysteresis_keeps_holding_in_the_basin(A):
    """The hysteresis test of ShrinkingHorizonMPC: held from the target equilibrium the
    nominal model stays in the certified region (keep holding); held from the source it stays
    on the source branch (re-plan). Reference: the certificate's own membership test."""
    design = tr.design_transition(A, Ma=0.015, cos_psi=0.01, N=10)
    mpc = fb.ShrinkingHorizonMPC(design, sample=20.0, symbolic=None, hold_fraction=1.0)
    e = design.endpoints
    assert mpc._hold_lands(e.target.quaternion)
    assert not mpc._hold_lands(e.source.quaternion)
    with pytest.raises(symswim.InputError, match="hold_fraction must be in"):
        fb.ShrinkingHorizonMPC(design, sample=20.0, symbolic=None, hold_fraction=0.2)
