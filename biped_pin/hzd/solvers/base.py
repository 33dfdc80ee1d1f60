"""What every solver of :mod:`biped_pin.hzd.solvers` returns and reports."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..._repr import compact_repr

__all__ = ["IterationReport", "SolverOutcome"]


@dataclass(frozen=True)
class IterationReport:
    """What the progress callback receives after each optimizer iteration.

    Attributes:
        iteration: the iteration within the current solve (from 1).
        cost: the objective at the iterate (unit of ``problem.objective``).
        worst_constraint: the name of the constraint with the smallest margin.
        worst_margin: that margin, in the constraint's unit (negative: violated).
        elapsed: seconds since the optimization started.
        stage: what is running: ``"solve"``, ``"refine 1"``, ``"start 2"``, ...
    """

    iteration: int
    cost: float
    worst_constraint: str
    worst_margin: float
    elapsed: float
    stage: str = "solve"


@dataclass(frozen=True)
class SolverOutcome:
    """What one solve returned.

    Attributes:
        x: the design's decision vector at the end (see
            :class:`~biped_pin.hzd.problem.GaitDesign`).
        converged: the solver reports convergence (IPOPT: optimal, or solved to its acceptable
            level; SLSQP: its success flag).
        optimal: the solver reports an optimal point at its full tolerance.
        status: the solver's own status word (IPOPT's ``return_status``, SLSQP's exit mode).
        message: the solver's message in words.
        iterations: solver iterations.
        evaluations: objective evaluations.
        worst: the constraint the solver's last iterate violates most, or "" (an infeasible
            problem names its binding constraint with it).
        warm: solver-specific state for a warm start of a neighbouring problem.
        margins: each constraint's smallest margin at the last iterate, by constraint key,
            relative to its scale (negative: violated) [-]; empty when the solver does not say.
    """

    x: np.ndarray
    converged: bool
    optimal: bool
    status: str
    message: str
    iterations: int
    evaluations: int
    worst: str = ""
    warm: Any = field(default=None, repr=False, compare=False)
    margins: dict = field(default_factory=dict, repr=False, compare=False)

    def __repr__(self) -> str:
        return compact_repr(self)
