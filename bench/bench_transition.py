"""Benchmark of ``symswim.transition``: minimum-time OCP for swimmer A at the paper's point
(Ma = 0.015, cos psi = 0.01, Ma in [0, 0.0333], cos psi in [-0.16, 0.16]) for N = 50, 100, 200
intervals (solve time, Ipopt iterations, T, verification), then the success rate of the N = 50
design on perturbed swimmers. Run: ``python bench/bench_transition.py [--quick]``."""

import sys
import time

import symswim
from symswim import transition as tr


def main(quick=False):
    sw = symswim.load_swimmer("A")
    kw = dict(Ma=0.015, cos_psi=0.01, Ma_bounds=(0, 0.0333), cos_psi_bounds=(-0.16, 0.16))
    first = None
    for to in ("faster", "slower"):
        for N in ((50,) if quick else (50, 100, 200)):
            t0 = time.perf_counter()
            r = tr.design_transition(sw, to=to, N=N, **kw)
            wall = time.perf_counter() - t0
            print(f"A to {to:7s} N = {N:4d}: T = {r.T:9.3f}  Ipopt {r.stats['iterations']:4d} it "
                  f"{r.stats['solve_time']:7.2f} s (wall incl. guess+verification {wall:6.1f} s)"
                  f"  verified = {r.verification.verified if r.verification else None}"
                  f"  [{r.stats['return_status']}]", flush=True)
            if first is None:
                first = r
    rb = tr.robustness(sw, first.control, Ma=0.015, cos_psi=0.01, to="faster",
                       n=10 if quick else 30, rel=0.03, angle_deg=3.0, seed=0)
    print(f"robustness (M12, M22 entries x (1 + 3% N(0,1)), m turned 3 deg): "
          f"{rb.successes}/{rb.n_bistable} bistable swimmers land (rate {rb.rate:.2f}, "
          f"95% CI {rb.ci[0]:.2f}-{rb.ci[1]:.2f})", flush=True)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
