"""Record and compare the ``--json`` of two small closed-loop cases (issue 26 item 5 for the
closed-loop result: ``transition --feedback`` and ``navigate --feedback`` share
:class:`symswim.feedback.ClosedLoopStudy`).

``python bench/bench_feedback_json.py record TREE OUT.json`` runs both cases with
``PYTHONPATH=TREE`` (e.g. the base commit's checkout, then this worktree);
``python bench/bench_feedback_json.py compare BEFORE.json AFTER.json`` prints the keys added or
removed per case and every value that differs (timings aside: keys with ``time`` or
``seconds`` in their name; floats compared to 1e-9 relative).
"""

import json
import math
import os
import subprocess
import sys

CASES = {
    "transition": ["transition", "A", "--Ma=0.015", "--cos-psi=0.01", "--to=faster", "--N=12",
                   "--no-retry", "--feedback", "--sample=60", "--noise=0.01", "--trials=2",
                   "--seed=1", "--json"],
    "navigate": ["navigate", "A", "--to=2,0,0", "--tol=0.3", "--Ma-bounds=0,0.026", "--N=10",
                 "--no-baseline", "--feedback", "--sample=300", "--noise=0.1", "--delay=100",
                 "--trials=2", "--json"],
}


def record(tree, out, *extra):
    """``extra``: options added to the transition case (e.g. ``--robust-models=0`` where the
    tree has it)."""
    env = dict(os.environ, PYTHONPATH=tree)
    res = {}
    for name, args in CASES.items():
        args = args + list(extra) if name == "transition" else args
        p = subprocess.run([sys.executable, "-m", "symswim", *args], env=env,
                           capture_output=True, text=True, check=True)
        res[name] = json.loads(p.stdout)
    with open(out, "w") as f:
        json.dump(res, f, indent=1)


def _timing(key):
    return "time" in key or "seconds" in key


def _diff(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}/{k}: {'added' if k not in a else 'removed'}")
            elif not _timing(k):
                _diff(a[k], b[k], f"{path}/{k}", out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, f"{path}[{i}]", out)
    elif isinstance(a, float) and isinstance(b, float):
        if not (a == b or (math.isnan(a) and math.isnan(b))
                or abs(a - b) <= 1e-9 * max(abs(a), abs(b))):
            out.append(f"{path}: {a!r} -> {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} -> {b!r}")


def compare(before, after):
    with open(before) as f:
        a = json.load(f)
    with open(after) as f:
        b = json.load(f)
    for name in CASES:
        out = []
        _diff(a[name], b[name], name, out)
        print(f"{name}: {len(a[name])} keys before, {len(b[name])} after; "
              f"{len(out)} differences")
        for line in out:
            print("  " + line)


if __name__ == "__main__":
    {"record": record, "compare": compare}[sys.argv[1]](*sys.argv[2:])
