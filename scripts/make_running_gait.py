"""Regenerate RABBIT's shipped running gait (``biped_pin/data/rabbit_running_gait.json``).

Run: ``python scripts/make_running_gait.py [--check]``. It solves the shipped running problem
(``biped_pin/data/rabbit_running_problem.toml``: 1.0 m/s, mu = 0.7, a flight of at least
0.06 s) by full-order collocation from the built-in start, verifies it (dense re-integration and
constraints, a 10-step run on Pinocchio), runs the full-order Poincare analysis and writes the
gait with those figures. With ``--check`` it writes nothing and exits non-zero when the fresh
solution differs from the shipped file by more than ``COEFFICIENT_TOLERANCE`` in any Bezier
coefficient.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np

import biped_pin
from biped_pin.hzd.hybrid_gait import shipped_collocation
from biped_pin.hzd.hybrid_io import load_hybrid_gait, save_hybrid_gait, shipped_hybrid_gait_path

#: Largest allowed difference [rad] between a fresh solution and the shipped coefficients.
COEFFICIENT_TOLERANCE = 1e-6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the shipped gait only")
    args = parser.parse_args(argv)
    robot = biped_pin.rabbit()
    problem, settings = shipped_collocation("rabbit", "running")
    design = biped_pin.optimize_running_gait(robot, problem, settings)
    print(design.message)
    if not design.success:
        print("the shipped running problem did not solve; nothing written", file=sys.stderr)
        return 1
    gait = design.gait
    path = shipped_hybrid_gait_path("rabbit", "running")
    if args.check:
        shipped = load_hybrid_gait(path)
        diff = max(
            float(np.abs(a.alpha - b.alpha).max())
            for a, b in zip(shipped.domains, gait.domains, strict=True)
        )
        print(f"largest coefficient difference from the shipped gait: {diff:.3e} rad")
        return 0 if diff <= COEFFICIENT_TOLERANCE else 1
    poincare = biped_pin.running_poincare(robot, gait, mu=problem.mu)
    metadata = dict(gait.metadata)  # what optimize_running_gait records, and the analysis
    metadata["verification"] = {
        **metadata["verification"],
        "poincare": {
            "stable": poincare.stable,
            "spectral_radius": poincare.spectral_radius,
            "eigenvalue_moduli": [float(abs(v)) for v in poincare.eigenvalues],
            "period": poincare.period,
        },
    }
    save_hybrid_gait(path, dataclasses.replace(gait, metadata=metadata), robot)
    print(f"stable: largest |eigenvalue| {poincare.spectral_radius:.4f}")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
