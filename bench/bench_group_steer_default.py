"""Issue 28 item 4: ``symswim group steer problems/groups/A_pair.toml --targets=20,-20`` with the
defaults (``--method auto``) completes, verified, and its wall time on this machine.

Runs the command as a user would (a subprocess, ``--json``), checks that the method is the
phases and that the end points were verified by simulation within the targets' tolerance, and
writes the JSON with the wall time added to ``results/group/steer_pm20_default.json``.

    python bench/bench_group_steer_default.py
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "results" / "group" / "steer_pm20_default.json"


def main() -> int:
    t0 = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "symswim", "group", "steer", "A_pair",
                          "--targets=20,-20", "--json"], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if run.returncode != 0:
        print(f"group steer failed ({run.returncode}): {run.stderr.strip()}")
        return 1
    d = json.loads(run.stdout)
    d["wall_time_s"] = wall
    OUT.write_text(json.dumps(d, indent=1) + "\n")
    ok = d["method"] == "phases" and d["verified"]
    print(f"method {d['method']}, verified {d['verified']}, T = {d['T']:.1f}, x_final = "
          f"{[round(x, 3) for x in d['x_final']]}, wall {wall:.1f} s -> {OUT}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
