"""Bad input near a wall (issue 30): ``symswim wall run`` with ``--wall=Z`` (the same options
``simulate`` and ``navigate`` take through :mod:`symswim.commands._wall`). The ``hydro
--wall-height/--tilt`` rows (a height at or below contact, a non-finite tilt) are in
``tests/test_bad_input.py``. None of these rows builds a floor table: the start is checked
first."""

_RUN = ["wall", "run", "A", "--Ma=0.015", "--cos-psi=0.01"]

CASES = [
    # a wall above the swimmer's start
    (_RUN + ["--wall=2", "--x0=0,0,1"], "lies above the swimmer's start"),
    (_RUN + ["--wall=1", "--x0=0,0,1"], "lies above the swimmer's start"),
    # a start at or below contact: the reference point above the floor, the body through it
    (_RUN + ["--wall=0", "--x0=0,0,0.5"], "the body would cut the wall"),
    # non-finite heights and repulsions
    (_RUN + ["--wall=nan"], "--wall: not a finite number"),
    (_RUN + ["--wall=-inf"], "--wall: not a finite number"),
    (_RUN + ["--wall=-3", "--x0=0,0,inf"], "--x0 must be 3 comma-separated numbers"),
    (_RUN + ["--wall=-3", "--wall-repulsion=0,0.05"], "must be > 0"),
    (_RUN + ["--wall=-3", "--wall-repulsion=inf,0.05"], "--wall-repulsion must be 2"),
    (_RUN, "wall run needs --wall=Z"),
    (["wall", "run", "A", "--Ma=0", "--cos-psi=0.01", "--wall=-3"], "--Ma must be > 0"),
    (_RUN + ["--wall=-3", "--axis=0,0,0"], "axis"),
]

# simulate --wall (the lab-frame model above the floor; every refusal before a table is built)
_SIM = ["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=10"]
CASES += [
    (_SIM + ["--wall=1"], "lies above the swimmer's start"),
    (_SIM + ["--wall=-0.5"], "the body would cut the wall"),
    (_SIM + ["--wall=nan"], "--wall: not a finite number"),
    (_SIM + ["--wall-repulsion=1,1"], "--wall-repulsion goes with --wall"),
    (_SIM + ["--wall=-3", "--wall-repulsion=0,0.05"], "must be > 0"),
    (_SIM + ["--wall=1", "--langevin=100"], "lies above the swimmer's start"),
]

# navigate --wall (the plan along the floor, verified above it; refused before any table is
# built)
_NAV = ["navigate", "A", "--to=3,0,0"]
CASES += [
    (_NAV + ["--wall=1"], "lies above the swimmer's start"),
    (_NAV + ["--wall=nan"], "--wall: not a finite number"),
    (_NAV + ["--wall-repulsion=1,1"], "--wall-repulsion goes with --wall"),
    (["navigate", "A", "--follow=helix:1,3,0.5", "--wall=-3"],
     "--wall with --follow is not modelled yet"),
    # the plan along the floor (session 7): the axis parallel to it, no closed loop yet
    (_NAV + ["--wall=-3", "--axis0=1,0,0.5"], "start axis must be parallel"),
    (_NAV + ["--wall=-3", "--feedback"], "--wall with --feedback is not modelled yet"),
]
