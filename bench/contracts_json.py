"""Record the ``--json`` output of every command in shared/CONTRACTS.md, and compare two records.

Issue 26 asks that a refactor keep behaviour: the JSON of every contract command, on A, B and the
A pair, equal before and after (timings aside), to 1e-9 where the computation is unchanged and to
the solver's tolerance where an NLP or OCP is rebuilt. The cases are in
``bench/contracts_cases.toml`` (its header says what each key of a case means).

Record (each case a subprocess ``python -m symswim ... --json`` with the current PYTHONPATH, one at
a time, progress on stderr)::

    PYTHONPATH=/work/wt-contracts python bench/contracts_json.py record OUTDIR [--only NAME ...]

writes ``OUTDIR/NAME.json``: the parsed JSON, the command line, the exit code, the last stderr
line of a failed command, and the output files read back (``--npz`` arrays as lists, protocol CSV
columns as arrays, the rows of the sweep's Parquet chunks sorted by ``design_id``). Scratch files
go to ``OUTDIR/work``; the folder and the root of the symswim tree are written as ``{work}`` and
``{root}`` in every string, so two records made in different places compare.

Compare::

    python bench/contracts_json.py compare BASEDIR NEWDIR

walks every case recursively and prints a table (case, class, status, largest deviation over its
tolerance and where; status ``same`` when every number is equal to the bit).
Ignored: keys whose name contains ``time``, ``seconds``, ``wall`` or ``elapsed`` (timings, e.g.
``solve_time_mean``) and a case's ``ignore`` keys. Tolerances, per leaf number ``a`` (base), ``b``
(new), with ``s`` the largest magnitude in the enclosing numeric array (so a round-off zero in a
vector is judged against the vector) and ``S`` the largest magnitude under the same key name
anywhere in the base record, at least 1e-3 (so the absolute term of a v_ax of 1e-3 or a speed of
1e-5 m/s is not the 1e-8 of a quantity of order one, while round-off residuals still pass)::

    exact   |a - b| <= 1e-9 max(|a|, |b|, s) + 1e-15
    solver  |a - b| <= 1e-6 max(|a|, |b|, s) + 1e-8 S
    ocp     |a - b| <= 1e-4 max(|a|, |b|, s) + 1e-8 S   (a solver case's ``ocp_keys``)
    integrator  |a - b| <= 100 (rtol max(|a|, |b|, s) + atol)   (a case's ``integrated_keys``,
            states reached by an adaptive integrator run at the case's ``integrator = [rtol,
            atol]``: a change of the right-hand side at round-off moves them by its global error)

Integers, booleans, ``None`` and strings must be equal; in a string, durations (``1.91 s``,
``116.3 ms``) and iteration counts (``26 iterations``) are left out, and a string that differs is
split into its numbers and the text between them: the text must be equal and each number within the
tolerance or one unit of its last printed digit, or both at most 1e-9 in magnitude (residuals
quoted in prose, such as ``error 7.1e-15``, which are round-off). A key missing from NEW fails (a
broken contract); a key only in NEW is a note (contracts may grow). ``info_keys`` are compared and
reported, never failing. The exit status is 1 if any case differs beyond tolerance, changed its
exit code or is missing.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import tomllib

HERE = Path(__file__).resolve().parent
CASES = HERE / "contracts_cases.toml"
TIMING = re.compile(r"time|seconds|wall|elapsed", re.IGNORECASE)
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
# in text: durations ("1.91 s") are timings and iteration counts are solver information, both
# left out; numbers this small are residuals quoted in prose ("error 7.1e-15"), equal to round-off
TEXT_SKIP = [(re.compile(r"\b\d+(?:\.\d*)?(?:[eE][-+]?\d+)?\s?m?s\b"), "<duration>"),
             (re.compile(r"\b\d+ iterations\b"), "<n> iterations")]
TEXT_RESIDUAL = 1e-9
TOLERANCES = {"exact": (1e-9, 1e-15), "solver": (1e-6, 1e-8), "ocp": (1e-4, 1e-8)}
# the solver's absolute term is 1e-8 times a key's scale, at least this: the smallest natural
# scale of the outputs (v_ax and growth rates of A are ~1e-3), so residuals (~1e-12) still pass
SCALE_FLOOR = 1e-3
# an adaptive integrator's result moves by up to its global error when its right-hand side
# changes at round-off (steps are accepted differently): a modest multiple of (rtol, atol);
# measured 5 rtol for `protocol simulate` after reordering the quaternion-to-rotation formula
INTEGRATOR_FACTOR = 100.0
# one thread per BLAS: sums in the same order run to run
QUIET_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
             "MPLBACKEND": "Agg"}


# -- the cases ---------------------------------------------------------------------------------

def load_cases(path: Path = CASES) -> list[dict]:
    """The cases of the TOML file, in order, each checked for a name, a class and its args."""
    cases = tomllib.loads(path.read_text())["case"]
    names = set()
    for c in cases:
        if c.get("class") not in ("exact", "solver") or not c.get("args") or c["name"] in names:
            raise SystemExit(f"{path}: bad or repeated case {c.get('name')!r}")
        names.add(c["name"])
    return cases


def select(cases: list[dict], only: list[str] | None) -> list[dict]:
    """The cases named in ``only`` and, transitively, the cases they need, in file order."""
    if not only:
        return cases
    by_name = {c["name"]: c for c in cases}
    unknown = [n for n in only if n not in by_name]
    if unknown:
        raise SystemExit(f"unknown case(s): {', '.join(unknown)}")
    wanted, todo = set(), list(only)
    while todo:
        name = todo.pop()
        if name not in wanted:
            wanted.add(name)
            todo.extend(by_name[name].get("needs", []))
    return [c for c in cases if c["name"] in wanted]


# -- record ------------------------------------------------------------------------------------

def symswim_root(env: dict) -> Path:
    """The folder holding the ``symswim`` package the subprocesses import (the tree recorded).

    Asked from the file-system root, so that a ``symswim`` folder in the caller's working
    directory (first on ``sys.path``) does not hide the one of PYTHONPATH.
    """
    code = "import os, symswim; print(os.path.dirname(os.path.dirname(symswim.__file__)))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, cwd=os.path.abspath(os.sep))
    return Path(out.stdout.strip())


def scrub(value, replacements: list[tuple[str, str]]):
    """``value`` with every string's occurrences of the given paths replaced by placeholders."""
    if isinstance(value, str):
        for old, new in replacements:
            value = value.replace(old, new)
        return value
    if isinstance(value, list):
        return [scrub(v, replacements) for v in value]
    if isinstance(value, dict):
        return {k: scrub(v, replacements) for k, v in value.items()}
    return value


def read_npz(path: str) -> dict:
    """Every array of an ``.npz`` file as nested lists."""
    import numpy as np

    with np.load(path) as data:
        return {k: data[k].tolist() for k in sorted(data.files)}


def read_protocol_csv(path: str) -> dict:
    """A protocol CSV: its ``#`` comment lines, its header and each column as a list."""
    import numpy as np

    lines = Path(path).read_text().splitlines()
    comments = [ln for ln in lines if ln.startswith("#")]
    body = [ln for ln in lines if ln.strip() and not ln.startswith("#")]
    header = body[0].split(",")
    table = np.loadtxt(body[1:], delimiter=",", ndmin=2)
    return {"comments": comments, "header": header,
            **{h: table[:, i].tolist() for i, h in enumerate(header)}}


def read_parquet_rows(folder: str) -> list[dict]:
    """The rows of every Parquet chunk under ``folder``, sorted by ``design_id``."""
    import pyarrow.parquet as pq

    rows = []
    for f in sorted(glob.glob(os.path.join(folder, "**", "*.parquet"), recursive=True)):
        rows.extend(pq.read_table(f).to_pylist())
    return sorted(rows, key=lambda r: str(r.get("design_id")))


READERS = {"npz": read_npz, "csv": read_protocol_csv, "parquet": read_parquet_rows}


def read_outputs(case: dict, work: str) -> dict:
    """The case's output files read back (a missing file is recorded as ``None``)."""
    files = {}
    for kind, reader in READERS.items():
        if kind in case:
            path = case[kind].replace("{work}", work)
            files[kind] = reader(path) if os.path.exists(path) else None
    return files


def parse_stdout(text: str):
    """The JSON of a command's stdout, or ``{"raw": text}`` when it is not JSON."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return {"raw": text}


def run_case(case: dict, work: str, root: Path, env: dict) -> dict:
    """Run one case and return its record (paths already scrubbed)."""
    args = [a.replace("{work}", work) for a in case["args"]]
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "symswim", *args], cwd=root, env=env,
                          capture_output=True, text=True, timeout=case.get("timeout", 900))
    wall = time.perf_counter() - t0
    stderr = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    record = {
        "name": case["name"], "class": case["class"], "args": case["args"],
        "returncode": proc.returncode,
        "stderr_line": stderr[-1] if proc.returncode and stderr else "",
        "json": parse_stdout(proc.stdout) if proc.stdout.strip() else None,
        "files": read_outputs(case, work),
        "wall_seconds": wall,
    }
    return scrub(record, [(work, "{work}"), (str(root), "{root}")])


def record(outdir: Path, only: list[str] | None) -> int:
    """Run the selected cases one at a time into ``outdir``; progress and a total on stderr."""
    cases = select(load_cases(), only)
    work = outdir / "work"
    work.mkdir(parents=True, exist_ok=True)
    for c in cases:  # a sweep resumes from what is stored: start each output afresh
        for kind in READERS:
            if kind in c:
                _remove(Path(c[kind].replace("{work}", str(work))))
    env = {**os.environ, **QUIET_ENV}
    root = symswim_root(env)
    print(f"recording {len(cases)} case(s) of symswim at {root} into {outdir}", file=sys.stderr)
    t0 = time.perf_counter()
    for i, case in enumerate(cases, 1):
        rec = run_case(case, str(work.resolve()), root, env)
        (outdir / f"{case['name']}.json").write_text(json.dumps(rec, indent=1) + "\n")
        print(f"[{i:2d}/{len(cases)}] {case['name']:36s} rc={rec['returncode']} "
              f"{rec['wall_seconds']:6.1f} s", file=sys.stderr)
    print(f"recorded {len(cases)} case(s) in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


def _remove(path: Path) -> None:
    """Delete a file or a folder tree if it exists."""
    import shutil

    if path.is_dir():
        shutil.rmtree(path)
    elif path.exists():
        path.unlink()


# -- compare -----------------------------------------------------------------------------------

@dataclass
class Outcome:
    """What comparing one case found: failures, info-only deviations, notes, the worst leaf."""

    failures: list[str] = field(default_factory=list)
    infos: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    worst: float = 0.0  # largest deviation (info keys aside) over its tolerance (<= 1 passes)
    worst_at: str = ""
    worst_text: str = ""
    leaves: int = 0
    identical: bool = True  # every number equal to the bit

    def deviation(self, ratio: float, where: str, text: str, info: bool) -> None:
        """Account one numeric deviation (``ratio`` = |a - b| / tolerance)."""
        self.leaves += 1
        self.identical = self.identical and ratio == 0
        if ratio > self.worst and not info:
            self.worst, self.worst_at, self.worst_text = ratio, where, text
        if ratio > 1.0:
            (self.infos if info else self.failures).append(f"{where}: {text}")


@dataclass(frozen=True)
class Rules:
    """The tolerance rules of one case."""

    klass: str
    ocp_keys: frozenset = frozenset()
    exact_keys: frozenset = frozenset()
    info_keys: frozenset = frozenset()
    ignore: frozenset = frozenset()
    integrated_keys: frozenset = frozenset()
    integrator: tuple = (0.0, 0.0)
    key_scale: dict = field(default_factory=dict)  # largest |number| under each key in BASE

    @classmethod
    def of(cls, rec: dict, case: dict | None) -> Rules:
        """The rules of a recorded case, from its entry in the cases file when it has one."""
        case = case or {}
        sets = (frozenset(case.get(k, ())) for k in
                ("ocp_keys", "exact_keys", "info_keys", "ignore", "integrated_keys"))
        return cls(rec["class"], *sets, integrator=tuple(case.get("integrator", (0.0, 0.0))),
                   key_scale=key_scales({"json": rec["json"], "files": rec["files"]}))

    def tolerance(self, key: str) -> tuple[str, float, float]:
        """The tolerance class and its (relative, absolute) pair for a leaf under ``key``."""
        if key in self.integrated_keys:
            rtol, atol = self.integrator
            return ("integrator", INTEGRATOR_FACTOR * rtol, INTEGRATOR_FACTOR * atol)
        if key in self.exact_keys or self.klass == "exact":
            name = "exact"
            return (name, *TOLERANCES[name])
        name = "ocp" if key in self.ocp_keys else "solver"
        rel, abs_ = TOLERANCES[name]
        return (name, rel, abs_ * max(self.key_scale.get(key, 1.0), SCALE_FLOOR))


def key_scales(value, key: str = "", scales: dict | None = None) -> dict:
    """The largest finite magnitude of the numbers under each key name, anywhere in ``value``."""
    scales = {} if scales is None else scales
    if isinstance(value, dict):
        for k, v in value.items():
            key_scales(v, k, scales)
    elif isinstance(value, list):
        for v in value:
            key_scales(v, key, scales)
    elif _is_number(value) and math.isfinite(value):
        scales[key] = max(scales.get(key, 0.0), abs(value))
    return scales


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _skipped(key: str, rules: Rules) -> bool:
    return bool(TIMING.search(key)) or key in rules.ignore


def compare_values(a, b, where: str, key: str, scale: float, rules: Rules, out: Outcome,
                   info: bool = False) -> None:
    """Compare ``a`` (base) and ``b`` (new) recursively, accounting every leaf in ``out``."""
    info = info or key in rules.info_keys
    if isinstance(a, dict) and isinstance(b, dict):
        _compare_dicts(a, b, where, rules, out, info)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            _mismatch(out, where, f"length {len(a)} vs {len(b)}", info)
            return
        nums = [abs(x) for x in a + b if _is_number(x) and math.isfinite(x)]
        inner = max(nums) if nums and len(nums) == len(a) + len(b) else 0.0
        for i, (x, y) in enumerate(zip(a, b)):
            compare_values(x, y, f"{where}[{i}]", key, max(scale, inner), rules, out, info)
    elif _is_number(a) and _is_number(b):
        _compare_numbers(a, b, where, key, scale, rules, out, info)
    elif isinstance(a, str) and isinstance(b, str):
        _compare_strings(a, b, where, key, rules, out, info)
    elif a != b or type(a) is not type(b):
        _mismatch(out, where, f"{a!r} vs {b!r}", info)
    else:
        out.leaves += 1


def _compare_dicts(a: dict, b: dict, where: str, rules: Rules, out: Outcome, info: bool) -> None:
    for k in a:
        if _skipped(k, rules):
            continue
        if k not in b:
            _mismatch(out, f"{where}.{k}", "missing in new", info)
        else:
            compare_values(a[k], b[k], f"{where}.{k}", k, 0.0, rules, out, info)
    out.notes.extend(f"{where}.{k}: new key" for k in b if k not in a and not _skipped(k, rules))


def _mismatch(out: Outcome, where: str, text: str, info: bool) -> None:
    out.deviation(math.inf, where, text, info)


def _compare_numbers(a, b, where, key, scale, rules, out, info, printed=0.0) -> None:
    """Numbers: equal NaN/inf, integers exactly (outside info keys), floats to the tolerance."""
    name, rel, abs_ = rules.tolerance(key)
    if isinstance(a, int) and isinstance(b, int):
        ratio = 0.0 if a == b else math.inf
    elif math.isnan(a) or math.isnan(b) or math.isinf(a) or math.isinf(b):
        ratio = 0.0 if (a == b or (math.isnan(a) and math.isnan(b))) else math.inf
    else:
        tol = max(rel * max(abs(a), abs(b), scale) + abs_, printed)
        ratio = abs(a - b) / tol
    out.deviation(ratio, where, f"{a!r} vs {b!r} ({name})", info)


def _last_digit(token: str) -> float:
    """One unit of the last printed digit of a number written as ``token``."""
    mant, _, exp = token.lower().partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    return 10.0 ** (int(exp or 0) - decimals)


def _compare_strings(a: str, b: str, where, key, rules, out, info) -> None:
    """Equal strings, or the same text with its numbers within tolerance (or a last digit)."""
    for pattern, placeholder in TEXT_SKIP:
        a, b = pattern.sub(placeholder, a), pattern.sub(placeholder, b)
    if a == b:
        out.leaves += 1
        return
    na, nb = NUMBER.findall(a), NUMBER.findall(b)
    if NUMBER.split(a) != NUMBER.split(b) or len(na) != len(nb):
        _mismatch(out, where, f"{a!r} vs {b!r}", info)
        return
    for i, (x, y) in enumerate(zip(na, nb)):
        if max(abs(float(x)), abs(float(y))) <= TEXT_RESIDUAL:
            out.leaves += 1
            continue
        printed = max(_last_digit(x), _last_digit(y))
        _compare_numbers(float(x), float(y), f"{where}<number {i}>", key, 0.0, rules, out, info,
                         printed=printed * (1 + 1e-9))


def compare_case(base: dict, new: dict, case: dict | None) -> Outcome:
    """Compare two records of one case: command line, exit code, stderr line, JSON and files."""
    out, rules = Outcome(), Rules.of(base, case)
    if base["args"] != new["args"]:
        out.notes.append("the case's command line changed")
    if base["returncode"] != new["returncode"]:
        _mismatch(out, "returncode", f"{base['returncode']} vs {new['returncode']}", False)
    if base["stderr_line"] != new["stderr_line"]:
        _mismatch(out, "stderr", f"{base['stderr_line']!r} vs {new['stderr_line']!r}", False)
    for part in ("json", "files"):
        compare_values(base[part], new[part], part, part, 0.0, rules, out)
    return out


def _status(out: Outcome, missing: bool) -> str:
    if missing:
        return "MISSING"
    if out.failures:
        return "DIFF"
    return "ok (info)" if out.infos else ("same" if out.identical else "ok")


def compare(basedir: Path, newdir: Path, verbose: bool) -> int:
    """Compare the cases recorded in ``basedir`` with ``newdir``; print the table; 0 if all pass."""
    known = {c["name"]: c for c in load_cases()}
    names = sorted(p.stem for p in basedir.glob("*.json"))
    if not names:
        raise SystemExit(f"no records in {basedir}")
    print(f"{'case':36s} {'class':6s} {'status':9s} {'leaves':>6s} {'dev/tol':>9s}  worst at")
    bad = 0
    for name in names:
        base = json.loads((basedir / f"{name}.json").read_text())
        path = newdir / f"{name}.json"
        missing = not path.exists()
        out = Outcome() if missing else compare_case(base, json.loads(path.read_text()),
                                                       known.get(name))
        status = _status(out, missing)
        bad += status in ("DIFF", "MISSING")  # "same": bitwise equal; "ok": within tolerance
        print(f"{name:36s} {base['class']:6s} {status:9s} {out.leaves:6d} {out.worst:9.3g}  "
              f"{out.worst_at} {out.worst_text}"[:200])
        shown = out.failures + out.infos + (out.notes if verbose else [])
        for line in shown[:8 if not verbose else None]:
            print(f"    {line}"[:200])
    extra = sorted({p.stem for p in newdir.glob("*.json")} - set(names))
    if extra:
        print(f"only in {newdir}: {', '.join(extra)}")
    print(f"{len(names) - bad} of {len(names)} case(s) within tolerance")
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    """Command line: ``record OUTDIR [--only NAME ...]`` or ``compare BASEDIR NEWDIR``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    rec = sub.add_parser("record", help="run the cases and write OUTDIR/NAME.json")
    rec.add_argument("outdir", type=Path)
    rec.add_argument("--only", nargs="+", metavar="NAME", help="only these cases (and needs)")
    cmp_ = sub.add_parser("compare", help="compare two records case by case")
    cmp_.add_argument("basedir", type=Path)
    cmp_.add_argument("newdir", type=Path)
    cmp_.add_argument("-v", "--verbose", action="store_true", help="also list the notes")
    sub.add_parser("list", help="list the cases")
    args = ap.parse_args(argv)
    if args.cmd == "record":
        return record(args.outdir, args.only)
    if args.cmd == "compare":
        return compare(args.basedir, args.newdir, args.verbose)
    for c in load_cases():
        print(f"{c['name']:36s} {c['class']:6s} symswim {' '.join(c['args'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
