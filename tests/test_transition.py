"""Transitions between stable branches (paper section 4.5): the linearisation behind the
terminal condition, the basin certificate, the OCP checked by an independent integrator
(scipy's solve_ivp), the baselines, perturbations, the figure and the CLI contract."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import symswim
from symswim import transition as tr
from symswim.cli import main
from symswim.dynamics import (
    Dynamics,
    PiecewiseConstant,
    integrate,
    quaternion_distance,
)
from symswim.kinematics import rotvec_to_rot
from symswim.symbolic import quat_to_rot, rot_to_quat

A_POINT = dict(Ma=0.015, cos_psi=0.01)          # paper sec. 4.4, swimmer A, regime 2/8
A_BOUNDS = dict(Ma_bounds=(0.0, 0.0333), cos_psi_bounds=(-0.16, 0.16))
CONTRACT = {"T", "t", "Ma", "cos_psi", "verified", "v_ax_source", "v_ax_target"}


@pytest.fixture(scope="module")
def A():
    return symswim.load_swimmer("A")


@pytest.fixture(scope="module")
def design_A(A):
    return tr.design_transition(A, to="faster", N=20, **A_POINT, **A_BOUNDS)


def _delta(q, Qstar):
    M = np.asarray(quat_to_rot(np.asarray(q, dtype=float)), dtype=float) @ Qstar.T
    return 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])


def test_endpoints_faster_has_larger_speed(A):
    # paper sec. 4.4: two stable equilibria at (0.015, 0.01); "faster" by |v_ax|
    f = tr.endpoints(A, to="faster", **A_POINT)
    s = tr.endpoints(A, to="slower", **A_POINT)
    assert abs(f.target.v_ax) > abs(f.source.v_ax)
    assert np.allclose(f.target.quaternion, s.source.quaternion)
    with pytest.raises(symswim.InputError):
        tr.endpoints(A, Ma=0.015, cos_psi=0.1)     # regime 1/4: one stable equilibrium


def test_linearisation_matches_finite_differences(A):
    # d delta/dt = A delta for Q = (I + [delta]x) Q*, checked with central differences of the
    # quaternion ODE (independent of the chart's formula for A)
    ends = tr.endpoints(A, to="faster", **A_POINT)
    e = ends.target
    dyn = Dynamics(A)
    Amat = tr.stability_matrix(A, e)
    assert np.allclose(np.sort(np.linalg.eigvals(Amat).real), np.sort(e.eigenvalues.real),
                       rtol=1e-8)
    d0 = np.array([2e-4, -1e-4, 1.5e-4])
    q = rot_to_quat(rotvec_to_rot(d0) @ e.rotation)
    dq = dyn.rhs_numpy(q[:, None], e.Ma, e.cos_psi)[:, 0]
    h = 1e-3
    ddelta = (_delta(q + h * dq, e.rotation) - _delta(q - h * dq, e.rotation)) / (2 * h)
    assert np.allclose(ddelta, Amat @ _delta(q, e.rotation), rtol=2e-3, atol=1e-12)
    # the error is sign-free: q and -q give the same delta
    assert np.allclose(_delta(q, e.rotation), _delta(-q, e.rotation))


def test_certificate_region_converges(A):
    ends = tr.endpoints(A, to="slower", **A_POINT)
    c = tr.basin_certificate(A, ends.target)
    Am = tr.stability_matrix(A, ends.target)
    assert np.allclose(Am.T @ c.S + c.S @ Am, -np.eye(3), atol=1e-9)   # Lyapunov equation
    assert 0 < c.rho < c.rho_certified
    # points on the boundary of the certified region (nonlinear, not only linear dynamics):
    # every one converges to the target when simulated
    rng = np.random.default_rng(1)
    w, U = np.linalg.eigh(c.S)
    qs = []
    for _ in range(12):
        u = rng.standard_normal(3)
        u /= np.linalg.norm(u)
        d = math.sqrt(c.rho) * (U / np.sqrt(w)) @ u
        rv = d * math.asin(np.linalg.norm(d)) / np.linalg.norm(d)
        qs.append(rot_to_quat(rotvec_to_rot(rv) @ c.Qstar))
    res = symswim.dynamics.integrate(A, np.array(qs), Ma=ends.Ma, cos_psi=ends.cos_psi,
                                     t_end=6000.0, position=False)
    assert np.all(quaternion_distance(res.q_final, ends.target.quaternion) < 1e-3)


def test_ocp_minimum_time_A_verified_independently(A, design_A):
    r = design_A
    assert r.success and r.solver_success, r.message
    assert r.t.shape == (21,) and r.Ma.shape == (20,) and r.cos_psi.shape == (20,)
    assert r.t[0] == 0 and math.isclose(r.t[-1], r.T)
    assert np.all((r.Ma >= 0) & (r.Ma <= 0.0333 + 1e-12))
    assert np.all(np.abs(r.cos_psi) <= 0.16 + 1e-12)
    assert 0 < r.stats["iterations"] < 500
    # independent check: scipy's solve_ivp (LSODA) on the quaternion ODE with the same
    # piecewise-constant control and a hold, not the collocation equations nor our DoPri
    ends = r.endpoints
    dyn = Dynamics(A)
    q = ends.source.quaternion.copy()
    segs = list(zip(r.t[:-1], r.t[1:], r.Ma, r.cos_psi)) + [(r.T, r.T + 6000.0, ends.Ma,
                                                                 ends.cos_psi)]
    for k, (a, b, M, C) in enumerate(segs):
        sol = solve_ivp(lambda t, y, M=M, C=C: dyn.rhs_numpy(y[:, None], M, C)[:, 0],
                        (a, b), q, method="LSODA", rtol=1e-9, atol=1e-12)
        q = sol.y[:, -1]
        if k == len(segs) - 2:
            q_T = q.copy()      # the state at T, before the hold
    dist = quaternion_distance(q, np.array([e.quaternion for e in ends.equilibria.stable]))
    assert dist[ends.target_index] < 1e-4 and dist[ends.source_index] > 0.5
    # the collocated state at T agrees with the independent simulation at T (collocation
    # error of Radau 3 on N = 20 intervals); the target is still ~40 degrees away at T
    # (the settling phase does the rest), so this is not implied by the landing
    assert quaternion_distance(r.q_nodes[-1], q_T) < 5e-3
    assert quaternion_distance(q_T, ends.target.quaternion) > 10 * quaternion_distance(
        r.q_nodes[-1], q_T)
    assert r.verification.v_ax_final == pytest.approx(ends.target.v_ax)


def test_ocp_beats_jump_and_dwell(A, design_A):
    # the simplest baseline, timed by bisection with simulation under the same bounds
    b = tr.baseline_min_duration(A, design_A.endpoints, "jump", max_duration=2000.0,
                                 n_scan=8, rtol=2e-2, **A_BOUNDS)
    assert b.success and b.verification.verified
    assert design_A.T < b.T
    # just below the bisected duration the jump does not land (bisection is meaningful)
    c = tr.baseline_control("jump", 0.9 * b.T, Ma=0.015, cos_psi=0.01, side=b.side,
                            **A_BOUNDS)
    assert not tr.verify(A, c, design_A.endpoints).verified


def test_too_short_control_fails_verification(A, design_A):
    # the verification can fail: the designed values squeezed into half the time
    r = design_A
    c = PiecewiseConstant(r.t / 2, r.Ma, r.cos_psi)
    assert not tr.verify(A, c, r.endpoints).verified


def test_baseline_shapes():
    kw = dict(Ma=0.015, cos_psi=0.01, **A_BOUNDS)
    f = tr.baseline_control("fold", 100.0, side=+1, **kw)
    assert f.t[-1] == 100.0 and np.all(f.Ma == 0.015)
    assert f.cos_psi.max() == pytest.approx(0.16, abs=2e-3) and f.cos_psi[0] < 0.02
    c = tr.baseline_control("combined", 100.0, side=-1, **kw)
    assert c.Ma.min() == 0.0 and c.cos_psi.min() == pytest.approx(-0.16)
    j = tr.baseline_control("jump", 10.0, side=-1, **kw)
    assert j.cos_psi.tolist() == [-0.16]
    with pytest.raises(symswim.InputError):
        tr.baseline_control("spiral", 1.0, side=1, **kw)


def test_perturbed_swimmers(A):
    sws = tr.perturbed_swimmers(A, 3, rel=0.03, angle_deg=3.0, seed=0)
    for s in sws:
        ang = math.degrees(math.acos(np.clip(s.magnetisation @ A.magnetisation, -1, 1)))
        assert ang == pytest.approx(3.0, abs=1e-6)
        assert np.allclose(s.M22, s.M22.T)
        nz = A.M12 != 0
        assert 0 < np.max(np.abs(s.M12[nz] / A.M12[nz] - 1)) < 0.2


def test_plot_transition(A, design_A, tmp_path):
    from symswim.plotting.transition import plot_transition

    c = tr.baseline_control("jump", 400.0, Ma=0.015, cos_psi=0.01, side=1, **A_BOUNDS)
    fig = tr.transition_figure(A, {"OCP": design_A, "jump": c}, design_A.endpoints, hold=500.0)
    # the figure data: each control simulated to the end of the longest one plus the hold;
    # the OCP's verified flag carried, the bare control's unknown
    Tmax = max(design_A.T, 400.0)
    assert [p.label for p in fig.paths] == ["OCP", "jump"]
    assert all(p.t[-1] == pytest.approx(Tmax + 500.0) for p in fig.paths)
    assert fig.paths[0].landed is True and fig.paths[1].landed is None
    assert all(p.t[0] == 0 and p.v_ax.shape == p.t.shape for p in fig.paths)
    out = tmp_path / "t.png"
    plot_transition(fig, out)
    assert out.exists() and out.stat().st_size > 10_000


def test_cli_contract_and_errors(capsys):
    code = main(["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster",
                 "--Ma-bounds=0,0.0333", "--cos-psi-bounds=-0.16,0.16", "--N=20", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert CONTRACT <= set(d)
    assert len(d["t"]) == 21 and len(d["Ma"]) == 20 and len(d["cos_psi"]) == 20
    assert d["verified"] is True and d["t"][-1] == pytest.approx(d["T"])
    assert abs(d["v_ax_target"]) > abs(d["v_ax_source"])
    code = main(["transition", "A", "--Ma=0.015", "--cos-psi=0.1", "--to", "faster"])
    out, err = capsys.readouterr()
    assert code == 2 and len(err.strip().splitlines()) == 1 and "bistable" in err
    code = main(["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to", "faster",
                 "--Ma-bounds=0.02,0.0333"])
    out, err = capsys.readouterr()
    assert code == 2 and "outside the bounds" in err


def test_perturbed_swimmers_bistable_filter(A):
    sws = tr.perturbed_swimmers(A, 2, rel=0.03, angle_deg=3.0, seed=5, bistable_at=(0.015, 0.01))
    assert len(sws) == 2
    for s in sws:
        assert len(tr.endpoints(s, **A_POINT).equilibria.stable) == 2


def test_ocp_substeps_and_tracking_homotopy(A):
    # a finer state mesh (2 collocation elements per control interval) and the proximal first
    # stage (used for swimmer B) give a verified design with the same contract shapes
    r = tr.design_transition(A, to="faster", N=8, substeps=2, homotopy="track", **A_POINT,
                             **A_BOUNDS)
    assert r.success, r.message
    assert r.t.shape == (9,) and r.Ma.shape == (8,) and r.q_nodes.shape == (9, 4)
    assert r.stats["substeps"] == 2
    with pytest.raises(symswim.InputError):
        tr.design_transition(A, to="faster", homotopy="magic", **A_POINT, **A_BOUNDS)
    with pytest.raises(symswim.InputError):
        tr.design_transition(A, to="faster", init="spiral", **A_POINT, **A_BOUNDS)


def test_plot_handling_paths(A, tmp_path):
    from symswim.plotting.transition import plot_handling_paths
    from symswim.regimes import regime_diagram

    diag = regime_diagram(A, np.linspace(0, 0.035, 40), np.linspace(-0.17, 0.17, 40))
    hp = tr.handling_paths(A, 0.015, 0.01, Ma_bounds=(0, 0.0333), cos_psi_bounds=(-0.16, 0.16),
                           kinds=("fold",), durations={"fold": 1500.0}, diagram=diag,
                           hold=2000.0)
    (p,) = hp.paths
    # the flag is the verification's: re-simulate the same control independently
    assert p.landed == tr.verify(A, p.control, hp.ends).verified
    assert p.T == 1500.0 and p.t[-1] == pytest.approx(3500.0) and p.side in (1, -1)
    out = tmp_path / "h.png"
    plot_handling_paths(hp, out)
    assert out.exists() and out.stat().st_size > 10_000


@pytest.mark.slow
def test_robust_design_two_scenarios(A):
    # one control for the nominal swimmer and a perturbed one, by bisection on a fixed T:
    # every accepted solve is Ipopt-converged and verified on both swimmers
    sc = tr.perturbed_swimmers(A, 1, rel=0.03, angle_deg=3.0, seed=11, bistable_at=(0.015, 0.01))
    r = tr.design_transition(A, to="faster", N=15, scenarios=sc, **A_POINT, **A_BOUNDS)
    assert r.stats["n_scenarios"] == 2 and len(r.scenario_verifications) == 2
    assert r.success and r.solver_success, r.message
    assert r.stats["method"] == "bisect" and "Solve_Succeeded" in r.stats["return_status"]
    assert all(v.verified for v in r.scenario_verifications)
    # bracketed by the probes: the accepted T is the shortest verified probe, the lower
    # bracket a failed probe or the nominal design (a local optimum: the final free-T solve
    # from the robust design may find a shorter one, which then is the lower bracket)
    assert r.stats["T_lower"] <= r.T
    ok = [p for p in r.stats["probes"] if p[1]]
    assert ok and min(p[0] for p in ok) == pytest.approx(r.T)
    assert r.stats["T_lower"] >= min(r.stats["T_nominal"], r.T) * 0.999
    rb = tr.robustness(A, r.control, **A_POINT, to="faster", swimmers=[A] + sc)
    assert rb.n_bistable == 2 and rb.successes == 2


def test_auto_substeps_and_resample(A):
    ends = tr.endpoints(A, to="faster", **A_POINT)
    assert tr.auto_substeps(ends, 300.0, 50) == 1          # A: slow rates
    assert tr.auto_substeps(ends, 1e5, 10) == 4            # capped
    M, C = tr.design._resample([1.0, 2.0], [3.0, 4.0], 4)
    assert M.tolist() == [1, 1, 2, 2] and C.tolist() == [3, 3, 4, 4]


@pytest.mark.slow
def test_design_transition_auto_retries(A):
    # a first attempt that succeeds is returned as is; a failing one (max_iter = 2) triggers
    # the retries (the deepest landing dwell with the same settings, then the tracking
    # homotopy from baseline guesses), all recorded in stats["attempts"]
    r = tr.design_transition_auto(A, to="faster", N=8, **A_POINT, **A_BOUNDS)
    assert r.success and len(r.stats["attempts"]) == 1
    f = tr.design_transition_auto(A, to="faster", N=8, max_iter=2, max_attempts=3, **A_POINT,
                                  **A_BOUNDS)
    assert not f.success and len(f.stats["attempts"]) == 3
    first, deep, track = f.stats["attempts"]
    assert deep[0].endswith("(deepest)") and deep[3] == first[3] == "effort"
    assert deep[1] > first[1]                     # a longer dwell of the same window
    assert track[3] == "track" and "combined" in track[0]
    one = tr.design_transition_auto(A, to="faster", N=8, max_iter=2, max_attempts=1,
                                    **A_POINT, **A_BOUNDS)
    assert not one.success and len(one.stats["attempts"]) == 1


def test_collocation_coefficients_are_exact_for_polynomials(A):
    # the element residual (casadi.collocation_coeff, Radau 3) vanishes for the exact
    # solution of dq/dt = const, which is linear in t: checks the coefficient layout
    import casadi as ca

    from symswim.ocp import collocation, element_function

    c = collocation(3, "radau")
    tau = c.tau
    f = ca.Function("f", [ca.SX.sym("q", 4), ca.SX.sym("M"), ca.SX.sym("c")],
                    [ca.DM([1.0, -2.0, 0.5, 3.0])])
    h = 0.7
    Z = np.outer([1.0, -2.0, 0.5, 3.0], h * tau) + 0.3
    el = element_function(f, c, nx=4, nu=2)
    res = np.asarray(el(Z, Z[:, -1], h, [0.0, 0.0])).ravel()
    assert np.allclose(res, 0, atol=1e-12)
    res = np.asarray(el(Z, Z[:, -1] + 1e-3, h, [0.0, 0.0])).ravel()
    assert np.abs(res).max() == pytest.approx(1e-3)


def test_dwell_guess_lands_and_region_vectorised(A):
    prob = tr.transition_problem(A, to="faster", N=10, **A_POINT, **A_BOUNDS)
    g = tr.dwell_guess(prob.swimmers, prob.ends, prob.certs,
                       corners=[(0.015, 0.16), (0.015, -0.16)], settle=prob.settle,
                       D_max=40 * prob.settle / 3)
    assert g.success and g.n_simulations >= 2
    # independent check: the dwell, then the hold for the settling time, ends in the region
    e, c = prob.ends[0], prob.certs[0]
    r = symswim.dynamics.integrate(A, e.source.quaternion, Ma=g.Ma, cos_psi=g.cos_psi,
                                   t_end=g.D, position=False)
    h = symswim.dynamics.integrate(A, r.q_final, Ma=e.Ma, cos_psi=e.cos_psi, t_end=g.settle,
                                   position=False)
    assert tr.in_certified_region(c, h.q_final[0], fraction=0.85)
    assert not tr.in_certified_region(c, e.source.quaternion)
    qs = np.array([e.source.quaternion, c.q_star, -c.q_star])
    assert tr.in_certified_region(c, qs).tolist() == [False, True, True]


def test_psi_rhs_is_the_quaternion_rhs_in_the_angle():
    # the OCP's dynamics in psi (smooth at |cos psi| = 1) equal the module's in cos psi
    from symswim.dynamics import quaternion_rhs

    B = symswim.load_swimmer("B", magnetisation="table")
    f, g = quaternion_rhs(B), tr.psi_rhs(B)
    rng = np.random.default_rng(0)
    for psi in (0.0, 0.3, math.pi / 2, 2.9, math.pi):
        q, M = rng.standard_normal(4), rng.uniform(0, 1)
        assert np.allclose(np.asarray(f(q, M, math.cos(psi))), np.asarray(g(q, M, psi)),
                           atol=1e-14)


def test_effort_at_a_T_shorter_than_the_guess(A):
    # minimum control variation at T = 320 while the landing dwell guess takes 504.3: the guess
    # is first shortened to T by minimum time, then the variation is minimised at T. The
    # reference values are the pre-port design (commit ce5a838, 246 Ipopt iterations from the
    # squeezed guess, a count that moved between 246 and 994 with 1e-14 perturbations of the
    # start and with the round-off of the ported NLP); now 43 (35 + 8)
    r = tr.design_transition(A, to="faster", N=20, objective="effort", T=320.0, **A_POINT,
                             **A_BOUNDS)
    assert r.success and r.T == 320.0 and r.verification.verified
    assert [name for name, *_ in r.stats["stages"]] == ["shorten", "effort"]
    assert r.stats["iterations"] < 100
    assert r.Ma[:3] == pytest.approx([0.016768604581, 0.018735095591, 0.020867188120], abs=1e-7)
    assert r.cos_psi[:3] == pytest.approx([0.046526632284, 0.079301341564, 0.107676199503],
                                          abs=1e-6)


def test_settle_mesh_follows_the_motion(A):
    ends = [tr.endpoints(A, to="faster", **A_POINT)]
    h = tr.settle_mesh(ends, 800.0)
    assert h.sum() == pytest.approx(800.0) and 20 <= h.size <= 400
    assert h[0] <= 0.5 / 0.0297 + 1e-9 and np.all(np.diff(h) >= -1e-12)   # graded
    # a burst of fast motion in [100, 120]: elements there carry <= 0.2 of arc length
    t = np.linspace(0.0, 800.0, 8001)
    sp = np.where((t > 100) & (t < 120), 0.5, 1e-3)
    hm = tr.settle_mesh(ends, 800.0, motion=(t, sp))
    edges = np.concatenate([[0.0], np.cumsum(hm)])
    inside = (edges[1:] > 101) & (edges[:-1] < 119)
    assert hm.sum() == pytest.approx(800.0) and np.all(hm[inside] <= 0.2 / 0.5 + 1e-6)
    assert hm.size > h.size


@pytest.mark.slow
@pytest.mark.parametrize("to", [
    "faster",
    # the slower direction failed all six attempts (Ipopt's iteration limit, about ten minutes)
    # while the settling phase was three time constants of the target: the dwell guess then
    # needs 57.8 where 29.6 lands with 1.5 times the settling phase, and the OCP has no
    # feasible point near it; dwell_guess now lengthens the settling phase when that halves
    # the dwell (settle_payoff)
    "slower",
])
def test_B_defaults_first_attempt(capsys, to):
    # swimmer B at the paper's bistable point with the command's defaults (bounds [0, sigma1]
    # and [-1, 1], N = 50): designed on the first attempt, and the returned control,
    # integrated independently (scipy LSODA), lands on the target
    code = main(["transition", "B", "--magnetisation=table", "--Ma=0.2198",
                 "--cos-psi=-0.3989", "--to", to, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert d["verified"] and d["success"] and len(d["attempts"]) == 1
    B = symswim.load_swimmer("B", magnetisation="table")
    ends = tr.endpoints(B, Ma=0.2198, cos_psi=-0.3989, to=to)
    dyn = Dynamics(B)
    q = np.asarray(d["q_source"], float)
    t = np.append(d["t"], d["T"] + 12.0 / 0.008)
    Ms, Cs = d["Ma"] + [0.2198], d["cos_psi"] + [-0.3989]
    for a, b, M, C in zip(t[:-1], t[1:], Ms, Cs):
        def f(_, y, M=M, C=C, dyn=dyn):
            return dyn.rhs_numpy(y[:, None], M, C)[:, 0]

        q = solve_ivp(f, (a, b), q, method="LSODA", rtol=1e-9, atol=1e-12).y[:, -1]
    dist = quaternion_distance(q, np.array([e.quaternion for e in ends.equilibria.stable]))
    assert dist[ends.target_index] < 1e-3 < dist[ends.source_index]


def test_endpoints_certificate_problem_result_contract(A):
    # issue 26 item 5: success, message and as_dict (JSON round trip); the renamed
    # equilibrium_matrix keeps its old name as an alias and equals stability.stability_matrix
    from symswim import stability

    prob = tr.transition_problem(A, N=10, **A_POINT)
    e, cert = prob.ends[0], prob.certs[0]
    for obj in (e, cert, prob):
        d = json.loads(json.dumps(obj.as_dict()))
        assert obj.success is True and d["success"] is True and d["message"] == obj.message
    assert e.as_dict()["v_ax_target"] == pytest.approx(float(e.target.v_ax))
    assert np.allclose(cert.as_dict()["S"], cert.S) and prob.as_dict()["N"] == 10
    assert tr.stability_matrix is tr.equilibrium_matrix
    assert "stability_matrix" not in tr.__all__
    eq = e.target
    assert np.array_equal(tr.equilibrium_matrix(A, eq),
                          stability.stability_matrix(A.P, eq.B, eq.e3, eq.Ma))


@pytest.mark.parametrize("name, point, to", [
    ("A", A_POINT, "faster"),
    ("A", A_POINT, "slower"),
    ("B", dict(Ma=0.2198, cos_psi=-0.3989), "faster"),
    ("B", dict(Ma=0.2198, cos_psi=-0.3989), "slower"),
])
def test_dwell_guess_ends_inside_the_terminal_level(name, point, to):
    # the OCP starts from the dwell guess, so the guess must meet the OCP's terminal
    # constraint (V <= TERMINAL_FRACTION rho at the end of the settling phase): integrated
    # independently (scipy's LSODA), the dwell then the hold at the operating point end in
    # that set. With the former 0.8 of the certified level, B to the slower branch ended at
    # 0.76 of it, and round-off of the start decided whether its design converged
    # (docs/transitions.md, section 8c)
    from symswim.transition.ocp import GUESS_FRACTION, TERMINAL_FRACTION

    assert GUESS_FRACTION < TERMINAL_FRACTION
    sw = symswim.load_swimmer(name, magnetisation="table") if name == "B" else \
        symswim.load_swimmer(name)
    prob = tr.transition_problem(sw, to=to, N=50, **point)
    e0 = prob.ends[0]
    g = tr.dwell_guess(prob.swimmers, prob.ends, prob.certs,
                       corners=tr.corners("jump", e0, Ma_bounds=prob.Ma_bounds,
                                          cos_psi_bounds=prob.cos_psi_bounds),
                       settle=prob.settle, D_max=40 * prob.settle / 3)
    assert g.success
    dyn = Dynamics(sw)
    q = np.asarray(e0.source.quaternion, float)
    for t_end, M, C in ((g.D, g.Ma, g.cos_psi), (g.settle, e0.Ma, e0.cos_psi)):
        def f(_, y, M=M, C=C):
            return dyn.rhs_numpy(y[:, None], M, C)[:, 0]

        q = solve_ivp(f, (0.0, t_end), q, method="LSODA", rtol=1e-9, atol=1e-12).y[:, -1]
    assert tr.in_certified_region(prob.certs[0], q, fraction=TERMINAL_FRACTION)


@pytest.mark.slow
def test_B_slower_design_does_not_hang_on_round_off(monkeypatch):
    # the OCP's start perturbed by 1e-13 (relative; three seeds): every design of B to the
    # slower branch converges on its first solve, to the same optimum. From the former guess
    # (outside the terminal set) the start with seed 102 failed every stage and every retry
    # (385 s) and the others reached T = 26.9-28.3 in 107-343 iterations (section 8c)
    from symswim.transition import design as D

    B = symswim.load_swimmer("B", magnetisation="table")
    run = D.run_homotopy
    Ts = []
    for seed in (100, 101, 102):
        def perturbed(ocp, T0, Mg, Cg, *, w0, seed=seed, **kw):
            w0 = np.asarray(w0, float)
            w0 = w0 * (1 + 1e-13 * np.random.default_rng(seed).standard_normal(w0.shape))
            return run(ocp, T0, Mg, Cg, w0=w0, **kw)

        monkeypatch.setattr(D, "run_homotopy", perturbed)
        r = D.design_transition(B, Ma=0.2198, cos_psi=-0.3989, to="slower")
        assert r.success and len(r.stats["stages"]) == 1, r.message
        Ts.append(r.T)
    assert max(Ts) - min(Ts) < 1e-6 * Ts[0]


def test_deepest_dwell_lies_in_the_first_landing_window_and_deeper(A):
    # dwell_guess(pick="deepest"): a dwell of the same landing window as the shortest one
    # (every grid duration between them lands), whose end lies at most as deep in the level;
    # checked by simulating both (symswim.integrate at tight tolerance) and by the window
    prob = tr.transition_problem(A, to="faster", N=20, **A_POINT, **A_BOUNDS)
    e0, cert = prob.ends[0], prob.certs[0]
    kw = dict(corners=tr.corners("jump", e0, Ma_bounds=prob.Ma_bounds,
                                 cos_psi_bounds=prob.cos_psi_bounds),
              settle=prob.settle, D_max=40 * prob.settle / 3)
    short = tr.dwell_guess(prob.swimmers, prob.ends, prob.certs, **kw)
    deep = tr.dwell_guess(prob.swimmers, prob.ends, prob.certs, pick="deepest", **kw)
    assert short.success and deep.success and deep.D > short.D
    assert (deep.Ma, deep.cos_psi, deep.settle) == (short.Ma, short.cos_psi, short.settle)

    def level(D):
        q = integrate(A, e0.source.quaternion, Ma=deep.Ma, cos_psi=deep.cos_psi,
                      t_end=D, position=False, rtol=1e-10, atol=1e-12).q_final
        q = integrate(A, q, Ma=e0.Ma, cos_psi=e0.cos_psi, t_end=deep.settle,
                      position=False, rtol=1e-10, atol=1e-12).q_final
        return float(tr.certified_level(cert, q)[0])

    from symswim.transition.ocp import GUESS_FRACTION

    between = np.linspace(short.D, deep.D, 7)
    levels = [level(D) for D in between]
    assert max(levels) <= GUESS_FRACTION * (1 + 1e-3)        # one window: all of it lands
    assert levels[-1] < 1e-3 * levels[0]   # A: 0.376 at the shortest, 6e-7 at the deepest
    with pytest.raises(symswim.InputError, match="pick must be"):
        tr.dwell_guess(prob.swimmers, prob.ends, prob.certs, pick="middle", **kw)


def test_certified_level_agrees_with_the_region_test(A):
    # certified_level(cert, q) <= f  <=>  in_certified_region(cert, q, fraction=f), away
    # from the boundary (round-off of V / rho); inf outside the angle bound
    ends = tr.endpoints(A, to="faster", **A_POINT)
    cert = tr.basin_certificate(A, ends.target)
    rng = np.random.default_rng(3)
    q = ends.target.quaternion + 0.15 * rng.standard_normal((400, 4))
    lev = tr.certified_level(cert, q)
    for f in (0.4, 1.0):
        away = np.abs(lev - f) > 1e-9
        assert np.array_equal((lev <= f)[away],
                              tr.in_certified_region(cert, q, fraction=f)[away])
    assert np.isinf(tr.certified_level(cert, ends.source.quaternion[None])[0])


@pytest.mark.slow
@pytest.mark.parametrize("points", [200, 300])
def test_B_slower_from_the_deepest_dwell(points):
    # the first retry's guess (the deepest landing dwell): B to the slower branch designed on
    # its first solve and verified, also on the coarser dwell grid whose shortest dwell's
    # design fails every stage (200 points per window: 104 s; docs/transitions.md, 8c)
    B = symswim.load_swimmer("B", magnetisation="table")
    point = dict(Ma=0.2198, cos_psi=-0.3989)
    prob = tr.transition_problem(B, to="slower", N=50, **point)
    g = tr.dwell_guess(prob.swimmers, prob.ends, prob.certs, pick="deepest",
                       corners=tr.corners("jump", prob.ends[0], Ma_bounds=prob.Ma_bounds,
                                          cos_psi_bounds=prob.cos_psi_bounds),
                       settle=prob.settle, D_max=40 * prob.settle / 3,
                       points_per_window=points)
    assert g.success
    init = (g.D, np.full(50, g.Ma), np.full(50, g.cos_psi), g.label)
    r = tr.design_transition(B, to="slower", init=init, settle=g.settle, **point)
    assert r.success and len(r.stats["stages"]) == 1, r.message
    assert r.T < g.D
