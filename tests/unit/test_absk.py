"""CachedAbsK (solvers/absk.py) is StripOperator.absK_apply bit for bit."""

import numpy as np
import pytest

from barcontact.fem.fastdiag import ENDS, StripOperator
from barcontact.solvers.absk import CachedAbsK


@pytest.mark.parametrize("ends", ENDS)
@pytest.mark.parametrize("nx, ny", [(8, 3), (33, 5)])
def test_cached_absK_is_bit_identical(ends, nx, ny):
    op = StripOperator(nx, ny, 1.0 / nx, 0.1 / ny, 0.05, 1346.0, 384.6, ends)
    n = op.nx * (op.ny + 1) + op.nw
    rng = np.random.default_rng(7)
    cached = CachedAbsK(op)
    for d in (np.abs(rng.standard_normal(n)), np.ones(n), np.zeros(n)):
        assert np.array_equal(cached(d), op.absK_apply(d))
