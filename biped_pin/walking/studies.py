"""Studies over the ground and the motors: which terrain and which torque limit a controller
walks, in parallel on the robustness studies' machinery (local processes or Dask).

- :func:`terrain_study`: one walk per terrain (slopes, ledges, profiles).
- :func:`largest_ledge`: the largest step down (or up) a controller survives, on a grid of
  heights (every height up to it survived).
- :func:`torque_limit_study`: the smallest torque limit at which a controller still walks every
  step, on a grid of limits.

Every walk starts on the gait's orbit, right after an impact; its controller is rebuilt in the
worker from :meth:`~biped_pin.Controller.recipe`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from .._repr import compact_repr
from ..exceptions import ParameterError
from ..robot.model import PlanarBiped
from ..robot.terrain import Ledge, Terrain
from .controller import Controller
from .distributed import RunOptions
from .results import SimulationOptions
from .robustness import (
    MAX_STUDY_WALKS,
    Trial,
    check_backend,
    check_options,
    check_pair,
    check_steps,
    robot_spec,
    run_walks,
    study_reference,
    walk_spec,
)

__all__ = [
    "LedgeResult",
    "TerrainStudy",
    "TorqueLimitStudy",
    "largest_ledge",
    "terrain_study",
    "torque_limit_study",
]

#: Where a ledge is put, in step lengths of the orbit from the first stance foot: mid-swing
#: of the third step, so that the walk has settled and the swing foot crosses it in the air.
LEDGE_STEPS_AHEAD = 2.5


@dataclass(frozen=True)
class TerrainStudy:
    """One walk per terrain.

    Attributes:
        terrains: the grounds walked.
        trials: one :class:`~biped_pin.Trial` per terrain (status, steps, touchdown rates).
        steps: steps asked of each walk.
    """

    terrains: tuple[Terrain, ...]
    trials: tuple[Trial, ...]
    steps: int

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def survived(self) -> np.ndarray:
        """True per terrain where every step was walked."""
        return np.array([t.survived for t in self.trials])


@dataclass(frozen=True)
class LedgeResult:
    """The largest ledge a controller walks over.

    Attributes:
        direction: ``"down"`` or ``"up"``.
        heights: the grid of ledge heights tried [m] (positive numbers, increasing).
        trials: one walk per height.
        largest: the largest height [m] such that it and every smaller one were walked (0 when
            the smallest already failed).
        first_failure: the smallest height that failed [m] (NaN when none did), and
            ``failure_status`` its status.
        at: where the ledge was [m].
    """

    direction: str
    heights: np.ndarray
    trials: tuple[Trial, ...]
    largest: float
    first_failure: float
    failure_status: str
    at: float

    def __repr__(self) -> str:
        return compact_repr(self)


@dataclass(frozen=True)
class TorqueLimitStudy:
    """Walks under decreasing torque limits.

    Attributes:
        limits: the limits tried [N m] (decreasing).
        trials: one walk per limit.
        smallest: the smallest limit [N m] such that it and every larger one walked every step
            (NaN when the largest already failed).
        steps: steps asked of each walk.
    """

    limits: np.ndarray
    trials: tuple[Trial, ...]
    smallest: float
    steps: int

    def __repr__(self) -> str:
        return compact_repr(self)


def _walks(
    biped: PlanarBiped,
    controllers: Sequence[Controller],
    options: Sequence[SimulationOptions],
    labels: Sequence[object],
    steps: int,
    run: RunOptions,
) -> list[Trial]:
    """One walk per (controller, options), from the orbit, in parallel."""
    if len(labels) > MAX_STUDY_WALKS:
        raise ParameterError(f"a study runs at most {MAX_STUDY_WALKS} walks, got {len(labels)}")
    start, _ = study_reference(biped, controllers[0], None, options[0])
    robot = robot_spec(biped)
    jobs = [
        (walk_spec(robot, biped, c, o), tuple(start), steps, math.nan, label)
        for c, o, label in zip(controllers, options, labels, strict=True)
    ]
    return run_walks(jobs, run)


def _prepare(biped, controller, options, run, workers, progress, scheduler, journal) -> RunOptions:
    """The checks every study here shares; the one :class:`RunOptions` of the call."""
    check_pair(biped, controller)
    runs = RunOptions.resolve(
        run, workers=workers, progress=progress, scheduler=scheduler, journal=journal
    )
    check_options(options)
    check_backend("pinocchio", controller)
    return runs


def terrain_study(
    biped: PlanarBiped,
    controller: Controller,
    terrains: Sequence[Terrain],
    steps: int = 10,
    options: SimulationOptions | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    scheduler: str | None = None,
    journal: str | os.PathLike | None = None,
    run: RunOptions | None = None,
) -> TerrainStudy:
    """Walk ``steps`` steps on each terrain (see the module).

    Args:
        biped: the robot.
        controller: the controller and its gait.
        terrains: the grounds to walk.
        steps: steps of each walk (>= 2).
        options: simulator options (their terrain is replaced by each terrain).
        workers: processes, as in :func:`~biped_pin.kick_study`.
        progress: called as ``progress(done, total)``.
        scheduler: as in :func:`~biped_pin.kick_study`.
        journal: as in :func:`~biped_pin.kick_study`.
        run: ``workers``, ``progress``, ``scheduler`` and ``journal`` as one
            :class:`~biped_pin.RunOptions` (give either it or those arguments).

    Raises:
        ParameterError: for a terrain that is not a :class:`~biped_pin.Terrain`, or the bad
            arguments :func:`~biped_pin.kick_study` refuses.
    """
    runs = _prepare(biped, controller, options, run, workers, progress, scheduler, journal)
    terrains = tuple(terrains) if isinstance(terrains, (list, tuple)) else None
    if not terrains or not all(isinstance(t, Terrain) for t in terrains):
        raise ParameterError("terrains must be a non-empty list of Terrain objects")
    base = options or SimulationOptions()
    opts = [replace(base, terrain=t) for t in terrains]
    n = check_steps(steps, len(opts))
    labels = [t.describe() for t in terrains]
    trials = _walks(biped, [controller] * len(opts), opts, labels, n, runs)
    return TerrainStudy(terrains, tuple(trials), n)


def largest_ledge(
    biped: PlanarBiped,
    controller: Controller,
    direction: str = "down",
    heights: Sequence[float] | None = None,
    steps: int = 10,
    options: SimulationOptions | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    scheduler: str | None = None,
    journal: str | os.PathLike | None = None,
    run: RunOptions | None = None,
) -> LedgeResult:
    """The largest step down (or up) on the grid ``heights`` [m] that the controller walks.

    Other arguments as in :func:`terrain_study`.

    Args:
        direction: ``"down"`` or ``"up"``.
        heights: ledge heights to try [m] (positive, increasing; default 1 mm to 3 cm in mm).
        steps: steps of each walk (the ledge is crossed in step 2).

    Raises:
        ParameterError: for a bad direction or grid, or what :func:`terrain_study` refuses.
    """
    if direction not in ("down", "up"):
        raise ParameterError(f"direction must be 'down' or 'up', got {direction!r}")
    grid = np.arange(1, 31) * 1e-3 if heights is None else np.asarray(heights, dtype=float)
    if grid.ndim != 1 or grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid <= 0):
        raise ParameterError("heights must be a non-empty list of positive heights [m]")
    if np.any(np.diff(grid) <= 0):
        raise ParameterError("heights must increase")
    from ..hzd.zero_dynamics import ZeroDynamics

    orbit = ZeroDynamics(biped, controller.gait).periodic_orbit()
    if not orbit.exists:
        raise ParameterError(f"the gait has no periodic orbit to start from: {orbit.message}")
    at = LEDGE_STEPS_AHEAD * orbit.step_length
    sign = -1.0 if direction == "down" else 1.0
    terrains = [Ledge(at, sign * h) for h in grid]
    runs = RunOptions.resolve(
        run, workers=workers, progress=progress, scheduler=scheduler, journal=journal
    )
    study = terrain_study(biped, controller, terrains, steps, options, run=runs)
    ok = study.survived
    failed = np.flatnonzero(~ok)
    first = int(failed[0]) if failed.size else None
    largest = float(grid[first - 1]) if first else (0.0 if first == 0 else float(grid[-1]))
    return LedgeResult(
        direction=direction,
        heights=grid,
        trials=study.trials,
        largest=largest,
        first_failure=math.nan if first is None else float(grid[first]),
        failure_status="" if first is None else study.trials[first].status,
        at=at,
    )


def _with_limit(controller: Controller, limit: float) -> Controller:
    """The controller with torque limit ``limit`` [N m] (from its recipe)."""
    kind, kwargs = controller.recipe()
    args = dict(kwargs)
    if "u_max" in args:
        args["u_max"] = limit
    elif "settings" in args and hasattr(args["settings"], "u_max"):
        args["settings"] = replace(args["settings"], u_max=limit)
    else:
        raise ParameterError(f"{type(controller).__name__} has no torque limit to vary (u_max)")
    return kind(controller.biped, controller.gait, **args)


def torque_limit_study(
    biped: PlanarBiped,
    controller: Controller,
    limits: Sequence[float],
    steps: int = 20,
    options: SimulationOptions | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    scheduler: str | None = None,
    journal: str | os.PathLike | None = None,
    run: RunOptions | None = None,
) -> TorqueLimitStudy:
    """Walk under each torque limit [N m] (the controller's ``u_max``; see the module).

    Other arguments as in :func:`terrain_study`.

    Args:
        limits: the torque limits to try [N m].

    Raises:
        ParameterError: for limits that are not positive numbers, or a controller without a
            torque limit in its recipe.
    """
    runs = _prepare(biped, controller, options, run, workers, progress, scheduler, journal)
    grid = np.sort(np.asarray(limits, dtype=float))[::-1]
    if grid.ndim != 1 or grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid <= 0):
        raise ParameterError("limits must be a non-empty list of positive torques [N m]")
    controllers = [_with_limit(controller, float(u)) for u in grid]
    opts = [options or SimulationOptions()] * grid.size
    n = check_steps(steps, grid.size)
    labels = [f"u_max = {u:.4g} N m" for u in grid]
    trials = _walks(biped, controllers, opts, labels, n, runs)
    ok = np.array([t.survived for t in trials])
    failed = np.flatnonzero(~ok)
    first = int(failed[0]) if failed.size else grid.size
    smallest = float(grid[first - 1]) if first > 0 else math.nan
    return TorqueLimitStudy(grid, tuple(trials), smallest, n)
