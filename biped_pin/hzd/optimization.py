"""Energy-optimal, impact-invariant gaits: a :class:`GaitProblem` in, a result out.

Decision variables: the step angle ``q1-`` and the free Bezier coefficients (the interior columns
``alpha[:, 2:M]`` and the touchdown torso angle ``alpha[1, M]``); ``alpha[0, M] = q2-`` puts the
swing foot on the ground at touchdown, and ``alpha[:, 0:2]`` follow from the impact map
(:meth:`BezierGait.impact_invariant`), so every candidate is exactly impact invariant.

Each evaluation is one pass of Pinocchio over the Chebyshev nodes of the step plus closed-form
algebra (:class:`~biped_pin.ZeroDynamics`): no time integration and no root search. The
constraints are imposed at the nodes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from ..exceptions import BipedError, GaitError, ParameterError
from ..robot.robots import ThreeLinkBiped
from .gait import BezierGait, require_two_outputs
from .zero_dynamics import DEFAULT_NODES, PeriodicOrbit, ZeroDynamics

__all__ = [
    "ConstraintValue",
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


@dataclass(frozen=True)
class GaitProblem:
    """A gait design problem with documented defaults.

    Attributes:
        order: Bezier order M (>= 3).
        objective: ``"torque_squared"`` (integral of ``|u|^2 dt`` over one step divided by the
            step length [N^2 m s], the report's cost made exact) or ``"cost_of_transport"``
            (mechanical cost of transport, integral of ``sum |u_i dq_i| dt / (m g L)`` [-]).
        q1_minus_bounds: bounds of the step angle ``q1-`` [rad] (negative: walking toward +x).
        q2_bounds: bounds of the free swing-leg coefficients [rad].
        torso_lean_bounds: bounds of the torso's forward lean ``pi - q1 - q3`` at the free torso
            coefficients [rad] (coefficient bounds, not a pointwise constraint).
        max_slope: stability margin, ``|slope| <= max_slope`` for the restricted Poincare map [-].
        min_speed_squared: lower bound on ``dq1^2`` along the step [rad^2/s^2], keeps the robot
            away from stalling.
        scuff_band: the phase interval where the straight point-foot legs cross and the swing
            foot may touch the ground [-]; outside it the swing foot must be above ground.
        min_clearance: clearance margin [m]: outside the band the swing foot must be at least
            this high at the band's edges, with the requirement ramping linearly down to zero
            at s = 0 and s = 1 (where the feet are on the ground). Default 2 mm: with 0 the optimum
            touches the ground at the band edge and a robot with 20 % heavier legs trips.
        min_normal_force: lower bound of the stance foot's normal force [N].
        mu: Coulomb friction coefficient for the stance force and the impact impulse [-].
        max_torque: torque limit [N m]; ``None`` takes the URDF's effort limit.
        min_touchdown_speed: the swing foot must come down at least this fast at touchdown
            [m/s] (so the foot guard sees a crossing from above).
        target_speed: optional walking speed [m/s]; ``None`` leaves the speed free.
        speed_tolerance: allowed deviation from ``target_speed`` [m/s].
        nodes: Chebyshev nodes of the quadratures and of the constraints.
        max_iterations: SLSQP iteration limit.
        tolerance: SLSQP convergence tolerance.
        start: initial decision vector ``[q1-, interior (row-major), q3-]``; ``None`` for the
            built-in start.
    """

    order: int = 4
    objective: str = "torque_squared"
    q1_minus_bounds: tuple[float, float] = (-0.40, -0.12)
    q2_bounds: tuple[float, float] = (-1.2, 1.2)
    torso_lean_bounds: tuple[float, float] = (-0.3, 0.6)
    max_slope: float = 0.8
    min_speed_squared: float = 0.05
    scuff_band: tuple[float, float] = (0.4, 0.6)
    min_clearance: float = 0.002
    min_normal_force: float = 50.0
    mu: float = 0.6
    max_torque: float | None = None
    min_touchdown_speed: float = 0.05
    target_speed: float | None = None
    speed_tolerance: float = 0.01
    nodes: int = DEFAULT_NODES
    max_iterations: int = 200
    tolerance: float = 1e-12
    start: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.order, int) or self.order < 3:
            raise ParameterError(f"order must be an integer >= 3, got {self.order!r}")
        if self.objective not in OBJECTIVES:
            raise ParameterError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        for name in ("q1_minus_bounds", "q2_bounds", "torso_lean_bounds", "scuff_band"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ParameterError(f"{name} must be finite (low, high) with low < high")
        if self.q1_minus_bounds[1] >= 0:
            raise ParameterError("q1_minus_bounds must be negative (walking toward +x)")
        if not 0 <= self.scuff_band[0] < self.scuff_band[1] <= 1:
            raise ParameterError("scuff_band must lie in [0, 1]")
        positive = {
            "max_slope": self.max_slope,
            "min_speed_squared": self.min_speed_squared,
            "mu": self.mu,
            "speed_tolerance": self.speed_tolerance,
            "tolerance": self.tolerance,
        }
        for name, value in positive.items():
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("min_normal_force", "min_touchdown_speed", "min_clearance"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.max_torque is not None and not (
            math.isfinite(self.max_torque) and self.max_torque > 0
        ):
            raise ParameterError(f"max_torque must be > 0 N m or None, got {self.max_torque!r}")
        if self.target_speed is not None and not (
            math.isfinite(self.target_speed) and self.target_speed > 0
        ):
            raise ParameterError(f"target_speed must be > 0 m/s or None, got {self.target_speed!r}")
        if not isinstance(self.nodes, int) or self.nodes < 16:
            raise ParameterError(f"nodes must be an integer >= 16, got {self.nodes!r}")
        if not isinstance(self.max_iterations, int) or self.max_iterations < 1:
            raise ParameterError(
                f"max_iterations must be a positive integer, got {self.max_iterations!r}"
            )
        if self.start is not None:
            start = np.asarray(self.start, dtype=float)
            if start.shape != (self.n_variables,) or not np.isfinite(start).all():
                raise ParameterError(
                    f"start must hold {self.n_variables} finite numbers for order {self.order}"
                )

    @property
    def n_variables(self) -> int:
        """Number of decision variables: q1-, 2 (M - 2) interior coefficients, q3-."""
        return 2 + 2 * (self.order - 2)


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


def _default_start(problem: GaitProblem) -> np.ndarray:
    """A walking-like start: legs swap linearly, torso upright, for any order."""
    M = problem.order
    q1m = -0.25
    k = np.arange(2, M) / M
    q2_interior = (2 * q1m) * (1 - k) + (-2 * q1m) * k  # from q2+ = 2 q1- to q2- = -2 q1-
    lean = 0.1  # rad, forward
    q3_minus = math.pi - q1m - lean
    q3_interior = math.pi - (-q1m * (1 - k) + q1m * k) - lean
    return np.concatenate([[q1m], q2_interior, q3_interior, [q3_minus]])


def _decode(biped: ThreeLinkBiped, problem: GaitProblem, x: np.ndarray) -> BezierGait:
    M = problem.order
    q1m = float(x[0])
    interior = np.asarray(x[1 : 1 + 2 * (M - 2)]).reshape(2, M - 2)
    last = np.array([-2.0 * q1m, x[-1]])  # swing foot on the ground: q2- = -2 q1-
    return BezierGait.impact_invariant(biped, q1m, interior, last)


def _bounds(problem: GaitProblem) -> list[tuple[float, float]]:
    M = problem.order
    lo, hi = problem.torso_lean_bounds
    q1_lo = problem.q1_minus_bounds[0]
    # q3 = pi - q1 - lean; with |q1| <= |q1_lo| this box contains every allowed lean.
    q3_box = (math.pi - hi + q1_lo, math.pi - lo - q1_lo)
    return [problem.q1_minus_bounds] + [problem.q2_bounds] * (M - 2) + [q3_box] * (M - 1)


class _Evaluator:
    """Caches one zero-dynamics evaluation per decision vector (SLSQP asks for f and g apart)."""

    def __init__(self, biped: ThreeLinkBiped, problem: GaitProblem) -> None:
        self.biped = biped
        self.problem = problem
        self.u_max = (
            problem.max_torque if problem.max_torque is not None else biped.params.max_torque
        )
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
            gait = _decode(self.biped, p, x)
            zd = ZeroDynamics(self.biped, gait, nodes=p.nodes)
        except BipedError:
            return self._failed()
        if zd.singular:
            return self._failed()
        with np.errstate(all="ignore"):
            orbit = self.orbit(zd)
            if orbit is None:
                return self._failed()
            cost, g, summary = evaluate_gait_constraints(zd, p, self.u_max, orbit)
        if not (np.isfinite(cost) and np.isfinite(g).all()):
            return self._failed()
        return cost, g, summary

    def orbit(self, zd: ZeroDynamics) -> tuple[float, float, np.ndarray] | None:
        """The fixed point's figures (closed form here; a benchmark baseline overrides it)."""
        return closed_form_orbit(zd)

    def _failed(self) -> tuple[float, np.ndarray, list[ConstraintValue]]:
        # A candidate without zero dynamics: a large cost and violated constraints, so that
        # SLSQP's line search backs off.
        return _FAILED_COST, np.full(_n_constraints(self.problem), -_FAILED_COST), []


def _n_constraints(p: GaitProblem) -> int:
    return len(_constraint_layout(p, p.nodes))


def _constraint_layout(p: GaitProblem, n: int) -> list[str]:
    names = [
        "slope",
        "fixed point",
        "lift-off",
        "impact normal",
        "impact friction +",
        "impact friction -",
        "touchdown",
    ]
    names += ["no stall"] * n + ["normal force"] * n + ["friction +"] * n + ["friction -"] * n
    names += ["torque"] * (4 * n) + ["clearance"] * len(_clearance_phases(p))
    if p.target_speed is not None:
        names += ["speed low", "speed high"]
    return names


def _clearance_phases(p: GaitProblem) -> np.ndarray:
    s = np.linspace(0.0, 1.0, CLEARANCE_SAMPLES)
    s = np.union1d(s, p.scuff_band)
    outside = (s <= p.scuff_band[0]) | (s >= p.scuff_band[1])
    return s[outside & (s > 0.0) & (s < 1.0)]  # the ends are on the ground by construction


def required_clearance(p: GaitProblem, s: np.ndarray) -> np.ndarray:
    """The clearance the problem asks for at phases ``s`` outside the band [m]."""
    lo, hi = p.scuff_band
    s = np.asarray(s, dtype=float)
    ramp = np.where(s <= lo, s / lo if lo > 0 else 1.0, (1.0 - s) / (1.0 - hi) if hi < 1 else 1.0)
    return p.min_clearance * np.clip(ramp, 0.0, 1.0)


def swing_heights(zd: ZeroDynamics, s: np.ndarray) -> np.ndarray:
    """Swing-foot heights [m] of ``zd``'s gait at phases ``s``."""
    q = zd.gait.configuration(zd.gait.q1_plus + np.asarray(s) * zd.gait.delta_q1)
    return np.array([zd.biped.swing_foot_position(qi)[1] for qi in q])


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
    u_max: float,
    orbit: tuple[float, float, np.ndarray] | None = None,
) -> tuple[float, np.ndarray, list[ConstraintValue]]:
    """Objective, constraint vector (>= 0 when satisfied) and named summary of a gait.

    The constraints are evaluated at the Chebyshev nodes of ``zd``. They stay defined (and
    continuous) when the orbit does not exist, so that an optimizer can recover from there.

    Args:
        zd: the gait's zero dynamics.
        problem: the bounds.
        u_max: torque limit [N m].
        orbit: ``(slope, w-, w at the nodes)`` of the fixed point; ``None`` computes them in
            closed form (:func:`closed_form_orbit`).
    """
    p = problem
    gait = zd.gait
    terms = zd._node_terms
    lam, w_minus, w = orbit if orbit is not None else closed_form_orbit(zd)
    # Rates clipped at the stall margin keep the objective finite (and smooth) off the orbit.
    w_pos = np.maximum(w, p.min_speed_squared)
    u = terms.u0 + terms.u1 * w[:, None]
    grf = terms.f0 + terms.f1 * w[:, None]
    fn, ft = grf[:, 1], grf[:, 0]
    # Impact: the impulse and the lift-off velocity scale with dq1- (linear impact map).
    dq1m = -math.sqrt(max(w_minus, p.min_speed_squared))
    unit = zd._unit_impact
    impulse = unit.impulse * dq1m
    liftoff = unit.swing_foot_velocity[1] * dq1m
    foot_rate_z = (
        zd.biped.swing_foot_jacobian(gait.configuration(gait.q1_minus))
        @ gait.velocity(gait.q1_minus, dq1m)
    )[1]
    phases = _clearance_phases(p)
    height = swing_heights(zd, phases)
    clearance_margin = height - required_clearance(p, phases)
    force_scale = zd.biped.total_mass * zd.biped.gravity
    g = [
        (p.max_slope**2 - lam**2),
        w_minus - p.min_speed_squared,
        liftoff,
        impulse[1],
        (p.mu * impulse[1] - impulse[0]) / 10.0,
        (p.mu * impulse[1] + impulse[0]) / 10.0,
        (-foot_rate_z - p.min_touchdown_speed),
    ]
    gvec = np.concatenate(
        [
            np.array(g),
            w - p.min_speed_squared,
            (fn - p.min_normal_force) / force_scale,
            (p.mu * fn - ft) / force_scale,
            (p.mu * fn + ft) / force_scale,
            (u_max - u[:, 0]) / u_max,
            (u_max + u[:, 0]) / u_max,
            (u_max - u[:, 1]) / u_max,
            (u_max + u[:, 1]) / u_max,
            clearance_margin * 10.0,
        ]
    )
    # Objective on the clipped rates (defined even without an orbit).
    inv_rate = abs(gait.delta_q1) / np.sqrt(w_pos)
    period = zd._integral(inv_rate)
    x_minus = gait.pre_impact_state(dq1m)
    step_length = float(zd.biped.swing_foot_position(x_minus[:3])[0])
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
        rates = terms.dq_dq1 * (-np.sqrt(w_pos))[:, None]
        power = np.abs(u * rates[:, 1:]).sum(axis=1)
        cost = zd._integral(power * inv_rate) / (force_scale * step_length)
    ratio = np.abs(ft) / np.maximum(fn, 1e-12)
    summary = [
        ConstraintValue("|slope| of the restricted Poincare map", abs(lam), p.max_slope, "<=", "-"),
        ConstraintValue(
            "dq1-^2 at the fixed point", w_minus, p.min_speed_squared, ">=", "rad^2/s^2"
        ),
        ConstraintValue(
            "min dq1^2 along the step (no stall)",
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
            float(-foot_rate_z),
            p.min_touchdown_speed,
            ">=",
            "m/s",
        ),
        ConstraintValue("peak |u|", float(np.abs(u).max()), u_max, "<=", "N m"),
        ConstraintValue(
            f"min swing-foot height over {1e3 * p.min_clearance:g} mm clearance outside s in "
            f"{list(p.scuff_band)}",
            float(clearance_margin.min()),
            0.0,
            ">=",
            "m",
        ),
    ]
    if p.target_speed is not None:
        summary.append(
            ConstraintValue(
                "|speed - target|", abs(speed - p.target_speed), p.speed_tolerance, "<=", "m/s"
            )
        )
    return float(cost), gvec, summary


def optimize_gait(
    biped: ThreeLinkBiped,
    problem: GaitProblem | None = None,
    callback: Callable[[IterationReport], None] | None = None,
    *,
    _evaluator: type[_Evaluator] = _Evaluator,
) -> GaitOptimizationResult:
    """Find an energy-optimal, impact-invariant gait for ``biped`` with SciPy's SLSQP.

    Args:
        biped: the robot (its URDF effort limit is the default torque limit).
        problem: the design problem; ``None`` for the defaults of :class:`GaitProblem`.
        callback: called after every iteration with an :class:`IterationReport` (for progress
            bars).

    Returns:
        A :class:`GaitOptimizationResult`; ``success`` is False (with the violated constraints in
        ``message``) when no feasible gait was found. It never raises for an infeasible problem.
    """
    require_two_outputs(biped, "optimize_gait")
    if not isinstance(biped, ThreeLinkBiped):
        raise GaitError(
            "optimize_gait: the gait optimizer of this release designs gaits for the 3-link "
            f"biped (ThreeLinkBiped), got {type(biped).__name__}"
        )
    p = problem if problem is not None else GaitProblem()
    if not isinstance(p, GaitProblem):
        raise ParameterError(f"problem must be a GaitProblem, got {type(p).__name__}")
    evaluator = _evaluator(biped, p)  # private hook: benchmarks swap in a brute-force orbit
    x0 = np.asarray(p.start, dtype=float) if p.start is not None else _default_start(p)
    bounds = _bounds(p)
    x0 = np.clip(x0, [b[0] for b in bounds], [b[1] for b in bounds])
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
    res = minimize(
        lambda x: evaluator(x)[0] * scale,
        x0,
        method="SLSQP",
        bounds=bounds,
        constraints=[{"type": "ineq", "fun": lambda x: evaluator(x)[1]}],
        callback=on_iteration,
        options={"maxiter": p.max_iterations, "ftol": p.tolerance},
    )
    wall = time.perf_counter() - t0
    x = np.asarray(res.x, dtype=float)
    gait = _decode(biped, p, x)
    zd = ZeroDynamics(biped, gait, nodes=p.nodes)
    cost, _, summary = evaluate_gait_constraints(zd, p, evaluator.u_max)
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
    gait = gait.with_metadata(
        source="biped_pin.optimize_gait",
        objective=p.objective,
        cost=cost,
    )
    return GaitOptimizationResult(
        success=success,
        message=message,
        gait=gait,
        orbit=orbit,
        cost=cost,
        iterations=int(res.nit),
        evaluations=evaluator.count,
        wall_time=wall,
        constraints=tuple(summary),
        problem=p,
        x=x,
    )
