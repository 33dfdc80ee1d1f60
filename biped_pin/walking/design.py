"""Verified gait design: the optimizer's gait walked in closed loop before it is called a success.

:func:`optimize_gait` is :func:`~biped_pin.hzd.optimization.solve_gait` (solver, dense check,
refinement, retries) followed by a closed-loop walk of ``problem.verify_steps`` steps from the
orbit, with feedback linearization on the full model and the problem's friction coefficient
(the simulator ends a walk whose stance foot slips, whose swing foot scuffs outside the band,
or that falls). ``result.success`` means all three held; ``result.failed`` names what did not.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import ParameterError
from ..hzd.gait import BezierGait
from ..hzd.optimization import GaitOptimizationResult, GaitProblem, IterationReport, solve_gait
from ..hzd.zero_dynamics import ZeroDynamics
from ..robot.model import PlanarBiped
from ..robot.terrain import Slope
from .controller import FeedbackLinearization
from .simulation import SimulationOptions, simulate

__all__ = ["WalkCheck", "optimize_gait", "verify_walk"]


@dataclass(frozen=True)
class WalkCheck:
    """The closed-loop walk that verifies a gait.

    Attributes:
        completed: every step was taken.
        steps: steps asked for.
        finished: steps finished.
        status: how the walk ended (a :class:`~biped_pin.WalkStatus` value).
        message: the same in words.
        measured_speed: the walk's average speed [m/s].
        period_spread: largest ``|period - orbit period|`` over the finished steps [s] (the
            closed loop repeats the orbit: round-off of the integration).
        max_friction_ratio: largest ``|F_T| / F_N`` over the walk [-].
    """

    completed: bool
    steps: int
    finished: int
    status: str
    message: str
    measured_speed: float = math.nan
    period_spread: float = math.nan
    max_friction_ratio: float = math.nan


def verify_walk(
    biped: PlanarBiped, gait: BezierGait, problem: GaitProblem, steps: int | None = None
) -> WalkCheck:
    """Walk ``gait`` from its orbit for ``steps`` steps (``problem.verify_steps``) under feedback
    linearization, with the problem's friction coefficient and ground slope.

    Returns:
        A :class:`WalkCheck` (a walk without an orbit to start from does not complete).
    """
    steps = problem.verify_steps if steps is None else steps
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
        raise ParameterError(f"steps must be an integer >= 1, got {steps!r}")
    orbit = ZeroDynamics(biped, gait, nodes=problem.nodes).periodic_orbit(2)
    if not orbit.exists:
        return WalkCheck(False, steps, 0, "no orbit", f"not walked: {orbit.message}")
    options = SimulationOptions(mu=problem.mu)
    if problem.ground_slope != 0.0:
        options = SimulationOptions(mu=problem.mu, terrain=Slope(problem.ground_slope))
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    walk = simulate(biped, FeedbackLinearization(biped, gait), x0, steps=steps, options=options)
    done = walk.finished_steps
    spread = max((abs(s.period - orbit.period) for s in done), default=math.nan)
    friction = max((s.max_friction_ratio for s in walk.steps), default=math.nan)
    return WalkCheck(
        completed=bool(walk.completed),
        steps=steps,
        finished=len(done),
        status=walk.status.value,
        message=(
            f"{len(done)} of {steps} steps completed (periods within {spread:.1e} s of the orbit's)"
            if walk.completed
            else f"failed after {len(done)} of {steps} steps: {walk.message}"
        ),
        measured_speed=float(walk.average_speed) if done else math.nan,
        period_spread=float(spread),
        max_friction_ratio=float(friction),
    )


def optimize_gait(
    biped: PlanarBiped,
    problem: GaitProblem | None = None,
    callback: Callable[[IterationReport], None] | None = None,
    *,
    starts: Sequence[Sequence[float]] = (),
    warm_start: Any = None,
    walk: bool = True,
) -> GaitOptimizationResult:
    """Design a gait for ``biped`` and verify it: solver, dense check, closed-loop walk.

    Args:
        biped: the robot (its URDF effort limits are the default torque limits).
        problem: the design problem; ``None`` for the defaults of :class:`GaitProblem`
            (IPOPT on exact derivatives, dense check on 2001 phases, a 10-step walk).
        callback: called after every solver iteration with an :class:`IterationReport`.
        starts: further starts tried when the first fails (a library's neighbours).
        warm_start: a neighbour's ``result.warm_start``.
        walk: ``False`` skips the walk (``success`` is then False and ``failed`` says
            ``"walk"``; for studies that walk the gait themselves).

    Returns:
        A :class:`~biped_pin.hzd.optimization.GaitOptimizationResult`: ``success`` when the
        solver converged, the dense check holds and the walk completed; ``message`` says what
        happened and ``failed`` which check did not hold. It never raises for an infeasible
        problem.

    Raises:
        ParameterError: for a problem that is not a :class:`GaitProblem`, does not fit the
            robot, or whose start gives no gait.
        GaitError: when the robot has no phase variable.
    """
    result = solve_gait(biped, problem, callback, starts=starts, warm_start=warm_start)
    if not walk or not result.designed:
        return result
    t0 = time.perf_counter()
    with np.errstate(all="ignore"):
        check = verify_walk(biped, result.gait, result.problem)
    return result.with_walk(check, time.perf_counter() - t0)
