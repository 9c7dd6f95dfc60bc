"""Benchmark of ``symswim.group``: solve time of the steering OCP for 2 swimmers (the two copies
of A) and 3 swimmers (A, B and the three-bead cluster with physical data), with the baselines'
durations, Ipopt iterations and the independent verification.

Cases: the collocation (``steer``) on the A pair to +-2 (N = 6, the old reproduce call that
regressed) and on the three swimmers to (+1, -2, 0); the phase formulation (``steer_phases``)
on the A pair to +-2 and to +-20 body lengths (the issue's target) and on the three swimmers.
``--noise N`` also applies each control to N noisy copies at a few Langevin numbers.

Run: ``python bench/bench_group.py [--only NAME ...] [--noise N]``. Timings are wall-clock; say
under which load they were taken (``os.getloadavg`` is printed).
"""

import argparse
import math
import os
import time

from symswim.group import load_group, noisy_robustness, steer
from symswim.group_phase import steer_phases

CASES = {
    "pair2_collocation": ("A_pair", [2.0, -2.0], 0.5, "collocation", {"N": 6}),
    "pair2_phases": ("A_pair", [2.0, -2.0], 0.5, "phases", {}),
    "pair20_phases": ("A_pair", [20.0, -20.0], 0.5, "phases", {}),
    "three_collocation": ("A_B_cluster", [1.0, -2.0, 0.0], 0.3, "collocation",
                          {"N": 4, "max_iter": 150}),
    "three_phases": ("A_B_cluster", [1.0, -2.0, 0.0], 0.3, "phases", {}),
}


def _run(key, noise):
    name, X, tol, method, kw = CASES[key]
    g = load_group(name)
    t0 = time.perf_counter()
    fn = steer_phases if method == "phases" else steer
    r = fn(g, X, tol=tol, baselines=("stepout", "selective"), **kw)
    wall = time.perf_counter() - t0
    bases = ", ".join(f"{k} {b.T:.5g}{'' if b.success else ' (fails)'}"
                      for k, b in r.baselines.items())
    print(f"{key}: {name} ({len(g)} swimmers) targets {X}, {method}: T = {r.T:.5g}; "
          f"baselines {bases}; verified = {r.verified}; x_final = "
          f"{[round(float(x), 3) for x in r.x_final]}; Ipopt {r.iterations} it, solve "
          f"{r.solve_time:.1f} s, build {r.build_time:.1f} s, {r.n_elements} elements per "
          f"swimmer; wall incl. baselines and verification {wall:.1f} s  [{r.message}]",
          flush=True)
    if noise:
        t1 = time.perf_counter()
        rb = noisy_robustness(g, r, [math.inf, 6.8e4, 1e4, 1e3], trials=noise)
        print(f"  thermal noise (xi = inf, 6.8e4, 1e4, 1e3; {noise} trials): success "
              f"{rb.success_rate.tolist()}; {time.perf_counter() - t1:.1f} s", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", choices=sorted(CASES), default=sorted(CASES),
                    help="cases to run (default all)")
    ap.add_argument("--noise", type=int, default=0, help="noisy trials per Langevin number")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()}, {os.cpu_count()} cores", flush=True)
    for key in args.only:
        _run(key, args.noise)


if __name__ == "__main__":
    main()
