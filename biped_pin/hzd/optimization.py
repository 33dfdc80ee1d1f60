"""Gait design you can trust: solve, check every constraint densely, refine, retry.

:func:`solve_gait` runs the problem's solver (IPOPT on exact derivatives by default; see
:mod:`biped_pin.hzd.solvers`) from the built-in start, then checks every constraint on
``problem.dense_samples`` phases (:func:`~biped_pin.hzd.dense_check.dense_check`). Where a path
constraint is violated between the points the solver imposed it at, those phases become
constraint points and the problem is solved again from the last solution; a violation that
survives that is removed by tightening its bound by twice the measured overshoot. A start from
which the solver does not converge is followed by the caller's starts (a library's
neighbours) and by ``problem.multistart`` perturbed built-in starts.

The result's :attr:`GaitOptimizationResult.success` needs three things: the solver converged,
the dense check holds, and a closed-loop walk of ``problem.verify_steps`` steps from the orbit
completed. The walk is the walking layer's (:func:`biped_pin.optimize_gait` runs it); a result
of :func:`solve_gait` alone has ``walk=None`` and says so.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .._repr import compact_repr
from ..codec import to_json
from ..exceptions import GaitError, ParameterError
from .constraints import (
    ConstraintValue,
    closed_form_orbit,
    evaluate_gait_constraints,
    swing_heights,
)
from .dense_check import DenseCheck, dense_check
from .gait import BezierGait
from .problem import (
    DEFAULT_STEP_ANGLE_RANGE,
    OBJECTIVES,
    GaitDesign,
    GaitProblem,
    required_clearance,
)
from .solvers import IterationReport, SolverOutcome, solver_function
from .zero_dynamics import PeriodicOrbit, ZeroDynamics

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped

__all__ = [
    "DEFAULT_STEP_ANGLE_RANGE",
    "OBJECTIVES",
    "ConstraintValue",
    "GaitDesign",
    "GaitOptimizationResult",
    "GaitProblem",
    "IterationReport",
    "closed_form_orbit",
    "evaluate_gait_constraints",
    "required_clearance",
    "solve_gait",
    "swing_heights",
]

#: A constraint is active when its margin is within this fraction of its bound [-], or within
#: ACTIVE_TOLERANCES times the dense check's tolerance of it.
ACTIVE_FRACTION = 1e-5
ACTIVE_TOLERANCES = 10.0
#: A tightening moves a bound inward by this many times the measured overshoot [-].
TIGHTEN_FACTOR = 2.0
#: The problem's own limits a failed design is solved again without, one at a time, to name the
#: one that binds: (in words, the constraint keys (a trailing ":" matches every joint's), the
#: relaxation as a tightening by key (negative: outward) from the problem). A limit is tried
#: when the solver's last iterate is within RELAX_NEAR of it (relative to its scale) or beyond.
_RELAXABLE = (
    ("the torque limits", ("torque:",), lambda p: -RELAX_FAR),
    ("the friction coefficient mu", ("friction", "impact_friction"), lambda p: -RELAX_FAR),
    ("the minimum normal force", ("normal_force",), lambda p: -p.min_normal_force),
    ("the touchdown speed limits", ("touchdown_speed", "touchdown_swing"), lambda p: -RELAX_FAR),
    ("the joint limits", ("joint:",), lambda p: -RELAX_FAR),
    ("the swing-foot clearance", ("clearance",), lambda p: -RELAX_FAR),
    ("the maximum |slope| (max_slope)", ("slope",), lambda p: -RELAX_FAR),
    ("the target speed", ("speed",), lambda p: -RELAX_FAR),
    ("the minimum dtheta^2 (min_speed_squared)", ("stall",), lambda p: -p.min_speed_squared),
)
#: How far a relaxed limit moves outward [its unit; for torque limits a fraction of them].
RELAX_FAR = 1e3
#: A limit is a candidate when its relative margin at the last iterate is below this [-].
RELAX_NEAR = 0.05
#: At most this many limits are tried, each solve capped at RELAX_ITERATIONS iterations.
MAX_RELAXATIONS = 3
RELAX_ITERATIONS = 150
#: Perturbations of the built-in start for the multi-start: (stride, lean, knee bend) [rad]
#: added to the problem's, in the order tried.
_PERTURBATIONS = (
    (0.05, 0.0, 0.0),
    (-0.05, 0.0, 0.0),
    (0.0, 0.1, 0.0),
    (0.0, -0.1, 0.0),
    (0.1, 0.05, 0.2),
    (-0.1, 0.05, -0.2),
    (0.15, 0.0, 0.0),
    (-0.1, -0.05, 0.0),
)


@dataclass(frozen=True)
class GaitOptimizationResult:
    """The outcome of a gait optimization, with the checks that make it trustworthy.

    Attributes:
        success: the solver converged, the dense check holds, and the verification walk
            completed (``failed`` names what did not).
        message: what happened, in words: the solver, the dense check, the walk.
        gait: the best gait found (impact invariant by construction).
        orbit: its periodic orbit (zero dynamics).
        cost: objective value (unit depends on ``problem.objective``).
        iterations: solver iterations, over every solve (refinements, starts).
        evaluations: objective evaluations, over every solve.
        wall_time: seconds spent in all (solves, checks and the walk).
        constraints: every constraint at its worst over the dense grid.
        problem: the problem that was solved.
        x: the decision vector.
        converged: the solver reported convergence.
        solver_status: the solver's own status word (IPOPT's ``Solve_Succeeded``, ...).
        dense: the dense check (None when no gait came out of the solver).
        walk: the verification walk's summary (the walking layer's
            :class:`~biped_pin.walking.design.WalkCheck`; None when it did not run).
        active: the constraints (and box bounds) that hold with no margin: what decides the
            optimum.
        refinements: solves repeated after a failed dense check.
        extra_phases: the phases [-] the refinements added.
        tightening: bounds moved inward by the refinements, by constraint key [its unit].
        starts: starts tried (1 when the first converged).
        binding: when no start converged, the problem's limits without which it solves (each
            tried alone; empty when none of those tried was it, or the solver converged).
        timings: seconds by stage (``"solve"``, ``"dense check"``, ``"walk"``).
        warm_start: the solver's end state, a warm start for a neighbouring problem.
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
    converged: bool = False
    solver_status: str = ""
    dense: DenseCheck | None = field(default=None, repr=False)
    walk: Any = field(default=None, repr=False)
    active: tuple[str, ...] = ()
    refinements: int = 0
    extra_phases: tuple[float, ...] = field(default=(), repr=False)
    tightening: dict = field(default_factory=dict, repr=False)
    starts: int = 1
    binding: tuple[str, ...] = ()
    timings: dict = field(default_factory=dict, repr=False)
    warm_start: Any = field(default=None, repr=False, compare=False)

    def __repr__(self) -> str:
        return compact_repr(
            self, "success", "cost", "iterations", "wall_time", "solver_status", "failed", "message"
        )

    @property
    def dense_holds(self) -> bool:
        """True when the dense check ran and holds."""
        return self.dense is not None and self.dense.holds

    @property
    def designed(self) -> bool:
        """True when the solver converged and the dense check holds (all but the walk)."""
        return bool(self.converged and self.dense_holds)

    @property
    def failed(self) -> tuple[str, ...]:
        """Which of the three checks failed: ``"solver"``, ``"dense check"``, ``"walk"``."""
        out = []
        if not self.converged:
            out.append("solver")
        if not self.dense_holds:
            out.append("dense check")
        if self.walk is None or not getattr(self.walk, "completed", False):
            out.append("walk")
        return tuple(out)

    def violated(self, tol: float = 1e-6) -> list[ConstraintValue]:
        """The constraints whose margin is below ``-tol`` (on the dense grid)."""
        return [c for c in self.constraints if not c.satisfied(tol)]

    def is_feasible(self, tol: float = 1e-6) -> bool:
        """True when every constraint holds within ``tol`` (on the dense grid)."""
        return not self.violated(tol)

    def to_dict(self) -> dict:
        """The outcome as strict JSON (:func:`~biped_pin.codec.to_json`, NaN as null;
        ``biped-pin optimize --json``).

        Returns:
            ``success``, ``failed`` (the checks that failed), ``message``, ``solver`` and its
            ``solver_status``, ``converged``, ``dense_check`` (``samples``, ``holds``),
            ``walk`` (``completed``, ``steps``, ``message``; null when none ran), ``active``,
            ``refinements``, ``starts``, ``timings`` [s], ``cost``, ``iterations``,
            ``evaluations``, ``wall_time`` [s], ``constraints`` (per constraint ``name``,
            ``value``, ``bound``, ``kind``, ``unit``, ``margin``) and ``orbit`` (the orbit's
            figures).
        """
        walk = self.walk
        return to_json(
            {
                "success": self.success,
                "failed": list(self.failed),
                "message": self.message,
                "solver": self.problem.solver,
                "solver_status": self.solver_status,
                "converged": self.converged,
                "dense_check": {
                    "samples": self.dense.samples if self.dense else 0,
                    "holds": self.dense_holds,
                },
                "walk": None
                if walk is None
                else {"completed": walk.completed, "steps": walk.finished, "message": walk.message},
                "active": list(self.active),
                "refinements": self.refinements,
                "starts": self.starts,
                "timings": self.timings,
                "cost": self.cost,
                "iterations": self.iterations,
                "evaluations": self.evaluations,
                "wall_time": self.wall_time,
                "constraints": [
                    {
                        "name": c.name,
                        "value": c.value,
                        "bound": c.bound,
                        "kind": c.kind,
                        "unit": c.unit,
                        "margin": c.margin,
                    }
                    for c in self.constraints
                ],
                "orbit": self.orbit.figures(),
            }
        )

    def with_walk(self, walk: Any, walk_time: float) -> GaitOptimizationResult:
        """This result with the verification walk's summary (``walk.completed``, ``message``)
        and its time added; ``success`` and ``message`` follow."""
        timings = {**self.timings, "walk": walk_time}
        done = bool(self.designed and walk is not None and walk.completed)
        text = self.message.split("; walk:")[0] + f"; walk: {walk.message}"
        record = {"steps": walk.steps, "completed": bool(walk.completed), "message": walk.message}
        return replace(
            self,
            gait=self.gait.with_metadata(walk=record),
            walk=walk,
            success=done,
            message=text,
            wall_time=self.wall_time + walk_time,
            timings=timings,
        )


def _encode(design: GaitDesign, gait: BezierGait) -> np.ndarray:
    """The design's decision vector of a gait (of the design's order and outputs)."""
    M = design.M
    return np.concatenate(
        [[gait.theta_minus], gait.alpha[:, 2:M].ravel(), np.delete(gait.alpha[:, M], design.k)]
    )


def _perturbed_starts(design: GaitDesign, count: int) -> list[np.ndarray]:
    """Up to ``count`` built-in starts of perturbed strides, leans and knee bends."""
    p = design.problem
    out = []
    for stride, lean, bend in _PERTURBATIONS[:count]:
        try:
            other = GaitDesign(
                design.biped,
                replace(
                    p,
                    start_stride=max(p.start_stride + stride, 0.02),
                    start_lean=p.start_lean + lean,
                    start_knee_bend=max(p.start_knee_bend + bend, 0.0),
                    joint_limits=p.joint_limits,
                ),
                warn=False,
            )
            out.append(_encode(design, other.decode(other.start())))
        except (GaitError, ParameterError):
            continue
    return out


def _active(design: GaitDesign, dense: DenseCheck | None, x: np.ndarray) -> tuple[str, ...]:
    """The constraints and box bounds with no margin at the solution."""
    names = []
    if dense is not None:
        for m in dense.margins:
            if abs(m.margin) <= max(
                ACTIVE_TOLERANCES * m.tolerance, ACTIVE_FRACTION * abs(m.bound)
            ):
                names.append(m.name)
    labels = design.variable_names()
    for value, (lo, hi), label in zip(x, design.bounds(), labels, strict=True):
        span = max(hi - lo, 1e-12)
        if value - lo <= 1e-7 * span:
            names.append(f"box: {label} at its lower bound {lo:g}")
        elif hi - value <= 1e-7 * span:
            names.append(f"box: {label} at its upper bound {hi:g}")
    return tuple(names)


def _around(phases: Sequence[float], nodes: int) -> list[float]:
    """Each violated phase and two beside it, half a node spacing away [-]: one point alone
    leaves the constraint free just beside it (measured: the 3-link at 0.3 m/s, whose stall
    bound is violated at one phase, needs 1060 iterations with it and 21 with its neighbours)."""
    h = 0.5 / nodes
    out = []
    for s in phases:
        out += [s, min(s + h, 1.0), max(s - h, 0.0)]
    return out


def _tighten(tightening: dict[str, float], dense: DenseCheck) -> dict[str, float]:
    """Each violated constraint's bound moved inward by TIGHTEN_FACTOR times its overshoot."""
    out = dict(tightening)
    for m in dense.violated():
        key = "friction" if m.key == "impact_friction" else m.key
        out[key] = out.get(key, 0.0) + TIGHTEN_FACTOR * max(-m.margin, m.tolerance)
    return out


def _binding(design: GaitDesign, margins: dict[str, float], run) -> tuple[list[str], list[str]]:
    """The problem's limits that bind: those near or beyond their bound at the last iterate,
    closest first, each relaxed alone; returns (the ones whose relaxation solves, the tried)."""
    p = design.problem
    near = []
    for name, keys, relax in _RELAXABLE:
        mine = {k: v for k, v in margins.items() if any(_matches(k, key) for key in keys)}
        if mine and min(mine.values()) <= RELAX_NEAR:
            near.append((abs(min(mine.values())), name, {k: relax(p) for k in mine}))
    near.sort(key=lambda item: item[0])
    found, tried = [], []
    for _, name, relaxation in near[:MAX_RELAXATIONS]:
        tried.append(name)
        if run(relaxation).converged:
            found.append(name)
            break
    return found, tried


def _matches(key: str, pattern: str) -> bool:
    return key.startswith(pattern) if pattern.endswith(":") else key == pattern


def solve_gait(
    biped: PlanarBiped,
    problem: GaitProblem | None = None,
    callback: Callable[[IterationReport], None] | None = None,
    *,
    starts: Sequence[Sequence[float]] = (),
    warm_start: Any = None,
    phases: Sequence[float] = (),
    _solver_options: dict | None = None,
) -> GaitOptimizationResult:
    """Design a gait for ``biped``: solve, check densely, refine, and retry other starts.

    Args:
        biped: the robot (its URDF effort limits are the default torque limits).
        problem: the design problem; ``None`` for the defaults of :class:`GaitProblem`.
        callback: called after every solver iteration with an :class:`IterationReport` (its
            ``stage`` says which solve: ``"solve"``, ``"refine 2"``, ``"start 3"``).
        starts: further starts (decision vectors) tried, in order, when the first fails (a
            library passes its neighbours' solutions).
        warm_start: a neighbour's ``result.warm_start`` for the first solve.
        phases: phases [-] where the path constraints are imposed from the first solve on,
            besides the default ones (a neighbour's ``result.extra_phases``: where its dense
            check found them violated).

    Returns:
        A :class:`GaitOptimizationResult` with ``walk=None`` (the walking layer's
        :func:`biped_pin.optimize_gait` adds the walk); it never raises for an infeasible
        problem: ``message`` names the binding constraint.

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
    solve = solver_function(p.solver)
    extra_solver = dict(_solver_options or {})
    n = p.n_variables(design.m)
    for i, s in enumerate(starts):
        if len(s) != n:
            raise ParameterError(f"starts[{i}] must hold {n} numbers, got {len(s)}")
    first = np.asarray(p.start, dtype=float) if p.start is not None else design.start()
    box = design.bounds()
    first = np.clip(first, [b[0] for b in box], [b[1] for b in box])
    try:
        design.decode(first)
    except GaitError as exc:
        raise ParameterError(
            f"the problem's start does not give a gait on {biped.description.name}: {exc} "
            "(check theta_minus_bounds, start_stride or start)"
        ) from exc
    t0 = time.perf_counter()
    timings = {"solve": 0.0, "dense check": 0.0}
    totals = {"iterations": 0, "evaluations": 0}
    queue: list[tuple[str, np.ndarray]] = [("solve", first)]
    queue += [(f"start {i + 2}", np.asarray(s, dtype=float)) for i, s in enumerate(starts)]
    perturbed_added = False
    best: tuple | None = None  # (rank, outcome, gait, zd, dense, refinements, extra, tight)
    tried = 0

    def run(x0, stage, extra=(), tight=None, warm=None) -> SolverOutcome:
        ts = time.perf_counter()
        outcome = solve(
            design,
            x0,
            extra_phases=extra,
            tightening=tight,
            warm=warm,
            report=callback,
            stage=stage,
            t0=t0,
            **extra_solver,
        )
        timings["solve"] += time.perf_counter() - ts
        totals["iterations"] += outcome.iterations
        totals["evaluations"] += outcome.evaluations
        return outcome

    def check(outcome: SolverOutcome):
        ts = time.perf_counter()
        try:
            gait = design.decode(outcome.x)
            with np.errstate(all="ignore"):
                zd = ZeroDynamics(biped, gait, nodes=p.nodes)
                dense = dense_check(zd, design)
        except GaitError:
            gait = zd = dense = None
        timings["dense check"] += time.perf_counter() - ts
        return gait, zd, dense

    while queue:
        stage, x0 = queue.pop(0)
        tried += 1
        extra: tuple[float, ...] = tuple(dict.fromkeys(map(float, phases))) if tried == 1 else ()
        outcome = run(x0, stage, extra, warm=warm_start if tried == 1 else None)
        gait, zd, dense = check(outcome)
        tight: dict[str, float] = {}
        refinements = 0
        while (
            outcome.converged
            and dense is not None
            and not dense.holds
            and refinements < p.max_refinements
        ):
            refinements += 1
            # The newest violations first: when the slots run out, the oldest phases go.
            found = _around(dense.violated_phases(), p.nodes)
            new = tuple(dict.fromkeys([*found, *extra]))
            if set(new) == set(extra) or refinements == p.max_refinements:
                tight = _tighten(tight, dense)  # the phases did not help: move the bounds
            extra = new
            outcome = run(outcome.x, f"refine {refinements}", extra, tight, warm=outcome.warm)
            gait, zd, dense = check(outcome)
        rank = (
            2
            if outcome.converged and dense is not None and dense.holds
            else 1
            if dense is not None and dense.holds
            else 0
        )
        if gait is not None and (best is None or rank > best[0]):
            best = (rank, outcome, gait, zd, dense, refinements, extra, tight)
        if rank == 2:
            break
        if not queue and not perturbed_added and p.multistart > 0:
            perturbed_added = True
            queue += [
                (f"start {tried + 1 + i}", x)
                for i, x in enumerate(_perturbed_starts(design, p.multistart))
            ]
    if best is None:  # no start gave a gait at the solver's end: report the first start
        gait = design.decode(first)
        zd = ZeroDynamics(biped, gait, nodes=p.nodes)
        with np.errstate(all="ignore"):
            dense = dense_check(zd, design)
        best = (0, outcome, gait, zd, dense, 0, (), {})
        x = first
    rank, outcome, gait, zd, dense, refinements, extra, tight = best
    binding: list[str] = []
    tried_limits: list[str] = []
    if not outcome.converged and rank == 0 and outcome.margins:
        capped = GaitDesign(biped, replace(p, max_iterations=RELAX_ITERATIONS), warn=False)

        def relaxed(relaxation: dict[str, float]) -> SolverOutcome:
            ts = time.perf_counter()
            out = solve(capped, first, tightening=relaxation, stage="relaxed", t0=t0)
            timings["diagnosis"] = timings.get("diagnosis", 0.0) + time.perf_counter() - ts
            return out

        binding, tried_limits = _binding(design, outcome.margins, relaxed)
    x = _encode(design, gait)
    orbit = zd.periodic_orbit()
    cost, _, _ = evaluate_gait_constraints(zd, p, design)
    constraints = tuple(m.as_constraint() for m in dense.margins)
    parts = [
        outcome.message
        + (f" (worst: {outcome.worst})" if outcome.worst and not outcome.converged else "")
    ]
    if binding:
        parts.append(f"binding: {binding[0]} (the problem solves without them)")
    elif tried_limits:
        parts.append(f"binding: none of {', '.join(tried_limits)} alone")
    if refinements:
        parts.append(f"{refinements} refinement{'s' if refinements > 1 else ''}")
    parts.append(f"dense check ({p.dense_samples} phases): {dense.message}")
    if not orbit.exists:
        parts.append(orbit.message)
    parts.append("walk: not run")
    extra_meta = {"ground_slope": p.ground_slope} if p.ground_slope != 0.0 else {}
    if design.motors is not None:
        extra_meta["motors"] = [m.document() for m in design.motors]
    gait = gait.with_metadata(
        source="biped_pin.optimize_gait",
        objective=p.objective,
        cost=cost,
        solver=p.solver,
        problem=json.loads(json.dumps(dataclasses.asdict(replace(p, start=None)))),
        dense_check={"samples": p.dense_samples, "holds": bool(dense.holds)},
        **extra_meta,
    )
    return GaitOptimizationResult(
        success=False,
        message="; ".join(parts),
        gait=gait,
        orbit=orbit,
        cost=float(cost),
        iterations=totals["iterations"],
        evaluations=totals["evaluations"],
        wall_time=time.perf_counter() - t0,
        constraints=constraints,
        problem=p,
        x=x,
        converged=outcome.converged,
        solver_status=outcome.status,
        dense=dense,
        walk=None,
        active=_active(design, dense, x),
        refinements=refinements,
        extra_phases=tuple(extra),
        tightening=dict(tight),
        starts=tried,
        binding=tuple(binding),
        timings=timings,
        warm_start=outcome.warm,
    )
