"""The gait problem's objective and constraints evaluated numerically at the Chebyshev nodes
of a gait's zero dynamics (what SLSQP sees, and the summary every result carries).

:func:`evaluate_gait_constraints` returns the objective, a constraint vector (>= 0 when
satisfied) and one :class:`ConstraintValue` per constraint with its worst value and margin.
:func:`closed_form_orbit` gives the restricted map's fixed point without integration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import instance
from .problem import GaitDesign, GaitProblem, required_clearance
from .zero_dynamics import ZeroDynamics

__all__ = [
    "ConstraintValue",
    "closed_form_orbit",
    "evaluate_gait_constraints",
    "swing_heights",
]


@dataclass(frozen=True)
class ConstraintValue:
    """One constraint of the gait problem at the solution.

    Attributes:
        name: what is constrained.
        value: the worst value over the step (or the single value) in ``unit``.
        bound: the limit it is held to.
        kind: ``">="`` or ``"<="``.
        unit: unit of value and bound.
        margin: distance to the limit, positive when satisfied (same unit).
    """

    name: str
    value: float
    bound: float
    kind: str
    unit: str

    @property
    def margin(self) -> float:
        return self.value - self.bound if self.kind == ">=" else self.bound - self.value

    def satisfied(self, tol: float = 1e-6) -> bool:
        """True when the margin is >= -tol."""
        return bool(self.margin >= -tol)


def swing_heights(zd: ZeroDynamics, s: np.ndarray) -> np.ndarray:
    """Swing-foot heights [m] of ``zd``'s gait at phases ``s``, interpolated from the Chebyshev
    nodes (the height is smooth in s: accurate to round-off; the tests check it against the
    kinematics)."""
    return zd.swing_heights(np.asarray(s, dtype=float))


def closed_form_orbit(zd: ZeroDynamics) -> tuple[float, float, np.ndarray]:
    """``(slope, w-, w at the Chebyshev nodes)`` of the restricted map's fixed point.

    In closed form from the affine step map (no integration, no root search).

    Defined (and continuous in the gait) also where no orbit exists (then w- or w may be <= 0).
    """
    A, c = zd.step_map
    k = zd.impact_gain
    lam = A * k**2
    den = 1.0 - lam
    w_minus = c / den if abs(den) > 1e-12 else -1.0
    return lam, w_minus, zd.w_along_step(k**2 * w_minus, zd.grid.nodes)


def evaluate_gait_constraints(
    zd: ZeroDynamics,
    problem: GaitProblem,
    design: GaitDesign | None = None,
    orbit: tuple[float, float, np.ndarray] | None = None,
) -> tuple[float, np.ndarray, list[ConstraintValue]]:
    """Objective, constraint vector (>= 0 when satisfied) and named summary of a gait.

    The constraints are evaluated at the Chebyshev nodes of ``zd``. They stay defined (and
    continuous) when the orbit does not exist, so that an optimizer can recover from there.

    Args:
        zd: the gait's zero dynamics.
        problem: the bounds.
        design: the problem resolved for ``zd``'s robot (``None``: resolved here).
        orbit: ``(slope, w-, w at the nodes)`` of the fixed point; ``None`` computes them in
            closed form (:func:`closed_form_orbit`).
    """
    instance(zd, ZeroDynamics, "zd")
    instance(problem, GaitProblem, "problem")
    if design is not None:
        instance(design, GaitDesign, "design")
    p = problem
    d = design if design is not None else GaitDesign(zd.biped, p)
    gait = zd.gait
    biped = zd.biped
    terms = zd.node_terms
    lam, w_minus, w = orbit if orbit is not None else closed_form_orbit(zd)
    # Rates clipped at the stall margin keep the objective finite (and smooth) off the orbit.
    w_pos = np.maximum(w, p.min_speed_squared)
    u = terms.u0 + terms.u1 * w[:, None]
    tau = u @ d.motor_matrix.T  # motor torques of the inputs
    grf = terms.f0 + terms.f1 * w[:, None]
    fn, ft = grf[:, 1], grf[:, 0]
    # Impact: the impulse and the lift-off velocity scale with dtheta- (linear impact map).
    dtheta_m = zd.direction * math.sqrt(max(w_minus, p.min_speed_squared))
    unit = zd.unit_impact
    impulse = unit.impulse * dtheta_m
    liftoff = unit.swing_foot_velocity[1] * dtheta_m
    q_minus = zd.q_minus  # the touchdown posture and dq/dtheta there, from the zero dynamics
    foot_rate = biped.swing_foot_jacobian(q_minus) @ (zd.touchdown_tangent * dtheta_m)
    phases = d.clearance_phases()
    height = swing_heights(zd, phases)
    if p.ground_slope != 0.0:
        # On a slope every contact figure is read in the ground's frame (tangent, normal) and
        # the swing foot's clearance is its height above the slope line through the stance foot.
        c, s_ = math.cos(p.ground_slope), math.sin(p.ground_slope)
        to_ground = np.array([[c, s_], [-s_, c]])
        grf = grf @ to_ground.T
        fn, ft = grf[:, 1], grf[:, 0]
        impulse = to_ground @ impulse
        liftoff = float(to_ground[1] @ (unit.swing_foot_velocity * dtheta_m))
        foot_rate = to_ground @ foot_rate
        height = height - math.tan(p.ground_slope) * zd.swing_positions(phases)[:, 0]
    clearance_margin = height - required_clearance(d, phases)
    force_scale = biped.total_mass * biped.gravity
    g = [
        (p.max_slope**2 - lam**2),
        w_minus - p.min_speed_squared,
        liftoff,
        impulse[1],
        (p.mu * impulse[1] - impulse[0]) / 10.0,
        (p.mu * impulse[1] + impulse[0]) / 10.0,
        (-foot_rate[1] - p.min_touchdown_speed),
    ]
    if p.max_touchdown_speed is not None:
        g.append(p.max_touchdown_speed + foot_rate[1])
    if p.max_touchdown_swing_speed is not None:
        g += [
            p.max_touchdown_swing_speed - foot_rate[0],
            p.max_touchdown_swing_speed + foot_rate[0],
        ]
    torque = [
        ((d.u_max[j] - tau[:, j]) / d.u_max[j], (d.u_max[j] + tau[:, j]) / d.u_max[j])
        for j in range(biped.nu)
    ]
    joints = []
    if d.joint_limits:
        # On a dense grid, ends included (kinematics only, cheap): between the Chebyshev nodes
        # a Bezier curve can cross a limit that it meets at every node.
        q_dense = zd.surface_configurations(d.limit_phases())
        generic = q_dense @ d.generic_matrix.T - d.generic_offset
        for k, lo, hi in d.joint_limits:
            joints += [generic[:, k] - lo, hi - generic[:, k]]
    gvec = np.concatenate(
        [
            np.array(g),
            w - p.min_speed_squared,
            (fn - p.min_normal_force) / force_scale,
            (p.mu * fn - ft) / force_scale,
            (p.mu * fn + ft) / force_scale,
            *[c for pair in torque for c in pair],
            *joints,
            clearance_margin * 10.0,
        ]
    )
    # Objective on the clipped rates (defined even without an orbit).
    inv_rate = abs(gait.delta_theta) / np.sqrt(w_pos)
    period = zd.step_integral(inv_rate)
    step_length = float(biped.swing_foot_position(q_minus)[0])
    speed = step_length / period
    if p.target_speed is not None:
        gvec = np.concatenate(
            [
                gvec,
                [
                    speed - (p.target_speed - p.speed_tolerance),
                    (p.target_speed + p.speed_tolerance) - speed,
                ],
            ]
        )
    if p.objective == "torque_squared":
        cost = zd.step_integral((u**2).sum(axis=1) * inv_rate) / step_length
    elif p.objective == "cost_of_transport":
        rates = terms.dq_dtheta * (zd.direction * np.sqrt(w_pos))[:, None]
        power = np.abs(u * (rates @ biped.input_matrix)).sum(axis=1)
        cost = zd.step_integral(power * inv_rate) / (force_scale * step_length)
    else:  # electrical: the motors' power with winding losses, nothing regenerated
        rates = terms.dq_dtheta * (zd.direction * np.sqrt(w_pos))[:, None]
        electrical = tau * (rates @ d.joint_rate_matrix.T) + d.copper_loss * tau**2
        power = np.maximum(electrical, 0.0).sum(axis=1)
        cost = zd.step_integral(power * inv_rate) / (force_scale * step_length)
    ratio = np.abs(ft) / np.maximum(fn, 1e-12)
    summary = [
        ConstraintValue("|slope| of the restricted Poincare map", abs(lam), p.max_slope, "<=", "-"),
        ConstraintValue(
            "dtheta-^2 at the fixed point", w_minus, p.min_speed_squared, ">=", "rad^2/s^2"
        ),
        ConstraintValue(
            "min dtheta^2 along the step (no stall)",
            float(w.min()),
            p.min_speed_squared,
            ">=",
            "rad^2/s^2",
        ),
        ConstraintValue("min stance normal force", float(fn.min()), p.min_normal_force, ">=", "N"),
        ConstraintValue("max stance |F_T|/F_N", float(ratio.max()), p.mu, "<=", "-"),
        ConstraintValue("impact normal impulse", float(impulse[1]), 0.0, ">=", "N s"),
        ConstraintValue(
            "impact |F_T|/F_N", float(abs(impulse[0]) / max(impulse[1], 1e-12)), p.mu, "<=", "-"
        ),
        ConstraintValue("new swing foot lift-off velocity", float(liftoff), 0.0, ">=", "m/s"),
        ConstraintValue(
            "swing foot touchdown speed (downward)",
            float(-foot_rate[1]),
            p.min_touchdown_speed,
            ">=",
            "m/s",
        ),
    ]
    if p.max_touchdown_speed is not None:
        summary.append(
            ConstraintValue(
                "swing foot touchdown speed (downward), at most",
                float(-foot_rate[1]),
                p.max_touchdown_speed,
                "<=",
                "m/s",
            )
        )
    if p.max_touchdown_swing_speed is not None:
        summary.append(
            ConstraintValue(
                "swing foot horizontal speed at touchdown",
                float(abs(foot_rate[0])),
                p.max_touchdown_swing_speed,
                "<=",
                "m/s",
            )
        )
    summary.append(
        ConstraintValue(
            "peak motor torque / limit",
            float((np.abs(tau) / d.u_max).max()),
            1.0,
            "<=",
            "-",
        )
    )
    for (k, lo, hi), (low, high) in zip(
        d.joint_limits, zip(joints[::2], joints[1::2], strict=True), strict=True
    ):
        name = biped.description.generic_names[k]
        summary.append(
            ConstraintValue(
                f"{name} within [{lo:g}, {hi:g}] rad",
                float(min(low.min(), high.min())),
                0.0,
                ">=",
                "rad",
            )
        )
    if clearance_margin.size:  # a band over the whole step leaves nothing to clear
        summary.append(
            ConstraintValue(
                f"min swing-foot height over {1e3 * d.min_clearance:g} mm clearance outside s in "
                f"{list(d.scuff_band)}",
                float(clearance_margin.min()),
                0.0,
                ">=",
                "m",
            )
        )
    if p.target_speed is not None:
        summary.append(
            ConstraintValue(
                "|speed - target|", abs(speed - p.target_speed), p.speed_tolerance, "<=", "m/s"
            )
        )
    return float(cost), gvec, summary
