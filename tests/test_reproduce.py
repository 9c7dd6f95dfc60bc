"""`symswim reproduce --quick` regenerates every item; `symswim check` verifies the paper."""

import json

import pytest

from symswim.checks import CHECKS, run_checks
from symswim.cli import main
from symswim.reproduce import ITEMS


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    code = main(["reproduce", "--quick", "--out", str(out)])
    return code, out


@pytest.mark.slow
def test_quick_reproduce_makes_every_item(quick_run, capsys):
    code, out = quick_run
    assert code == 0
    report = (out / "REPORT.md").read_text()
    for name, (title, _) in ITEMS.items():
        assert title.replace("|", "\\|") in report, name
    assert "FAILED" not in report
    for line in report.splitlines():
        if line.startswith("| ") and "](" in line:
            for target in [p.split(")")[0] for p in line.split("](")[1:]]:
                assert (out / target).stat().st_size > 0, target


@pytest.mark.slow
def test_derivation_checks_file(quick_run):
    _, out = quick_run
    entries = json.loads((out / "derivation_checks.json").read_text())
    assert [e["id"] for e in entries] == list(CHECKS)
    for e in entries:
        assert set(e) == {"id", "equation", "status", "detail"}
        assert e["status"] in ("verified", "erratum"), e
    errata = {e["id"] for e in entries if e["status"] == "erratum"}
    # the errata found while building the core and regimes issues
    assert {"theta-polynomial", "table-material-parameters-B",
            "table-material-parameters-signs"} <= errata


@pytest.mark.slow  # uses the quick reproduce run
def test_report_claims_the_key_numbers(quick_run):
    _, out = quick_run
    report = (out / "REPORT.md").read_text()
    assert "| 4.1 | range of A: Ma max, cos psi | 0.0333, [-0.1669, 0.1736] | 0.0333, " \
           "[-0.1669, 0.1736] | yes |" in report
    assert "B at (0.2198, -0.3989) | regime 2/4 | 2/4 | yes" in report


def test_checks_fail_loudly_not_silently(monkeypatch):
    """A check that raises is reported as failed (not verified, not fatal): a broken check is
    registered for the duration of this test and run alone, next to a working one."""
    from symswim import checks

    def broken(ctx):
        raise RuntimeError("deliberately broken")

    monkeypatch.setitem(checks.CHECKS, "broken-for-test", ("none", broken))
    res = run_checks(quick=True, only={"broken-for-test", "theta-polynomial"})
    by_id = {c.id: c for c in res}
    assert by_id["broken-for-test"].status == "failed"
    assert "RuntimeError: deliberately broken" in by_id["broken-for-test"].detail
    assert by_id["theta-polynomial"].status == "erratum"


def test_reproduce_rejects_unknown_items(capsys, tmp_path):
    code = main(["reproduce", "--only", "nosuch", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "unknown item" in err and err.count("\n") == 1


def test_check_command_json(capsys, monkeypatch):
    """The command's JSON contract on two checks (every check runs in the reproduce fixture
    above, whose derivation_checks.json is tested entry by entry)."""
    from symswim import checks

    keep = {k: v for k, v in checks.CHECKS.items() if k in ("theta-polynomial", "twin-symmetry")}
    assert len(keep) == 2
    monkeypatch.setattr(checks, "CHECKS", keep)
    code = main(["check", "--quick", "--json"])
    assert code == 0
    entries = json.loads(capsys.readouterr().out)
    assert [e["id"] for e in entries] == list(keep)
    assert all(set(e) == {"id", "equation", "status", "detail"} for e in entries)


def test_parallel_items_give_the_serial_claims(tmp_path):
    """``--jobs 2`` runs the items in spawned workers: the same claims, in the same order, as
    one process (two cheap items)."""
    from symswim.reproduce import reproduce

    names = ["table-material-parameters", "self-intersections"]
    one = reproduce(tmp_path / "one", only=names, quick=True, jobs=1)
    two = reproduce(tmp_path / "two", only=names, quick=True, jobs=2)
    assert [r.name for r in two.items] == names and two.ok
    assert one.claims == two.claims and len(one.claims) > 0
    for r in two.items:
        assert all(p.exists() and p.stat().st_size > 0 for p in r.outputs)


def test_reproduce_jobs_is_checked(tmp_path, capsys):
    code = main(["reproduce", "--quick", "--jobs=0", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "--jobs" in err and err.count("\n") == 1


def test_the_long_items_started_first_are_items():
    """The pool's start order names real items (a misspelt name would silently start late)."""
    from symswim import reproduce as rp

    for quick, names in rp._LONG_FIRST.items():
        assert set(names) <= set(rp.ITEMS) | {"checks"}, quick
        assert len(set(names)) == len(names)


def test_pool_workers_run_one_blas_thread(monkeypatch):
    """The pool's initializer (reproduce._init_worker) gives a worker one BLAS thread: the
    variables for the libraries loaded later, threadpoolctl for numpy's; a user's own setting
    is left alone."""
    import os

    from threadpoolctl import threadpool_info

    from symswim import reproduce as rp

    for k in rp._WORKER_THREADS:
        monkeypatch.delenv(k, raising=False)
    rp._init_worker()
    assert all(os.environ[k] == "1" for k in rp._WORKER_THREADS)
    blas = [i for i in threadpool_info() if i["user_api"] == "blas"]
    assert blas and all(i["num_threads"] == 1 for i in blas)
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")
    monkeypatch.delenv("OMP_NUM_THREADS")
    rp._init_worker()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "3" and "OMP_NUM_THREADS" not in os.environ
