"""Benchmark of ``symswim.transition``: minimum-time OCP for swimmer A at the paper's point
(Ma = 0.015, cos psi = 0.01, Ma in [0, 0.0333], cos psi in [-0.16, 0.16]) for N = 50, 100, 200
intervals (solve time, Ipopt iterations, T, verification), then the success rate of the N = 50
design on perturbed swimmers (M12, M22 entries x (1 + 3% N(0, 1)), m turned by 3 degrees).

Run: ``python bench/bench_transition.py [--quick] [--both] [--robust] [--budget SECONDS]``

``--both`` also times the transition to the slower branch; ``--robust`` adds the
multi-scenario design (nominal + 3 scenarios, N = 30, bisection on a fixed T: about 1-2 min
per direction on 2 cores) and its success rate on the same fresh perturbed swimmers. The
sweep stops starting new solves once ``--budget`` (default 240 s) is spent, so the default
run takes a few minutes.
"""

import argparse
import time

import symswim
from symswim import transition as tr

POINT = dict(Ma=0.015, cos_psi=0.01)
KW = dict(**POINT, Ma_bounds=(0, 0.0333), cos_psi_bounds=(-0.16, 0.16))


def _line(to, N, r, wall):
    v = r.verification.verified if r.verification else None
    return (f"A to {to:7s} N = {N:4d}: T = {r.T:9.3f}  Ipopt {r.stats['iterations']:4d} it "
            f"{r.stats['solve_time']:7.2f} s (wall incl. guess+verification {wall:6.1f} s)  "
            f"verified = {v}  [{r.stats['return_status']}]")


def _rob(label, sw, control, to, n):
    t0 = time.perf_counter()
    rb = tr.robustness(sw, control, **POINT, to=to, n=n, rel=0.03, angle_deg=3.0, seed=0)
    print(f"robustness of the {label} design (to {to}): {rb.successes}/{rb.n_bistable} "
          f"bistable perturbed swimmers land (rate {rb.rate:.2f}, 95% CI "
          f"{rb.ci[0]:.2f}-{rb.ci[1]:.2f}; {time.perf_counter() - t0:.1f} s)", flush=True)
    return rb


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 50 only, 10 perturbed swimmers")
    ap.add_argument("--both", action="store_true", help="also the transition to the slower")
    ap.add_argument("--robust", action="store_true", help="also the multi-scenario design")
    ap.add_argument("--budget", type=float, default=240.0, help="seconds (default 240)")
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    sw = symswim.load_swimmer("A")
    first = {}
    for to in (("faster", "slower") if a.both else ("faster",)):
        for N in ((50,) if a.quick else (50, 100, 200)):
            if time.perf_counter() - t_start > a.budget:
                print(f"A to {to:7s} N = {N:4d}: skipped (budget of {a.budget:g} s spent)")
                continue
            t0 = time.perf_counter()
            r = tr.design_transition(sw, to=to, N=N, **KW)
            print(_line(to, N, r, time.perf_counter() - t0), flush=True)
            first.setdefault(to, r)
    n = 10 if a.quick else 30
    for to, r in first.items():
        _rob(f"nominal N = {r.stats['N']}", sw, r.control, to, n)
    if a.robust:
        sc = tr.perturbed_swimmers(sw, 3, rel=0.03, angle_deg=3.0, seed=123,
                                   bistable_at=(POINT["Ma"], POINT["cos_psi"]))
        for to in first:
            t0 = time.perf_counter()
            rr = tr.design_transition(sw, to=to, N=30, scenarios=sc, **KW)
            probes = ", ".join(f"{T:.0f}{'+' if ok else '-'}" for T, ok, _, _ in
                               rr.stats["probes"])
            print(f"robust design to {to} (nominal + {len(sc)} scenarios, N = 30, bisection "
                  f"on T): T = {rr.T:.3f} (nominal optimum {rr.stats['T_nominal']:.3f}, "
                  f"lower bracket {rr.stats['T_lower']:.3f}), success = {rr.success}, "
                  f"Ipopt {rr.stats['iterations']} it {rr.stats['solve_time']:.1f} s, wall "
                  f"{time.perf_counter() - t0:.1f} s; probes {probes}", flush=True)
            if rr.control is not None:
                _rob("robust", sw, rr.control, to, n)
    print(f"total {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    main()
