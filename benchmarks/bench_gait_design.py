"""Gait design you can trust: IPOPT on exact derivatives against SLSQP on the same grids.

Run: ``python benchmarks/bench_gait_design.py [--quick]`` (``--quick``: every fourth speed, no
library).

1. RABBIT at every speed from 0.2 to 1.3 m/s (step 0.05) and the 3-link biped from 0.3 to
   1.2 m/s, each from the built-in start, with the default solver (IPOPT) and with
   ``solver="slsqp"`` (the package's solver before 0.3), the problem otherwise the same. A speed
   succeeds when all three checks hold: the solver converged, the dense check of every
   constraint on 2001 phases holds, and a 10-step closed-loop walk completes. Reported: the
   success fraction, the time per gait (solve, dense check, walk) and the final cost.
2. One RABBIT gait at 0.7 m/s from the built-in start, in a fresh program (its first solve in
   the process builds the program) and again; then warm-started from the 0.65 m/s solution.
3. The 3-link biped's default optimization (solve and dense check; the walk apart).
4. RABBIT's library over 0.2:1.3:0.05 on 2 workers.

Everything is measured in this run, on this machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import numpy as np

import biped_pin
from biped_pin import GaitProblem, build_library, optimize_gait, solve_gait, speed_grid

#: The issue's targets.
TARGET_RABBIT_LIBRARY_S = 60.0
TARGET_RABBIT_GAIT_S = 2.0
TARGET_RABBIT_WARM_S = 0.3
TARGET_THREE_LINK_S = 0.3


def grid(robot, speeds, solver: str) -> list[dict]:
    """Each speed from the built-in start; the three checks, times and costs."""
    rows = []
    for v in speeds:
        t0 = time.perf_counter()
        r = optimize_gait(robot, GaitProblem(target_speed=float(v), solver=solver))
        rows.append(
            {
                "speed": float(v),
                "success": r.success,
                "failed": r.failed,
                "time": time.perf_counter() - t0,
                "solve": r.timings.get("solve", 0.0),
                "cost": r.cost,
                "iterations": r.iterations,
            }
        )
        print(
            f"  {solver:5s} {v:5.2f} m/s  {'ok  ' if r.success else 'FAIL'} "
            f"{rows[-1]['time']:6.2f} s  cost {r.cost:10.2f}  {r.iterations:4d} it"
            + ("" if r.success else f"  failed: {', '.join(r.failed)}"),
            flush=True,
        )
    return rows


def summary(name: str, rows: dict[str, list[dict]]) -> None:
    print(f"\n{name}: success fraction, time per gait, cost (same speeds, same problem)")
    ok = {k: {r["speed"] for r in v if r["success"]} for k, v in rows.items()}
    for solver, table in rows.items():
        n = len(table)
        times = np.array([r["time"] for r in table])
        print(
            f"  {solver:5s}: {len(ok[solver])} of {n} succeed; time per gait median "
            f"{np.median(times):.2f} s, total {times.sum():.1f} s"
        )
    both = sorted(ok["ipopt"] & ok.get("slsqp", set()))
    if both:
        cost = {k: {r["speed"]: r["cost"] for r in v} for k, v in rows.items()}
        ratio = np.array([cost["ipopt"][v] / cost["slsqp"][v] for v in both])
        print(
            f"  where both succeed ({len(both)} speeds): IPOPT's cost / SLSQP's "
            f"{ratio.min():.4f} to {ratio.max():.4f} (median {np.median(ratio):.4f})"
        )


def one_gait() -> None:
    rabbit = biped_pin.rabbit()
    p = GaitProblem(target_speed=0.7)
    times = []
    for _ in range(2):
        t0 = time.perf_counter()
        r = solve_gait(rabbit, p)
        times.append(time.perf_counter() - t0)
    print("\nRABBIT, one gait at 0.7 m/s from the built-in start (solve and dense check)")
    print(f"  first in this process (builds the program): {times[0]:.2f} s")
    print(f"  again: {times[1]:.2f} s; {r.iterations} iterations, {r.refinements} refinements")
    met = times[1] <= TARGET_RABBIT_GAIT_S
    print(f"  target <= {TARGET_RABBIT_GAIT_S} s: {'met' if met else 'NOT met'}")
    neighbour = solve_gait(rabbit, dataclasses.replace(p, target_speed=0.65))
    t0 = time.perf_counter()
    warm = solve_gait(
        rabbit,
        dataclasses.replace(p, start=tuple(neighbour.x)),
        warm_start=neighbour.warm_start,
        phases=neighbour.extra_phases,
    )
    t_warm = time.perf_counter() - t0
    print(
        f"  warm-started from 0.65 m/s: {t_warm:.2f} s, {warm.iterations} iterations, "
        f"{warm.refinements} refinements, designed {warm.designed}"
    )
    met = t_warm <= TARGET_RABBIT_WARM_S
    print(f"  target <= {TARGET_RABBIT_WARM_S} s: {'met' if met else 'NOT met'}")


def three_link() -> None:
    biped = biped_pin.ThreeLinkBiped()
    solve_gait(biped)  # builds the program
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        r = solve_gait(biped)
        times.append(time.perf_counter() - t0)
    walked = optimize_gait(biped)
    print("\n3-link biped, the default optimization (solve and dense check)")
    print(
        f"  {min(times):.3f} s (best of 3), {r.iterations} iterations, cost {r.cost:.6f}; with "
        f"the 10-step walk {walked.wall_time:.3f} s, success {walked.success}"
    )
    met = min(times) <= TARGET_THREE_LINK_S
    print(f"  target <= {TARGET_THREE_LINK_S} s: {'met' if met else 'NOT met'}")


def library() -> None:
    rabbit = biped_pin.rabbit()
    t0 = time.perf_counter()
    lib = build_library(rabbit, speed_grid(0.2, 1.3, 0.05), workers=2)
    dt = time.perf_counter() - t0
    good = sum(e.success for e in lib.entries)
    print("\nRABBIT library 0.2:1.3:0.05 on 2 workers (design by continuation, then verification)")
    print(f"  {good} of {len(lib.entries)} speeds verified, {dt:.1f} s")
    met = dt <= TARGET_RABBIT_LIBRARY_S and good == len(lib.entries)
    print(f"  target 23 of 23 in <= {TARGET_RABBIT_LIBRARY_S} s: {'met' if met else 'NOT met'}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="every fourth speed, no library")
    parser.add_argument(
        "--ipopt-only", action="store_true", help="leave SLSQP's grids out (they take minutes)"
    )
    args = parser.parse_args(argv)
    solvers = ("ipopt",) if args.ipopt_only else ("ipopt", "slsqp")
    step = 4 if args.quick else 1
    robots = {
        "RABBIT": (biped_pin.rabbit(), speed_grid(0.2, 1.3, 0.05)[::step]),
        "3-link biped": (biped_pin.ThreeLinkBiped(), speed_grid(0.3, 1.2, 0.05)[::step]),
    }
    for name, (robot, speeds) in robots.items():
        optimize_gait(robot, GaitProblem(max_iterations=3, max_refinements=0, multistart=0))
        print(f"{name}: every speed from the built-in start")
        rows = {solver: grid(robot, speeds, solver) for solver in solvers}
        summary(name, rows)
    one_gait()
    three_link()
    if not args.quick:
        library()
    return 0


if __name__ == "__main__":
    sys.exit(main())
