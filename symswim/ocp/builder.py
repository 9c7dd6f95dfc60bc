"""The optimal-control builder: one piecewise-constant control shared by one or several
systems (swimmers, or scenarios of one swimmer), each with its own states (orientation,
optionally position), collocated over phases with fixed or free durations and holds;
terminal and path constraints, an objective, then one NLP solved many times."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from ..errors import InputError
from ..nlp import ipopt_options, ipopt_status
from .collocation import CollocationScheme, collocation
from .element import element_function
from .layout import Layout
from .phases import Phase

__all__ = ["OCPBuilder", "OCP", "SystemStates", "NLPSolve", "VariableBounds"]

#: CasADi's per-call wall times of the NLP functions (summed into ``NLPSolve.t_nlp``).
_T_NLP_KEYS = ("t_wall_nlp_f", "t_wall_nlp_g", "t_wall_nlp_grad_f", "t_wall_nlp_jac_g",
               "t_wall_nlp_hess_l")


@dataclasses.dataclass(frozen=True, eq=False)
class SystemStates:
    """The symbolic states of one system of an :class:`OCPBuilder`.

    Attributes
    ----------
    index : int
        The system's position among the builder's systems.
    name : str
        Its layout block (``"x<index>"``).
    X : casadi.MX or casadi.SX (nx, n_points)
        The physical states (``scale`` times the variables) at every point in time order:
        point ``k (d + 1) + r`` is node ``tau_r`` of element ``k``, the last column the end.
    Z : casadi.MX or casadi.SX (nx, n_points)
        The decision variables themselves (scaled states).
    phase_ends : tuple of int
        Point index of the end of each phase.
    phase_starts : tuple of int
        Point index of the start of each phase (the end of the one before, unless the system
        jumps there: ``add_system(jumps=...)``).

    Examples
    --------
    Returned by :meth:`OCPBuilder.add_system`; two phases of one element each (degree 3: four
    points per element, then the end):

    >>> import casadi as ca
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> b = OCPBuilder([Phase(N=1), Phase(N=1, duration=1.0, hold=(0.0,))], nu=1,
    ...                u_bounds=([-1.0], [1.0]))
    >>> s = b.add_system(ca.Function("f", [x, u], [u]), nx=1)
    >>> s.name, s.X.shape, s.phase_ends, s.final.shape
    ('x0', (1, 9), (4, 8), (1, 1))
    """

    index: int
    name: str
    X: Any
    Z: Any
    phase_ends: tuple
    phase_starts: tuple = ()

    @property
    def final(self):
        """The physical state at the end of the last phase."""
        return self.X[:, self.X.shape[1] - 1]

    def at_phase_end(self, k: int):
        """The physical state at the end of phase ``k``."""
        return self.X[:, self.phase_ends[k]]

    def at_phase_start(self, k: int):
        """The physical state at the start of phase ``k``."""
        return self.X[:, self.phase_starts[k]]


class VariableBounds(NamedTuple):
    """What :meth:`OCP.bounds` returns: the lower and upper bounds ``lbw``, ``ubw`` of ``w``
    (fresh arrays, to be edited before a solve).

    Examples
    --------
    >>> import numpy as np
    >>> b = VariableBounds(lbw=np.zeros(2), ubw=np.ones(2))
    >>> lbw, ubw = b
    >>> ubw.tolist()
    [1.0, 1.0]
    """

    lbw: np.ndarray
    ubw: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class NLPSolve:
    """One Ipopt solve of an :class:`OCP`.

    Attributes
    ----------
    success : bool
        The one success rule of :func:`symswim.nlp.ipopt_status` (finite iterate).
    message : str
    status : str
        Ipopt's return status.
    w, lam_x, lam_g, g : ndarray
        Primal solution, multipliers (warm start of the next solve) and constraint values.
    f : float
    iterations : int
    seconds : float
        Wall time of the ``nlpsol`` call.
    t_nlp : float
        Of which in NLP function evaluations.

    Examples
    --------
    Returned by :meth:`OCP.solve` (see :class:`OCPBuilder`); its summary:

    >>> import numpy as np
    >>> r = NLPSolve(success=True, message="Solve_Succeeded after 4 iterations",
    ...              status="Solve_Succeeded", w=np.zeros(2), lam_x=np.zeros(2),
    ...              lam_g=np.zeros(0), g=np.zeros(0), f=1.5, iterations=4, seconds=0.01,
    ...              t_nlp=0.002)
    >>> r.as_dict()["f"], r.as_dict()["iterations"]
    (1.5, 4)
    """

    success: bool
    message: str
    status: str
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    g: np.ndarray
    f: float
    iterations: int
    seconds: float
    t_nlp: float

    def as_dict(self) -> dict:
        """JSON-ready summary (no arrays)."""
        return {"success": self.success, "message": self.message, "status": self.status,
                "f": self.f, "iterations": self.iterations, "seconds": self.seconds,
                "t_nlp": self.t_nlp}


class OCPBuilder:
    """Build a collocation OCP: phases, a control, systems, constraints, an objective.

    The decision vector ``w`` holds, in this order, the phases' free duration variables
    (block ``"durations"``), the free controls of each non-hold phase (block ``"u<k>"``, an
    ``N x nu`` matrix: component after component), any extra variables
    (:meth:`add_variable`), and each system's scaled states (block ``"x<i>"``, ``nx x
    n_points`` column-major) in the order they were added. Constraints are kept in the order
    they are added (each system's collocation equations when it is added).

    Parameters
    ----------
    phases : sequence of Phase
    nu : int
        Control components.
    u_bounds : (sequence, sequence)
        Lower and upper bounds of the control variables (``nu`` each).
    u_scale : sequence of float, optional
        Physical control ``= u_scale * variable`` (default 1).
    colloc : CollocationScheme, optional
        Default :func:`~symswim.ocp.collocation` ``(3, "radau")``.
    parameters : dict of str to int, optional
        Named NLP parameters and their lengths, concatenated in order into ``p``.
    symbolic : {"MX", "SX", "expand"}
        The NLP graph: MX (the mapped element stays a call), SX, or MX expanded to SX by
        ``nlpsol``.

    Examples
    --------
    Minimum time to bring ``x' = u`` (``|u| <= 1``) from 0 to 1, then hold ``u = 0`` for a
    fixed settling phase:

    >>> import casadi as ca
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> f = ca.Function("f", [x, u], [u])
    >>> b = OCPBuilder([Phase(N=4, bounds=(0.1, 10.0)), Phase(N=2, duration=1.0, hold=(0.0,))],
    ...                nu=1, u_bounds=([-1.0], [1.0]))
    >>> s = b.add_system(f, nx=1)
    >>> rows = b.add_constraint(s.final - 1.0, 0.0, 0.0)
    >>> b.minimise(b.duration(0))
    >>> ocp = b.build()
    >>> lbw, ubw = ocp.bounds(x0=[[0.0]])
    >>> sol = ocp.solve(ocp.guess(durations=[2.0], u=[[0.5] * 4]), lbw=lbw, ubw=ubw)
    >>> sol.success, round(float(ocp.layout.get(sol.w, "durations")[0]), 6)
    (True, 1.0)
    """

    def __init__(self, phases: Sequence[Phase], *, nu: int, u_bounds, u_scale=None,
                 colloc: CollocationScheme | None = None, parameters: dict | None = None,
                 symbolic: str = "MX"):
        if symbolic not in ("MX", "expand", "SX"):
            raise InputError(f"symbolic must be 'MX', 'expand' or 'SX', got {symbolic!r}")
        if not phases:
            raise InputError("an OCP needs at least one phase")
        self.phases = tuple(phases)
        self.nu = int(nu)
        self.colloc = collocation() if colloc is None else colloc
        self.symbolic = symbolic
        self._X = ca.MX if symbolic == "MX" else ca.SX
        lo, hi = (np.asarray(b, dtype=float).reshape(-1) for b in u_bounds)
        if lo.size != self.nu or hi.size != self.nu or np.any(lo > hi):
            raise InputError(f"u_bounds must be two sequences of {self.nu} with lo <= hi")
        self.u_bounds = (lo, hi)
        self.u_scale = np.ones(self.nu) if u_scale is None else np.asarray(u_scale, float)
        self._params = dict(parameters or {})
        self.p = self._X.sym("p", int(sum(self._params.values())))
        self.layout = Layout()
        self._syms, self._lbw, self._ubw = [], [], []
        self._vars: dict[str, Any] = {}
        self._g, self._lbg, self._ubg = [], [], []
        self._ng = 0
        self._scales: list = []
        self._f = 0
        self.systems: list[SystemStates] = []
        self._mesh()

    # -- variables and the mesh ------------------------------------------------------------
    def param(self, name: str):
        """The symbolic NLP parameter ``name``."""
        start = 0
        for key, n in self._params.items():
            if key == name:
                return self.p[start:start + n] if n != 1 else self.p[start]
            start += n
        raise InputError(f"no parameter {name!r} (known: {', '.join(self._params)})")

    def add_variable(self, name: str, rows: int, cols: int = 1, *, lb=-math.inf,
                     ub=math.inf):
        """A new block of decision variables (``rows x cols``, default bounds ``lb, ub``);
        returns its symbol."""
        v = self._X.sym(name, int(rows), int(cols))
        self.layout = self.layout.with_block(name, rows, cols)
        self._vars[name] = v
        self._syms.append(ca.vec(v))
        n = int(rows) * int(cols)
        self._lbw.append(np.broadcast_to(np.asarray(lb, dtype=float), (n,)).copy())
        self._ubw.append(np.broadcast_to(np.asarray(ub, dtype=float), (n,)).copy())
        return v

    def variable(self, name: str):
        """The symbol of the variable block ``name`` (``rows x cols``)."""
        if name not in self._vars:
            raise InputError(f"no variable block {name!r} (known: {', '.join(self._vars)})")
        return self._vars[name]

    def _mesh(self):
        """Duration and control variables, element lengths ``h (1, K)`` and controls ``U (nu,
        K)`` of every element."""
        n_dur = sum(ph.n_duration for ph in self.phases)
        lo = np.concatenate([np.full(ph.n_duration, ph.bounds[0]) for ph in self.phases])
        hi = np.concatenate([np.full(ph.n_duration, ph.bounds[1]) for ph in self.phases])
        D = self.add_variable("durations", n_dur, lb=lo, ub=hi)
        self._dur, self._ctrl = [], []
        hs, us, j = [], [], 0
        for k, ph in enumerate(self.phases):
            h = self._phase_lengths(ph, D[j:j + ph.n_duration])
            j += ph.n_duration
            u = self._phase_controls(k, ph)
            if ph.chain:
                h, u = self._chain(k, ph, h, u)
            hs.append(h)
            us.append(u)
        self.h = ca.horzcat(*hs)
        self.U = ca.vertcat(*[ca.horzcat(*[u[c] for u in us]) for c in range(self.nu)])
        self.K = sum(ph.n_elements for ph in self.phases)
        self.n_points = self.K * self.colloc.n_points + 1
        ends = np.cumsum([ph.n_elements for ph in self.phases]) * self.colloc.n_points
        self.phase_ends = tuple(int(e) for e in ends)

    def _phase_lengths(self, ph, D):
        """The phase's element lengths ``(1, n_elements)`` from its duration variables ``D``
        (and records its duration)."""
        scale = self.param(ph.scale) if isinstance(ph.scale, str) else float(ph.scale)
        if ph.duration is not None:
            self._dur.append(float(ph.duration))
            return ca.DM(ph.element_lengths()).T
        if ph.free_intervals:
            Dk = scale * D
            self._dur.append(ca.sum1(Dk))
            return ca.repmat((Dk / ph.substeps).T, ph.substeps, 1).reshape((1, ph.n_elements))
        Dk = scale * D[0]
        self._dur.append(Dk)
        return ca.repmat(Dk / ph.n_elements, 1, ph.n_elements)

    def _chain(self, k, ph, h, u):
        """Per-element copies ``(u, h)`` of phase ``k``'s control and element length (block
        ``"c<k>"``, ``(nu + 1) x n_elements``): the first element of an interval equals the
        interval's values, each other element the one before. The elements then couple to
        their neighbours only, which keeps the KKT matrix banded (with every element
        coupled directly to its interval's control MUMPS fills in badly on long horizons;
        the group steering OCPs)."""
        lo, hi = self.u_bounds
        sc = self.u_scale
        lb = np.append(np.minimum(lo * sc, hi * sc), 0.0)
        h_hi = math.inf if ph.h_max is None else float(ph.h_max) / ph.substeps
        ub = np.append(np.maximum(lo * sc, hi * sc), h_hi)
        Pe = self.add_variable(f"c{k}", self.nu + 1, ph.n_elements,
                               lb=np.tile(lb, ph.n_elements), ub=np.tile(ub, ph.n_elements))
        rows = ca.vertcat(*u, h)
        first = [i * ph.substeps for i in range(ph.N)]
        self.add_constraint(ca.vec(Pe[:, first] - rows[:, first]), 0.0, 0.0)
        chain = [e for e in range(ph.n_elements) if e % ph.substeps]
        if chain:
            self.add_constraint(ca.vec(Pe[:, chain] - Pe[:, [e - 1 for e in chain]]), 0.0, 0.0)
        return Pe[self.nu, :], [Pe[c, :] for c in range(self.nu)]

    def _phase_controls(self, k, ph):
        """Per component, the ``(1, n_elements)`` control row of phase ``k``."""
        if ph.is_hold:
            hold = np.asarray(ph.hold, dtype=float).reshape(-1)
            if hold.size != self.nu:
                raise InputError(f"phase {k}: a hold needs {self.nu} control values")
            self._ctrl.append(ca.DM(hold)[:, [0] * ph.N])
            return [ca.DM.ones(1, ph.n_elements) * float(v) for v in hold]
        lo, hi = self.u_bounds
        Uk = self.add_variable(f"u{k}", ph.N, self.nu, lb=np.repeat(lo, ph.N),
                               ub=np.repeat(hi, ph.N))
        cols = [Uk[:, c] if self.u_scale[c] == 1.0 else self.u_scale[c] * Uk[:, c]
                for c in range(self.nu)]
        self._ctrl.append(ca.horzcat(*cols).T)
        return [ca.repmat(col.T, ph.substeps, 1).reshape((1, ph.n_elements)) for col in cols]

    # -- symbolic handles --------------------------------------------------------------------
    def duration(self, k: int | None = None):
        """Phase ``k``'s duration (symbolic or a number); ``None``: the total."""
        if k is None:
            return sum(self._dur[1:], self._dur[0])
        return self._dur[k]

    def controls(self, k: int):
        """Phase ``k``'s physical control, ``(nu, N)`` (a hold: its constant columns)."""
        return self._ctrl[k]

    def add_system(self, rhs: ca.Function, *, nx: int, scale=None,
                   jumps: dict | None = None) -> SystemStates:
        """Add one system ``x' = rhs(x, u)`` (states scaled by ``scale``): its state block and
        its collocation equations over every element. Returns its :class:`SystemStates`.

        ``jumps = {k: expr}``: at the end of phase ``k`` (not the last) the physical state
        jumps by ``expr`` (``nx`` entries; any expression of the builder's variables, for
        example a velocity times a duration variable for a steady stretch that is not
        collocated). Phase ``k + 1`` then has its own start column (the block grows by one
        column per jump) with the constraint ``start(k + 1) - end(k) - expr / scale = 0``."""
        i = len(self.systems)
        d1 = self.colloc.n_points
        jumps = dict(jumps or {})
        if any(not 0 <= int(k) < len(self.phases) - 1 for k in jumps):
            raise InputError(f"jumps are at the end of phases 0 .. {len(self.phases) - 2}, "
                             f"got {sorted(jumps)}")
        n_cols = self.n_points + len(jumps)
        Zv = self.add_variable(f"x{i}", nx, n_cols)
        Z = ca.reshape(Zv, nx, n_cols)
        elem = element_function(rhs, self.colloc, nx=nx, nu=self.nu, scale=scale).map(self.K)
        if not jumps:
            res = elem(Z[:, :self.K * d1], Z[:, d1::d1], self.h, self.U)
            starts, ends = (0,) + self.phase_ends[:-1], self.phase_ends
        else:
            cols, nxt, starts, ends = self._jump_columns(sorted(int(k) for k in jumps))
            res = elem(Z[:, cols], Z[:, nxt], self.h, self.U)
        self.add_constraint(ca.vec(res), 0.0, 0.0)
        sc = None if scale is None else ca.DM(np.asarray(scale, float).reshape(-1))
        X = Z if sc is None else sc * Z
        for k in sorted(jumps):
            jump = ca.vec(jumps[k]) if sc is None else ca.vec(jumps[k]) / sc
            self.add_constraint(Z[:, starts[k + 1]] - Z[:, ends[k]] - jump, 0.0, 0.0)
        st = SystemStates(index=i, name=f"x{i}", X=X, Z=Z, phase_ends=tuple(ends),
                          phase_starts=tuple(starts))
        self._scales.append(None if scale is None else np.asarray(scale, float).reshape(-1))
        self.systems.append(st)
        return st

    def _jump_columns(self, jumps):
        """State columns of a system with jumps after the phases ``jumps``: ``(cols, nxt,
        starts, ends)``, the ``d + 1`` columns of every element, the column each element
        continues into, and each phase's start and end column."""
        d1 = self.colloc.n_points
        cols, nxt, starts, ends, c = [], [], [], [], 0
        for k, ph in enumerate(self.phases):
            starts.append(c)
            for _ in range(ph.n_elements):
                cols += range(c, c + d1)
                c += d1
                nxt.append(c)
            ends.append(c)
            if k in jumps:
                c += 1   # the end of phase k is its own column; phase k + 1 starts after it
        return cols, nxt, tuple(starts), tuple(ends)

    def add_constraint(self, expr, lb, ub) -> slice:
        """``lb <= expr <= ub`` (bounds broadcast to ``expr``'s length); returns the slice of
        its rows in the constraint vector ``g`` (for reading them from a solve, or bounds
        set per solve: :meth:`OCP.solve` ``lbg``, ``ubg``)."""
        e = ca.vec(expr) if hasattr(expr, "shape") else expr
        n = int(e.numel()) if hasattr(e, "numel") else 1
        start = self._ng
        self._g.append(e)
        self._lbg.append(np.broadcast_to(np.asarray(lb, dtype=float).reshape(-1), (n,)))
        self._ubg.append(np.broadcast_to(np.asarray(ub, dtype=float).reshape(-1), (n,)))
        self._ng += n
        return slice(start, start + n)

    def add_path_constraint(self, fn: ca.Function, lb, ub, *, system: int = 0,
                            phases: Sequence[int] | None = None) -> None:
        """``lb <= fn(x, u) <= ub`` at the start of every element of ``phases`` (default
        all) and at their end, for the physical state of ``system``."""
        st = self.systems[system]
        d1 = self.colloc.n_points
        first = np.concatenate([[0], np.cumsum([ph.n_elements for ph in self.phases])])
        ks = range(len(self.phases)) if phases is None else phases
        for k in ks:
            cols = list(range(int(first[k]), int(first[k + 1])))
            pts = [st.phase_starts[k] + (c - int(first[k])) * d1 for c in cols] + \
                [st.phase_ends[k]]
            U = self.U[:, cols + [cols[-1]]]
            g = fn.map(len(pts))(st.X[:, pts], U) if fn.n_in() == 2 else \
                fn.map(len(pts))(st.X[:, pts])
            self.add_constraint(ca.vec(g), np.tile(np.ravel(lb), len(pts)),
                                np.tile(np.ravel(ub), len(pts)))

    def add_control_constraint(self, fn: ca.Function, lb, ub, *,
                               phases: Sequence[int] | None = None) -> None:
        """``lb <= fn(u) <= ub`` for the physical control ``u`` of every interval of the free
        phases in ``phases`` (default all), for example ``|n|^2 = 1`` for a unit-vector
        control (the field's axis)."""
        ks = range(len(self.phases)) if phases is None else phases
        for k in ks:
            if self.phases[k].is_hold:
                continue
            U = self._ctrl[k]
            g = fn.map(U.shape[1])(U)
            n = U.shape[1]
            self.add_constraint(ca.vec(g), np.tile(np.ravel(lb), n), np.tile(np.ravel(ub), n))

    def minimise(self, f) -> None:
        """Set the objective."""
        self._f = f

    def build(self, *, name: str = "ocp") -> OCP:
        """The NLP, frozen into an :class:`OCP`."""
        if not self.systems:
            raise InputError("an OCP needs at least one system (add_system)")
        w = ca.vertcat(*self._syms)
        f = self._f if isinstance(self._f, (ca.MX, ca.SX)) else self._X(self._f)
        nlp = {"x": w, "p": self.p, "f": f, "g": ca.vertcat(*self._g)}
        return OCP(name=name, nlp=nlp, layout=self.layout, phases=self.phases,
                   colloc=self.colloc, bounds=(np.concatenate(self._lbw),
                                               np.concatenate(self._ubw)),
                   g_bounds=(np.concatenate(self._lbg), np.concatenate(self._ubg)),
                   expand=self.symbolic == "expand",
                   systems=tuple(s.name for s in self.systems), scales=tuple(self._scales))


class OCP:
    """A built collocation NLP: solved many times with new bounds, parameters and starts.

    Attributes
    ----------
    layout : Layout
    phases : tuple of Phase
    colloc : CollocationScheme
    lbg, ubg : ndarray
    systems : tuple of str
        The systems' state blocks.

    Examples
    --------
    Built by :meth:`OCPBuilder.build`: ``x' = u`` from 0 to 1 in a fixed duration 2 with the
    least control effort (``u = 1/2`` throughout):

    >>> import casadi as ca
    >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
    >>> b = OCPBuilder([Phase(N=4, duration=2.0)], nu=1, u_bounds=([-1.0], [1.0]))
    >>> s = b.add_system(ca.Function("f", [x, u], [u]), nx=1)
    >>> rows = b.add_constraint(s.final - 1.0, 0.0, 0.0)
    >>> b.minimise(ca.sumsqr(b.controls(0)))
    >>> ocp = b.build()
    >>> lbw, ubw = ocp.bounds(x0=[[0.0]])
    >>> sol = ocp.solve(ocp.guess(), lbw=lbw, ubw=ubw)
    >>> sol.success, ocp.layout.get(sol.w, "u0").round(9).tolist()
    (True, [0.5, 0.5, 0.5, 0.5])
    >>> ocp.times([2.0])[[0, -1]].tolist(), ocp.layout.names, ocp.state_slice(0)
    ([0.0, 2.0], ('durations', 'u0', 'x0'), slice(20, 21, None))
    """

    def __init__(self, *, name, nlp, layout, phases, colloc, bounds, g_bounds, expand,
                 systems, scales=()):
        self.name, self.nlp, self.layout = name, nlp, layout
        self.phases, self.colloc, self.systems = phases, colloc, systems
        self._scales = tuple(scales)
        self._bounds = bounds
        self.lbg, self.ubg = g_bounds
        self.expand = bool(expand)
        self._solvers: dict[str, ca.Function] = {}

    def bounds(self, *, x0=None) -> VariableBounds:
        """Fresh ``(lbw, ubw)``: the builder's bounds, with system ``i``'s start state
        fixed to ``x0[i]`` (scaled variables; ``None`` entries left free)."""
        lbw, ubw = (b.copy() for b in self._bounds)
        for name, x in zip(self.systems, x0 or ()):
            if x is not None:
                b = self.layout[name]
                lbw[b.start:b.start + b.rows] = ubw[b.start:b.start + b.rows] = np.ravel(x)
        return VariableBounds(lbw, ubw)

    def bound_final(self, lbw, ubw, *, system: int, component: int, lo: float,
                    hi: float) -> None:
        """Bound the physical final state ``component`` of ``system`` to ``[lo, hi]`` in
        ``(lbw, ubw)`` (in place): bounds on the last state variable (its scale applied), not
        a constraint, as the steering OCPs put a target region.

        Examples
        --------
        >>> import casadi as ca
        >>> x, u = ca.SX.sym("x"), ca.SX.sym("u")
        >>> b = OCPBuilder([Phase(N=2, duration=1.0)], nu=1, u_bounds=([-1.0], [1.0]))
        >>> s = b.add_system(ca.Function("f", [x, u], [u]), nx=1, scale=[2.0])
        >>> ocp = b.build()
        >>> lbw, ubw = ocp.bounds(x0=[[0.0]])
        >>> ocp.bound_final(lbw, ubw, system=0, component=0, lo=0.5, hi=0.6)
        >>> float(lbw[-1]), float(ubw[-1])
        (0.25, 0.3)
        """
        sc = self._scales[system] if system < len(self._scales) else None
        k = self.state_slice(system).start + int(component)
        f = 1.0 if sc is None else float(np.ravel(sc)[int(component)])
        lbw[k], ubw[k] = float(lo) / f, float(hi) / f

    def state_slice(self, system: int, point: int = -1) -> slice:
        """Where the scaled state of ``system`` at ``point`` (default the end) sits in ``w``,
        for bounds on it (for example a target position within a tolerance)."""
        blk = self.layout[self.systems[system]]
        k = point % blk.cols
        return slice(blk.start + k * blk.rows, blk.start + (k + 1) * blk.rows)

    def guess(self, *, durations=None, u=None, states=None, extra=None) -> np.ndarray:
        """A primal guess: the ``"durations"`` block, the controls ``u[k]`` (``(N, nu)`` or
        ``(N,)`` for ``nu = 1``) of each free phase in order, the scaled states of each
        system (``(nx, n_points)``; default 0) and other blocks by name (``extra``)."""
        w = np.zeros(self.layout.n_w)
        if durations is not None:
            self.layout.put(w, "durations", np.ravel(durations))
        free = [f"u{k}" for k, ph in enumerate(self.phases) if not ph.is_hold]
        for name, v in zip(free, u or ()):
            b = self.layout[name]
            self.layout.put(w, name, np.asarray(v, float).reshape(b.rows, b.cols, order="F"))
        for name, v in zip(self.systems, states or ()):
            self.layout.put(w, name, np.asarray(v, dtype=float))
        for name, v in (extra or {}).items():
            self.layout.put(w, name, v)
        return w

    def solver(self, kind: str = "default", *presets: str, **options) -> ca.Function:
        """The ``nlpsol`` Function ``kind``, built on first use with
        :func:`symswim.nlp.ipopt_options` ``(*presets, **options)`` (later calls with the
        same ``kind`` return the cached one)."""
        s = self._solvers.get(kind)
        if s is None:
            opts = ipopt_options(*presets, **options)
            opts["expand"] = self.expand
            s = ca.nlpsol(f"{self.name}_{kind}", "ipopt", self.nlp, opts)
            self._solvers[kind] = s
        return s

    def solve(self, w0, *, lbw, ubw, p=(), kind: str = "default", warm=None, lbg=None,
              ubg=None) -> NLPSolve:
        """Solve from ``w0`` (clipped to the bounds) with parameters ``p``; ``warm = (lam_x,
        lam_g)`` passes initial multipliers. ``kind`` names a solver made by
        :meth:`solver` (the ``"default"`` one is built with no presets on first use).
        ``lbg``, ``ubg``: constraint bounds of this solve (default the builder's,
        :attr:`lbg`, :attr:`ubg`; rows from :meth:`OCPBuilder.add_constraint`)."""
        s = self.solver(kind)
        args = dict(x0=np.clip(np.asarray(w0, dtype=float), lbw, ubw), p=np.asarray(p, float),
                    lbx=lbw, ubx=ubw, lbg=self.lbg if lbg is None else np.asarray(lbg, float),
                    ubg=self.ubg if ubg is None else np.asarray(ubg, float))
        if warm is not None:
            args.update(lam_x0=warm[0], lam_g0=warm[1])
        t0 = time.perf_counter()
        out = s(**args)
        dt = time.perf_counter() - t0
        st = s.stats()
        wv = np.asarray(out["x"], dtype=float).reshape(-1)
        status = ipopt_status(st, x=wv)
        return NLPSolve(success=status.success, message=status.message, status=status.status,
                        w=wv, lam_x=np.asarray(out["lam_x"], dtype=float).reshape(-1),
                        lam_g=np.asarray(out["lam_g"], dtype=float).reshape(-1),
                        g=np.asarray(out["g"], dtype=float).reshape(-1), f=float(out["f"]),
                        iterations=int(st.get("iter_count", 0)), seconds=dt,
                        t_nlp=sum(float(st.get(k, 0.0)) for k in _T_NLP_KEYS))

    def times(self, durations) -> np.ndarray:
        """Times of the state points for the phases' given durations (one per phase; a
        free-interval phase takes its ``N`` interval durations)."""
        tau = self.colloc.tau
        starts, lengths, t0 = [], [], 0.0
        for ph, D in zip(self.phases, durations):
            if ph.duration is not None:
                h = ph.element_lengths()
            elif ph.free_intervals:
                h = np.repeat(np.asarray(D, float) / ph.substeps, ph.substeps)
            else:
                h = np.full(ph.n_elements, float(D) / ph.n_elements)
            starts.append(t0 + np.concatenate([[0.0], np.cumsum(h)[:-1]]))
            lengths.append(h)
            t0 += float(np.sum(h))
        s, h = np.concatenate(starts), np.concatenate(lengths)
        return np.append((s[:, None] + h[:, None] * tau[None, :]).reshape(-1), t0)
