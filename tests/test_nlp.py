"""The one set of Ipopt presets and the one success rule of :mod:`symswim.nlp` (issue 26
item 1).

The reference option sets below are the literal dictionaries of the code before issue 26
(commit ce5a838): ``optimise.IPOPT_OPTIONS``, ``identify._IPOPT``, ``transition._IPOPT_BASE``
with ``_IPOPT_WARM`` and ``group._ipopt_options``; each preset must give exactly the same
Ipopt settings, so that no solve changes when a module switches to it.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from symswim import InputError
from symswim.nlp import PRESETS, QUIET, SOLVED_STATUSES, ipopt_options, ipopt_status


def _ipopt_part(opts):
    """The ``ipopt.*`` entries without their prefix."""
    return {k[6:]: v for k, v in opts.items() if k.startswith("ipopt.")}


def test_driving_preset_is_optimise_ipopt_options():
    # optimise.py at ce5a838: ipopt_options(tol=1e-10, max_iter=300, constr_viol_tol 1e-10,
    # acceptable_tol 1e-8)
    old = dict(QUIET, **{"ipopt.tol": 1e-10, "ipopt.max_iter": 300,
                         "ipopt.constr_viol_tol": 1e-10, "ipopt.acceptable_tol": 1e-8})
    assert ipopt_options("driving") == old
    # group.py's selective driving: dict(IPOPT_OPTIONS) with max_iter 200
    assert ipopt_options("driving", max_iter=200) == dict(old, **{"ipopt.max_iter": 200})


def test_identify_preset():
    assert ipopt_options("identify") == ipopt_options(tol=1e-10, max_iter=300)


def test_transition_presets_are_the_old_nested_dicts():
    base = {"print_level": 0, "sb": "yes", "tol": 1e-8, "acceptable_tol": 1e-6,
            "bound_push": 1e-6, "bound_frac": 1e-6, "acceptable_iter": 5}
    warm = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
            "warm_start_bound_frac": 1e-9, "warm_start_slack_bound_push": 1e-9,
            "warm_start_slack_bound_frac": 1e-9, "warm_start_mult_bound_push": 1e-9,
            "mu_init": 1e-5}
    cold = ipopt_options("transition", max_iter=3000)
    assert _ipopt_part(cold) == dict(base, max_iter=3000)
    assert cold["print_time"] is False and cold["error_on_fail"] is False
    assert _ipopt_part(ipopt_options("transition", "warm", max_iter=3000)) == dict(
        base, max_iter=3000, **warm)


@pytest.mark.parametrize("verbose", [False, True])
def test_steer_preset_is_group_ipopt_options(verbose):
    old = {"print_time": verbose, "ipopt.print_level": 5 if verbose else 0,
           "ipopt.sb": "yes", "ipopt.max_iter": 400, "ipopt.tol": 1e-7,
           "ipopt.acceptable_iter": 0, "ipopt.mumps_mem_percent": 4000,
           "ipopt.mu_init": 1e-3, "ipopt.bound_push": 1e-6, "ipopt.bound_frac": 1e-6}
    new = ipopt_options("steer", max_iter=400, verbose=verbose)
    assert new.pop("show_eval_warnings") is verbose  # printing only
    assert new == old


def test_options_override_presets_and_nothing_shared_is_modified():
    before = {k: dict(v) for k, v in PRESETS.items()}
    opts = ipopt_options("transition", "warm", **{"ipopt.mu_init": 0.1})
    opts["ipopt.tol"] = 1.0
    assert opts["ipopt.mu_init"] == 0.1
    assert PRESETS == before and QUIET["print_time"] is False
    with pytest.raises(InputError, match="unknown Ipopt preset 'fast'"):
        ipopt_options("fast")


def _solve(f, g=None, lbg=None, ubg=None, **opts):
    x = ca.SX.sym("x")
    nlp = {"x": x, "f": f(x)} if g is None else {"x": x, "f": f(x), "g": g(x)}
    s = ca.nlpsol("t", "ipopt", nlp, ipopt_options(**opts))
    args = {"x0": 1.0} if g is None else {"x0": 1.0, "lbg": lbg, "ubg": ubg}
    sol = s(**args)
    return s.stats(), np.asarray(sol["x"]).ravel()


def test_success_rule_agrees_with_casadi_on_real_solves():
    # solved, solved to the acceptable level, infeasible, iteration limit: the rule's verdict
    # is CasADi's own ``success`` flag in each case
    cases = [_solve(lambda x: (x - 3) ** 2),
             _solve(lambda x: (x - 3) ** 4, tol=1e-30, **{"ipopt.acceptable_iter": 1,
                                                           "ipopt.acceptable_tol": 1e3}),
             _solve(lambda x: x ** 2, lambda x: x ** 2, -2.0, -1.0),
             _solve(lambda x: (x - 3) ** 4, max_iter=1)]
    statuses = [st["return_status"] for st, _ in cases]
    assert statuses == ["Solve_Succeeded", "Solved_To_Acceptable_Level",
                        "Infeasible_Problem_Detected", "Maximum_Iterations_Exceeded"]
    for st, x in cases:
        assert ipopt_status(st, x=x).success is bool(st["success"])
    assert set(statuses[:2]) <= set(SOLVED_STATUSES)


def test_iteration_limit_counts_only_when_feasible():
    st = {"return_status": "Maximum_Iterations_Exceeded", "iter_count": 300}
    assert not ipopt_status(st).success
    assert not ipopt_status(st, violation=1e-7).success
    assert ipopt_status(st, violation=1e-9).success
    assert ipopt_status(st, violation=1e-7, violation_tol=1e-6).success
    # other failures are never rescued by feasibility
    assert not ipopt_status({"return_status": "Restoration_Failed"}, violation=0.0).success


def test_non_finite_iterate_fails():
    st = ipopt_status({"return_status": "Solve_Succeeded", "iter_count": 3}, x=[0.0, np.inf])
    assert not st.success and "not finite" in st.message
    assert st.as_dict() == {"success": False, "status": "Solve_Succeeded", "iterations": 3,
                            "message": st.message}


def test_optimise_ipopt_options_is_the_driving_preset():
    from symswim import optimise

    assert optimise.IPOPT_OPTIONS == ipopt_options("driving")
