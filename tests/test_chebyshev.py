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


def test_the_cumulative_matrix_is_numpys_chebint():
    grid = ChebyshevGrid(48)
    values = np.random.default_rng(3).normal(size=(5, 48))
    expected = cheb.chebint(grid.coefficients(values), lbnd=-1.0, scl=0.5, axis=-1)
    np.testing.assert_allclose(grid.cumulative_integral(values), expected, rtol=0, atol=1e-13)


@pytest.mark.parametrize("width", [48, 49])  # interpolants and their antiderivatives
def test_cached_bases_give_the_recurrences_values(width):
    grid = ChebyshevGrid(48)
    c = np.random.default_rng(width).normal(size=(3, width)) / np.arange(1, width + 1)
    for s in (grid.nodes, grid.uniform(101), grid.uniform(401)):
        np.testing.assert_allclose(grid.at(c, s), grid.evaluate(c, s), rtol=0, atol=1e-13)
    np.testing.assert_allclose(grid.at(c, 1.0), grid.evaluate(c, 1.0), rtol=0, atol=1e-13)
    assert grid.uniform(101) is ChebyshevGrid(48).uniform(101)  # shared, read-only
    assert not grid.uniform(101).flags.writeable
    other = np.linspace(0.0, 1.0, 101)  # an array not from uniform(): the recurrence itself
    assert np.array_equal(grid.at(c, other), grid.evaluate(c, other))
