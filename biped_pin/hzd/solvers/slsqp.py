"""SciPy's SLSQP on finite differences of the numeric evaluation (the solver before 0.3).

Kept as an option and as the benchmark's baseline: every candidate is decoded into a gait (the
solved touchdown output by Newton's method), its zero dynamics evaluated at the Chebyshev nodes
and its constraints by :func:`~biped_pin.hzd.constraints.evaluate_gait_constraints`; SLSQP takes
forward differences of all of it. It imposes the path constraints at the nodes only, so a
refinement can tighten its bounds (the dense check's measured overshoot) but not add phases.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize

from ...exceptions import BipedError
from ..constraints import ConstraintValue, closed_form_orbit, evaluate_gait_constraints
from ..problem import GaitDesign
from ..zero_dynamics import ZeroDynamics
from .base import IterationReport, SolverOutcome

__all__ = ["DEFAULT_TOLERANCE", "Evaluator", "solve"]

#: SLSQP's ``ftol`` on the objective scaled to 1 at the start, when the problem gives none.
DEFAULT_TOLERANCE = 1e-12
_FAILED_COST = 1e6  # objective and constraint violation reported for a candidate that fails
#: SLSQP exit modes of a numerical breakdown (not of convergence or of the iteration limit):
#: 3-8, the LSQ subproblem's iteration limit, incompatible linearized constraints, singular
#: matrices, a positive directional derivative in the line search.
_SLSQP_BREAKDOWNS = frozenset(range(3, 9))
#: How many times SLSQP is restarted after a breakdown (fresh quasi-Newton matrix,
#: central-difference objective gradient).
_SLSQP_RESTARTS = 2
#: Problem fields a tightening moves, by the dense check's key: (field, direction).
_TIGHTENED = {
    "normal_force": ("min_normal_force", 1.0),
    "stall": ("min_speed_squared", 1.0),
    "touchdown_speed": ("min_touchdown_speed", 1.0),
}


class Evaluator:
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
    if p.max_touchdown_speed is not None:
        names += ["touchdown speed, at most"]
    if p.max_touchdown_swing_speed is not None:
        names += ["touchdown swing speed +", "touchdown swing speed -"]
    names += ["no stall"] * n + ["normal force"] * n + ["friction +"] * n + ["friction -"] * n
    names += ["torque"] * (2 * design.biped.nu * n)
    names += ["joint limit"] * (2 * len(design.joint_limits) * design.limit_phases().size)
    names += ["clearance"] * len(design.clearance_phases())
    if p.target_speed is not None:
        names += ["speed low", "speed high"]
    return names


def solve(
    design: GaitDesign,
    x0: np.ndarray,
    *,
    extra_phases: tuple[float, ...] = (),
    tightening: dict[str, float] | None = None,
    warm: object = None,
    report: Callable[[IterationReport], None] | None = None,
    stage: str = "solve",
    t0: float | None = None,
    evaluator: type[Evaluator] = Evaluator,
) -> SolverOutcome:
    """Solve ``design``'s problem with SLSQP from ``x0``.

    ``extra_phases`` and ``warm`` are accepted for the common signature and not used (SLSQP
    imposes the path constraints at the Chebyshev nodes); a ``tightening`` of the normal force,
    stall and friction bounds is applied to the problem. ``evaluator`` is a hook for the
    benchmarks (a brute-force orbit in place of the closed form).
    """
    del extra_phases, warm
    t0 = time.perf_counter() if t0 is None else t0
    p = design.problem
    t = dict(tightening or {})
    changes = {
        field: getattr(p, field) + sign * t[key]
        for key, (field, sign) in _TIGHTENED.items()
        if key in t
    }
    if "friction" in t:
        changes["mu"] = p.mu - t["friction"]
    if changes:
        design = GaitDesign(design.biped, replace(p, **changes))
    ev = evaluator(design)
    bounds = design.bounds()
    x0 = np.clip(np.asarray(x0, dtype=float), [b[0] for b in bounds], [b[1] for b in bounds])
    count = [0]

    def on_iteration(xk: np.ndarray) -> None:
        count[0] += 1
        if report is None:
            return
        cost, _, summary = ev(xk)
        worst = min(summary, key=lambda cv: cv.margin) if summary else None
        report(
            IterationReport(
                iteration=count[0],
                cost=cost,
                worst_constraint=worst.name if worst else "no gait at this iterate",
                worst_margin=worst.margin if worst else -math.inf,
                elapsed=time.perf_counter() - t0,
                stage=stage,
            )
        )

    # Scale the objective to O(1) at the start, so that SLSQP's tolerance is relative.
    scale = 1.0 / max(abs(ev(x0)[0]), 1e-12)
    tol = p.tolerance if p.tolerance is not None else DEFAULT_TOLERANCE
    start, iterations = x0, 0
    for attempt in range(1 + _SLSQP_RESTARTS):
        res = minimize(
            lambda x: ev(x)[0] * scale,
            start,
            # Restarts take central differences of the objective: its forward differences'
            # error is what breaks SLSQP down next to active constraints (measured: the
            # cost-of-transport problem from its default start).
            jac=None if attempt == 0 else "3-point",
            method="SLSQP",
            bounds=bounds,
            constraints=[{"type": "ineq", "fun": lambda x: ev(x)[1]}],
            callback=on_iteration,
            options={"maxiter": max(p.max_iterations - iterations, 1), "ftol": tol},
        )
        iterations += int(res.nit)
        # A breakdown of SLSQP's quadratic subproblem or line search (typically next to the
        # optimum) is cured by a fresh start there with a fresh quasi-Newton matrix.
        if res.status not in _SLSQP_BREAKDOWNS or iterations >= p.max_iterations:
            break
        start = np.asarray(res.x, dtype=float)
    _, _, summary = ev(np.asarray(res.x, dtype=float))
    bad = [c for c in summary if not c.satisfied()]
    worst = min(bad, key=lambda c: c.margin) if bad else None
    return SolverOutcome(
        x=np.asarray(res.x, dtype=float),
        converged=bool(res.success),
        optimal=bool(res.success),
        status=f"exit mode {int(res.status)}",
        message=f"SLSQP: {res.message}",
        iterations=iterations,
        evaluations=ev.count,
        worst=f"{worst.name} (off by {-worst.margin:.3g} {worst.unit})" if worst else "",
    )
