"""Design sweeps at scale: shapes x magnetisations x drivings, evaluated on Dask.

A sweep is described by a TOML specification (:func:`load_spec`); it expands into a list of
*designs* (:func:`expand`), small JSON-able dictionaries whose ``design_id`` is a hash of their
parameters (stable across runs and machines). Each design is evaluated by
:func:`evaluate_design`, a pure function of the design: the drag matrix from the geometry
(:func:`symswim.hydro.resistance`, with its Richardson error estimate), the invariants, the
section-3.8 bound and optimal magnetisation (the closed-form construction of
:func:`symswim.optimise.optimal_magnetisation`, batched over the circle in
:func:`conjecture_check`), the fastest stable driving with a margin
(:func:`symswim.optimise.optimal_driving`), the step-out Mason number at the optimum's
``cos psi``, bistability at the optimum and the share of the regime diagram that is bistable
(:func:`symswim.equilibria.solve_batch`), optionally the robustness to a fabrication error of
the magnetisation. A design that fails returns a row with its error string; it never stops
the sweep.

:func:`run_sweep` sends chunks of designs to a ``dask.distributed`` cluster (a
:class:`~distributed.LocalCluster` of single-threaded worker processes by default, or an
existing scheduler), and writes each completed chunk as one Parquet file (pyarrow, written
atomically through :func:`symswim.files.atomic_path`: a file is either complete or absent).
Running the same specification on the same folder again resumes: designs whose ``design_id``
is already in a chunk file are skipped. Tasks carry only the design dictionaries. The CasADi
Functions of the chart and the Ipopt driving solver are built once per worker process, with the
swimmer's numbers (the invariants of ``M22 [m]x`` and ``Ch = M12 M22^-1``, 38 numbers
computed with numpy) as a CasADi parameter (:class:`symswim.chart.ParametricChart`,
:func:`symswim.optimise.parametric_driving_solver`; module state of the worker, created lazily
or by the :class:`WarmUp` plugin, never pickled): a design builds no CasADi graph. The drag
solve of a shape is cached per process (:data:`symswim.sweep.analysis.PROCESS_CACHE`), so the
magnetisations of one shape (``grid`` and ``list`` modes, chunked together) share it.

The family ``random`` (a ``[random]`` table with ``count`` and ``seed``) draws random mobility
matrices instead of shapes: the test of the paper's conjecture (section 6) that with the optimal
magnetisation the optimal ``psi`` is ``pi/2`` and ``v_ax`` grows linearly in ``Ma`` up to
step-out (:func:`conjecture_check`; derivation in ``docs/sweep.md``).

Units: the paper's non-dimensional scaling with the shape's length unit and ``eta = 1`` (as
``symswim hydro``): speeds in ``m B / (eta l^2)``, Mason numbers in ``m B / (eta l^3)``.

The package has one module a seam: :mod:`~symswim.sweep.spec` (specification and designs),
:mod:`~symswim.sweep.analysis` (what is measured on one swimmer),
:mod:`~symswim.sweep.conjecture` (the section-6 conjecture), :mod:`~symswim.sweep.evaluate`
(one design), :mod:`~symswim.sweep.store` (the Parquet store, and the folder's claim by one
specification), :mod:`~symswim.sweep.budget` (what a specification would cost, refused up front)
and :mod:`~symswim.sweep.engine` (the Dask engine); every public name is importable from
``symswim.sweep``.
"""

from .analysis import BISTABLE_STEP, affine_linearity, random_mobility, stepout_Ma
from .budget import design_count
from .conjecture import (
    ConjectureCheck,
    ConjectureSummary,
    conjecture_check,
    conjecture_summary,
    n_star,
    verify_counterexample,
)
from .engine import (
    SweepResult,
    WarmUp,
    pending,
    prepare_out,
    run_chunk,
    run_sweep,
    scheduler_address,
    warm_up,
)
from .evaluate import ResourceFailure, cluster_shape, design_shape, evaluate_design
from .spec import (
    CONJECTURE_VERSION,
    EVAL_VERSION,
    SHAPE_EVAL_VERSION,
    SweepSpec,
    design_id,
    expand,
    fibonacci_sphere,
    load_spec,
    parse_spec,
    spec_digest,
)
from .store import COLUMNS, SPEC_FILE, claim, done_ids, owner, read_results, to_table

__all__ = [
    "SweepSpec", "SweepResult", "ConjectureCheck", "COLUMNS", "load_spec", "parse_spec",
    "expand", "design_id", "evaluate_design", "run_chunk", "run_sweep", "read_results",
    "done_ids", "conjecture_check", "random_mobility", "stepout_Ma", "fibonacci_sphere",
    "n_star", "cluster_shape", "design_shape", "verify_counterexample",
    "ConjectureSummary", "conjecture_summary", "affine_linearity", "warm_up", "WarmUp",
    "pending", "to_table", "BISTABLE_STEP", "EVAL_VERSION", "SHAPE_EVAL_VERSION",
    "CONJECTURE_VERSION", "prepare_out", "scheduler_address", "spec_digest", "claim", "owner",
    "SPEC_FILE", "ResourceFailure", "design_count",
]
