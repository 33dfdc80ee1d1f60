"""Regenerate the gaits shipped with biped-pin (``biped_pin/data/*.json``).

Run: ``python scripts/make_default_gait.py [--robot three_link|rabbit] [--check]``. It solves the
robot's shipped problem (``biped_pin/data/<robot>_gait_problem.toml``: the 3-link biped's is the
default :class:`biped_pin.GaitProblem`, RABBIT's order 5 at 0.7 m/s with mu = 0.5, ...) from the
problem's built-in start, verifies it (dense check, a 10-step walk) and writes the result. With
``--check`` it writes nothing and exits non-zero when the fresh solution differs from the shipped
file by more than ``COEFFICIENT_TOLERANCE`` in any coefficient or in theta-.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import biped_pin
from biped_pin.hzd import gait_io
from biped_pin.hzd.problem import shipped_problem

#: Largest allowed difference [rad] between a fresh solution and the shipped coefficients.
COEFFICIENT_TOLERANCE = 1e-6
PATHS = {"three_link": gait_io.default_gait_path, "rabbit": gait_io.rabbit_gait_path}


def solve(robot: str = "three_link") -> biped_pin.GaitOptimizationResult:
    """Solve a shipped robot's shipped problem (and verify the gait)."""
    return biped_pin.optimize_gait(biped_pin.shipped_robot(robot), shipped_problem(robot))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", choices=sorted(PATHS), default="three_link")
    parser.add_argument("--check", action="store_true", help="compare with the shipped gait only")
    args = parser.parse_args(argv)
    result = solve(args.robot)
    print(result.message)
    print(f"cost {result.cost:.6g}, {result.iterations} iterations, {result.wall_time:.2f} s")
    if not result.success:
        print("the shipped problem did not solve; nothing written", file=sys.stderr)
        return 1
    path = PATHS[args.robot]()
    if args.check:
        shipped = biped_pin.load_gait(path)
        diff = max(
            float(np.abs(shipped.alpha - result.gait.alpha).max()),
            abs(shipped.theta_minus - result.gait.theta_minus),
        )
        print(f"largest difference from the shipped gait: {diff:.3e} rad")
        return 0 if diff <= COEFFICIENT_TOLERANCE else 1
    biped_pin.save_gait(path, result.gait, biped_pin.shipped_robot(args.robot))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
