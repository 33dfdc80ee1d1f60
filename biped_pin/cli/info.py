"""``biped-pin info`` (the model at a sample state) and ``biped-pin seed`` (the report's gait)."""

from __future__ import annotations

import argparse

import numpy as np

from ..robot.model import PlanarBiped
from ..walking.reports import robot_to_dict
from .base import EXIT_OK
from .common import any_robot, emit, fmt, three_link_robot

__all__ = [
    "INFO_DQ_SCALE",
    "INFO_HIP_RATES",
    "INFO_IMPACT_STRIDE",
    "INFO_STRIDE",
    "info_cmd",
    "sample_states",
    "seed_cmd",
]

#: ``biped-pin info``'s sample state: the robot's standing posture (every robot has one, see
#: PlanarBiped.standing_configuration) with the swing leg forward by INFO_STRIDE [rad], and a
#: pre-impact state with both feet on the ground, the stance hip turning at INFO_HIP_RATES[0]
#: and the swing hip at INFO_HIP_RATES[1] [rad/s] about +y (the hip moving forward, the torso
#: upright). For the 3-link biped this is (-0.25, 0.5, pi + 0.25, -1.2, 1.5, 1.2).
INFO_STRIDE = -0.1  # rad: the stance leg ahead of the hip, the swing leg behind
INFO_IMPACT_STRIDE = 0.25  # rad
INFO_HIP_RATES = (1.2, -0.3)  # rad/s
INFO_DQ_SCALE = 0.5  # rad/s, the sample velocity's entries: +-0.5 alternating


def sample_states(biped: PlanarBiped) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, dq, x_minus) for ``info``, built from the robot's own posture (see INFO_*)."""
    q = biped.standing_configuration(INFO_STRIDE)
    dq = INFO_DQ_SCALE * (-1.0) ** np.arange(biped.nq)
    d = biped.description
    dg = np.zeros(biped.nq)
    for leg, rate in zip(d.legs, INFO_HIP_RATES, strict=True):
        dg[1 + d.joint_names.index(leg.joints[0])] = biped.axis_sign * rate
    q_minus = biped.standing_configuration(INFO_IMPACT_STRIDE)
    dq_minus = biped.from_generic(dg) - biped.from_generic(np.zeros(biped.nq))
    return q, dq, np.r_[q_minus, dq_minus]


def info_cmd(args: argparse.Namespace) -> int:
    """``biped-pin info``: the model, its matrices at a sample state and a sample impact."""
    biped = any_robot(args)
    q, dq, x_minus = sample_states(biped)
    impact = biped.impact_map(x_minus)
    if args.html is not None:
        from ..views.visualization import export_pose_html

        # The pre-impact posture: both feet on the ground, legs apart.
        export_pose_html(biped, x_minus[: biped.nq], args.html)
    if args.json:
        emit(robot_to_dict(biped, q, dq, x_minus))
        return EXIT_OK
    print(biped.summary())
    print(f"\nSample state ({', '.join(biped.coordinate_names)})")
    print(f"  q = {fmt(q)} rad, dq = {fmt(dq)} rad/s")
    print(f"Mass matrix D(q) [kg m^2] (CRBA, stance foot held):\n{fmt(biped.mass_matrix(q))}")
    print(f"Coriolis matrix C(q, dq) [kg m^2/s]:\n{fmt(biped.coriolis_matrix(q, dq))}")
    print(f"Gravity vector G(q) [N m]: {fmt(biped.gravity_vector(q))}")
    print(f"Hip {fmt(biped.hip_position(q))} m, swing foot {fmt(biped.swing_foot_position(q))} m")
    print(f"Input matrix B (inputs {', '.join(biped.input_names)}):\n{fmt(biped.input_matrix)}")
    print(f"\nImpact at x- = {fmt(x_minus)}")
    print(f"  x+ (after impact and leg swap) = {fmt(impact.x_plus)}")
    print(
        f"  impulse [F_T, F_N] = {fmt(impact.impulse)} N s, |F_T|/F_N = {impact.friction_ratio:.3f}"
    )
    print(f"  new swing foot velocity = {fmt(impact.swing_foot_velocity)} m/s")
    print(f"  valid impact (F_N > 0, friction cone mu = 0.6, lift-off): {impact.is_valid(0.6)}")
    return EXIT_OK


def seed_cmd(args: argparse.Namespace) -> int:
    """``biped-pin seed``: the report's gait and its walk, and what is wrong with them."""
    from ..walking.seed import analyze_seed_gait, report_walk

    biped = three_link_robot(args)
    analysis = analyze_seed_gait(biped)
    rep = report_walk(biped, steps=args.steps)
    if args.json:
        emit({**analysis.to_dict(), **rep.to_dict()})
    else:
        print(analysis.summary())
        print()
        print(rep.summary())
    return EXIT_OK
