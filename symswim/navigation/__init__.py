"""Navigation with the field's axis as a control (issue 27): the moving-axis field, the full
lab-frame model under it, its protocol export, turning on a branch, and the planner (obstacles,
the reduced planning model, minimum-time plans verified on the full model, pure pursuit).

Path following (:mod:`.follow`) and the closed loop (:mod:`.feedback`) are items 6 and 5.
See ``docs/navigation.md`` for the derivations.
"""

from .export import to_protocol
from .field import AxisPath, MovingAxisField
from .floor import FloorMap, FloorModel, floor_model
from .follow import PathFollowing, follow_path, helix_curve, parse_curve, read_curve
from .model import MovingAxisModel, MovingAxisRun, lab_orientation, simulate_moving_axis
from .obstacles import Obstacles, read_obstacles
from .planner import NavigationPlan, plan_navigation
from .plot3d import plot_navigation
from .pursuit import pure_pursuit
from .reduced import ReducedModel, reduced_model
from .turning import (
                      TurningLimit,
                      TurningOrbit,
                      TurningProblem,
                      linear_turning,
                      rate_for_deflection,
                      simulate_turn,
                      turning_limit,
)

__all__ = ["AxisPath", "MovingAxisField", "MovingAxisModel", "MovingAxisRun",
           "lab_orientation", "simulate_moving_axis", "to_protocol", "TurningLimit",
           "TurningOrbit", "TurningProblem", "linear_turning", "rate_for_deflection",
           "simulate_turn", "turning_limit", "Obstacles", "read_obstacles", "NavigationPlan",
           "plan_navigation", "plot_navigation", "pure_pursuit", "ReducedModel",
           "reduced_model", "PathFollowing", "follow_path", "helix_curve", "parse_curve",
           "read_curve", "FloorMap", "FloorModel", "floor_model"]

# The closed loop, symswim.navigation.feedback, is not imported here: it imports
# symswim.transition and symswim.feedback (0.67 s and 0.95 s of start-up, measured for the CLI
# in symswim/commands/transition.py), which planning alone does not need.
