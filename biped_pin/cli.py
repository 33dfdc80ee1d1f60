"""The ``biped-pin`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np

from .exceptions import BipedError
from .model import ThreeLinkBiped

__all__ = ["main"]

#: A sample configuration for ``biped-pin info``: stance leg back, swing leg forward, torso
#: leaning forward by 0.1 rad [rad] (q1, q2, q3).
SAMPLE_Q = (0.1, -0.2, np.pi - 0.2)
SAMPLE_DQ = (-1.0, 0.5, 0.3)  # rad/s
#: A sample pre-impact state: swing foot on the ground ahead of the stance foot (q2 = -2 q1),
#: torso upright (lean pi - q1 - q3 = 0), hip moving forward, swing leg swinging forward.
SAMPLE_X_MINUS = (-0.25, 0.5, np.pi + 0.25, -1.2, 1.5, 1.2)


def _fmt(a: np.ndarray) -> str:
    return np.array2string(np.asarray(a), precision=5, suppress_small=True, max_line_width=100)


def _info(args: argparse.Namespace) -> int:
    biped = ThreeLinkBiped(args.urdf) if args.urdf else ThreeLinkBiped()
    q, dq = np.array(SAMPLE_Q), np.array(SAMPLE_DQ)
    x_minus = np.array(SAMPLE_X_MINUS)
    impact = biped.impact_map(x_minus)
    if args.json:
        out = {
            "model": {"source": biped.source, "params": biped.params.__dict__},
            "q": q.tolist(),
            "dq": dq.tolist(),
            "mass_matrix": biped.mass_matrix(q).tolist(),
            "gravity_vector": biped.gravity_vector(q).tolist(),
            "impact": {
                "x_minus": x_minus.tolist(),
                "x_plus": impact.x_plus.tolist(),
                "impulse": impact.impulse.tolist(),
                "swing_foot_velocity": impact.swing_foot_velocity.tolist(),
                "valid": impact.is_valid(),
            },
        }
        print(json.dumps(out, indent=2))
        return 0
    print(biped.summary())
    print(f"\nSample state q = {_fmt(q)} rad, dq = {_fmt(dq)} rad/s")
    print(f"Mass matrix D(q) [kg m^2] (CRBA):\n{_fmt(biped.mass_matrix(q))}")
    print(f"Coriolis matrix C(q, dq) [kg m^2/s]:\n{_fmt(biped.coriolis_matrix(q, dq))}")
    print(f"Gravity vector G(q) [N m]: {_fmt(biped.gravity_vector(q))}")
    print(f"Hip {_fmt(biped.hip_position(q))} m, swing foot {_fmt(biped.swing_foot_position(q))} m")
    print(f"\nImpact at x- = {_fmt(x_minus)}")
    print(f"  x+ (after impact and leg swap) = {_fmt(impact.x_plus)}")
    print(
        f"  impulse [F_T, F_N] = {_fmt(impact.impulse)} N s, "
        f"|F_T|/F_N = {impact.friction_ratio:.3f}"
    )
    print(f"  new swing foot velocity = {_fmt(impact.swing_foot_velocity)} m/s")
    print(f"  valid impact (F_N > 0, friction cone mu = 0.6, lift-off): {impact.is_valid(0.6)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``biped-pin``."""
    parser = argparse.ArgumentParser(
        prog="biped-pin",
        description="HZD walking for planar bipeds on Pinocchio.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    info = sub.add_parser("info", help="print the model, its mass matrix and a sample impact")
    info.add_argument("--urdf", help="URDF of a 3-link biped (default: the shipped one)")
    info.add_argument("--json", action="store_true", help="machine-readable output")
    info.set_defaults(func=_info)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``biped-pin``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        args = parser.parse_args(["info", *([] if argv is None else argv)])
    try:
        return int(args.func(args))
    except BipedError as exc:
        print(f"biped-pin: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
