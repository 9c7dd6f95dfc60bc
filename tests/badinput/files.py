"""Bad input of files, devices and sweeps (issue 32, helper "hardb").

Inputs are regular files within the input limit (``symswim.files.read_bytes``): a FIFO, a
device or a folder is refused at once, never read (a FIFO blocked the open forever,
``/dev/zero`` grew the process by 1 GB/s). Outputs are regular files or new names
(``symswim.files.check_special``): a device, a FIFO, a socket or a symbolic link is refused,
never written through nor replaced. A sweep's folder belongs to one specification; a sweep
that would not fit or finish is refused up front with the key that lowers it; a scheduler
address is ``tcp://HOST:PORT`` or ``tls://HOST:PORT``.

The memory refusals hold on any machine: every request is terabytes or more. The input-limit
refusal of a large file (``SYMSWIM_INPUT_LIMIT``) and the explorer's cases are in
``tests/test_files.py`` and ``tests/test_explore.py``; the sweep's own cases, with their
timings, in ``tests/test_sweep.py``.
"""

from __future__ import annotations

import json
import os

_SPEC_OK = '[random]\ncount = 2\n'


def _helix(n: int, m: int) -> str:
    xs = "[" + ", ".join(str(1.0 + 1e-4 * i) for i in range(n)) + "]"
    rs = "[" + ", ".join(str(0.05 + 1e-4 * i) for i in range(m)) + "]"
    return (f"[helix]\npitch = {xs}\nhelix_radius = {xs}\narc_length = {xs}\n"
            f"section_radius = {rs}\n")


_SPECS = {
    "sweep_ok.toml": _SPEC_OK,
    "sweep_1e9.toml": "[random]\ncount = 1000000000\n",
    "sweep_helix.toml": _helix(1000, 10),
    "sweep_grid.toml": '[clusters]\nangle_deg = [90.0]\n[magnetisation]\nmode = "grid"\n'
                       'n = 100000000000\n',
    "sweep_beads.toml": "[clusters]\nangle_deg = [90.0]\nbeads = [1000000]\n",
    "sweep_robust.toml": "[clusters]\nangle_deg = [90.0]\n[record]\nrobustness_deg = 5.0\n"
                         "robustness_samples = 100000000\n",
    "sweep_share.toml": "[clusters]\nangle_deg = [90.0]\n[record]\n"
                        "share_grid = [100000, 100000]\n",
    "sweep_nested.toml": "x = " + "[" * 100000 + "]" * 100000 + "\n",
    "sweep_digits.toml": "x = " + "9" * 5000 + "\n",
}


def make_files(d):
    """A FIFO, a symlink at an output name, a symlinked folder, the sweep specifications and a
    results folder claimed by another specification."""
    os.mkfifo(d / "fifo.toml")
    os.mkfifo(d / "fifo.png")
    os.mkfifo(d / "fifo.csv")
    (d / "link.npz").symlink_to(d / "victim.npz")
    (d / "realdir").mkdir()
    (d / "linkdir").symlink_to(d / "realdir")
    for name, text in _SPECS.items():
        (d / name).write_text(text, encoding="utf-8")
    (d / "claimed").mkdir()
    (d / "claimed" / "_sweep-spec.json").write_text(
        json.dumps({"spec_digest": "0123456789abcdef", "name": "another study"}))


_SWEEP = ["sweep", "{d}/sweep_ok.toml", "--out", "{d}/sweep_out"]

CASES = [
    # inputs: a regular file only (no blocking open of a FIFO, no device read whole)
    (["optimise", "driving", "{d}/phys.toml", "--rig=/dev/zero"],
     "cannot read rig file '/dev/zero': it is a character device, not a regular file"),
    (["optimise", "driving", "{d}/phys.toml", "--rig={d}/fifo.toml"],
     "it is a FIFO (named pipe), not a regular file"),
    (["group", "map", "{d}/fifo.toml"], "it is a FIFO (named pipe), not a regular file"),
    # a protocol to replay: the same promise (a FIFO blocked forever, /dev/zero grew memory)
    (["protocol", "simulate", "{d}/fifo.csv", "{d}/phys.toml"],
     "fifo.csv': it is a FIFO (named pipe), not a regular file"),
    (["protocol", "simulate", "/dev/zero", "{d}/phys.toml"],
     "cannot read protocol '/dev/zero': it is a character device, not a regular file"),
    (["sweep", "{d}/fifo.toml", "--out", "{d}/sweep_out"], "it is a FIFO (named pipe)"),
    (["sweep", "/dev/zero", "--out", "{d}/sweep_out"], "it is a character device"),
    # outputs: a regular file or a new name (never a device, FIFO, socket or link)
    (["regimes", "A", "--n-Ma=4", "--n-cos-psi=4", "--npz=/dev/stdout"],
     "cannot write --npz '/dev/stdout': it is a symbolic link"),
    (["hydro", "beads", "--three-bead=90", "--panels=64", "--out=/dev/null"],
     "it is a character device; symswim writes only to a regular file or a new name"),
    (["regimes", "A", "--n-Ma=4", "--n-cos-psi=4", "--plot={d}/fifo.png"],
     "it is a FIFO (named pipe)"),
    (["regimes", "A", "--n-Ma=4", "--n-cos-psi=4", "--npz={d}/link.npz"],
     "it is a symbolic link; symswim writes no output through a link nor replaces one"),
    (["sweep", "{d}/sweep_ok.toml", "--out", "{d}/linkdir"], "it is a symbolic link"),
    # a sweep's folder belongs to one specification
    (["sweep", "{d}/sweep_ok.toml", "--out", "{d}/claimed"],
     "holds the sweep of another specification ('another study'"),
    # costs refused up front, with the key that lowers them
    (["sweep", "{d}/sweep_1e9.toml", "--out", "{d}/sweep_out"], "lower [random] count"),
    (["sweep", "{d}/sweep_helix.toml", "--out", "{d}/sweep_out"],
     "a sweep of 1e+10 designs needs about 1e+04 GB"),
    (["sweep", "{d}/sweep_grid.toml", "--out", "{d}/sweep_out"],
     "a magnetisation grid of 1e+11 directions needs about 1.84e+04 GB"),
    (["sweep", "{d}/sweep_beads.toml", "--out", "{d}/sweep_out"], "lower [clusters] beads"),
    (["sweep", "{d}/sweep_robust.toml", "--out", "{d}/sweep_out"],
     "lower [record] robustness_samples"),
    (["sweep", "{d}/sweep_share.toml", "--out", "{d}/sweep_out"], "lower [record] share_grid"),
    # TOML bombs in a specification
    (["sweep", "{d}/sweep_nested.toml", "--out", "{d}/sweep_out"],
     "invalid TOML: nested too deeply for the parser"),
    (["sweep", "{d}/sweep_digits.toml", "--out", "{d}/sweep_out"],
     "invalid TOML: Exceeds the limit (4300 digits)"),
] + [(_SWEEP + ["--scheduler", a], "--scheduler must be tcp://HOST:PORT or tls://HOST:PORT")
     for a in ("garbage", "tcp://", "", "http://127.0.0.1:8786", "file:///etc/passwd",
               "inproc://x", "ucx://127.0.0.1:1")]
