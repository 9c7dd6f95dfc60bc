"""Issue 13: output files are checked before the work, written atomically through exclusively
created temporaries (never through a planted symlink), keep the user's umask, and an
interrupted run leaves no partial output."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from symswim.cli import main
from symswim.errors import InputError
from symswim.files import atomic_path, atomic_write_text, check_output


def _plant(folder, names, victim):
    for n in names:
        (folder / n).symlink_to(victim)


def test_no_write_follows_a_planted_symlink(tmp_path, capsys):
    """Symlinks at every temporary name earlier versions used (``.NAME.tmp``,
    ``.STEM.tmp.SUFFIX``) and at the probe's prefix must not be followed."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "out"
    out.mkdir()
    _plant(out, [".r.npz.tmp", ".r.tmp.npz", ".r.png.tmp", ".r.tmp.png", ".REPORT.md.tmp",
                 ".symswim-probe.", ".r.npz."], victim)
    code = main(["regimes", "A", "--n-Ma=12", "--n-cos-psi=10", "--npz", str(out / "r.npz"),
                 "--plot", str(out / "r.png")])
    assert code == 0, capsys.readouterr().err
    assert victim.read_text() == "precious"
    assert (out / "r.npz").is_file() and not (out / "r.npz").is_symlink()
    assert np.load(out / "r.npz")["count"].shape == (10, 12)
    leftovers = [p.name for p in out.iterdir() if p.name.startswith(".")
                 and not p.is_symlink()]
    assert leftovers == []


def test_final_file_keeps_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        p = atomic_write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert (p.stat().st_mode & 0o777) == 0o640


def test_failed_write_keeps_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "keep.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


@pytest.mark.parametrize("path, kind, fragment", [
    ("{d}/missing/x.npz", "npz", "does not exist"),
    ("{d}/x.txt", "npz", "must end in .npz"),
    ("{d}/x.bmpx", "figure", "figure format"),
    ("{d}/x", "figure", "got none"),
    ("{d}", "file", "it is a folder"),
    ("{d}/file.txt", "dir", "it is a file"),
])
def test_check_output_rejects(tmp_path, path, kind, fragment):
    (tmp_path / "file.txt").write_text("")
    with pytest.raises(InputError, match=fragment):
        check_output(path.format(d=tmp_path), kind)


def test_check_output_accepts_a_new_folder_tree(tmp_path):
    assert check_output(tmp_path / "a" / "b", "dir") == tmp_path / "a" / "b"
    assert not (tmp_path / "a").exists()  # checking creates nothing


def test_outputs_are_checked_before_the_work(tmp_path, capsys):
    t = time.perf_counter()
    code = main(["regimes", "A", "--n-Ma=2000", "--n-cos-psi=2000",
                 "--npz", str(tmp_path / "no" / "r.npz")])
    err = capsys.readouterr().err
    assert code == 2 and "does not exist" in err and err.count("\n") == 1
    assert time.perf_counter() - t < 5  # refused before a 4e6-point diagram was computed


def test_interrupted_run_leaves_no_partial_output(tmp_path):
    out = tmp_path / "r.npz"
    p = subprocess.Popen([sys.executable, "-m", "symswim", "regimes", "A", "--n-Ma=1500",
                          "--n-cos-psi=1500", "--npz", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path)
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode != 0, "the run ended before it was interrupted: make it longer"
    assert not out.exists()
    assert [q.name for q in tmp_path.iterdir()] == []


def test_an_input_named_like_an_output_is_not_checked_as_one():
    """``protocol simulate P.csv`` reads P.csv: a read-only folder must not refuse it (the
    output check is skipped for that positional)."""
    from symswim.cli import build_parser, check_outputs

    args = build_parser().parse_args(["protocol", "simulate", "/proc/none.csv", "A"])
    check_outputs(args)  # /proc accepts no new file: would raise if checked as an output


def test_a_failing_plot_does_not_lose_the_printed_result(tmp_path, capsys, monkeypatch):
    """Issue 13: the figure is written after the result is printed (``commands._common.defer``),
    so a write that fails late (disk full) costs one error line, not the ``--json`` output."""
    import json

    import symswim.plotting.dynamics as pd

    def disk_full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pd, "plot_trajectory", disk_full)
    code = main(["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=5",
                 "--json", "--plot", str(tmp_path / "t.png")])
    out, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "No space left" in err, err
    assert "printed above" in err
    assert json.loads(out)["q_final"]  # the result was printed before the write failed


def _phys_A(tmp_path):
    from importlib.resources import files

    text = (files("symswim.problems") / "swimmers" / "A.toml").read_text()
    f = tmp_path / "physA.toml"
    f.write_text(text + '\n[physical]\nlength = "5 um"\nmoment = 1e-12\n')
    return f


_WRITERS = {
    "regimes --npz": (["regimes", "A", "--n-Ma=8", "--n-cos-psi=6", "--npz", "{o}"], "r.npz"),
    "regimes --plot": (["regimes", "A", "--n-Ma=8", "--n-cos-psi=6", "--no-curves",
                        "--plot", "{o}"], "r.png"),
    "simulate --plot": (["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1",
                         "--t-end=5", "--plot", "{o}"], "s.svg"),
    "protocol --out": (["protocol", "constant", "{phys}", "--field=1mT", "--frequency=1Hz",
                        "--cos-psi=0", "--duration=0.5s", "--sample-rate=100Hz", "--out", "{o}"],
                       "p.csv"),
    "hydro --out": (["hydro", "beads", "--three-bead=90", "--panels=200", "--max-panels=400",
                     "--tolerance=10", "--out", "{o}"], "b.toml"),
}


@pytest.mark.parametrize("name", list(_WRITERS))
def test_every_writer_refuses_a_symlinked_output_without_touching_its_target(
        tmp_path, capsys, name):
    """Issue 32: an output path that is itself a symlink is neither written through nor
    replaced (replacing ``/dev/stdout``, a link, broke a system): one line, exit 2, the link and
    its target as they were. Symlinks planted at the temporary names of earlier versions are
    never followed: with the link gone, the output is written beside them."""
    argv, fname = _WRITERS[name]
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "out"
    out.mkdir()
    target = out / fname
    stem, suffix = target.stem, target.suffix
    _plant(out, [fname, f".{fname}.tmp", f".{stem}.tmp{suffix}"], victim)
    argv = [a.format(o=target, phys=_phys_A(tmp_path)) for a in argv]
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "it is a symbolic link" in err, err
    assert victim.read_text() == "precious" and target.is_symlink()
    target.unlink()
    code = main(argv)
    assert code == 0, capsys.readouterr().err
    assert victim.read_text() == "precious"
    assert target.is_file() and not target.is_symlink() and target.stat().st_size > 0
    stray = [p.name for p in out.iterdir() if p.name.startswith(".") and not p.is_symlink()]
    assert stray == []


def test_mesh_writers_are_atomic(tmp_path):
    """``shapes.write_obj``/``write_stl`` go through the atomic writer as well: a link at the
    target is refused (issue 32), never followed."""
    from symswim.shapes import read_mesh, write_obj, write_stl

    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    for name, writer in (("m.obj", write_obj), ("m.stl", write_stl)):
        (tmp_path / name).symlink_to(victim)
        with pytest.raises(InputError, match="symbolic link"):
            writer(tmp_path / name, v, f)
        assert victim.read_text() == "precious" and (tmp_path / name).is_symlink()
        (tmp_path / name).unlink()
        writer(tmp_path / name, v, f)
        assert read_mesh(tmp_path / name).faces.shape == (4, 3)


def test_save_npz_round_trip_without_temporaries(tmp_path):
    from symswim.files import save_npz

    target = save_npz(tmp_path / "grid.npz", Ma=np.linspace(0, 1, 5), count=np.arange(5))
    assert [p.name for p in tmp_path.iterdir()] == ["grid.npz"]
    z = np.load(target)
    assert z["count"].tolist() == [0, 1, 2, 3, 4] and z["Ma"][-1] == 1.0


def test_jsonable_converts_numpy_and_non_finite_values():
    import json

    from symswim.files import jsonable

    obj = {"a": np.array([[1.5, np.inf]]), "b": (np.int32(2), np.float64(np.nan)),
           "c": [np.bool_(False), "text", None]}
    out = jsonable(obj)
    assert out == {"a": [[1.5, None]], "b": [2, None], "c": [False, "text", None]}
    json.dumps(out, allow_nan=False)  # plain JSON: would raise on a NaN or a numpy type


# --- issue 32: inputs are regular files of bounded size; outputs regular files or new names ---

def _fifo(tmp_path):
    f = tmp_path / "pipe.toml"
    os.mkfifo(f)
    return f


def _in_thread(fn, seconds=10.0):
    """``fn()``'s exception (or result) within ``seconds``; a blocked call fails the test."""
    import threading

    box = {}

    def run():
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            box["error"] = exc
    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), "the call blocked"
    return box


def test_a_fifo_is_refused_without_blocking(tmp_path):
    """A FIFO with no writer blocked ``open()`` forever (``--rig=FIFO``)."""
    from symswim.files import read_text

    box = _in_thread(lambda: read_text(_fifo(tmp_path), "rig file"))
    assert isinstance(box.get("error"), InputError)
    assert "it is a FIFO (named pipe), not a regular file" in str(box["error"])


@pytest.mark.parametrize("path, kind", [("/dev/zero", "a character device"),
                                        ("/dev/null", "a character device"),
                                        ("{d}", "a folder")])
def test_devices_and_folders_are_not_read(tmp_path, path, kind):
    """``/dev/zero`` grew a read by 1 GB/s until MemoryError; ``/dev/null`` is an empty
    'file' that is no file."""
    from symswim.files import read_bytes

    with pytest.raises(InputError, match=f"it is {kind}, not a regular file"):
        read_bytes(path.format(d=tmp_path), "protocol")


def test_the_input_limit_refuses_a_large_file_before_reading_it(tmp_path, monkeypatch):
    from symswim.files import INPUT_LIMIT_DEFAULT, input_limit, read_text

    f = tmp_path / "p.csv"
    f.write_text("t_s,Bx_T,By_T,Bz_T\n" + "0.0,0.0,0.0,0.001\n" * 100)
    assert input_limit() == INPUT_LIMIT_DEFAULT == 100_000_000
    assert read_text(f).count("\n") == 101
    monkeypatch.setenv("SYMSWIM_INPUT_LIMIT", "1000")
    with pytest.raises(InputError, match="larger than the input limit of 0.001 MB "
                                         r"\(SYMSWIM_INPUT_LIMIT, in bytes, raises it\)"):
        read_text(f, "protocol")
    assert read_text(f, max_bytes=10**6).count("\n") == 101  # an explicit limit wins
    for bad in ("lots", "-5", "0", "nan", "inf"):
        monkeypatch.setenv("SYMSWIM_INPUT_LIMIT", bad)
        with pytest.raises(InputError, match="SYMSWIM_INPUT_LIMIT must be a positive number"):
            read_text(f)


def test_a_file_that_grows_past_the_limit_is_refused(monkeypatch):
    """A regular file whose size the file system does not report (``/proc`` says 0) is read to
    at most the limit plus one byte, then refused."""
    from symswim.files import read_bytes

    path = "/proc/self/maps"
    if not os.path.exists(path):  # pragma: no cover - not Linux
        pytest.skip("needs /proc")
    assert os.stat(path).st_size == 0
    with pytest.raises(InputError, match="larger than the input limit"):
        read_bytes(path, max_bytes=10)
    assert len(read_bytes(path, max_bytes=10**7)) > 10


def test_read_text_keeps_universal_newlines(tmp_path):
    """As ``Path.read_text`` did before it read through ``read_bytes``."""
    from symswim.files import read_text

    f = tmp_path / "crlf.toml"
    f.write_bytes(b'a = 1\r\nb = 2\rc = 3\n')
    assert read_text(f) == "a = 1\nb = 2\nc = 3\n"


def _special(tmp_path):
    import socket

    fifo = _fifo(tmp_path)
    sock_path = tmp_path / "s.sock"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "new-target.json")  # dangling: replacing it was the old way
    return sock, {"/dev/null": "a character device", "/dev/stdout": "a symbolic link",
                  str(fifo): "a FIFO", str(sock_path): "a socket", str(link): "a symbolic link"}


def test_outputs_are_regular_files_or_new_names(tmp_path):
    """``--out /dev/stdout`` as root replaced the system's ``/dev/stdout`` link by a regular
    file: every kind of output refuses a device, FIFO, socket or link, at the check and at the
    write, and touches nothing."""
    sock, cases = _special(tmp_path)
    try:
        for path, kind in cases.items():
            if not os.path.lexists(path):  # pragma: no cover - /dev/stdout on some systems
                continue
            for k in ("file", "figure", "npz"):  # before the suffix checks
                with pytest.raises(InputError, match=f"it is {kind}"):
                    check_output(path, k, option="--out")
            with pytest.raises(InputError, match=f"it is {kind}"):
                atomic_write_text(path, "x")
    finally:
        sock.close()
    assert (tmp_path / "link.json").is_symlink() and not (tmp_path / "new-target.json").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_symlinked_folder_is_not_an_output_folder(tmp_path):
    """``symswim sweep --out LINK`` wrote through a symlinked folder."""
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real)
    with pytest.raises(InputError, match="it is a symbolic link"):
        check_output(tmp_path / "link", "dir", option="--out")
    assert check_output(real, "dir") == real
    assert check_output(tmp_path / "link" / "new", "dir") == tmp_path / "link" / "new"


def test_a_protocol_over_the_input_limit_is_refused_by_the_cli(tmp_path, monkeypatch, capsys):
    """Issue 32: a 10^7-row protocol (379 MB) was read whole (5.4 GB); now ``protocol
    simulate`` reads through ``files.read_text`` and refuses a file over the limit (lowered
    here to 1000 bytes so that the test file stays small)."""
    from symswim.cli import main

    f = tmp_path / "big.csv"
    f.write_text("t_s,Bx_T,By_T,Bz_T\n" + "0.0,0.0,0.0,0.001\n" * 100)
    monkeypatch.setenv("SYMSWIM_INPUT_LIMIT", "1000")
    assert main(["protocol", "simulate", str(f), "A"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "larger than the input limit" in err, err
