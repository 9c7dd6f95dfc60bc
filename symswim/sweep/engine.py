"""The Dask engine of a sweep: chunks of designs sent to a ``dask.distributed`` cluster
(:func:`run_sweep`), each completed chunk written as it arrives, a re-run resuming from the
store (:func:`pending`); :class:`WarmUp` builds the per-process Functions on every worker.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..errors import InputError
from ..files import check_special
from ..progress import check, scaled
from . import analysis
from .analysis import drive
from .evaluate import ResourceFailure, evaluate_design
from .spec import SweepSpec, expand, spec_digest
from .store import claim, done_ids, write_chunk

__all__ = ["warm_up", "WarmUp", "run_chunk", "SweepResult", "pending", "run_sweep",
           "scheduler_address", "prepare_out"]

_ADDRESS = re.compile(r"(?:(tcp|tls)://)?([A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?):(\d{1,5})")


def scheduler_address(text: str) -> str:
    """A Dask scheduler's address, ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` (``HOST:PORT``
    means tcp), normalised; anything else (another protocol, no host or port, a path) is a
    one-line :class:`~symswim.errors.InputError`.

    Examples
    --------
    >>> scheduler_address("127.0.0.1:8786")
    'tcp://127.0.0.1:8786'
    >>> scheduler_address("file:///etc/passwd")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --scheduler must be tcp://HOST:PORT or tls://HOST:PORT ...
    """
    m = _ADDRESS.fullmatch(text) if isinstance(text, str) else None
    if m is None or not 1 <= int(m.group(3)) <= 65535:
        raise InputError(f"--scheduler must be tcp://HOST:PORT or tls://HOST:PORT (the address "
                         f"of a Dask scheduler), got {text!r}")
    return f"{m.group(1) or 'tcp'}://{m.group(2)}:{int(m.group(3))}"


def warm_up() -> float:
    """Import the numerical modules and build the per-process parametric chart Functions and
    driving solver (:func:`~symswim.chart.parametric_functions`,
    :func:`~symswim.optimise.parametric_driving_solver`), then run one driving optimisation
    on swimmer A so that the mapped Functions of the usual grid sizes exist: the first task of
    a worker does not pay for them. Returns the seconds spent. Run on every worker by
    :class:`WarmUp`.

    Examples
    --------
    >>> seconds = warm_up()   # builds the per-process Functions once; later calls reuse them
    >>> bool(warm_up() <= seconds + 1.0)
    True
    """
    t0 = time.perf_counter()
    from .. import equilibria, hydro, shapes  # noqa: F401 # deferred: timed by warm_up
    from ..optimise import parametric_driving_solver  # deferred: timed by warm_up
    from ..swimmer import load_swimmer  # deferred: timed by warm_up

    parametric_driving_solver()
    drive(analysis.design_chart(load_swimmer("A")), {"psi": "free", "margin": 0.0})
    return time.perf_counter() - t0


class WarmUp:
    """A Dask worker plugin running :func:`warm_up` when a worker starts or joins (the
    per-process state it creates lives in the worker, never in a task).

    Examples
    --------
    >>> plugin = WarmUp()
    >>> plugin.name
    'symswim-warm-up'
    >>> plugin.setup(worker=None)   # what a worker runs when it joins (here: this process)
    """
    name = "symswim-warm-up"

    def setup(self, worker):
        warm_up()

    def teardown(self, worker):
        pass


def run_chunk(designs: Sequence[Mapping]) -> list[dict]:
    """Evaluate a chunk of designs in this process (the Dask task): their rows, without the
    designs that failed for lack of resources (:class:`~symswim.sweep.evaluate.ResourceFailure`:
    not results; they stay pending and a re-run retries them).

    Examples
    --------
    >>> from symswim.sweep import expand, parse_spec
    >>> designs = expand(parse_spec({"random": {"count": 2, "seed": 0}}))
    >>> [r["design_id"] for r in run_chunk(designs)] == [d["design_id"] for d in designs]
    True
    """
    rows = []
    for d in designs:
        try:
            rows.append(evaluate_design(d))
        except ResourceFailure:
            continue
    return rows


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    success : bool
        Every design of the specification is stored (failed designs count: their row
        holds the error).
    message : str
    out : Path
    total, skipped, computed, failed_designs : int
        Designs in the spec, already stored before this run, stored by this run, stored with a
        non-empty ``error``.
    resource_failed : int
        Designs that failed for lack of resources (a ``MemoryError``, a full disk): not
        stored, so a re-run retries them.
    lost_chunks : int
        Chunks whose task failed in Dask after its retries (not stored; a re-run retries them).
    seconds : float
    workers : int
    stats : dict
        ``design_seconds_mean`` (worker time per design), ``rate`` (designs per second),
        ``chunk_size``.

    Examples
    --------
    The result of a sweep on a local cluster of two workers (not run here: it starts
    processes):

    >>> from symswim.sweep import parse_spec
    >>> res = run_sweep(parse_spec({"random": {"count": 4}}), "out", workers=2)  # doctest: +SKIP
    >>> res.success, res.total, res.computed, sorted(res.stats)  # doctest: +SKIP
    (True, 4, 4, ['chunk_size', 'design_seconds_mean', 'rate'])
    """
    success: bool
    message: str
    out: Path
    total: int
    skipped: int
    computed: int
    failed_designs: int
    resource_failed: int
    lost_chunks: int
    seconds: float
    workers: int
    stats: dict

    def as_dict(self):
        d = dataclasses.asdict(self)
        d["out"] = str(self.out)
        return d


def _chunks(designs, size):
    """Chunks of ``size`` designs of one family each, the families interleaved (round robin)
    so that a sweep stopped early has some of every family."""
    fams = {}
    for d in designs:
        fams.setdefault(d["family"], []).append(d)
    per = [[v[i:i + size] for i in range(0, len(v), size)] for v in fams.values()]
    out = []
    for k in range(max((len(p) for p in per), default=0)):
        out += [p[k] for p in per if k < len(p)]
    return out


def _prepare_out(out: Path) -> None:
    """Create the output folder, check that it is writable, delete the temporaries a killed
    client left."""
    check_special(out, f"--out {str(out)!r}", folder=True)  # no link, device, file
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".probe.{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"cannot write to {out}: {exc.strerror}") from None
    for stale in out.glob(".part-*.tmp"):  # left by a killed client
        stale.unlink(missing_ok=True)


def _connect(scheduler, workers):
    """A client on an existing scheduler (waiting up to 60 s for its first worker), or on a
    new :class:`~distributed.LocalCluster` of single-threaded worker processes."""
    from distributed import Client, LocalCluster

    if scheduler is None:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=":0", silence_logs=50)
        return Client(cluster)
    try:
        client = Client(scheduler_address(scheduler), timeout="20s")
    except (OSError, ValueError, TypeError) as exc:
        raise InputError(f"cannot connect to the Dask scheduler {scheduler}: "
                         f"{' '.join(str(exc).split())[:200]}") from None
    try:
        client.wait_for_workers(1, timeout=60)
    except TimeoutError:
        client.close()
        raise InputError(f"no Dask worker connected to {scheduler} within 60 s") from None
    return client


def _close(client) -> None:
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def _register_warm_up(client) -> None:
    try:
        from distributed import WorkerPlugin

        client.register_plugin(type("SymswimWarmUp", (WarmUp, WorkerPlugin), {})())
    except Exception:  # noqa: BLE001 - a warm-up is an optimisation, never fatal
        pass


def _gather_chunks(client, chunks, out: Path, retries: int, bar) -> dict:
    """Submit one task per chunk and write each completed chunk as it arrives, advancing
    ``bar`` (a :func:`symswim.progress.scaled` adapter counting designs) by its designs; the
    counts ``computed``, ``failed`` (designs with an error), ``lost`` (chunks whose task failed
    after its retries) and the summed worker ``seconds``."""
    from distributed import as_completed

    def submit(ch):
        return client.submit(run_chunk, ch, retries=retries, pure=False,
                             key=f"chunk-{ch[0]['design_id']}-{len(ch)}")
    queue = list(reversed(chunks))
    window = max(8, 4 * len(client.scheduler_info()["workers"]))  # tasks in flight
    sizes = {}
    running = as_completed()
    while queue and len(sizes) < window:
        ch = queue.pop()
        fut = submit(ch)
        sizes[fut.key] = len(ch)
        running.add(fut)
    tally = {"computed": 0, "failed": 0, "lost": 0, "resource": 0, "seconds": 0.0}
    for fut in running:
        n = sizes.pop(fut.key)
        if queue:  # keep the window full: a sweep of 10^5 chunks holds only these tasks
            ch = queue.pop()
            nxt = submit(ch)
            sizes[nxt.key] = len(ch)
            running.add(nxt)
        _tally(fut, n, out, tally, bar)
    return tally


def _tally(fut, n: int, out: Path, tally: dict, bar) -> None:
    """Store the rows of the completed chunk ``fut`` of ``n`` designs and count them."""
    try:
        rows = fut.result()
    except Exception:  # the task failed after its retries (e.g. KilledWorker)
        tally["lost"] += 1
        fut.release()
        return
    if rows:
        write_chunk(out, rows)
    tally["computed"] += len(rows)
    tally["resource"] += n - len(rows)
    tally["failed"] += sum(1 for r in rows if r["error"])
    tally["seconds"] += sum(r["seconds"] for r in rows)
    bar.advance(n)
    fut.release()


def pending(spec: SweepSpec, out) -> list[dict]:
    """The designs of ``spec`` not yet stored in ``out`` (what :func:`run_sweep` computes), in
    the order of :func:`expand`.

    Examples
    --------
    >>> from symswim.sweep import parse_spec
    >>> import tempfile
    >>> spec = parse_spec({"random": {"count": 3, "seed": 1}})
    >>> with tempfile.TemporaryDirectory() as d:
    ...     len(pending(spec, d))
    3
    """
    return _not_stored(expand(spec), out)


def prepare_out(spec: SweepSpec, out) -> list[dict]:
    """Create the results folder ``out``, claim it for ``spec`` (a folder belongs to one
    specification: :func:`symswim.sweep.store.claim`, refused with one line otherwise) and
    return the designs not yet stored there. :func:`run_sweep` does this first; the command
    calls it before it shows a progress bar.

    Examples
    --------
    >>> from symswim.sweep import parse_spec
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     n = len(prepare_out(parse_spec({"random": {"count": 3}}), d))
    ...     prepare_out(parse_spec({"random": {"count": 4}}), d)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --out ... holds the sweep of another specification ('sweep', ...
    >>> n
    3
    """
    return _claimed(spec, Path(out))[1]


def _claimed(spec: SweepSpec, out: Path):
    """``(designs, pending)`` of ``spec`` in ``out``, once the folder is made and claimed."""
    _prepare_out(out)
    designs = expand(spec)
    claim(out, spec_digest(spec), spec.name, {d["design_id"] for d in designs})
    return designs, _not_stored(designs, out)


def _not_stored(designs: list[dict], out) -> list[dict]:
    have = done_ids(out)
    return [d for d in designs if d["design_id"] not in have]


def run_sweep(spec: SweepSpec, out, *, workers: int | None = None, scheduler: str | None = None,
              progress=None, retries: int = 3, client=None) -> SweepResult:
    """Evaluate every design of ``spec`` not yet stored in ``out`` on a Dask cluster.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output folder (created); one ``part-*.parquet`` per completed chunk.
    workers : int, optional
        Worker processes of the local cluster (default: the machine's cores); one thread each.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``); then no local cluster.
    progress : symswim.progress.Progress, optional
        Advanced by its whole ``total`` as the designs of this run are stored (the shared
        protocol of :mod:`symswim.progress`; ``None``: silent). The command builds a
        ``Progress(len(pending(spec, out)), ..., show_rate=True)``, which then counts designs.
        A bool is refused with an :class:`~symswim.errors.InputError`.
    retries : int
        Dask retries of a chunk whose worker died.
    client : distributed.Client, optional
        Use this client (tests, notebooks).

    Returns
    -------
    SweepResult

    Examples
    --------
    A progress bar is built by the caller (``enabled=True`` forces it on a non-terminal); the
    sweep itself starts a cluster, so it is not run here:


    >>> from symswim.sweep import parse_spec
    >>> from symswim.progress import Progress
    >>> spec = parse_spec({"random": {"count": 8, "seed": 0}})
    >>> with Progress(len(pending(spec, "out")), "sweep", show_rate=True) as bar:
    ...     res = run_sweep(spec, "out", workers=2, progress=bar)  # doctest: +SKIP

    A bool is not a progress object (refused before any work):
    >>> run_sweep(spec, "out", progress=True)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: progress must be None or an object with total and ... not a bool...
    """
    check(progress)
    if scheduler is not None:
        scheduler = scheduler_address(scheduler)
    t0 = time.perf_counter()
    out = Path(out)
    designs, todo = _claimed(spec, out)
    chunks = _chunks(todo, spec.chunk_size)
    bar = scaled(progress, max(len(todo), 1))
    tally = {"computed": 0, "failed": 0, "lost": 0, "resource": 0, "seconds": 0.0}
    n_workers = 0
    if chunks:
        own = _connect(scheduler, workers) if client is None else None
        client = client if own is None else own
        try:
            n_workers = len(client.scheduler_info()["workers"])
            _register_warm_up(client)
            tally = _gather_chunks(client, chunks, out, retries, bar)
        finally:
            if own is not None:
                _close(own)
    else:
        bar.advance(1)  # nothing to do: done
    return _result(spec, out, len(designs), len(designs) - len(todo), tally,
                   time.perf_counter() - t0, n_workers, retries)


def _result(spec, out, total, skipped, tally, seconds, n_workers, retries) -> SweepResult:
    computed, lost, resource = tally["computed"], tally["lost"], tally["resource"]
    stats = {"chunk_size": spec.chunk_size,
             "design_seconds_mean": tally["seconds"] / computed if computed else math.nan,
             "rate": computed / seconds if seconds > 0 else math.nan}
    msg = (f"{total} designs: {skipped} already stored, {computed} computed "
           f"({tally['failed']} with an error) in {seconds:.1f} s")
    if resource:
        msg += (f"; {resource} design(s) failed for lack of memory or disk, not stored "
                f"(re-run to retry them)")
    if lost:
        msg += f"; {lost} chunk(s) lost after {retries} retries (re-run to retry them)"
    return SweepResult(success=lost == 0 and resource == 0, message=msg, out=out, total=total,
                       skipped=skipped, computed=computed, failed_designs=tally["failed"],
                       resource_failed=resource, lost_chunks=lost, seconds=seconds,
                       workers=n_workers, stats=stats)
