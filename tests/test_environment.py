"""The fast lab-frame right-hand side (session 7, issue 27/29 speed): the float kernels of
symswim.environment, symswim.navigation.field and symswim.fluid.flows against the array
formulas they replaced (written out here, as in the base commit 892f38d), and replays of a
navigation verification and of runs in flows against the numbers the base commit produced."""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np
import pytest

from symswim import load_swimmer, solve
from symswim.dynamics import PiecewiseConstant
from symswim.environment import Environment, mat_t_vec, mat_vec
from symswim.errors import InputError
from symswim.fluid.flows import (
    Poiseuille,
    channel_flow,
    parse_flow,
    pipe_flow,
    simple_shear,
    with_strain,
)
from symswim.hydro import StrainCouplings
from symswim.linalg import hat, quat_to_rot
from symswim.loads import Loads, gravity_matrices
from symswim.navigation.field import AxisPath, MovingAxisField
from symswim.navigation.model import MovingAxisModel, simulate_moving_axis
from symswim.navigation.obstacles import Obstacles, Sphere
from symswim.navigation.verify import verify_field

RNG = np.random.default_rng(2707)
HEAVY = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
PATH = AxisPath(t=[0.0, 100.0, 300.0, 700.0],
                axes=[[0, 0, 1], [0, 1, 1], [1, 0.3, 0.2], [0.1, -1, 0.3]])
SCHEDULE = PiecewiseConstant(t=[-5.0, 50.0, 200.0, 400.0], Ma=[0.01, 0.02, 0.015],
                             cos_psi=[0.1, 0.2, -0.3])


def _couplings(matrix):
    return StrainCouplings(success=True, message="", matrix=np.asarray(matrix, float),
                           error_estimate=0.0, errors=MappingProxyType({}),
                           reference_point=np.zeros(3), size=math.nan, levels=())


@pytest.fixture(scope="module")
def A():
    return load_swimmer("A")


@pytest.fixture(scope="module")
def S(A):
    """Swimmer A with made-up strain couplings (seed 7, scale 0.02): every coupling nonzero."""
    return with_strain(A, _couplings(np.random.default_rng(7).normal(size=(6, 5)) * 0.02))


# -- the field ---------------------------------------------------------------------------------
def _old_lab(field, t):
    """The base commit's ``lab``: ``G b`` with the magnetic frame's matrices."""
    G, _, cp = field.magnetic_frame(t)
    return G @ np.array([math.sqrt(max(1 - cp * cp, 0.0)), 0.0, cp])


def _old_chi(u, chi0, t):
    """The base commit's field angle of a piecewise-constant driving (the overlap sum)."""
    inner = u.t[1:-1]
    lo, hi = np.concatenate([[-np.inf], inner]), np.concatenate([inner, [np.inf]])
    return chi0 + float(np.sum(u.Ma * np.clip(np.minimum(hi, t) - np.maximum(lo, 0.0), 0.0,
                                              None)))


@pytest.mark.parametrize("field", [MovingAxisField(PATH, Ma=0.015, cos_psi=0.3, chi0=0.2),
                                   MovingAxisField(PATH, Ma=SCHEDULE, chi0=-0.4),
                                   MovingAxisField(AxisPath.fixed([1, 2, 3]), Ma=0.02,
                                                   cos_psi=-0.5)])
def test_the_float_field_is_the_matrix_field(field):
    """Before, on and after every arc and driving piece, and at their boundaries."""
    ts = np.concatenate([RNG.uniform(-50.0, 900.0, 300), PATH.t, SCHEDULE.t, [0.0]])
    for t in ts:
        assert np.allclose(field.lab(t), _old_lab(field, t), rtol=0, atol=1e-14)
        assert np.allclose(field.lab_xyz(t), field.lab(t), rtol=0, atol=0)
        if isinstance(field.Ma, PiecewiseConstant):
            assert abs(field.driving(t).chi - _old_chi(SCHEDULE, -0.4, t)) < 1e-13


def test_frame_columns_is_the_frame_times_the_vector():
    for t in RNG.uniform(-10.0, 800.0, 50):
        c = RNG.normal(size=3)
        assert np.allclose(PATH.frame_columns(t, *c), PATH.frame(t)[0] @ c, atol=1e-14)


# -- the right-hand side -----------------------------------------------------------------------
def _old_flow_rates(bound, x, R):
    """The base commit's flow response: the array formulas of LinearFlow and Poiseuille."""
    f = bound.flow
    if isinstance(f, Poiseuille):
        s = -2.0 * f.peak / f.width**2 * f.offset(x)
        U = f.peak * (1 - float(f.offset(x) @ f.offset(x)) / f.width**2) * f.direction
        Om, E = 0.5 * np.cross(s, f.direction), 0.5 * (np.outer(f.direction, s) +
                                                        np.outer(s, f.direction))
    else:
        r = x - f.x0
        U, Om, E = f.U + np.cross(f.Omega, r) + f.E @ r, f.Omega, f.E
    v, w = R.T @ U, R.T @ Om
    if bound.couplings is not None:
        q = bound.couplings @ (R.T @ E @ R).ravel()
        v, w = v + q[:3], w + q[3:]
    return v, w


class _Wall:
    """A made-up wall: a fixed symmetric mobility and a wrench linear in the height."""

    def __init__(self, sw):
        M = np.zeros((6, 6))
        M[:3, :3], M[:3, 3:], M[3:, :3], M[3:, 3:] = sw.M11, sw.M12, sw.M12.T, sw.M22
        self.M = 0.8 * M

    def mobility(self, x, R):
        return self.M

    def wrench(self, x, R):
        return 1e-3 * x[2] * (R.T @ np.array([0, 0, 1.0])), np.array([0.0, 1e-4, 0.0])

    def check_pose(self, x, R):
        pass


def _old_rhs(sw, t, y, field, *, loads=None, flow=None, wall=None):
    """The base commit's MovingAxisModel.rhs with Environment.body_rates, in arrays."""
    p, x = y[3:7], y[:3]
    R = quat_to_rot(p)
    Bb = R.T @ _old_lab(field, t)
    m = np.asarray(sw.magnetisation, float)
    if wall is None:
        omega, v = sw.P @ Bb, sw.M12 @ hat(m) @ Bb
        if loads is not None:
            K, H = gravity_matrices(sw, loads)
            g = R.T @ np.asarray(loads.up, float)
            omega, v = omega + K @ g, v + H @ g
    else:
        tau = hat(m) @ Bb
        fw, tw = wall.wrench(x, R)
        vel = wall.mobility(x, R) @ np.concatenate([fw, tau + tw])
        omega, v = vel[3:], vel[:3]
    if flow is not None:
        vf, wf = _old_flow_rates(flow.bind(sw), x, R)
        omega, v = omega + wf, v + vf
    dp = 0.5 * np.concatenate([p[3] * omega + np.cross(p[:3], omega), [-(p[:3] @ omega)]])
    return np.concatenate([R @ v, dp])


FLOWS = {"none": None, "uniform": parse_flow("uniform:1e-3,-2e-3,5e-4"),
         "rotation": parse_flow("rotation:0.004"), "shear": simple_shear(2e-3),
         "shear_xz": simple_shear(3e-3, flow=(0, 0, 1), gradient=(1, 1, 0)),
         "pipe": pipe_flow(2e-3, 20.0, direction=(1.0, 2.0, 0.5), centre=(1.0, 0.0, -1.0)),
         "channel": channel_flow(1e-3, 15.0, direction=(0, 0, 1), gradient=(0, 1, 0),
                                 centre=(0.5, -0.3, 2.0))}


# the made-up wall carries no gravity (its wrench is the field's only): no wall with loads
@pytest.mark.parametrize("name, wall, loaded", [(n, w, g) for n in sorted(FLOWS)
                                                for w, g in ((0, 0), (0, 1), (1, 0))])
def test_the_new_rhs_is_the_old_rhs_on_random_states(S, name, wall, loaded):
    """To 1e-12 (rates of order 1e-2) at random states (unnormalised quaternions) and times."""
    flow, loads = FLOWS[name], HEAVY if loaded else None
    w = _Wall(S) if wall else None
    model = MovingAxisModel(S, loads=loads, flow=flow, wall=w)
    field = MovingAxisField(PATH, Ma=0.015, cos_psi=0.3)
    for _ in range(40):
        y = np.concatenate([RNG.normal(size=3) * 5, RNG.normal(size=4) * RNG.uniform(0.5, 2)])
        t = RNG.uniform(-10.0, 800.0)
        old = _old_rhs(S, t, y, field, loads=loads, flow=flow, wall=w)
        new = model.rhs(t, y, field)
        assert np.abs(new - old).max() < 1e-12, (name, np.abs(new - old).max())


def test_body_rates_is_the_kernel_and_needs_x_where_the_flow_varies(S):
    env = Environment(S, flow=FLOWS["pipe"])
    R = quat_to_rot(RNG.normal(size=4))
    x = np.array([1.0, 2.0, 3.0])
    r = env.body_rates(R, np.array([0.6, 0.0, 0.8]), x=x)
    vf, wf = _old_flow_rates(env.flow, x, R)
    assert np.allclose(r.omega, S.P @ R.T @ [0.6, 0, 0.8] + wf, atol=1e-15)
    with pytest.raises(InputError, match="needs the position"):
        env.body_rates(R, np.array([1.0, 0, 0]))


def test_the_float_helpers():
    M = RNG.normal(size=(3, 3))
    v = RNG.normal(size=3)
    assert np.allclose(mat_vec(tuple(M.ravel()), v), M @ v, atol=1e-15)
    assert np.allclose(mat_t_vec(tuple(M.ravel()), v), M.T @ v, atol=1e-15)


# -- replays against the base commit -----------------------------------------------------------
def test_a_navigation_verification_replays_the_base_commit(A):
    """A verification on a turning three-arc axis path: the numbers of the base commit 892f38d
    (the same call run with the base's symswim on the path; session 7's
    /tmp/flow_replay.py). Measured: equal to 6e-16; the bound 1e-10 leaves room for another
    platform's round-off, grown over 2500 t_c."""
    eq = solve(A, Ma=0.026, cos_psi=0.0).stable[1]
    path = AxisPath(t=[0.0, 400.0, 1200.0, 2000.0],
                    axes=[[0, 0, 1], [0, 0.35, 1], [0.45, 0.35, 1], [0.45, 0.35, 1]])
    f = MovingAxisField(path, Ma=eq.Ma, cos_psi=eq.cos_psi)
    v = verify_field(A, f, eq, start=[0, 0, 0], target=[10.0, 20.0, 40.0], T=2500.0, tol=100.0,
                     obstacles=Obstacles(spheres=(Sphere((5.0, 5.0, 5.0), 1.0),)))
    assert np.abs(v.x_final - [0.5462738293862341, 0.503951419766399,
                               1.7209812299623226]).max() < 1e-10
    assert abs(v.branch_distance - 0.03309816651653924) < 1e-10
    assert abs(v.min_clearance - 6.1275587498729145) < 1e-10


@pytest.mark.parametrize("name, x, q, nfev", [
    ("pipe", [3.0114603864855054, 0.9657351228141617, 6.2479478187560415],
     [0.20887917172423376, 0.36311984836732, -0.8282520593082232, 0.37217199463847367], 1499),
    ("shear", [5.887348740760242, 0.9609601365101014, 0.4267812040985284],
     [0.20958611264821994, 0.3451756762895689, -0.840351262479552, 0.36157595264628645], 1547),
    ("channel_heavy", [3.0113254443885284, 0.9658130588957432, 2.4102282491298253],
     [0.2097290471943291, 0.3644962457018544, -0.827619732528738, 0.37175501605394956], 1499),
])
def test_runs_in_flows_replay_the_base_commit(S, name, x, q, nfev):
    """1500 t_c of swimmer A with the made-up couplings in a flow (with gravity in the
    channel): end position and orientation of the base commit 892f38d, and its number of
    right-hand-side calls (the integrator took the same steps). Measured: equal to 4e-15;
    the bound 1e-10 as in the verification replay."""
    kw = {"pipe": dict(flow=pipe_flow(2e-3, 20.0, direction=(0, 0, 1))),
          "shear": dict(flow=simple_shear(2e-3)),
          "channel_heavy": dict(flow=channel_flow(1e-3, 15.0), loads=HEAVY)}[name]
    g = MovingAxisField(AxisPath.fixed(), Ma=0.015, cos_psi=0.01)
    r = simulate_moving_axis(S, g, t_end=1500.0, q0=[0.1, -0.2, 0.3, 0.9], x0=[3.0, 1.0, 0.0],
                             n_out=4, **kw)
    assert np.abs(r.x[-1] - x).max() < 1e-10 and np.abs(r.q[-1] - q).max() < 1e-10
    assert r.nfev == nfev

