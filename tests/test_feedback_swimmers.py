"""Issue 27 item 5 (session 7): the perturbed swimmers of the closed-loop studies keep what the
perturbation does not touch (``M11``, the name, the ``[physical]`` data)."""

import numpy as np

from symswim import load_swimmer
from symswim.swimmer import Physical
from symswim.transition import perturbed_swimmers


def test_perturbed_swimmers_keep_M11_name_and_physical():
    A = load_swimmer("A").with_physical(Physical(length=10e-6, moment=1e-12))
    for s in perturbed_swimmers(A, 3, rel=0.03, angle_deg=3.0, seed=4) + perturbed_swimmers(
            A, 2, rel=0.03, angle_deg=3.0, seed=4, bistable_at=(0.015, 0.01)):
        assert s.name == A.name and s.source == A.source
        np.testing.assert_array_equal(s.M11, A.M11)
        assert s.physical == A.physical
        assert s.drag is None   # the drag blocks as given are not the perturbed mobility's
        assert not np.allclose(s.M12, A.M12)   # and it is perturbed


def test_perturbed_swimmers_draws_unchanged():
    """The blocks and magnetisation are the same draws as before the fix (values recorded at
    892f38d, where the copies were bare ``Swimmer.from_mobility(M12, M22, m)``)."""
    A = load_swimmer("A")
    s = perturbed_swimmers(A, 2, rel=0.03, angle_deg=3.0, seed=0)[1]
    np.testing.assert_allclose(s.magnetisation, REF_M, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.M12[0], REF_M12_ROW0, rtol=1e-12, atol=0)


REF_M = [0.6802341842280282, -0.7290397741915929, 0.07604250294605065]
REF_M12_ROW0 = [-0.0006682896901633924, 0.0, -0.0007654477256916665]
