"""Group navigation with the transients (issue 28 item 2): the OCP's moving-axis model against
the lab-frame simulation, the axis frame, and a short verified case of ``method="ocp"`` and
``"auto"``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symswim.errors import InputError
from symswim.group import load_group, navigate_group
from symswim.group.navigation3d import build_schedule, simulate_schedule, start_equilibria
from symswim.group.spatial import stable_drivings
from symswim.group.transients import frame_rhs, frame_rotation, moving_axis_rhs
from symswim.navigation import AxisPath
from symswim.navigation.field import default_frame


def _integrate(f, s0, u, t):
    from scipy.integrate import solve_ivp

    sol = solve_ivp(lambda _, x: np.asarray(f(x, u)).ravel(), (0.0, t), s0, method="DOP853",
                    rtol=1e-10, atol=1e-12)
    return sol.y[:, -1]


def test_moving_axis_rhs_is_the_lab_model():
    """A phase, a turn at 0.002 / t_c and another phase under one schedule: every swimmer of
    A_B_cluster (time ratios 1, 2.76 and 11.2, length ratio 1.68) integrated on the OCP's
    model (magnetic-frame orientation, axis-frame position) ends where the lab-frame model of
    symswim.navigation (simulate_moving_axis, in each swimmer's own units) puts it."""
    g = load_group("A_B_cluster")
    d = stable_drivings(g, margin=1e-4, n_Ma=15, n_cos_psi=15)
    Ma, cp = float(d.Ma[0]), float(d.cos_psi[0])
    Ma2, cp2 = float(d.Ma[1]), float(d.cos_psi[1])
    n0, n1 = np.array([0.3, -0.2, 0.9]), np.array([0.8, 0.5, 0.1])
    n0, n1 = n0 / np.linalg.norm(n0), n1 / np.linalg.norm(n1)
    s = build_schedule([300.0, 400.0], [n0, n1], [Ma, Ma2], [cp, cp2], [0.002, 0.002])
    x0 = np.array([[1.0, 2.0, -0.5]] * 3)
    runs = simulate_schedule(g, s, start=x0, n_out=2, rtol=1e-10, atol=1e-12)
    F0 = default_frame(n0)
    cr = np.cross(n0, n1)
    uF = F0.T @ (cr / np.linalg.norm(cr)) * s.W[1]
    U = [[0, 0, Ma, cp], [uF[0], uF[1], Ma, cp], [0, 0, Ma2, cp2]]
    for i, (m, eq) in enumerate(zip(g.members, start_equilibria(g, Ma, cp))):
        st, F = np.concatenate([eq.quaternion, F0.T @ x0[i], [0.0]]), F0
        for k, u in enumerate(U):
            h = s.t[k + 1] - s.t[k]
            st = _integrate(moving_axis_rhs(m), st, u, h)
            F = F @ frame_rotation(np.array([u[0], u[1], 0.0]) * h)
        assert np.allclose(F[:, 2], n1, atol=1e-12)
        assert np.linalg.norm(F @ st[4:7] - runs[i].x[-1]) < 1e-6
        assert st[7] == pytest.approx(Ma * s.t[2] + Ma2 * 400.0, rel=1e-9)


def test_frame_system_is_the_axis_path():
    """``Q(p) = F_rel^T`` integrated under a constant ``u_F`` is the twist-free frame of
    AxisPath (a great-circle turn at ``|u_F|``)."""
    from symswim.kinematics import quat_to_rot

    u = [0.003, -0.001, 0.02, 0.0]
    p = _integrate(frame_rhs(), np.array([0, 0, 0, 1.0, 0.0]), u, 200.0)
    F = quat_to_rot(p[:4]).T
    assert np.allclose(F, frame_rotation([0.6, -0.2, 0.0]), atol=1e-9)
    W = math.hypot(0.003, 0.001)
    path = AxisPath.turning(n0=[0, 0, 1.0], about=np.array([0.003, -0.001, 0]) / W, rate=W,
                            t_end=200.0)
    assert np.allclose(path.frame(200.0)[0], F, atol=1e-9)
    assert p[4] == pytest.approx(0.02 * 200.0)


def test_unknown_method_and_budget_refused():
    g = load_group("A_pair")
    with pytest.raises(InputError, match="--method must be one of"):
        navigate_group(g, [[1.0, 0, 0], [0, 1.0, 0]], method="fastest")
    with pytest.raises(InputError, match="--budget must be a positive"):
        navigate_group(g, [[1.0, 0, 0], [0, 1.0, 0]], budget=math.nan)


@pytest.fixture(scope="module")
def short_ocp():
    # a shorter relaxation and longer elements than the defaults keep the OCP small (48
    # elements); the full-model verification judges the result all the same
    return navigate_group(load_group("A_pair"), [[1.5, 0, 0], [0, 1.5, 0]], tol=0.2,
                          method="auto", ocp_options={"relax": 1000.0, "element": 80.0})


@pytest.mark.slow   # end-to-end, ~2 min: both methods on a 1.5 l pair; the OCP's model is pinned
def test_short_pair_auto(short_ocp):   # by test_moving_axis_rhs_is_the_lab_model
    """(1.5, 0, 0) and (0, 1.5, 0): both methods run, the one returned is verified by the
    full simulation and is the shorter verified one; the OCP's guess (the schedule's legs and
    turn integrated on the OCP's model, the steady legs as the closed-form jumps) reproduces
    the schedule's full-model end points."""
    res = short_ocp
    assert res.verified and res.method in ("ocp", "schedule")
    alt = res.alternative
    assert alt["method"] != res.method
    if alt["verified"]:
        assert res.T <= alt["T"]
    assert np.all(np.linalg.norm(res.x_final - res.targets, axis=1) <= res.tol)
    assert np.allclose(res.x_final, [r.x[-1] for r in res.runs])
    ocp = res.ocp
    assert ocp["guess_error"] < 1e-3
    first = ocp["solves"][0]
    assert np.max(np.abs(np.array(first["x_sim"]) - first["x_ocp"])) < res.tol
    d = res.as_dict()
    assert d["method"] == res.method and d["alternative"]["T"] == alt["T"]


# The case, (20, 0, 0) and (0, 20, 0) under the default ``auto`` (the OCP verified at
# T = 65441 against the schedule's 67072; about 4.5 minutes) runs in
# bench/bench_group_navigate_ocp.py (results/group/navigate_ocp_pair.json), not in the suite,
# which must stay under 10 minutes; the schedule's own 20 l case is test_navigate_pair_20_verified.
