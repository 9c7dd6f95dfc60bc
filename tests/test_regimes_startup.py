"""Issue 14 item 7: ``symswim regimes --npz`` does only what is asked and starts fast. The CLI
imports only the module of the command given (the parser of that command is the same as in
the full parser), the npz path loads no plotting, SciPy, load model or other command, and the
diagram computed in chunks equals the one computed in one piece."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import symswim
from symswim import regimes as R
from symswim.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]


def _subparsers(parser):
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))


def _full_commands():
    return sorted(_subparsers(build_parser()).choices)


@pytest.mark.parametrize("name", _full_commands())
def test_lean_parser_of_each_command_equals_the_full_one(name):
    full = _subparsers(build_parser()).choices[name]
    lean = _subparsers(build_parser([name, "--help"])).choices[name]
    assert lean.format_help() == full.format_help()


def test_lean_parser_registers_one_module_and_falls_back_otherwise():
    lean = _subparsers(build_parser(["regimes", "A"])).choices
    assert sorted(lean) == ["chart", "regimes"]  # both commands of commands/regimes.py
    everything = _full_commands()
    assert len(everything) > 10
    for argv in ([], ["--version"], ["chart", "A"], ["invariants", "A"], ["core"], ["nope"]):
        # no command, an option, a command of another module, a module without such command
        assert sorted(_subparsers(build_parser(argv)).choices) == everything, argv
    help_text = build_parser(["--help"]).format_help()
    assert all(name in help_text for name in everything)


def test_regimes_npz_imports_only_what_it_needs(tmp_path):
    npz = tmp_path / "r.npz"
    code = ("import json, sys\nfrom symswim.cli import main\n"
            f"code = main(['regimes', 'A', '--n-Ma', '12', '--n-cos-psi', '9', '--npz', "
            f"{str(npz)!r}])\n"
            "print(json.dumps([code, sorted(sys.modules)]))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    rc, modules = json.loads(out.stdout.splitlines()[-1])
    assert rc == 0
    commands = [m for m in modules if m.startswith("symswim.commands.")]
    assert commands == ["symswim.commands._common", "symswim.commands._gravity",
                        "symswim.commands.regimes"]
    for heavy in ("matplotlib", "scipy", "symswim.loads", "symswim.plotting", "pyarrow",
                  "distributed"):
        assert not any(m == heavy or m.startswith(heavy + ".") for m in modules), heavy
    z = np.load(npz)
    direct = R.regime_diagram(symswim.load_swimmer("A"), z["Ma"], z["cos_psi"])
    assert z["count"].shape == (9, 12)
    assert np.array_equal(z["count"], direct.count)
    assert np.array_equal(z["stable_count"], direct.stable_count)


def test_chunked_diagram_equals_the_one_piece_diagram(monkeypatch):
    chart = R.as_chart(symswim.load_swimmer("A"))
    Ma = np.linspace(0.0, 0.035, 37)
    cp = np.linspace(-0.2, 0.2, 23)
    monkeypatch.setattr(R, "_CHUNK_POINTS", 10**9)
    whole = R.regime_diagram(chart, Ma, cp)
    monkeypatch.setattr(R, "_CHUNK_POINTS", 80)  # two rows of 37 per chunk, a ragged last one
    parts = R.regime_diagram(chart, Ma, cp)
    assert np.array_equal(whole.count, parts.count)
    assert np.array_equal(whole.stable_count, parts.stable_count)
    assert len(whole.regimes) >= 3
