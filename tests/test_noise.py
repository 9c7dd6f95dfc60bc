"""Tests of symswim.noise: kernels, mobility algebra, and the Langevin integrator against
independently known results (Boltzmann distribution, Perrin's free rotational diffusion,
the Stokes–Einstein MSD, the deterministic limit)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from symswim import noise as nz
from symswim import solve
from symswim.dynamics import integrate, quaternion_distance
from symswim.errors import InputError
from symswim.kinematics import hat, normalise_quaternion, quat_mul, quat_to_rot, rotvec_to_quat
from symswim.mobility import MobilityBlocks, centre_of_mobility, shift_mobility
from symswim.swimmer import Swimmer, load_swimmer

# Every statistical test below compares with a reference at a stated false-alarm rate
# (KS: p > 1e-3; means: within 4 standard errors, two-sided rate 6e-5 each); the seeds are
# fixed, so a failure is reproducible.
KS_ALPHA = 1e-3
Z_TOL = 4.0


def _rot(q):
    """``Q(q)`` of unit quaternions in noise's layout ``(4, N) -> (3, 3, N)``."""
    return quat_to_rot(q, axis=0, unit=True)


def _shift(M, r):
    """The 6x6 mobility about ``O + r`` (symswim.mobility works on blocks)."""
    return shift_mobility(*MobilityBlocks.from_matrix(M), r).matrix()


def _centre(M):
    b = MobilityBlocks.from_matrix(M)
    return centre_of_mobility(b.M12, b.M22)


@pytest.fixture(scope="module")
def A():
    return load_swimmer("A")


# --------------------------------------------------------------------------------------------
# Kernels and mobility algebra (exact identities)
# --------------------------------------------------------------------------------------------

def test_quaternion_kernels_match_scipy_rotations():
    rng = np.random.default_rng(0)
    a, b = (normalise_quaternion(rng.standard_normal(4)) for _ in range(2))
    Ra, Rb = _rot(a[:, None])[..., 0], _rot(b[:, None])[..., 0]
    assert np.allclose(_rot(quat_mul(a[:, None], b[:, None], axis=0))[..., 0], Ra @ Rb, atol=1e-14)
    for phi in (rng.standard_normal(3), 1e-7 * rng.standard_normal(3)):
        e = rotvec_to_quat(phi[:, None], axis=0)
        assert np.allclose(_rot(e)[..., 0], Rotation.from_rotvec(phi).as_matrix(),
                           atol=1e-14)
        # J = int_0^1 exp(s [phi]x) ds by 20-point Gauss-Legendre (smooth integrand)
        xg, wg = np.polynomial.legendre.leggauss(20)
        J = sum(0.5 * w * expm(0.5 * (xs + 1) * hat(phi)) for xs, w in zip(xg, wg))
        v = rng.standard_normal(3)
        assert np.allclose(nz.left_jacobian_apply(phi[:, None], v[:, None])[:, 0], J @ v,
                           atol=1e-12)


def test_centre_of_mobility_and_ito_drift():
    offset = np.array([1.5, 0.3, -0.2])
    sph = nz.sphere_swimmer(offset=offset)
    M = nz.mobility_matrix(sph)
    # the sphere's centre is its centre of mobility: seen from P = centre + offset
    assert np.allclose(_centre(M), -offset, atol=1e-12)
    assert np.linalg.norm(nz.ito_drift(M)) > 0.01
    assert np.allclose(nz.ito_drift(_shift(M, -offset)), 0, atol=1e-14)
    # shifting there and back is the identity; D_long does not depend on the reference point
    assert np.allclose(_shift(_shift(M, offset), -offset), M, atol=1e-14)
    assert nz.long_time_diffusivity(M, 2.0) == pytest.approx(1 / (6 * math.pi * 2.0), rel=1e-12)
    MA = nz.mobility_matrix(load_swimmer("A"))
    r = _centre(MA)
    MC = _shift(MA, r)
    assert np.allclose(MC[:3, 3:], MC[:3, 3:].T, atol=1e-15)
    assert nz.long_time_diffusivity(_shift(MA, [0.3, -0.1, 0.4]), 1.0) == \
        pytest.approx(nz.long_time_diffusivity(MA, 1.0), rel=1e-12)


def test_perrin_spheroid_limits():
    # sphere limit and slender-body asymptotics (Batchelor 1970; the Perrin/Koenig formulas
    # are independent of both)
    M11, M22 = nz.prolate_spheroid_mobility(1 + 1e-6, 1.0)
    assert np.allclose(np.diag(M11), 1 / (6 * math.pi), rtol=1e-5)
    assert np.allclose(np.diag(M22), 1 / (8 * math.pi), rtol=1e-5)
    a = 1e3
    M11, M22 = nz.prolate_spheroid_mobility(a, 1.0)
    L = math.log(2 * a)
    assert 1 / M11[2, 2] == pytest.approx(4 * math.pi * a / (L - 0.5), rel=1e-4)
    assert 1 / M11[0, 0] == pytest.approx(8 * math.pi * a / (L + 0.5), rel=1e-4)
    assert 1 / M22[0, 0] == pytest.approx(8 * math.pi * a**3 / (3 * (L - 0.5)), rel=1e-4)
    assert 1 / M22[2, 2] == pytest.approx(16 * math.pi * a / 3, rel=1e-4)


def test_langevin_function():
    assert nz.langevin_function(1e-5) == pytest.approx(1e-5 / 3)
    assert nz.langevin_function(2.0) == pytest.approx(1 / math.tanh(2) - 0.5)


# --------------------------------------------------------------------------------------------
# Boltzmann distribution in a static field, for any mobility
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("xi", [0.5, 2.0, 10.0])
@pytest.mark.parametrize("which", ["A", "sphere"])
def test_static_field_boltzmann(which, xi, A):
    sw = A if which == "A" else nz.sphere_swimmer(magnetisation=[0.3, -0.5, 0.8])
    lam = float(np.linalg.eigvalsh(sw.M22)[0])
    t_end = 8.0 / (lam * (1.0 + 2.0 / xi))       # > 8 relaxation times of m . B
    dt = min(0.5, 0.2 * xi)
    res = nz.langevin(sw, Ma=0.0, cos_psi=1.0, xi=xi, n=2000, t_end=t_end, dt=dt, seed=11,
                      position=False)
    assert res.success
    B = _rot(res.q_final.T)[:, 2]              # body components of e_z
    c = sw.magnetisation @ B
    # p(c) ~ exp(xi c) on [-1, 1]: CDF in closed form
    cdf = lambda x: np.expm1(xi * (x + 1)) / np.expm1(2 * xi)   # noqa: E731
    assert stats.kstest(c, cdf).pvalue > KS_ALPHA
    se = c.std(ddof=1) / math.sqrt(c.size)
    assert abs(c.mean() - nz.langevin_function(xi)) < Z_TOL * se


# --------------------------------------------------------------------------------------------
# Free rotational diffusion (Perrin) and translational diffusion
# --------------------------------------------------------------------------------------------

def _axis_correlations(res):
    """<u_i(t) . u_i(0)> of the body axes (lab frame) at the stored times: (T, 3)."""
    R0 = _rot(res.q[:, 0].T)                   # (3, 3, n), rows = body axes in lab
    out = []
    for k in range(res.t.size):
        Rk = _rot(res.q[:, k].T)
        out.append(np.einsum("ijn,ijn->in", Rk, R0))  # (3, n)
    return np.array(out)                           # (T, 3, n)


@pytest.mark.parametrize("body", ["sphere", "prolate", "A"])
def test_free_rotational_diffusion(body, A):
    xi = 1.0
    if body == "sphere":
        sw = nz.sphere_swimmer()
    elif body == "prolate":
        M11, M22 = nz.prolate_spheroid_mobility(2.0, 1.0)
        sw = Swimmer.from_mobility(np.zeros((3, 3)), M22, [1, 0, 0], M11=M11, name="prolate")
    else:
        sw = A
    D, U = np.linalg.eigh(sw.M22 / xi)            # principal rotational diffusivities
    t_end = 1.0 / (2 * D.min())
    res = nz.langevin(sw, Ma=0.0, cos_psi=1.0, xi=xi, n=3000, t_end=t_end,
                      dt=0.002 / D.max(), seed=5, field=False, position=False, cores=False,
                      n_out=5)
    C = _axis_correlations(res)
    for k, t in enumerate(res.t):
        for i in range(3):
            # body axis e_i = sum_j U_ij (principal axis j): Perrin's first-rank correlation
            # <u(t).u(0)> = sum_j U_ij^2 exp(-(tr D - D_j) t); for a spheroid with axis e3:
            # exp(-2 D_perp t) for e3, exp(-(D_perp + D_par) t) for e1, e2.
            ref = np.sum(U[i] ** 2 * np.exp(-(D.sum() - D) * t))
            se = C[k, i].std(ddof=1) / math.sqrt(C.shape[2]) + 1e-12
            assert abs(C[k, i].mean() - ref) < Z_TOL * se + 1e-3, (body, t, i)
    if body == "prolate":
        Dp, Da = M22[0, 0], M22[2, 2]
        t = res.t[-1]
        assert np.mean(C[-1, 2]) == pytest.approx(math.exp(-2 * Dp * t), abs=0.03)
        assert np.mean(C[-1, 0]) == pytest.approx(math.exp(-(Dp + Da) * t), abs=0.03)


def test_free_translation_msd_and_ito_drift():
    """Sphere described about a point O off its centre C: the centre of mobility diffuses with
    6 D t exactly (D = 1/(6 pi xi)); O adds 2|r|^2 (1 - exp(-2 D_r t)); from a fixed start the
    mean displacement of O is R0 r (exp(-2 D_r t) - 1), the Ito drift."""
    xi, r = 1.0, np.array([2.0, 0.0, 0.0])
    sw = nz.sphere_swimmer(offset=r)
    Dt, Dr = 1 / (6 * math.pi * xi), 1 / (8 * math.pi * xi)
    q0 = np.array([0.0, 0.0, 0.0, 1.0])
    res = nz.langevin(sw, Ma=0.0, cos_psi=1.0, xi=xi, n=3000, t_end=40.0, dt=0.05, seed=7,
                      field=False, cores=False, q0=q0, n_out=5)
    for k, t in enumerate(res.t[1:], start=1):
        xo = res.x[:, k]                                     # displacement of O
        Rk = _rot(res.q[:, k].T)                          # Q = R^T (no field rotation)
        xc = xo - np.einsum("ijn,i->nj", Rk, r)              # C = O - R r  (R r = Q^T r)
        xc = xc + r                                          # C starts at -r
        msd_c = np.sum(xc**2, axis=1)
        se = msd_c.std(ddof=1) / math.sqrt(msd_c.size)
        assert abs(msd_c.mean() - 6 * Dt * t) < Z_TOL * se
        msd_o = np.sum(xo**2, axis=1)
        ref_o = 6 * Dt * t + 2 * r @ r * (1 - math.exp(-2 * Dr * t))
        assert abs(msd_o.mean() - ref_o) < Z_TOL * msd_o.std(ddof=1) / math.sqrt(msd_o.size)
        mean_o = xo.mean(axis=0)
        ref_mean = r * (math.exp(-2 * Dr * t) - 1)
        se_o = xo.std(axis=0, ddof=1) / math.sqrt(xo.shape[0])
        assert np.all(np.abs(mean_o - ref_mean) < Z_TOL * se_o)


def test_long_time_msd_of_swimmer_A(A):
    xi = 1.0
    M = nz.mobility_matrix(A)
    D = nz.long_time_diffusivity(M, xi)
    rc = _centre(M)
    res = nz.langevin(A, Ma=0.0, cos_psi=1.0, xi=xi, n=2000, t_end=50.0, dt=0.1, seed=3,
                      field=False, cores=False, n_out=2)
    Rk = _rot(res.q[:, -1].T)
    R0 = _rot(res.q[:, 0].T)
    dc = res.x[:, -1] + np.einsum("ijn,i->nj", Rk, rc) - np.einsum("ijn,i->nj", R0, rc)
    msd = np.sum(dc**2, axis=1)
    assert abs(msd.mean() - 6 * D * 50.0) < Z_TOL * msd.std(ddof=1) / math.sqrt(msd.size)


# --------------------------------------------------------------------------------------------
# Deterministic limit, weak order, estimators and switching statistics
# --------------------------------------------------------------------------------------------

def test_deterministic_limit_matches_dynamics(A):
    q0 = np.array([0.3, -0.2, 0.1, 0.9])
    ref = integrate(A, q0, Ma=0.015, cos_psi=0.01, t_end=200.0, rtol=1e-11, atol=1e-13)
    errs = []
    for dt in (0.4, 0.2):
        res = nz.langevin(A, Ma=0.015, cos_psi=0.01, xi=math.inf, n=1, t_end=200.0, dt=dt,
                          q0=q0, cores=False)
        errs.append(float(quaternion_distance(res.q_final[0], ref.q_final[0])))
        assert np.allclose(res.x_final[0], ref.x_final[0], atol=1e-5 + 1e-2 * np.abs(
            ref.x_final[0]).max())
    assert errs[1] < 1e-4
    assert 3.0 < errs[0] / errs[1] < 5.0                      # second order without noise
    # large xi: the noisy trajectories concentrate on the deterministic one
    res = nz.langevin(A, Ma=0.015, cos_psi=0.01, xi=1e8, n=20, t_end=200.0, dt=0.2, q0=q0,
                      cores=False, seed=1)
    assert np.max(quaternion_distance(res.q_final, ref.q_final[0])) < 5e-3


@pytest.mark.slow
def test_weak_order_is_one(A):
    w = nz.weak_order(A, Ma=0.015, cos_psi=0.01, xi=1.0, q0=[0.3, -0.2, 0.1, 0.9],
                      t_end=32.0, dt_min=1.0, levels=4, n=20000, seed=3)
    assert 0.6 < w.order < 1.6


def test_velocity_estimators_agree_and_branches_balance(A):
    res = nz.langevin(A, Ma=0.015, cos_psi=0.01, xi=3.0, n=300, t_end=1000.0, dt=0.4, seed=2)
    assert res.success and len(res.branches) == 2
    se_drift = np.std(res.v_ax, ddof=1) / math.sqrt(res.n)
    se_disp = np.std(res.v_ax_displacement, ddof=1) / math.sqrt(res.n)
    assert se_drift < se_disp                     # the conditional-mean estimator is quieter
    assert abs(res.mean_v_ax - res.v_ax_displacement.mean()) < Z_TOL * math.hypot(se_drift,
                                                                                  se_disp)
    lo, hi = res.mean_v_ax_ci
    assert lo < res.mean_v_ax < hi
    b0, b1 = res.branches
    assert b0.count > 20 and b1.count > 20
    # stationary two-state balance: transitions alternate along each trajectory
    assert abs(b0.count - b1.count) <= res.n
    assert b0.fraction + b1.fraction <= 1.0 + 1e-12
    assert res.fast == int(np.argmax([b.v_ax_deterministic for b in res.branches]))


def test_rate_interval_reference_values():
    # Garwood interval: k = 0 gives [0, -ln(0.025)/T]; k = 10: chi2 quantiles (tables)
    lo, hi = nz.rate_interval(0, 2.0)
    assert lo == 0 and hi == pytest.approx(-math.log(0.025) / 2.0)
    lo, hi = nz.rate_interval(10, 1.0)
    assert lo == pytest.approx(4.795, abs=1e-3) and hi == pytest.approx(18.390, abs=1e-3)


def test_reproducible_seeds_and_chunks(A):
    kw = dict(Ma=0.015, cos_psi=0.01, xi=5.0, n=10, t_end=20.0, chunk=4)
    a, b = nz.langevin(A, seed=4, **kw), nz.langevin(A, seed=4, **kw)
    assert np.array_equal(a.q_final, b.q_final) and np.array_equal(a.x_final, b.x_final)
    c = nz.langevin(A, seed=5, **kw)
    assert not np.allclose(a.q_final, c.q_final)
    assert np.allclose(np.linalg.norm(a.q_final, axis=1), 1) and np.all(a.q_final[:, 3] >= 0)


@pytest.mark.parametrize("kw, word", [
    ({"xi": 0.0}, "Langevin"), ({"xi": -1.0}, "Langevin"), ({"xi": float("nan")}, "Langevin"),
    ({"n": 0}, "n must"), ({"n": nz.MAX_TRAJECTORIES + 1}, "memory"),
    ({"t_end": -1.0}, "t_end"), ({"dt": 0.0}, "dt"), ({"n_out": 10**9}, "n_out"),
    ({"burn_in": 50.0}, "burn_in"),
])
def test_bad_inputs(kw, word, A):
    args = dict(Ma=0.015, cos_psi=0.01, xi=5.0, n=2, t_end=10.0)
    args.update(kw)
    with pytest.raises(InputError, match=word):
        nz.langevin(A, **args)


def test_equilibria_cores_are_the_stable_ones(A):
    res = nz.langevin(A, Ma=0.015, cos_psi=0.01, xi=1e6, n=2, t_end=1.0,
                      q0=solve(A, Ma=0.015, cos_psi=0.01).stable[1].quaternion)
    assert res.labels.tolist() == [1, 1]
    assert 0 < res.core_radius <= 0.15


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------

def _cli(capsys, *argv):
    from symswim.cli import main

    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_noise_json_contract(capsys):
    import json

    code, out, err = _cli(capsys, "noise", "A", "--Ma=0.015", "--cos-psi=0.01",
                          "--langevin=5", "--n=6", "--t-end=40", "--seed=3", "--states",
                          "--json")
    assert code == 0, err
    d = json.loads(out)
    assert {"langevin", "n", "t_end", "mean_v_ax", "mean_v_ax_ci", "switching",
            "fraction_fast"} <= set(d)
    assert d["langevin"] == 5 and d["n"] == 6 and d["t_end"] == 40
    assert len(d["switching"]) == 2
    for b in d["switching"]:
        assert {"rate", "rate_ci", "count"} <= set(b)
    q = np.array(d["q_final"])
    assert q.shape == (6, 4) and np.allclose(np.linalg.norm(q, axis=1), 1)
    assert np.all(q[:, 3] >= 0)
    code2, out2, _ = _cli(capsys, "noise", "A", "--Ma=0.015", "--cos-psi=0.01",
                          "--langevin=5", "--n=6", "--t-end=40", "--seed=3", "--states",
                          "--json")
    assert json.loads(out2)["q_final"] == d["q_final"]          # reproducible seed


def test_cli_noise_human_and_simulate_langevin(capsys):
    import json

    code, out, err = _cli(capsys, "noise", "A", "--Ma=0.015", "--cos-psi=0.01",
                          "--langevin=5", "--n=4", "--t-end=20")
    assert code == 0 and "mean axial velocity" in out and "branch #" in out
    code, out, err = _cli(capsys, "simulate", "A", "--Ma=0.015", "--cos-psi=0.01",
                          "--q0=0.3,-0.3,-0.15,0.89", "--t-end=30", "--langevin=20", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert {"t_end", "q_final", "x_final", "converged_to", "langevin"} <= set(d)
    assert d["converged_to"] in (None, 0, 1)


@pytest.mark.parametrize("argv, word", [
    (["--langevin=0"], "--langevin"), (["--langevin=-2"], "--langevin"),
    (["--langevin=nan"], "--langevin"), (["--langevin=inf"], "--langevin"),
    (["--n=0"], "--n"), (["--n=100000000"], "--n"), (["--n=200000", "--states"], "--n"),
    (["--t-end=0"], "--t-end"), (["--t-end=nan"], "--t-end"), (["--dt=0"], "--dt"),
    (["--dt=1e-9"], "--dt"), (["--seed=-1"], "--seed"), (["--burn-in=100"], "--burn-in"),
    (["--core-radius=2"], "--core-radius"), (["--Ma=-1"], "--Ma"),
    (["--cos-psi=2"], "--cos-psi"), (["--plot=/nonexistent/dir/x.png"], "--plot"),
    (["--plot=x.txt"], "--plot"),
])
def test_cli_noise_bad_inputs(argv, word, capsys):
    base = {"--langevin": "--langevin=5", "--Ma": "--Ma=0.015", "--cos-psi": "--cos-psi=0.01",
            "--t-end": "--t-end=10"}
    given = {a.split("=")[0] for a in argv}
    args = ["noise", "A"] + [v for k, v in base.items() if k not in given] + argv + ["--n=2"
                                                                                     if "--n"
                                                                                     not in given
                                                                                     else ""]
    code, out, err = _cli(capsys, *[a for a in args if a])
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], err


@pytest.mark.parametrize("argv, word", [
    (["--langevin=0"], "--langevin"), (["--langevin=nan"], "--langevin"),
    (["--seed=-3"], "--seed"),
])
def test_cli_simulate_langevin_bad_inputs(argv, word, capsys):
    code, out, err = _cli(capsys, "simulate", "A", "--Ma=0.015", "--cos-psi=0.01",
                          "--q0=0,0,0,1", "--t-end=5", *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], err


def test_smallest_size_scaling():
    """l_min follows xi = mu l^3 B / (k T) at the operating field of the rig."""
    from symswim.rig import Rig
    from symswim.swimmer import Physical

    A = load_swimmer("A")
    s = nz.xi_study(A, Ma=0.015, cos_psi=0.01, xis=[3.0], n=8, t_end=30.0)
    phys = Physical(length=2e-6, moment=4e-14)
    rig = Rig(field_max=12e-3, frequency_max=100.0, sample_rate=1e3)
    lim = nz.smallest_size(s, phys, rig, operation_time=1.0, speed_fraction=1.0)
    mu = 4e-14 / 8e-18
    assert lim.field == pytest.approx(min(12e-3, 2 * math.pi * 100 * phys.viscosity
                                          / (mu * 0.015)))
    assert lim.frequency <= 100.0 * (1 + 1e-12)
    if np.isfinite(lim.xi_required):
        assert mu * lim.length**3 * lim.field / (nz.K_B * nz.ROOM_TEMPERATURE) == \
            pytest.approx(lim.xi_required)


def test_study_json_round_trip(A):
    import json

    from symswim.commands._common import jsonable

    s = nz.xi_study(A, Ma=0.015, cos_psi=0.01, xis=[3.0], n=8, t_end=30.0)
    d = json.loads(json.dumps(jsonable(s.as_dict())))
    t = nz.XiStudy.from_dict(d)
    assert np.array_equal(t.xi, s.xi) and np.allclose(t.rates, s.rates)
    assert np.allclose(t.rates_ci, s.rates_ci) and t.fast == s.fast
    assert t.table() == s.table()
    # the per-xi columns, declared once (XiColumns): attributes, JSON row keys, dtypes
    columns = ["mean_v_ax", "mean_v_ax_ci", "rates", "rates_ci", "counts", "v_branch",
               "fraction_fast", "fraction_fast_ci", "v_long", "v_long_ci"]
    assert list(nz.XiColumns.names()) == columns
    assert [list(r) for r in d["rows"]] == [["langevin", "n", "t_end", "dt"] + columns] * 2
    for name in columns:
        a, b = getattr(s, name), getattr(t, name)
        assert a.shape == b.shape and a.dtype == b.dtype
        assert np.array_equal(a, b, equal_nan=True)
    assert t.counts.dtype.kind == "i"
    with pytest.raises(TypeError):  # built by keyword only
        nz.XiStudy(*[getattr(s, f.name) for f in dataclasses.fields(s)])
    with pytest.raises(InputError, match="bistable"):
        nz.xi_study(A, Ma=0.005, cos_psi=0.0, xis=[3.0], n=2, t_end=5.0)


def test_arrhenius_fit_recovers_a_synthetic_barrier():
    xi = np.array([1.0, 50.0, 100.0, 200.0, 400.0])
    rates = 2e-3 * np.exp(-0.01 * xi)
    fit = nz.arrhenius_fit(xi, rates, np.full(5, 100), relaxation=0.02)
    assert fit["xi_used"] == [100.0, 200.0, 400.0]      # 2e-3 e^{-0.5} > 1e-3 excluded
    assert fit["barrier"] == pytest.approx(0.01, rel=1e-10)
    assert fit["prefactor"] == pytest.approx(2e-3, rel=1e-8)


def test_a_step_beyond_the_resolvable_time_scale_is_refused():
    # issue 32: --t-end=100 --dt=1000 took one step of 100 and reported a confident mean
    A = load_swimmer("A")
    limit = 1.0 / (0.015 + nz.Model(A, 30.0).sigma1)        # the field and A turn a radian
    with pytest.raises(InputError, match=r"1/\(Ma \+ sigma1\)"):
        nz.langevin(A, Ma=0.015, cos_psi=0.01, xi=30.0, n=2, t_end=100.0, dt=1000.0)
    with pytest.raises(InputError, match="resolvable time scale"):
        nz.langevin(A, Ma=0.015, cos_psi=0.01, xi=30.0, n=2, t_end=3 * limit,
                    dt=1.5 * limit)               # two steps of 1.5 limit
    lam = float(np.linalg.eigvalsh(A.M22)[-1])
    h = 1.5 * 0.01 / (2 * lam)                    # 1.5 x the noise's limit at xi = 0.01
    with pytest.raises(InputError, match="rad\\^2 of rotational diffusion"):
        nz.langevin(A, Ma=0.0, cos_psi=1.0, xi=0.01, n=2, t_end=3 * h, dt=h)
    assert nz.langevin(A, Ma=0.015, cos_psi=0.01, xi=30.0, n=2, t_end=10 * limit,
                       dt=0.99 * limit).success   # 11 steps of 0.91 limit
