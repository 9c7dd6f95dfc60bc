"""The Parquet store of a sweep: one file per chunk of rows (:func:`write_chunk`, written
atomically through :func:`symswim.files.atomic_path`: a file is either complete or absent),
the ids already stored (:func:`done_ids`) and the rows (:func:`read_results`).

A results folder belongs to one specification (:func:`claim`): its first run writes
:data:`SPEC_FILE` with the specification's digest (:func:`symswim.sweep.spec.spec_digest`), and
a run of another specification into that folder is refused (it would mix two studies, and the
report would count both). A folder of an earlier version, without the file, is claimed by a
specification that every stored design belongs to.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..files import atomic_path, read_text

__all__ = ["DESIGN_COLUMNS", "COLUMNS", "to_table", "write_chunk", "done_ids", "read_results",
           "SPEC_FILE", "owner", "claim"]

#: The file of a results folder that names its specification (JSON: ``spec_digest``,
#: ``name``); its leading ``_`` makes Parquet readers of the folder (``pyarrow.parquet.
#: read_table(folder)``, pandas) skip it, as they skip ``_SUCCESS`` and ``_metadata``.
SPEC_FILE = "_sweep-spec.json"


def _pa_types():
    import pyarrow as pa  # pyarrow only where rows are stored (0.16 s)

    f, i, s, b = pa.float64(), pa.int64(), pa.string(), pa.bool_()
    lf = pa.list_(pa.float64())
    return f, i, s, b, lf


DESIGN_COLUMNS = ("design_id", "family", "pitch", "helix_radius", "arc_length",
                   "section_radius", "angle_deg", "beads", "dihedral_deg", "bead_radius", "mesh",
                   "mesh_scale", "random_seed", "random_index", "conjecture_version", "m_mode",
                   "m_index", "m_given", "margin", "psi", "panels")


def _columns():
    f, i, s, b, lf = _pa_types()
    return {
        "design_id": s, "family": s, "pitch": f, "helix_radius": f, "arc_length": f,
        "section_radius": f, "angle_deg": f, "beads": i, "dihedral_deg": f, "bead_radius": f,
        "mesh": s, "mesh_scale": f, "random_seed": i, "random_index": i, "m_mode": s,
        "m_index": i, "m_given": lf, "margin": f, "psi": s, "panels": i,
        "error": s, "worker": s, "seconds": f, "drag_seconds": f, "optimise_seconds": f,
        "hydro_panels": i, "drag_error": f, "drag": lf, "volume": f, "bound_v_ax": f,
        "Ma_star": f, "n_star": lf, "hopf_points": i, "magnetisation": lf, "sigma1": f,
        "sigma2": f, "c01": f, "c02": f, "c11": f, "c12": f, "theta0": f, "v_ax_best": f,
        "Ma_best": f, "cos_psi_best": f, "margin_achieved": f, "speed_ratio": f, "bistable": b,
        "other_stable": i, "Ma_stepout": f, "bistable_share": f, "stable_share": f,
        "Ma_stepout_pi2": f, "linear_dev": f, "linear_gaps": f, "linear_dev_bistable": f,
        "robust_ratio": f, "conjecture_version": i, "other_v_ax_ratio": f,
        "cos_psi_amplitude": f, "attained": b, "min_abs_cos_psi": f, "stable_arc": b,
        "design_seconds": f,
    }


#: Names of the Parquet columns (a row may leave any but ``design_id``, ``family``, ``error``
#: empty).
COLUMNS = tuple(_columns())


def to_table(rows):
    import pyarrow as pa  # pyarrow only where rows are stored (0.16 s)

    cols = _columns()
    data = {}
    for k, t in cols.items():
        vals = []
        for r in rows:
            v = r.get(k)
            if isinstance(v, float) and not math.isfinite(v):
                v = None
            if isinstance(v, (np.floating, np.integer, np.bool_)):
                v = v.item()
            if t == pa.float64() and isinstance(v, (int, bool)) and v is not None:
                v = float(v)
            vals.append(v)
        data[k] = pa.array(vals, type=t)
    return pa.table(data)


def write_chunk(out: Path, rows) -> Path:
    """One Parquet file per chunk, written atomically by :func:`symswim.files.atomic_path`
    (its temporary ``.part-*.tmp`` in ``out`` is what a killed client leaves and the engine
    removes); the name is a hash of the chunk's design ids."""
    import pyarrow.parquet as pq  # pyarrow only where rows are stored (0.16 s)

    ids = sorted(r["design_id"] for r in rows)
    name = "part-" + hashlib.sha1(",".join(ids).encode()).hexdigest()[:16] + ".parquet"
    target = Path(out) / name
    with atomic_path(target, suffix=".tmp") as tmp:
        pq.write_table(to_table(rows), tmp)
    return target


def _parts(out: Path):
    """The chunk files of ``out``: regular files only (a FIFO there would block the read)."""
    return sorted(p for p in Path(out).glob("part-*.parquet")
                  if p.is_file() and not p.is_symlink())


def done_ids(out) -> set:
    """Design ids already stored in ``out`` (every complete chunk file).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     done_ids(d)
    set()
    """
    import pyarrow.parquet as pq  # pyarrow only where rows are stored (0.16 s)

    ids = set()
    for p in _parts(Path(out)):
        ids.update(pq.read_table(p, columns=["design_id"]).column(0).to_pylist())
    return ids


def read_results(out):
    """All rows stored under ``out`` as a :class:`pyarrow.Table` (duplicates, which a correct
    run never writes, are not removed so that they can be detected).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     read_results(d)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: no sweep results (part-*.parquet) in ...
    """
    import pyarrow as pa  # pyarrow only where rows are stored (0.16 s)
    import pyarrow.parquet as pq  # pyarrow only where rows are stored (0.16 s)

    parts = _parts(Path(out))
    if not parts:
        raise InputError(f"no sweep results (part-*.parquet) in {out}")
    return pa.concat_tables([pq.read_table(p) for p in parts], promote_options="default")


def owner(out) -> dict | None:
    """The specification a results folder belongs to (the content of its :data:`SPEC_FILE`),
    or ``None`` for a folder without one.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     owner(d) is None
    True
    """
    path = Path(out) / SPEC_FILE
    if not os.path.lexists(path):
        return None
    text = read_text(path, "sweep folder's specification file", max_bytes=1 << 20)
    try:
        data = json.loads(text)
    except ValueError:
        data = None
    if not (isinstance(data, dict) and isinstance(data.get("spec_digest"), str)):
        raise InputError(f"{path} is not a sweep folder's specification file (remove it if "
                         f"the folder holds no results)")
    return data


def _refuse_other(out: Path, mine: str, theirs: dict) -> None:
    if theirs["spec_digest"] != mine:
        raise InputError(f"--out {out} holds the sweep of another specification "
                         f"({theirs.get('name', '?')!r}, digest {theirs['spec_digest']}; this "
                         f"one is {mine}): a results folder belongs to one specification, "
                         f"give another folder")


def claim(out, digest: str, name: str, design_ids) -> None:
    """Tie the results folder ``out`` to the specification of ``digest`` (refused, one line,
    if it belongs to another). A folder without :data:`SPEC_FILE` is claimed when every
    design stored in it is one of ``design_ids``; the file is created exclusively (a hard
    link of a complete temporary), so of two runs starting at once one claims the folder and
    the other is compared against it.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     claim(d, "0123456789abcdef", "demo", set())
    ...     claim(d, "0123456789abcdef", "demo", set())     # the same study: resume
    ...     claim(d, "fedcba9876543210", "other", set())
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --out ... holds the sweep of another specification ('demo', ...
    """
    out = Path(out)
    theirs = owner(out)
    if theirs is None:
        stray = done_ids(out) - set(design_ids)
        if stray:
            raise InputError(f"--out {out} holds {len(stray)} results of another "
                             f"specification: a results folder belongs to one specification, "
                             f"give another folder")
        text = json.dumps({"spec_digest": digest, "name": name}, indent=1) + "\n"
        fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{SPEC_FILE}.")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
            os.chmod(tmp, 0o644)  # readable by whoever reads the results
            os.link(tmp, out / SPEC_FILE)
            return
        except FileExistsError:  # another run claimed it first: compare with that one
            theirs = owner(out)
        finally:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    _refuse_other(out, digest, theirs)
