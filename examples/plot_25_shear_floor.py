"""
Shear over the floor: what the free-space couplings miss
========================================================

Simple shear over a no-slip floor, ``u = gamma (z - Z) e_x``, is an exact Stokes flow
(:func:`symswim.fluid.flows.floor_shear`; ``simulate --flow=shear:RATE --wall=Z``). Above a
floor symswim's lab-frame model adds the body's *free-space* response to it (the flow at the
reference point, half the vorticity, the shape's strain couplings) to the floor's mobility.
:func:`symswim.fluid.flows.floor_shear_response` measures that approximation with the
Rotne-Prager-Blake blob model: the same blobs with and without the floor. For a sphere the
held body's force and torque are Goldman, Cox & Brenner's (1967) ``f*`` and ``t*``; the free
sphere lags the flow at its centre and turns slower than half the vorticity, by 9 % at
``h/a = 1.5`` and 0.6 % at ``h/a = 3.8`` (``results/flows/floor_shear.md`` also has swimmer
A's helix).
"""

import math

import matplotlib.pyplot as plt
import numpy as np

from symswim.fluid.blobs import blob_body
from symswim.fluid.flows import floor_shear_response
from symswim.shapes import Sphere

#: Goldman, Cox & Brenner (1967): h/a = cosh(alpha) and the held sphere's f*, t*
GCB = ((1.1276, 1.6160, 0.95374), (1.5431, 1.4391, 0.97419), (2.3524, 1.2780, 0.99010),
       (3.7622, 1.1671, 0.99711))

sphere = blob_body(Sphere(1.0), spacing=0.5)          # 394 blobs: coarse, quick
heights = [h for h, _, _ in GCB]
rs = [floor_shear_response(sphere, height=h) for h in heights]
for (h, fs, ts), r in zip(GCB, rs):
    print(f"h/a = {h:.4f}: f* {r.force[0] / (6 * math.pi * h):.4f} (GCB {fs}), "
          f"t* {r.torque[1] / (4 * math.pi):.4f} (GCB {ts}); free sphere U/(gamma h) "
          f"{r.velocity[0] / h:.4f}, Omega/gamma {r.rotation[1]:.4f}")

fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
a.plot(heights, [r.force[0] / (6 * math.pi * h) for h, r in zip(heights, rs)], "o-",
       label="$f^*$, blobs")
a.plot(heights, [fs for _, fs, _ in GCB], "kx", label="$f^*$, Goldman, Cox & Brenner")
a.plot(heights, [r.torque[1] / (4 * math.pi) for r in rs], "s-", label="$t^*$, blobs")
a.plot(heights, [ts for _, _, ts in GCB], "k+", label="$t^*$, Goldman, Cox & Brenner")
a.set_xlabel("$h/a$")
a.set_title("sphere held in the shear", fontsize=10)
a.legend(fontsize=8)
b.plot(heights, [r.velocity[0] / h for h, r in zip(heights, rs)], "o-",
       label="$U / (\\gamma h)$ near the floor")
b.plot(heights, [2 * r.rotation[1] for r in rs], "s-", label="$2 \\Omega / \\gamma$ near the floor")
b.axhline(1.0, color="k", ls="--", lw=0.8, label="free-space response")
hh = np.linspace(1.1, 3.8, 100)
b.plot(hh, 1 - 5 / 16 / hh**3, ":", color="0.4", label="$1 - (5/16)(a/h)^3$")
b.set_xlabel("$h/a$")
b.set_title("free sphere: what the free-space couplings give", fontsize=10)
b.legend(fontsize=8)
fig.tight_layout()
