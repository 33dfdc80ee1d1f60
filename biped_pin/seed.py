"""The report's gait, studied under the correct zero dynamics.

The student report (``shared/seed``) designed its gait with an 8-vector f (section V-A). This
module rebuilds that gait (:meth:`BezierGait.from_seed_vector`) and says what it really does: how
far it is from impact invariance, how deep the swing foot goes under the ground, which of the
package's gait constraints it violates, and the fixed point of the correct restricted Poincare map
next to the report's claimed ``dq1- = f2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .gait import REPORT_SEED_VECTOR, BezierGait, InvarianceResidual, impact_invariance_residual
from .model import ThreeLinkBiped
from .optimization import ConstraintValue, GaitProblem, evaluate_gait_constraints
from .zero_dynamics import PeriodicOrbit, ZeroDynamics

__all__ = ["SeedGaitAnalysis", "analyze_seed_gait"]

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

    def violated(self) -> list[ConstraintValue]:
        """The default gait constraints this gait violates."""
        return [c for c in self.constraints if not c.satisfied()]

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
                f"  correct restricted fixed point: dq1- = {o.dq1_minus:.4f} rad/s, slope "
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
    biped: ThreeLinkBiped | None = None, f: tuple[float, ...] = REPORT_SEED_VECTOR
) -> SeedGaitAnalysis:
    """Study the report's gait (or any seed vector f) on ``biped`` (default: the shipped robot)."""
    robot = biped if biped is not None else ThreeLinkBiped()
    gait = BezierGait.from_seed_vector(f)
    zd = ZeroDynamics(robot, gait)
    s = np.linspace(0.0, 1.0, _PROFILE_SAMPLES)
    heights = zd.interpolated_terms(s).swing_foot[:, 1]
    i = int(np.argmin(heights))
    claimed = float(f[1])
    problem = GaitProblem()
    _, _, constraints = evaluate_gait_constraints(zd, problem, robot.params.max_torque)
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
