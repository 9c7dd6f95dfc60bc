"""
Following a 3-D curve: half a turn of a helix
=============================================

``symswim navigate SWIMMER --follow=helix:R,PITCH,TURNS`` through the Python API: the reduced
model of the fast branch (:func:`symswim.navigation.reduced_model`) gives the driving, the
safe turning rate and the lag of the swimming direction behind the field's axis;
:func:`symswim.navigation.follow_path` chases a carrot a look-ahead distance ahead on the
curve, aiming the axis so that the reduced model's velocity (lag included) points at it, and
simulates the full lab-frame model under that field. Swimmer A follows half a turn of a helix
of radius 1 and pitch 3 (body lengths); the deviation is the distance of the simulated
reference point from the curve.
"""

import symswim
from symswim.navigation import follow_path, helix_curve, reduced_model
from symswim.navigation.plot3d import plot_following

A = symswim.load_swimmer("A")
model = reduced_model(A, Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0.0, 0.0))
curve = helix_curve(1.0, 3.0, 0.5)
run = follow_path(A, model, curve)
print(run.message)
print(f"T = {run.T:.0f} t_c, RMS deviation {run.rms_deviation:.3f} l, largest "
      f"{run.max_deviation:.3f} l (look-ahead {run.lookahead:.2f} l)")
fig = plot_following(run)
