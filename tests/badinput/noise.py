"""Bad input of thermal noise in the lab frame (issues 29 and 30): ``noise --wall`` and
``noise --flow`` with a flow that has no rotating frame, ``simulate --langevin`` with
``--wall`` or ``--flow`` (:mod:`symswim.brownian`). Every refusal comes before a floor table
is built: the start, the step against the wall's stiffness and the run's size are checked
first. The rows with a strained flow use ``flow_strain0.toml``, swimmer A with zero strain
couplings, written by ``tests/badinput/flows.py``."""

_NOISE = ["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=4", "--t-end=10"]
_SIM = ["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=10"]
_STRAIN0 = ["noise", "{d}/flow_strain0.toml", "--Ma=0.015", "--cos-psi=0.01", "--n=4",
            "--t-end=10", "--langevin=100"]

CASES = [
    # a non-finite or non-positive xi with a wall
    (_NOISE + ["--langevin=inf", "--wall=-3"], "--langevin: not a finite number"),
    (_NOISE + ["--langevin=nan", "--wall=-3"], "--langevin: not a finite number"),
    (_NOISE + ["--langevin=0", "--wall=-3"], "--langevin must be > 0"),
    (_NOISE + ["--langevin=-5", "--wall=-3"], "--langevin must be > 0"),
    (_SIM + ["--langevin=0", "--wall=-3"], "--langevin must be > 0"),
    # a wall above the start, or through the body
    (_NOISE + ["--langevin=100", "--wall=1"], "lies above the swimmer's start"),
    (_NOISE + ["--langevin=100", "--wall=0", "--x0=0,0,0.5"], "the body would cut the wall"),
    (_SIM + ["--langevin=100", "--wall=2"], "lies above the swimmer's start"),
    # a time step too coarse for the wall's stiffness (the limit is in the message)
    (_NOISE + ["--langevin=100", "--wall=-3", "--dt=5"],
     "exceeds the resolvable time scale 2.39 = range/(lambda_max(M11)"),
    (_NOISE + ["--langevin=100", "--wall=-3", "--wall-repulsion=0.1,0.001", "--dt=1"],
     "the wall's stiffness"),
    # a run too large (measured cost before any work)
    (["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=100", "--wall=-3",
      "--n=100000", "--t-end=100000"], "the run is too large"),
    (_STRAIN0[:5] + ["--n=100000", "--t-end=100000", "--langevin=100", "--flow=shear:0.01"],
     "the run is too large"),
    # options of the rotating-frame model only
    (_NOISE + ["--langevin=100", "--wall=-3", "--states"], "--states and --core-radius"),
    (_NOISE + ["--langevin=100", "--wall=-3", "--plot=x.png"],
     "--plot with the lab-frame model"),
    (_NOISE + ["--langevin=100", "--x0=0,0,1"], "--x0 and --axis go with --wall, gravity"),
    (_NOISE + ["--langevin=100", "--axis=1,0,0"], "--x0 and --axis go with --wall, gravity"),
    (_NOISE + ["--langevin=100", "--wall=-3", "--axis=0,0,0"], "--axis must not be zero"),
    (_NOISE + ["--langevin=100", "--wall=-3", "--axis=1,0"], "--axis must be 3"),
    (_SIM + ["--langevin=100", "--flow=uniform:0,0,0", "--plot=x.png"],
     "--plot with --langevin and --flow or --wall is not available yet"),
    # the driving by field and frequency needs [physical] data (was an internal error)
    (["simulate", "A", "--field=5mT", "--frequency=10Hz", "--cos-psi=0.01", "--q0=0,0,0,1",
      "--t-end=10", "--langevin=300"], "has no [physical] table"),
    # a flow without strain couplings, a malformed repulsion
    (_NOISE + ["--langevin=100", "--flow=shear:0.01"], "hydro ... --strain"),
    (_NOISE + ["--langevin=100", "--wall=-3", "--wall-repulsion=0,0.05"], "must be"),
    (_STRAIN0 + ["--flow=shear:-1"], "the shear rate must be a non-negative finite"),
]
