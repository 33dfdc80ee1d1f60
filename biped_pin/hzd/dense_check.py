"""Every constraint of a gait problem checked on a dense grid of phases, not only where the
optimizer looked.

The optimizer imposes the path constraints (stance force and friction, torques, no stall,
clearance, joint limits) at a finite set of phases; between them a gait can violate them (a
friction ratio of 0.604 against mu = 0.6 between the Chebyshev nodes, a knee bending backward by
0.04 mrad). :func:`dense_check` evaluates each one on ``problem.dense_samples`` uniform phases
(>= 2000, both ends included) from the robot's dynamics at each phase (not from an interpolant
of the nodes), together with the point constraints (impact impulse in the friction cone,
lift-off, touchdown speeds, stability margin, speed), and returns the worst margin of each and
the phases where any is violated (where a refinement adds constraint points).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._repr import compact_repr
from .constraints import ConstraintValue, closed_form_orbit
from .problem import GaitDesign
from .zero_dynamics import ZeroDynamics

__all__ = ["DenseCheck", "DenseMargin", "dense_check"]

#: Tolerances of the dense check, by the unit of the constraint: what "holds" means.
TOLERANCES = {
    "-": 1e-8,  # ratios (friction ratio against mu, torque against its limit) and the slope
    "N": 1e-6,  # forces
    "rad": 1e-6,  # joint angles
    "m": 1e-7,  # clearance
    "m/s": 1e-8,  # speeds
    "N s": 1e-9,  # impulses
    "rad^2/s^2": 1e-9,  # phase rates squared
}


@dataclass(frozen=True)
class DenseMargin:
    """The worst value of one constraint over the dense grid.

    Attributes:
        key: what the constraint is in the optimizer's terms (``"friction"``,
            ``"torque:<joint>"``, ``"joint:<joint>"``, ...; see
            :class:`~biped_pin.hzd.transcription.NLPRow`).
        name: what is constrained, in words.
        value: the worst value [unit].
        bound: the limit [unit].
        kind: ``">="`` or ``"<="``.
        unit: the unit of value and bound.
        phase: the phase of the worst value [-] (NaN for a constraint at one instant).
        tolerance: the violation the check accepts [unit].
        violated_phases: the worst phase of every run of violating samples [-].
    """

    key: str
    name: str
    value: float
    bound: float
    kind: str
    unit: str
    phase: float = math.nan
    tolerance: float = 0.0
    violated_phases: tuple[float, ...] = ()

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def margin(self) -> float:
        """Distance to the limit, positive when satisfied [unit]."""
        return self.value - self.bound if self.kind == ">=" else self.bound - self.value

    @property
    def holds(self) -> bool:
        """True when the margin is at least ``-tolerance``."""
        return bool(self.margin >= -self.tolerance)

    def as_constraint(self) -> ConstraintValue:
        """The same figure as a :class:`~biped_pin.hzd.constraints.ConstraintValue`."""
        return ConstraintValue(self.name, self.value, self.bound, self.kind, self.unit)


@dataclass(frozen=True)
class DenseCheck:
    """The dense check of a gait: one :class:`DenseMargin` per constraint.

    Attributes:
        samples: phase samples of the path constraints.
        margins: every constraint's worst value and margin.
        message: ``"holds"`` or the violated constraints in words.
    """

    samples: int
    margins: tuple[DenseMargin, ...]
    message: str

    def __repr__(self) -> str:
        return compact_repr(self, "holds", "samples", "margins", "message")

    @property
    def holds(self) -> bool:
        """True when every constraint holds within its tolerance."""
        return all(m.holds for m in self.margins)

    def violated(self) -> list[DenseMargin]:
        """The constraints that do not hold."""
        return [m for m in self.margins if not m.holds]

    def violated_phases(self) -> tuple[float, ...]:
        """The phases [-] where a path constraint is violated (sorted, distinct)."""
        return tuple(sorted({s for m in self.violated() for s in m.violated_phases}))

    def margin(self, name: str) -> DenseMargin:
        """The margin of the constraint whose name starts with ``name``.

        Raises:
            KeyError: when no constraint has that name.
        """
        for m in self.margins:
            if m.name.startswith(name):
                return m
        raise KeyError(name)


def _path(key, name, values, bound, kind, unit, s) -> DenseMargin:
    """The worst of ``values`` at phases ``s``, and the worst phase of each violating run."""
    values = np.asarray(values, dtype=float)
    tol = TOLERANCES[unit]
    margin = values - bound if kind == ">=" else bound - values
    bad = ~(margin >= -tol)  # NaN counts as violated
    worst = int(np.nanargmin(margin)) if np.isfinite(margin).any() else 0
    runs = []
    if bad.any():
        edges = np.flatnonzero(np.diff(np.r_[0, bad.astype(int), 0]))
        for start, stop in zip(edges[::2], edges[1::2], strict=True):
            part = margin[start:stop]
            k = start + (int(np.nanargmin(part)) if np.isfinite(part).any() else 0)
            runs.append(float(s[k]))
    return DenseMargin(
        key,
        name,
        float(values[worst]) if values.size else math.nan,
        float(bound),
        kind,
        unit,
        float(s[worst]) if values.size else math.nan,
        tol,
        tuple(runs),
    )


def _point(key, name, value, bound, kind, unit) -> DenseMargin:
    return DenseMargin(
        key, name, float(value), float(bound), kind, unit, math.nan, TOLERANCES[unit]
    )


def dense_check(zd: ZeroDynamics, design: GaitDesign) -> DenseCheck:
    """Check every constraint of ``design`` on ``zd``'s gait at ``problem.dense_samples`` phases.

    The rates come from the closed-form fixed point of the restricted map; torques, forces,
    the swing foot and the joints come from the robot's dynamics evaluated at every sample.

    Returns:
        A :class:`DenseCheck` (when there is no periodic orbit, it says so and fails).
    """
    p = design.problem
    b = design.biped
    lam, w_minus, _ = closed_form_orbit(zd)
    if zd.singular or not w_minus > 0.0:
        m = _point(
            "orbit",
            "periodic orbit (dtheta-^2 at the fixed point)",
            w_minus,
            0.0,
            ">=",
            "rad^2/s^2",
        )
        return DenseCheck(p.dense_samples, (m,), "no periodic orbit: " + m.name)
    s = np.linspace(0.0, 1.0, p.dense_samples)
    terms = zd.surface_terms(s)
    k = zd.impact_gain
    w = zd.w_along_step(k**2 * w_minus, s)
    u = terms.u0 + terms.u1 * w[:, None]
    grf = terms.f0 + terms.f1 * w[:, None]
    impact = b.impact_map(np.r_[zd.gait.state(zd.gait.theta_minus, 1.0)])
    dtheta_m = zd.direction * math.sqrt(w_minus)
    impulse = impact.impulse * dtheta_m
    liftoff = impact.swing_foot_velocity * dtheta_m
    q_minus = zd.gait.configuration(zd.gait.theta_minus)
    tangent = zd.gait.state(zd.gait.theta_minus, 1.0)[b.nq :]
    foot_rate = b.swing_foot_jacobian(q_minus) @ tangent * dtheta_m
    foot = terms.swing_foot
    slope = p.ground_slope
    if slope != 0.0:
        c, sn = math.cos(slope), math.sin(slope)
        to_ground = np.array([[c, sn], [-sn, c]])
        grf = grf @ to_ground.T
        impulse = to_ground @ impulse
        liftoff = to_ground @ liftoff
        foot_rate = to_ground @ foot_rate
    height = foot[:, 1] - math.tan(slope) * foot[:, 0]
    fn, ft = grf[:, 1], grf[:, 0]
    ratio = np.where(fn > 0, np.abs(ft) / np.where(fn > 0, fn, 1.0), np.inf)
    tau = u @ design.motor_matrix.T
    margins = [
        _point("slope", "|slope| of the restricted Poincare map", abs(lam), p.max_slope, "<=", "-"),
        _path(
            "stall",
            "min dtheta^2 along the step (no stall)",
            w,
            p.min_speed_squared,
            ">=",
            "rad^2/s^2",
            s,
        ),
        _path("normal_force", "min stance normal force", fn, p.min_normal_force, ">=", "N", s),
        _path("friction", "max stance |F_T|/F_N", ratio, p.mu, "<=", "-", s),
        _point("impact_normal", "impact normal impulse", impulse[1], 0.0, ">=", "N s"),
        _point(
            "impact_friction",
            "impact |F_T|/F_N",
            abs(impulse[0]) / impulse[1] if impulse[1] > 0 else math.inf,
            p.mu,
            "<=",
            "-",
        ),
        _point("liftoff", "new swing foot lift-off velocity", liftoff[1], 0.0, ">=", "m/s"),
        _point(
            "touchdown_speed",
            "swing foot touchdown speed (downward)",
            -foot_rate[1],
            p.min_touchdown_speed,
            ">=",
            "m/s",
        ),
    ]
    if p.max_touchdown_speed is not None:
        margins.append(
            _point(
                "touchdown_speed",
                "swing foot touchdown speed (downward), at most",
                -foot_rate[1],
                p.max_touchdown_speed,
                "<=",
                "m/s",
            )
        )
    if p.max_touchdown_swing_speed is not None:
        margins.append(
            _point(
                "touchdown_swing",
                "swing foot horizontal speed at touchdown",
                abs(foot_rate[0]),
                p.max_touchdown_swing_speed,
                "<=",
                "m/s",
            )
        )
    for j, name in enumerate(design.motor_names):
        margins.append(
            _path(
                f"torque:{name}",
                f"motor {name} |torque| / limit",
                np.abs(tau[:, j]) / design.u_max[j],
                1.0,
                "<=",
                "-",
                s,
            )
        )
    generic = terms.q @ design.generic_matrix.T - design.generic_offset
    names = b.description.generic_names
    for kk, lo, hi in design.joint_limits:
        label = f"{names[kk]} within [{lo:g}, {hi:g}] rad"
        low = _path(f"joint:{names[kk]}", label, generic[:, kk], lo, ">=", "rad", s)
        high = _path(f"joint:{names[kk]}", label, generic[:, kk], hi, "<=", "rad", s)
        margins.append(min((low, high), key=lambda m: m.margin))
        if not low.holds and not high.holds:  # both sides violated: keep every phase
            margins[-1] = DenseMargin(
                **{**low.__dict__, "violated_phases": low.violated_phases + high.violated_phases}
            )
    lo_band, hi_band = design.scuff_band
    outside = ((s <= lo_band) | (s >= hi_band)) & (s > 0.0) & (s < 1.0)
    if outside.any():
        needed = design.required_clearance(s[outside])
        margins.append(
            _path(
                "clearance",
                "swing-foot height over the clearance asked (margin)"
                if lo_band >= hi_band
                else f"swing-foot height over the clearance asked outside s in "
                f"[{lo_band:g}, {hi_band:g}] (margin)",
                height[outside] - needed,
                0.0,
                ">=",
                "m",
                s[outside],
            )
        )
    if p.target_speed is not None:
        period = zd.periodic_orbit(2).period if w_minus > 0 else math.nan
        step_length = float(b.swing_foot_position(q_minus)[0])
        speed = step_length / period
        margins.append(
            _point(
                "speed",
                "|speed - target|",
                abs(speed - p.target_speed),
                p.speed_tolerance,
                "<=",
                "m/s",
            )
        )
    bad = [m for m in margins if not m.holds]
    message = (
        "holds"
        if not bad
        else "violated: "
        + "; ".join(
            f"{m.name} = {m.value:.6g} {m.unit} (limit {m.kind} {m.bound:.6g}"
            + (f", worst at s = {m.phase:.4f})" if math.isfinite(m.phase) else ")")
            for m in bad
        )
    )
    return DenseCheck(p.dense_samples, tuple(margins), message)
