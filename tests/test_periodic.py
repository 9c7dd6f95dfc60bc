"""Periodic orbits: collocation BVP, continuation from Hopf points, Floquet multipliers.

References are independent computations (scipy's ``solve_ivp`` at rtol 1e-10 for periodicity
and a finite-difference monodromy matrix), analytic facts (Hopf normal form: amplitude
~ sqrt(distance), period -> 2 pi / omega; the exact radial multiplier exp(-k T) of the
norm-restoring term) and the paper's section 4.3 statements.
"""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import symswim
from symswim import periodic as pe
from symswim.cli import main
from symswim.dynamics import Dynamics, quaternion_distance
from symswim.symbolic import quat_to_rot


@pytest.fixture(scope="module")
def A():
    return symswim.load_swimmer("A")


@pytest.fixture(scope="module")
def B():
    return symswim.load_swimmer("B", magnetisation="table")


@pytest.fixture(scope="module")
def hopf_A(A):
    return pe.hopf_points(A, per_curve=2)


@pytest.fixture(scope="module")
def hopf_B(B):
    return pe.hopf_points(B, per_curve=2)


def _ivp(sw, q0, Ma, cp, T, k=1.0):
    dyn = Dynamics(sw, norm_gain=k)
    sol = solve_ivp(lambda t, y: dyn.rhs_numpy(y, Ma, cp), (0, T), q0,
                    method="DOP853", rtol=1e-10, atol=1e-12)
    assert sol.success
    return sol.y[:, -1]


def _fd_monodromy(sw, orb, eps=1e-6, k=1.0):
    cols = []
    for i in range(4):
        e = np.zeros(4)
        e[i] = eps
        qp = _ivp(sw, orb.q0 + e, orb.Ma, orb.cos_psi, orb.period, k)
        qm = _ivp(sw, orb.q0 - e, orb.Ma, orb.cos_psi, orb.period, k)
        cols.append((qp - qm) / (2 * eps))
    return orb.sign * np.column_stack(cols)


# -- derivation checks ------------------------------------------------------------------------

def test_quaternion_product_and_left_rotation(A, hopf_A):
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=4), rng.normal(size=4)
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    Qab = np.asarray(quat_to_rot(pe.quat_mul(a, b)))
    assert np.allclose(Qab, np.asarray(quat_to_rot(a)) @ np.asarray(quat_to_rot(b)), atol=1e-14)
    # the linear orbit: J_q dq(v) = i omega dq(v) with A v = i omega v, and the quaternion
    # Jacobian has the eigenvalues of A plus -k (the radial direction)
    col = pe.Collocation(A, n_intervals=8, degree=2)
    hp = hopf_A[0]
    J = np.asarray(col._jf(hp.q_eq, hp.Ma, hp.cos_psi))
    dq = pe.left_rotation_tangent(hp.q_eq, hp.eigenvector)
    assert np.abs(J @ dq - 1j * hp.omega * dq).max() < 1e-12 * np.abs(dq).max() + 1e-15
    ev = np.sort_complex(np.linalg.eigvals(J))
    assert np.min(np.abs(ev + 1.0)) < 1e-12
    assert np.min(np.abs(ev - 1j * hp.omega)) < 1e-10


# -- periodicity and Floquet multipliers against scipy ----------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("which", ["A", "B"])
def test_orbits_are_periodic_and_multipliers_match_fd(which, A, B, hopf_A, hopf_B):
    sw, hps = (A, hopf_A) if which == "A" else (B, hopf_B)
    # A: the Hopf curve through the S1 equilibrium (real eigenvalue < 0); B: the 0/4 curve
    hp = next(h for h in hps if h.real_eigenvalue < 0 and ("0/4" in h.regimes or which == "A"))
    br = pe.continue_branch(sw, hp, parameter="Ma", n_steps=8)
    assert br.success and len(br.orbits) == 8
    for orb in (br.orbits[1], br.orbits[-1]):
        assert orb.amplitude > 1e-2
        qT = _ivp(sw, orb.q0, orb.Ma, orb.cos_psi, orb.period)
        # stated tolerance: 1e-6 sign-free (collocation N=40, d=4 vs DOP853 rtol 1e-10)
        assert quaternion_distance(qT, orb.q0) < 1e-6
        assert abs(orb.trivial_multiplier - 1) < 1e-6
        M_fd = _fd_monodromy(sw, orb)
        f0 = Dynamics(sw).rhs_numpy(orb.q0[:, None], orb.Ma, orb.cos_psi)[:, 0]
        _, triv, _, nt = pe.floquet(M_fd, orb.q0, f0)
        assert abs(triv - 1) < 1e-5
        a, b = np.sort_complex(nt), np.sort_complex(orb.nontrivial_multipliers)
        assert np.allclose(a, b, rtol=1e-5, atol=1e-7), (a, b)


def test_radial_multiplier_is_exp_minus_kT(B, hopf_B):
    """Short orbits of B (T ~ 7) with a weak norm gain k = 0.1: exp(-k T) ~ 0.5 is visible."""
    hp = min((h for h in hopf_B if h.real_eigenvalue < 0), key=lambda h: h.period)
    br = pe.continue_branch(B, hp, parameter="Ma", n_steps=3, norm_gain=0.1)
    orb = br.orbits[-1]
    exact = math.exp(-0.1 * orb.period)
    assert abs(orb.radial_multiplier - exact) < 1e-7
    assert np.min(np.abs(orb.multipliers - exact)) < 1e-7
    assert np.min(np.abs(orb.multipliers - 1)) < 1e-7
    # stability does not depend on k (the paper's sec. 4.2 claim): same multipliers at k = 1
    hp1 = pe.continue_branch(B, hp, parameter="Ma", n_steps=3).orbits[-1]
    assert abs(hp1.period - orb.period) < 1e-6 * orb.period
    assert np.allclose(np.sort_complex(hp1.nontrivial_multipliers),
                       np.sort_complex(orb.nontrivial_multipliers), rtol=1e-6)


# -- the Hopf limit ----------------------------------------------------------------------------

def test_amplitude_scales_like_sqrt_distance_and_period_tends_to_2pi_over_omega(B, hopf_B):
    hp = next(h for h in hopf_B if "0/4" in h.regimes and h.real_eigenvalue < 0)
    br = pe.continue_branch(B, hp, parameter="Ma", n_steps=10, h0=2e-3, h_max=4e-3)
    amp = np.array([o.amplitude for o in br.orbits])
    dist = np.array([abs(o.Ma - hp.Ma) for o in br.orbits])
    T = np.array([o.period for o in br.orbits])
    slope = np.polyfit(np.log(dist), np.log(amp), 1)[0]
    assert abs(slope - 0.5) < 0.05, slope               # Hopf normal form: a ~ sqrt(mu)
    # T - 2 pi / omega = O(a^2): relative error at the smallest orbit well below 1e-3
    assert abs(T[0] - hp.period) / hp.period < 1e-3
    c = (T - hp.period) / amp**2
    assert np.ptp(c[:4]) < 0.1 * np.abs(c[:4]).max() + 1e-12


# -- continuation behaviour --------------------------------------------------------------------

def test_constant_period_branch_keeps_period_and_stops_cleanly(B, hopf_B):
    hp = next(h for h in hopf_B if "0/4" in h.regimes and h.real_eigenvalue < 0)
    br = pe.continue_branch(B, hp, parameter="period", n_steps=6)
    assert all(abs(o.period - hp.period) < 1e-9 * hp.period for o in br.orbits)
    # a branch whose period grows: the clean stop at T_max with a message
    br2 = pe.continue_branch(B, hp, parameter="Ma", n_steps=200, T_max=1.02 * hp.period)
    Ts = [o.period for o in br2.orbits]
    if max(Ts) > 1.02 * hp.period:
        assert "period grows without bound" in br2.message
    else:
        pytest.fail(f"period did not grow: {br2.message}")
    assert br2.success


def test_event_detection_on_synthetic_multipliers():
    def fake(mults):
        m = np.asarray(mults, dtype=complex)
        return pe.PeriodicOrbit(success=True, message="", Ma=0.1, cos_psi=0.0, period=1.0, sign=1,
                                tau=np.zeros(1), q=np.zeros((1, 4)), q0=np.array([0, 0, 0, 1.0]),
                                multipliers=m, trivial_multiplier=1, radial_multiplier=0,
                                nontrivial_multipliers=m, stable=bool(np.all(abs(m) < 1)),
                                amplitude=0.1, residual=0.0, stats={})
    assert pe._event(fake([0.9, 0.5]), fake([1.1, 0.5])) == "fold_of_cycles"
    assert pe._event(fake([-0.9, 0.5]), fake([-1.1, 0.5])) == "period_doubling"
    assert pe._event(fake([0.9 + 0.1j, 0.9 - 0.1j]), fake([1.0 + 0.1j, 1.0 - 0.1j])) \
        == "neimark_sacker"
    assert pe._event(fake([0.5, 0.4]), fake([0.6, 0.4])) is None


# -- paper claims (sec. 4.3) -------------------------------------------------------------------

def _regime(sw, o):
    r = symswim.solve(sw, Ma=o.Ma, cos_psi=o.cos_psi)
    return f"{r.stable_count}/{r.count}"


@pytest.mark.slow
def test_paper_claims_A_and_B(A, B, hopf_A, hopf_B):
    # A: every orbit of every foil born on the Hopf curves bordering 2/4 is unstable
    for hp in hopf_A:
        assert "2/4" in hp.regimes
        br = pe.continue_branch(A, hp, parameter="period", n_steps=15)
        assert br.orbits and not any(o.stable for o in br.orbits), hp
    # B: the foil of the Hopf curve bordering 0/4 (S1 half, real eigenvalue < 0) has stable
    # and unstable orbits, and unstable ones inside the 1/4 regime
    stable, unstable_14 = 0, 0
    for hp in hopf_B:
        if "0/4" not in hp.regimes or hp.real_eigenvalue > 0:
            continue
        br = pe.continue_branch(B, hp, parameter="period", n_steps=25)
        stable += sum(o.stable for o in br.orbits)
        unstable_14 += sum((not o.stable) and _regime(B, o) == "1/4" for o in br.orbits)
    assert stable > 0 and unstable_14 > 0
    # B: the orbits born on the curves bordering 2/4 are unstable
    for hp in hopf_B:
        if "2/4" in hp.regimes and hp.period < 100:
            br = pe.continue_branch(B, hp, parameter="period", n_steps=10)
            assert not any(o.stable for o in br.orbits[1:]), hp


# -- orbits away from the Hopf curves ----------------------------------------------------------

@pytest.mark.slow
def test_stable_orbit_from_simulation_in_the_0_0_regime(A):
    """Above Ma = sigma1 there is no equilibrium: the attractor is a periodic orbit."""
    orbits = pe.orbit_from_simulation(A, Ma=0.04, cos_psi=0.0, n=1, seed=3)
    assert orbits and orbits[0].success
    orb = orbits[0]
    assert orb.stable and np.all(np.abs(orb.nontrivial_multipliers) < 1)
    qT = _ivp(A, orb.q0, orb.Ma, orb.cos_psi, orb.period)
    assert quaternion_distance(qT, orb.q0) < 1e-6


# -- command line --------------------------------------------------------------------------

def test_cli_json_contract_and_plot(capsys, tmp_path):
    png = tmp_path / "foil.png"
    code = main(["periodic", "B", "--magnetisation=table", "--from-hopf", "--curve", "0",
                 "--n-steps", "3", "--continue", "period", "--json", "--plot", str(png)])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert len(d["orbits"]) == 3
    for o in d["orbits"]:
        assert {"Ma", "cos_psi", "period", "q0", "floquet_multipliers", "stable"} <= set(o)
        assert len(o["q0"]) == 4 and len(o["floquet_multipliers"]) == 4
        assert {m["kind"] for m in o["floquet_multipliers"]} == {"trivial", "radial",
                                                                 "nontrivial"}
        assert all({"real", "imag"} <= set(m) for m in o["floquet_multipliers"])
    assert png.exists() and not list(tmp_path.glob(".*tmp*"))


@pytest.mark.parametrize("argv", [
    ["periodic", "A", "--from-hopf", "--curve", "7"],
    ["periodic", "A", "--from-hopf", "--Ma=0.01"],
    ["periodic", "A", "--from-simulation"],
    ["periodic", "A", "--from-hopf", "--T-max-factor=-1e0"],
])
def test_cli_bad_input(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1


def test_branch_foil_and_hopf_point_carry_the_result_contract(A):
    """success, message and a JSON-ready as_dict on HopfPoint, Branch and Foil (issue 26); the
    dictionaries hold the objects' own numbers."""
    from symswim.regimes import boundaries

    f = pe.foil(A, 0, n_points=1, n_steps=2, bounds=boundaries(A, n_theta=181, n_phi=91),
                n_intervals=10, degree=3)
    hp, br = f.hopf[0], f.branches[0]
    d = json.loads(json.dumps(f.as_dict()))
    assert d["success"] is f.success is br.success is True and d["message"] == f.message
    assert hp.success and f"Hopf curve {hp.curve}" in hp.message
    assert d["hopf"][0]["Ma"] == hp.Ma and d["hopf"][0]["regimes"] == list(hp.regimes)
    v = np.array(d["hopf"][0]["eigenvector"]["real"]) + 1j * np.array(
        d["hopf"][0]["eigenvector"]["imag"])
    assert np.array_equal(v, hp.eigenvector)
    b = d["branches"][0]
    assert (b["n_orbits"], b["message"], b["hopf"]["curve"]) == (len(br.orbits), br.message,
                                                                   hp.curve)
    assert [o["period"] for o in b["orbits"]] == [o.period for o in br.orbits]
    empty = pe.Foil(curve=0, hopf=(), branches=())
    assert not empty.success and empty.message.startswith("Hopf curve 0: 0 of 0")
