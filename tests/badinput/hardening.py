"""Bad input of issue 32, part A (silent wrong answers, internal errors, hangs and lost
results outside the sweeps, files and groups): each row pins one case of the issue.

Loaded equilibria that now give a *right* answer (no equilibrium, said so) are tested in
``tests/test_hardening.py``.
"""

A_LOADED = ["equilibria", "A", "--Ma=0.033", "--cos-psi=0"]
SIM = ["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=3000"]

CONST = ["protocol", "constant", "{d}/phys.toml", "--field=1mT", "--cos-psi=0", "--duration=1s",
         "--out={d}/aliased.csv"]


def make_files(d):
    """Input files of the rows below (``phys.toml``, swimmer A with a ``[physical]`` table,
    comes from ``tests/test_bad_input.py``)."""
    (d / "rig_slow.toml").write_text('name = "slow"\nsource = "test"\nfield_max = "10 mT"\n'
                                     'frequency_max = "10 Hz"\nsample_rate = "1e-300 Hz"\n')


CASES = [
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
    # a figure format that needs a program that is not installed (xelatex)
    (["regimes", "A", "--plot=x.pgf", "--n-Ma=5", "--n-cos-psi=5"], "the .pgf format needs"),
]
