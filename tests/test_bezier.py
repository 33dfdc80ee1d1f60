"""Bezier polynomials of the virtual constraints against independent references.

References written here: de Casteljau's algorithm and ``math.comb`` sums for the value, central
finite differences for the derivatives, closed-form endpoint identities, and the convex-hull
property of Bezier curves.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from biped_pin.hzd.bezier import bernstein, bezier, bezier_derivative, bezier_second_derivative

ORDERS = range(1, 9)
EPS = np.finfo(float).eps


def de_casteljau(alpha: np.ndarray, s: float) -> np.ndarray:
    """Value of each row's Bezier curve at s by repeated linear interpolation."""
    pts = [np.array(alpha[:, k], dtype=float) for k in range(alpha.shape[1])]
    while len(pts) > 1:
        pts = [(1.0 - s) * a + s * b for a, b in itertools.pairwise(pts)]
    return pts[0]


def comb_sum(alpha: np.ndarray, s: float) -> np.ndarray:
    """``sum_k alpha_k C(M, k) s^k (1 - s)^(M - k)`` with exact integer binomials."""
    order = alpha.shape[1] - 1
    total = np.zeros(alpha.shape[0])
    for k in range(order + 1):
        total += alpha[:, k] * math.comb(order, k) * s**k * (1.0 - s) ** (order - k)
    return total


def random_alpha(order: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (2, order + 1))


# Phases on a dyadic grid: s +/- 2^-p is then exact in binary floating point, so a central
# difference uses exactly the step it divides by.
S_GRID = np.arange(1, 64) / 64.0


@pytest.mark.parametrize("order", ORDERS)
def test_bezier_matches_de_casteljau_and_comb_sum_scalar(order):
    alpha = random_alpha(order, 100 + order)
    for s in [0.0, 1.0, 0.5, 0.123, 0.77, 1e-3, 1 - 1e-3]:
        value = bezier(alpha, s)
        assert value.shape == (2,)
        np.testing.assert_allclose(value, de_casteljau(alpha, s), rtol=0, atol=1e-13)
        np.testing.assert_allclose(value, comb_sum(alpha, s), rtol=0, atol=1e-13)


@pytest.mark.parametrize("order", ORDERS)
def test_bezier_matches_de_casteljau_vector(order):
    alpha = random_alpha(order, 200 + order)
    s = np.random.default_rng(order).uniform(0.0, 1.0, 37)
    s[:2] = [0.0, 1.0]
    values = bezier(alpha, s)
    assert values.shape == (2, s.size)
    expected = np.column_stack([de_casteljau(alpha, si) for si in s])
    np.testing.assert_allclose(values, expected, rtol=0, atol=1e-13)


@pytest.mark.parametrize("order", ORDERS)
def test_bernstein_basis_against_comb(order):
    s = np.linspace(0.0, 1.0, 11)
    basis = bernstein(order, s)
    assert basis.shape == (order + 1, s.size)
    for k in range(order + 1):
        expected = math.comb(order, k) * s**k * (1.0 - s) ** (order - k)
        np.testing.assert_allclose(basis[k], expected, rtol=1e-14, atol=1e-15)
    assert bernstein(order, 0.3).shape == (order + 1,)


@pytest.mark.parametrize("order", ORDERS)
def test_first_derivative_central_difference(order):
    alpha = random_alpha(order, 300 + order)
    amax = np.abs(alpha).max()
    d = 2.0**-20  # ~9.5e-7, near the optimum (3 eps |h| / |h'''|)^(1/3) for these orders
    fd = (bezier(alpha, S_GRID + d) - bezier(alpha, S_GRID - d)) / (2 * d)
    # Error bound: truncation d^2/6 max|h'''| with |h'''| <= M(M-1)(M-2) * 8 amax (third
    # differences of the points are <= 8 amax and a Bezier curve is a convex combination), plus
    # rounding 2 delta / (2 d) with delta = 4 (M+1) eps amax the error of one evaluation.
    delta = 4 * (order + 1) * EPS * amax
    bound = d**2 / 6 * order * (order - 1) * (order - 2) * 8 * amax + delta / d
    np.testing.assert_allclose(bezier_derivative(alpha, S_GRID), fd, rtol=0, atol=2 * bound)
    assert bound < 1e-7  # the test resolves errors far below any plausible bug


@pytest.mark.parametrize("order", ORDERS)
def test_second_derivative_central_difference(order):
    alpha = random_alpha(order, 400 + order)
    amax = np.abs(alpha).max()
    d = 2.0**-13  # ~1.2e-4, near the optimum (48 eps |h| / |h''''|)^(1/4) for these orders
    h0 = bezier(alpha, S_GRID)
    fd = (bezier(alpha, S_GRID + d) - 2 * h0 + bezier(alpha, S_GRID - d)) / d**2
    # Error bound: truncation d^2/12 max|h''''| with |h''''| <= M(M-1)(M-2)(M-3) * 16 amax, plus
    # rounding 4 delta / d^2 (delta as above). For M <= 3 the difference is exact but for rounding.
    delta = 4 * (order + 1) * EPS * amax
    bound = d**2 / 12 * order * (order - 1) * (order - 2) * (order - 3) * 16 * amax
    bound += 4 * delta / d**2
    np.testing.assert_allclose(bezier_second_derivative(alpha, S_GRID), fd, rtol=0, atol=2 * bound)
    assert bound < 1e-4


@pytest.mark.parametrize("order", ORDERS)
def test_second_derivative_is_derivative_of_first(order):
    alpha = random_alpha(order, 500 + order)
    d = 2.0**-20
    fd = (bezier_derivative(alpha, S_GRID + d) - bezier_derivative(alpha, S_GRID - d)) / (2 * d)
    # h' is of order M-1: same bound as for h with one order less and points scaled by 2 M.
    amax = 2 * order * np.abs(alpha).max()
    bound = d**2 / 6 * (order - 1) * (order - 2) * (order - 3) * 8 * amax
    bound += 4 * (order + 1) * EPS * amax / d
    np.testing.assert_allclose(bezier_second_derivative(alpha, S_GRID), fd, rtol=0, atol=2 * bound)


@pytest.mark.parametrize("order", ORDERS)
def test_endpoint_identities(order):
    a = random_alpha(order, 600 + order)
    M = order
    np.testing.assert_allclose(bezier(a, 0.0), a[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(bezier(a, 1.0), a[:, M], rtol=0, atol=1e-15)
    np.testing.assert_allclose(bezier_derivative(a, 0.0), M * (a[:, 1] - a[:, 0]), atol=1e-13)
    np.testing.assert_allclose(bezier_derivative(a, 1.0), M * (a[:, M] - a[:, M - 1]), atol=1e-13)
    if M >= 2:
        dd0 = M * (M - 1) * (a[:, 2] - 2 * a[:, 1] + a[:, 0])
        dd1 = M * (M - 1) * (a[:, M] - 2 * a[:, M - 1] + a[:, M - 2])
        np.testing.assert_allclose(bezier_second_derivative(a, 0.0), dd0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(bezier_second_derivative(a, 1.0), dd1, rtol=0, atol=1e-12)
    else:  # a straight line has no curvature
        np.testing.assert_array_equal(bezier_second_derivative(a, np.array([0.0, 0.5, 1.0])), 0.0)


@pytest.mark.parametrize("order", ORDERS)
def test_output_shapes(order):
    alpha = random_alpha(order, 700 + order)
    for fn in (bezier, bezier_derivative, bezier_second_derivative):
        assert fn(alpha, 0.4).shape == (2,)
        assert fn(alpha, np.float64(0.4)).shape == (2,)
        assert fn(alpha, np.linspace(0, 1, 7)).shape == (2, 7)
        assert fn(alpha, [0.1, 0.9]).shape == (2, 2)
        assert fn(alpha, np.array([0.3])).shape == (2, 1)
        # vector evaluation agrees with scalar evaluation column by column
        s = np.array([0.0, 0.25, 1.0])
        np.testing.assert_allclose(
            fn(alpha, s), np.column_stack([fn(alpha, si) for si in s]), rtol=0, atol=1e-13
        )


def test_bezier_of_one_output_row():
    alpha = random_alpha(4, 8)[:1]
    assert bezier(alpha, np.linspace(0, 1, 5)).shape == (1, 5)
    np.testing.assert_allclose(bezier(alpha, 0.3), de_casteljau(alpha, 0.3), atol=1e-14)


def test_linear_precision():
    """Equally spaced points on a line give the line itself: h(s) = a + (b - a) s."""
    for order in ORDERS:
        a, b = np.array([0.3, -1.0]), np.array([2.0, 0.5])
        alpha = np.column_stack([a + (b - a) * k / order for k in range(order + 1)])
        s = np.linspace(0, 1, 9)
        np.testing.assert_allclose(bezier(alpha, s), a[:, None] + np.outer(b - a, s), atol=1e-13)
        np.testing.assert_allclose(
            bezier_derivative(alpha, s), np.repeat((b - a)[:, None], s.size, 1), atol=1e-12
        )


# ----------------------------------------------------------------------- property tests
orders = st.integers(min_value=1, max_value=8)
phases = st.floats(min_value=0.0, max_value=1.0)


@settings(max_examples=150, deadline=None)
@given(order=orders, s=phases)
def test_bernstein_partition_of_unity_and_nonnegative(order, s):
    basis = bernstein(order, s)
    assert basis.shape == (order + 1,)
    assert math.isclose(float(basis.sum()), 1.0, rel_tol=0, abs_tol=1e-13)
    assert (basis >= 0.0).all()
    expected = [math.comb(order, k) * s**k * (1 - s) ** (order - k) for k in range(order + 1)]
    np.testing.assert_allclose(basis, expected, rtol=1e-12, atol=1e-300)


def _alpha_strategy():
    coord = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False)
    return orders.flatmap(lambda m: arrays(np.float64, (2, m + 1), elements=coord))


def _supporting_lines(points: np.ndarray):
    """All lines through two control points with every point on one side: the hull's edges."""
    tol = 1e-9
    for i, j in itertools.combinations(range(points.shape[1]), 2):
        edge = points[:, j] - points[:, i]
        length = math.hypot(*edge)
        if length < 1e-6:
            continue
        normal = np.array([-edge[1], edge[0]]) / length
        offsets = normal @ points - normal @ points[:, i]
        if (offsets <= tol).all():
            yield normal, float(normal @ points[:, i])
        elif (offsets >= -tol).all():
            yield -normal, float(-normal @ points[:, i])


@settings(max_examples=150, deadline=None)
@given(alpha=_alpha_strategy(), s=st.lists(phases, min_size=1, max_size=6))
def test_curve_in_convex_hull_of_control_points(alpha, s):
    values = bezier(alpha, np.array(s))
    tol = 1e-9
    # Each row (a 1-D curve) lies between its smallest and largest control point.
    lo, hi = alpha.min(axis=1), alpha.max(axis=1)
    assert (values >= lo[:, None] - tol).all()
    assert (values <= hi[:, None] + tol).all()
    # The planar curve (h2, h3) lies on the inner side of every edge of the control polygon's
    # convex hull (for a non-degenerate hull these half-planes intersect to the hull itself).
    for normal, offset in _supporting_lines(alpha):
        assert (normal @ values <= offset + tol).all()


@settings(max_examples=100, deadline=None)
@given(alpha=_alpha_strategy(), s=phases)
def test_bezier_equals_de_casteljau_property(alpha, s):
    np.testing.assert_allclose(bezier(alpha, s), de_casteljau(alpha, s), rtol=0, atol=1e-11)
