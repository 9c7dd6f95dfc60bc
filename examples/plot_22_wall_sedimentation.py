"""
A heavy sphere sediments onto the floor
=======================================

A no-slip floor slows a body as it approaches (the mobility of the rigid-multiblob model,
tabulated over the gap and the direction of the wall's normal in body axes:
:func:`symswim.fluid.floor.floor_table`), and a soft steric layer
(:class:`symswim.fluid.floor.Repulsion`, the potential ``strength * integral exp(-z/range) dA``)
holds it at the gap where the repulsion balances its weight. The floor is the wall object of
:mod:`symswim.environment`; :func:`symswim.navigation.simulate_moving_axis` integrates it with
the loads of :mod:`symswim.loads`. Here a magnetic sphere held by a steady field, released two
radii above the floor, against free fall at its Stokes speed.
"""

import matplotlib.pyplot as plt
import numpy as np
from scipy.optimize import brentq

from symswim.fluid.floor import Floor, Repulsion, floor_table
from symswim.loads import Loads
from symswim.mobility import sphere_swimmer
from symswim.navigation import simulate_moving_axis
from symswim.navigation.field import AxisPath, MovingAxisField
from symswim.shapes import Sphere

sphere = sphere_swimmer(magnetisation=(0.0, 0.0, 1.0))
table = floor_table(Sphere(1.0), gap_range=(0.3, 4.0), n_gaps=5, n_theta=3, n_phi=6,
                    spacing=1.0)  # 98 blobs: coarse, enough for a picture
repulsion = Repulsion(strength=0.1, range=0.2)
floor = Floor(sphere, table, z=0.0, shape=Sphere(1.0), repulsion=repulsion)
loads = Loads(gamma=0.05, eps_b=-0.5)             # weight 0.05 (units m B / l): it sinks
field = MovingAxisField(AxisPath.fixed(), Ma=0.01, cos_psi=1.0)   # a steady field along z

run = simulate_moving_axis(sphere, field, t_end=3000.0, x0=[0, 0, 3.0], wall=floor,
                           loads=loads, n_out=301, rtol=1e-8, atol=1e-10)
gap = np.array([floor.gap(x, np.eye(3)) for x in run.x])
weight = -loads.force_coefficient
balance = brentq(lambda g: repulsion.forces(floor.heights([0, 0, 1.0 + g], np.eye(3)),
                                            floor.areas).sum() - weight, 1e-3, 2.0)
print(f"final gap {gap[-1]:.4f}, force balance {balance:.4f}")

fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(run.t, gap, label="with the floor's mobility and repulsion")
ax.plot(run.t, np.maximum(2.0 - weight / (6 * np.pi) * run.t, 0.0), "k--",
        label="free fall at the Stokes speed")
ax.axhline(balance, color="C3", ls=":", label="repulsion = weight")
ax.set_xlabel("time [t_c]")
ax.set_ylabel("gap above the floor [radii]")
ax.legend()
fig.tight_layout()
