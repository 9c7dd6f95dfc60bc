"""Transitions between the two stable branches of a bistable swimmer: a direct-collocation
optimal control problem for ``Ma(t)``, ``cos psi(t)``, its independent verification, the
paper's hand-made handling paths (section 4.5) as baselines, and robustness to model errors.

Problem
-------
At ``(Ma0, cos psi0)`` the swimmer has two stable relative equilibria, the *source* (where it
is) and the *target* (where it should go). "faster" means the stable equilibrium with the
larger ``|v_ax|`` (the sign of ``v_ax`` only says which way along ``e_z`` the swimmer moves;
swimmers A and B have ``v_ax > 0`` on both branches). The control is piecewise constant on
``N`` intervals of equal length ``T/N``; after ``T`` it is held at ``(Ma0, cos psi0)`` and the
swimmer settles by itself, so a design only has to bring it *inside the target's basin*.

States and norm
---------------
The state is the quaternion ``q`` (4 components) with the paper's norm-restoring term
(eq. ode quat corrected, :func:`symswim.dynamics.quaternion_rhs`): ``|q| = 1`` is invariant
and attracting, so the collocation equations need no path constraint, and the Jacobian is not
singular (the reason the paper added the term). The radial mode (rate 1) is stiff compared
with the orientation rates (``<= Ma + sigma1``, ``~1e-2`` for swimmer A), which Radau
collocation (L-stable) absorbs without step restrictions.

Terminal condition: inside the basin, free of ``q / -q``
-------------------------------------------------------
Write ``Q = (I + [delta]x) Q*`` near the target ``Q*``; then ``d delta/dt = A delta`` with
``A = P [B*]x - Ma0 [e3*]x`` (checked against finite differences in the tests). The sign-free
error ``delta(q) = vee(skew(Q(q) Q*^T))`` (``= sin(angle) axis``, the same for ``q`` and
``-q``) and the Lyapunov function ``V = delta^T S delta`` with ``A^T S + S A = -I`` give a
region ``{V <= rho}`` that is invariant and converges to the target; ``rho`` is certified by
sampling ``dV/dt < 0`` of the *nonlinear* dynamics on nested ellipsoids
(:func:`basin_certificate`), and the angle is kept below 90 deg by ``(q . q*)^2 >= 1/2``.
The OCP includes a *settling phase* of fixed length ``settle`` at ``(Ma0, cos psi0)`` after
``T`` and puts the ellipsoid condition at its end: the state at ``T`` must flow into the
certified region within ``settle``. This is a margin against the separatrix (a state on the
basin boundary never arrives), and it lets ``T`` be much shorter than the time to reach the
ellipsoid itself, which the slow eigenvalues (``~2e-3`` for A) would make long.

Builder, homotopy, guess (docs/transitions.md)
----------------------------------------------
:class:`TransitionOCP` builds the NLP once on :class:`symswim.ocp.OCPBuilder` (a mapped SX
collocation element, coefficients from ``casadi.collocation_coeff``; MX graph or fully
expanded SX); start states, the duration scale,
the objective weights and the terminal level are parameters or bounds, so every homotopy stage,
bisection probe and MPC re-solve reuses it. The initial guess (:func:`dwell_guess`) is the
shortest dwell at a corner of the control box (default: ``Ma0`` with a ``cos psi`` bound, the
jump-and-dwell) that brings the swimmer into 80 % of the OCP's terminal level within the
settling phase (``GUESS_FRACTION``, 0.4 of the certified level), found by batched simulations;
the settling phase is lengthened (x1.5, up to x3.4) if no dwell lands within it or if that
shortens the dwell by half or more, and meshed along the guess's simulated motion
(:func:`settle_mesh`).
The NLP's second control is the angle ``psi`` (:func:`psi_rhs`: smooth up to ``|cos psi| =
1``, where the optimum often sits). :func:`run_homotopy` tries minimum time from the guess
with the monotone barrier update from a small initial barrier first, then the adaptive
update, then minimum variation at the guess's duration followed by minimum time, then the
earlier monotone homotopy (``homotopy="track"``: a proximal stage that tracks the guess
control first). The terminal level is half the certified one (``TERMINAL_FRACTION``).
``substeps`` collocation elements per control interval resolve fast tumbling without refining
the control.

Robust design
-------------
``scenarios=[...]`` (e.g. :func:`perturbed_swimmers` with ``bistable_at``) adds one copy of
the state, the collocation equations and the terminal condition per scenario, all driven by
the same control; :func:`robustness` measures the success rate on fresh perturbed swimmers.
The free-``T`` problem over several scenarios stalls (Ipopt's iteration limit), so by default
a robust minimum-time design is found by bisection on a *fixed* ``T``
(:func:`design_robust_transition`): minimum-variation solves, each warm-started from the last
converged one, between the nominal optimum and a jump-and-dwell that lands for every
scenario; the returned design is the shortest Ipopt-converged one verified on every
scenario. A probe that fails may be a convergence failure rather than infeasibility, so the
``T`` found is an upper bound of the robust optimum.

Automatic retries
-----------------
:func:`design_transition_auto` (the CLI's default) retries a failed design with the tracking
homotopy, ``combined`` (then ``jump``) guesses at 1.3, 1.0, 1.6 times their shortest landing
duration and ``substeps`` from the fastest rate (:func:`auto_substeps`). Swimmer B's and the
cluster's transitions with the CLI's defaults no longer need them (first attempt).

Verification
------------
The designed piecewise-constant control, followed by a hold at ``(Ma0, cos psi0)``, is
integrated by :func:`symswim.dynamics.integrate` (Dormand–Prince, not the collocation
equations) and the end state classified against ``solve(...).stable``; the transition counts
as designed only if it settles on the target.

Baselines (paper section 4.5, figure of handling paths)
------------------------------------------------------
``fold``: ``cos psi`` ramps linearly to a bound (past the fold that kills the source branch)
and back; ``low-Ma``: straight to ``(Ma_lo, cos psi_side)`` and straight back; ``combined``:
``Ma`` down, ``cos psi`` to a side, ``Ma`` up, ``cos psi`` back (four equal legs); ``jump``:
``cos psi`` jumps to a bound, dwells, jumps back. Each is tried with both bounds/sides; its
shortest landing duration is found by a scan and bisection with simulation.

Parts
-----
:mod:`~symswim.transition.endpoints` (endpoints, stability matrix, basin certificate),
:mod:`~symswim.transition.baselines` (verification, handling paths),
:mod:`~symswim.transition.ocp` (the OCP on :mod:`symswim.ocp`, guesses),
:mod:`~symswim.transition.problem` (problem set-up, dwell guess, settling mesh),
:mod:`~symswim.transition.design` (homotopy, design drivers, robust design),
:mod:`~symswim.transition.robustness` and :mod:`~symswim.transition.figure` (figure data);
every public name is importable from :mod:`symswim.transition`.
"""


from .baselines import (
    BASELINES,
    BaselineResult,
    ControlBox,
    Verification,
    baseline_control,
    baseline_min_duration,
    baselines,
    control_box,
    hold_time,
    verify,
    with_hold,
)
from .design import (
    DesignCheck,
    HomotopyRun,
    TransitionResult,
    auto_substeps,
    design_robust_transition,
    design_transition,
    design_transition_auto,
    run_homotopy,
    verify_design,
)
from .endpoints import Bounds as Bounds  # importable, not in __all__ (a type alias)
from .endpoints import (
    Certificate,
    Endpoints,
    basin_certificate,
    certified_level,
    endpoints,
    equilibrium_matrix,
    in_certified_region,
)
from .endpoints import stability_matrix as stability_matrix  # equilibrium_matrix, old name
from .figure import (
    Backdrop,
    PathHistory,
    TransitionFigure,
    handling_paths,
    regime_backdrop,
    transition_figure,
)
from .ocp import (
    GuessPath,
    OCPLayout,
    OCPSolution,
    PathMotion,
    TransitionOCP,
    guess_path,
    path_motion,
    psi_rhs,
)
from .problem import (
    DwellGuess,
    TransitionProblem,
    corners,
    dwell_guess,
    settle_mesh,
    transition_problem,
)
from .robustness import (
    ErrorBall,
    RobustnessResult,
    VaxHistory,
    error_ball,
    perturbed_swimmers,
    robustness,
    v_ax_history,
)

__all__ = [
    "Endpoints", "endpoints", "Certificate", "basin_certificate", "equilibrium_matrix",
    "TransitionResult", "design_transition", "design_robust_transition", "design_transition_auto",
    "auto_substeps", "Verification", "verify", "baseline_control", "BaselineResult",
    "baseline_min_duration", "baselines", "BASELINES", "in_certified_region",
    "certified_level",
    "perturbed_swimmers", "ErrorBall", "error_ball", "RobustnessResult", "robustness",
    "v_ax_history", "OCPLayout",
    "OCPSolution", "TransitionOCP", "TransitionProblem", "transition_problem", "run_homotopy",
    "verify_design", "DwellGuess", "dwell_guess", "psi_rhs", "settle_mesh", "guess_path",
    "path_motion", "PathHistory", "TransitionFigure", "regime_backdrop", "transition_figure",
    "handling_paths", "with_hold", "hold_time", "control_box", "corners", "HomotopyRun",
    "DesignCheck", "VaxHistory", "GuessPath", "PathMotion", "ControlBox", "Backdrop",
]
