"""The floor option shared by the commands that integrate the lab-frame model (``simulate``,
``navigate``, ``wall run``): ``--wall=Z`` puts a no-slip floor at the lab height ``Z`` (normal
along the lab ``z``, the fluid above), with the steric repulsion of ``--wall-repulsion``
(:mod:`symswim.fluid.floor`, ``docs/walls.md``)."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ._common import finite_float, parse_vector

__all__ = ["add_wall_option", "wall_from_args", "check_start", "wall_keys", "WALL_JSON_KEYS"]

#: Keys a command adds to its ``--json`` with ``--wall``
WALL_JSON_KEYS = ("wall", "height_min", "height_final", "gap_min", "drift_velocity")


def add_wall_option(parser) -> None:
    """``--wall=Z`` and ``--wall-repulsion=STRENGTH,RANGE`` (both optional; without
    ``--wall`` the command runs in unbounded fluid, exactly as before).

    Examples
    --------
    >>> import argparse
    >>> p = argparse.ArgumentParser()
    >>> add_wall_option(p)
    >>> a = p.parse_args(["--wall=-2", "--wall-repulsion=0.1,0.05"])
    >>> a.wall, a.wall_repulsion
    (-2.0, '0.1,0.05')
    """
    g = parser.add_argument_group("a no-slip floor (docs/walls.md)")
    g.add_argument("--wall", type=finite_float, default=None, metavar="Z",
                   help="a no-slip floor at the lab height Z (units of l), normal along the lab "
                        "z, the fluid above; the swimmer must start above it")
    g.add_argument("--wall-repulsion", default=None, dest="wall_repulsion",
                   metavar="STRENGTH,RANGE",
                   help="the floor's steric repulsion strength * integral exp(-z/RANGE) dA: "
                        "STRENGTH in m B / l^2, RANGE in l (default 0.1,0.05)")


def wall_from_args(args, swimmer):
    """The :class:`~symswim.fluid.floor.Floor` of ``--wall`` for ``swimmer``, or ``None``.

    Parameters
    ----------
    args : argparse.Namespace
        With ``wall`` and ``wall_repulsion`` (:func:`add_wall_option`).
    swimmer : Swimmer
        With a ``[geometry]`` table and ``M11``.

    Returns
    -------
    Floor or None

    Raises
    ------
    InputError
        ``--wall-repulsion`` without ``--wall``, a malformed or non-positive repulsion, a
        swimmer without shape.

    Examples
    --------
    >>> import argparse
    >>> from symswim import load_swimmer
    >>> wall_from_args(argparse.Namespace(wall=None, wall_repulsion=None), load_swimmer("A"))
    >>> wall_from_args(argparse.Namespace(wall=None, wall_repulsion="1,1"), load_swimmer("A"))
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --wall-repulsion goes with --wall
    """
    z = getattr(args, "wall", None)
    text = getattr(args, "wall_repulsion", None)
    if z is None:
        if text is not None:
            raise InputError("--wall-repulsion goes with --wall")
        return None
    from ..fluid.floor import Repulsion, floor_for  # deferred: CLI start-up (commands/__init__)

    repulsion = None
    if text is not None:
        s, r = parse_vector(text, 2, "--wall-repulsion")
        if not (s > 0 and r > 0):
            raise InputError(f"--wall-repulsion: the strength and the range must be > 0, got "
                             f"{text!r}")
        repulsion = Repulsion(s, r)
    from ..progress import Progress  # deferred: CLI start-up (commands/__init__)

    # the first use of a shape builds its table (minutes on a quiet core; cached after)
    with Progress(1.0, f"floor table of {swimmer.name} (once; cached)") as bar:
        return floor_for(swimmer, z=float(z), repulsion=repulsion, progress=bar)


def check_start(swimmer, z, x0, R0) -> None:
    """Refuse a start at or below the floor ``z`` before any table is built: the wall above the
    reference point, or the body reaching through the floor (one line each).

    Parameters
    ----------
    swimmer : Swimmer
        With a ``[geometry]`` table.
    z : float or None
        The floor's lab height (``None``: no floor, nothing to check).
    x0 : array_like (3,)
        Start position of the reference point.
    R0 : ndarray (3, 3) or None
        Start body-to-lab rotation (``None``: check the reference point's height only).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> check_start(load_swimmer("A"), -5.0, [0.0, 0.0, 0.0], np.eye(3))
    >>> check_start(load_swimmer("A"), 1.0, [0.0, 0.0, 0.0], np.eye(3))
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: the wall (z = 1) lies above the swimmer's start (z = 0): ...
    """
    if z is None:
        return
    if not float(x0[2]) > z:
        raise InputError(f"the wall (z = {z:g}) lies above the swimmer's start (z = "
                         f"{float(x0[2]):g}): the body would cut the wall")
    if R0 is None:
        return
    from ..fluid.floor import surface_points  # deferred: CLI start-up (commands/__init__)
    from ..shapes import shape_from_geometry  # deferred: CLI start-up (commands/__init__)

    geometry = swimmer.metadata.get("geometry")
    if geometry is None:
        raise InputError(f"swimmer {swimmer.name!r} has no [geometry]: a floor needs its shape")
    offsets, _ = surface_points(shape_from_geometry(dict(geometry)))
    low = float(x0[2]) - z + float((offsets @ np.asarray(R0)[2]).min())
    if not low > 0:
        raise InputError(f"the body would cut the wall: at the start its lowest point is "
                         f"{-low:.3g} l below the floor z = {z:g} (start higher)")


def wall_keys(run, wall, axis, period) -> dict:
    """The ``--wall`` keys of a lab-frame run (:data:`WALL_JSON_KEYS`, plus ``mean_velocity``
    and ``speed_along_axis``): heights of the reference point above the floor, the smallest
    gap, and the mean velocity over the last field ``period``; ``drift_velocity`` is its part
    across the unit ``axis``, without the component normal to the floor.

    Parameters
    ----------
    run : symswim.navigation.MovingAxisRun
    wall : Floor
    axis : ndarray (3,)
        The field's rotation axis (lab, unit).
    period : float
        One field turn (``2 pi / Ma``).

    Returns
    -------
    dict

    Examples
    --------
    Used by ``symswim wall run`` (``tests/test_wall_dynamics.py`` checks its keys).
    """
    from ..linalg import quat_to_rot  # deferred: CLI start-up (commands/__init__)

    i = int(np.searchsorted(run.t, run.t[-1] - period * (1 + 1e-9)))
    v = (run.x[-1] - run.x[i]) / (run.t[-1] - run.t[i])
    gaps = [wall.gap(x, quat_to_rot(q)) for x, q in zip(run.x, run.q)]
    side = v - (v @ axis) * axis
    side[2] = 0.0  # along the floor
    h = run.x[:, 2] - wall.z
    return {"wall": wall.as_dict(), "height_min": float(h.min()), "height_final": float(h[-1]),
            "gap_min": float(min(gaps)), "drift_velocity": side.tolist(),
            "mean_velocity": v.tolist(), "speed_along_axis": float(v @ axis)}
