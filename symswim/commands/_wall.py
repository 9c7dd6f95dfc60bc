"""The floor option shared by the commands that integrate the lab-frame model (``simulate``,
``navigate``, ``wall run``): ``--wall=Z`` puts a no-slip floor at the lab height ``Z`` (normal
along the lab ``z``, the fluid above), with the steric repulsion of ``--wall-repulsion``
(:mod:`symswim.fluid.floor`, ``docs/walls.md``)."""

from __future__ import annotations

from ..errors import InputError
from ._common import finite_float, parse_vector

__all__ = ["add_wall_option", "wall_from_args", "check_start", "WALL_JSON_KEYS"]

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
    return floor_for(swimmer, z=float(z), repulsion=repulsion)


def check_start(wall, x0, R0) -> None:
    """Refuse a start at or below the floor (one line: the body would cut the wall).

    Parameters
    ----------
    wall : Floor or None
    x0 : array_like (3,)
        Start position.
    R0 : ndarray (3, 3)
        Start body-to-lab rotation.

    Examples
    --------
    >>> check_start(None, [0.0, 0.0, 0.0], None)
    """
    if wall is None:
        return
    if not float(x0[2]) > wall.z:
        raise InputError(f"the wall (z = {wall.z:g}) lies above the swimmer's start "
                         f"(z = {float(x0[2]):g}): the body would cut the wall")
    wall.check_pose(x0, R0)
