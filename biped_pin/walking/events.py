"""Event location helpers shared by both backends (plain Python, also compiled by Numba).

The touchdown between two accepted integrator steps is found by Newton's method on the guard
``g(x(t))`` with re-integration from the earlier step. Its start is the root of the cubic
Hermite interpolant of the guard between the two steps (values and time derivatives at both
ends). On the shipped gait it lies 6.5e-10 s from the touchdown (the secant: 1.2e-5 s), so one
Newton update reaches the event tolerance (from the secant, two). :func:`newton_update` is the
locator's one decision per iteration (bracket, stop, step or bisection), the same code on both
backends.
"""

from __future__ import annotations

import math

__all__ = ["hermite_root", "newton_update"]

_ROOT_ITERATIONS = 60  # safeguarded Newton on the cubic: bisection alone halves to 1e-18
_ROOT_TOLERANCE = 1e-15  # in the unit interval [-]


def hermite_root(ga: float, ra: float, gb: float, rb: float, h: float) -> float:
    """Where in [0, 1] the cubic Hermite interpolant of a guard crosses zero.

    Args:
        ga: guard value at the interval's start (positive) [m or -].
        ra: its time derivative there [1/s times the guard's unit].
        gb: guard value at the end (zero or negative).
        rb: its time derivative there.
        h: the interval's length [s].

    Returns:
        The crossing as a fraction of the interval [-]: the root of the cubic bracketed by its
        end values (Newton's method, kept inside the bracket by bisection, stopped when its
        update is below :data:`_ROOT_TOLERANCE`). Without a sign change (not a crossing), or
        with a non-finite input, the secant fraction ``ga / (ga - gb)``, clipped to [0, 1].
    """
    secant = ga / (ga - gb) if ga != gb else 0.5
    secant = min(max(secant, 0.0), 1.0) if math.isfinite(secant) else 0.5
    da = h * ra
    db = h * rb
    if not (ga > 0.0 >= gb) or not (math.isfinite(ga + gb) and math.isfinite(da + db)):
        return secant
    lo = 0.0
    hi = 1.0
    s = secant
    for _ in range(_ROOT_ITERATIONS):
        s2 = s * s
        s3 = s2 * s
        p = (2.0 * s3 - 3.0 * s2 + 1.0) * ga + (s3 - 2.0 * s2 + s) * da
        p += (3.0 * s2 - 2.0 * s3) * gb + (s3 - s2) * db
        if p == 0.0:
            return s
        if p > 0.0:
            lo = s
        else:
            hi = s
        dp = (6.0 * s2 - 6.0 * s) * (ga - gb) + (3.0 * s2 - 4.0 * s + 1.0) * da
        dp += (3.0 * s2 - 2.0 * s) * db
        d = p / dp if dp != 0.0 else math.inf
        s_new = s - d
        # An update below the tolerance ends the search where it points, even when rounding
        # puts that on the bracket's end; only a real jump out of the bracket bisects.
        if abs(d) <= _ROOT_TOLERANCE:
            return min(max(s_new, lo), hi)
        if not (lo <= s_new <= hi):
            s_new = 0.5 * (lo + hi)
        if hi - lo <= _ROOT_TOLERANCE:
            return s_new
        s = s_new
    return s


def newton_update(
    t: float, g: float, rate: float, lo: float, hi: float, ta: float, tol: float
) -> tuple[float, float, float, bool]:
    """One iteration of the touchdown locator's safeguarded Newton method.

    Args:
        t: the current time [s], where the guard is ``g`` and its rate ``rate``.
        g: guard value at t [m or -].
        rate: its time derivative [unit/s].
        lo: the bracket's start (guard positive there) [s].
        hi: the bracket's end (guard zero or negative there) [s].
        ta: the sample the re-integrations start from [s].
        tol: the event tolerance [s].

    Returns:
        ``(t_next, lo, hi, done)``: the bracket with t in it; ``done`` when the Newton update is
        within ``tol`` and t is after the sample (t is then the touchdown, to the tolerance,
        and ``t_next`` is t); otherwise the Newton iterate, or the bracket's midpoint when that
        leaves the open bracket (an update below the rounding of t included) or is not finite.
    """
    if g > 0:
        lo = t
    else:
        hi = t
    step = -g / rate if rate != 0 else math.inf
    if abs(step) <= tol and t > ta:
        return t, lo, hi, True
    t_next = t + step
    if not (lo < t_next < hi) or not math.isfinite(t_next):
        t_next = 0.5 * (lo + hi)
    return t_next, lo, hi, False
