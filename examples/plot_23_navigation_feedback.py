"""
Closed-loop navigation: re-planning from a noisy camera
=======================================================

A plan made on the nominal model (:func:`symswim.navigation.plan_navigation`) does not land a
real swimmer: its mobility is known to a few percent, its magnetisation to a few degrees, and
the camera sees its position late and noisily. :func:`symswim.navigation.feedback.
navigation_feedback` closes the loop: at every camera frame a Kalman filter updates the
position estimate and the controller (:class:`~symswim.navigation.feedback.NavigationMPC`)
re-solves the planner's own optimal-control problem from it, warm-started; the true swimmers
are perturbed copies (3 % on ``M12`` and ``M22``, the magnetisation turned by 3 degrees)
simulated on the full lab-frame model. Here swimmer A goes three body lengths past a sphere,
seen three times per field period, one frame late, with position noise of half a body length;
three trials (``bench/bench_navigation_feedback.py`` runs thirty).
"""

import math

import symswim
from symswim.navigation import plan_navigation
from symswim.navigation.feedback import navigation_feedback
from symswim.navigation.obstacles import Box, Obstacles, Sphere
from symswim.navigation.plot3d import plot_closed_loop

A = symswim.load_swimmer("A")
obstacles = Obstacles(spheres=(Sphere((1.5, 0.0, 0.0), 0.6),), clearance=0.1,
                      box=Box((-2.0, -3.0, -3.0), (5.0, 3.0, 3.0)))
plan = plan_navigation(A, start=[0, 0, 0], target=[3, 0, 0], obstacles=obstacles, tol=0.5,
                       N=20, Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0.0, 0.0), verify=False)
sample = 2 * math.pi / plan.model.Ma / 3          # three frames per field period
study = navigation_feedback(plan, A, sample=sample, delay=sample, noise=0.5, trials=3,
                            rel=0.03, deg=3.0, seed=0)
print(study.message)
print(f"landed {study.success_rate:.0%}, mean time {study.T_mean:.0f} t_c "
      f"({study.T_mean / plan.T:.2f} x the plan), {study.solve_time_mean * 1e3:.0f} ms per "
      f"re-plan")
fig = plot_closed_loop((plan, study))
