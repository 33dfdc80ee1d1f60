"""The HZD layer's speed against a straightforward baseline timed in the same run.

Run: ``python benchmarks/bench_gait.py``.

1. One restricted-map evaluation of the shipped gait: biped-pin builds the zero dynamics and
   finds the fixed point and slope in closed form (one Chebyshev quadrature). The baseline
   integrates the same zero dynamics with ``solve_ivp`` (q1 as the independent variable, rtol
   1e-10), finds the fixed point with ``brentq`` and the slope by a central difference.
2. The default gait optimization from its default start with SLSQP (``solver="slsqp"``: the
   closed-form evaluation is what it speeds up), and the same SLSQP loop whose every evaluation
   finds the orbit the baseline way (root search on the integrated map, central-difference
   slope, integrated rates at the constraint nodes). The default solver, IPOPT on exact
   derivatives, is measured against SLSQP in ``bench_gait_design.py``.

Ratios are baseline / biped-pin (> 1: biped-pin is faster).
"""

from __future__ import annotations

import itertools
import math
import sys
import time
import timeit

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import biped_pin
from biped_pin.hzd.solvers.slsqp import Evaluator

REPEATS = 5
OPT_REPEATS = 3  # runs of the default optimization (the best is reported)
RTOL = 1e-10  # relative tolerance of the baseline's integrations
BRACKET_FACTORS = (1.0, 0.97, 1.03, 0.93, 1.08, 0.88, 1.15, 0.8, 1.25, 0.7, 1.4, 1.6, 2.0)
TARGET_MAP_MS = 1.0  # compiled-inner-loop issue target for one restricted-map evaluation
TARGET_OPTIMIZATION_S = 0.3  # compiled-inner-loop issue target for the default optimization
TARGET_RABBIT_MAP_MS = 10.0  # issue target: RABBIT restricted-map evaluation
TARGET_RABBIT_OPTIMIZATION_S = 10.0  # issue target: RABBIT gait optimization


def baseline_step(zd: biped_pin.ZeroDynamics, dtheta_plus: float, q1_eval=None):
    """Integrate dq1 over q1 from q1+ to q1- (d dq1 / d q1 = ddq1 / dq1)."""
    g = zd.gait

    def rhs(q1, z):
        return [zd.acceleration(q1, z[0]) / z[0]]

    sol = solve_ivp(
        rhs,
        (g.theta_plus, g.theta_minus),
        [dtheta_plus],
        rtol=RTOL,
        atol=RTOL,
        method="DOP853",
        dense_output=q1_eval is not None,
    )
    if not sol.success or sol.status != 0:
        return math.nan, None
    return float(sol.y[0, -1]), sol


def baseline_orbit(zd: biped_pin.ZeroDynamics, guess: float):
    """Fixed point (root search), slope (central difference) and the dq1 profile."""
    k = zd.impact_gain

    def residual(v):
        nxt, _ = baseline_step(zd, k * v)
        return nxt - v  # NaN when the step stalls

    # Bracket the root by stepping out from the guess (stalled steps give NaN and are skipped).
    tried = []
    for factor in BRACKET_FACTORS:
        v = guess * factor
        r = residual(v)
        if math.isfinite(r):
            tried.append((v, r))
            tried.sort()
            pairs = itertools.pairwise(tried)
            change = [(a, b) for a, b in pairs if a[1] * b[1] <= 0]
            if change:
                break
    else:
        raise ValueError("no sign change of the return map: no fixed point found")
    (lo, _), (hi, _) = change[0]
    root = brentq(residual, lo, hi, xtol=1e-12)
    h = 1e-5
    slope = (baseline_step(zd, k * (root + h))[0] - baseline_step(zd, k * (root - h))[0]) / (2 * h)
    return root, slope


def time_map(biped, gait) -> tuple[float, float, float, float]:
    def ours():
        return biped_pin.ZeroDynamics(biped, gait).periodic_orbit()

    orbit = ours()

    def baseline():
        zd = biped_pin.ZeroDynamics(biped, gait)
        return baseline_orbit(zd, orbit.dtheta_minus * 1.05)

    t_ours = min(timeit.repeat(ours, number=10, repeat=REPEATS)) / 10
    t_base = min(timeit.repeat(baseline, number=1, repeat=REPEATS))
    root, slope = baseline()
    return t_ours, t_base, abs(root - orbit.dtheta_minus), abs(slope - orbit.slope)


class BaselineEvaluator(Evaluator):
    """Every evaluation finds the orbit by integration and root search."""

    guess = None  # rad/s; the first one is 1 rad/s in the walking direction

    def orbit(self, zd):
        if self.guess is None:
            self.guess = zd.direction * 1.0
        try:
            root, slope = baseline_orbit(zd, self.guess)
        except (ValueError, RuntimeError):
            return None
        self.guess = root
        w_minus = root**2
        dtheta_plus = zd.impact_gain * root
        q1_nodes = zd.gait.theta_plus + zd.grid.nodes * zd.gait.delta_theta
        _, sol = baseline_step(zd, dtheta_plus, q1_eval=q1_nodes)
        if sol is None:
            return None
        w_nodes = sol.sol(q1_nodes)[0] ** 2
        return slope, w_minus, w_nodes


def main() -> int:
    robots = {
        "3-link biped": (biped_pin.ThreeLinkBiped(), biped_pin.default_gait(), TARGET_MAP_MS),
        "RABBIT": (biped_pin.rabbit(), biped_pin.rabbit_gait(), TARGET_RABBIT_MAP_MS),
    }
    for name, (biped, gait, target) in robots.items():
        t_ours, t_base, err_root, err_slope = time_map(biped, gait)
        print(f"{name}: one restricted-map evaluation (fixed point and slope of the shipped gait)")
        print(f"  biped-pin (closed form):          {t_ours * 1e3:8.2f} ms")
        print(f"  baseline (solve_ivp + brentq):     {t_base * 1e3:8.2f} ms")
        print(
            f"  ratio {t_base / t_ours:.1f}x; baseline agrees to {err_root:.1e} rad/s, "
            f"{err_slope:.1e}"
        )
        print(f"  target <= {target} ms: {'met' if t_ours * 1e3 <= target else 'NOT met'}")

    biped = robots["3-link biped"][0]
    slsqp = biped_pin.GaitProblem(solver="slsqp")
    ours = biped_pin.solve_gait(biped, slsqp)
    # Best of a few runs: the first also loads the compiled kernels from numba's cache.
    t_opt = min(
        timeit.repeat(lambda: biped_pin.solve_gait(biped, slsqp), number=1, repeat=OPT_REPEATS)
    )
    t0 = time.perf_counter()
    base = biped_pin.solve_gait(biped, slsqp, _solver_options={"evaluator": BaselineEvaluator})
    t_opt_base = time.perf_counter() - t0
    print("\n3-link biped: default gait optimization from the default start (SLSQP)")
    print(
        f"  biped-pin: {t_opt:6.2f} s, {ours.iterations} iterations, {ours.evaluations} "
        f"evaluations, cost {ours.cost:.4f}, success {ours.success}"
    )
    print(
        f"  baseline:  {t_opt_base:6.2f} s, {base.iterations} iterations, {base.evaluations} "
        f"evaluations, cost {base.cost:.4f}, success {base.success}"
    )
    diff = float(np.abs(ours.gait.alpha - base.gait.alpha).max())
    per_ours = t_opt / ours.evaluations
    per_base = t_opt_base / base.evaluations
    print(
        f"  per evaluation: biped-pin {per_ours * 1e3:.2f} ms, baseline {per_base * 1e3:.1f} ms, "
        f"ratio {per_base / per_ours:.0f}x"
    )
    print(f"  whole loop ratio {t_opt_base / t_opt:.1f}x; coefficient difference {diff:.1e} rad")
    if not base.success:
        violated = ", ".join(c.name for c in base.violated())
        print(
            "  the baseline loop did not converge (its finite-difference gradients of integrated, "
            "root-searched quantities are too noisy for the line search); it stopped with: "
            f"{violated or base.message}"
        )
    met = t_opt <= TARGET_OPTIMIZATION_S
    print(f"  target <= {TARGET_OPTIMIZATION_S} s: {'met' if met else 'NOT met'}")

    rabbit = robots["RABBIT"][0]
    t0 = time.perf_counter()
    res = biped_pin.solve_gait(rabbit, biped_pin.GaitProblem(solver="slsqp", target_speed=0.3))
    t_rabbit = time.perf_counter() - t0
    print("\nRABBIT: gait optimization at 0.3 m/s from the default start (SLSQP)")
    print(
        f"  biped-pin: {t_rabbit:6.2f} s, {res.iterations} iterations, {res.evaluations} "
        f"evaluations ({t_rabbit / res.evaluations * 1e3:.2f} ms each), cost {res.cost:.4f}, "
        f"success {res.success}"
    )
    print(
        f"  {t_rabbit / t_opt:.1f}x the 3-link optimization's time; per evaluation "
        f"{t_rabbit / res.evaluations / per_ours:.1f}x"
    )
    met = t_rabbit <= TARGET_RABBIT_OPTIMIZATION_S
    print(f"  target <= {TARGET_RABBIT_OPTIMIZATION_S} s: {'met' if met else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
