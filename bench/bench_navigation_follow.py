"""Issue 27 item 6: path following on the full model.

Swimmer A (the ABF of results/lab without units) on its fast branch at its fastest stable
driving within Ma <= 0.026, cos psi = 0 (turning radius v_ax / W_safe = 0.356 l) follows (i) half
a turn of a helix of radius 1 l and pitch 3 l about x (curvature radius 1.23 l), with the
look-ahead 0.6, 1, 1.5 and 2.5 turning radii and the lag compensated or not; (ii) a 3-D polyline
with four corners of 90 degrees and more, with the default look-ahead. RMS and largest
distance of the simulated reference point to the curve.

Run: ``python bench/bench_navigation_follow.py`` (writes results/navigation/follow.json,
follow_helix.png, follow_polyline.png; a few minutes on this machine).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from symswim import load_swimmer
from symswim.navigation.follow import follow_path, helix_curve
from symswim.navigation.plot3d import plot_following
from symswim.navigation.reduced import reduced_model

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "navigation"
POLYLINE = [[0.0, 0, 0], [2.0, 0, 0], [2.0, 1.5, 0], [3.5, 1.5, 1.5], [5.0, 0, 1.5],
            [5.0, 0, 0]]


def main():
    A = load_swimmer("A")
    m = reduced_model(A, Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0.0, 0.0))
    rt = m.v_ax / m.W_safe
    out = {"turning_radius": rt, "v_ax": m.v_ax, "W_safe": m.W_safe,
           "helix_radius_of_the_reference_point": float(m.equilibrium.radius),
           "load_average": list(os.getloadavg()), "helix": [], "polyline": None}
    helix = helix_curve(1.0, 3.0, 0.5)
    best = None
    for factor in (0.6, 1.0, 1.5, 2.5):
        for comp in (True, False):
            t0 = time.perf_counter()
            r = follow_path(A, m, helix, lookahead=factor * rt, compensate=comp)
            row = dict(r.as_dict(), lookahead_turning_radii=factor, compensate=comp,
                       wall_seconds=time.perf_counter() - t0)
            out["helix"].append(row)
            print(f"helix L = {factor} r_t, compensate {comp}: {r.message}", flush=True)
            if factor == 1.0 and comp:
                best = r
    plot_following(best, OUT / "follow_helix.png")
    r = follow_path(A, m, POLYLINE)
    out["polyline"] = dict(r.as_dict(), points=POLYLINE)
    print(f"polyline: {r.message}", flush=True)
    plot_following(r, OUT / "follow_polyline.png")
    (OUT / "follow.json").write_text(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
