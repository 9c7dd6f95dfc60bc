"""One closed-loop result (issue 26 item 5, session 7): ``transition --feedback``'s
FeedbackResult and ``navigate --feedback``'s NavigationFeedback share ClosedLoopStudy (the
fields, their JSON keys and the statistics), without renaming a key."""

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from symswim.feedback import ClosedLoopStudy, FeedbackResult, study_statistics
from symswim.navigation.feedback import NavigationFeedback

#: The keys of FeedbackResult.as_dict() and NavigationFeedback.as_dict() at 892f38d (the
#: transition command merged the former into the design's keys, the navigate command the
#: latter without its success and message).
KEYS_892F38D_TRANSITION = {"success_rate", "success_ci", "T_mean", "T_nominal",
                           "solve_time_mean", "solve_time_max", "trials", "sample", "noise",
                           "delay", "perturb", "langevin", "trial_results"}
KEYS_892F38D_NAVIGATE = {"success", "message", "success_rate", "success_ci", "T_mean",
                         "T_plan", "solve_time_mean", "solve_time_max", "trials", "sample",
                         "noise", "delay", "perturb", "langevin", "trial_results"}


def _trial(ok, T, times):
    return SimpleNamespace(success=ok, T=T, steps=len(times), solver_failures=0,
                           solve_times=np.asarray(times), as_dict=lambda: {"T": T})


TRIALS = (_trial(True, 10.0, [0.1, 0.3]), _trial(False, 50.0, [0.2]), _trial(True, 20.0, []))
COMMON = dict(success=True, message="m", trials=TRIALS, sample=20.0, noise=0.01, delay=0.0,
              perturb=(0.03, 3.0), **study_statistics(TRIALS))


def test_both_results_are_one_closed_loop_study():
    fb = FeedbackResult(**COMMON, T_nominal=12.0, n_drawn=3, robust_models=8)
    nav = NavigationFeedback(**COMMON, T_plan=11.0)
    shared = {f.name for f in dataclasses.fields(ClosedLoopStudy)}
    for r in (fb, nav):
        assert isinstance(r, ClosedLoopStudy)
        assert shared <= {f.name for f in dataclasses.fields(r)}
    # the old keys, unrenamed; the transition study adds robust_models
    assert set(fb.study_dict()) == KEYS_892F38D_TRANSITION | {"robust_models"}
    assert set(nav.as_dict()) == KEYS_892F38D_NAVIGATE
    assert set(fb.as_dict()) == set(fb.study_dict()) | {"success", "message"}
    for k in shared - {"ci", "trials", "perturb", "success", "message"}:
        assert fb.as_dict()[k] == nav.as_dict()[k], k


def test_study_statistics_by_hand():
    st = study_statistics(TRIALS)
    assert st["success_rate"] == pytest.approx(2 / 3)
    assert st["T_mean"] == 15.0                      # the landed ones: (10 + 20) / 2
    assert st["solve_time_mean"] == pytest.approx(0.2) and st["solve_time_max"] == 0.3
    lo, hi = st["ci"]                                # Wilson 95 %, 2 of 3: 0.208, 0.939
    assert lo == pytest.approx(0.2077, abs=1e-4) and hi == pytest.approx(0.9385, abs=1e-4)
    empty = study_statistics(())
    assert math.isnan(empty["success_rate"]) and math.isnan(empty["T_mean"])


def test_options_are_keyword_only():
    with pytest.raises(TypeError):
        NavigationFeedback(True, "m", 1.0, (0.2, 1.0), 1.0, 1.0, 0.1, 0.1, (), 1.0, 0.0, 0.0,
                           (0.0, 0.0))
