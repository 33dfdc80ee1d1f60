"""Running gaits designed and verified: full-order collocation, then a run on Pinocchio.

:func:`optimize_running_gait` is to running what :func:`~biped_pin.optimize_gait` is to walking:
the gait is a success only when the collocation converged, its closed loop re-integrates onto
its nodes, every path constraint holds on the dense trajectory, and the hybrid simulator on
Pinocchio (:func:`~biped_pin.walking.running.simulate_running`, an implementation independent of
the collocation's CasADi model) runs its steps from the gait's own state without a fall.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from .._repr import compact_repr
from ..codec import to_json
from ..exceptions import GaitError, ParameterError
from ..hzd.hybrid_gait import CollocationResult, CollocationSettings, HybridGait, collocate_gait
from ..hzd.problem import GaitProblem
from .run_regulation import PeriodUpdateDesign, design_period_update
from .running import RunningPoincare, RunResult, running_poincare, simulate_running

__all__ = ["RunningAnalysis", "RunningDesign", "analyze_running", "optimize_running_gait"]

#: Steps the verifying run takes.
VERIFY_STEPS = 10
#: The verifying run's steps must repeat the collocated period to this [s] (the shipped gait:
#: 1e-8 s; the collocation and the simulator are independent implementations of one model).
PERIOD_TOLERANCE = 1e-6


@dataclass(frozen=True)
class RunningDesign:
    """A collocated running gait and the run that verifies it.

    Attributes:
        collocation: the :class:`~biped_pin.hzd.hybrid_gait.CollocationResult`.
        run: the verifying :class:`~biped_pin.walking.running.RunResult` (None when the
            collocation failed and nothing was run).
    """

    collocation: CollocationResult
    run: RunResult | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def gait(self):
        """The designed :class:`~biped_pin.hzd.hybrid_gait.HybridGait`, its metadata saying
        what designed it and how it was verified (what its gait file records)."""
        return self.collocation.gait

    @property
    def period_error(self) -> float:
        """The verifying run's largest distance of a step's period from the gait's [s]."""
        if self.run is None or not self.run.steps:
            return math.inf
        return float(max(abs(s.period - self.gait.period) for s in self.run.steps))

    @property
    def success(self) -> bool:
        """The collocation is verified, and the run completed every step with the collocated
        period."""
        ran = self.run is not None and self.run.completed
        return self.collocation.success and ran and self.period_error <= PERIOD_TOLERANCE

    @property
    def message(self) -> str:
        """What happened, in words."""
        if self.run is None:
            return f"{self.collocation.message}; run: not run"
        return (
            f"{self.collocation.message}; run: {self.run.message}, periods within "
            f"{self.period_error:.1e} s of the gait's"
        )

    def to_dict(self) -> dict:
        """The figures as JSON-ready values."""
        return to_json(
            {
                **self.collocation.to_dict(),
                "success": self.success,
                "message": self.message,
                "period_error": self.period_error,
                "run": None if self.run is None else self.run.to_dict(),
            }
        )


def optimize_running_gait(
    biped,
    problem: GaitProblem,
    settings: CollocationSettings | None = None,
    steps: int = VERIFY_STEPS,
) -> RunningDesign:
    """Design a running gait by collocation and verify it on Pinocchio.

    Args:
        biped: the robot.
        problem: its limits and objective (see :func:`~biped_pin.collocate_gait`).
        settings: the collocation's (None: :class:`CollocationSettings`' defaults).
        steps: steps of the verifying run (>= 1).

    Raises:
        ParameterError: for bad arguments (see :func:`~biped_pin.collocate_gait`).
    """
    if not isinstance(problem, GaitProblem):
        raise ParameterError(f"problem must be a GaitProblem, got {type(problem).__name__}")
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
        raise ParameterError(f"steps must be a positive integer, got {steps!r}")
    result = collocate_gait(biped, problem, "running", settings)
    if not result.converged:
        return RunningDesign(result)
    run = simulate_running(biped, result.gait, steps=steps, mu=problem.mu, record=False)
    design = RunningDesign(result, run)
    metadata = {
        "source": "biped_pin.optimize_running_gait",
        "problem": dataclasses.asdict(problem),
        "settings": dataclasses.asdict(result.settings) if result.settings else None,
        "verification": {
            "success": design.success,
            "iterations": result.iterations,
            "max_defect": result.max_defect,
            "reintegration_error": result.reintegration_error,
            "dense_margins": result.dense_margins,
            "run": run.message,
            "period_error": design.period_error,
        },
    }
    gait = dataclasses.replace(result.gait, metadata={**result.gait.metadata, **metadata})
    return RunningDesign(dataclasses.replace(result, gait=gait), run)


@dataclass(frozen=True)
class RunningAnalysis:
    """The stability analysis of a running gait: its full-order Poincare map, or why there is
    none (a step of the map fell, Newton's method did not converge).

    Attributes:
        poincare: the :class:`~biped_pin.walking.running.RunningPoincare` (None when the
            analysis failed).
        message: what was found, in words.
        update: the event-based period update and the stability of the loop it closes
            (:class:`~biped_pin.walking.run_regulation.PeriodUpdateDesign`; None when not
            asked for or when the map failed).
    """

    poincare: RunningPoincare | None
    message: str
    update: PeriodUpdateDesign | None = None

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def stable(self) -> bool:
        """The map exists and every eigenvalue is inside the unit circle."""
        return self.poincare is not None and self.poincare.stable

    def to_dict(self) -> dict:
        """The figures as JSON-ready values."""
        record = {} if self.poincare is None else self.poincare.to_dict()
        update = None if self.update is None else self.update.to_dict()
        return to_json(
            {**record, "stable": self.stable, "message": self.message, "period_update": update}
        )


def analyze_running(
    biped, gait, mu: float | None = None, period_update: bool = True
) -> RunningAnalysis:
    """The full-order Poincare analysis of a running gait, failures reported in the result.

    Args:
        biped: the robot.
        gait: the running :class:`~biped_pin.hzd.hybrid_gait.HybridGait`.
        mu: the friction coefficient of the simulated steps (None: the one the gait records,
            else the simulator's default).
        period_update: also design the event-based period update
            (:func:`~biped_pin.walking.run_regulation.design_period_update`) and prove the loop
            it closes stable.

    Raises:
        ParameterError: for bad arguments; GaitError: for a gait that is not a running gait of
            this robot.
    """
    if not isinstance(gait, HybridGait) or gait.gait_type != "running":
        raise GaitError(f"analyze_running takes a running HybridGait, got {gait!r}")
    if not isinstance(period_update, bool):
        raise ParameterError(f"period_update must be True or False, got {period_update!r}")
    gait.outputs.check_robot(biped, "analyze_running")
    recorded = (gait.metadata.get("problem") or {}).get("mu")
    mu = mu if mu is not None else recorded
    try:
        result = running_poincare(biped, gait, **({"mu": float(mu)} if mu is not None else {}))
    except GaitError as exc:  # the gait is checked above: this is the analysis failing
        return RunningAnalysis(None, f"no Poincare map: {exc}")
    verdict = "stable" if result.stable else "UNSTABLE"
    message = f"{verdict}: largest |eigenvalue| {result.spectral_radius:.4f}"
    if not period_update:
        return RunningAnalysis(result, message)
    friction = {"mu": float(mu)} if mu is not None else {}
    try:
        update = design_period_update(biped, gait, poincare=result, **friction)
    except GaitError as exc:
        return RunningAnalysis(result, f"{message}; no period update: {exc}")
    verdict = "stable" if update.stable else "UNSTABLE"
    return RunningAnalysis(
        result,
        f"{message}; with the period update {verdict}: {update.spectral_radius:.4f}",
        update,
    )
