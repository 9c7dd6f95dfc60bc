"""Bad input of ``symswim transition`` (issue 32): a protocol export that would alias or whose
hold cannot be sampled is refused before the OCP is solved (both used to be found only after
the design, or never)."""

from pathlib import Path

_ABF = Path(__file__).resolve().parents[2] / "results" / "lab" / "abf.toml"
_EXPORT = ["transition", "{d}/abf.toml", "--Ma=0.015", "--field=5mT", "--cos-psi=0.01",
           "--to", "faster", "--protocol={d}/transition_out.csv"]

CASES = [
    # 1 mHz for a field turning at up to 75 Hz: a two-sample file for a 12.5 ms transition
    (_EXPORT + ["--sample-rate=1e-3Hz"], "below the Nyquist rate 150 Hz"),
    (_EXPORT + ["--sample-rate=150Hz"], "below the Nyquist rate 150 Hz"),
    # the Ma bound sets the fastest field: 0.02 at 5 mT is 45 Hz
    (_EXPORT + ["--Ma-bounds=0,0.02", "--sample-rate=80Hz"], "Nyquist rate 90.08 Hz"),
    # 1e9 s of hold at 1 kHz: 1e12 samples, refused before designing (was after it)
    (_EXPORT + ["--hold=1e9s"], "a protocol hold of 1e+12 samples"),
]


def make_files(d):
    """The ABF of results/lab (a swimmer with a [physical] table)."""
    (Path(d) / "abf.toml").write_text(_ABF.read_text())
