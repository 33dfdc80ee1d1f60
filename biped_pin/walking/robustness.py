"""Robustness of a closed-loop gait: kicks, model mismatch and the basin of attraction.

Every study runs many independent walks, in parallel on all cores (``concurrent.futures``
processes) or on a Dask cluster (``scheduler="local"`` or ``"tcp://HOST:PORT"``, see
:mod:`biped_pin.walking.distributed`); a ``progress(done, total)`` callback reports as walks
finish, and a ``journal`` file keeps the finished walks of an interrupted study for a rerun.
Results are plain arrays a plot can use. Each walk is rebuilt in its worker from a picklable
description (URDF text, gait coefficients, gains, options), so the studies work with any robot
the package loads.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .._repr import compact_repr
from .._validation import as_vector
from ..exceptions import ModelError, ParameterError
from ..hzd.gait import BezierGait
from ..robot.model import PlanarBiped
from ..robot.parameters import BipedParameters
from ..robot.robots import robot_files, robot_from_urdf_text
from .backends import DEFAULT_BACKEND, backend_names, get_backend
from .batch import simulate_batch
from .controller import Controller
from .distributed import RunOptions, distribute
from .simulation import MAX_STEPS, SimulationOptions, simulate

__all__ = [
    "STATE_NAMES",
    "BasinResult",
    "MismatchStudy",
    "PerturbationStudy",
    "Trial",
    "basin_of_attraction",
    "kick_study",
    "mismatch_study",
    "state_names",
]

#: Names of the 3-link biped's state components (see :func:`state_names` for any robot).
STATE_NAMES = ("q1", "q2", "q3", "dq1", "dq2", "dq3")


def state_names(biped: PlanarBiped) -> tuple[str, ...]:
    """Names of a robot's state components: its coordinates, then ``d`` + each coordinate."""
    names = tuple(biped.coordinate_names)
    return names + tuple(f"d{n}" for n in names)


#: A walk has converged when successive touchdown rates differ by less than this [rad/s].
CONVERGENCE_TOLERANCE = 1e-4


@dataclass(frozen=True)
class Trial:
    """One perturbed walk.

    Attributes:
        perturbation: what was changed (a state offset, or a parameter set's label).
        status: the walk's final status (a :class:`~biped_pin.WalkStatus` value string).
        steps_completed: steps taken before the walk ended (the requested number if it did not).
        dtheta_minus: touchdown rate of each finished step [rad/s].
        converged: the walk survived and its touchdown-rate error is below 1e-4 rad/s or shrinks
            from step to step (estimated ratio < 1 and last error below the first).
        rate: estimated convergence ratio of the touchdown-rate error per step [-] (NaN when it
            cannot be estimated).
        final_error: ``|dtheta-_last - reference|`` [rad/s] (reference: the nominal fixed point, or
            for a mismatch the walk's own last step-to-step change).
    """

    perturbation: object
    status: str
    steps_completed: int
    dtheta_minus: np.ndarray
    converged: bool
    rate: float
    final_error: float

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def survived(self) -> bool:
        """True when the walk took every requested step."""
        return self.status == "completed"

    def to_dict(self) -> dict:
        """The trial as a JSON-like dict (tuples, arrays and non-finite floats are kept; the
        journal of :func:`~biped_pin.walking.distributed.distribute` tags them)."""
        perturbation = self.perturbation
        if isinstance(perturbation, np.ndarray):
            perturbation = tuple(perturbation.tolist())
        elif isinstance(perturbation, tuple):
            perturbation = tuple(
                float(v) if isinstance(v, np.floating) else v for v in perturbation
            )
        return {
            "perturbation": perturbation,
            "status": self.status,
            "steps_completed": int(self.steps_completed),
            "dtheta_minus": [float(v) for v in np.asarray(self.dtheta_minus, dtype=float)],
            "converged": bool(self.converged),
            "rate": float(self.rate),
            "final_error": float(self.final_error),
        }

    @classmethod
    def from_dict(cls, data: dict) -> Trial:
        """The trial of :meth:`to_dict`.

        Raises:
            ParameterError: when a field is missing or of the wrong type.
        """
        try:
            return cls(
                perturbation=data["perturbation"],
                status=str(data["status"]),
                steps_completed=int(data["steps_completed"]),
                dtheta_minus=np.asarray(data["dtheta_minus"], dtype=float).reshape(-1),
                converged=bool(data["converged"]),
                rate=float(data["rate"]),
                final_error=float(data["final_error"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ParameterError(f"not a trial record: {exc}") from exc


@dataclass(frozen=True)
class PerturbationStudy:
    """Walks from perturbed post-impact states (kicks).

    Attributes:
        kicks: the state offsets applied to the first post-impact state, shape (k, 2 n).
        trials: one :class:`Trial` per kick.
        reference_dtheta_minus: the unperturbed fixed point's touchdown rate [rad/s].
        steps: steps requested per walk.
    """

    kicks: np.ndarray
    trials: list[Trial]
    reference_dtheta_minus: float
    steps: int

    def __repr__(self) -> str:
        return compact_repr(self, "kicks", "trials", "survival_rate", "steps")

    @property
    def steps_to_failure(self) -> np.ndarray:
        """Steps completed per kick (== steps when the walk survived)."""
        return np.array([t.steps_completed for t in self.trials])

    @property
    def survival_rate(self) -> float:
        """Fraction of walks that took every step [-]."""
        return float(np.mean([t.survived for t in self.trials]))


@dataclass(frozen=True)
class MismatchStudy:
    """Walks of robots whose parameters differ from the design model.

    Attributes:
        labels: a name per variant.
        parameters: the simulated robots' parameters.
        trials: one :class:`Trial` per variant.
        steps: steps requested per walk.
    """

    labels: list[str]
    parameters: list[BipedParameters]
    trials: list[Trial]
    steps: int

    def __repr__(self) -> str:
        return compact_repr(self, "labels", "trials", "steps")


@dataclass(frozen=True)
class BasinResult:
    """A basin-of-attraction estimate on a 2-D grid of initial perturbations.

    Attributes:
        axes: names of the two perturbed state components.
        values: the two grids of offsets (rad or rad/s).
        survived: (len(values[1]), len(values[0])) booleans: the walk took every step.
        converged: likewise: and its touchdown rate converges back to the reference.
        steps_completed: steps before failure, same shape.
        final_error: last touchdown-rate error [rad/s], same shape.
        reference_dtheta_minus: the unperturbed fixed point's touchdown rate [rad/s].
    """

    axes: tuple[str, str]
    values: tuple[np.ndarray, np.ndarray]
    survived: np.ndarray
    converged: np.ndarray
    steps_completed: np.ndarray
    final_error: np.ndarray
    reference_dtheta_minus: float

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def fraction_converged(self) -> float:
        """Fraction of the grid that converges back to the gait [-]."""
        return float(self.converged.mean())


# ------------------------------------------------------------------------------ the workers
@dataclass(frozen=True)
class RobotSpec:
    """A robot a worker process can rebuild (picklable, hashable): internal API of the studies.

    Attributes:
        urdf: the robot's URDF text.
        description: its :class:`~biped_pin.RobotDescription`.
        gravity: gravitational acceleration [m/s^2].
    """

    urdf: str
    description: object
    gravity: float


@dataclass(frozen=True)
class _WalkSpec:
    """A walk: the simulated robot, the controller's design model, gait, gains and options."""

    robot: RobotSpec
    design: RobotSpec
    alpha: tuple
    outputs: object
    theta_plus: float
    theta_minus: float
    recipe: tuple  # (controller class, keyword arguments): see Controller.recipe
    options: SimulationOptions
    backend: str = DEFAULT_BACKEND


def robot_spec(biped: PlanarBiped) -> RobotSpec:
    """The picklable :class:`RobotSpec` of ``biped`` (internal API of the studies).

    Args:
        biped: the robot.

    Returns:
        What :func:`build_robot` rebuilds ``biped`` from.
    """
    return RobotSpec(biped.urdf_xml, biped.description, biped.gravity)


def walk_spec(
    robot: RobotSpec,
    design: PlanarBiped,
    controller: Controller,
    options: SimulationOptions,
    backend: str = DEFAULT_BACKEND,
) -> _WalkSpec:
    """The picklable description of one study walk (internal API of the studies).

    Args:
        robot: the simulated robot.
        design: the controller's design model.
        controller: the controller (rebuilt in the worker from its recipe) and its gait.
        options: the simulator's options.
        backend: the simulator (``"pinocchio"`` or ``"numba"``).

    Returns:
        A job's first entry for :func:`run_walks`.
    """
    g = controller.gait
    return _WalkSpec(
        robot=robot,
        design=robot_spec(design),
        alpha=tuple(map(tuple, g.alpha.tolist())),
        outputs=g.outputs,
        theta_plus=g.theta_plus,
        theta_minus=g.theta_minus,
        recipe=controller.recipe(),
        options=options,
        backend=backend,
    )


@functools.lru_cache(maxsize=16)
def build_robot(spec: RobotSpec) -> PlanarBiped:
    """The robot of a :class:`RobotSpec` (cached per process; internal API of the studies).

    Args:
        spec: what :func:`robot_spec` gave.

    Returns:
        The rebuilt robot, built the one way (:func:`~biped_pin.robot.robots.robot_from_urdf_text`:
        the 3-link biped's description gives back its ``params``).
    """
    return robot_from_urdf_text(spec.urdf, spec.description, spec.gravity, source="<study worker>")


@functools.lru_cache(maxsize=16)
def _build(spec: _WalkSpec) -> tuple[PlanarBiped, Controller]:
    """The simulated robot, and the controller built on the design model."""
    gait = BezierGait(np.array(spec.alpha), spec.theta_plus, spec.theta_minus, outputs=spec.outputs)
    kind, kwargs = spec.recipe
    controller = kind(build_robot(spec.design), gait, **dict(kwargs))
    return build_robot(spec.robot), controller


def _walk(spec: _WalkSpec, x0: tuple, steps: int, reference: float, label: object) -> Trial:
    biped, controller = _build(spec)
    walk = simulate(
        biped, controller, np.array(x0), steps=steps, options=spec.options, backend=spec.backend
    )
    rates = np.array([s.dtheta_minus for s in walk.finished_steps])
    return _trial(rates, walk.completed, walk.status.value, reference, label)


def _trial(rates: np.ndarray, completed: bool, status: str, reference: float, label) -> Trial:
    """A :class:`Trial` from a walk's touchdown rates and how it ended."""
    # A mismatched robot settles on its own cycle: measure its step-to-step changes instead.
    errors = np.abs(rates - reference) if math.isfinite(reference) else np.abs(np.diff(rates))
    ratios = errors[1:] / errors[:-1] if errors.size > 1 else np.zeros(0)
    usable = ratios[errors[:-1] > 1e-9] if ratios.size else ratios
    rate = float(np.median(usable[-5:])) if usable.size else math.nan
    final = float(errors[-1]) if errors.size else math.inf
    # Converging: the error is already below the tolerance, or it shrinks step by step.
    shrinking = math.isfinite(rate) and rate < 1.0 and errors.size > 1 and errors[-1] < errors[0]
    converged = bool(completed and (final < CONVERGENCE_TOLERANCE or shrinking))
    return Trial(
        perturbation=label,
        status=status,
        steps_completed=len(rates),
        dtheta_minus=rates,
        converged=converged,
        rate=rate,
        final_error=final,
    )


#: Walks per compiled batch call of a local study (progress is reported between them).
BATCH_CHUNK = 256


def _batched(biped, controller, starts, steps, opts, reference, labels, threads, progress):
    """A local study on the compiled backend: batches of walks in parallel threads."""
    trials: list[Trial] = []
    total = len(starts)
    for lo in range(0, total, BATCH_CHUNK):
        batch = simulate_batch(
            biped, controller, starts[lo : lo + BATCH_CHUNK], steps, opts, threads=threads
        )
        for i in range(len(batch)):
            k = int(batch.steps_completed[i])
            status = batch.statuses[i]
            rates = batch.dtheta_minus[i, :k].copy()
            trials.append(
                _trial(rates, status.value == "completed", status.value, reference, labels[lo + i])
            )
        if progress is not None:
            progress(len(trials), total)
    return trials


def run_walks(jobs: list[tuple], run: RunOptions) -> list[Trial]:
    """Walk every job, in parallel, trials in job order (internal API of the studies).

    Args:
        jobs: ``(walk spec, start state, steps, reference touchdown rate, label)`` tuples, the
            spec from :func:`walk_spec`.
        run: where they run, and their progress and journal
            (:func:`~biped_pin.walking.distributed.distribute`).

    Returns:
        One :class:`Trial` per job.
    """
    return distribute(_walk, jobs, run=run, encode=Trial.to_dict, decode=Trial.from_dict)


def study_reference(
    biped: PlanarBiped,
    controller: Controller,
    x0: object | None,
    options: SimulationOptions,
) -> tuple[np.ndarray, float]:
    """A study's start and reference touchdown rate (internal API of the studies).

    Args:
        biped: the robot.
        controller: the controller and its gait.
        x0: the post-impact start; ``None`` for the gait's periodic orbit.
        options: the simulator's options (a walk of 30 steps from ``x0`` when given).

    Returns:
        The post-impact start state [rad, rad/s] and its touchdown rate [rad/s]: the orbit's,
        else the last step's of the walk from ``x0`` (NaN when it fell).

    Raises:
        ParameterError: for a gait without a periodic orbit (``x0`` None) or a bad ``x0``.
    """
    from ..hzd.zero_dynamics import ZeroDynamics

    gait = controller.gait
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    if x0 is None:
        if not orbit.exists:
            raise ParameterError(f"the gait has no periodic orbit to start from: {orbit.message}")
        start = gait.state(gait.theta_plus, orbit.dtheta_plus)
        reference = orbit.dtheta_minus
    else:
        start = as_vector(x0, 2 * biped.nq, "x0")
        walk = simulate(biped, controller, start, steps=30, options=options)
        reference = walk.steps[-1].dtheta_minus if walk.completed else math.nan
    return start, reference


#: Most walks one study may ask for (each is a whole walk; a bigger study is a batch of these).
MAX_STUDY_WALKS = 100_000
#: Most walk-steps (walks x steps) one study may ask for: its results grow with the product
#: (each bound alone allowed 1e10 steps of work before the first walk).
MAX_STUDY_WALK_STEPS = 5_000_000


def check_options(options: object) -> None:
    """A clear error for simulator options of the wrong type (internal API of the studies).

    Args:
        options: ``None`` or a :class:`~biped_pin.SimulationOptions`.

    Raises:
        ParameterError: for anything else.
    """
    if options is not None and not isinstance(options, SimulationOptions):
        raise ParameterError(
            f"options must be None or a SimulationOptions, got {type(options).__name__}"
        )


def check_pair(biped: object, controller: object) -> None:
    """Clear errors for a robot or controller of the wrong type (internal API of the studies).

    Args:
        biped: should be a :class:`~biped_pin.PlanarBiped`.
        controller: should be a :class:`~biped_pin.Controller` the workers can rebuild.

    Raises:
        ParameterError: naming the argument that is wrong.
    """
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    if not isinstance(controller, Controller):
        raise ParameterError(f"controller must be a Controller, got {type(controller).__name__}")
    controller.recipe()  # a controller the workers can rebuild, or a clear error now


def check_backend(backend: object, controller: object = None) -> None:
    """A clear error for an unknown simulator, or one the controller cannot run on (internal
    API of the studies).

    Args:
        backend: a name in :func:`~biped_pin.walking.backends.backend_names` (a name: the
            workers resolve it again).
        controller: the controller, checked by the backend's own ``check``.

    Raises:
        ParameterError: naming the backend.
    """
    if not isinstance(backend, str):
        raise ParameterError(
            f"a study's backend must be a name in {backend_names()}, got {type(backend).__name__}"
        )
    chosen = get_backend(backend)
    if controller is not None:
        chosen.check(controller.biped, controller, SimulationOptions())


def check_steps(steps: object, walks: int = 1) -> int:
    """``steps`` per walk validated, and the study's work (internal API of the studies).

    Args:
        steps: an integer from 2 to :data:`~biped_pin.walking.simulation.MAX_STEPS`.
        walks: how many walks of that many steps the study asks for.

    Returns:
        ``steps``.

    Raises:
        ParameterError: for anything else, or more than :data:`MAX_STUDY_WALK_STEPS` in all.
    """
    if not isinstance(steps, int) or isinstance(steps, bool) or not 2 <= steps <= MAX_STEPS:
        raise ParameterError(f"steps must be an integer from 2 to {MAX_STEPS}, got {steps!r}")
    if walks * steps > MAX_STUDY_WALK_STEPS:
        raise ParameterError(
            f"{walks} walks x {steps} steps = {walks * steps} walk-steps: a study asks for at most "
            f"{MAX_STUDY_WALK_STEPS}; split it or take fewer steps"
        )
    return steps


# ------------------------------------------------------------------------------- the studies
def kick_study(
    biped: PlanarBiped,
    controller: Controller,
    kicks: object,
    steps: int = 20,
    x0: object | None = None,
    options: SimulationOptions | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    scheduler: str | None = None,
    journal: str | os.PathLike | None = None,
    backend: str = DEFAULT_BACKEND,
    run: RunOptions | None = None,
) -> PerturbationStudy:
    """Steps-to-failure and convergence after state perturbations / velocity kicks at impact.

    Args:
        biped: the robot.
        controller: the controller and its gait.
        kicks: offsets added to the post-impact start state, shape (k, 2 n) [rad, rad/s]
            (a velocity kick has zeros in the first three columns).
        steps: steps per walk (>= 2).
        x0: unperturbed post-impact start; ``None`` for the gait's periodic orbit.
        options: simulator options.
        workers: processes (``None``: all cores; for ``scheduler="local"`` the cluster's workers).
        progress: called as ``progress(done, total)``.
        scheduler: ``None`` (local processes), ``"local"`` (an embedded Dask cluster) or
            ``"tcp://HOST:PORT"`` (a running Dask scheduler).
        journal: a JSON-lines file that keeps every finished walk; a rerun with the same file
            walks only the others (an interrupted study resumes).
        backend: the simulator (:func:`~biped_pin.simulate`); ``"numba"`` without a scheduler
            or journal walks the kicks as compiled batches in ``workers`` threads.
        run: ``workers``, ``progress``, ``scheduler`` and ``journal`` as one
            :class:`~biped_pin.RunOptions` (give either it or those arguments).

    Raises:
        ParameterError: for bad kicks, steps, options, backend or run options.
    """
    check_pair(biped, controller)
    runs = RunOptions.resolve(
        run, workers=workers, progress=progress, scheduler=scheduler, journal=journal
    )
    check_options(options)
    check_backend(backend, controller)
    try:
        k = np.atleast_2d(np.asarray(kicks, dtype=float))
    except (TypeError, ValueError) as exc:
        raise ParameterError(
            f"kicks must be a finite (n, {2 * biped.nq}) array of numbers, got {kicks!r}"
        ) from exc
    if k.ndim != 2 or k.shape[1] != 2 * biped.nq or not np.isfinite(k).all():
        raise ParameterError(
            f"kicks must be a finite (n, {2 * biped.nq}) array, got shape {k.shape}"
        )
    if len(k) > MAX_STUDY_WALKS:
        raise ParameterError(
            f"{len(k)} kicks: a study runs at most {MAX_STUDY_WALKS} walks; split it into batches"
        )
    opts = options or SimulationOptions()
    n = check_steps(steps, len(k))
    start, reference = study_reference(biped, controller, x0, opts)
    if get_backend(backend).parallel and runs.scheduler is None and runs.journal is None:
        labels = [tuple(kick) for kick in k]
        trials = _batched(
            biped, controller, start + k, n, opts, reference, labels, runs.workers, runs.progress
        )
        return PerturbationStudy(k, trials, reference, n)
    spec = walk_spec(robot_spec(biped), biped, controller, opts, backend)
    jobs = [(spec, tuple(start + kick), n, reference, tuple(kick)) for kick in k]
    return PerturbationStudy(k, run_walks(jobs, runs), reference, n)


def mismatch_study(
    design: PlanarBiped,
    controller: Controller,
    variants: dict[str, object] | Sequence[object],
    steps: int = 20,
    options: SimulationOptions | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    scheduler: str | None = None,
    journal: str | os.PathLike | None = None,
    backend: str = DEFAULT_BACKEND,
    run: RunOptions | None = None,
) -> MismatchStudy:
    """Walk robots whose masses or lengths differ from the design model ``design``.

    The controller (model-based feedback linearization) and the gait stay those of the design
    model; each variant robot starts from the design orbit's post-impact state. ``workers``,
    ``progress``, ``scheduler``, ``journal`` and ``backend`` as in :func:`kick_study` (each
    variant is a robot of its own: one walk per variant, in parallel processes); ``run`` as
    there too.

    Raises:
        ParameterError: for bad variants, steps, options, backend or run options.
    """
    check_pair(design, controller)
    runs = RunOptions.resolve(
        run, workers=workers, progress=progress, scheduler=scheduler, journal=journal
    )
    check_options(options)
    check_backend(backend, controller)
    if isinstance(variants, dict):
        labels, params = list(variants), list(variants.values())
    elif isinstance(variants, (list, tuple)):
        params = list(variants)
        labels = [f"variant {i}" for i in range(len(params))]
    else:
        raise ParameterError(
            f"variants must be a dict or a list of robot parameters, got {type(variants).__name__}"
        )
    if len(params) > MAX_STUDY_WALKS:
        raise ParameterError(f"a study runs at most {MAX_STUDY_WALKS} walks, got {len(params)}")
    n = check_steps(steps, len(params))
    robots = []
    for p in params:
        try:
            robots.append(RobotSpec(*robot_files(p)))
        except ModelError as exc:
            raise ParameterError(f"variants: {exc}") from exc
    opts = options or SimulationOptions()
    start, _ = study_reference(design, controller, None, opts)
    jobs = []
    for label, robot in zip(labels, robots, strict=True):
        spec = walk_spec(robot, design, controller, opts, backend)
        jobs.append((spec, tuple(start), n, math.nan, label))
    return MismatchStudy(labels, params, run_walks(jobs, runs), n)


def basin_of_attraction(
    biped: PlanarBiped,
    controller: Controller,
    axes: tuple[str, str] | None = None,
    ranges: tuple[tuple[float, float], tuple[float, float]] = ((-0.4, 0.4), (-0.3, 0.3)),
    points: tuple[int, int] = (11, 11),
    steps: int = 15,
    x0: object | None = None,
    options: SimulationOptions | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    scheduler: str | None = None,
    journal: str | os.PathLike | None = None,
    backend: str = DEFAULT_BACKEND,
    run: RunOptions | None = None,
) -> BasinResult:
    """Estimate the basin of attraction on a 2-D grid of offsets of the post-impact start.

    Other arguments as in :func:`kick_study`.

    Args:
        axes: the two perturbed state components (names from :func:`state_names`); ``None``:
            the rate of the first coordinate and the last coordinate (3-link: dq1 and q3).
        ranges: offset range of each [rad or rad/s].
        points: grid points per axis.
        steps: steps per walk (>= 2).

    Raises:
        ParameterError: for bad axes, ranges, points, or what :func:`kick_study` refuses.
    """
    names = state_names(biped)
    if axes is None:
        axes = (names[biped.nq], names[biped.nq - 1])
    if not isinstance(axes, (tuple, list)) or len(axes) != 2:
        raise ParameterError(f"axes must be two state names from {names}, got {axes!r}")
    for a in axes:
        if a not in names:
            raise ParameterError(f"axes must be names from {names}, got {a!r}")
    if axes[0] == axes[1]:
        raise ParameterError("the two axes must differ")
    runs = RunOptions.resolve(
        run, workers=workers, progress=progress, scheduler=scheduler, journal=journal
    )
    check_options(options)
    if (
        not isinstance(points, (tuple, list))
        or len(points) != 2
        or any(not isinstance(p, int) or isinstance(p, bool) or p < 1 for p in points)
    ):
        raise ParameterError(f"points must be two positive integers, got {points!r}")
    if points[0] * points[1] > MAX_STUDY_WALKS:
        raise ParameterError(
            f"points {tuple(points)} make {points[0] * points[1]} walks; a study runs at most "
            f"{MAX_STUDY_WALKS}"
        )
    try:
        bounds = np.asarray(ranges, dtype=float)
    except (TypeError, ValueError):
        bounds = np.full(1, np.nan)
    if (
        bounds.shape != (2, 2)
        or not np.isfinite(bounds).all()
        or (bounds[:, 0] > bounds[:, 1]).any()
    ):
        raise ParameterError(
            "ranges must be two (low, high) pairs of finite numbers with low <= high, got "
            f"{ranges!r}"
        )
    grids = tuple(np.linspace(lo, hi, n) for (lo, hi), n in zip(bounds, points, strict=True))
    i0, i1 = names.index(axes[0]), names.index(axes[1])
    kicks = []
    for b in grids[1]:
        for a in grids[0]:
            kick = np.zeros(2 * biped.nq)
            kick[i0], kick[i1] = a, b
            kicks.append(kick)
    study = kick_study(
        biped,
        controller,
        np.array(kicks),
        steps,
        x0,
        options,
        backend=backend,
        run=runs,
    )
    shape = (points[1], points[0])
    trials = study.trials
    return BasinResult(
        axes=tuple(axes),
        values=grids,  # type: ignore[arg-type]
        survived=np.array([t.survived for t in trials]).reshape(shape),
        converged=np.array([t.converged for t in trials]).reshape(shape),
        steps_completed=np.array([t.steps_completed for t in trials]).reshape(shape),
        final_error=np.array([t.final_error for t in trials]).reshape(shape),
        reference_dtheta_minus=study.reference_dtheta_minus,
    )
