"""Benchmarks and validation of symswim.hydro: convergence, speed, the paper's swimmers, bead
clusters, and the design sweeps. Prints its numbers; figures go to results/hydro/.

    python bench/bench_hydro.py [convergence] [speed] [paper] [beads] [angle] [design]
                                [--workers=2] [--out=results/hydro]
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import symswim
from symswim import hydro
from symswim.bound import speed_bound
from symswim.shapes import Beads, Helix, Sphere

A_GEOM = dict(helix_radius=0.7158, pitch=1.3789, arc_length=7.0566, section_radius=0.3343)
B_GEOM = dict(helix_radius=0.1330, pitch=1.1076, arc_length=4.1628, section_radius=0.0936)
RB = 1 / (2 * math.sqrt(2))  # bead radius in units of l = 2 sqrt 2 R_b (paper, appendix A)
PERM = np.column_stack([[0, 0, 1], [1, 0, 0], [0, 1, 0]])  # Morozov axes: x'=z, y'=x, z'=y


def convergence():
    print("== convergence of single solves (no extrapolation) ==")
    print("sphere a = 1, error of D22_xx against 8 pi:")
    hs, es = [], []
    for h in (0.6, 0.42, 0.3, 0.21, 0.15):
        out = hydro.solve_surface(Sphere(1.0).surface(h), np.zeros(3))
        e = abs(out["D"][3, 3] / (8 * math.pi) - 1)
        e11 = abs(out["D"][0, 0] / (6 * math.pi) - 1)
        hs.append(out["h"])
        es.append(e)
        print(f"  K = {out['n_panels']:5d}  h = {out['h']:.4f}  err D22 = {e:.3e}  "
              f"err D11 = {e11:.3e}  {out['seconds']:.1f} s")
    p = np.polyfit(np.log(hs), np.log(es), 1)[0]
    print(f"  fitted order p = {p:.2f}")
    print("helix A, single solves against the finest Richardson result:")
    shape = Helix(**A_GEOM)
    ref = hydro.resistance(shape, panels=3600)
    print(f"  reference: panels {[lv['n_panels'] for lv in ref.levels]}, est. error "
          f"{ref.error_estimate:.2e}, {ref.stats['seconds']:.1f} s")
    hs, es = [], []
    for panels in (300, 600, 1200, 2400):
        s = shape.surface(math.sqrt(shape.area / panels))
        out = hydro.solve_surface(s, ref.centroid)
        D = out["D"]
        e = [hydro.relative_frobenius(D[:3, :3], ref.D11),
             hydro.relative_frobenius(D[:3, 3:], ref.D12),
             hydro.relative_frobenius(D[3:, 3:], ref.D22)]
        hs.append(out["h"])
        es.append(e)
        print(f"  K = {out['n_panels']:5d}  h = {out['h']:.4f}  rel. err D11 {e[0]:.2e} "
              f"D12 {e[1]:.2e} D22 {e[2]:.2e}  {out['seconds']:.1f} s")
    es = np.array(es)
    for k, name in enumerate(("D11", "D12", "D22")):
        print(f"  fitted order {name}: {np.polyfit(np.log(hs), np.log(es[:, k]), 1)[0]:.2f}")
    print("Richardson results at lower resolutions against that reference:")
    for panels in (400, 800, 1200, 1800):
        r = hydro.resistance(shape, panels=panels)
        true = {n: hydro.relative_frobenius(getattr(r, n), getattr(ref, n))
                for n in ("D11", "D12", "D22")}
        est = r.block_errors
        brack = all(true[n] <= est[n] + ref.block_errors[n] for n in true)
        print(f"  panels {[lv['n_panels'] for lv in r.levels]}: " + ", ".join(
            f"{n} true {true[n]:.1e} est {est[n]:.1e}" for n in true)
              + f"  bracketed: {brack}  {r.stats['seconds']:.1f} s")


def speed():
    print("== speed (wall clock on this machine; other jobs may share it) ==")
    for name, geom in (("A", A_GEOM), ("B", B_GEOM)):
        for panels in (800, 1200, 2000):
            t = time.perf_counter()
            r = hydro.resistance(Helix(**geom), panels=panels)
            print(f"  helix {name}: panels {[lv['n_panels'] for lv in r.levels]}  "
                  f"est. error {r.error_estimate:.1e}  {time.perf_counter() - t:.1f} s")


def _table(label, mine, paper):
    print(f"  {label}: relative Frobenius difference {hydro.relative_frobenius(mine, paper):.2e}")
    with np.printoptions(precision=4, suppress=True, linewidth=120):
        for row_m, row_p in zip(mine, paper):
            print("    " + "  ".join(f"{a:9.4f} ({b:9.4f})" for a, b in zip(row_m, row_p)))


def paper():
    print("== swimmers A and B from the geometry table (computed (paper)) ==")
    for name, geom in (("A", A_GEOM), ("B", B_GEOM)):
        r = hydro.resistance(Helix(**geom), panels=2400)
        sw = symswim.load_swimmer(name)
        print(f"swimmer {name}: est. error {r.error_estimate:.1e} "
              f"({', '.join(f'{k} {v:.1e}' for k, v in r.block_errors.items())}), "
              f"centroid {np.round(r.centroid, 5).tolist()}")
        for label, mine, theirs in zip(("D11", "D12", "D22"), (r.D11, r.D12, r.D22), sw.drag):
            _table(label, mine, theirs)
        # which reference point fits best? least squares over the shift r of D12
        def misfit(x, r=r, sw=sw):
            return np.linalg.norm(hydro.shift_drag(r.D11, r.D12, r.D22, x)[1] - sw.drag[1])
        best = r.centroid.copy()
        for step in (0.1, 0.01, 0.001, 1e-4):
            for _ in range(40):
                cand = [best + step * d for d in np.vstack([np.eye(3), -np.eye(3)])]
                vals = [misfit(c - r.centroid) for c in cand]
                if min(vals) < misfit(best - r.centroid):
                    best = cand[int(np.argmin(vals))]
        print(f"  best-fitting reference point of the paper's D12: {np.round(best, 4).tolist()} "
              f"(|offset from centroid| = {np.linalg.norm(best - r.centroid):.4f})")
        if name == "B":
            inv_listed = symswim.invariants(symswim.Swimmer.from_drag(
                r.D11, r.D12, r.D22, sw.magnetisation, symmetrise=True))
            print(f"  B with the recomputed drag, listed m: sigma1 = {inv_listed.sigma1:.4f}, "
                  f"sigma2 = {inv_listed.sigma2:.4f} (table 0.9244, 0.0497)")


def beads():
    print("== analytic and published checks ==")
    r = hydro.resistance(Sphere(1.0), panels=1200)
    ref = hydro.sphere_reference(1.0)
    print(f"  sphere: D11 {r.D11[0, 0] / (6 * math.pi) - 1:+.2e}, D22 "
          f"{r.D22[0, 0] / (8 * math.pi) - 1:+.2e} (rel.), est. {r.error_estimate:.1e}, "
          f"|D12| {np.abs(r.D12).max():.1e}; "
          f"Frobenius {hydro.relative_frobenius(r.D22, ref[2]):.1e}")
    from symswim.shapes import Spheroid

    for a in (2.0, 5.0):
        r = hydro.resistance(Spheroid(a, 1.0), panels=1200)
        ref = hydro.prolate_spheroid_reference(a, 1.0)
        d11 = np.diag(r.D11) / np.diag(ref[0]) - 1
        d22 = np.diag(r.D22) / np.diag(ref[2]) - 1
        fmt = {"float_kind": lambda v: f"{v:+.1e}"}
        print(f"  prolate spheroid {a}:1: D11 {np.array2string(d11, formatter=fmt)}, D22 "
              f"{np.array2string(d22, formatter=fmt)} (rel.), est. {r.error_estimate:.1e}")
    r = hydro.resistance(Beads([[-1, 0, 0], [1, 0, 0]], [1, 1]), panels=1600,
                         reference_point=[0, 0, 0])
    ref = hydro.touching_spheres_reference(1.0)
    print(f"  two touching spheres: F_par/(12 pi a) = {r.D11[0, 0] / (12 * math.pi):.5f} "
          f"(0.6451), F_perp = {r.D11[1, 1] / (12 * math.pi):.5f} (0.7244), T_axial/(16 pi a^3)"
          f" = {r.D22[0, 0] / (16 * math.pi):.5f} (0.9015), est. {r.error_estimate:.1e}")
    print("== three-bead clusters ==")
    for angle, name in ((90.0, "meshkati2014"), (122.7, "morozov2017-122.7")):
        r = hydro.resistance(Beads.three_bead(angle, RB), panels=1800, reference_point=[0, 0, 0])
        M11, M12, M22 = r.mobility()
        rc = hydro.centre_of_mobility(M12, M22)
        _, M12c, _ = hydro.shift_mobility(M11, M12, M22, rc)
        _, a12, a22 = hydro.rotate_blocks(None, M12c, M22, PERM)
        print(f"  {angle} deg (est. error {r.error_estimate:.1e}), about the vertex bead centre:")
        print(f"    diag M11 {np.round(np.diag(M11), 4)}, M12_yz {M12[1, 2]:.4f}, M12_zy "
              f"{M12[2, 1]:.4f}, diag M22 {np.round(np.diag(M22), 4)}")
        print(f"    centre of mobility at x = {rc[0]:.4f} (centroid {r.centroid[0]:.4f}); "
              "there, in "
              f"Morozov's axes: M12_13 = {a12[0, 2]:.5f}, diag M22 {np.round(np.diag(a22), 4)}")
        sw = symswim.load_swimmer(name)
        if name == "meshkati2014":
            ratios = {"M11": np.diag(M11) / np.diag(sw.M11),
                      "M12": np.array([M12[1, 2] / sw.M12[1, 2], M12[2, 1] / sw.M12[2, 1]]),
                      "M22": np.diag(M22) / np.diag(sw.M22)}
            for k, v in ratios.items():
                print(f"    computed / Meshkati {k}: {np.round(v, 3)}")
            # fit a length rescaling lambda: M11 ~ lam, M12 ~ lam^2, M22 ~ lam^3
            logs = np.concatenate([np.log(ratios["M11"]), np.log(ratios["M12"]) / 2,
                                   np.log(ratios["M22"]) / 3])
            lam = math.exp(float(np.mean(logs)))
            print(f"    best length rescaling: Meshkati's l would be {lam:.4f} x 2 sqrt2 R_b "
                  f"(spread of the per-entry estimates {np.ptp(np.exp(logs)):.3f})")
            msh = sw
            rr = hydro.centre_of_mobility(msh.M12, msh.M22)
            _, m12, m22 = hydro.shift_mobility(msh.M11, msh.M12, msh.M22, rr)
            _, b12, b22 = hydro.rotate_blocks(None, m12, m22, PERM)
            print(f"    paper's Meshkati data -> centre of mobility shift {np.round(rr, 4)}, "
                  f"M12_13 = {b12[0, 2]:.5f} (paper's '3B 90 alt': -0.0013), diag M22 "
                  f"{np.round(np.diag(b22), 4)} (0.1190 0.1360 0.2086)")
        else:
            print(f"    paper (Morozov): M12_13 = {sw.M12[0, 2]:.4f}, diag M22 "
                  f"{np.round(np.diag(sw.M22), 4)}")


def _angle_point(angle):
    r = hydro.resistance(Beads.three_bead(angle, 1.0), panels=900)
    M11, M12, M22 = r.mobility()
    return abs(speed_bound(M12, M22).f), r.error_estimate


def angle(workers=2, out=Path("results/hydro")):
    print("== vertex angle of three touching beads (R_b = 1) maximising f(n*) ==")
    import concurrent.futures as cf
    import multiprocessing as mp

    from symswim.plotting.shapes import plot_angle_sweep

    angles = np.arange(70.0, 181.0, 5.0)
    t = time.perf_counter()
    with cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as ex:
        res = list(ex.map(_angle_point, angles))
    f = np.array([x[0] for x in res])
    for a, (v, e) in zip(angles, res):
        print(f"  {a:6.1f} deg  f(n*) = {v:.6f}  (est. error {e:.1e})")
    k = int(np.argmax(f))
    if 0 < k < len(f) - 1:  # parabola through the three best points
        x, y = angles[k - 1:k + 2], f[k - 1:k + 2]
        c = np.polyfit(x, y, 2)
        print(f"  parabolic maximum at {-c[1] / (2 * c[0]):.1f} deg (Morozov et al.: 122.7)")
    print(f"  {time.perf_counter() - t:.1f} s with {workers} workers")
    plot_angle_sweep(angles, f, out / "three_bead_angle_sweep.png", mark=122.7)


def design(workers=2, out=Path("results/hydro")):
    print("== design sweep: helices with swimmer A's volume and section radius ==")
    from symswim.plotting.shapes import plot_design_sweep

    a = A_GEOM["section_radius"]
    vol = Helix(**A_GEOM).volume
    from symswim.progress import Progress

    with Progress(1.0, "design sweep", enabled=True) as bar:
        sw = hydro.design_sweep(volume=vol, section_radius=a, pitch=np.linspace(0.8, 4.0, 9),
                                helix_radius=np.linspace(0.2, 1.2, 9), panels=700,
                                workers=workers, progress=bar)
    print(f"  {sw.stats['points']} points in {sw.stats['seconds']:.1f} s ({workers} workers); "
          f"max est. error {np.nanmax(sw.error_estimate):.1e}")
    print(f"  best {sw.best}")
    ref = hydro.resistance(Helix(**A_GEOM), panels=1200)
    fA = abs(speed_bound(*ref.mobility()[1:]).f)
    print(f"  swimmer A's shape: f(n*) = {fA:.5f}")
    plot_design_sweep(sw, out / "design_sweep_helix.png",
                      reference=(A_GEOM["pitch"], A_GEOM["helix_radius"], "swimmer A"))


def main(argv):
    workers = 2
    out = Path("results/hydro")
    parts = []
    for a in argv:
        if a.startswith("--workers="):
            workers = int(a.split("=", 1)[1])
        elif a.startswith("--out="):
            out = Path(a.split("=", 1)[1])
        else:
            parts.append(a)
    parts = parts or ["convergence", "speed", "paper", "beads", "angle", "design"]
    out.mkdir(parents=True, exist_ok=True)
    for p in parts:
        t = time.perf_counter()
        if p in ("angle", "design"):
            globals()[p](workers=workers, out=out)
        else:
            globals()[p]()
        print(f"[{p}: {time.perf_counter() - t:.1f} s]\n", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
