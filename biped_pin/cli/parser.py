"""The argument parser of ``biped-pin``: every subcommand, its options and its function."""

from __future__ import annotations

import argparse
import functools
import math

from .._version import __version__
from ..hzd.gait import MAX_BEZIER_ORDER
from ..hzd.optimization import OBJECTIVES
from ..hzd.problem import MAX_ITERATIONS
from ..hzd.solvers import SOLVERS
from ..mujoco.model import (
    DEFAULT_DAMPRATIO,
    DEFAULT_IMPEDANCE,
    DEFAULT_TIMESTEP,
    MUJOCO_IMPEDANCE,
)
from ..mujoco.sweep import DEFAULT_TIME_CONSTANTS
from ..robot.robots import ROBOTS
from ..walking.backends import BACKENDS, DEFAULT_BACKEND
from ..walking.controller import DEFAULT_EPSILON, DEFAULT_KD, DEFAULT_KP
from ..walking.pd import DEFAULT_PD_KD, DEFAULT_PD_KP
from ..walking.results import MAX_STEPS
from ..walking.simulation import SimulationOptions
from .analyze import analyze_cmd
from .common import (
    CONTROLLERS,
    DEFAULT_ANALYZE_OUT,
    DEFAULT_CROSSCHECK_OUT,
    DEFAULT_LIBRARY_OUT,
    DEFAULT_LIBRARY_SPEEDS,
    DEFAULT_OUT,
    Parser,
)
from .crosscheck import crosscheck_cmd
from .design import library_cmd, optimize_cmd
from .info import info_cmd, seed_cmd
from .walk import view_cmd, walk_cmd

__all__ = ["build_parser"]


def add_problem_options(p: argparse.ArgumentParser) -> None:
    """The gait problem's options of optimize and library (over ``--config``)."""
    p.add_argument(
        "--config", help="TOML file with GaitProblem fields (optionally under [problem])"
    )
    p.add_argument(
        "--order", type=Ranged(1, MAX_BEZIER_ORDER, integer=True), help="Bezier order M (default 4)"
    )
    p.add_argument("--objective", choices=OBJECTIVES, help="cost (default torque_squared)")
    p.add_argument("--solver", choices=tuple(SOLVERS), help="solver (default ipopt)")
    p.add_argument(
        "--max-slope",
        type=Ranged(0.0, 10.0, open_low=True),
        help="stability margin on |slope| (default 0.8)",
    )
    p.add_argument("--mu", type=FRICTION, help="friction coefficient (default 0.6)")
    p.add_argument("--max-torque", type=TORQUE, help="torque limit [N m] (default: the URDF's)")
    p.add_argument(
        "--max-iterations",
        type=Ranged(1, MAX_ITERATIONS, integer=True),
        help="solver iteration limit (default 500)",
    )


def add_common(
    p: argparse.ArgumentParser, gait: bool = True, control: bool = True, any_robot: bool = False
) -> None:
    """The options most subcommands share: the robot, ``--json``, the gait, the controller."""
    if any_robot:
        p.add_argument(
            "--robot", choices=ROBOTS, default=None, help="a shipped robot (default three_link)"
        )
        p.add_argument("--urdf", help="URDF of your robot (needs --description)")
        p.add_argument(
            "--description",
            help="TOML robot description beside your URDF (copy a shipped one: "
            "biped_pin/data/rabbit.toml)",
        )
        p.add_argument(
            "--motors",
            action="store_true",
            help="use the robot's motor model (its description's [motors] table: gear ratios, "
            "rotor inertias; RABBIT's published drive for --robot rabbit)",
        )
    else:
        p.add_argument(
            "--urdf", help="URDF of a 3-link biped (needs --description; default: the shipped one)"
        )
        p.add_argument(
            "--description",
            help="its TOML description, in the report's coordinates q1, q2, q3 (copy "
            "biped_pin/data/three_link_biped.toml)",
        )
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    if gait:
        p.add_argument("--gait", help="gait JSON file (default: the shipped optimal gait)")
    if control:
        p.add_argument(
            "--backend",
            choices=BACKENDS,
            default=DEFAULT_BACKEND,
            help="simulator: scipy (the default: SciPy's integrator, the dynamics compiled per "
            "robot shape where they can be, a few seconds the first time), pinocchio (the "
            "reference: Pinocchio in every sample) or numba (all compiled, ~170x the reference "
            "once compiled; the first use compiles it for minutes, then it is cached)",
        )
        add_controller(p)
        add_gains(p)
        add_pd_gains(p)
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


def add_controller(p: argparse.ArgumentParser) -> None:
    """--controller fl|clf-qp|pd."""
    p.add_argument(
        "--controller",
        choices=CONTROLLERS,
        default="fl",
        help="fl: feedback linearization (default); clf-qp: the CLF-QP under the URDF's "
        "torque limits (or --u-max) and the stance foot's friction cone; pd: joint-space PD "
        "tracking the gait",
    )


def add_pd_gains(p: argparse.ArgumentParser) -> None:
    """--pd-kp and --pd-kd: the joint PD controller's gains."""
    p.add_argument(
        "--pd-kp",
        type=GAIN,
        default=DEFAULT_PD_KP,
        help=f"--controller pd: stiffness [N m/rad] (default {DEFAULT_PD_KP:g})",
    )
    p.add_argument(
        "--pd-kd",
        type=GAIN,
        default=DEFAULT_PD_KD,
        help=f"--controller pd: damping [N m s/rad] (default {DEFAULT_PD_KD:g})",
    )


def add_gains(p: argparse.ArgumentParser) -> None:
    """--kp, --kd, --epsilon and --u-max: the controller's gains and torque limit."""
    p.add_argument(
        "--kp", type=GAIN, default=DEFAULT_KP, help=f"proportional gain (default {DEFAULT_KP})"
    )
    p.add_argument(
        "--kd", type=GAIN, default=DEFAULT_KD, help=f"derivative gain (default {DEFAULT_KD})"
    )
    p.add_argument(
        "--epsilon",
        type=Ranged(0.0, 10.0, "s", open_low=True),
        default=DEFAULT_EPSILON,
        help=f"time scale eps [s] (default {DEFAULT_EPSILON})",
    )
    p.add_argument(
        "--u-max",
        type=TORQUE,
        default=None,
        help="torque limit [N m] (default: none; the CLF-QP takes the URDF's)",
    )


class Ranged:
    """An argparse type: a number in a documented range, checked before any work.

    Args:
        low: the smallest value allowed.
        high: the largest value allowed.
        unit: the unit, for the message and the help.
        integer: an integer (else a finite float).
        open_low: ``low`` itself is not allowed (a positive quantity).
    """

    def __init__(
        self, low: float, high: float, unit: str = "", integer: bool = False, open_low=False
    ) -> None:
        self.low, self.high, self.unit, self.integer, self.open_low = (
            low,
            high,
            unit,
            integer,
            open_low,
        )
        self.__name__ = "integer" if integer else "number"  # argparse names the type by it

    def describe(self) -> str:
        """The range in words (the help appends it)."""
        unit = f" {self.unit}" if self.unit else ""
        return f"{'(' if self.open_low else '['}{self.low:g}, {self.high:g}]{unit}"

    def __call__(self, text: str) -> float:
        try:
            value = int(text) if self.integer else float(text)
        except ValueError:
            value = math.nan
        above = value > self.low if self.open_low else value >= self.low
        if not (math.isfinite(value) and above and value <= self.high):
            kind = "an integer" if self.integer else "a number"
            raise argparse.ArgumentTypeError(f"must be {kind} in {self.describe()}, got {text!r}")
        return value


#: The ranges of the numeric options (documented in each option's help).
GAIN = Ranged(0.0, 1e6)  # kp [1/s^2], kd [1/s]; PD gains [N m/rad], [N m s/rad]
TORQUE = Ranged(0.0, 1e5, "N m", open_low=True)
FRICTION = Ranged(0.0, 10.0, open_low=True)
SPEED = Ranged(0.0, 10.0, "m/s", open_low=True)
WALK_STEPS = Ranged(1, MAX_STEPS, integer=True)
STUDY_STEPS = Ranged(2, MAX_STEPS, integer=True)
MUJOCO_STEPS = Ranged(1, 1000, integer=True)  # a MuJoCo walk ticks every time step
FPS = Ranged(1, 240, integer=True)
WORKERS = Ranged(1, 1024, integer=True)
MUJOCO_TIMESTEP = Ranged(1e-5, 1e-2, "s")
TIME_CONSTANT = Ranged(1e-4, 1.0, "s")
DAMPING_RATIO = Ranged(0.0, 100.0, open_low=True)


def int_at_least(minimum: int):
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


def nonnegative_seconds(text: str) -> float:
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


positive_int = int_at_least(1)


nonnegative_int = int_at_least(0)


def add_walk_options(p: argparse.ArgumentParser, steps: int = 10) -> None:
    """The walk of ``walk`` and ``view``: steps, perturbation, kicks, frames per second."""
    p.add_argument(
        "--steps", type=WALK_STEPS, default=steps, help=f"steps to walk (default {steps})"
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
        "--fps", type=FPS, default=30, help="frames per second of the replay (default 30)"
    )


def add_spread(p: argparse.ArgumentParser) -> None:
    """--workers, --scheduler and --journal: where the many walks run, and their journal."""
    p.add_argument("--workers", type=WORKERS, default=None, help="processes (default: all cores)")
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
    parser = Parser(
        prog="biped-pin",
        description="HZD walking for planar bipeds on Pinocchio.",
        json_errors=json_errors,
    )
    parser.add_argument("--version", action="version", version=f"biped-pin {__version__}")
    sub = parser.add_subparsers(
        dest="command",
        metavar="COMMAND",
        parser_class=functools.partial(Parser, json_errors=json_errors),
    )

    walk = sub.add_parser(
        "walk", help="simulate a gait, write figures and an HTML replay (the main job)"
    )
    add_common(walk, any_robot=True)
    add_walk_options(walk)
    walk.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    walk.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    walk.add_argument("--no-html", action="store_true", help="skip the HTML replay")
    walk.set_defaults(func=walk_cmd)

    opt = sub.add_parser("optimize", help="design an energy-optimal, impact-invariant gait")
    add_common(opt, gait=False, control=False, any_robot=True)
    add_problem_options(opt)
    opt.add_argument("--target-speed", type=SPEED, help="walking speed [m/s]")
    opt.add_argument("--out", default="gait.json", help="gait file to write (default gait.json)")
    opt.set_defaults(func=optimize_cmd)

    ana = sub.add_parser("analyze", help="restricted and full-order Poincare analysis, robustness")
    add_common(ana, any_robot=True)
    ana.add_argument(
        "--steps", type=STUDY_STEPS, default=15, help="steps per robustness walk (default 15)"
    )
    ana.add_argument(
        "--basin-points",
        type=nonnegative_int,
        default=7,
        help="grid points per basin axis (0: skip)",
    )
    add_spread(ana)
    ana.add_argument(
        "--out", default=DEFAULT_ANALYZE_OUT, help=f"figures folder (default {DEFAULT_ANALYZE_OUT})"
    )
    ana.set_defaults(func=analyze_cmd)

    lib = sub.add_parser(
        "library", help="a family of verified optimal gaits over a speed range (gait library)"
    )
    add_common(lib, gait=False, control=False, any_robot=True)
    add_problem_options(lib)
    defaults = ", ".join(f"{k} {v}" for k, v in DEFAULT_LIBRARY_SPEEDS.items())
    lib.add_argument(
        "--speeds",
        metavar="LOW:HIGH:STEP",
        help=f"target speeds [m/s], at most 200 (default: {defaults}: every speed each robot "
        "verifies at)",
    )
    lib.add_argument(
        "--steps",
        type=WALK_STEPS,
        default=20,
        help="steps of each verification walk (default 20)",
    )
    add_spread(lib)
    lib.add_argument(
        "--out",
        default=DEFAULT_LIBRARY_OUT,
        help=f"library file to write (default {DEFAULT_LIBRARY_OUT})",
    )
    lib.add_argument("--figures", metavar="DIR", help="also write library.png into this folder")
    lib.set_defaults(func=library_cmd)

    view = sub.add_parser("view", help="play the walk in the live meshcat viewer")
    add_common(view, any_robot=True)
    add_walk_options(view)
    view.add_argument("--no-browser", action="store_true", help="print the viewer URL only")
    view.add_argument(
        "--hold",
        type=nonnegative_seconds,
        default=None,
        help="seconds to keep the viewer (default: until Ctrl+C)",
    )
    view.set_defaults(func=view_cmd)

    seed = sub.add_parser(
        "seed", help="the report's gait and its 10 steps, and what is wrong with them"
    )
    add_common(seed, gait=False, control=False)
    seed.add_argument(
        "--steps", type=WALK_STEPS, default=10, help="steps to reproduce (default 10)"
    )
    seed.set_defaults(func=seed_cmd)

    cross = sub.add_parser(
        "crosscheck",
        help="walk the gait in MuJoCo (soft, frictional contact) beside the rigid prediction",
    )
    add_common(cross, control=False, any_robot=True)
    add_controller(cross)
    add_gains(cross)
    add_pd_gains(cross)
    cross.add_argument(
        "--backend",
        choices=BACKENDS,
        default=DEFAULT_BACKEND,
        help="the controller at every tick and the rigid walk: scipy (the default) or pinocchio "
        "(the controller's own law; the rigid walk on the default or the reference path) or "
        "numba (compiled: the same law, 1.3-1.7x faster walks; the first use compiles it)",
    )
    cross.add_argument(
        "--contact-timeconst",
        type=TIME_CONSTANT,
        nargs="+",
        metavar="T",
        help="contact time constants [s] of the sweep (default "
        f"{' '.join(f'{t:g}' for t in DEFAULT_TIME_CONSTANTS)})",
    )
    cross.add_argument(
        "--steps", type=MUJOCO_STEPS, default=10, help="steps of each walk (default 10)"
    )
    cross.add_argument(
        "--timestep",
        type=MUJOCO_TIMESTEP,
        default=DEFAULT_TIMESTEP,
        help=f"MuJoCo time step [s] (default {DEFAULT_TIMESTEP:g})",
    )
    cross.add_argument(
        "--mu",
        type=FRICTION,
        default=SimulationOptions.mu,
        help=f"friction coefficient (default {SimulationOptions.mu:g})",
    )
    cross.add_argument(
        "--dampratio",
        type=DAMPING_RATIO,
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
    cross.set_defaults(func=crosscheck_cmd)

    info = sub.add_parser("info", help="print the model, its mass matrix and a sample impact")
    add_common(info, gait=False, control=False, any_robot=True)
    info.add_argument(
        "--html", metavar="FILE", help="also write the robot in its sample posture as a web page"
    )
    info.set_defaults(func=info_cmd)
    for command in (walk, opt, ana, lib, view, seed, cross, info):
        for action in command._actions:  # argparse's list of options (no public form)
            if isinstance(action.type, Ranged) and action.help:
                action.help += f"; range {action.type.describe()}"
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
