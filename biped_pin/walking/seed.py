"""The report's gait, studied under the correct zero dynamics.

The student report (``shared/seed``) designed its gait with an 8-vector f (section V-A). This
module rebuilds that gait (:meth:`BezierGait.from_seed_vector`) and says what it really does: how
far it is from impact invariance, how deep the swing foot goes under the ground, which of the
package's gait constraints it violates, and the fixed point of the correct restricted Poincare map
next to the report's claimed ``dq1- = f2``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .._repr import compact_repr
from ..codec import to_json
from ..hzd.gait import (
    REPORT_SEED_VECTOR,
    BezierGait,
    InvarianceResidual,
    impact_invariance_residual,
)
from ..hzd.optimization import ConstraintValue, GaitProblem, evaluate_gait_constraints
from ..hzd.zero_dynamics import PeriodicOrbit, ZeroDynamics
from ..robot.model import PlanarBiped
from ..robot.robots import shipped_robot
from .controller import REPORT_GAINS, FeedbackLinearization
from .simulation import WalkResult, simulate

__all__ = [
    "ReportWalk",
    "SeedGaitAnalysis",
    "analyze_seed_gait",
    "report_pre_impact_state",
    "report_walk",
]

_PROFILE_SAMPLES = 401  # phase samples [-] of the swing-foot height profile


@dataclass(frozen=True)
class SeedGaitAnalysis:
    """What the report's gait does under the correct zero dynamics.

    Attributes:
        gait: the gait rebuilt from f.
        residual: its impact-invariance residual (output and velocity jumps, foot heights).
        min_swing_height: lowest swing-foot height over the whole step [m] (negative: under the
            ground).
        min_swing_height_phase: the phase s where it occurs [-].
        claimed_dq1_minus: the report's pre-impact rate f2 [rad/s].
        map_of_claimed: the correct restricted map applied to f2 [rad/s] (equal to f2 if f2 were a
            fixed point).
        orbit: the correct restricted fixed point and its orbit (or why there is none).
        constraints: the default :class:`GaitProblem` constraints evaluated on the gait.
    """

    gait: BezierGait
    residual: InvarianceResidual
    min_swing_height: float
    min_swing_height_phase: float
    claimed_dq1_minus: float
    map_of_claimed: float
    orbit: PeriodicOrbit
    constraints: tuple[ConstraintValue, ...]

    def __repr__(self) -> str:
        return compact_repr(
            self,
            "min_swing_height",
            "claimed_dq1_minus",
            "map_of_claimed",
            "constraints",
            orbit=self.orbit.exists,
        )

    def violated(self) -> list[ConstraintValue]:
        """The default gait constraints this gait violates."""
        return [c for c in self.constraints if not c.satisfied()]

    def to_dict(self) -> dict:
        """The figures as strict JSON (NaN as null): ``invariance_residual`` (its fields),
        ``min_swing_height`` [m], ``claimed_dq1_minus`` and ``map_of_claimed`` [rad/s],
        ``restricted_orbit`` (the orbit's figures) and ``violated_constraints`` (names)."""
        return to_json(
            {
                "invariance_residual": dataclasses.asdict(self.residual),
                "min_swing_height": self.min_swing_height,
                "claimed_dq1_minus": self.claimed_dq1_minus,
                "map_of_claimed": self.map_of_claimed,
                "restricted_orbit": self.orbit.figures(),
                "violated_constraints": [c.name for c in self.violated()],
            }
        )

    def summary(self) -> str:
        """A few lines for printing."""
        r = self.residual
        o = self.orbit
        lines = [
            "The report's gait (f of section V-A, f1 = -0.2819) under the correct zero dynamics:",
            f"  output jump at impact y+ = {np.round(r.output_jump, 4).tolist()} rad "
            f"(torso {r.output_jump[1]:+.3f} rad): not impact invariant",
            f"  velocity jump dy+ = {np.round(r.velocity_jump, 4).tolist()} rad/s "
            "per rad/s of dq1-",
            f"  swing foot at s = 0 and s = 1: {1e3 * r.swing_height_start:+.2f} mm and "
            f"{1e3 * r.swing_height_end:+.2f} mm (under the ground)",
            f"  lowest swing foot {1e3 * self.min_swing_height:+.2f} mm at s = "
            f"{self.min_swing_height_phase:.3f}",
            f"  claimed fixed point dq1- = {self.claimed_dq1_minus:.4f} rad/s; the correct "
            f"restricted map sends it to {self.map_of_claimed:.4f} rad/s",
        ]
        if o.exists:
            lines.append(
                f"  correct restricted fixed point: dq1- = {o.dtheta_minus:.4f} rad/s, slope "
                f"{o.slope:.4f}, period {o.period:.4f} s, speed {o.speed:.4f} m/s, peak torque "
                f"{o.peak_torque:.2f} N m (an orbit of the zero dynamics only: the real robot "
                "leaves the surface at every impact)"
            )
        else:
            lines.append(f"  {o.message}")
        bad = self.violated()
        if bad:
            lines.append("  violated gait constraints (default GaitProblem):")
            lines += [
                f"    {c.name}: {c.value:.4g} {c.unit} (limit {c.kind} {c.bound:.4g})" for c in bad
            ]
        return "\n".join(lines)


def analyze_seed_gait(
    biped: PlanarBiped | None = None, f: tuple[float, ...] = REPORT_SEED_VECTOR
) -> SeedGaitAnalysis:
    """Study the report's gait (or any seed vector f) on ``biped`` (default: the shipped robot)."""
    robot = biped if biped is not None else shipped_robot("three_link")
    gait = BezierGait.from_seed_vector(f)
    zd = ZeroDynamics(robot, gait)
    s = np.linspace(0.0, 1.0, _PROFILE_SAMPLES)
    heights = zd.interpolated_terms(s).swing_foot[:, 1]
    i = int(np.argmin(heights))
    claimed = float(f[1])
    problem = GaitProblem()
    _, _, constraints = evaluate_gait_constraints(zd, problem)
    return SeedGaitAnalysis(
        gait=gait,
        residual=impact_invariance_residual(robot, gait),
        min_swing_height=float(heights[i]),
        min_swing_height_phase=float(s[i]),
        claimed_dq1_minus=claimed,
        map_of_claimed=zd.restricted_map(claimed),
        orbit=zd.periodic_orbit(),
        constraints=tuple(constraints),
    )


def report_pre_impact_state(f: tuple[float, ...] = REPORT_SEED_VECTOR) -> np.ndarray:
    """The report's pre-impact state x_minus (section V-B, equation 70).

    ``q- = [f1, alpha2(5), alpha3(5)]``, ``dq1- = f2`` and ``dqi- = 4 (alpha_i(5) - alpha_i(4))
    dq1- / delq`` with ``delq = x_max - x_min = 2 f1``.
    """
    gait = BezierGait.from_seed_vector(f)
    a2, a3 = gait.alpha
    f1, f2 = float(f[0]), float(f[1])
    delq = 2.0 * f1
    M = gait.order
    return np.array(
        [
            f1,
            a2[M],
            a3[M],
            f2,
            M * (a2[M] - a2[M - 1]) * f2 / delq,
            M * (a3[M] - a3[M - 1]) * f2 / delq,
        ]
    )


@dataclass(frozen=True)
class ReportWalk:
    """The report's closed loop, reproduced.

    Attributes:
        gait: the gait as the report's code uses it: its f, with the phase measured from q1+ of
            the first impact (``s = (q1 - x_plus0[0]) / (q1- - x_plus0[0])``).
        controller: the report's controller (kp = 700, kd = 25, eps = 0.5).
        x_minus: the report's pre-impact state (equation 70).
        x_plus: its post-impact state, the start of the walk.
        walk: the walk with the report's phase guard and no contact checks (as its code).
        physical_walk: the same walk with the contact checks on (mu = 0.6, F_N > 0).
    """

    gait: BezierGait
    controller: FeedbackLinearization
    x_minus: np.ndarray
    x_plus: np.ndarray
    walk: WalkResult
    physical_walk: WalkResult

    def __repr__(self) -> str:
        return compact_repr(
            self,
            "x_minus",
            "x_plus",
            walk=self.walk.status,
            physical_walk=self.physical_walk.status,
        )

    def to_dict(self) -> dict:
        """The walks as strict JSON (NaN as null): ``walk`` (its ``status`` and per step
        ``dtheta_minus`` [rad/s], ``period`` [s], ``peak_torque`` [N m] and
        ``min_normal_force`` [N]) and ``physical_walk`` (``status``, ``message``)."""
        return to_json(
            {
                "walk": {
                    "status": self.walk.status.value,
                    "steps": [
                        {
                            "dtheta_minus": s.dtheta_minus,
                            "period": s.period,
                            "peak_torque": s.peak_torque,
                            "min_normal_force": float(s.grf[:, 1].min()),
                        }
                        for s in self.walk.steps
                    ],
                },
                "physical_walk": {
                    "status": self.physical_walk.status.value,
                    "message": self.physical_walk.message,
                },
            }
        )

    def summary(self) -> str:
        """Per-step figures and what the closed loop converges to."""
        lines = ["The report's 10 steps (phase guard, kp = 700, kd = 25, eps = 0.5):"]
        lines.append(
            f"{'step':>4} {'dq1- [rad/s]':>13} {'period [s]':>11} {'peak |u| [N m]':>15}"
            f" {'min F_N [N]':>12} {'max |y| [rad]':>14}"
        )
        for s in self.walk.steps:
            lines.append(
                f"{s.index:>4} {s.dtheta_minus:>13.5f} {s.period:>11.5f} {s.peak_torque:>15.1f}"
                f" {s.grf[:, 1].min():>12.1f} {np.abs(s.y).max():>14.4f}"
            )
        lines.append(f"status: {self.walk.status.value}: {self.walk.message}")
        if self.walk.finished_steps:
            lines.append(
                f"speed {self.walk.average_speed:.4f} m/s, cost of transport "
                f"{self.walk.cost_of_transport:.3f}"
            )
        lines.append(
            f"with contact checks (mu = 0.6): {self.physical_walk.status.value}: "
            f"{self.physical_walk.message}"
        )
        return "\n".join(lines)


def report_walk(
    biped: PlanarBiped | None = None, f: tuple[float, ...] = REPORT_SEED_VECTOR, steps: int = 10
) -> ReportWalk:
    """Reproduce the report's walk: its f, controller values and phase guard, from the impact
    of its pre-impact state (section V-B)."""
    robot = biped if biped is not None else shipped_robot("three_link")
    x_minus = report_pre_impact_state(f)
    x_plus = robot.impact_map(x_minus).x_plus
    seed = BezierGait.from_seed_vector(f)
    gait = BezierGait(seed.alpha, x_plus[0], seed.theta_minus, metadata=seed.metadata)
    controller = FeedbackLinearization(robot, gait, *REPORT_GAINS)
    walk = simulate(robot, controller, x_plus, steps, guard="phase", contact_checks=False)
    physical = simulate(robot, controller, x_plus, steps, guard="phase")
    return ReportWalk(gait, controller, x_minus, x_plus, walk, physical)
