"""Bad input of issue 32, part A (silent wrong answers, internal errors, hangs and lost
results outside the sweeps, files and groups): each row pins one case of the issue.

Loaded equilibria that now give a *right* answer (no equilibrium, said so) are tested in
``tests/test_hardening.py``.
"""

import shutil

A_LOADED = ["equilibria", "A", "--Ma=0.033", "--cos-psi=0"]
SIM = ["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=3000"]

CONST = ["protocol", "constant", "{d}/phys.toml", "--field=1mT", "--cos-psi=0", "--duration=1s",
         "--out={d}/aliased.csv"]


def make_files(d):
    """Input files of the rows below (``phys.toml``, swimmer A with a ``[physical]`` table,
    comes from ``tests/test_bad_input.py``)."""
    from importlib.resources import files

    shipped_A = (files("symswim.problems") / "swimmers" / "A.toml").read_text()
    for name, table in [("len_huge", "length = 1e300\nmoment = 1e-12\n"),
                        ("len_tiny", "length = 1e-300\nmoment = 1e-12\n"),
                        ("dense", "length = 5e-6\nmoment = 1e-12\nvolume = 1e-16\n"
                                  "fluid_density = 1000\ndensity = 1" + "0" * 299 + "\n")]:
        (d / f"{name}.toml").write_text(shipped_A + "\n[physical]\n" + table)
    (d / "nested_arrays.toml").write_text("a = " + "[" * 100000 + "]" * 100000 + "\n")
    (d / "nested_tables.toml").write_text("a = " + "{b = " * 50000 + "1" + "}" * 50000 + "\n")
    (d / "long_int.toml").write_text("a = 1" + "0" * 5000 + "\n")
    head = "t_s,Bx_T,By_T,Bz_T\n"
    (d / "tesla_1e30.csv").write_text(head + "0,1e30,0,0\n0.1,0,1e30,0\n0.2,-1e30,0,0\n")
    (d / "t_1e300.csv").write_text(head + "0,1e-3,0,0\n1e300,0,1e-3,0\n")
    (d / "rig_slow.toml").write_text('name = "slow"\nsource = "test"\nfield_max = "10 mT"\n'
                                     'frequency_max = "10 Hz"\nsample_rate = "1e-300 Hz"\n')


ABF = "problems/groups/swimmers/A_abf.toml"

CASES = [
    # a noise step above the resolvable time scale (was one step of 100, a confident mean)
    (["noise", "A", "--Ma=0.015", "--cos-psi=0.01", "--langevin=30", "--t-end=100",
      "--dt=1000"], "exceeds the resolvable time scale 20.7 = 1/(Ma + sigma1)"),
    # playbacks that cannot finish (were CasADi warnings, then an error)
    (["protocol", "simulate", "{d}/tesla_1e30.csv", "{d}/phys.toml"],
     "rad of rotation to integrate"),
    (["protocol", "simulate", "{d}/t_1e300.csv", "{d}/phys.toml"], "shorten it or lower"),
    # physical data checked before the BEM solve (was an overflow after it: result lost)
    (["hydro", "spheroid", "--aspect=2", "--length=1e300m", "--moment=1e-12"],
     "[physical] length must lie in"),
    (["hydro", "spheroid", "--aspect=2", "--length=1e20m", "--moment=1e-12"],
     "[physical] volume must lie in"),
    # [physical] data whose scales overflow or underflow (were internal errors)
    (["equilibria", "{d}/len_huge.toml", "--field=5mT", "--frequency=2Hz", "--cos-psi=0"],
     "[physical] length must lie in [1e-50, 1e+50]"),
    (["equilibria", "{d}/len_tiny.toml", "--field=5mT", "--frequency=2Hz", "--cos-psi=0"],
     "[physical] length must lie in"),
    (["equilibria", "{d}/dense.toml", "--field=5mT", "--frequency=2Hz", "--cos-psi=0",
      "--gravity=0,0,-1"], "[physical] density must lie in"),
    # drivings whose field leaves the floating-point range (a ZeroDivisionError; a field of
    # 4e-305 T whose frequency read back as 19.99999996 Hz; a frequency above its limit)
    (["equilibria", ABF, "--Ma=1e-320", "--frequency=20Hz", "--cos-psi=0"],
     "gives no finite positive field"),
    (["equilibria", ABF, "--Ma=1e300", "--frequency=20Hz", "--cos-psi=0"],
     "the scales leave the floating-point range (|m| B = "),
    (["optimise", "driving", ABF, "--field-max=5mT", "--frequency-max=1e-300Hz"],
     "the scales leave the floating-point range"),
    # TOML the parser cannot take (were RecursionError, ValueError)
    (["equilibria", "{d}/nested_arrays.toml", "--Ma=0.01", "--cos-psi=0"],
     "nested too deeply for the parser"),
    (["equilibria", "{d}/nested_tables.toml", "--Ma=0.01", "--cos-psi=0"],
     "nested too deeply for the parser"),
    (["equilibria", "{d}/long_int.toml", "--Ma=0.01", "--cos-psi=0"], "(4300 digits)"),
    # sample rates at or below the Nyquist rate of the field (were aliased files)
    (CONST + ["--frequency=2000Hz"], "not above twice the field frequency 2000 Hz"),
    (CONST + ["--frequency=2Hz", "--sample-rate=3Hz"], "(Nyquist)"),
    (CONST + ["--frequency=2Hz", "--sample-rate=0.5Hz"], "(Nyquist)"),
    (CONST + ["--frequency=2Hz", "--sample-rate=1 mHz"], "sample faster than 4 Hz"),
    (CONST + ["--frequency=2Hz", "--rig={d}/rig_slow.toml"], "the sample rate 1e-300 Hz"),
    # angles are a dimension (were read as 1/(2 pi) Hz)
    (CONST + ["--frequency=1 Hz/rad"], "carries an angle to the power -1"),
    (CONST + ["--frequency=1 rad**2/s"], "carries an angle to the power 2"),
    (CONST + ["--frequency=1 sr/s"], "carries an angle to the power 2"),
    # loads too large to resolve (were a silent fallback to the load-free model, or a hang)
    (A_LOADED + ["--gamma=0.1", "--com-offset=1e300,0,0"], "lower gamma or the offsets"),
    (SIM + ["--gamma=0.01", "--com-offset=1e300,0,0"], "lower gamma or the offsets"),
    (["basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=100", "--gamma=0.1",
      "--eps-b=-0.999999"], "lower --t-end or --n or the loads"),
]
if shutil.which("xelatex") is None:  # matplotlib's default pgf.texsystem
    # a figure format that needs a program that is not installed (was an internal error
    # after the computation)
    CASES.append((["regimes", "A", "--plot={d}/x.pgf", "--n-Ma=5", "--n-cos-psi=5"],
                  "the .pgf format needs xelatex"))
