"""Brute-force references for the HZD layer: full dynamics with the outputs held at zero.

For any robot: the surface is built from the description (phase coefficients) and the inputs'
coordinates, ``q = H^-1 [theta - c0; h(s)]`` with ``H = [c; H0]``; on it the n equations
``D ddq + C dq + G = B u`` are solved for the n unknowns ``(ddtheta, u)`` directly (no
zero-dynamics coefficients), and steps are integrated in time with solve_ivp (touchdown at
``theta(q) = theta-``). Only the model's D, C dq + G (checked against sympy in test_symbolic and
test_rabbit) and impact map (checked against KKT solves) are used from the package.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import simpson, solve_ivp


def surface_map(robot, gait):
    """(H^-1, c, c0) of the surface, from the robot's description and inputs (not the gait)."""
    names = robot.coordinate_names
    coeffs = dict(robot.description.phase.coefficients)
    c = np.array([coeffs.get(n, 0.0) for n in names])
    H0 = np.zeros((robot.nu, robot.nq))
    for i, name in enumerate(robot.input_names):  # the outputs: the inputs' coordinates
        H0[i, names.index(name)] = 1.0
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


def independent_orbit_check(biped, gait, guess, n_times=1501):
    """Every figure a gait constraint speaks of, computed without the zero-dynamics module.

    The fixed point comes from a root search on the brute-force return map (``guess`` only
    brackets it), the slope from a central difference of that map, the orbit from a timed
    integration; forces from Newton's law on the centre of mass, heights from the
    CONVENTIONS.md formula, the impact from the symbolic KKT system.
    """
    import pinocchio as pin
    from scipy.optimize import brentq

    from symbolic_reference import derive, impact_kkt

    r = biped.params.leg_length

    def residual(v):
        return brute_force_map(biped, gait, v)[0] - v

    root = brentq(residual, guess * 0.95, guess * 1.05, xtol=1e-13, rtol=1e-13)
    h = 1e-4
    slope = (
        brute_force_map(biped, gait, root + h)[0] - brute_force_map(biped, gait, root - h)[0]
    ) / (2 * h)
    x_minus = gait.pre_impact_state(root)
    p = biped.params
    sym = derive(p.leg_mass, p.hip_mass, p.torso_mass, p.leg_length, p.torso_length, p.gravity)
    dqe_plus, impulse, x_plus = impact_kkt(sym, x_minus)

    def rhs(t, z):
        return [z[1], surface_solve(biped, gait, z[0], z[1])[0]]

    def touchdown(t, z):
        return z[0] - gait.theta_minus

    touchdown.terminal = True
    sol = solve_ivp(
        rhs,
        (0.0, 10.0),
        [x_plus[0], x_plus[3]],
        method="DOP853",
        rtol=1e-11,
        atol=1e-11,
        events=touchdown,
        dense_output=True,
    )
    period = float(sol.t_events[0][0])
    t = np.linspace(0.0, period, n_times)
    z = sol.sol(t)
    u = np.empty((n_times, 2))
    grf = np.empty((n_times, 2))
    height = np.empty(n_times)
    for i in range(n_times):
        _, ui, q, dq, ddq = surface_solve(biped, gait, z[0, i], z[1, i])
        u[i] = ui
        pin.centerOfMass(biped.model, biped.data, *biped.floating_state(q, dq, ddq))
        acom = biped.data.acom[0][[0, 2]]
        grf[i] = biped.total_mass * (acom + np.array([0.0, biped.gravity]))
        height[i] = r * math.cos(q[0]) - r * math.cos(q[0] + q[1])
    q1m, q2m = x_minus[0], x_minus[1]
    dq1m, dq2m = x_minus[3], x_minus[4]
    foot_vz = -r * math.sin(q1m) * dq1m + r * math.sin(q1m + q2m) * (dq1m + dq2m)
    step_length = -r * math.sin(q1m) + r * math.sin(q1m + q2m)
    return {
        "dtheta_minus": root,
        "slope": slope,
        "period": period,
        "s": (z[0] - gait.theta_plus) / gait.delta_theta,
        "dq1": z[1],
        "t": t,
        "u": u,
        "grf": grf,
        "height": height,
        "impulse": impulse,
        "liftoff": float(dqe_plus[4]),
        "touchdown_vz": foot_vz,
        "step_length": step_length,
        "cost": float(simpson((u**2).sum(axis=1), x=t)) / step_length,
    }
