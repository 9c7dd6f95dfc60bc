"""
Swimming upstream in a pipe
===========================

A helical swimmer driven by a rotating field swims along the field's axis; in a pipe the
Poiseuille flow carries it back and its vorticity and strain act on it as a torque the field
must hold. :func:`symswim.fluid.channel.upstream_limit` follows the full lab-frame model
(:mod:`symswim.environment`) with the flow linearised about the swimmer and finds, at each
distance from the centreline, the largest mean flow against which the swimmer still makes
headway. For swimmer A at ``Ma = 0.026`` the flow's rotation is far too weak to tilt it, so the
limit is the advection estimate ``v / (2 (1 - r^2/a^2))``: near the wall the swimmer gets
through flows several times stronger than on the centreline. The strain couplings come from a
coarse mesh of the helix (:func:`symswim.hydro.resistance` with ``strain=True``).
"""

import matplotlib.pyplot as plt
import numpy as np

from symswim import hydro, load_swimmer, shapes
from symswim.fluid.channel import upstream_limit
from symswim.fluid.flows import pipe_flow, swimmer_size, with_strain

swimmer = load_swimmer("A")
helix = shapes.shape_from_geometry(dict(swimmer.metadata["geometry"]))
swimmer = with_strain(swimmer, hydro.resistance(helix, panels=300, strain=True).strain)
radius = 13.7                     # 50 um for the ABF of results/lab (l = 3.65 um)
edge = radius - swimmer_size(swimmer)
limit = upstream_limit(swimmer, pipe_flow(0.0, radius), Ma=0.0261, cos_psi=0.0,
                       positions=edge * np.array([0.0, 0.5, 0.8, 0.95]), periods=3,
                       stepout=False)
r = limit.radius_positions
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(r, limit.mean_flow_max * 1e4, "o-", label="lab-frame model")
rr = np.linspace(0.0, edge, 100)
ax.plot(rr, limit.swimming_speed / (2 * (1 - (rr / radius) ** 2)) * 1e4, "k:",
        label="advection estimate v / (2 (1 - r²/a²))")
ax.set_xlabel("distance from the centreline (units l; pipe radius 13.7)")
ax.set_ylabel("largest mean flow with headway (1e-4 l / t_c)")
ax.set_title("Upstream limit of swimmer A in a pipe")
ax.legend(fontsize=8)
fig.tight_layout()
print(f"speed {limit.swimming_speed:.4g}; limits {np.round(limit.mean_flow_max, 7).tolist()}")
