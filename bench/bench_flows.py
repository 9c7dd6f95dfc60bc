"""Validation of the strain couplings (issue 29 item 1): a sphere, spheroids against Jeffery's
period and Bretherton's constant, capped rods (constant from the couplings against the period of
the simulated orbit), and the chiral drift of swimmer A's helix and of its mirror image in
simple shear. Writes results/flows/table.md and table.json.

    python bench/bench_flows.py [--panels=800] [--out=results/flows]

``upstream``: the upstream limit of the ABF-sized swimmer of results/lab in a 50 um-radius pipe
(issue 29, item 3): the largest mean flow it swims against at the fastest stable driving of a
rig of 100 Hz and a field limit of 4, 8 or 12 mT, against its distance from the centreline,
with the flow-induced step-out and a check on the full model. Writes
results/flows/upstream.{md,json,png} and abf_strain.toml (the ABF of results/lab with the
[strain] table of its helix, about 1230 panels). About ten minutes on one core.

    python bench/bench_flows.py upstream [--panels=1200] [--periods=8] [--quick]

``chamber``: swimmer A in a fluid turning about the field's axis (a rotating chamber): the
settled axial speed of the lab-frame simulation (started at rest orientation, the identity)
against the stable equilibria of ``symswim.solve`` at the shifted Mason number ``Ma - RATE``
(``cos psi -> -cos psi`` about ``-z`` when ``RATE > Ma``). Writes results/flows/chamber.{md,png}.

    python bench/bench_flows.py chamber
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from symswim import load_swimmer
from symswim.fluid.channel import flow_response, upstream_limit
from symswim.fluid.flows import pipe_flow, swimmer_size, with_strain
from symswim.fluid.jeffery import (
    AxialSpheroid,
    bretherton_constant,
    bretherton_from_couplings,
    jeffery_period,
)
from symswim.fluid.linear import flow_orbit, simple_shear
from symswim.hydro import resistance
from symswim.lab import fastest_driving
from symswim.plotting.style import pyplot, save
from symswim.shapes import Helix, Sphere, shape_from_geometry

A_GEOM = dict(helix_radius=0.7158, pitch=1.3789, arc_length=7.0566, section_radius=0.3343)


def _solve(shape, panels):
    t0 = time.perf_counter()
    res = resistance(shape, panels=panels, strain=True)
    return res, time.perf_counter() - t0


def sphere_row(panels):
    res, sec = _solve(Sphere(1.0), panels)
    q = res.strain.response(simple_shear(1.0).E)
    return {"body": "sphere", "panels": res.levels[-1]["n_panels"], "seconds": sec,
            "rotation_minus_half_vorticity": float(np.abs(q[3:]).max()),
            "translation_minus_flow": float(np.abs(q[:3]).max()),
            "max_strain_response": float(np.abs(res.strain.matrix).max()),
            "error_estimate": res.strain.error_estimate}


def spheroid_row(r, panels):
    res, sec = _solve(AxialSpheroid(r), panels)
    orbit = flow_orbit(res.strain, simple_shear(1.0))
    fit = bretherton_from_couplings(res.strain)
    T = jeffery_period(r, 1.0)
    return {"body": f"spheroid r = {r:g}", "panels": res.levels[-1]["n_panels"], "seconds": sec,
            "period": orbit.period, "jeffery_period": T, "period_error": orbit.period / T - 1,
            "bretherton": fit["bretherton"], "bretherton_exact": bretherton_constant(r),
            "bretherton_period": orbit.bretherton_period, "residual": fit["residual"],
            "error_estimate": res.strain.error_estimate}


def rod_row(length, panels):
    """A capped rod (helix of vanishing radius): total length ``length + 1``, radius 0.5."""
    rod = Helix(helix_radius=0.002, pitch=1000.0, arc_length=length, section_radius=0.5)
    res, sec = _solve(rod, panels)
    orbit = flow_orbit(res.strain, simple_shear(1.0))
    return {"body": f"capped rod, aspect {length + 1:g}", "panels": res.levels[-1]["n_panels"],
            "seconds": sec, "period": orbit.period, "bretherton": orbit.bretherton,
            "bretherton_period": orbit.bretherton_period, "residual": orbit.residual,
            "error_estimate": res.strain.error_estimate}


def _tilted(axis_to, angle):
    """Body z along lab ``axis_to`` (x or y), then turned by ``angle`` about lab x."""
    base = {"x": np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]),
            "y": np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])}[axis_to]
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]]) @ base


#: The reflection z -> -z: it maps the helix onto its mirror (pitch reversed) in the body and
#: the shear ``u = y e_x`` onto itself in the lab, so the mirror started at ``M Q M`` follows
#: the mirror image of the orbit started at ``Q``, and its drift is ``M`` times the drift
_MIRROR = np.diag([1.0, 1.0, -1.0])


def helix_rows(panels):
    rows = []
    for hand, sign in (("right-handed (swimmer A)", 1), ("left-handed (mirror)", -1)):
        res, sec = _solve(Helix(**{**A_GEOM, "pitch": sign * A_GEOM["pitch"]}), panels)
        for label, init in (("axis along flow", _tilted("x", 0.0)),
                            ("axis along gradient", _tilted("y", 0.0)),
                            ("axis along flow, tilted 30 deg", _tilted("x", math.radians(30)))):
            if sign < 0:
                init = _MIRROR @ init @ _MIRROR
            orbit = flow_orbit(res.strain, simple_shear(1.0), initial=init, turns=6)
            rows.append({"body": f"A helix, {hand}", "start": label,
                         "panels": res.levels[-1]["n_panels"], "seconds": sec,
                         "period": orbit.period, "bretherton": orbit.bretherton,
                         "bretherton_period": orbit.bretherton_period,
                         "residual": orbit.residual, "drift": orbit.drift.tolist(),
                         "error_estimate": res.strain.error_estimate})
    return rows


def _markdown(rows, keys):
    head = "| " + " | ".join(keys) + " |\n|" + "---|" * len(keys) + "\n"
    def fmt(v):
        return (f"{v:.5g}" if isinstance(v, float) else
               "[" + ", ".join(f"{x:.3g}" for x in v) + "]" if isinstance(v, list) else str(v))
    return head + "".join("| " + " | ".join(fmt(r.get(k, "")) for k in keys) + " |\n"
                          for r in rows)


def main(argv):
    opts = dict(a.lstrip("-").split("=", 1) for a in argv if "=" in a)
    panels = int(opts.get("panels", 800))
    out = Path(opts.get("out", "results/flows"))
    out.mkdir(parents=True, exist_ok=True)
    sphere = [sphere_row(panels)]
    spheroids = [spheroid_row(r, panels) for r in (2.0, 5.0, 0.5, 0.2)]
    rods = [rod_row(L, panels) for L in (4.0, 8.0)]
    helices = helix_rows(int(opts.get("helix_panels", 1200)))
    data = {"sphere": sphere, "spheroids": spheroids, "rods": rods, "helices": helices,
            "shear": "u = y e_x (rate 1; flow x, gradient y, vorticity -z)"}
    (out / "table.json").write_text(json.dumps(data, indent=2) + "\n")
    text = ("# Strain couplings against closed forms (bench/bench_flows.py)\n\n"
            "Unit shear `u = y e_x`; lengths in the body's unit (spheroid: semi-axis 1 across; "
            "helix: swimmer A's l).\n\n## Sphere\n\n"
            + _markdown(sphere, ["body", "panels", "rotation_minus_half_vorticity",
                                 "translation_minus_flow", "max_strain_response",
                                 "error_estimate", "seconds"])
            + "\n## Spheroids (Jeffery 1922, Bretherton 1962)\n\n"
            + _markdown(spheroids, ["body", "panels", "period", "jeffery_period",
                                    "period_error", "bretherton", "bretherton_exact",
                                    "bretherton_period", "residual", "error_estimate"])
            + "\n## Capped rods: the constant from the couplings against the simulated orbit\n\n"
            + _markdown(rods, ["body", "panels", "period", "bretherton", "bretherton_period",
                               "residual", "error_estimate"])
            + "\n## Swimmer A's helix and its mirror image: drift relative to the flow "
              "(per unit shear rate, lab axes; z is the vorticity axis)\n\n"
            + _markdown(helices, ["body", "start", "panels", "period", "bretherton",
                                  "bretherton_period", "residual", "drift",
                                  "error_estimate"]))
    (out / "table.md").write_text(text)
    print(text)


RADIUS = 50e-6      # [m]
FREQUENCY_MAX = 100.0
FIELDS_MAX = (4e-3, 8e-3, 12e-3)
FRACTIONS = (0.0, 0.2, 0.4, 0.6, 0.7, 0.8, 0.9, 0.97)


def abf_with_strain(panels, out):
    sw = load_swimmer("results/lab/abf.toml")
    res = resistance(shape_from_geometry(dict(sw.metadata["geometry"])), panels=panels,
                     strain=True)
    sw = with_strain(sw, res.strain)
    sw.save(out / "abf_strain.toml")
    return sw, res


def one_field(sw, field_max, periods, fractions):
    opt = fastest_driving(sw, field_max=field_max, frequency_max=FREQUENCY_MAX)
    sc = sw.physical.scaling(opt.field_T)
    a = RADIUS / sc.length
    edge = a - swimmer_size(sw)
    t0 = time.perf_counter()
    lim = upstream_limit(sw, pipe_flow(0.0, a), Ma=opt.Ma, cos_psi=opt.cos_psi,
                         positions=edge * np.array(fractions), periods=periods)
    return {"field_max_T": field_max, "field_T": opt.field_T, "frequency_Hz": opt.frequency_Hz,
            "Ma": opt.Ma, "cos_psi": opt.cos_psi, "radius_l": a, "seconds":
            time.perf_counter() - t0, "speed_m_per_s": lim.swimming_speed * sc.velocity,
            "radius_positions_m": (lim.radius_positions * sc.length).tolist(),
            "mean_flow_max_m_per_s": (lim.mean_flow_max * sc.velocity).tolist(),
            "advection_estimate_m_per_s": (lim.swimming_speed * sc.velocity / (
                2 * (1 - (lim.radius_positions / a) ** 2))).tolist(),
            "stepout_flow_m_per_s": [v * sc.velocity if np.isfinite(v) else None
                                     for v in lim.stepout_flow],
            "radial_velocity_m_per_s": (lim.radial_velocity * sc.velocity).tolist(),
            "success": lim.success, "message": lim.message, **{"limit": lim.as_dict()}}


def verification(sw, row, periods):
    """The full (not frozen) lab-frame model half-way along the positions, at 0.95 and 1.05 times
    the limit: the swimmer must make headway at the first and be carried back at the second."""
    sc = sw.physical.scaling(row["field_T"])
    k = len(row["radius_positions_m"]) // 2
    r = row["radius_positions_m"][k] / sc.length
    mean = row["mean_flow_max_m_per_s"][k] / sc.velocity
    out = []
    for factor in (0.95, 1.05):
        f = pipe_flow(factor * mean, row["radius_l"], direction=(0.0, 0.0, -1.0))
        res = flow_response(sw, f, Ma=row["Ma"], cos_psi=row["cos_psi"], x0=(r, 0.0, 0.0),
                            periods=periods)
        out.append({"factor": factor, "distance_m": r * sc.length,
                    "headway_m_per_s": float(res.mean_velocity[2]) * sc.velocity,
                    "distance_end_m": res.distance_end * sc.length,
                    "synchronous": res.synchronous})
    return out


def figure(rows, path):
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for row in rows:
        r = np.array(row["radius_positions_m"]) * 1e6
        lab = (f"{row['field_T'] * 1e3:.2f} mT, {row['frequency_Hz']:.0f} Hz "
               f"(limit {row['field_max_T'] * 1e3:.0f} mT)")
        ax.plot(r, np.array(row["mean_flow_max_m_per_s"]) * 1e6, "o-", label=lab)
        ax.plot(r, np.array(row["advection_estimate_m_per_s"]) * 1e6, "k:", lw=0.8)
        so = np.array([np.nan if v is None else v for v in row["stepout_flow_m_per_s"]])
        ax2.plot(r, so * 1e3, "s-", label=lab)
    ax.set_xlabel("distance from the centreline [µm] (pipe radius 50 µm)")
    ax.set_ylabel("largest mean flow with headway [µm/s]")
    ax.set_title("Upstream limit (dotted: speed / (2 (1 - r²/a²)))", fontsize=9)
    ax.legend(fontsize=7)
    ax2.set_xlabel("distance from the centreline [µm]")
    ax2.set_ylabel("mean flow of the flow-induced step-out [mm/s]")
    ax2.set_yscale("log")
    ax2.set_title("Step-out by the flow's vorticity", fontsize=9)
    fig.tight_layout()
    save(fig, path)
    return fig


def markdown(rows, checks, hydro):
    lines = ["# Upstream limit of the ABF in a 50 µm-radius pipe (bench/bench_flows.py "
             "upstream)", "",
             "Swimmer: results/lab/abf.toml (swimmer A sized as an ABF, l = "
             "3.654 µm) with the strain couplings of its helix (BEM, "
             f"{hydro['panels']} panels, estimated error {hydro['error']:.1e}): "
             "results/flows/abf_strain.toml. Driving: the fastest stable driving "
             "(symswim.lab.fastest_driving) of a rig of 100 Hz and the field limit shown. "
             "The pipe's flow is turned against the swimmer; `mean_flow_max` is the largest mean "
             "flow (half the centreline speed) against which its averaged lab velocity still "
             "points upstream; `stepout` the smallest mean flow at which the magnetisation no "
             "longer turns with the field (frozen at that distance).", ""]
    for row in rows:
        lines += [f"## Field limit {row['field_max_T'] * 1e3:.0f} mT: {row['field_T'] * 1e3:.3f}"
                  f" mT at {row['frequency_Hz']:.1f} Hz (Ma = {row['Ma']:.5f}, cos psi = "
                  f"{row['cos_psi']:.3g}), speed {row['speed_m_per_s'] * 1e6:.2f} µm/s", "",
                  "| distance [µm] | mean_flow_max [µm/s] | advection estimate [µm/s] | "
                  "step-out [mm/s] | radial drift [nm/s] |", "|---|---|---|---|---|"]
        for r, m, e, s, v in zip(row["radius_positions_m"], row["mean_flow_max_m_per_s"],
                                 row["advection_estimate_m_per_s"],
                                 row["stepout_flow_m_per_s"], row["radial_velocity_m_per_s"]):
            so = "none (no vorticity)" if s is None else f"{s * 1e3:.3g}"
            lines.append(f"| {r * 1e6:.2f} | {m * 1e6:.3f} | {e * 1e6:.3f} | {so} | "
                         f"{v * 1e9:.3g} |")
        lines.append("")
    lines += ["## Check on the full model", "",
              "| distance [µm] | mean flow / limit | lab velocity along the pipe (upstream > 0) "
              "[µm/s] | distance at the end [µm] | synchronous |", "|---|---|---|---|---|"]
    for c in checks:
        lines.append(f"| {c['distance_m'] * 1e6:.2f} | {c['factor']} | "
                     f"{c['headway_m_per_s'] * 1e6:.4f} | {c['distance_end_m'] * 1e6:.4f} | "
                     f"{c['synchronous']} |")
    return "\n".join(lines) + "\n"


def upstream_main(argv):
    opts = dict(a.lstrip("-").split("=", 1) for a in argv if "=" in a)
    out = Path(opts.get("out", "results/flows"))
    out.mkdir(parents=True, exist_ok=True)
    periods = int(opts.get("periods", 8))
    sw, res = abf_with_strain(int(opts.get("panels", 1200)), out)
    hydro = {"panels": res.levels[-1]["n_panels"], "error": res.strain.error_estimate}
    quick = "quick" in opts
    rows = [one_field(sw, B, periods, FRACTIONS[::4] if quick else FRACTIONS)
            for B in (FIELDS_MAX[1:2] if quick else FIELDS_MAX)]
    checks = verification(sw, rows[-1 if quick else 1], periods)
    (out / "upstream.json").write_text(json.dumps({"hydro": hydro, "rows": rows,
                                                   "checks": checks}, indent=1) + "\n")
    (out / "upstream.md").write_text(markdown(rows, checks, hydro))
    figure(rows, out / "upstream.png")
    print((out / "upstream.md").read_text())


def chamber_main(argv):
    from symswim import solve
    from symswim.fluid.channel import rotating_chamber
    from symswim.fluid.flows import parse_flow
    from symswim.navigation.field import AxisPath, MovingAxisField
    from symswim.navigation.model import simulate_moving_axis

    opts = dict(a.lstrip("-").split("=", 1) for a in argv if "=" in a)
    out = Path(opts.get("out", "results/flows"))
    sw, Ma, cp = load_swimmer("A"), 0.02, 0.01
    rates = np.linspace(-0.01, 0.035, 10)
    rows = []
    for rate in rates:
        s = rotating_chamber(Ma, cp, rate)
        stable = [s.axis_sign * e.v_ax for e in solve(sw, Ma=s.Ma, cos_psi=s.cos_psi).stable]
        field = MovingAxisField(AxisPath.fixed(), Ma=Ma, cos_psi=cp)
        run = simulate_moving_axis(sw, field, t_end=8000.0, n_out=801, rtol=1e-9, atol=1e-11,
                                   flow=parse_flow(f"rotation:{rate}") if rate >= 0 else
                                   _reverse_rotation(rate))
        # the free model at the shifted driving from the same start, in the fluid's frame
        # (turned by pi about x when the field turns backwards there: R' = F R, v_z = -v_z')
        start = [0.0, 0.0, 0.0, 1.0] if s.axis_sign > 0 else [1.0, 0.0, 0.0, 0.0]
        free = simulate_moving_axis(sw, MovingAxisField(AxisPath.fixed(), Ma=s.Ma,
                                                        cos_psi=s.cos_psi), q0=start,
                                    t_end=8000.0, n_out=801, rtol=1e-9, atol=1e-11)
        i = np.searchsorted(run.t, 6000.0)
        vz = float((run.x[-1, 2] - run.x[i, 2]) / (run.t[-1] - run.t[i]))
        vf = s.axis_sign * float((free.x[-1, 2] - free.x[i, 2]) / (free.t[-1] - free.t[i]))
        near = min(stable, key=lambda v: abs(v - vz)) if stable else float("nan")
        rows.append({"rate": float(rate), "Ma_shifted": s.Ma, "cos_psi_shifted": s.cos_psi,
                     "stable_v_ax": stable, "simulated_v_z": vz, "free_model_v_z": vf,
                     "chamber_minus_free": abs(vz - vf) / max(abs(vf), 1e-300),
                     "nearest_equilibrium": near,
                     "relative_difference": abs(vz - near) / max(abs(near), 1e-300)})
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for r in rows:
        ax.plot([r["rate"]] * len(r["stable_v_ax"]), np.array(r["stable_v_ax"]) * 1e4, "k_",
                ms=14)
    ax.plot(rates, [r["simulated_v_z"] * 1e4 for r in rows], "o", color="C1",
            label="chamber: lab-frame simulation, t = 6000-8000")
    ax.plot(rates, [r["free_model_v_z"] * 1e4 for r in rows], "x", color="C0", ms=9,
            label="free model at the shifted driving, same start")
    ax.plot([], [], "k_", ms=14, label="stable equilibria at the shifted driving")
    ax.axvline(Ma, color="0.6", ls=":", lw=1)
    ax.set_xlabel("chamber rotation rate RATE (field at Ma = 0.02, cos psi = 0.01)")
    ax.set_ylabel("axial velocity v_z (1e-4 l / t_c)")
    ax.set_title("Rotating chamber: the chart at Ma - RATE against simulation", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, out / "chamber.png")
    keys = ["rate", "Ma_shifted", "cos_psi_shifted", "simulated_v_z", "free_model_v_z",
            "chamber_minus_free", "nearest_equilibrium", "relative_difference"]
    text = ("# Rotating chamber: swimmer A, Ma = 0.02, cos psi = 0.01 (bench/bench_flows.py "
            "chamber)\n\nLab velocity along z (mean over t = 6000 to 8000, start at the "
            "identity) in the chamber, against the free model at the shifted driving from the "
            "same start in the fluid's frame (`free_model_v_z`, times axis_sign) and the "
            "nearest stable equilibrium's v_ax of symswim.solve there. Where the start has not "
            "settled on an equilibrium by t = 6000 (slow relaxation at small shifted Ma, or no "
            "stable equilibrium: RATE = Ma) the two simulations still agree.\n\n"
            + _markdown(rows, keys))
    (out / "chamber.md").write_text(text)
    print(text)


def _reverse_rotation(rate):
    """A rigid rotation at a negative ``rate`` about z (``rotation:`` takes rates >= 0)."""
    from symswim.fluid.flows import LinearFlow

    return LinearFlow(U=np.zeros(3), Omega=np.array([0.0, 0.0, rate]), E=np.zeros((3, 3)),
                      spec=f"rotation about z at {rate:g}")


if __name__ == "__main__":
    if sys.argv[1:2] == ["upstream"]:
        upstream_main(sys.argv[2:])
    elif sys.argv[1:2] == ["chamber"]:
        chamber_main(sys.argv[2:])
    else:
        main(sys.argv[1:])
