"""Issue 27 item 5, "Must show": navigation in closed loop.

The ABF-sized swimmer of results/lab (``results/lab/abf.toml``: swimmer A, l = 3.65 um) at
its fastest stable driving within Ma <= 0.026, cos psi = 0 (the rig's 100 Hz), from the origin
to a target 3 body lengths away behind a sphere of radius 0.6 l (clearance 0.1 l, a box),
tolerance 0.5 l. The controller re-plans every third of a field period (a 300 frames/s camera at
the 100 Hz field), sees each position one frame late with Gaussian noise of half a body length
per component, and drives 30 perturbed swimmers (3 % on M12 and M22, magnetisation turned by 3
degrees; then 10 % and 10 degrees; then 3 %, 3 degrees under the thermal noise of the
physical swimmer at 8.49 mT and 20 C, xi = |m| B / (k_B T), on a fifth of the trials: the Heun
steps are four times slower), each simulated on the full model. The filter assumes a relative
error of the reduced model's step of REL + DEG (in radians): the uncertainty the operator knows.

Run: ``python bench/bench_navigation_feedback.py [TRIALS]`` (default 30; writes
results/navigation/feedback.json and feedback.png; about 10 minutes on this machine).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

from symswim import load_swimmer
from symswim.navigation.feedback import navigation_feedback
from symswim.navigation.obstacles import Box, Obstacles, Sphere
from symswim.navigation.planner import plan_navigation
from symswim.navigation.plot3d import plot_closed_loop
from symswim.noise import K_B, ROOM_TEMPERATURE

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "navigation"
OBSTACLES = Obstacles(spheres=(Sphere((1.5, 0.0, 0.0), 0.6),), clearance=0.1,
                      box=Box((-2.0, -3.0, -3.0), (5.0, 3.0, 3.0)))
FIELD_T = 0.008493260467177554      # results/lab/summary.json "fastest"


def main(trials: int = 30):
    sw = load_swimmer(ROOT / "results" / "lab" / "abf.toml")
    plan = plan_navigation(sw, start=[0, 0, 0], target=[3, 0, 0], obstacles=OBSTACLES,
                           tol=0.5, N=20, Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0, 0))
    assert plan.success, plan.message
    Tp = 2 * math.pi / plan.model.Ma
    sample = Tp / 3
    xi = sw.physical.moment * FIELD_T / (K_B * ROOM_TEMPERATURE)
    cases = {"3%, 3 deg": dict(rel=0.03, deg=3.0), "10%, 10 deg": dict(rel=0.10, deg=10.0),
             "3%, 3 deg, thermal": dict(rel=0.03, deg=3.0, langevin=xi)}
    out = {"plan": {k: plan.as_dict()[k] for k in ("T", "T_lower", "verified", "message")},
           "sample": sample, "delay": sample, "noise": 0.5, "tol": 0.5, "xi": xi,
           "t_c_s": sw.physical.scaling(FIELD_T).time, "load_average": list(os.getloadavg()),
           "cases": {}}
    studies = {}
    for name, kw in cases.items():
        t0 = time.perf_counter()
        n = trials if "langevin" not in kw else max(2, trials // 5)   # 4x slower (Heun)
        # the filter assumes the model error the operator knows: REL + DEG (in radians)
        err = kw["rel"] + math.radians(kw["deg"])
        r = navigation_feedback(plan, sw, sample=sample, delay=sample, noise=0.5,
                                trials=n, seed=0, model_error=err, **kw)
        studies[name] = r
        d = r.as_dict()
        d["wall_seconds"] = time.perf_counter() - t0
        out["cases"][name] = d
        print(f"{name}: {r.message} ({d['wall_seconds']:.0f} s)", flush=True)
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / "feedback.json").write_text(json.dumps(out, indent=1, default=float))
    plot_closed_loop((plan, studies["3%, 3 deg"]), OUT / "feedback.png")
    plot_closed_loop((plan, studies["10%, 10 deg"]), OUT / "feedback_10.png")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 30)
