"""One optimal-control layer for every controlled problem of symswim.

A controlled ODE ``x' = f(x, u)`` with a piecewise-constant control ``u`` (``nu``
components, shared by every system) is transcribed by direct collocation:

* :func:`collocation` — the coefficients (CasADi's Radau or Legendre points), the one source
  of them;
* :func:`element_function` — the residuals of one element (collocation equations and
  continuity), mapped over every element;
* :class:`Layout` — named blocks of the decision vector ``w``;
* :class:`Phase` — control intervals, elements per interval, a fixed or free duration (one
  variable, or one per interval), free controls or a *hold* (the control fixed);
* :class:`OCPBuilder` — phases and the control first, then one or several *systems* (swimmers,
  or scenarios of one swimmer; each with its own states, for example the quaternion and,
  optionally, a position, scaled by ``scale``; with ``jumps`` its state jumps by a given
  expression at chosen phase boundaries, as the position after a steady stretch that is not
  collocated), then terminal constraints (:meth:`~OCPBuilder.add_constraint`, on
  :attr:`SystemStates.final` or a phase end; it returns the slice of its rows in ``g``, whose
  bounds a solve may set anew: :meth:`OCP.solve` ``lbg``, ``ubg``), path
  constraints (:meth:`~OCPBuilder.add_path_constraint`), extra variables and an objective;
  :meth:`~OCPBuilder.build` freezes the NLP into an :class:`OCP`;
* :class:`OCP` — solved many times with new bounds (start states), parameters and guesses
  (:meth:`~OCP.solve` returns an :class:`NLPSolve`), with Ipopt solvers from the presets of
  :mod:`symswim.nlp` (:meth:`~OCP.solver`).

Users: :class:`symswim.transition.TransitionOCP` (one swimmer or several scenarios,
a free-duration phase and a settling hold), the MPC of :mod:`symswim.feedback`, both
formulations of group steering (:func:`symswim.group.steer`, and
:func:`symswim.group.steer_phases` with one phase per leg and the steady legs as jumps), and the
periodic-orbit BVP of :mod:`symswim.periodic` (its collocation coefficients).

Examples
--------
A double integrator brought from rest at 0 to rest at 1 in minimum time, with ``|u| <= 1``
and a path constraint ``v <= 0.8``: the exact answer accelerates to 0.8, coasts and brakes,
``T = 0.8 + 1 / 0.8 = 2.05``; 30 control intervals of equal length come within 0.1 % of it.
(The transition OCP of :mod:`symswim.transition` is the same with the quaternion ODE of a
swimmer, a settling hold and a terminal region.)

>>> import casadi as ca
>>> from symswim.ocp import OCPBuilder, Phase
>>> x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
>>> f = ca.Function("f", [x, u], [ca.vertcat(x[1], u)])
>>> b = OCPBuilder([Phase(N=30, bounds=(0.5, 10.0))], nu=1, u_bounds=([-1.0], [1.0]))
>>> s = b.add_system(f, nx=2)
>>> b.add_constraint(s.final - ca.DM([1.0, 0.0]), 0.0, 0.0)   # its rows in g
slice(240, 242, None)
>>> b.add_path_constraint(ca.Function("v", [x], [x[1]]), -ca.inf, 0.8)
>>> b.minimise(b.duration())
>>> ocp = b.build()
>>> lbw, ubw = ocp.bounds(x0=[[0.0, 0.0]])
>>> sol = ocp.solve(ocp.guess(durations=[3.0]), lbw=lbw, ubw=ubw, kind="default")
>>> sol.success, round(float(ocp.layout.get(sol.w, "durations")[0]), 3)
(True, 2.051)
"""

from .builder import OCP, NLPSolve, OCPBuilder, SystemStates, VariableBounds
from .collocation import SCHEMES, CollocationScheme, collocation
from .element import call_rhs, element_function
from .layout import Block, Layout
from .phases import Phase

__all__ = ["CollocationScheme", "collocation", "SCHEMES", "element_function", "call_rhs",
           "Block", "Layout", "Phase", "OCPBuilder", "OCP", "SystemStates", "NLPSolve",
           "VariableBounds"]
