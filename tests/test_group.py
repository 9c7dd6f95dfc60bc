"""Several swimmers in one field (symswim.group, symswim group ...)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from symswim.errors import InputError
from symswim.group import (
    axial_rate,
    joint_map,
    load_group,
    radau_coefficients,
    reverse_sense,
    selective_driving,
    simulate_group,
    start_states,
    steer,
)
from symswim.group.baselines import _allocate

ROOT = Path(__file__).resolve().parents[1]


def _cli(capsys, *argv):
    from symswim.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def pair():
    return load_group("A_pair")


# -- group files --------------------------------------------------------------------------
def test_shipped_groups(pair):
    assert pair.labels == ["A1", "A2"]
    assert not pair.physical and "share one scaling" in pair.message
    np.testing.assert_allclose(pair.members[1].swimmer.magnetisation,
                               np.array([0, 1, 1]) / math.sqrt(2))
    g3 = load_group("A_B_cluster")
    assert g3.physical and g3.labels == ["A", "B", "cluster"]
    # ratios from the [physical] tables, computed independently: r = (eta l^3 / |m|) / (...)_0
    ph = [m.swimmer.physical for m in g3.members]
    key = [p.viscosity * p.length**3 / p.moment for p in ph]
    np.testing.assert_allclose(g3.ratios, np.array(key) / key[0], rtol=1e-12)
    np.testing.assert_allclose([m.length_ratio for m in g3.members],
                               [p.length / ph[0].length for p in ph], rtol=1e-12)


BAD_GROUPS = [
    ("", "needs at least one [[swimmer]]"),
    ("[[swimmer]]\nfile = 'A'\ncolour = 1\n", "unknown key"),
    ("name = 'x'\nfoo = 1\n[[swimmer]]\nfile = 'A'\n", "unknown key"),
    ("[[swimmer]]\nfile = 'nope'\n", "no swimmer file"),
    ("[[swimmer]]\nfile = 3\n", "'file' must be"),
    ("[[swimmer]]\nfile = 'A'\nmagnetisation = [0, 0]\n", "3 components"),
    ("[[swimmer]]\nfile = 'A'\nlabel = 'x'\n[[swimmer]]\nfile = 'B'\nlabel = 'x'\n",
     "labels must be distinct"),
    ("[[swimmer]]\nfile = 'A'\n[[swimmer]]\nfile = 'swimmers/A_abf.toml'\n",
     "every swimmer has a [physical] table or none"),
    ("[[swimmer]\n", "not valid TOML"),
]


@pytest.mark.parametrize("text, msg", BAD_GROUPS)
def test_bad_group_files(tmp_path, text, msg):
    import shutil

    (tmp_path / "swimmers").mkdir()
    shutil.copy(ROOT / "problems/groups/swimmers/A_abf.toml", tmp_path / "swimmers")
    f = tmp_path / "g.toml"
    f.write_text(text)
    with pytest.raises(InputError, match=msg.replace("[", r"\[").replace("]", r"\]")):
        load_group(f)


# -- the axial rate ---------------------------------------------------------------------
def test_axial_rate_matches_equilibria_and_dynamics(pair):
    from symswim.dynamics import Dynamics
    from symswim.equilibria import solve

    for i, m in enumerate(pair.members):
        eqs = solve(pair.chart(i), Ma=0.02, cos_psi=0.03)
        for e in eqs:  # at every relative equilibrium: rate = v_ax (section 3.6)
            assert axial_rate(m, e.quaternion, 0.02, 0.03) == pytest.approx(e.v_ax, rel=1e-9,
                                                                          abs=1e-14)
        rng = np.random.default_rng(1)
        q = rng.standard_normal((5, 4))
        dyn = Dynamics(m.swimmer)
        lab = dyn.lab_velocity_numpy(q.T, 0.3, 1.234)[2]  # any phase: the z part is phase-free
        np.testing.assert_allclose(axial_rate(m, q, 0.0, 0.3), lab, rtol=1e-10, atol=1e-15)


def test_reverse_sense(pair):
    from symswim.equilibria import solve

    m = pair.members[0]
    e = max(solve(pair.chart(0), Ma=0.02, cos_psi=0.0).stable, key=lambda e: e.v_ax)
    q = reverse_sense(e.quaternion)
    np.testing.assert_allclose(np.abs(reverse_sense(q)), np.abs(e.quaternion), atol=1e-12)
    # reversing before a reversed leg puts the swimmer on the equilibrium of the new frame:
    # it swims at -v_ax along the lab axis (docs/group.md)
    g1 = type(pair)(name="one", source="", members=(m,), physical=False, message="")
    T = 500.0
    sim = simulate_group(g1, [0.0, 1.0, T], [0.02, 0.02], [0.0, 0.0], [q], sense=[-1, -1])
    assert sim.z_final[0] == pytest.approx(-e.v_ax * T, rel=1e-6)
    sim = simulate_group(g1, [0.0, T], [0.02], [0.0], [e.quaternion])
    assert sim.z_final[0] == pytest.approx(e.v_ax * T, rel=1e-6)


def test_radau_coefficients():
    c = radau_coefficients(3)  # the shared scheme of symswim.ocp (C: the 3 Radau points)
    tau, C, D = c.tau, c.C, c.D
    assert tau[0] == 0 and tau[-1] == pytest.approx(1.0)
    for p in range(4):  # the derivative of a cubic interpolant is exact
        np.testing.assert_allclose(C.T @ tau**p, p * tau[1:] ** max(p - 1, 0) if p else 0 * tau[1:],
                                   atol=1e-12)
    np.testing.assert_allclose(D, [0, 0, 0, 1], atol=1e-12)  # Radau: end = last point


def test_allocate_lp():
    V = np.array([[1.0, 0.0], [0.0, 2.0]])
    np.testing.assert_allclose(_allocate(V, np.array([3.0, 4.0])), [3.0, 2.0])
    assert _allocate(V, np.array([-1.0, 1.0])) is None  # needs a negative duration
    np.testing.assert_allclose(_allocate(V, np.array([3.0, -0.1]), 0.2), [2.8, 0.0], atol=1e-9)


# -- selective driving ------------------------------------------------------------------
def test_selective_opposite_directions_checked_on_dense_grid(pair):
    from symswim.equilibria import solve_batch

    r = selective_driving(pair, signs=(1, -1))
    assert r.success
    a, b = r.swimmers
    assert a.stable and b.stable and a.v_ax > 0 > b.v_ax
    assert min(a.margin, b.margin) >= r.stability_margin > 0
    assert a.residual < 1e-9 and b.residual < 1e-9
    assert r.objective == pytest.approx(min(a.v_ax, -b.v_ax), rel=1e-9)
    # an independent dense grid around the optimum (not the starts' grid): no combination
    # of stable equilibria does better than the optimum by more than the grid's resolution
    Ma = np.linspace(0.5 * r.Ma, min(1.3 * r.Ma, 0.0333), 161)
    cp = np.linspace(r.cos_psi - 0.06, r.cos_psi + 0.06, 161)
    MM, CC = np.meshgrid(Ma, cp)
    best = []
    for i in range(2):
        bb = solve_batch(pair.chart(i), Ma=MM, cos_psi=CC, eigenvalues=True)
        ok = bb.stable & (np.max(bb.eigenvalues.real, axis=-1) <= -r.stability_margin)
        v = np.where(ok, bb.v_ax, np.inf if i else -np.inf)
        best.append(np.max(v, axis=-1) if i == 0 else -np.min(v, axis=-1))
    grid = np.max(np.fmin(best[0], best[1]))
    assert grid <= r.objective * (1 + 1e-3)
    assert grid >= 0.95 * r.objective  # the grid sees the same optimum


def test_selective_fast_mode(pair):
    r = selective_driving(pair, fast=0, below=1e-4)
    assert r.success
    assert abs(r.swimmers[1].v_ref) <= 1e-4 * (1 + 1e-6)
    assert r.swimmers[0].stable and r.swimmers[1].stable
    assert abs(r.swimmers[0].v_ref) == pytest.approx(r.objective, rel=1e-9)


def test_selective_bad_input(pair):
    with pytest.raises(InputError):
        selective_driving(pair, signs=(0, 0))
    with pytest.raises(InputError):
        selective_driving(pair, signs=(1,))
    with pytest.raises(InputError):
        selective_driving(pair, fast=0)


# -- joint map ---------------------------------------------------------------------------
def test_joint_map_small(pair):
    from symswim.dynamics import integrate

    Ma = np.array([0.0125, 0.031])
    cp = np.array([0.03])
    gm = joint_map(pair, Ma, cp, t_drift=3000.0)
    # at (0.0125, 0.03) copy 1 swims forward, copy 2 backward (both stable, one branch each)
    assert gm.v_lo[0, 0, 0] > gm.still and gm.v_hi[1, 0, 0] < 0
    assert gm.selective[0, 1, 0, 0] == 1 and gm.selective[1, 0, 0, 0] == 0
    # at Ma = 0.031 copy 2 has no stable equilibrium: its drift, checked by a direct run
    assert gm.stable_count[1, 0, 1] == 0 and np.isfinite(gm.drift[1, 0, 1])
    res = integrate(pair.members[1].swimmer, [0, 0, 0, 1.0], Ma=0.031, cos_psi=0.03,
                    t_end=3000.0, t_eval=[1500.0], rtol=1e-9, atol=1e-12)
    z = res.x[0, :, 2]
    assert gm.drift[1, 0, 1] == pytest.approx((z[-1] - z[0]) / 1500.0, rel=1e-3)


# -- steering -----------------------------------------------------------------------------
@pytest.mark.slow
def test_steer_beats_the_baseline_by_30_percent(pair):
    """The regression of the full reproduce run (the OCP returned its initial guess, T = 5219
    vs the baseline's 5220): on targets +-0.5 (N = 2) the fixed OCP needs T = 552 against the
    selective baseline's 1373 (measured; ~15 s). Pinned with a margin: at least 30 % shorter,
    verified by the independent simulation."""
    r = steer(pair, [0.5, -0.5], N=2, tol=0.2, baselines=("selective",), max_iter=100)
    assert r.verified and r.success, r.message
    assert np.all(np.abs(r.x_final - np.array([0.5, -0.5])) <= 0.2)
    assert r.T <= 0.7 * r.baseline_T, r.message
    np.testing.assert_allclose(r.x_ocp, r.x_final, atol=1e-3)  # collocation vs simulation
    np.testing.assert_allclose(r.q0, start_states(pair, Ma=r.start[0], cos_psi=r.start[1]))


def test_ipopt_options_have_no_acceptable_early_stop():
    from symswim.nlp import ipopt_options

    # acceptable_iter = 0 switches Ipopt's "acceptable" termination off: with it Ipopt had
    # stopped on the baseline (docs/group.md, "The regression")
    assert ipopt_options("steer", max_iter=10)["ipopt.acceptable_iter"] == 0


# -- the phase formulation ---------------------------------------------------------------
def test_phase_columns_match_rotation():
    import casadi as ca

    from symswim.kinematics import quat_to_rot, rotation_columns

    # the phase NLP's closeness measure takes columns 0 and 2 of Q(q) from the CasADi
    # branch of kinematics.rotation_columns (it had its own copy, _columns)
    q = np.array([0.3, -0.5, 0.2, 0.7])
    c0, c2 = rotation_columns(ca.DM(2.0 * q), (0, 2))  # sign- and scale-free
    Q = quat_to_rot(q)
    np.testing.assert_allclose(np.asarray(c0).ravel(), Q[:, 0], atol=1e-12)
    np.testing.assert_allclose(np.asarray(c2).ravel(), Q[:, 2], atol=1e-12)
    c0m, _ = rotation_columns(ca.DM(-q), (0, 2))
    np.testing.assert_allclose(np.asarray(c0m).ravel(), Q[:, 0], atol=1e-12)


def test_branch_pulse_not_needed_when_the_start_lands_right(pair):
    from symswim.group_phase import branch_pulse

    # at (0.0125, 0.03) each copy has one stable equilibrium, A1 forward and A2 backward
    # (test_joint_map_small): no pulse is needed
    q0 = start_states(pair, Ma=0.01, cos_psi=0.0)
    p = branch_pulse(pair, q0, (0.0125, 0.03), (1, -1), Ma_bounds=(0.0, 0.033),
                     cos_psi_bounds=(-1.0, 1.0), t_relax=2000.0)
    assert p.duration == 0.0 and p.rates[0] > 0 > p.rates[1]


@pytest.mark.slow
def test_phase_formulation_short_targets(pair):
    """Targets +-2 with the phase formulation (measured: T = 2543 vs the selective
    baseline's 5220 and the pulsed baseline's 2689; ~50 s): verified, and shorter than
    every baseline."""
    from symswim.group_phase import steer_phases

    r = steer_phases(pair, [2.0, -2.0], baselines=("selective",))
    assert r.verified, r.message
    assert np.all(np.abs(r.x_final - np.array([2.0, -2.0])) <= r.tol)
    assert r.T <= 0.7 * r.baselines["selective"].T
    assert r.T <= r.baseline_T * (1 + 1e-9)
    pb = r.baselines["pulsed_selective"]
    assert pb.success and pb.pulse.duration > 0  # A2 needs the branch pulse
    # the model's end positions (steady legs on the equilibria) agree with the simulation
    np.testing.assert_allclose(r.x_ocp, r.x_final, atol=0.05)
    d = json.loads(json.dumps(r.as_dict()))  # the contract keys of `group steer`
    assert {"T", "t", "Ma", "cos_psi", "verified", "x_final", "baseline_T", "q0", "tol"} <= set(d)
    assert len(d["t"]) == len(d["Ma"]) + 1 == len(d["cos_psi"]) + 1


# -- CLI ------------------------------------------------------------------------------------
BAD_CLI = [
    ["group", "optimise", "nope.toml", "--signs=+,-"],
    ["group", "optimise", "A_pair", "--signs=+,x"],
    ["group", "optimise", "A_pair", "--signs=+,-,+"],
    ["group", "optimise", "A_pair"],
    ["group", "optimise", "A_pair", "--signs=+,-", "--margin=-1"],
    ["group", "optimise", "A_pair", "--signs=+,-", "--Ma-bounds=0.03,0.01"],
    ["group", "optimise", "A_pair", "--signs=+,-", "--cos-psi-bounds=-2,1"],
    ["group", "optimise", "A_pair", "--fast=A9", "--below=1e-4"],
    ["group", "optimise", "A_pair", "--fast=A1"],
    ["group", "optimise", "A_pair", "--signs=+,-", "--field=2mT"],
    ["group", "steer", "A_pair", "--targets=1"],
    ["group", "steer", "A_pair", "--targets=1,nan"],
    ["group", "steer", "A_pair", "--targets=0.1,-0.1"],  # already within --tol: nothing to do
    ["group", "steer", "A_pair", "--targets=1,-1", "--tol=0"],
    ["group", "steer", "A_pair", "--targets=1,-1", "--start-Ma=-1"],
    ["group", "steer", "A_pair", "--targets=1,-1", "--start-cos-psi=1"],
    ["group", "steer", "A_pair", "--targets=1,-1", "--plot=/no/such/dir/x.png"],
    ["group", "map", "A_pair", "--npz=/no/such/dir/x.npz"],
    ["group", "map", "A_pair", "--Ma-range=0.1"],
    ["group", "map", "A_pair", "--cos-psi-range=0,2"],
    ["group", "map", "A_pair", "--t-drift=-3"],
    ["group", "map", "A_pair", "--n-Ma=0"],
    ["group", "map", "A_B_cluster", "--field=abc"],
    ["group", "steer", "A_pair", "--targets=1,-1", "--method=shooting"],
    ["group", "steer", "A_pair", "--targets=1,-1", "--langevin=-5"],
    ["group", "steer", "A_pair", "--targets=1,-1", "--langevin=1e4,abc"],
    ["group", "steer", "A_pair", "--targets=1,-1", "--noise-trials=0"],
]


@pytest.mark.parametrize("args", BAD_CLI)
def test_cli_bad_input(capsys, args):
    code, out, err = _cli(capsys, *args)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("symswim") and "Traceback" not in err
    assert out == ""


def test_cli_optimise_json(capsys):
    code, out, err = _cli(capsys, "group", "optimise", "A_pair", "--signs=+,-", "--json")
    assert code == 0, err
    d = json.loads(out)
    for key in ("Ma", "cos_psi", "swimmers"):
        assert key in d
    s = d["swimmers"]
    assert [x["label"] for x in s] == ["A1", "A2"]
    for x in s:
        assert {"label", "v_ax", "stable", "theta", "phi"} <= set(x)
    assert s[0]["v_ax"] > 0 > s[1]["v_ax"] and s[0]["stable"] and s[1]["stable"]


def test_cli_optimise_physical_json(capsys):
    code, out, err = _cli(capsys, "group", "optimise", "A_B_cluster", "--fast=B",
                          "--below=2e-5", "--field=2mT", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["field_T"] == pytest.approx(2e-3) and d["frequency_Hz"] > 0
    assert all("speed_m_per_s" in x for x in d["swimmers"])


def test_robustness_zero_perturbation_is_nominal(pair):
    import types

    from symswim.group import steering_robustness

    q0 = start_states(pair, Ma=0.01, cos_psi=0.0)
    ctl = types.SimpleNamespace(t=np.array([0.0, 150.0, 300.0]), Ma=np.array([0.025, 0.0125]),
                                cos_psi=np.array([-0.07, 0.03]), q0=q0, z0=np.zeros(2),
                                targets=np.zeros(2), tol=1.0)
    nominal = simulate_group(pair, ctl.t, ctl.Ma, ctl.cos_psi, q0, rtol=1e-8, atol=1e-10)
    rb = steering_robustness(pair, ctl, trials=2, rel=0.0, angle_deg=0.0)
    np.testing.assert_allclose(rb.errors, np.tile(np.abs(nominal.z_final), (2, 1)), rtol=1e-5,
                               atol=1e-9)
    rb = steering_robustness(pair, ctl, trials=2, seed=1)
    assert rb.errors.shape == (2, 2) and 0.0 <= rb.success_rate <= 1.0
    assert not np.allclose(rb.errors, np.abs(nominal.z_final))


def test_selective_every_branch(pair):
    from symswim.equilibria import solve

    r = selective_driving(pair, signs=(1, -1), every_branch=True)
    assert r.success
    for i, sgn in enumerate((1, -1)):  # the signs hold on every stable branch there
        st = solve(pair.chart(i), Ma=r.Ma, cos_psi=r.cos_psi).stable
        assert st and all(sgn * e.v_ax >= r.objective * (1 - 1e-6) for e in st)
    free = selective_driving(pair, signs=(1, -1))
    assert r.objective <= free.objective * (1 + 1e-9)  # a restriction cannot be faster


# -- thermal noise ----------------------------------------------------------------------------
def _small_control(pair):
    import types

    q0 = start_states(pair, Ma=0.01, cos_psi=0.0)
    return types.SimpleNamespace(t=np.array([0.0, 150.0, 300.0]), Ma=np.array([0.025, 0.0125]),
                                 cos_psi=np.array([-0.07, 0.03]), q0=q0, z0=np.zeros(2),
                                 targets=np.zeros(2), tol=1.0)


def test_noise_zero_limit_is_the_deterministic_result(pair):
    from symswim.group import noisy_robustness

    ctl = _small_control(pair)
    nominal = simulate_group(pair, ctl.t, ctl.Ma, ctl.cos_psi, ctl.q0, rtol=1e-10, atol=1e-12)
    e1 = noisy_robustness(pair, ctl, [math.inf], trials=2).z_final[0] - nominal.z_final
    e2 = noisy_robustness(pair, ctl, [math.inf], trials=1, dt_factor=0.5).z_final[0] - \
        nominal.z_final
    assert np.max(np.abs(e1)) < 1e-5  # measured 4e-7 (z ~ 0.12)
    assert np.max(np.abs(e1[0])) > 3.0 * np.max(np.abs(e2))  # the Heun scheme's order 2
    np.testing.assert_array_equal(e1[0], e1[1])  # no noise: every trial the same


def test_noise_spreads_and_lowers_success(pair):
    from symswim.group import noisy_robustness

    ctl = _small_control(pair)
    nominal = simulate_group(pair, ctl.t, ctl.Ma, ctl.cos_psi, ctl.q0, rtol=1e-9, atol=1e-11)
    tight = dataclasses_replace(ctl, targets=nominal.z_final, tol=0.05)
    rb = noisy_robustness(pair, tight, [math.inf, 1e3, 30.0], trials=12, seed=3)
    assert rb.success_rate[0] == 1.0
    spread = rb.z_final.std(axis=1)
    assert spread[1].min() > 0 and np.all(spread[2] > spread[1])  # stronger noise spreads more
    assert rb.success_rate[2] < 1.0
    again = noisy_robustness(pair, tight, [1e3], trials=12, seed=3)
    np.testing.assert_array_equal(again.z_final[0], rb.z_final[1])  # seeded


def dataclasses_replace(ns, **kw):
    import types

    d = dict(vars(ns))
    d.update(kw)
    return types.SimpleNamespace(**d)


def test_langevin_numbers_scale_with_the_moment():
    from symswim.group import langevin_numbers

    g3 = load_group("A_B_cluster")
    m = np.array([mm.swimmer.physical.moment for mm in g3.members])
    np.testing.assert_allclose(langevin_numbers(g3, 1e4), 1e4 * m / m[0], rtol=1e-12)
    np.testing.assert_allclose(langevin_numbers(load_group("A_pair"), 50.0), [50.0, 50.0])
    with pytest.raises(InputError):
        langevin_numbers(g3, 0.0)


def test_simulate_group_same_output_times_for_every_ratio():
    # two group times 1 ulp apart may merge in one swimmer's units (t / r_i) and not in
    # another's: the output must still be at the requested times for every swimmer
    g3 = load_group("A_B_cluster")
    T = 30.0
    te = np.array([0.0, 10.0, np.nextafter(10.0, 20.0), 20.0, T])
    q0 = start_states(g3, Ma=0.003, cos_psi=0.0)
    sim = simulate_group(g3, [0.0, T], [0.004], [0.01], q0, t_eval=te)
    assert sim.q.shape == (3, 5, 4) and sim.z.shape == (3, 5)
    np.testing.assert_array_equal(sim.t, te)
    np.testing.assert_allclose(sim.z[:, 1], sim.z[:, 2], atol=1e-12)


def test_split_legs_gives_enough_unknowns():
    from symswim.group.phases import Leg, _split_legs

    legs = [Leg(Ma=0.016, cos_psi=0.03, duration=2000.0, steady=True)]
    out = _split_legs(legs, 4)
    assert len(out) == 4 and sum(x.duration for x in out) == pytest.approx(2000.0)
    assert all(x.Ma == 0.016 and x.cos_psi == 0.03 for x in out)
    assert out[-1].steady and not any(x.steady for x in out[:-1])  # only the end settles
    assert _split_legs(out, 3) == out  # enough legs: unchanged


def test_attempts_schedule_free_then_held_then_fixed():
    """The phase OCP's retry schedule (docs/group.md): free drivings with the base margin
    (doubled on each further free attempt), then held with the base margin, then fixed with
    half of it (the baseline's equilibria satisfy the base margin, so the fixed attempt is
    feasible)."""
    from symswim.group.phases import _attempts

    a = _attempts(1e-3, 0.03, 2, (None, 0.05, 0.0))
    assert [h for _, _, h in a] == [None, 0.05, 0.0]
    assert [m for m, _, _ in a] == pytest.approx([1e-3, 1e-3, 5e-4])
    assert [m for m, _, _ in _attempts(1e-3, 0.03, 1, (None,))] == pytest.approx([1e-3, 2e-3])
    assert [c for _, c, _ in a] == pytest.approx([0.03, 0.02, 0.03 / 2.25])
    assert [h for _, _, h in _attempts(1e-3, 0.03, 3, (0.1,))] == [0.1] * 4  # last repeats
    assert _attempts(1e-3, 0.03, 0, (None, 0.0)) == [(1e-3, 0.03, None)]


def test_hold_bounds_keep_steady_drivings_near_the_guess():
    from symswim.group.phases import Leg, _hold_bounds

    legs = (Leg(Ma=0.01, cos_psi=0.1, duration=10.0, steady=False),
            Leg(Ma=0.02, cos_psi=0.2, duration=10.0, steady=True))
    index = [(0, 1, 2), (4, 5, 6)]   # per leg: Ma / Ma_hi, cos psi, transient duration
    w0 = np.zeros(12)
    w0[:8] = [0.3, 0.1, 0.5, 0.0, 0.6, 0.2, 0.5, 0.5]
    lbw, ubw = np.full(12, -np.inf), np.full(12, np.inf)
    lbw[:8], ubw[:8] = [0, -1, 0, 0] * 2, [1, 1, 1, 0, 1, 1, 1, np.inf]
    lo, hi = lbw.copy(), ubw.copy()
    _hold_bounds(lo, hi, w0, index, legs, None)  # free: unchanged
    np.testing.assert_array_equal(lo, lbw)
    np.testing.assert_array_equal(hi, ubw)
    _hold_bounds(lo, hi, w0, index, legs, 0.1)
    np.testing.assert_allclose([lo[4], hi[4], lo[5], hi[5]], [0.54, 0.66, 0.1, 0.3])
    np.testing.assert_allclose([lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]],
                               [0.3, 0.3, 0.1, 0.1, 0.5, 0.5])  # the pulse leg fixed
    assert lo[3] == lbw[3] and hi[3] == ubw[3] and hi[7] == np.inf  # durations D free
    _hold_bounds(lo, hi, w0, index, legs, 0.0)
    np.testing.assert_allclose([lo[4], hi[4], lo[5], hi[5]], [0.6, 0.6, 0.2, 0.2])


def test_phase_ocp_is_the_builders_with_jumps(pair):
    # the phase OCP's variables are the builder's blocks (no layout of its own); the position
    # jumps by the steady advance after each steady leg but the last (its own column)
    from symswim.group import steer_problem
    from symswim.group.phases import Leg, _phase_columns, _phase_mesh, _phase_ocp

    prob = steer_problem(pair, [1.0, -1.0])
    legs = [Leg(Ma=0.03, cos_psi=0.1, duration=100.0, steady=False),
            Leg(Ma=0.025, cos_psi=0.05, duration=900.0, steady=True),
            Leg(Ma=0.03, cos_psi=0.1, duration=120.0, steady=True)]
    mesh = _phase_mesh(pair, prob, legs, transient=4000.0, element_rate=3.0, degree=3)
    ocp, term, folds = _phase_ocp(pair, mesh, prob, margin=1e-3, closeness=0.03,
                                  inner_tol=0.6)
    assert ocp.layout.names[:4] == ("durations", "u0", "c0", "u1")
    assert {"D", "chart", "x0", "x1"} <= set(ocp.layout.names)
    assert ocp.layout["chart"].cols == 2 * 2 and len(term) == 2 and len(folds) == 4
    starts, ends = _phase_columns(mesh)
    n_pts = 4 * sum(mesh.n_e) + 1
    assert ocp.layout["x0"].cols == n_pts + 1 and starts[2] == ends[1] + 1
    assert starts[1] == ends[0] and ends[2] == n_pts


@pytest.mark.slow
def test_phase_formulation_three_swimmers():
    """A, B and the three-bead cluster to (+1, -2, 0), tol 0.3 (issue 20's three swimmers;
    measured: T = 1947 vs the selective baseline's 2188, 43 Ipopt iterations, ~25 s). Every
    leg is a transient (the cluster does not settle), so this is the collocation with
    chained controls; before ``relax_bounds`` Ipopt stopped at its first iteration."""
    from symswim.group_phase import steer_phases

    g3 = load_group("A_B_cluster")
    r = steer_phases(g3, [1.0, -2.0, 0.0], tol=0.3, baselines=("selective",))
    assert r.verified, r.message
    assert np.all(np.abs(r.x_final - np.array([1.0, -2.0, 0.0])) <= r.tol)
    assert r.T <= 0.95 * r.baselines["selective"].T
    np.testing.assert_allclose(r.x_ocp, r.x_final, atol=0.02)  # collocation = simulation


def test_defect_note_names_the_worst_transient():
    from symswim.group.phases import _defect_note

    assert _defect_note(None) == ""
    d = np.array([[0.0, 1e-5], [0.1, 2.3], [0.0, 3e-4]])
    assert _defect_note(d) == " (largest transient defect 2.3, leg 2, swimmer 2)"


# -- the result contract and the plot convention (issue 26 item 5) ------------------------
def _held_result(pair, T=400.0):
    """A hand-made SteerResult holding one driving (the examples' case) and its simulation."""
    from symswim.group import SteerResult

    q0 = start_states(pair, Ma=0.009, cos_psi=0.0)
    sim = simulate_group(pair, [0.0, T], [0.02], [0.0], q0, t_eval=np.linspace(0, T, 9))
    res = SteerResult(success=True, message="hand-made", T=T, t=np.array([0.0, T]),
                      Ma=np.array([0.02]), cos_psi=np.array([0.0]), verified=True,
                      x_final=sim.z_final, x_ocp=sim.z_final, targets=np.zeros(2),
                      z0=np.zeros(2), q0=q0, tol=0.5, baselines={}, baseline_T=T,
                      solve_time=0.0, iterations=0, start=(0.009, 0.0), labels=pair.labels)
    return res, sim


def test_results_have_success_message_as_dict(pair):
    from symswim.group import default_start

    res, sim = _held_result(pair)
    assert sim.success and sim.message == "ok"
    d = sim.as_dict()
    assert d["success"] and np.allclose(d["z"], sim.z)
    start = default_start(pair)  # a named pair, still unpacked as before
    Ma, cp = start
    assert (start.Ma, start.cos_psi) == (Ma, cp) and cp == 0.0
    gm = joint_map(pair, [0.005, 0.02], [0.0, 0.5], drift=False)
    lo, hi = gm.speeds()
    assert gm.speeds().lo is not None and np.array_equal(lo, gm.speeds().lo, equal_nan=True)
    # the command's JSON is the map's as_dict (plus the group's name and message)
    assert set(gm.as_dict()) == {"success", "message", "labels", "n_Ma", "n_cos_psi", "still",
                                 "selective_points"}


def test_plots_draw_into_given_axes(pair):
    from symswim.plotting.group import plot_steering
    from symswim.plotting.style import pyplot

    res, sim = _held_result(pair)
    plt = pyplot()
    fig, axes = plt.subplots(3, 1)
    assert plot_steering(res, simulation=sim, ax=axes) is fig
    assert len(axes[2].get_lines()) == 4  # two swimmers' curves and end points
    with pytest.raises(TypeError, match="old order"):   # (group, result): one clear error
        plot_steering(pair, res, simulation=sim)
    with pytest.raises(InputError, match="3 axes"):
        plot_steering(res, ax=axes[:2])
    plt.close(fig)
