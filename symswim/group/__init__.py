"""Several swimmers, one field: joint maps, selective driving and steering to separate targets.

The group is *dilute*: the swimmers are far apart compared with their size, so there is no
hydrodynamic (or magnetic) interaction between them; each one obeys its own reduced dynamics
(:mod:`symswim.dynamics`) under the common uniform field.

Scalings (derivation in ``docs/group.md``)
------------------------------------------
Swimmer ``i`` has its own time scale ``t_c,i = eta l_i^3 / (|m_i| B)`` and length ``l_i``, so
one field rotating at ``f`` gives it the Mason number ``Ma_i = 2 pi f t_c,i``. The group is
described in the units of its *first* swimmer (the reference): ``Ma = Ma_0`` is the control,
time is in ``t_c,0`` and positions in ``l_0``. With ``r_i = Ma_i / Ma_0 = t_c,i / t_c,0`` and
``lambda_i = l_i / l_0`` (both from the swimmers' ``[physical]`` tables through
:meth:`symswim.swimmer.Physical.mason`; both 1 when no swimmer has physical data: the
swimmers then share one scaling),

* ``dq_i/dt = f_i(q_i, r_i Ma, cos psi) / r_i``  (``f_i`` the quaternion ODE of swimmer ``i``),
* ``dz_i/dt = (lambda_i / r_i) e3 . M12_i (m_i x B)`` (body components, swimmer ``i``'s units),

where ``z_i`` is the axial (``e_z``, the field's rotation axis) position in units ``l_0``;
the axial velocity does not depend on the field's phase. At a relative equilibrium the rate is
``(lambda_i / r_i) v_ax,i`` (tested against :mod:`symswim.equilibria` and against the lab
velocity of :mod:`symswim.dynamics`). Speeds in maps and results are given in both the
swimmer's own units (``v_ax``) and the group's (``v_ref = lambda_i v_ax / r_i``).

Capabilities
------------
:func:`load_group`
    A TOML file with ``[[swimmer]]`` entries (``file``, optional ``magnetisation``, ``label``).
:func:`joint_map`
    Over ``(Ma, cos psi)``: each swimmer's regime (counts), stable axial speeds and, where it
    has no stable equilibrium, the mean axial drift of the tumbling swimmer (batched
    simulation, time average over the second half of a long run).
:func:`selective_driving`
    Ipopt over the common driving and each swimmer's chart point: prescribed signs of the
    speeds with the smallest margin maximised, or one swimmer as fast as possible with the
    others below a speed; every swimmer stable with a margin (shifted Routh–Hurwitz).
:func:`time_allocation`
    The baseline of Amoudruz & Koumoutsakos (arXiv 2101.10628): constant drivings, one per
    swimmer, durations from the matrix of speeds; with step-out drivings as they do, or with
    symswim's selective drivings. Transients are included by simulation and corrected.
:func:`steer`
    Minimum-time steering of every swimmer to its own axial target with one shared
    piecewise-constant control: direct Radau collocation over the whole group, initialised
    from the best baseline, verified by independent simulation
    (:func:`symswim.dynamics.integrate`). For long targets (tens of body lengths) the phase
    formulation of :mod:`symswim.group.phases` (collocated transients, steady legs on stable
    equilibria).
:func:`steer_with`
    Either formulation by name, or ``method="auto"`` (the CLI's default): the collocation
    for short horizons, the phases for long ones (:func:`choose_method`).
:func:`allocation_3d`, :func:`navigate_group`
    Independent 3-D targets: reachability and the analytic time allocation over the stable
    drivings (:mod:`~symswim.group.spatial`); the schedule of phases and turns, verified and
    refined on the full lab-frame model (:mod:`~symswim.group.navigation3d`).
:func:`steering_robustness`
    The returned control applied to perturbed swimmers (3 % on ``M12``, ``M22``, the
    magnetisation turned by 3 deg, as in the transition issue).
:func:`noisy_robustness`
    The returned control under thermal noise (Langevin dynamics of :mod:`symswim.noise`,
    each swimmer at its own Langevin number).

Layout of the package (one idea a module; every public name is importable from ``symswim.group``)
----------------------------------------------------------------------------------------------------
:mod:`~symswim.group.members`
    The group file, its members and their scalings.
:mod:`~symswim.group.maps`
    Joint maps over ``(Ma, cos psi)``.
:mod:`~symswim.group.selective`
    Selective driving (an NLP over the common driving and every swimmer's chart point).
:mod:`~symswim.group.simulation`
    The group under one piecewise-constant control (the independent verification).
:mod:`~symswim.group.baselines`
    Time allocation and the step-out drivings.
:mod:`~symswim.group.steering`
    What both steering formulations share: problem, result, element, verification.
:mod:`~symswim.group.collocation`
    :func:`steer`, every instant collocated.
:mod:`~symswim.group.pulse`, :mod:`~symswim.group.phases`
    The branch pulse and pulsed baseline; :func:`steer_phases`, the phase formulation
    (also importable from :mod:`symswim.group_phase`).
:mod:`~symswim.group.spatial`, :mod:`~symswim.group.navigation3d`
    3-D targets: the analytic allocation; the schedule, its verification and refinement.
:mod:`~symswim.group.auto`
    The choice of formulation (``method="auto"``).
:mod:`~symswim.group.robustness`
    Perturbed groups and thermal noise.
:mod:`~symswim.group.feedback`
    The navigated group in closed loop: :class:`GroupMPC` re-plans the remaining phases from
    the observed positions, with the swimmers' speeds estimated online.
"""

from .auto import COLLOCATION_ELEMENTS, MethodChoice, choose_method, fastest_speeds, steer_with
from .baselines import Baseline, Control, stepout_mason, time_allocation
from .collocation import steer
from .feedback import (
    GroupFeedback,
    GroupMPC,
    GroupPlan,
    GroupTrial,
    GroupTruth,
    group_closed_loop,
    group_feedback,
    schedule_plan,
)
from .maps import GroupMap, SpeedRange, joint_map
from .members import Group, Member, group_from_dict, group_names, load_group
from .navigation3d import (
    GroupNavigation,
    NavigationRobustness,
    Schedule,
    build_schedule,
    navigate_group,
    navigation_feedback,
    navigation_robustness,
    safe_turn_rate,
    simulate_schedule,
    start_equilibria,
)
from .phases import Leg, steer_phases
from .pulse import PHASE_MARGIN, Pulse, PulsedBaseline, branch_pulse, pulsed_baseline
from .robustness import (
    GroupRobustness,
    NoisyRobustness,
    langevin_numbers,
    noisy_robustness,
    perturbed,
    perturbed_group,
    steering_robustness,
)
from .selective import DEFAULT_MARGIN, MemberState, SelectiveResult, parse_signs, selective_driving
from .simulation import (
    Driving,
    GroupSimulation,
    axial_rate,
    default_start,
    reverse_sense,
    simulate_group,
    start_states,
)
from .spatial import (
    SPATIAL_MARGIN,
    Allocation3D,
    Reachability,
    StableDrivings,
    allocation_3d,
    best_pair,
    pair_phase_vectors,
    reachability,
    stable_drivings,
)
from .steering import (
    SteerProblem,
    SteerResult,
    Verification,
    radau_coefficients,
    steer_baselines,
    steer_problem,
    verify_control,
)

__all__ = [
    "Member", "Group", "load_group", "group_names",
    "GroupMap", "joint_map",
    "MemberState", "SelectiveResult", "selective_driving", "DEFAULT_MARGIN", "parse_signs",
    "stepout_mason", "Baseline", "time_allocation", "start_states", "default_start",
    "GroupSimulation", "SteerResult", "steer", "simulate_group", "axial_rate", "reverse_sense",
    "radau_coefficients",
    "GroupRobustness", "steering_robustness", "perturbed",
    "SteerProblem", "steer_problem", "steer_baselines",
    "langevin_numbers", "NoisyRobustness", "noisy_robustness",
    "group_from_dict",
    "Pulse", "branch_pulse", "PulsedBaseline", "pulsed_baseline", "Leg", "steer_phases",
    "PHASE_MARGIN", "Control", "Driving", "SpeedRange", "Verification", "verify_control",
    "COLLOCATION_ELEMENTS", "MethodChoice", "choose_method", "fastest_speeds", "steer_with",
    "GroupNavigation", "Schedule", "build_schedule", "navigate_group", "safe_turn_rate",
    "simulate_schedule", "start_equilibria", "SPATIAL_MARGIN", "Allocation3D", "Reachability",
    "StableDrivings", "allocation_3d", "best_pair", "pair_phase_vectors", "reachability",
    "stable_drivings", "NavigationRobustness", "navigation_robustness", "perturbed_group",
    "navigation_feedback",
    "GroupPlan", "GroupMPC", "GroupTruth", "GroupTrial", "GroupFeedback", "group_closed_loop",
    "group_feedback", "schedule_plan",
]
