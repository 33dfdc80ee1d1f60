"""Brute-force HZD references for RABBIT, independent of the package's zero-dynamics module.

The surface is built here from the description alone (phase coefficients, actuated joints): with
``H = [c; H0]`` the configuration at phase variable theta is ``q = H^-1 [theta - c0; h(s)]``.
On it the five equations ``D ddq + C dq + G = B u`` are solved for ``(ddtheta, u)`` directly and
steps are integrated in time with solve_ivp (the touchdown event ``theta(q) = theta-``). From the
package only D, C dq + G (checked against sympy in test_rabbit) and the impact map (checked
against a KKT solve there) are used; kinematics and the impact come from ``rabbit_reference``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import rabbit_reference as ref


def surface_map(robot, gait):
    """(H^-1, c, c0) of the surface, from the robot's description (not from the gait)."""
    names = robot.coordinate_names
    coeffs = dict(robot.description.phase.coefficients)
    c = np.array([coeffs.get(n, 0.0) for n in names])
    H0 = np.zeros((robot.nu, robot.nq))
    for i, joint in enumerate(robot.description.actuated):
        H0[i, names.index(joint)] = 1.0
    return np.linalg.inv(np.vstack([c, H0])), c, robot.description.phase.offset


def surface_solve(robot, gait, theta, dtheta):
    """(ddtheta, u, q, dq, ddq) from the full dynamics with y = dy = ddy = 0."""
    Hinv, _, c0 = surface_map(robot, gait)
    delta = gait.delta_theta
    s = (theta - gait.theta_plus) / delta
    q = Hinv @ np.r_[theta - c0, gait.h(s)]
    d1 = Hinv @ np.r_[1.0, gait.dh(s) / delta]
    d2 = Hinv @ np.r_[0.0, gait.ddh(s) / delta**2]
    dq = d1 * dtheta
    D = robot.mass_matrix(q)
    n = robot.nonlinear_effects(q, dq)
    B = robot.input_matrix
    K = np.column_stack([D @ d1, -B])
    z = np.linalg.solve(K, -(D @ d2) * dtheta**2 - n)
    return z[0], z[1:], q, dq, d1 * z[0] + d2 * dtheta**2


def _integrate(robot, gait, theta0, rate0, dense=False):
    def rhs(t, z):
        return [z[1], surface_solve(robot, gait, z[0], z[1])[0]]

    def touchdown(t, z):
        return z[0] - gait.theta_minus

    touchdown.terminal = True

    def stall(t, z):
        return z[1]

    stall.terminal = True
    return solve_ivp(
        rhs,
        (0.0, 10.0),
        [theta0, rate0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        events=(touchdown, stall),
        dense_output=dense,
    )


def brute_force_map(robot, gait, dtheta_minus):
    """Touchdown rate -> next touchdown rate: impact, then a timed step on the surface."""
    _, c, c0 = surface_map(robot, gait)
    x_minus = gait.pre_impact_state(dtheta_minus)
    x_plus = robot.impact_map(x_minus).x_plus
    n = robot.nq
    sol = _integrate(robot, gait, float(c @ x_plus[:n] + c0), float(c @ x_plus[n:]))
    if len(sol.t_events[0]) == 0:
        return math.nan, math.nan
    return float(sol.y_events[0][0][1]), float(sol.t_events[0][0])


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
