"""The ``biped-pin`` command line.

Subcommands: ``walk`` (the main job: simulate, write figures and an HTML replay), ``optimize``,
``library``, ``analyze``, ``view``, ``seed``, ``crosscheck`` (MuJoCo against the rigid
prediction) and ``info``. Every subcommand has ``--help`` and
``--json``.

Exit codes: 0 success; 1 the job ran but did not succeed (a walk that fell, an infeasible
optimization, an unstable gait, a library speed that failed); 2 bad input (missing or malformed
file, bad option), with a one-line reason on stderr; 130 interrupted (Ctrl+C), with one line.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import math
import os
import signal
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._version import __version__
from .exceptions import BipedError, BipedWarning
from .hzd.gait import BezierGait
from .hzd.gait_io import design_robot, load_gait, robot_mismatch, save_gait, shipped_gait
from .hzd.optimization import OBJECTIVES, GaitProblem, IterationReport
from .hzd.solvers import SOLVERS
from .hzd.zero_dynamics import ZeroDynamics
from .mujoco.model import (
    DEFAULT_DAMPRATIO,
    DEFAULT_IMPEDANCE,
    DEFAULT_TIMESTEP,
    MUJOCO_IMPEDANCE,
)
from .mujoco.sweep import DEFAULT_TIME_CONSTANTS
from .robot.model import PlanarBiped, load_robot
from .robot.robots import ROBOTS, ThreeLinkBiped, shipped_robot
from .robot.terrain import Flat, Ledge, Profile, Slope, Terrain
from .walking.backends import BACKENDS
from .walking.clf_qp import ClfQp, ClfQpSettings
from .walking.controller import (
    DEFAULT_EPSILON,
    DEFAULT_KD,
    DEFAULT_KP,
    Controller,
    FeedbackLinearization,
)
from .walking.design import optimize_gait
from .walking.pd import DEFAULT_PD_KD, DEFAULT_PD_KP, JointPD
from .walking.simulation import SimulationOptions, WalkResult, simulate

__all__ = ["build_parser", "main"]

#: The CLI's --controller choices.
CONTROLLERS = ("fl", "clf-qp", "pd")

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl+C

#: ``biped-pin info``'s sample state: the robot's standing posture (every robot has one, see
#: PlanarBiped.standing_configuration) with the swing leg forward by INFO_STRIDE [rad], and a
#: pre-impact state with both feet on the ground, the stance hip turning at INFO_HIP_RATES[0]
#: and the swing hip at INFO_HIP_RATES[1] [rad/s] about +y (the hip moving forward, the torso
#: upright). For the 3-link biped this is (-0.25, 0.5, pi + 0.25, -1.2, 1.5, 1.2).
INFO_STRIDE = -0.1  # rad: the stance leg ahead of the hip, the swing leg behind
INFO_IMPACT_STRIDE = 0.25  # rad
INFO_HIP_RATES = (1.2, -0.3)  # rad/s
INFO_DQ_SCALE = 0.5  # rad/s, the sample velocity's entries: +-0.5 alternating
DEFAULT_OUT = "biped-pin-walk"  # folder of `walk`'s figures and replay
DEFAULT_ANALYZE_OUT = "biped-pin-analyze"  # folder of `analyze`'s figures
DEFAULT_CROSSCHECK_OUT = "biped-pin-crosscheck"  # folder of `crosscheck`'s figure and replays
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
DEFAULT_LIBRARY_OUT = "gait-library.json"  # library's file
#: ``library``'s default speed grids ``low:high:step`` [m/s] for the shipped robots: the 3-link
#: biped's free optimum walks about 0.50 m/s and the range below verifies entirely (0.35 and
#: slower are infeasible: stall or slope limits); RABBIT's shipped gait walks 0.27 m/s.
DEFAULT_LIBRARY_SPEEDS = {"three_link": "0.3:1.2:0.05", "rabbit": "0.2:1.3:0.05"}
#: analyze's velocity kicks: fractions of the orbit's post-impact velocity [-].
KICK_FRACTIONS = (-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3)


class UsageError(BipedError):
    """A command-line option is malformed."""


def _report_error(message: str, json_output: bool) -> int:
    """One line on stderr, and with ``--json`` the same as a JSON object on stdout."""
    print(f"biped-pin: error: {message}", file=sys.stderr)
    if json_output:
        print(json.dumps({"error": message, "exit_code": EXIT_BAD_INPUT}))
    return EXIT_BAD_INPUT


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (and exit code 2) instead of usage plus message."""

    def __init__(self, *args, json_errors: bool = False, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.json_errors = json_errors

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.exit(_report_error(f"{message} (see {self.prog} --help)", self.json_errors))


def _fmt(a: np.ndarray) -> str:
    return np.array2string(np.asarray(a), precision=5, suppress_small=True, max_line_width=100)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, complex):
        return [value.real, value.imag]
    return value


def _emit(data: dict) -> None:
    print(json.dumps(_jsonable(data), indent=2))


def _robot(args: argparse.Namespace) -> ThreeLinkBiped:
    return ThreeLinkBiped(args.urdf) if getattr(args, "urdf", None) else ThreeLinkBiped()


def _any_robot(args: argparse.Namespace) -> PlanarBiped:
    """``--robot NAME``, or ``--urdf U --description D`` (a user's robot), or ``--urdf U`` alone
    (a URDF of the 3-link structure)."""
    urdf, description = getattr(args, "urdf", None), getattr(args, "description", None)
    if description is not None and urdf is None:
        raise UsageError("--description needs --urdf (the robot's URDF)")
    if urdf is not None and args.robot is not None:
        raise UsageError("give either --robot or --urdf, not both")
    if description is None and urdf is not None and args.robot is None:
        if getattr(args, "motors", False):
            raise UsageError("--motors needs a robot with a [motors] table (--description)")
        return ThreeLinkBiped(urdf)
    motors = True if getattr(args, "motors", False) else None
    if description is not None:
        return load_robot(urdf, description, motors=motors)
    return shipped_robot(args.robot or "three_link", motors=motors)


def _sample_states(biped: PlanarBiped) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, dq, x_minus) for ``info``, built from the robot's own posture (see INFO_*)."""
    q = biped.standing_configuration(INFO_STRIDE)
    dq = INFO_DQ_SCALE * (-1.0) ** np.arange(biped.nq)
    d = biped.description
    dg = np.zeros(biped.nq)
    for leg, rate in zip(d.legs, INFO_HIP_RATES, strict=True):
        dg[1 + d.joint_names.index(leg.joints[0])] = biped.axis_sign * rate
    q_minus = biped.standing_configuration(INFO_IMPACT_STRIDE)
    dq_minus = biped.from_generic(dg) - biped.from_generic(np.zeros(biped.nq))
    return q, dq, np.r_[q_minus, dq_minus]


def _robot_and_gait(args: argparse.Namespace) -> tuple[PlanarBiped, BezierGait]:
    """The robot and the gait to walk: the gait file's recorded robot unless one is named, and
    the named robot's shipped gait unless a gait file is given; never silently another robot."""
    named = any(getattr(args, k, None) is not None for k in ("robot", "urdf", "description"))
    if getattr(args, "gait", None) is None:
        biped = _any_robot(args)
        # A URDF alone is one of the 3-link structure: the 3-link gait fits it.
        user_robot = getattr(args, "description", None) is not None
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
            raise UsageError(
                f"the gait was designed for robot '{model.get('name', '?')}', which is not a "
                "shipped robot: give its --urdf and --description"
            )
        return recorded, gait
    biped = _any_robot(args)
    mismatch = robot_mismatch(gait, biped)
    if mismatch is not None:
        raise UsageError(mismatch)
    return biped, gait


def _controller(args: argparse.Namespace, biped, gait) -> Controller:
    kind = getattr(args, "controller", "fl")
    if kind != "fl" and getattr(args, "backend", "pinocchio") == "numba":
        raise UsageError(f"--controller {kind} runs on --backend pinocchio only")
    if kind == "pd":
        return JointPD(biped, gait, args.pd_kp, args.pd_kd, args.u_max)
    if kind == "clf-qp":
        settings = ClfQpSettings(kp=args.kp, kd=args.kd, epsilon=args.epsilon, u_max=args.u_max)
        return ClfQp(biped, gait, settings)
    return FeedbackLinearization(biped, gait, args.kp, args.kd, args.epsilon, args.u_max)


def _vector(text: str, n: int, name: str) -> np.ndarray:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError as exc:
        raise UsageError(f"{name} must be {n} comma-separated numbers, got {text!r}") from exc
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise UsageError(f"{name} must be {n} comma-separated finite numbers, got {text!r}")
    return np.array(values)


def _kicks(specs: list[str] | None, steps: int, n: int = 3) -> dict[int, np.ndarray]:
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
        kicks[k] = np.r_[np.zeros(n), _vector(rest, n, "--kick velocities")]
    return kicks


def _walk(args, biped, gait, controller, kicks, record="full") -> tuple[WalkResult, np.ndarray]:
    from .walking.simulation import MAX_FULL_RECORD_STEPS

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
        x0 = x0 + _vector(args.perturb, 2 * biped.nq, "--perturb")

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
        terrain=_terrain(getattr(args, "terrain", "flat")),
    )
    return walk, x0


def _terrain(text: str) -> Terrain:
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


# ------------------------------------------------------------------------------- subcommands
def _info(args: argparse.Namespace) -> int:
    biped = _any_robot(args)
    q, dq, x_minus = _sample_states(biped)
    impact = biped.impact_map(x_minus)
    if args.html is not None:
        from .views.visualization import export_pose_html

        # The pre-impact posture: both feet on the ground, legs apart.
        export_pose_html(biped, x_minus[: biped.nq], args.html)
    if args.json:
        params = getattr(biped, "params", None)
        _emit(
            {
                "model": {
                    "name": biped.description.name,
                    "source": biped.source,
                    "coordinates": list(biped.coordinate_names),
                    "inputs": list(biped.input_names),
                    "actuated_joints": list(biped.description.actuated),
                    "total_mass": biped.total_mass,
                    "params": None if params is None else dataclasses.asdict(params),
                },
                "q": q,
                "dq": dq,
                "mass_matrix": biped.mass_matrix(q),
                "gravity_vector": biped.gravity_vector(q),
                "impact": {
                    "x_minus": x_minus,
                    "x_plus": impact.x_plus,
                    "impulse": impact.impulse,
                    "swing_foot_velocity": impact.swing_foot_velocity,
                    "valid": impact.is_valid(),
                },
            }
        )
        return EXIT_OK
    print(biped.summary())
    print(f"\nSample state ({', '.join(biped.coordinate_names)})")
    print(f"  q = {_fmt(q)} rad, dq = {_fmt(dq)} rad/s")
    print(f"Mass matrix D(q) [kg m^2] (CRBA, stance foot held):\n{_fmt(biped.mass_matrix(q))}")
    print(f"Coriolis matrix C(q, dq) [kg m^2/s]:\n{_fmt(biped.coriolis_matrix(q, dq))}")
    print(f"Gravity vector G(q) [N m]: {_fmt(biped.gravity_vector(q))}")
    print(f"Hip {_fmt(biped.hip_position(q))} m, swing foot {_fmt(biped.swing_foot_position(q))} m")
    print(f"Input matrix B (inputs {', '.join(biped.input_names)}):\n{_fmt(biped.input_matrix)}")
    print(f"\nImpact at x- = {_fmt(x_minus)}")
    print(f"  x+ (after impact and leg swap) = {_fmt(impact.x_plus)}")
    print(
        f"  impulse [F_T, F_N] = {_fmt(impact.impulse)} N s, "
        f"|F_T|/F_N = {impact.friction_ratio:.3f}"
    )
    print(f"  new swing foot velocity = {_fmt(impact.swing_foot_velocity)} m/s")
    print(f"  valid impact (F_N > 0, friction cone mu = 0.6, lift-off): {impact.is_valid(0.6)}")
    return EXIT_OK


def _walk_cmd(args: argparse.Namespace) -> int:
    from .views.plots import save_walk_figures
    from .views.visualization import export_walk_html
    from .walking.poincare import poincare_analysis

    out = Path(args.out)
    biped, gait = _robot_and_gait(args)  # inputs first: a bad one leaves nothing behind
    controller = _controller(args, biped, gait)
    kicks = _kicks(args.kick, args.steps, biped.nq)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} is a file, not a folder")
    writes = not (args.no_figures and args.no_html)
    # Nothing to keep but the table: only the touchdowns are recorded (any number of steps).
    walk, x0 = _walk(args, biped, gait, controller, kicks, "full" if writes else "touchdowns")
    if writes:
        try:  # only now: a walk that cannot start leaves no folder behind
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"cannot create the output folder {out}: {exc}") from exc
    files: dict[str, str] = {}
    if not args.no_figures:
        orbit = ZeroDynamics(biped, gait).periodic_orbit()
        # On the orbit every step looks the same: the figures then show a start FIGURE_SPEEDUP
        # faster converging to it, and Newton's method from a guess as far off.
        shown = walk
        if not args.perturb and not kicks:
            fast = x0.copy()
            fast[biped.nq :] *= 1.0 + FIGURE_SPEEDUP
            shown = simulate(
                biped, controller, fast, steps=args.steps, guard=args.guard, backend=args.backend
            )
        guess = gait.pre_impact_state((1.0 + FIGURE_SPEEDUP) * orbit.dtheta_minus)
        poincare = (
            poincare_analysis(
                biped, controller, x_minus=guess, guard=args.guard, backend=args.backend
            )
            if walk.completed
            else None
        )
        figs = save_walk_figures(out, biped, shown, gait, poincare, orbit.slope, controller.u_max)
        files.update({k: str(v) for k, v in figs.items()})
    if not args.no_html:
        files["replay"] = str(export_walk_html(biped, walk, out / "walk.html", fps=args.fps))
    if args.json:
        _emit(
            {
                "status": walk.status.value,
                "message": walk.message,
                "steps": [
                    {
                        "index": s.index,
                        "dtheta_minus": s.dtheta_minus,
                        "period": s.period,
                        "step_length": s.step_length,
                        "peak_torque": s.peak_torque,
                        "max_friction_ratio": s.max_friction_ratio,
                        "impulse": s.impulse,
                    }
                    for s in walk.steps
                ],
                "distance": walk.distance,
                "average_speed": walk.average_speed,
                "cost_of_transport": walk.cost_of_transport,
                "files": files,
            }
        )
    else:
        print(walk.summary())
        if not args.no_figures and not args.perturb and not kicks:
            print(
                f"figures: a start {FIGURE_SPEEDUP:.0%} faster than the orbit converging to it, "
                f"and Newton's method from a touchdown rate {FIGURE_SPEEDUP:.0%} off"
            )
        for name, path in files.items():
            print(f"wrote {name}: {path}")
    return EXIT_OK if walk.completed else EXIT_FAILED


def _load_problem(args: argparse.Namespace) -> GaitProblem:
    """``--config problem.toml`` (GaitProblem fields, optionally under ``[problem]``) with the
    command line's options on top."""
    if args.config and not Path(args.config).is_file():
        raise UsageError(f"config file not found: {args.config}")
    base = GaitProblem.from_toml(args.config) if args.config else GaitProblem()
    fields: dict[str, Any] = {}
    for key in PROBLEM_OPTIONS:
        value = getattr(args, key, None)
        if value is not None:
            fields[key] = value
    return dataclasses.replace(base, **fields) if fields else base


def _robot_warnings(biped: PlanarBiped, problem: GaitProblem) -> None:
    """The design's warnings about the robot (leg joints without limits), one line each."""
    from .hzd.problem import GaitDesign

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", BipedWarning)
        GaitDesign(biped, problem)
    for w in caught:
        if issubclass(w.category, BipedWarning):
            print(f"warning: {w.message}", file=sys.stderr)
    warnings.filterwarnings("ignore", category=BipedWarning)  # said once, on one line each


def _optimize(args: argparse.Namespace) -> int:
    biped = _any_robot(args)
    problem = _load_problem(args)
    _robot_warnings(biped, problem)
    out = Path(args.out)
    if not out.parent.is_dir():
        raise UsageError(f"cannot write {out}: folder {out.parent} does not exist")
    if out.is_dir():
        raise UsageError(f"--out {out} is a folder; give the gait file's name")
    if not os.access(out.parent, os.W_OK) or (out.exists() and not os.access(out, os.W_OK)):
        raise UsageError(f"cannot write {out}: permission denied")
    interactive = sys.stderr.isatty()

    def show(done: float, text: str) -> None:
        bar = "#" * int(PROGRESS_WIDTH * done) + "-" * (PROGRESS_WIDTH - int(PROGRESS_WIDTH * done))
        print(
            ("\r\033[K" if interactive else "") + f"[{bar}] {text}",
            end="" if interactive else "\n",
            file=sys.stderr,
            flush=True,
        )

    def progress(r: IterationReport) -> None:
        done = min(r.iteration / problem.max_iterations, 1.0)
        if not math.isfinite(r.worst_margin):  # this iterate gives no gait: SLSQP backs off
            show(done, f"{r.stage} iter {r.iteration:3d}  no gait at this iterate (stepping back)")
            return
        margin = "active" if abs(r.worst_margin) <= ACTIVE_MARGIN else f"{r.worst_margin:+.2e}"
        show(done, f"{r.stage} iter {r.iteration:3d}  cost {r.cost:11.5g}  tightest: "
                   f"{r.worst_constraint} ({margin})")  # fmt: skip

    result = optimize_gait(biped, problem, callback=None if args.json else progress)
    if not args.json:  # the bar ends full, whatever the iteration count
        show(1.0, f"done: {result.iterations} iterations, {result.wall_time:.2f} s")
        print(file=sys.stderr) if interactive else None
        if interactive:
            print(file=sys.stderr)
    if result.success:
        save_gait(out, result.gait, biped)
    if args.json:
        _emit(
            {
                "success": result.success,
                "failed": list(result.failed),
                "message": result.message,
                "solver": problem.solver,
                "solver_status": result.solver_status,
                "converged": result.converged,
                "dense_check": {
                    "samples": result.dense.samples if result.dense else 0,
                    "holds": result.dense_holds,
                },
                "walk": None
                if result.walk is None
                else {
                    "completed": result.walk.completed,
                    "steps": result.walk.finished,
                    "message": result.walk.message,
                },
                "active": list(result.active),
                "refinements": result.refinements,
                "starts": result.starts,
                "timings": result.timings,
                "cost": result.cost,
                "iterations": result.iterations,
                "evaluations": result.evaluations,
                "wall_time": result.wall_time,
                "constraints": [
                    {
                        "name": c.name,
                        "value": c.value,
                        "bound": c.bound,
                        "kind": c.kind,
                        "unit": c.unit,
                        "margin": c.margin,
                    }
                    for c in result.constraints
                ],
                "orbit": result.orbit.figures(),
                "gait_file": str(out) if result.success else None,
            }
        )
    else:
        print(result.message)
        verdict = "success" if result.success else "FAILED: " + ", ".join(result.failed)
        print(
            f"{verdict}; cost {result.cost:.6g}; {result.iterations} iterations "
            f"({result.starts} start{'s' if result.starts > 1 else ''}, {result.refinements} "
            f"refinements), {result.wall_time:.2f} s "
            f"({', '.join(f'{k} {v:.2f} s' for k, v in result.timings.items())})"
        )
        samples = result.dense.samples if result.dense else 0
        print(f"worst margin of every constraint over {samples} phases (the dense check):")
        width = max(len("constraint"), *(len(c.name) for c in result.constraints))
        print(f"{'constraint':{width}s} {'value':>12s} {'limit':>14s} {'margin':>12s}  unit")
        for c in result.constraints:
            margin = "active" if abs(c.margin) <= ACTIVE_MARGIN else format(c.margin, "+.4g")
            print(
                f"{c.name:{width}s} {c.value:12.5g} {c.kind + ' ' + format(c.bound, '.4g'):>14s} "
                f"{margin:>12s}  {c.unit}"
            )
        if result.active:
            print("active (what decides the optimum): " + "; ".join(result.active))
        o = result.orbit
        if o.exists:
            asked = (
                f" (asked {problem.target_speed:g} +- {problem.speed_tolerance:g} m/s)"
                if problem.target_speed is not None
                else ""
            )
            print(
                f"orbit: speed {o.speed:.4f} m/s{asked}, period {o.period:.4f} s, "
                f"slope {o.slope:.4f}, peak torque {o.peak_torque:.2f} N m"
            )
        print(f"wrote {out}" if result.success else "no gait written (not feasible)")
    return EXIT_OK if result.success else EXIT_FAILED


def _analyze(args: argparse.Namespace) -> int:
    from .views.plots import save_analysis_figures
    from .walking.poincare import poincare_analysis
    from .walking.robustness import MAX_STUDY_WALKS, basin_of_attraction, kick_study

    if args.basin_points**2 > MAX_STUDY_WALKS:  # before any walk
        raise UsageError(
            f"--basin-points {args.basin_points} makes {args.basin_points**2} walks; at most "
            f"{MAX_STUDY_WALKS} (--basin-points {int(MAX_STUDY_WALKS**0.5)})"
        )
    _check_spread(args)
    if not _terrain(args.terrain).flat:  # a periodic orbit needs the same ground every step
        raise UsageError(
            f"analyze --terrain {args.terrain}: the Poincare analysis and the studies here run on "
            "flat ground (walk --terrain walks other ground; the API has terrain_study)"
        )
    biped, gait = _robot_and_gait(args)
    controller = _controller(args, biped, gait)
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    poincare = poincare_analysis(biped, controller, guard=args.guard, backend=args.backend)
    # Kicks along the orbit's own touchdown velocity: -30 % to +30 % of it, 7 of them.
    direction = gait.velocity(gait.theta_plus, orbit.dtheta_plus) if orbit.exists else 0.0
    kicks = np.zeros((len(KICK_FRACTIONS), 2 * biped.nq))
    kicks[:, biped.nq :] = np.outer(KICK_FRACTIONS, direction)
    spread = {
        "workers": args.workers,
        "scheduler": args.scheduler,
        "journal": args.journal,
        "backend": args.backend,
    }
    study = (
        kick_study(biped, controller, kicks, steps=args.steps, **spread) if orbit.exists else None
    )
    basin = (
        basin_of_attraction(
            biped,
            controller,
            points=(args.basin_points, args.basin_points),
            steps=args.steps,
            **spread,
        )
        if orbit.exists and args.basin_points > 0
        else None
    )
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create the output folder {out}: {exc}") from exc
    guess = (
        gait.pre_impact_state((1.0 + FIGURE_SPEEDUP) * orbit.dtheta_minus) if orbit.exists else None
    )
    shown = (
        poincare_analysis(biped, controller, x_minus=guess, guard=args.guard, backend=args.backend)
        if guess is not None
        else poincare
    )
    figures = {
        k: str(v)
        for k, v in save_analysis_figures(
            out, shown, orbit.slope if orbit.exists else None, basin
        ).items()
    }
    verdict = "stable" if poincare.stable else "not stable"
    if args.json:
        _emit(
            {
                "restricted": orbit.figures(),
                "poincare": {
                    "converged": poincare.converged,
                    "message": poincare.message,
                    "fixed_point": poincare.fixed_point,
                    "eigenvalues": [[e.real, e.imag] for e in poincare.eigenvalues],
                    "spectral_radius": poincare.spectral_radius,
                    "stable": poincare.stable,
                    "history": poincare.history,
                },
                "verdict": verdict,
                "files": figures,
                "kicks": None
                if study is None
                else [
                    {
                        "velocity_fraction": float(k),
                        "status": t.status,
                        "steps": t.steps_completed,
                        "rate": t.rate,
                    }
                    for k, t in zip(KICK_FRACTIONS, study.trials, strict=True)
                ],
                "basin": None
                if basin is None
                else {
                    "axes": basin.axes,
                    "values": basin.values,
                    "converged": basin.converged,
                    "fraction_converged": basin.fraction_converged,
                },
            }
        )
    else:
        print(f"restricted Poincare map (zero dynamics): {orbit.message}")
        if orbit.exists:
            print(
                f"  dtheta- = {orbit.dtheta_minus:.6f} rad/s, period {orbit.period:.6f} s, "
                f"speed {orbit.speed:.4f} m/s, slope {orbit.slope:.6f}"
            )
        print(f"full-order Poincare map: {poincare.message}")
        print("  eigenvalue moduli: " + " ".join(f"{abs(e):.3e}" for e in poincare.eigenvalues))
        print(f"verdict: {verdict}")
        if study is not None:
            print("velocity kicks at impact (fraction of the orbit's post-impact velocity):")
            for k, t in zip(KICK_FRACTIONS, study.trials, strict=True):
                print(
                    f"  {k:+.0%}: {t.status} after {t.steps_completed} steps, "
                    f"convergence ratio {t.rate:.3f}"
                )
        if basin is not None:
            print(
                f"basin of attraction ({basin.axes[0]} x {basin.axes[1]}): "
                f"{basin.fraction_converged:.0%} of the grid converges"
            )
        for name, path in figures.items():
            print(f"wrote {name}: {path}")
    return EXIT_OK if poincare.stable else EXIT_FAILED


def _check_spread(args: argparse.Namespace) -> None:
    """--scheduler, --workers and --journal checked before any work."""
    from .walking.distributed import MAX_WORKERS, check_scheduler

    check_scheduler(args.scheduler)
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise UsageError(f"--workers must be from 1 to {MAX_WORKERS}, got {args.workers}")
    if args.journal is not None:
        journal = Path(args.journal)
        if journal.is_dir():
            raise UsageError(f"--journal {journal} is a folder; give the journal file's name")
        if not journal.parent.is_dir():
            raise UsageError(f"cannot write --journal {journal}: no folder {journal.parent}")


def _speed_range(text: str) -> np.ndarray:
    """``A:B:STEP`` [m/s] as the speed grid."""
    from .walking.library import speed_grid

    parts = text.split(":")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(parts) != 3 or len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise UsageError(f"--speeds must be LOW:HIGH:STEP, three numbers in m/s, got {text!r}")
    low, high, step = values
    if step <= 0:
        raise UsageError(f"--speeds {text}: STEP must be > 0 m/s")
    if low <= 0:
        raise UsageError(f"--speeds {text}: speeds must be > 0 m/s")
    if high < low:
        raise UsageError(f"--speeds {text}: HIGH must be at least LOW")
    return speed_grid(low, high, step)


def _library(args: argparse.Namespace) -> int:
    from .walking.library import build_library, save_library

    out = Path(args.out)
    if out.is_dir():
        raise UsageError(f"--out {out} is a folder; give the library file's name")
    if not out.parent.is_dir():
        raise UsageError(f"cannot write {out}: folder {out.parent} does not exist")
    figures = Path(args.figures) if args.figures is not None else None
    if figures is not None and figures.exists() and not figures.is_dir():
        raise UsageError(f"--figures {figures} is a file, not a folder")
    _check_spread(args)
    if args.speeds is None:
        name = args.robot or (None if args.description is not None else "three_link")
        if name not in DEFAULT_LIBRARY_SPEEDS:
            raise UsageError("give --speeds LOW:HIGH:STEP for your robot")
        speeds = _speed_range(DEFAULT_LIBRARY_SPEEDS[name])
    else:
        speeds = _speed_range(args.speeds)
    biped = _any_robot(args)
    problem = _load_problem(args)
    _robot_warnings(biped, problem)
    if args.steps < 2:
        raise UsageError(f"--steps must be at least 2, got {args.steps}")
    interactive = sys.stderr.isatty()

    def progress(done: int, total: int) -> None:
        phase = "optimized" if done <= len(speeds) else "verified"
        count = done if done <= len(speeds) else done - len(speeds)
        print(
            ("\r\033[K" if interactive else "")
            + f"[{done}/{total}] {phase} {count} of {len(speeds)} speeds",
            end="" if interactive else "\n",
            file=sys.stderr,
            flush=True,
        )

    library = build_library(
        biped,
        speeds,
        problem,
        steps=args.steps,
        scheduler=args.scheduler,
        workers=args.workers,
        progress=None if args.json else progress,
        journal=args.journal,
    )
    if interactive and not args.json:
        print(file=sys.stderr)
    save_library(library, out)
    files = {"library": str(out)}
    if figures is not None:
        from .views.plots import save_library_figure

        try:
            figures.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"cannot create the figures folder {figures}: {exc}") from exc
        files["figure"] = str(save_library_figure(figures, library))
    ok = all(e.success for e in library.entries)
    if args.json:
        _emit(
            {
                "robot": library.name,
                "build_time": library.build_time,
                "verified_speeds": library.verified_speeds,
                "entries": library.to_document()["entries"],
                "files": files,
            }
        )
    else:
        print(library.summary())
        print(f"built in {library.build_time:.1f} s")
        for name, path in files.items():
            print(f"wrote {name}: {path}")
    return EXIT_OK if ok else EXIT_FAILED


def _view(args: argparse.Namespace) -> int:
    import time

    from .views.visualization import close_visualizer, view_walk

    biped, gait = _robot_and_gait(args)
    controller = _controller(args, biped, gait)
    walk, _ = _walk(args, biped, gait, controller, _kicks(args.kick, args.steps, biped.nq))

    def stop(signum, frame):  # SIGTERM, SIGHUP: end like Ctrl+C, so the server is stopped
        raise KeyboardInterrupt

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, stop)
    viz = view_walk(biped, walk, fps=args.fps, open_browser=not args.no_browser)
    url = viz.viewer.url()
    if args.json:
        _emit({"url": url, "status": walk.status.value, "message": walk.message})
    else:
        print(walk.summary())
        print(f"meshcat viewer: {url} (the time slider is under 'Animations'; Ctrl+C to quit)")
    sys.stdout.flush()  # the URL now, also through a pipe: the command then waits
    try:
        if args.hold is None:
            while True:
                time.sleep(1.0)
        else:
            time.sleep(args.hold)
    except KeyboardInterrupt:
        pass
    finally:
        close_visualizer(viz)  # the meshcat server dies with the command
    return EXIT_OK if walk.completed else EXIT_FAILED


def _seed(args: argparse.Namespace) -> int:
    from .walking.seed import analyze_seed_gait, report_walk

    biped = _robot(args)
    analysis = analyze_seed_gait(biped)
    rep = report_walk(biped, steps=args.steps)
    if args.json:
        _emit(
            {
                "invariance_residual": dataclasses.asdict(analysis.residual),
                "min_swing_height": analysis.min_swing_height,
                "claimed_dq1_minus": analysis.claimed_dq1_minus,
                "map_of_claimed": analysis.map_of_claimed,
                "restricted_orbit": analysis.orbit.figures(),
                "violated_constraints": [c.name for c in analysis.violated()],
                "walk": {
                    "status": rep.walk.status.value,
                    "steps": [
                        {
                            "dtheta_minus": s.dtheta_minus,
                            "period": s.period,
                            "peak_torque": s.peak_torque,
                            "min_normal_force": float(s.grf[:, 1].min()),
                        }
                        for s in rep.walk.steps
                    ],
                },
                "physical_walk": {
                    "status": rep.physical_walk.status.value,
                    "message": rep.physical_walk.message,
                },
            }
        )
    else:
        print(analysis.summary())
        print()
        print(rep.summary())
    return EXIT_OK


def _band(text: str) -> tuple[float, float] | str | None:
    """--retraction-band: ``auto``, ``none`` or ``LOW:HIGH`` (phases; MujocoOptions checks them)."""
    if text in ("auto", "none"):
        return None if text == "none" else "auto"
    low, sep, high = text.partition(":")
    try:
        if sep:
            return (float(low), float(high))
    except ValueError:
        pass
    raise UsageError(f"--retraction-band must be auto, none or LOW:HIGH (phases), got {text!r}")


def _impedance(text: str) -> tuple[float, float, float]:
    return tuple(_vector(text, 3, "--impedance"))  # type: ignore[return-value]


def _crosscheck(args: argparse.Namespace) -> int:
    from .mujoco import MujocoOptions, crosscheck, export_crosscheck_html, plot_crosscheck

    out = Path(args.out)
    biped, gait = _robot_and_gait(args)  # inputs first: a bad one leaves nothing behind
    controller = _controller(args, biped, gait)
    fields: dict[str, Any] = {
        "timestep": args.timestep,
        "mu": args.mu,
        "retraction_band": _band(args.retraction_band),
    }
    if args.impedance is not None:
        fields["contact_impedance"] = _impedance(args.impedance)
    if args.dampratio is not None:
        fields["contact_dampratio"] = args.dampratio
    times = tuple(args.contact_timeconst or DEFAULT_TIME_CONSTANTS)
    options = MujocoOptions(contact_timeconst=max(times), **fields)  # validates the fields
    for t in times:
        dataclasses.replace(options, contact_timeconst=t)  # every value, before any walk
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} is a file, not a folder")
    check = crosscheck(biped, controller, times, args.steps, options, backend=args.backend)
    files: dict[str, str] = {}
    if not (args.no_figures and args.no_html):
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"cannot create the output folder {out}: {exc}") from exc
    if not args.no_figures:
        files["figure"] = str(plot_crosscheck(check, out / "crosscheck.png"))
    if not args.no_html:
        pages = export_crosscheck_html(biped, controller, check, out)
        files.update({k: str(v) for k, v in pages.items()})
    if args.json:
        o = check.prediction
        _emit(
            {
                "robot": check.robot,
                "prediction": {
                    "period": o.period,
                    "speed": o.speed,
                    "dtheta_minus": o.dtheta_minus,
                    "impact_ratio": o.impact_gain,
                },
                "model_check": dataclasses.asdict(check.points[0].walk.check),
                "sweep": [
                    {
                        "contact_timeconst": p.contact_timeconst,
                        "status": p.walk.status.value,
                        "message": p.walk.message,
                        "period": p.period,
                        "period_error": p.period_error,
                        "speed": p.speed,
                        "speed_error": p.speed_error,
                        "dtheta_minus": p.dtheta_minus,
                        "impact_ratio": p.impact_ratio,
                        "slip": p.slip,
                        "drift": p.drift,
                        "wall_time": p.walk.wall_time,
                        "steps": [
                            {
                                "index": s.index,
                                "period": s.period,
                                "speed": s.speed,
                                "dtheta_minus": s.dtheta_minus,
                                "dtheta_plus": s.dtheta_plus,
                                "impulse": s.impulse,
                                "stance_slip": s.stance_slip,
                                "max_friction_ratio": s.max_friction_ratio,
                                "min_normal_force": s.min_normal_force,
                                "scuffs": s.scuffs,
                            }
                            for s in p.walk.steps
                        ],
                    }
                    for p in check.points
                ],
                "rigid_walk": {
                    "status": check.rigid.status.value,
                    "periods": [s.period for s in check.rigid.steps],
                },
                "files": files,
            }
        )
    else:
        print(check.points[0].walk.check.summary())
        print(check.table())
        print()
        print(check.steps_table())
        for name, path in files.items():
            print(f"wrote {name}: {path}")
    return EXIT_OK if check.completed else EXIT_FAILED


# ------------------------------------------------------------------------------------ parser
def _add_problem_options(p: argparse.ArgumentParser) -> None:
    """The gait problem's options of optimize and library (over ``--config``)."""
    p.add_argument(
        "--config", help="TOML file with GaitProblem fields (optionally under [problem])"
    )
    p.add_argument("--order", type=int, help="Bezier order M (default 4)")
    p.add_argument("--objective", choices=OBJECTIVES, help="cost (default torque_squared)")
    p.add_argument("--solver", choices=tuple(SOLVERS), help="solver (default ipopt)")
    p.add_argument("--max-slope", type=float, help="stability margin on |slope| (default 0.8)")
    p.add_argument("--mu", type=float, help="friction coefficient (default 0.6)")
    p.add_argument("--max-torque", type=float, help="torque limit [N m] (default: the URDF's)")
    p.add_argument("--max-iterations", type=int, help="solver iteration limit (default 500)")


def _add_common(
    p: argparse.ArgumentParser, gait: bool = True, control: bool = True, any_robot: bool = False
) -> None:
    if any_robot:
        p.add_argument(
            "--robot", choices=ROBOTS, default=None, help="a shipped robot (default three_link)"
        )
        p.add_argument("--urdf", help="URDF of your robot (with --description)")
        p.add_argument("--description", help="TOML robot description beside your URDF")
        p.add_argument(
            "--motors",
            action="store_true",
            help="use the robot's motor model (its description's [motors] table: gear ratios, "
            "rotor inertias; RABBIT's published drive for --robot rabbit)",
        )
    else:
        p.add_argument("--urdf", help="URDF of a 3-link biped (default: the shipped one)")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    if gait:
        p.add_argument("--gait", help="gait JSON file (default: the shipped optimal gait)")
    if control:
        p.add_argument(
            "--backend",
            choices=BACKENDS,
            default="pinocchio",
            help="simulator: pinocchio (the reference) or numba (compiled, ~25x faster once "
            "compiled; the first use compiles it, about a minute, then it is cached)",
        )
        _add_controller(p)
        _add_gains(p)
        _add_pd_gains(p)
        p.add_argument(
            "--terrain",
            default="flat",
            help="ground: flat (default), slope:DEG, ledge:AT:HEIGHT (a step up or down of "
            "HEIGHT [m] at AT [m]) or profile:E1,E2:H0,H1,H2 (levels [m] between edges [m])",
        )
        p.add_argument(
            "--guard",
            choices=("foot", "phase"),
            default=SimulationOptions().guard,
            help="touchdown guard (default foot)",
        )


def _add_controller(p: argparse.ArgumentParser) -> None:
    """--controller fl|clf-qp|pd."""
    p.add_argument(
        "--controller",
        choices=CONTROLLERS,
        default="fl",
        help="fl: feedback linearization (default); clf-qp: the CLF-QP under the URDF's "
        "torque limits (or --u-max) and the stance foot's friction cone; pd: joint-space PD "
        "tracking the gait",
    )


def _add_pd_gains(p: argparse.ArgumentParser) -> None:
    """--pd-kp and --pd-kd: the joint PD controller's gains."""
    p.add_argument(
        "--pd-kp",
        type=float,
        default=DEFAULT_PD_KP,
        help=f"--controller pd: stiffness [N m/rad] (default {DEFAULT_PD_KP:g})",
    )
    p.add_argument(
        "--pd-kd",
        type=float,
        default=DEFAULT_PD_KD,
        help=f"--controller pd: damping [N m s/rad] (default {DEFAULT_PD_KD:g})",
    )


def _add_gains(p: argparse.ArgumentParser) -> None:
    """--kp, --kd, --epsilon and --u-max: the controller's gains and torque limit."""
    p.add_argument(
        "--kp", type=float, default=DEFAULT_KP, help=f"proportional gain (default {DEFAULT_KP})"
    )
    p.add_argument(
        "--kd", type=float, default=DEFAULT_KD, help=f"derivative gain (default {DEFAULT_KD})"
    )
    p.add_argument(
        "--epsilon",
        type=float,
        default=DEFAULT_EPSILON,
        help=f"time scale eps [s] (default {DEFAULT_EPSILON})",
    )
    p.add_argument(
        "--u-max",
        type=float,
        default=None,
        help="torque limit [N m] (default: none; the CLF-QP takes the URDF's)",
    )


def _int_at_least(minimum: int):
    """An argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = minimum - 1
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {text!r}")
        return value

    return parse


#: Longest ``view --hold`` [s]: a week (time.sleep cannot take much longer ones).
MAX_HOLD_S = 7 * 24 * 3600.0


def _nonnegative_seconds(text: str) -> float:
    """An argparse type: a finite number of seconds from 0 to a week."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0 <= value <= MAX_HOLD_S):
        raise argparse.ArgumentTypeError(
            f"must be a number of seconds from 0 to {MAX_HOLD_S:g} (a week), got {text!r}"
        )
    return value


_positive_int = _int_at_least(1)
_nonnegative_int = _int_at_least(0)


def _add_walk_options(p: argparse.ArgumentParser, steps: int = 10) -> None:
    p.add_argument(
        "--steps", type=_positive_int, default=steps, help=f"steps to walk (default {steps})"
    )
    p.add_argument(
        "--perturb",
        metavar="Q1,Q2,Q3,DQ1,DQ2,DQ3",
        help="offset of the initial post-impact state [rad, rad/s]",
    )
    p.add_argument(
        "--kick",
        action="append",
        metavar="STEP:DQ1,DQ2,DQ3",
        help="velocity kick after step STEP's impact (repeatable)",
    )
    p.add_argument(
        "--fps", type=_positive_int, default=30, help="frames per second of the replay (default 30)"
    )


def _add_spread(p: argparse.ArgumentParser) -> None:
    """--workers, --scheduler and --journal: where the many walks run, and their journal."""
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument(
        "--scheduler",
        metavar="local|tcp://HOST:PORT",
        default=None,
        help="run the walks on Dask: 'local' starts a cluster on this machine (127.0.0.1), "
        "tcp://HOST:PORT uses a running scheduler (default: local processes, no Dask)",
    )
    p.add_argument(
        "--journal",
        metavar="FILE",
        default=None,
        help="keep every finished walk in FILE (JSON lines); rerunning with it skips them",
    )


def build_parser(json_errors: bool = False) -> argparse.ArgumentParser:
    """The argument parser of ``biped-pin`` (``json_errors``: usage errors also as JSON)."""
    parser = _Parser(
        prog="biped-pin",
        description="HZD walking for planar bipeds on Pinocchio.",
        json_errors=json_errors,
    )
    parser.add_argument("--version", action="version", version=f"biped-pin {__version__}")
    sub = parser.add_subparsers(
        dest="command",
        metavar="COMMAND",
        parser_class=functools.partial(_Parser, json_errors=json_errors),
    )

    walk = sub.add_parser(
        "walk", help="simulate a gait, write figures and an HTML replay (the main job)"
    )
    _add_common(walk, any_robot=True)
    _add_walk_options(walk)
    walk.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    walk.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    walk.add_argument("--no-html", action="store_true", help="skip the HTML replay")
    walk.set_defaults(func=_walk_cmd)

    opt = sub.add_parser("optimize", help="design an energy-optimal, impact-invariant gait")
    _add_common(opt, gait=False, control=False, any_robot=True)
    _add_problem_options(opt)
    opt.add_argument("--target-speed", type=float, help="walking speed [m/s]")
    opt.add_argument("--out", default="gait.json", help="gait file to write (default gait.json)")
    opt.set_defaults(func=_optimize)

    ana = sub.add_parser("analyze", help="restricted and full-order Poincare analysis, robustness")
    _add_common(ana, any_robot=True)
    ana.add_argument("--steps", type=int, default=15, help="steps per robustness walk (default 15)")
    ana.add_argument(
        "--basin-points",
        type=_nonnegative_int,
        default=7,
        help="grid points per basin axis (0: skip)",
    )
    _add_spread(ana)
    ana.add_argument(
        "--out", default=DEFAULT_ANALYZE_OUT, help=f"figures folder (default {DEFAULT_ANALYZE_OUT})"
    )
    ana.set_defaults(func=_analyze)

    lib = sub.add_parser(
        "library", help="a family of verified optimal gaits over a speed range (gait library)"
    )
    _add_common(lib, gait=False, control=False, any_robot=True)
    _add_problem_options(lib)
    defaults = ", ".join(f"{k} {v}" for k, v in DEFAULT_LIBRARY_SPEEDS.items())
    lib.add_argument(
        "--speeds",
        metavar="LOW:HIGH:STEP",
        help=f"target speeds [m/s], at most 200 (default: {defaults}: every speed each robot "
        "verifies at)",
    )
    lib.add_argument(
        "--steps", type=int, default=20, help="steps of each verification walk (default 20)"
    )
    _add_spread(lib)
    lib.add_argument(
        "--out",
        default=DEFAULT_LIBRARY_OUT,
        help=f"library file to write (default {DEFAULT_LIBRARY_OUT})",
    )
    lib.add_argument("--figures", metavar="DIR", help="also write library.png into this folder")
    lib.set_defaults(func=_library)

    view = sub.add_parser("view", help="play the walk in the live meshcat viewer")
    _add_common(view, any_robot=True)
    _add_walk_options(view)
    view.add_argument("--no-browser", action="store_true", help="print the viewer URL only")
    view.add_argument(
        "--hold",
        type=_nonnegative_seconds,
        default=None,
        help="seconds to keep the viewer (default: until Ctrl+C)",
    )
    view.set_defaults(func=_view)

    seed = sub.add_parser(
        "seed", help="the report's gait and its 10 steps, and what is wrong with them"
    )
    _add_common(seed, gait=False, control=False)
    seed.add_argument("--steps", type=int, default=10, help="steps to reproduce (default 10)")
    seed.set_defaults(func=_seed)

    cross = sub.add_parser(
        "crosscheck",
        help="walk the gait in MuJoCo (soft, frictional contact) beside the rigid prediction",
    )
    _add_common(cross, control=False, any_robot=True)
    _add_controller(cross)
    _add_gains(cross)
    _add_pd_gains(cross)
    cross.add_argument(
        "--backend",
        choices=BACKENDS,
        default="pinocchio",
        help="the controller at every tick and the rigid walk: pinocchio (the reference) or "
        "numba (compiled: the same law, 1.3-1.7x faster walks; the first use compiles it)",
    )
    cross.add_argument(
        "--contact-timeconst",
        type=float,
        nargs="+",
        metavar="T",
        help="contact time constants [s] of the sweep (default "
        f"{' '.join(f'{t:g}' for t in DEFAULT_TIME_CONSTANTS)})",
    )
    cross.add_argument(
        "--steps", type=_positive_int, default=10, help="steps of each walk (default 10)"
    )
    cross.add_argument(
        "--timestep",
        type=float,
        default=DEFAULT_TIMESTEP,
        help=f"MuJoCo time step [s] (default {DEFAULT_TIMESTEP:g})",
    )
    cross.add_argument(
        "--mu",
        type=float,
        default=SimulationOptions.mu,
        help=f"friction coefficient (default {SimulationOptions.mu:g})",
    )
    cross.add_argument(
        "--dampratio",
        type=float,
        default=None,
        help=f"contact damping ratio (default {DEFAULT_DAMPRATIO:g})",
    )
    cross.add_argument(
        "--impedance",
        metavar="DMIN,DMAX,WIDTH",
        help="contact impedance (MuJoCo's solimp; default "
        f"{','.join(f'{v:g}' for v in DEFAULT_IMPEDANCE)}; MuJoCo's own is "
        f"{','.join(f'{v:g}' for v in MUJOCO_IMPEDANCE)})",
    )
    cross.add_argument(
        "--retraction-band",
        default="auto",
        metavar="auto|none|LOW:HIGH",
        help="phases where the swing foot does not collide (default auto: 0.4:0.6 for straight "
        "legs, none for legs with knees)",
    )
    cross.add_argument(
        "--out",
        default=DEFAULT_CROSSCHECK_OUT,
        help=f"output folder (default {DEFAULT_CROSSCHECK_OUT})",
    )
    cross.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    cross.add_argument("--no-html", action="store_true", help="skip the HTML replays")
    cross.set_defaults(func=_crosscheck)

    info = sub.add_parser("info", help="print the model, its mass matrix and a sample impact")
    _add_common(info, gait=False, control=False, any_robot=True)
    info.add_argument(
        "--html", metavar="FILE", help="also write the robot in its sample posture as a web page"
    )
    info.set_defaults(func=_info)
    parser.commands = {  # type: ignore[attr-defined]
        "walk": walk,
        "optimize": opt,
        "analyze": ana,
        "library": lib,
        "view": view,
        "seed": seed,
        "crosscheck": cross,
        "info": info,
    }
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``biped-pin``; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(json_errors="--json" in argv)
    args, extra = parser.parse_known_args(argv)
    if extra:  # report unknown arguments against the subcommand's own help
        commands = getattr(parser, "commands", {})
        (commands.get(args.command) or parser).error(f"unrecognized arguments: {' '.join(extra)}")
    if args.command is None:
        parser.print_help()
        return EXIT_OK
    try:
        return int(args.func(args))
    except BipedError as exc:
        return _report_error(str(exc), bool(getattr(args, "json", False)))
    except KeyboardInterrupt:
        journal = getattr(args, "journal", None)
        kept = f"; the finished walks are in {journal}, rerun with it to resume" if journal else ""
        print(f"biped-pin: interrupted{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
