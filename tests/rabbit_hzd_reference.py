"""Brute-force HZD references for RABBIT, independent of the package's zero-dynamics module.

The surface and the timed steps are ``hzd_reference``'s (built from the description, not from
the gait code); kinematics and the impact come from the sympy ``rabbit_reference``.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

import rabbit_reference as ref
from hzd_reference import _integrate, brute_force_map, surface_map, surface_solve


def independent_orbit_check(robot, gait, guess, n_times=801):
    """Every figure the RABBIT gait's constraints speak of, computed without the zero-dynamics
    module: fixed point by a root search on the brute-force map, slope by a central difference,
    the orbit by a timed integration, forces from Newton's law on the centre of mass, heights
    and velocities from the sympy kinematics, the impact from the sympy KKT system."""
    import pinocchio as pin

    root = brentq(
        lambda v: brute_force_map(robot, gait, v)[0] - v,
        guess * 0.95,
        guess * 1.05,
        xtol=1e-13,
        rtol=1e-13,
    )
    h = 1e-4
    slope = (
        brute_force_map(robot, gait, root + h)[0] - brute_force_map(robot, gait, root - h)[0]
    ) / (2 * h)
    _, c, c0 = surface_map(robot, gait)
    n = robot.nq
    x_minus = gait.pre_impact_state(root)
    q_minus, dq_minus = x_minus[:n], x_minus[n:]
    kkt = ref.impact(q_minus, dq_minus)
    sol = _integrate(
        robot, gait, float(c @ kkt["q_swapped"] + c0), float(c @ kkt["dq_swapped"]), dense=True
    )
    period = float(sol.t_events[0][0])
    t = np.linspace(0.0, period, n_times)
    z = sol.sol(t)
    u = np.empty((n_times, robot.nu))
    grf = np.empty((n_times, 2))
    height = np.empty(n_times)
    q_all = np.empty((n_times, n))
    for i in range(n_times):
        _, u[i], q, dq, ddq = surface_solve(robot, gait, z[0, i], z[1, i])
        q_all[i] = q
        pin.centerOfMass(robot.model, robot.data, *robot.floating_state(q, dq, ddq))
        grf[i] = robot.total_mass * (robot.data.acom[0][[0, 2]] + [0.0, robot.gravity])
        height[i] = ref.positions(q)["toe_left"][1]
    foot_velocity = ref.swing_toe_jacobian(q_minus) @ dq_minus
    return {
        "dtheta_minus": root,
        "slope": slope,
        "period": period,
        "s": (z[0] - gait.theta_plus) / gait.delta_theta,
        "dtheta": z[1],
        "u": u,
        "grf": grf,
        "height": height,
        "q": q_all,
        "impulse": kkt["impulse"],
        "liftoff": kkt["right_toe_velocity"][1],
        "touchdown_velocity": foot_velocity,
        "step_length": ref.positions(q_minus)["toe_left"][0],
    }
