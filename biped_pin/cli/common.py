"""What every subcommand of the command line shares: exit codes, errors, the robot, the gait,
the controller, the walk, the terrain, the run options and the gait problem of the options.

Internal API of :mod:`biped_pin.cli`: each function documents what it does with the
``argparse`` namespace; bad input raises :class:`UsageError` (exit code 2, one line).
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import MAX_STATE_RATE
from ..codec import dumps
from ..exceptions import BipedError, BipedWarning, ParameterError
from ..hzd.gait import BezierGait
from ..hzd.gait_io import design_robot, load_gait, robot_mismatch, shipped_gait
from ..hzd.optimization import GaitProblem
from ..hzd.zero_dynamics import ZeroDynamics
from ..robot.model import PlanarBiped, load_robot
from ..robot.robots import shipped_robot
from ..robot.terrain import Flat, Ledge, Profile, Slope, Terrain
from ..robot.writers import three_link_description
from ..walking.backends import get_backend
from ..walking.clf_qp import ClfQp, ClfQpSettings
from ..walking.controller import Controller, FeedbackLinearization
from ..walking.distributed import DEFAULT_CONNECT_TIMEOUT, RunOptions, probe_scheduler
from ..walking.pd import JointPD
from ..walking.results import SimulationOptions
from ..walking.simulation import WalkResult, simulate
from .base import UsageError, robot_option_error

__all__ = [
    "ACTIVE_MARGIN",
    "FIGURE_SPEEDUP",
    "PROBLEM_OPTIONS",
    "PROGRESS_WIDTH",
    "any_robot",
    "emit",
    "fmt",
    "load_problem",
    "make_controller",
    "parse_kicks",
    "parse_terrain",
    "robot_and_gait",
    "robot_warnings",
    "run_options",
    "three_link_robot",
    "vector",
    "walk_from_orbit",
]

#: walk's figures of an on-orbit walk start this much faster than the orbit [-].
FIGURE_SPEEDUP = 0.1
#: Width of optimize's progress bar [characters].
PROGRESS_WIDTH = 30
#: A constraint whose margin is smaller than this (in its unit) is shown as active.
ACTIVE_MARGIN = 1e-9
#: GaitProblem fields that optimize and library take as options (over --config).
PROBLEM_OPTIONS = (
    "order",
    "objective",
    "solver",
    "max_slope",
    "mu",
    "max_torque",
    "target_speed",
    "max_iterations",
)


def fmt(a: np.ndarray) -> str:
    """An array as text, 5 digits."""
    return np.array2string(np.asarray(a), precision=5, suppress_small=True, max_line_width=100)


def emit(data: dict) -> None:
    """Print ``data`` as strict JSON (the package's codec, :func:`~biped_pin.codec.dumps`)."""
    print(dumps(data, indent=2))


def three_link_robot(args: argparse.Namespace) -> PlanarBiped:
    """``--urdf U --description D`` (a 3-link biped in the report's coordinates q1, q2, q3, as
    the shipped description gives them), else the shipped 3-link biped.

    Raises:
        UsageError: for bad robot options, or a description with other coordinates or phase.
    """
    problem = robot_option_error(args)
    if problem is not None:
        raise UsageError(problem)
    if getattr(args, "urdf", None) is None:
        return shipped_robot("three_link")
    biped = load_robot(args.urdf, args.description)
    reference = three_link_description()
    d = biped.description
    if d.chart != reference.chart or d.phase != reference.phase:
        raise UsageError(
            f"{args.description}: seed studies the report's gait, which is written in the 3-link "
            f"biped's coordinates q1, q2, q3 with phase q1; this description's coordinates are "
            f"{list(biped.coordinate_names)} (give the [chart] and [phase] of "
            "biped_pin/data/three_link_biped.toml)"
        )
    return biped


def any_robot(args: argparse.Namespace) -> PlanarBiped:
    """``--robot NAME``, or ``--urdf U --description D`` (a user's robot), else the shipped
    3-link biped.

    Raises:
        UsageError: for robot options that do not go together (see :func:`robot_option_error`).
    """
    problem = robot_option_error(args)
    if problem is not None:
        raise UsageError(problem)
    motors = True if getattr(args, "motors", False) else None
    if args.urdf is not None:
        return load_robot(args.urdf, args.description, motors=motors)
    return shipped_robot(args.robot or "three_link", motors=motors)


def robot_and_gait(args: argparse.Namespace) -> tuple[PlanarBiped, BezierGait]:
    """The robot and the gait to walk: the gait file's recorded robot unless one is named, and
    the named robot's shipped gait unless a gait file is given; never silently another robot."""
    named = any(getattr(args, k, None) is not None for k in ("robot", "urdf", "description"))
    if getattr(args, "gait", None) is None:
        biped = any_robot(args)
        user_robot = getattr(args, "urdf", None) is not None
        name = getattr(args, "robot", None) or (None if user_robot else "three_link")
        if name is None:
            raise UsageError(
                "no gait is shipped for this robot: give --gait (design one with "
                "biped-pin optimize --urdf ... --description ...)"
            )
        return biped, shipped_gait(name)
    gait = load_gait(args.gait)
    recorded = design_robot(gait)
    if not named:
        if recorded is None:
            model = gait.metadata.get("model", {})
            digest = str(model.get("urdf_sha256", "?"))[:12]
            raise UsageError(
                f"the gait was designed for a robot of your own (named '{model.get('name', '?')}', "
                f"URDF sha256 {digest}..., not a shipped robot's URDF): give its --urdf and "
                "--description"
            )
        mismatch = robot_mismatch(gait, recorded)  # what the file records, recomputed
        if mismatch is not None:
            raise UsageError(mismatch)
        return recorded, gait
    biped = any_robot(args)
    mismatch = robot_mismatch(gait, biped)
    if mismatch is not None:
        raise UsageError(mismatch)
    return biped, gait


def make_controller(args: argparse.Namespace, biped: PlanarBiped, gait: BezierGait) -> Controller:
    """The ``--controller`` (fl, clf-qp or pd) with its gains, on ``biped`` and ``gait``.

    Raises:
        UsageError: for a controller the ``--backend`` cannot run.
    """
    kind = getattr(args, "controller", "fl")
    if kind == "pd":
        controller = JointPD(biped, gait, args.pd_kp, args.pd_kd, args.u_max)
    elif kind == "clf-qp":
        settings = ClfQpSettings(kp=args.kp, kd=args.kd, epsilon=args.epsilon, u_max=args.u_max)
        controller = ClfQp(biped, gait, settings)
    else:
        controller = FeedbackLinearization(biped, gait, args.kp, args.kd, args.epsilon, args.u_max)
    backend = getattr(args, "backend", None)
    if backend is not None:  # the backend's own rule, before any work
        try:
            get_backend(backend).check(biped, controller, SimulationOptions())
        except ParameterError as exc:
            raise UsageError(f"--controller {kind} with --backend {backend}: {exc}") from exc
    return controller


def vector(text: str, n: int, name: str) -> np.ndarray:
    """``n`` comma-separated finite numbers of the option ``name``.

    Raises:
        UsageError: for anything else.
    """
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError as exc:
        raise UsageError(f"{name} must be {n} comma-separated numbers, got {text!r}") from exc
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise UsageError(f"{name} must be {n} comma-separated finite numbers, got {text!r}")
    return np.array(values)


def parse_kicks(specs: list[str] | None, steps: int, n: int = 3) -> dict[int, np.ndarray]:
    """``--kick STEP:DQ1,...`` options as state offsets [rad, rad/s] by step index.

    Raises:
        UsageError: for a malformed kick, a step without a next one, or a step kicked twice.
    """
    kicks: dict[int, np.ndarray] = {}
    for spec in specs or []:
        step, sep, rest = spec.partition(":")
        if not sep or not step.strip().isdecimal() or not step.strip().isascii():
            raise UsageError(
                f"--kick must look like STEP:dq1,...,dq{n} ({n} velocities), got {spec!r}"
            )
        k = int(step)
        if k >= steps - 1:
            raise UsageError(
                f"--kick {spec!r}: step {k} has no next step to kick (the walk has {steps} steps, "
                f"kicks apply after steps 0 to {steps - 2})"
            )
        if k in kicks:
            raise UsageError(f"--kick: step {k} is kicked twice")
        dq = vector(rest, n, "--kick velocities")
        if np.abs(dq).max() > MAX_STATE_RATE:  # before the walk, not after its first step
            raise UsageError(
                f"--kick {spec!r}: a kick of {np.abs(dq).max():.3g} rad/s; a state's rates "
                f"stay within +-{MAX_STATE_RATE:g} rad/s"
            )
        kicks[k] = np.r_[np.zeros(n), dq]
    return kicks


def walk_from_orbit(
    args: argparse.Namespace,
    biped: PlanarBiped,
    gait: BezierGait,
    controller: Controller,
    kicks: dict[int, np.ndarray],
    record: str = "full",
) -> tuple[WalkResult, np.ndarray]:
    """The walk of ``walk`` and ``view``: from the gait's orbit (plus ``--perturb``), with the
    kicks, on the ``--terrain``; the walk and its start state.

    Raises:
        UsageError: for too many steps to record, a gait without an orbit, a bad perturbation.
    """
    from ..walking.simulation import MAX_FULL_RECORD_STEPS

    if record == "full" and args.steps > MAX_FULL_RECORD_STEPS:
        raise UsageError(
            f"--steps {args.steps}: figures and the replay keep every sample, so at most "
            f"{MAX_FULL_RECORD_STEPS} steps; with --no-figures --no-html a walk may be longer"
        )
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    if not orbit.exists:
        raise UsageError(f"the gait has no periodic orbit to start on: {orbit.message}")
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    if args.perturb:
        x0 = x0 + vector(args.perturb, 2 * biped.nq, "--perturb")

    def perturbation(k: int, x: np.ndarray) -> np.ndarray:
        return x + kicks[k] if k in kicks else x

    walk = simulate(
        biped,
        controller,
        x0,
        steps=args.steps,
        guard=args.guard,
        perturbation=perturbation if kicks else None,
        record=record,
        backend=args.backend,
        terrain=parse_terrain(getattr(args, "terrain", "flat")),
    )
    return walk, x0


def parse_terrain(text: str) -> Terrain:
    """``flat``, ``slope:DEG``, ``ledge:AT:HEIGHT`` [m] or ``profile:E1,E2,...:H0,H1,...`` [m]."""
    kind, _, rest = text.partition(":")
    fields = rest.split(":") if rest else []
    try:
        if kind == "flat" and not fields:
            return Flat()
        if kind == "slope" and len(fields) == 1:
            return Slope(math.radians(float(fields[0])))
        if kind == "ledge" and len(fields) == 2:
            return Ledge(float(fields[0]), float(fields[1]))
        if kind == "profile" and len(fields) == 2:
            edges = tuple(float(v) for v in fields[0].split(","))
            return Profile(edges, tuple(float(v) for v in fields[1].split(",")))
    except ValueError as exc:  # float() of a non-number (ParameterError is one too: re-raise)
        if isinstance(exc, BipedError):
            raise UsageError(f"--terrain {text}: {exc}") from exc
        raise UsageError(f"--terrain {text}: not a number ({exc})") from exc
    except BipedError as exc:
        raise UsageError(f"--terrain {text}: {exc}") from exc
    raise UsageError(
        f"--terrain {text!r}: use flat, slope:DEG, ledge:AT:HEIGHT or profile:EDGES:HEIGHTS"
    )


def run_options(args: argparse.Namespace, progress=None) -> RunOptions:
    """``--workers``, ``--scheduler`` and ``--journal`` as the one validated
    :class:`~biped_pin.RunOptions`, checked before any work.

    Raises:
        UsageError: naming the bad option.
    """
    try:
        run = RunOptions(
            workers=args.workers, scheduler=args.scheduler, journal=args.journal, progress=progress
        )
        if run.scheduler not in (None, "local"):  # a scheduler that answers, before any work
            probe_scheduler(run.scheduler, DEFAULT_CONNECT_TIMEOUT)
    except ParameterError as exc:
        raise UsageError(f"{exc} (--workers, --scheduler, --journal)") from exc
    return run


def load_problem(args: argparse.Namespace) -> GaitProblem:
    """``--config problem.toml`` (GaitProblem fields, optionally under ``[problem]``) with the
    command line's options on top, built by :meth:`~biped_pin.GaitProblem.from_mapping`.

    Raises:
        UsageError: for a missing config file.
        ParameterError: for a bad field (from the file or an option).
    """
    fields: dict[str, Any] = {}
    if args.config:
        if not Path(args.config).is_file():
            raise UsageError(f"config file not found: {args.config}")
        table = GaitProblem.toml_table(args.config)
        if not isinstance(table, dict):
            raise UsageError(f"{args.config}: [problem] must be a table of GaitProblem fields")
        fields.update(table)
    for key in PROBLEM_OPTIONS:
        value = getattr(args, key, None)
        if value is not None:
            fields[key] = value
    return GaitProblem.from_mapping(fields, args.config or "the command line")


def robot_warnings(biped: PlanarBiped, problem: GaitProblem) -> None:
    """The design's warnings about the robot (leg joints without limits), one line each."""
    from ..hzd.problem import GaitDesign

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", BipedWarning)
        GaitDesign(biped, problem)
    for w in caught:
        if issubclass(w.category, BipedWarning):
            print(f"warning: {w.message}", file=sys.stderr)
    warnings.filterwarnings("ignore", category=BipedWarning)  # said once, on one line each
