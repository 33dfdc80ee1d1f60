"""The Chebyshev helper's compiled evaluation against numpy's chebval (the same recurrence)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import chebyshev as cheb

from biped_pin._chebyshev import ChebyshevGrid


@pytest.mark.parametrize("shape", [(1,), (2,), (48,), (3, 48), (2, 5), (4, 1)])
@pytest.mark.parametrize("s", [0.3, 1.0, np.linspace(-0.1, 1.1, 9), np.zeros((2, 3))])
def test_evaluate_is_numpys_chebval_to_the_last_bit(shape, s):
    c = np.random.default_rng(len(shape) * 10 + shape[-1]).normal(size=shape)
    x = 2.0 * np.asarray(s, dtype=float) - 1.0
    expected = cheb.chebval(x, c.T if c.ndim > 1 else c, tensor=True)
    got = ChebyshevGrid.evaluate(c, s)
    assert np.shape(got) == np.shape(expected)
    assert np.array_equal(got, expected)


def test_a_series_integrates_and_evaluates_a_polynomial_exactly():
    grid = ChebyshevGrid(16)
    s = grid.nodes
    values = 3 * s**2 - 2 * s + 1  # int_0^s = s^3 - s^2 + s
    F = grid.cumulative_integral(values)
    probe = np.linspace(0, 1, 7)
    np.testing.assert_allclose(grid.evaluate(F, probe), probe**3 - probe**2 + probe, atol=1e-14)
