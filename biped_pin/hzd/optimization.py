"""Energy-optimal, impact-invariant gaits: a :class:`GaitProblem` in, a result out, any robot.

Decision variables: the phase variable at touchdown ``theta-`` and the free Bezier coefficients
(the interior columns ``alpha[:, 2:M]`` and the touchdown outputs ``alpha[:, M]`` but one). The
remaining touchdown output (the one that moves the swing foot most vertically; for the 3-link
biped q2-) is solved so that the swing foot is on the ground at touchdown (for the 3-link biped
this gives ``q2- = -2 q1-`` exactly), and ``alpha[:, 0:2]`` follow from the impact map
(:meth:`BezierGait.impact_invariant`), so every candidate is exactly impact invariant.

Each evaluation is one pass of Pinocchio over the Chebyshev nodes of the step plus closed-form
algebra (:class:`~biped_pin.ZeroDynamics`): no time integration. The constraints are imposed at
the nodes.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import minimize

from .._validation import instance, is_real, phase_band
from ..exceptions import BipedError, GaitError, ParameterError
from ..robot.terrain import MAX_SLOPE
from .gait import MAX_BEZIER_ORDER, BezierGait, OutputMap, default_scuff_band
from .zero_dynamics import DEFAULT_NODES, MAX_NODES, PeriodicOrbit, ZeroDynamics

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped

__all__ = [
    "ConstraintValue",
    "GaitDesign",
    "GaitOptimizationResult",
    "GaitProblem",
    "IterationReport",
    "closed_form_orbit",
    "evaluate_gait_constraints",
    "optimize_gait",
]

OBJECTIVES = ("torque_squared", "cost_of_transport")
_FAILED_COST = 1e6  # objective and constraint violation reported for a candidate that fails
#: Uniform phase samples [-] of the swing-foot clearance constraint (kinematics only, cheap;
#: the band edges, where the constraint is active, are added to them).
CLEARANCE_SAMPLES = 101
#: Phases [-] where joint design limits are imposed (uniform, both ends included).
LIMIT_PHASES = np.linspace(0.0, 1.0, 101)
#: SLSQP exit modes of a numerical breakdown (not of convergence or of the iteration limit):
#: 3-8, the LSQ subproblem's iteration limit, incompatible linearized constraints, singular
#: matrices, a positive directional derivative in the line search.
_SLSQP_BREAKDOWNS = frozenset(range(3, 9))
#: How many times optimize_gait restarts SLSQP after a breakdown (fresh quasi-Newton matrix,
#: central-difference objective gradient).
_SLSQP_RESTARTS = 2


#: Default clearance margins [m]: straight point-foot legs scuff near mid-step and get 2 mm at
#: the band's edges; legs with knees fold and get 2 cm at mid-step.
STRAIGHT_LEG_CLEARANCE = 0.002
KNEED_LEG_CLEARANCE = 0.02
#: Magnitude range [rad] of the phase variable at touchdown when the problem gives none (the
#: step angle; its sign follows from the robot's walking direction).
DEFAULT_STEP_ANGLE_RANGE = (0.12, 0.40)
#: Half-width [rad] of the default box of the free coefficients around the standing posture.
DEFAULT_OUTPUT_RANGE = 1.2
#: Joint limits narrower than a full turn [rad] are design limits that every node must respect.
_FULL_TURN = 2 * math.pi
_TOUCHDOWN_NEWTON_STEPS = 40  # the ground-contact solve converges in 3-5 from the reference
_TOUCHDOWN_TOLERANCE = 1e-13  # m, swing-foot height at touchdown


def _pair(value: object, name: str, unit: str) -> tuple[float, float]:
    if (
        not isinstance(value, (tuple, list))
        or len(value) != 2
        or not all(is_real(v) and math.isfinite(v) for v in value)
        or not value[0] < value[1]
    ):
        raise ParameterError(
            f"{name} must be a pair (low, high) of finite numbers [{unit}] "
            f"with low < high, got {value!r}"
        )
    return float(value[0]), float(value[1])


#: Most SLSQP iterations one optimization may ask for.
MAX_ITERATIONS = 100_000


@dataclass(frozen=True)
class GaitProblem:
    """A gait design problem with documented defaults, for any robot.

    Fields left ``None`` are taken from the robot when the problem is solved.

    Attributes:
        order: Bezier order M (>= 3).
        objective: ``"torque_squared"`` (integral of ``|u|^2 dt`` over one step divided by the
            step length [N^2 m s], the report's cost made exact) or ``"cost_of_transport"``
            (mechanical cost of transport, integral of ``sum |u_i dy_i| dt / (m g L)`` [-]).
        theta_minus_bounds: bounds of the phase variable at touchdown [rad]; ``None``:
            0.12 to 0.40 rad from its standing value, on the side the robot walks forward
            (3-link: q1- in (-0.40, -0.12)).
        output_bounds: bounds of the free coefficients of each output [rad], one pair per
            output; ``None``: the standing posture +- ``output_range``.
        output_range: half-width of the default coefficient box [rad].
        start_stride: the built-in start's touchdown stride: the swing leg forward and the stance
            leg back by this angle from the standing posture [rad].
        start_lean: the built-in start's forward torso lean [rad].
        start_knee_bend: the built-in start's swing-knee bend at mid-step, for legs with
            knees [rad].
        max_slope: stability margin, ``|slope| <= max_slope`` for the restricted Poincare map [-].
        min_speed_squared: lower bound on ``dtheta^2`` along the step [rad^2/s^2], keeps the
            robot away from stalling.
        scuff_band: the phase interval where straight point-foot legs cross and the swing foot
            may touch the ground [-]; outside it the swing foot must be above ground. ``None``:
            the robot's (:func:`~biped_pin.hzd.gait.default_scuff_band`: (0.4, 0.6) for
            straight legs, off for legs with knees).
        min_clearance: clearance margin [m]: outside the band the swing foot must be at least
            this high at the band's edges, with the requirement ramping linearly down to zero
            at s = 0 and s = 1 (where the feet are on the ground). ``None``: 2 mm for straight
            legs (with 0 the 3-link optimum touches the ground at the band edge and a robot with
            20 % heavier legs trips), 2 cm at mid-step for legs with knees.
        min_normal_force: lower bound of the stance foot's normal force [N].
        mu: Coulomb friction coefficient for the stance force and the impact impulse [-].
        max_torque: motor torque limit [N m] for every motor; ``None`` takes the URDF's (or the
            description's) effort limits.
        min_touchdown_speed: the swing foot must come down at least this fast at touchdown
            [m/s] (so the foot guard sees a crossing from above).
        max_touchdown_swing_speed: the swing foot's horizontal speed at touchdown is at most
            this [m/s] (without it an optimum can land with the foot swinging at metres per
            second); ``None``: no limit.
        target_speed: optional walking speed [m/s]; ``None`` leaves the speed free.
        speed_tolerance: allowed deviation from ``target_speed`` [m/s] (1 mm/s: the speed asked
            for is the speed delivered; the CLI prints it beside the result).
        nodes: Chebyshev nodes of the quadratures and of the constraints.
        max_iterations: SLSQP iteration limit.
        tolerance: SLSQP convergence tolerance.
        start: initial decision vector ``[theta-, interior (row-major), touchdown outputs but
            the solved one]``; ``None`` for the built-in start.
        ground_slope: the ground's slope [rad] (negative: downhill): the swing foot lands on
            the slope line through the stance foot, clears it, and the contact constraints
            (stance force, impact impulse, lift-off, touchdown speed) are read in its frame.
            Walk the result with ``terrain=Slope(ground_slope)``.
    """

    order: int = 4
    objective: str = "torque_squared"
    theta_minus_bounds: tuple[float, float] | None = None
    output_bounds: tuple[tuple[float, float], ...] | None = None
    output_range: float = DEFAULT_OUTPUT_RANGE
    start_stride: float = 0.25
    start_lean: float = 0.1
    start_knee_bend: float = 0.6
    max_slope: float = 0.8
    min_speed_squared: float = 0.05
    scuff_band: tuple[float, float] | None = None
    min_clearance: float | None = None
    min_normal_force: float = 50.0
    mu: float = 0.6
    max_torque: float | None = None
    min_touchdown_speed: float = 0.05
    max_touchdown_swing_speed: float | None = 0.5
    target_speed: float | None = None
    speed_tolerance: float = 0.001
    nodes: int = DEFAULT_NODES
    max_iterations: int = 200
    tolerance: float = 1e-12
    start: tuple[float, ...] | None = None
    ground_slope: float = 0.0

    def __post_init__(self) -> None:
        if not (is_real(self.ground_slope) and abs(self.ground_slope) <= MAX_SLOPE):
            raise ParameterError(
                f"ground_slope must be an angle within +-{MAX_SLOPE:.4f} rad, got "
                f"{self.ground_slope!r}"
            )
        for name, low, high in (
            ("order", 3, MAX_BEZIER_ORDER),
            ("nodes", 16, MAX_NODES),
            ("max_iterations", 1, MAX_ITERATIONS),
        ):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
                raise ParameterError(
                    f"{name} must be an integer from {low} to {high}, got {value!r}"
                )
        if self.objective not in OBJECTIVES:
            raise ParameterError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.theta_minus_bounds is not None:
            lo, hi = _pair(self.theta_minus_bounds, "theta_minus_bounds", "rad")
            if lo < 0 < hi:
                raise ParameterError(
                    "theta_minus_bounds must not contain 0 (a step needs a step angle)"
                )
            object.__setattr__(self, "theta_minus_bounds", (lo, hi))
        if self.output_bounds is not None:
            if not isinstance(self.output_bounds, (tuple, list)) or not self.output_bounds:
                raise ParameterError("output_bounds must be one (low, high) pair per output")
            object.__setattr__(
                self,
                "output_bounds",
                tuple(
                    _pair(b, f"output_bounds[{i}]", "rad") for i, b in enumerate(self.output_bounds)
                ),
            )
        if self.scuff_band is not None:
            object.__setattr__(self, "scuff_band", phase_band(self.scuff_band, "scuff_band"))
        positive = (
            "max_slope",
            "min_speed_squared",
            "mu",
            "speed_tolerance",
            "tolerance",
            "output_range",
        )
        for name in positive:
            value = getattr(self, name)
            if not (is_real(value) and math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
        nonnegative = (
            "min_normal_force",
            "min_touchdown_speed",
            "start_stride",
            "start_knee_bend",
        )
        for name in nonnegative:
            value = getattr(self, name)
            if not (is_real(value) and math.isfinite(value) and value >= 0):
                raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.min_clearance is not None and (
            not is_real(self.min_clearance)
            or not (math.isfinite(self.min_clearance) and self.min_clearance >= 0)
        ):
            raise ParameterError(
                f"min_clearance must be a finite number >= 0 m or None, got {self.min_clearance!r}"
            )
        if not (is_real(self.start_lean) and math.isfinite(self.start_lean)):
            raise ParameterError(f"start_lean must be a finite number, got {self.start_lean!r}")
        for name, unit in (
            ("max_torque", "N m"),
            ("target_speed", "m/s"),
            ("max_touchdown_swing_speed", "m/s"),
        ):
            value = getattr(self, name)
            if value is not None and (
                not is_real(value) or not (math.isfinite(value) and value > 0)
            ):
                raise ParameterError(f"{name} must be > 0 {unit} or None, got {value!r}")
        if self.start is not None:
            try:
                start = np.asarray(self.start, dtype=float)
            except (TypeError, ValueError) as exc:
                raise ParameterError(f"start must be numbers, got {self.start!r}") from exc
            if start.ndim != 1 or not np.isfinite(start).all():
                raise ParameterError("start must be a flat vector of finite numbers")
            object.__setattr__(self, "start", tuple(float(v) for v in start))

    def n_variables(self, n_outputs: int) -> int:
        """Number of decision variables for a robot with ``n_outputs`` outputs:
        theta-, ``n_outputs (M - 2)`` interior coefficients, ``n_outputs - 1`` touchdown ones."""
        return 1 + n_outputs * (self.order - 2) + n_outputs - 1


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


@dataclass(frozen=True)
class IterationReport:
    """What the progress callback receives after each optimizer iteration."""

    iteration: int
    cost: float
    worst_constraint: str
    worst_margin: float
    elapsed: float


@dataclass(frozen=True)
class GaitOptimizationResult:
    """The outcome of :func:`optimize_gait`.

    Attributes:
        success: True when SLSQP converged and every constraint holds.
        message: the optimizer's message, and the violated constraints when infeasible.
        gait: the best gait found (impact invariant by construction).
        orbit: its periodic orbit (zero dynamics).
        cost: objective value (unit depends on ``problem.objective``).
        iterations: optimizer iterations.
        evaluations: gait evaluations (each one zero-dynamics pass).
        wall_time: seconds spent.
        constraints: every constraint with its value and margin.
        problem: the problem that was solved.
        x: the decision vector.
    """

    success: bool
    message: str
    gait: BezierGait
    orbit: PeriodicOrbit
    cost: float
    iterations: int
    evaluations: int
    wall_time: float
    constraints: tuple[ConstraintValue, ...]
    problem: GaitProblem
    x: np.ndarray = field(repr=False)

    def violated(self, tol: float = 1e-6) -> list[ConstraintValue]:
        """The constraints whose margin is below ``-tol``."""
        return [c for c in self.constraints if not c.satisfied(tol)]

    def is_feasible(self, tol: float = 1e-6) -> bool:
        """True when every constraint holds within ``tol``."""
        return not self.violated(tol)


class GaitDesign:
    """A :class:`GaitProblem` resolved for one robot: bounds, start, limits and the decoding of
    a decision vector into an impact-invariant gait.

    Args:
        biped: the robot (its description gives the phase variable; the outputs are its
            inputs' coordinates).
        problem: the design problem.

    Raises:
        GaitError: when the robot has no phase variable or its standing stride does not put the
            swing foot ahead on the ground.
        ParameterError: when the problem's bounds or start do not fit the robot.
    """

    def __init__(self, biped: PlanarBiped, problem: GaitProblem) -> None:
        self.biped = biped
        self.problem = p = problem
        self.omap = omap = OutputMap.of_robot(biped)
        self.n, self.m, self.M = omap.n, len(omap.outputs), p.order
        self.Hinv = omap.Hinv
        self.H0 = omap.H0
        self.scuff_band = p.scuff_band or default_scuff_band(biped)
        straight = len(biped.description.legs[0].joints) == 1
        self.min_clearance = (
            p.min_clearance
            if p.min_clearance is not None
            else STRAIGHT_LEG_CLEARANCE
            if straight
            else KNEED_LEG_CLEARANCE
        )
        self.u_max = (
            np.full(biped.nu, float(p.max_torque))
            if p.max_torque is not None
            else biped.effort_limits()
        )
        standing = biped.standing_configuration()
        q_minus = self._lean(biped.standing_configuration(p.start_stride), p.start_lean)
        if p.start_stride > 0 and biped.swing_foot_position(q_minus)[0] <= 0:
            raise GaitError("the robot's standing stride does not put the swing foot ahead")
        self.reference_minus = q_minus
        # The step angle is measured from the phase variable at the standing posture (0 for the
        # shipped robots' descriptions, but a description need not centre it).
        theta_stand = float(omap.theta(standing))
        theta_ref = float(omap.theta(q_minus))
        self.direction_sign = 1.0 if theta_ref > theta_stand else -1.0  # theta- walking forward
        if p.theta_minus_bounds is not None:
            self.theta_bounds = p.theta_minus_bounds
        else:
            lo, hi = DEFAULT_STEP_ANGLE_RANGE
            step = (lo, hi) if self.direction_sign > 0 else (-hi, -lo)
            self.theta_bounds = (theta_stand + step[0], theta_stand + step[1])
        # The touchdown output solved for the ground contact: the one that moves the swing foot
        # most vertically at the reference touchdown posture.
        Jz = biped.swing_foot_jacobian(q_minus)[1] @ self.Hinv[:, 1:]
        self.k = int(np.argmax(np.abs(Jz)))
        self.y_reference = float((self.H0 @ q_minus)[self.k])
        if p.output_bounds is not None:
            if len(p.output_bounds) != self.m:
                raise ParameterError(
                    f"output_bounds has {len(p.output_bounds)} pairs for {self.m} outputs "
                    f"{list(omap.outputs)}"
                )
            self.output_bounds = list(p.output_bounds)
        else:
            centre = self.H0 @ standing
            self.output_bounds = [(c - p.output_range, c + p.output_range) for c in centre]
        self.joint_limits = self._design_joint_limits()
        if p.start is not None and len(p.start) != p.n_variables(self.m):
            raise ParameterError(
                f"start must hold {p.n_variables(self.m)} numbers for order {p.order} and "
                f"{self.m} outputs, got {len(p.start)}"
            )

    def _lean(self, q: np.ndarray, lean: float) -> np.ndarray:
        """``q`` with the torso leaned forward by ``lean`` [rad], the legs' links unmoved."""
        b = self.biped
        g = b.to_generic(q)
        g[0] += b.axis_sign * lean
        for leg in b.description.legs:
            g[1 + b.description.joint_names.index(leg.joints[0])] -= b.axis_sign * lean
        return b.from_generic(g)

    def _design_joint_limits(self) -> list[tuple[int, float, float]]:
        """(generic index, lower, upper) of joints whose position range is a design limit."""
        b = self.biped
        out = []
        for k, joint in enumerate(b.description.joint_names, start=1):
            lim = b.description.limit(joint)
            urdf = b.urdf.joints[joint]
            lo = lim.lower if lim is not None and lim.lower is not None else urdf.lower
            hi = lim.upper if lim is not None and lim.upper is not None else urdf.upper
            if lo is not None and hi is not None and hi - lo < _FULL_TURN - 1e-9:
                out.append((k, lo, hi))
        return out

    # -------------------------------------------------------------------- decision vector
    def start(self) -> np.ndarray:
        """The built-in start: the outputs move linearly from the post-impact posture to the
        touchdown posture (the standing stride with the torso leaned), and a swing knee, if the
        legs have knees, bends at mid-step."""
        p = self.problem
        M = self.M
        q_minus = self.reference_minus
        q_plus = self.biped.relabel(np.r_[q_minus, np.zeros(self.n)])[: self.n]
        y_minus, y_plus = self.H0 @ q_minus, self.H0 @ q_plus
        k = np.arange(2, M) / M
        interior = np.outer(y_plus, 1 - k) + np.outer(y_minus, k)
        bend = self._knee_bend()
        if bend is not None:
            row, sign = bend
            interior[row] += sign * p.start_knee_bend * np.sin(np.pi * k)
        last = np.delete(y_minus, self.k)
        return np.concatenate([[float(self.omap.theta(q_minus))], interior.ravel(), last])

    def _knee_bend(self) -> tuple[int, float] | None:
        """(output row, sign) of the swing knee's bend that lifts the foot with the shin back."""
        d = self.biped.description
        swing = d.legs[1]
        if len(swing.joints) < 2:
            return None
        knee = swing.joints[1]
        names = self.biped.coordinate_names
        if knee not in names or knee not in self.omap.outputs:
            return None
        row = self.omap.outputs.index(knee)
        q = self.biped.standing_configuration()
        i = names.index(knee)
        q_bent = q.copy()
        q_bent[i] += 0.3  # rad, a trial bend
        # The natural bend moves the foot backward (the knee ahead of the shin).
        ahead = self.biped.swing_foot_position(q_bent)[0] - self.biped.swing_foot_position(q)[0]
        return row, (1.0 if ahead < 0 else -1.0)

    def bounds(self) -> list[tuple[float, float]]:
        """Box bounds of the decision vector."""
        interior = [self.output_bounds[i] for i in range(self.m) for _ in range(self.M - 2)]
        last = [self.output_bounds[i] for i in range(self.m) if i != self.k]
        return [self.theta_bounds, *interior, *last]

    def touchdown_outputs(self, theta_minus: float, free: np.ndarray) -> np.ndarray:
        """The touchdown outputs with output k solved so that the swing foot is on the ground.

        Raises:
            GaitError: when no such posture with the swing foot ahead is found.
        """
        b, omap = self.biped, self.omap
        last = np.insert(np.asarray(free, dtype=float), self.k, self.y_reference)
        base = np.r_[theta_minus - omap.phase_offset, 0.0 * last]
        direction = self.Hinv[:, 1 + self.k]
        rise = math.tan(self.problem.ground_slope)  # the ground's dz/dx [-]
        for _ in range(_TOUCHDOWN_NEWTON_STEPS):
            base[1:] = last
            q = self.Hinv @ base
            foot = b.swing_foot_position(q)
            height = float(foot[1]) if rise == 0.0 else float(foot[1] - rise * foot[0])
            if abs(height) <= _TOUCHDOWN_TOLERANCE:
                break
            J = b.swing_foot_jacobian(q)
            slope = float((J[1] if rise == 0.0 else J[1] - rise * J[0]) @ direction)
            if slope == 0.0 or not math.isfinite(slope):
                raise GaitError("no touchdown posture: the swing foot cannot reach the ground")
            last[self.k] -= height / slope
        else:
            raise GaitError("no touchdown posture with the swing foot on the ground was found")
        base[1:] = last
        if b.swing_foot_position(self.Hinv @ base)[0] <= 0.0:
            raise GaitError("the touchdown posture puts the swing foot behind the stance foot")
        return last

    def decode(self, x: np.ndarray) -> BezierGait:
        """The impact-invariant gait of decision vector ``x``."""
        M, m = self.M, self.m
        theta_minus = float(x[0])
        interior = np.asarray(x[1 : 1 + m * (M - 2)]).reshape(m, M - 2)
        last = self.touchdown_outputs(theta_minus, x[1 + m * (M - 2) :])
        # On a slope the foot lands on the slope line (touchdown_outputs), not at z = 0.
        return BezierGait.impact_invariant(
            self.biped,
            theta_minus,
            interior,
            last,
            outputs=self.omap,
            require_ground=self.problem.ground_slope == 0.0,
        )


class _Evaluator:
    """Caches one zero-dynamics evaluation per decision vector (SLSQP asks for f and g apart)."""

    def __init__(self, design: GaitDesign) -> None:
        self.design = design
        self.biped = design.biped
        self.problem = design.problem
        self.count = 0
        self._key: bytes | None = None
        self._value: tuple[float, np.ndarray, list[ConstraintValue]] | None = None

    def __call__(self, x: np.ndarray) -> tuple[float, np.ndarray, list[ConstraintValue]]:
        key = np.asarray(x, dtype=float).tobytes()
        if key != self._key:
            self._value = self._evaluate(np.asarray(x, dtype=float))
            self._key = key
        return self._value

    def _evaluate(self, x: np.ndarray):
        self.count += 1
        p = self.problem
        try:
            gait = self.design.decode(x)
            zd = ZeroDynamics(self.biped, gait, nodes=p.nodes)
        except BipedError:
            return self._failed()
        if zd.singular:
            return self._failed()
        with np.errstate(all="ignore"):
            orbit = self.orbit(zd)
            if orbit is None:
                return self._failed()
            cost, g, summary = evaluate_gait_constraints(zd, p, self.design, orbit)
        if not (np.isfinite(cost) and np.isfinite(g).all()):
            return self._failed()
        return cost, g, summary

    def orbit(self, zd: ZeroDynamics) -> tuple[float, float, np.ndarray] | None:
        """The fixed point's figures (closed form here; a benchmark baseline overrides it)."""
        return closed_form_orbit(zd)

    def _failed(self) -> tuple[float, np.ndarray, list[ConstraintValue]]:
        # A candidate without zero dynamics: a large cost and violated constraints, so that
        # SLSQP's line search backs off.
        return _FAILED_COST, np.full(_n_constraints(self.design), -_FAILED_COST), []


def _n_constraints(design: GaitDesign) -> int:
    return len(_constraint_layout(design, design.problem.nodes))


def _constraint_layout(design: GaitDesign, n: int) -> list[str]:
    p = design.problem
    names = [
        "slope",
        "fixed point",
        "lift-off",
        "impact normal",
        "impact friction +",
        "impact friction -",
        "touchdown",
    ]
    if p.max_touchdown_swing_speed is not None:
        names += ["touchdown swing speed +", "touchdown swing speed -"]
    names += ["no stall"] * n + ["normal force"] * n + ["friction +"] * n + ["friction -"] * n
    names += ["torque"] * (2 * design.biped.nu * n)
    names += ["joint limit"] * (2 * len(design.joint_limits) * LIMIT_PHASES.size)
    names += ["clearance"] * len(_clearance_phases(tuple(design.scuff_band)))
    if p.target_speed is not None:
        names += ["speed low", "speed high"]
    return names


@functools.lru_cache(maxsize=16)
def _clearance_phases(band: tuple[float, float]) -> np.ndarray:
    """The phases where the clearance is checked (read-only: cached per band)."""
    return _read_only(_phases_outside(band))


def _read_only(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _phases_outside(band: tuple[float, float]) -> np.ndarray:
    s = np.linspace(0.0, 1.0, CLEARANCE_SAMPLES)
    s = np.union1d(s, band)
    outside = (s <= band[0]) | (s >= band[1])
    return s[outside & (s > 0.0) & (s < 1.0)]  # the ends are on the ground by construction


def required_clearance(design: GaitDesign, s: np.ndarray) -> np.ndarray:
    """The clearance the problem asks for at phases ``s`` outside the band [m]."""
    lo, hi = design.scuff_band
    s = np.asarray(s, dtype=float)
    ramp = np.where(s <= lo, s / lo if lo > 0 else 1.0, (1.0 - s) / (1.0 - hi) if hi < 1 else 1.0)
    return design.min_clearance * np.clip(ramp, 0.0, 1.0)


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
    terms = zd._node_terms
    lam, w_minus, w = orbit if orbit is not None else closed_form_orbit(zd)
    # Rates clipped at the stall margin keep the objective finite (and smooth) off the orbit.
    w_pos = np.maximum(w, p.min_speed_squared)
    u = terms.u0 + terms.u1 * w[:, None]
    tau = u @ biped._K.T  # motor torques of the inputs
    grf = terms.f0 + terms.f1 * w[:, None]
    fn, ft = grf[:, 1], grf[:, 0]
    # Impact: the impulse and the lift-off velocity scale with dtheta- (linear impact map).
    dtheta_m = zd.direction * math.sqrt(max(w_minus, p.min_speed_squared))
    unit = zd._unit_impact
    impulse = unit.impulse * dtheta_m
    liftoff = unit.swing_foot_velocity[1] * dtheta_m
    q_minus = zd._q_minus  # the touchdown posture and dq/dtheta there, from the zero dynamics
    foot_rate = biped.swing_foot_jacobian(q_minus) @ (zd._tangent * dtheta_m)
    phases = _clearance_phases(tuple(d.scuff_band))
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
        q_dense = zd.surface_configurations(LIMIT_PHASES)
        generic = (q_dense - biped._p) @ biped._Q.T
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
    period = zd._integral(inv_rate)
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
        cost = zd._integral((u**2).sum(axis=1) * inv_rate) / step_length
    else:
        rates = terms.dq_dtheta * (zd.direction * np.sqrt(w_pos))[:, None]
        power = np.abs(u * (rates @ biped.input_matrix)).sum(axis=1)
        cost = zd._integral(power * inv_rate) / (force_scale * step_length)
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


def optimize_gait(
    biped: PlanarBiped,
    problem: GaitProblem | None = None,
    callback: Callable[[IterationReport], None] | None = None,
    *,
    _evaluator: type[_Evaluator] = _Evaluator,
) -> GaitOptimizationResult:
    """Find an energy-optimal, impact-invariant gait for ``biped`` with SciPy's SLSQP.

    Args:
        biped: the robot (its URDF effort limits are the default torque limits).
        problem: the design problem; ``None`` for the defaults of :class:`GaitProblem`.
        callback: called after every iteration with an :class:`IterationReport` (for progress
            bars).

    Returns:
        A :class:`GaitOptimizationResult`; ``success`` is False (with the violated constraints in
        ``message``) when no feasible gait was found. It never raises for an infeasible problem.

    Raises:
        ParameterError: for a problem that is not a :class:`GaitProblem`, does not fit the
            robot, or whose start gives no gait.
        GaitError: when the robot has no phase variable.
    """
    p = problem if problem is not None else GaitProblem()
    if not isinstance(p, GaitProblem):
        raise ParameterError(f"problem must be a GaitProblem, got {type(p).__name__}")
    if not hasattr(biped, "description") or not hasattr(biped, "impact_map"):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    design = GaitDesign(biped, p)
    evaluator = _evaluator(design)  # private hook: benchmarks swap in a brute-force orbit
    x0 = np.asarray(p.start, dtype=float) if p.start is not None else design.start()
    bounds = design.bounds()
    x0 = np.clip(x0, [b[0] for b in bounds], [b[1] for b in bounds])
    try:
        design.decode(x0)
    except GaitError as exc:
        raise ParameterError(
            f"the problem's start does not give a gait on {biped.description.name}: {exc} "
            "(check theta_minus_bounds, start_stride or start)"
        ) from exc
    t0 = time.perf_counter()
    iteration = [0]

    def on_iteration(xk: np.ndarray) -> None:
        iteration[0] += 1
        if callback is not None:
            cost, _, summary = evaluator(xk)
            worst = min(summary, key=lambda cv: cv.margin) if summary else None
            callback(
                IterationReport(
                    iteration=iteration[0],
                    cost=cost,
                    worst_constraint=worst.name if worst else "evaluation failed",
                    worst_margin=worst.margin if worst else -math.inf,
                    elapsed=time.perf_counter() - t0,
                )
            )

    # Scale the objective to O(1) at the start, so that SLSQP's tolerance is relative.
    scale = 1.0 / max(abs(evaluator(x0)[0]), 1e-12)
    start, iterations = x0, 0
    for attempt in range(1 + _SLSQP_RESTARTS):
        res = minimize(
            lambda x: evaluator(x)[0] * scale,
            start,
            # Restarts take central differences of the objective: its forward differences'
            # error is what breaks SLSQP down next to active constraints (measured: the
            # cost-of-transport problem from its default start).
            jac=None if attempt == 0 else "3-point",
            method="SLSQP",
            bounds=bounds,
            constraints=[{"type": "ineq", "fun": lambda x: evaluator(x)[1]}],
            callback=on_iteration,
            options={"maxiter": max(p.max_iterations - iterations, 1), "ftol": p.tolerance},
        )
        iterations += int(res.nit)
        # A breakdown of SLSQP's quadratic subproblem or line search (typically next to the
        # optimum) is cured by a fresh start there with a fresh quasi-Newton matrix.
        if res.status not in _SLSQP_BREAKDOWNS or iterations >= p.max_iterations:
            break
        start = np.asarray(res.x, dtype=float)
    wall = time.perf_counter() - t0
    x = np.asarray(res.x, dtype=float)
    try:
        gait = design.decode(x)
    except GaitError:  # the optimizer ended where no gait exists: report the start instead
        x = x0
        gait = design.decode(x)
    zd = ZeroDynamics(biped, gait, nodes=p.nodes)
    cost, _, summary = evaluate_gait_constraints(zd, p, design)
    orbit = zd.periodic_orbit()
    violated = [cv for cv in summary if not cv.satisfied()]
    success = bool(res.success) and not violated and orbit.exists
    message = str(res.message)
    if violated:
        message += "; infeasible: " + "; ".join(
            f"{cv.name} = {cv.value:.4g} {cv.unit} (limit {cv.kind} {cv.bound:.4g})"
            for cv in violated
        )
    elif not orbit.exists:
        message += f"; {orbit.message}"
    extra = {"ground_slope": p.ground_slope} if p.ground_slope != 0.0 else {}
    gait = gait.with_metadata(
        source="biped_pin.optimize_gait",
        objective=p.objective,
        cost=cost,
        **extra,
    )
    return GaitOptimizationResult(
        success=success,
        message=message,
        gait=gait,
        orbit=orbit,
        cost=cost,
        iterations=iterations,
        evaluations=evaluator.count,
        wall_time=wall,
        constraints=tuple(summary),
        problem=p,
        x=x,
    )
