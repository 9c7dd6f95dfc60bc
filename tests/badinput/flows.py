"""Bad input of the background flows (issue 29): ``simulate --flow``, ``flow upstream``.

Negative or non-finite rates, a channel narrower than the swimmer, an unknown flow kind, a
swimmer file without strain couplings where the flow strains (the message names ``hydro
--strain``), malformed values. The rows of ``flow orbit`` stay in tests/test_bad_input.py.
"""

_SIM = ["simulate", "A", "--Ma=0.015", "--cos-psi=0", "--q0=0,0,0,1", "--t-end=10"]
_UP = ["flow", "upstream", "A", "--Ma=0.02"]

CASES = [
    (_SIM + ["--flow=shear:-1"], "the shear rate must be a non-negative finite"),
    (_SIM + ["--flow=rotation:nan"], "the rotation rate must be a non-negative finite"),
    (_SIM + ["--flow=pipe:-1,20"], "the mean flow must be a non-negative finite"),
    (_SIM + ["--flow=pipe:inf,20"], "the mean flow must be a non-negative finite"),
    (_SIM + ["--flow=channel:1,-3"], "the half-width must be a non-negative finite"),
    (_SIM + ["--flow=pipe:1,0"], "the pipe must have a positive width"),
    (_SIM + ["--flow=pipe:1,0.5"], "not larger than the swimmer's half-size"),
    (_SIM + ["--flow=channel:0.1,1.2"], "not larger than the swimmer's half-size"),
    (_SIM + ["--flow=vortex:1"], "unknown flow kind 'vortex'"),
    (_SIM + ["--flow=shear:1"], "make them with symswim hydro ... --strain"),
    (_SIM + ["--flow=pipe:0.001,20"], "make them with symswim hydro ... --strain"),
    (_SIM + ["--flow=uniform:1,2"], "uniform flow: give UX,UY,UZ"),
    (_SIM + ["--flow=pipe:1mm/s,50um"], "unit strings need the swimmer's [physical] table"),
    (_SIM + ["--flow=uniform:0,0,0", "--x0=1,2"], "--x0 must be X,Y,Z"),
    (_SIM + ["--flow=shear:0", "--flow-direction=0,0,0"], "the flow direction must be 3 finite"),
    (_SIM + ["--flow=shear:0", "--flow-direction=1,0,0", "--flow-gradient=1,1,0"],
     "must be orthogonal"),
    (_SIM + ["--flow=uniform:0,0,0", "--langevin=0"], "--langevin must be > 0"),
    (_UP + ["--flow=pipe:0.001,20"], "make them with symswim hydro ... --strain"),
    (_UP + ["--flow=shear:1"], "flow upstream needs --flow=pipe:MEAN,RADIUS"),
    (_UP + ["--flow=pipe:0.001,1"], "not larger than the swimmer's half-size"),
    (_UP + ["--flow=pipe:-0.001,20"], "the mean flow must be a non-negative finite"),
]


def make_files(d):
    """``flow_strain0.toml``: swimmer A with zero strain couplings (a file that passes the
    strain check, for the rows that need one)."""
    import math
    from types import MappingProxyType

    import numpy as np

    from symswim import load_swimmer
    from symswim.fluid.flows import with_strain
    from symswim.hydro import StrainCouplings

    zero = StrainCouplings(success=True, message="", matrix=np.zeros((6, 5)), error_estimate=0.0,
                           errors=MappingProxyType({}), reference_point=np.zeros(3),
                           size=math.nan, levels=())
    with_strain(load_swimmer("A"), zero).save(d / "flow_strain0.toml")


_UP0 = ["flow", "upstream", "{d}/flow_strain0.toml", "--Ma=0.02", "--flow=pipe:0.001,20"]
CASES += [
    (_UP0 + ["--positions=0,19"], "the positions must lie in [0, "),
    (_UP0 + ["--positions=-1"], "the positions must lie in [0, "),
    (_UP0 + ["--periods=1"], "--periods must be at least 2"),
    (_UP0 + ["--positions=1um"], "--positions with units needs the swimmer's [physical]"),
]

# equilibria and noise with --flow: only a flow with a frame steady with the field keeps the
# relative equilibria (a rotation about the field's axis, a uniform flow)
CASES += [
    (["equilibria", "A", "--Ma=0.02", "--cos-psi=0.01", "--flow=shear:0.01"],
     "no relative equilibria in the flow 'shear:0.01'"),
    (["equilibria", "A", "--Ma=0.02", "--cos-psi=0.01", "--flow=rotation:0.005",
      "--gamma=0.01", "--eps-b=1", "--gravity=1,0,0"], "is not parallel to the rotation axis z"),
    (["equilibria", "A", "--Ma=0.02", "--cos-psi=0.01", "--flow=vortex:1"], "unknown flow"),
    (["noise", "A", "--Ma=0.02", "--cos-psi=0.01", "--langevin=300", "--n=4", "--t-end=10",
      "--flow=shear:0.01"], "make them with symswim hydro ... --strain"),
]
