"""Shear over a no-slip floor (issue 29, "flow near a wall"; session 7): what the free-space
strain couplings are worth above a floor.

The ambient flow ``u = gamma (z - Z) e_x`` is an exact Stokes flow over the floor. symswim's
lab-frame model (``symswim.environment``) adds to the floor's mobility the body's *free-space*
response to it; ``symswim.fluid.flows.floor_shear_response`` computes the response near the
floor with the Rotne-Prager-Blake blob model, and the same blobs without the floor.

1. A sphere (radius 1): the held sphere's force and torque factors ``f* = F / (6 pi a h
   gamma)``, ``t* = T / (4 pi a^3 gamma)`` against Goldman, Cox & Brenner (Chem. Eng. Sci. 22,
   653, 1967, their table for ``h/a = cosh alpha``), the free sphere's ``U / (gamma h)`` and
   ``Omega / gamma`` at ``h/a = 1.5, 2, 5`` and at their heights, against the far-field
   reflection result ``1 - 5/16 (a/h)^3``; the free-space approximation's error (``U = gamma
   h``, ``Omega = gamma / 2``).
2. Swimmer A's helix lying on its side along the floor (its axis along the flow, and across
   it): the relative error of the free-space response against the height.

Writes results/flows/floor_shear.{json,md,png}. About two minutes on one core.

    python bench/bench_flows_floor.py [--spacing=0.35] [--helix-spacing=0.35]
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # small dense solves: one thread is faster

import numpy as np  # noqa: E402

from symswim.fluid.blobs import blob_body  # noqa: E402
from symswim.fluid.flows import floor_shear_response  # noqa: E402
from symswim.plotting.style import pyplot, save  # noqa: E402
from symswim.shapes import Helix, Sphere  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: Goldman, Cox & Brenner (1967), the held sphere in shear over the wall: h/a = cosh(alpha)
#: for alpha = 3, 2, 1.5, 1, 0.5 and their f*, t* (as listed, with the near-contact values, in
#: the public table-interpolation code that cites that paper; the contact limits 1.7005 and
#: 0.9440 are the paper's)
GCB = ((10.0677, 1.0587, 0.99981), (3.7622, 1.1671, 0.99711), (2.3524, 1.2780, 0.99010),
       (1.5431, 1.4391, 0.97419), (1.1276, 1.6160, 0.95374))
SPHERE_HEIGHTS = (1.5, 2.0, 5.0)
#: Swimmer A's helix (A.toml's [geometry])
A_HELIX = dict(helix_radius=0.7158, pitch=1.3789, arc_length=7.0566, section_radius=0.3343)
HELIX_HEIGHTS = (1.25, 1.5, 2.0, 3.0, 5.0, 8.0)


def _opts(argv):
    o = {"spacing": 0.35, "helix-spacing": 0.35, "out": str(ROOT / "results" / "flows")}
    for a in argv:
        k, _, v = a.lstrip("-").partition("=")
        o[k] = type(o[k])(v)
    return o


def sphere_rows(spacing):
    body = blob_body(Sphere(1.0), spacing=spacing)
    rows = []
    for h, fs, ts in GCB:
        r = floor_shear_response(body, height=h)
        rows.append({"h_over_a": h, "f_star": float(r.force[0] / (6 * math.pi * h)),
                     "f_star_gcb": fs, "t_star": float(r.torque[1] / (4 * math.pi)),
                     "t_star_gcb": ts, **_free(r, h)})
    for h in SPHERE_HEIGHTS:
        rows.append({"h_over_a": h, **_free(floor_shear_response(body, height=h), h)})
    return {"n_blobs": len(body.positions), "rows": sorted(rows, key=lambda d: d["h_over_a"])}


def _free(r, h):
    """The free sphere's velocities and what the free-space response makes of them."""
    return {"U_over_gamma_h": float(r.velocity[0] / h), "Omega_over_gamma": float(r.rotation[1]),
            "reflection": 1 - 5 / 16 / h**3,
            "free_U_over_gamma_h": float(r.velocity_free[0] / h),
            "free_Omega_over_gamma": float(r.rotation_free[1]),
            "error_translation": r.errors["translation"], "error_rotation": r.errors["rotation"]}


def helix_rows(spacing):
    """Swimmer A's helix on its side (tilt 90: the helix axis along wall x), the flow along
    the axis and across it."""
    body = blob_body(Helix(**A_HELIX), spacing=spacing)
    rows = []
    for name, direction in (("along the axis", (1.0, 0.0, 0.0)),
                            ("across the axis", (0.0, 1.0, 0.0))):
        for h in HELIX_HEIGHTS:
            r = floor_shear_response(body, height=h, tilt=90.0, direction=direction)
            row = {"flow": name, "height": h, "success": r.success, "message": r.message}
            if r.success:
                row.update(velocity=r.velocity.tolist(), rotation=r.rotation.tolist(),
                           velocity_free=r.velocity_free.tolist(),
                           rotation_free=r.rotation_free.tolist(),
                           error_translation=r.errors["translation"],
                           error_rotation=r.errors["rotation"],
                           carried_over_gamma_h=float(r.velocity @ r.direction / h))
            rows.append(row)
    return {"n_blobs": len(body.positions), "rows": rows}


def write_md(out, dest):
    s, hx = out["sphere"], out["helix"]
    lines = ["# Shear over a no-slip floor: the free-space couplings near the wall",
             "", "Made by `python bench/bench_flows_floor.py` (the RPB blob model of "
             "`symswim.fluid.flows.floor_shear_response`, unit shear rate, viscosity 1).", "",
             f"## A sphere ({s['n_blobs']} blobs)", "",
             "Held sphere: `f* = F / (6 pi a h gamma)`, `t* = T / (4 pi a^3 gamma)` against "
             "Goldman, Cox & Brenner (1967) at their heights; free sphere: `U / (gamma h)`, "
             "`Omega / gamma`, with the far-field reflection result `1 - 5/16 (a/h)^3` (times "
             "1/2 for the rotation); the free-space approximation gives `U / (gamma h) = 1` "
             "and `Omega / gamma = 1/2` (its relative errors in the last two columns).", "",
             "| h/a | f* | GCB | t* | GCB | U/(gamma h) | Omega/gamma | 1 - 5/16 (a/h)^3 "
             "| error U | error Omega |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in s["rows"]:
        f = (f"{r['f_star']:.4f} | {r['f_star_gcb']:.4f} | {r['t_star']:.4f} | "
             f"{r['t_star_gcb']:.4f}") if "f_star" in r else "| | |"
        lines.append(f"| {r['h_over_a']:g} | {f} | {r['U_over_gamma_h']:.4f} | "
                     f"{r['Omega_over_gamma']:.4f} | {r['reflection']:.4f} | "
                     f"{r['error_translation']:.2%} | {r['error_rotation']:.2%} |")
    lines += ["", f"## Swimmer A's helix on its side ({hx['n_blobs']} blobs)", "",
              "The helix axis along the floor (tilt 90), the reference point (its centroid) "
              "at the height shown; relative error of the free-space response against the "
              "blob model near the floor, and the free body's mean translation along the flow "
              "over `gamma h`.", "", "| flow | height (l) | error translation | "
              "error rotation | V . f / (gamma h) |", "|---|---|---|---|---|"]
    for r in hx["rows"]:
        if r["success"]:
            lines.append(f"| {r['flow']} | {r['height']:g} | {r['error_translation']:.2%} | "
                         f"{r['error_rotation']:.2%} | {r['carried_over_gamma_h']:.4f} |")
        else:
            lines.append(f"| {r['flow']} | {r['height']:g} | (touches: {r['message']}) | | |")
    (dest / "floor_shear.md").write_text("\n".join(lines) + "\n")


def plot(out, dest):
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    rows = out["sphere"]["rows"]
    h = np.array([r["h_over_a"] for r in rows])
    a.plot(h, [r["U_over_gamma_h"] for r in rows], "o-", label="$U/(\\gamma h)$, blobs")
    a.plot(h, [2 * r["Omega_over_gamma"] for r in rows], "s-", label="$2\\Omega/\\gamma$, blobs")
    hh = np.linspace(1.1, h.max(), 200)
    a.plot(hh, 1 - 5 / 16 / hh**3, "k:", label="$1 - (5/16)(a/h)^3$")
    a.axhline(1.0, color="0.5", lw=0.8)
    a.set_xlabel("$h/a$")
    a.set_title("sphere over the floor: free-space value 1", fontsize=10)
    a.legend(fontsize=8)
    for name, marker in (("along the axis", "o"), ("across the axis", "s")):
        rs = [r for r in out["helix"]["rows"] if r["flow"] == name and r["success"]]
        b.semilogy([r["height"] for r in rs], [r["error_translation"] for r in rs], marker + "-",
                   label=f"translation, flow {name}")
        b.semilogy([r["height"] for r in rs], [r["error_rotation"] for r in rs], marker + "--",
                   label=f"rotation, flow {name}")
    b.set_xlabel("height of the centroid above the floor ($l$)")
    b.set_ylabel("relative error of the free-space response")
    b.set_title("swimmer A's helix on its side", fontsize=10)
    b.legend(fontsize=8)
    fig.tight_layout()
    save(fig, dest / "floor_shear.png")


def main(argv):
    o = _opts(argv)
    t0 = time.perf_counter()
    out = {"sphere": sphere_rows(o["spacing"]), "helix": helix_rows(o["helix-spacing"])}
    out["seconds"] = time.perf_counter() - t0
    dest = Path(o["out"])
    (dest / "floor_shear.json").write_text(json.dumps(out, indent=1) + "\n")
    write_md(out, dest)
    plot(out, dest)
    print((dest / "floor_shear.md").read_text())


if __name__ == "__main__":
    main(sys.argv[1:])
