"""
Two swimmers, one field, two 3-D targets
========================================

Two copies of swimmer A with different magnetisations (``A_pair``) start at the origin; one
must reach ``(20, 0, 0)``, the other ``(0, 20, 0)`` body lengths, with one uniform field whose
axis, rate and cone angle are the only controls. On a stable driving each swimmer moves along
the axis at its own speed, so a phase ``(n_k, Ma_k, psi_k, T_k)`` moves swimmer ``i`` by
``v_i(k) T_k n_k``: two drivings with different speed ratios reach any pair of targets, and
:func:`symswim.group.allocation_3d` finds the shortest phases over every stable driving (a
convex problem, solved through its dual). The paths below are the analytic ones (transients
and turns ignored); ``symswim group navigate`` adds the turns, simulates both swimmers on the
full model and refines the durations, then (``--method auto``, the default) solves the
minimum-time optimal-control problem with the transients from that schedule and keeps the
shorter verified plan (on this case 65441 t_c against the schedule's 67072 and the
allocation's 66498; ``docs/group.md``).
"""

import matplotlib.pyplot as plt
import numpy as np

from symswim.group import allocation_3d, load_group

g = load_group("A_pair")
X = np.array([[20.0, 0.0, 0.0], [0.0, 20.0, 0.0]])
al = allocation_3d(g, X)
print(al.message)
for k in range(len(al.durations)):
    print(f"phase {k + 1}: Ma = {al.Ma[k]:.4f}, cos psi = {al.cos_psi[k]:.3f}, "
          f"T = {al.durations[k]:.0f} t_c, axis {np.round(al.axes[k], 3)}, "
          f"speeds {np.round(al.V[:, k] * 1e4, 2)} e-4")

fig = plt.figure(figsize=(6, 5))
ax = fig.add_subplot(projection="3d")
for i, lab in enumerate(g.labels):
    steps = al.V[i][:, None] * al.phase_vectors          # displacement of each phase
    path = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    line, = ax.plot(*path.T, marker="o", label=lab)
    ax.scatter(*X[i], marker="*", s=120, color=line.get_color())
ax.set_xlabel("x / l")
ax.set_ylabel("y / l")
ax.set_zlabel("z / l")
ax.set_title(f"analytic allocation: T = {al.T:.4g} t_c", fontsize=9)
ax.legend()
plt.show()
