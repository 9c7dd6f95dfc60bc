"""Issue 14 item 4: the ``Examples`` sections of the docstrings run, one test per module.

Every module of the package is discovered with :func:`pkgutil.walk_packages` (so a new module is
checked without editing this file) and its doctests run with ``ELLIPSIS | NORMALIZE_WHITESPACE``;
a module without examples passes trivially. The examples run under the suite's
``filterwarnings = error``, so an example that warns fails. They are meant to be cheap (no chart
compilation beyond one swimmer, no long integrations): the whole file stays well under a minute.
"""

from __future__ import annotations

import doctest
import importlib
import io
import json
import os
import pathlib
import pkgutil
import subprocess
import sys
import types

import pytest

import symswim

#: Modules not imported here: ``__main__`` runs the command line on import.
SKIP = {"symswim.__main__"}

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _module_names() -> list[str]:
    names = ["symswim"]
    for info in pkgutil.walk_packages(symswim.__path__, prefix="symswim."):
        if info.name not in SKIP:
            names.append(info.name)
    return sorted(names)


MODULES = _module_names()


def test_discovery_finds_the_package():
    """The walk reaches the subpackages (a broken walk would make every case below vacuous)."""
    for name in ("symswim.equilibria", "symswim.swimmer", "symswim.commands.core",
                 "symswim.plotting.regimes", "symswim.explore.server"):
        assert name in MODULES


def test_examples_exist():
    """The documented modules do carry examples (so the per-module cases test something)."""
    finder = doctest.DocTestFinder(exclude_empty=True)
    counted = {name: sum(len(t.examples) for t in finder.find(importlib.import_module(name)))
               for name in ("symswim.equilibria", "symswim.swimmer", "symswim.invariants")}
    assert all(n > 0 for n in counted.values()), counted


def _run_doctests(module) -> tuple[int, int, str]:
    """(failed, attempted, report) of the doctests of ``module``."""
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    out = io.StringIO()
    for test in finder.find(module, module.__name__):
        runner.run(test, out=out.write)
    result = runner.summarize(verbose=False)
    return result.failed, result.attempted, out.getvalue()


@pytest.mark.parametrize("name", MODULES)
def test_module_doctests(name):
    failed, attempted, report = _run_doctests(importlib.import_module(name))
    assert failed == 0, f"{failed} of {attempted} examples failed:\n{report}"


def _fake_module(doc: str) -> types.ModuleType:
    module = types.ModuleType("fake")
    module.__doc__ = doc
    return module


def test_the_runner_can_fail():
    """The checker above reports a wrong output and an example that warns (the suite's
    ``filterwarnings = error``), and accepts ELLIPSIS and reflowed whitespace."""
    assert _run_doctests(_fake_module(">>> 1 + 1\n3\n"))[0] == 1
    assert _run_doctests(_fake_module(
        ">>> import warnings\n>>> warnings.warn('w')\n"))[0] == 1
    assert _run_doctests(_fake_module(
        ">>> list(range(30))\n[0, 1, ...,\n   29]\n")) == (0, 1, "")


_IMPORT_EXPLORER = """
import importlib, json, pkgutil, threading
import psutil
import symswim.explore as pkg
names = [i.name for i in pkgutil.walk_packages(pkg.__path__, prefix="symswim.explore.")]
for name in names:
    importlib.import_module(name)
listening = [c.laddr.port for c in psutil.Process().net_connections(kind="tcp")
             if c.status == psutil.CONN_LISTEN]
threads = [t.name for t in threading.enumerate()
           if t is not threading.main_thread() and not t.daemon]
print(json.dumps({"modules": names, "listening": listening, "threads": threads}))
"""


def test_explore_imports_start_no_server():
    """Importing every explorer module (layout, callbacks, server) in a fresh interpreter opens no
    listening socket and leaves no thread that would keep the process serving: the server starts
    only in :func:`symswim.explore.server.serve`."""
    pytest.importorskip("psutil")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(pathlib.Path(symswim.__file__).parent.parent), os.environ.get("PYTHONPATH", "")]))
    run = subprocess.run([sys.executable, "-c", _IMPORT_EXPLORER], capture_output=True,
                         text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    found = json.loads(run.stdout.strip().splitlines()[-1])
    assert "symswim.explore.server" in found["modules"]
    assert found["listening"] == []
    assert found["threads"] == []
