"""Full-order collocation of RABBIT's walking and running gaits, and the choice of scheme.

Run: ``python benchmarks/bench_collocation.py [--quick]`` (``--quick``: no scheme comparison).

1. RABBIT's shipped walking problem (0.7 m/s) by full-order collocation from the built-in start
   (Legendre-Gauss-Radau, the default), beside the reduced-order optimizer of the same problem
   (the package's walking optimizer, the baseline): wall time (program build, solves and
   refinements, dense re-integration), cost and period of both.
2. RABBIT's shipped running problem (1.0 m/s, flight >= 0.06 s) from the built-in start.
3. The scheme: Hermite-Simpson against Radau on the walking problem: time, cost's and period's
   distance from the reduced-order optimum, and the dense re-integration's distance from the
   nodes.

Every figure is measured in this run, on this machine; the first collocation in the process
(the planar tree's compiled kernels loaded) is run once before the timings.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import biped_pin
from biped_pin import CollocationSettings, collocate_gait, solve_gait
from biped_pin.hzd.hybrid_gait import shipped_collocation

#: The issue's targets [s].
TARGET_WALKING_S = 10.0
TARGET_RUNNING_S = 30.0


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the scheme comparison")
    args = parser.parse_args()
    robot = biped_pin.rabbit()
    walking, w_settings = shipped_collocation("rabbit", "walking")
    running, r_settings = shipped_collocation("rabbit", "running")
    collocate_gait(robot, walking, "walking", dataclasses.replace(w_settings, max_refinements=0))

    print("1. RABBIT walking at 0.7 m/s, from the built-in start")
    col, t_col = timed(lambda: collocate_gait(robot, walking, "walking", w_settings))
    ro, t_ro = timed(lambda: solve_gait(robot, walking))
    print(
        f"  collocation (Radau {w_settings.stance_intervals} x {w_settings.degree}): "
        f"{t_col:.2f} s ({col.iterations} iterations, {col.refinements} refinements), cost "
        f"{col.gait.cost:.4f}, period {col.gait.period:.6f} s, success {col.success}"
    )
    print(
        f"  reduced order (baseline): {t_ro:.2f} s, cost {ro.orbit.cost:.4f}, period "
        f"{ro.orbit.period:.6f} s; collocation / reduced order: {t_col / t_ro:.2f}x"
    )
    print(
        f"  target <= {TARGET_WALKING_S:g} s: {'met' if t_col <= TARGET_WALKING_S else 'NOT met'}"
    )

    print("2. RABBIT running at 1.0 m/s, from the built-in start")
    run, t_run = timed(lambda: collocate_gait(robot, running, "running", r_settings))
    g = run.gait
    print(
        f"  {t_run:.2f} s ({run.iterations} iterations), cost {g.cost:.2f}, period "
        f"{g.period:.6f} s, flight {g.flight_time:.4f} s, success {run.success}; "
        f"{t_run / t_ro:.2f}x the reduced-order walking design"
    )
    print(
        f"  target <= {TARGET_RUNNING_S:g} s: {'met' if t_run <= TARGET_RUNNING_S else 'NOT met'}"
    )
    if args.quick:
        return

    print("3. The scheme, on the walking problem (distance from the reduced-order optimum)")
    for settings in (
        CollocationSettings(scheme="hermite-simpson", stance_intervals=40),
        CollocationSettings(scheme="hermite-simpson", stance_intervals=80),
        CollocationSettings(scheme="radau", stance_intervals=8, degree=5),
        w_settings,
    ):
        r, t = timed(lambda s=settings: collocate_gait(robot, walking, "walking", s))
        reduced = solve_gait(
            robot, dataclasses.replace(walking, max_refinements=0), phases=r.extra_phases
        )
        name = (
            f"Hermite-Simpson {settings.stance_intervals}"
            if settings.scheme == "hermite-simpson"
            else f"Radau {settings.stance_intervals} x {settings.degree}"
        )
        print(
            f"  {name:22s} {t:6.2f} s  cost {abs(r.gait.cost / reduced.orbit.cost - 1):.1e}  "
            f"period {abs(r.gait.period / reduced.orbit.period - 1):.1e}  re-integration "
            f"{r.reintegration_error:.1e}"
        )


if __name__ == "__main__":
    main()
