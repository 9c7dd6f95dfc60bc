"""The shared brute-force reference solver of tests/bruteforce.py: its exact Jacobian."""

import numpy as np
from bruteforce import equations, jacobian

import symswim


def test_jacobian_matches_central_differences():
    """The Jacobian handed to MINPACK's hybrj against central differences of the six equations
    at random points (second-order differences: agreement to ~1e-9 at step 1e-6)."""
    rng = np.random.default_rng(3)
    P = symswim.load_swimmer("A").P
    for _ in range(5):
        x, Ma, c = rng.normal(size=6), rng.uniform(0, 0.1), rng.uniform(-1, 1)
        h = 1e-6
        fd = np.column_stack([(equations(x + h * e, P, Ma, c) - equations(x - h * e, P, Ma, c))
                              / (2 * h) for e in np.eye(6)])
        np.testing.assert_allclose(jacobian(x, P, Ma, c), fd, atol=1e-8)
