"""Tests of symswim.brownian, the lab-frame Brownian dynamics, against independent results:
(a) a free sphere's Stokes-Einstein MSD and rotational decorrelation (Perrin), also about an
off-centre reference point; (b) a free swimmer under a fixed-axis field against the
rotating-frame model of symswim.noise; (c) a heavy sphere above a wall against the Boltzmann
distribution of its height (with and without the RFD drift); (d) the deterministic limit
xi -> inf against symswim.navigation.simulate_moving_axis under a turning axis (order 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symswim import noise as nz
from symswim import solve
from symswim.brownian import (
    EnvironmentDynamics,
    SphereFloor,
    SphereFloorDynamics,
    brownian,
    lab_statistics,
    mean_ci,
    mobility_divergence,
    se3_exp,
    seconds_per_step,
    step_limits,
)
from symswim.errors import InputError
from symswim.fluid.blobs import single_blob_mobility
from symswim.fluid.floor import Floor, floor_table
from symswim.kinematics import quat_to_rot
from symswim.loads import Loads
from symswim.mobility import sphere_swimmer
from symswim.navigation.field import AxisPath, MovingAxisField
from symswim.navigation.model import lab_orientation, simulate_moving_axis
from symswim.shapes import Spheroid
from symswim.swimmer import load_swimmer

# Statistical comparisons: within Z_TOL standard errors (two-sided false-alarm rate 6e-5 each);
# the seeds are fixed, so a failure is reproducible.
Z_TOL = 4.0


@pytest.fixture(scope="module")
def A():
    return load_swimmer("A")


def _within(m, ci, ref, ref_se=0.0):
    se = (ci[1] - ci[0]) / (2 * 1.96)
    return abs(m - ref) < Z_TOL * math.hypot(se, ref_se)


# --------------------------------------------------------------------------------------------
# Kernels
# --------------------------------------------------------------------------------------------

def test_se3_exp_composes_like_the_group():
    """exp(s d) exp(u d) = exp((s + u) d) for one twist (a one-parameter subgroup)."""
    rng = np.random.default_rng(0)
    d = rng.standard_normal((5, 6))
    x, p = rng.standard_normal((5, 3)), rng.standard_normal((5, 4))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    x1, p1 = se3_exp(*se3_exp(x, p, 0.3 * d), 0.9 * d)
    x2, p2 = se3_exp(x, p, 1.2 * d)
    assert np.allclose(x1, x2, atol=1e-12)
    assert np.allclose(quat_to_rot(p1), quat_to_rot(p2), atol=1e-12)


def test_sphere_floor_is_the_single_blob_mobility_and_its_repulsion_integrates():
    s = SphereFloor(radius=1.0, strength=20.0, range=0.1)
    for h in (1.1, 1.5, 3.0):
        assert np.allclose(s.lab_mobility(np.array([h]))[0], single_blob_mobility(h), atol=1e-15)
    # U = S * surface integral of exp(-z/range): quadrature on the sphere at h = 1.3
    u = np.linspace(-1, 1, 20001)
    quad = 20.0 * 2 * math.pi * np.trapezoid(np.exp(-(1.3 + u) / 0.1), u)
    assert float(s.energy(1.3)) == pytest.approx(quad, rel=1e-6)
    # the force is -dU/dh
    assert float(s.force(1.3)) == pytest.approx(-(s.energy(1.3 + 1e-6) - s.energy(1.3 - 1e-6))
                                                / 2e-6, rel=1e-6)


def test_environment_with_the_sphere_floor_gives_the_vectorised_twist():
    """The same heavy sphere through Environment (wall protocol, Loads) and vectorised."""
    floor = SphereFloor(radius=1.0, strength=20.0, range=0.1)
    W = 4.0
    loads = Loads(gamma=W, eps_b=-0.5)            # force coefficient -W: weight W downwards
    env = EnvironmentDynamics(sphere_swimmer(), loads=loads, wall=floor)
    vec = SphereFloorDynamics(floor, weight=W)
    rng = np.random.default_rng(1)
    x = np.column_stack([rng.standard_normal((6, 2)), 1.1 + rng.random(6)])
    p = rng.standard_normal((6, 4))
    R = quat_to_rot(p / np.linalg.norm(p, axis=1, keepdims=True))
    assert np.allclose(env.twist(x, R, 0.0), vec.twist(x, R, 0.0), rtol=1e-12, atol=1e-15)
    assert np.allclose(env.mobility(x, R), vec.mobility(x, R), rtol=1e-12, atol=1e-15)


def test_the_rfd_drift_is_the_divergence_of_an_orientation_dependent_floor_mobility():
    """A spheroid's floor table (its mobility depends on the height and on the wall normal in
    body axes): the mean of 4000 random finite differences at a tilted pose near the wall
    equals the central-difference ``div M`` (all six components, within 4 standard errors);
    for the sphere the central difference is ``dM_zz/dh`` plus ``2 c n`` in closed form."""
    shape = Spheroid(1.5, 1.0)
    table = floor_table(shape, gap_range=(0.3, 3.0), n_gaps=6, n_theta=4, n_phi=8,
                        spacing=0.8)
    dyn = EnvironmentDynamics(sphere_swimmer(), wall=Floor(sphere_swimmer(), table, z=-2.0,
                                                           shape=shape))
    p = np.array([[0.2, -0.3, 0.1, 0.9]]) / np.linalg.norm([0.2, -0.3, 0.1, 0.9])
    x = np.array([[0.3, 0.1, 0.0]])
    ref = mobility_divergence(dyn, x, p)[0]
    samples = mobility_divergence(dyn, np.repeat(x, 4000, 0), np.repeat(p, 4000, 0),
                                  samples=1, seed=3)
    se = samples.std(axis=0, ddof=1) / math.sqrt(len(samples))
    assert np.all(np.abs(samples.mean(axis=0) - ref) < Z_TOL * se), (samples.mean(0), ref, se)
    assert np.abs(ref).max() > 10 * se.max()                # the drift is resolved
    # the sphere: closed form
    h = 1.5
    sph = SphereFloorDynamics(SphereFloor(), weight=1.0)
    d = mobility_divergence(sph, np.array([[0.0, 0.0, h]]), np.array([[0.0, 0, 0, 1]]))[0]
    dMzz = (9 / 8 / h**2 - 3 / 2 / h**4 + 5 / 8 / h**6) / (6 * math.pi)
    assert d[2] == pytest.approx(dMzz + 2 * 3 / 32 / h**4 / (6 * math.pi), rel=1e-6)


# --------------------------------------------------------------------------------------------
# (a) free sphere: Stokes-Einstein and Perrin
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("offset", [None, (0.0, 0.0, 0.7)])
def test_free_sphere_msd_and_rotational_decorrelation(offset):
    """<|x_c(t) - x_c(0)|^2> = 6 D t (D = k_B T/(6 pi a)) for the centre, and <u(t).u(0)> =
    exp(-2 D_r t) (D_r = k_B T/(8 pi a^3)); about an off-centre reference point the coupling
    of the mobility must not move the centre (the SE(3) exponential's Ito drift)."""
    xi, n, t_end = 2.0, 600, 30.0
    sw = sphere_swimmer(offset=offset)
    r = brownian(EnvironmentDynamics(sw), xi=xi, t_end=t_end, n=n, dt=0.25, n_out=7,
                 seed=11)
    assert r.success
    off = np.zeros(3) if offset is None else np.asarray(offset)
    R = quat_to_rot(r.q, unit=True)                        # (n, T, 3, 3)
    centre = r.x - R @ off                                  # the sphere's centre
    D, Dr = 1 / (xi * 6 * math.pi), 1 / (xi * 8 * math.pi)
    for k in range(1, len(r.t)):
        sq = np.sum((centre[:, k] - centre[:, 0]) ** 2, axis=1)
        m, ci = mean_ci(sq)
        assert _within(m, ci, 6 * D * r.t[k]), (k, m, 6 * D * r.t[k])
        u = np.einsum("ni,ni->n", R[:, k, :, 2], R[:, 0, :, 2])
        m, ci = mean_ci(u)
        assert _within(m, ci, math.exp(-2 * Dr * r.t[k])), (k, m)
    drift = centre[:, -1] - centre[:, 0]
    for i in range(3):
        m, ci = mean_ci(drift[:, i])
        assert _within(m, ci, 0.0)


# --------------------------------------------------------------------------------------------
# (b) a free swimmer under a fixed-axis field: the rotating-frame model of symswim.noise
# --------------------------------------------------------------------------------------------

def test_fixed_axis_statistics_agree_with_the_rotating_frame_model(A):
    """Swimmer A on its fast branch at (0.015, 0.01), xi = 300: the mean axial velocity
    (reduced by the noise, below the deterministic 4.18e-4) and the mean precession agree
    with noise.langevin within their confidence intervals."""
    Ma, cp, xi, T, n = 0.015, 0.01, 300.0, 400.0, 32
    e = max(solve(A, Ma=Ma, cos_psi=cp).stable, key=lambda e: e.v_ax)
    ref = nz.langevin(A, Ma=Ma, cos_psi=cp, xi=xi, n=n, t_end=T, burn_in=100.0, seed=3,
                      q0=e.quaternion)
    f = MovingAxisField(AxisPath.fixed(), Ma=Ma, cos_psi=cp)
    r = brownian(EnvironmentDynamics(A, field=f), xi=xi, t_end=T, n=n, burn_in=100.0,
                 q0=lab_orientation(e.quaternion, f), n_out=101, seed=4)
    s = lab_statistics(r)
    assert s.success and r.dt == pytest.approx(ref.dt)
    ref_se = (ref.mean_v_ax_ci[1] - ref.mean_v_ax_ci[0]) / (2 * 1.96)
    assert _within(s.mean_v_ax, s.mean_v_ax_ci, ref.mean_v_ax, ref_se)
    assert s.mean_v_ax_ci[1] < e.v_ax                       # the noise slows it (both models)
    ref_se = (ref.sin_precession_ci[1] - ref.sin_precession_ci[0]) / (2 * 1.96)
    assert _within(s.sin_precession, s.sin_precession_ci, ref.sin_precession, ref_se)


# --------------------------------------------------------------------------------------------
# (c) a heavy sphere above the wall: the Boltzmann distribution of its height
# --------------------------------------------------------------------------------------------

def test_heavy_sphere_height_is_boltzmann_only_with_the_rfd_drift():
    """Weight 4 (gravitational length a/4), repulsion 20 exp(-z/0.1) per area, xi = 1: the
    mean height over 200 trajectories matches exp(-(W h + U(h))/k_B T) with the RFD drift;
    without the div M drift it sits significantly lower (the mobility vanishes towards the
    wall, so the missing drift is upwards)."""
    dyn = SphereFloorDynamics(SphereFloor(strength=20.0, range=0.1), weight=4.0)
    grid = np.linspace(1.0, 4.0, 6001)
    ref = float(np.trapezoid(grid * dyn.boltzmann(grid, 1.0), grid))
    lim = min(dyn.limits().limits(1.0).values())
    means = {}
    for drift in ("rfd", "none"):
        r = brownian(dyn, xi=1.0, t_end=60.0, n=200, dt=0.5 * lim, x0=[0, 0, 1.6],
                     burn_in=10.0, n_out=2, drift=drift, seed=5)
        assert r.success
        means[drift] = mean_ci(r.z_mean)
        if drift == "rfd":
            # no torque: the orientation is uniform (the body-frame mobility depends on R,
            # so the rotational part of div M is tested too): <e3> = 0, <e3_z^2> = 1/3
            e3 = quat_to_rot(r.q_final, unit=True)[:, :, 2]
            for i in range(3):
                assert _within(*mean_ci(e3[:, i]), 0.0)
            assert _within(*mean_ci(e3[:, 2] ** 2), 1.0 / 3.0)
    assert _within(*means["rfd"], ref)
    m, ci = means["none"]
    assert ci[1] < ref and not _within(m, ci, ref)


# --------------------------------------------------------------------------------------------
# (d) the deterministic limit under a turning axis
# --------------------------------------------------------------------------------------------

def test_xi_infinite_is_the_deterministic_run_to_second_order(A):
    e = max(solve(A, Ma=0.02, cos_psi=0.0).stable, key=lambda e: e.v_ax)
    f = MovingAxisField(AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 0], rate=2e-3,
                                         t_end=100.0), Ma=0.02, cos_psi=0.0)
    q0 = lab_orientation(e.quaternion, f)
    ref = simulate_moving_axis(A, f, t_end=100.0, q0=q0, n_out=3, rtol=1e-11, atol=1e-13)
    errs = []
    for dt in (0.4, 0.2):
        r = brownian(EnvironmentDynamics(A, field=f), xi=math.inf, t_end=100.0, dt=dt, q0=q0,
                     n_out=3)
        errs.append(max(np.abs(r.x_final[0] - ref.x[-1]).max(),
                        np.abs(quat_to_rot(r.q_final[0]) - quat_to_rot(ref.q[-1])).max()))
    assert errs[1] < 1e-6
    assert 3.0 < errs[0] / errs[1] < 5.0                  # Heun: order 2
    # a large finite xi is close to it (the noise is O(xi^-1/2))
    r = brownian(EnvironmentDynamics(A, field=f), xi=1e10, t_end=100.0, dt=0.2, q0=q0,
                 n_out=3, seed=2)
    assert np.abs(r.x_final[0] - ref.x[-1]).max() < 1e-3


def test_a_run_continued_from_t0_under_another_field_object_is_the_same_run(A):
    """What a closed loop does (re-plan, continue): [0, T] then [T, 2T] from t0 = T with
    ``with_field`` equals one run over [0, 2T] (the same steps, deterministic limit)."""
    f = MovingAxisField(AxisPath.turning(n0=[0, 0, 1], about=[0, 1, 0], rate=3e-3,
                                         t_end=80.0), Ma=0.02, cos_psi=0.0)
    dyn = EnvironmentDynamics(A)
    one = brownian(dyn.with_field(f), xi=math.inf, t_end=80.0, dt=0.4, n_out=3)
    half = brownian(dyn.with_field(f), xi=math.inf, t_end=40.0, dt=0.4, n_out=2)
    rest = brownian(dyn.with_field(f), xi=math.inf, t_end=40.0, dt=0.4, n_out=2, t0=40.0,
                    x0=half.x_final[0], q0=half.q_final[0], seed=np.random.default_rng(1))
    assert np.allclose(rest.x_final, one.x_final, rtol=0, atol=1e-12)
    assert np.allclose(rest.q_final, one.q_final, rtol=0, atol=1e-12)
    assert dyn.field is None and rest.as_dict()["seed"] is None


# --------------------------------------------------------------------------------------------
# Checks and limits
# --------------------------------------------------------------------------------------------

def test_bad_input_is_one_line():
    dyn = SphereFloorDynamics(SphereFloor(range=0.1), weight=1.0)
    for kw, text in ((dict(xi=0.0), "xi must be > 0"), (dict(xi=math.nan), "xi must be > 0"),
                     (dict(xi=1.0, x0=[0, 0, 0.5]), "the body would cut the wall"),
                     (dict(xi=1.0, dt=1.0), "the wall's stiffness"),
                     (dict(xi=1.0, drift="fixman"), "drift must be")):
        kw.setdefault("x0", [0, 0, 1.5])
        with pytest.raises(InputError, match=text):
            brownian(dyn, t_end=1.0, n=2, **kw)


def test_the_default_step_keeps_below_every_limit(A):
    dyn = EnvironmentDynamics(A, field=MovingAxisField(AxisPath.fixed(), Ma=0.015,
                                                      cos_psi=0.01))
    h = step_limits(dyn, 100.0, None)
    assert h == pytest.approx(nz.default_dt(nz.Model(A, 100.0), 0.015))
    assert all(h <= 0.02 * v for v in dyn.limits().limits(100.0).values())
    # no field: the diffusion limit sets it, as in noise.default_dt
    sphere = sphere_swimmer()
    assert step_limits(EnvironmentDynamics(sphere), 2.0, None) == pytest.approx(
        nz.default_dt(nz.Model(sphere, 2.0, field=False), 0.0))
    assert seconds_per_step(dyn, xi=100.0, n=2) > 0
