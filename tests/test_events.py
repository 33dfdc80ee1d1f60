"""The touchdown locator's start: the root of the guard's cubic Hermite interpolant."""

from __future__ import annotations

import math

import numpy as np
import pytest

from biped_pin.walking.events import hermite_root, newton_update


@pytest.mark.parametrize(
    "coeffs",
    [
        (0.3, -1.0, 0.0, 0.0),  # a line: the secant's root
        (0.2, -0.1, -0.9, 0.0),  # a parabola
        (0.05, 0.4, -2.0, 1.2),  # a cubic rising first, then falling through zero
        (1e-6, -2e-3, 1e-4, -5e-5),  # a touchdown's scales: micrometres in a fraction of a ms
    ],
)
def test_the_root_of_a_cubic_guard_is_exact(coeffs):
    """A cubic guard is its own Hermite interpolant: the root must be the polynomial's."""
    c0, c1, c2, c3 = coeffs
    h = 0.7e-3 if c0 < 1e-3 else 1.0  # [s]
    g = np.polynomial.Polynomial([c0, c1 / h, c2 / h**2, c3 / h**3])  # g(t), t in [0, h]
    dg = g.deriv()
    roots = [r.real for r in g.roots() if abs(r.imag) < 1e-12 and 0.0 < r.real <= h]
    assert g(0.0) > 0.0 >= g(h) and len(roots) == 1
    s = hermite_root(g(0.0), dg(0.0), g(h), dg(h), h)
    assert s * h == pytest.approx(roots[0], rel=1e-12, abs=1e-15 * h)


def test_a_quartic_guard_is_closer_than_the_secant():
    """On a non-cubic guard the Hermite root beats the secant by orders of magnitude."""
    h = 5e-3  # [s]: a walk's integrator step
    t_root = 0.6 * h
    g = np.polynomial.Polynomial.fromroots([t_root, -0.3, 0.4, 0.5]) * -1.0
    dg = g.deriv()
    ga, gb = g(0.0), g(h)
    assert ga > 0.0 > gb
    secant = ga / (ga - gb) * h
    s = hermite_root(ga, dg(0.0), gb, dg(h), h) * h
    assert abs(s - t_root) < 1e-3 * abs(secant - t_root)


def test_the_root_stays_in_the_interval_and_ends_are_roots():
    assert hermite_root(1.0, -1.0, 0.0, -1.0, 1.0) == pytest.approx(1.0, abs=1e-15)
    # Derivatives pointing the wrong way (a wiggle): the interpolant (1 - 2 s)(1 + 52 s - 52 s^2)
    # has its one root in [0, 1] at s = 1/2 exactly.
    assert hermite_root(1.0, 50.0, -1.0, 50.0, 1.0) == 0.5


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_slopes_give_the_secant(bad):
    assert hermite_root(1.0, bad, -3.0, -1.0, 1.0) == 0.25


def test_the_compiled_root_is_the_same_function_bit_for_bit():
    """The compiled backend compiles this very function; its roots must be the same bits."""
    from biped_pin.walking.backends.compiled import _hermite_root

    rng = np.random.default_rng(7)
    for _ in range(200):
        ga, gb = rng.uniform(1e-9, 1e-3), -rng.uniform(0.0, 1e-3)
        ra, rb = rng.normal(0.0, 0.5, 2)
        h = rng.uniform(1e-4, 1e-2)
        assert _hermite_root(ga, ra, gb, rb, h) == hermite_root(ga, ra, gb, rb, h)


def test_without_a_sign_change_the_clipped_secant():
    assert hermite_root(1.0, -1.0, 0.5, -1.0, 1.0) == 1.0  # both positive: secant 2, clipped
    assert hermite_root(-1.0, 0.0, -3.0, 0.0, 1.0) == 0.0  # both negative: secant -0.5
    assert hermite_root(1.0, 0.0, 1.0, 0.0, 1.0) == 0.5  # flat: the midpoint


def test_a_newton_update_below_the_tolerance_ends_the_search_where_it_is():
    # The update 3e-16 s is below the rounding of t = 4.4 s: before, that left the bracket and
    # the locator bisected; now t is the touchdown.
    t = 4.4
    t_next, lo, hi, done = newton_update(t, -1.1e-16, -0.37, 4.39, 4.41, 4.39, 1e-12)
    assert done and t_next == t and (lo, hi) == (4.39, t)


def test_a_newton_update_inside_the_bracket_is_taken():
    t_next, lo, hi, done = newton_update(1.0, 2e-6, -0.4, 0.9, 1.1, 0.9, 1e-12)
    assert not done and t_next == pytest.approx(1.0 + 5e-6, rel=1e-15) and (lo, hi) == (1.0, 1.1)


@pytest.mark.parametrize("rate", [0.0, 0.4])  # no slope, and one pointing out of the bracket
def test_a_newton_update_out_of_the_bracket_bisects(rate):
    t_next, lo, hi, done = newton_update(1.0, -2e-6, rate, 0.9, 1.1, 0.9, 1e-12)
    assert not done and (lo, hi) == (0.9, 1.0) and t_next == pytest.approx(0.95, rel=1e-15)


def test_at_the_sample_itself_the_search_goes_on():
    # A tiny update from the sample's own time must not end the search at the sample.
    t_next, lo, hi, done = newton_update(0.9, 1e-13, -1.0, 0.9, 1.1, 0.9, 1e-12)
    assert not done and (lo, hi) == (0.9, 1.1) and t_next == 0.9 + 1e-13
