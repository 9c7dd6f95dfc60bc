"""An independent solver of the original equilibrium conditions, for cross-checks only.

It knows nothing of the chart: it solves the six equations
``Ma e3 = P B``, ``e3 . B = cos psi``, ``|e3| = |B| = 1`` for ``(e3, B)`` in R^6 by Powell's
hybrid method (scipy, MINPACK's ``hybrj`` with the exact Jacobian of the six equations: the
same method as with finite differences, 20 % cheaper) from many random starts, and keeps the
distinct converged solutions.
Like the multi-start approach of Meshkati & Fu (2014) it can miss solutions in principle; the
many starts make that unlikely away from folds.
"""

import numpy as np
from scipy.optimize import root


def equations(x, P, Ma, c):
    e3, B = x[:3], x[3:]
    return np.concatenate([Ma * e3 - P @ B, [e3 @ B - c, e3 @ e3 - 1, B @ B - 1]])


def jacobian(x, P, Ma, c):
    """The derivative of :func:`equations` with respect to ``(e3, B)`` (checked against central
    differences in tests/test_bruteforce.py)."""
    e3, B = x[:3], x[3:]
    J = np.zeros((6, 6))
    J[:3, :3] = Ma * np.eye(3)
    J[:3, 3:] = -P
    J[3, :3], J[3, 3:] = B, e3
    J[4, :3], J[5, 3:] = 2 * e3, 2 * B
    return J


def brute_force_equilibria(P, Ma, c, *, n_starts=300, seed=0, tol=1e-10):
    """Distinct solutions ``(e3, B)`` as an (n, 6) array."""
    rng = np.random.default_rng(seed)
    found = []
    for _ in range(n_starts):
        x0 = rng.normal(size=6)
        x0[:3] /= np.linalg.norm(x0[:3])
        x0[3:] /= np.linalg.norm(x0[3:])
        sol = root(equations, x0, args=(P, Ma, c), jac=jacobian, method="hybr", tol=1e-14)
        if np.max(np.abs(equations(sol.x, P, Ma, c))) > tol:
            continue
        if all(np.max(np.abs(sol.x - y)) > 1e-6 for y in found):
            found.append(sol.x)
    return np.array(found).reshape(-1, 6)
