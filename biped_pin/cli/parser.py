"""The argument parser of ``biped-pin``: every subcommand, its options and its function."""

from __future__ import annotations

import argparse
import functools
import importlib
import math

from .._version import __version__
from ..hzd.gait import MAX_BEZIER_ORDER
from ..walking.backends import BACKENDS, DEFAULT_BACKEND
from ..walking.results import MAX_STEPS, SimulationOptions
from .base import (
    CONTROLLERS,
    DEFAULT_ANALYZE_OUT,
    DEFAULT_CROSSCHECK_OUT,
    DEFAULT_LIBRARY_OUT,
    DEFAULT_LIBRARY_SPEEDS,
    DEFAULT_OUT,
    Parser,
)

# The parser is built from light modules only: ``biped-pin --help`` must not load Pinocchio,
# numba, CasADi or MuJoCo. The defaults that live beside the dynamics are imported inside the
# builder of the options that show them, and a command's module only when it runs.

__all__ = ["ALL", "COMMANDS", "build_parser", "command_of"]


def add_problem_options(p: argparse.ArgumentParser) -> None:
    """The gait problem's options of optimize and library (over ``--config``)."""
    from ..hzd.problem import MAX_ITERATIONS, OBJECTIVES, SOLVERS

    p.add_argument(
        "--config", help="TOML file with GaitProblem fields (optionally under [problem])"
    )
    p.add_argument(
        "--order", type=Ranged(1, MAX_BEZIER_ORDER, integer=True), help="Bezier order M (default 4)"
    )
    p.add_argument("--objective", choices=OBJECTIVES, help="cost (default torque_squared)")
    p.add_argument("--solver", choices=SOLVERS, help="solver (default ipopt)")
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
    from ..robot.robots import ROBOTS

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
            "robot shape where they can be; the first walk compiles them, 20-50 s, then they "
            "are cached), pinocchio (the "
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
    from ..walking.pd import DEFAULT_PD_KD, DEFAULT_PD_KP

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
    from ..walking.controller import DEFAULT_EPSILON, DEFAULT_KD, DEFAULT_KP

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
        metavar="X1,...,X2n",
        help="offset of the initial post-impact state: the robot's n coordinates [rad], then "
        "their n rates [rad/s] (6 numbers for the 3-link biped, 10 for RABBIT)",
    )
    p.add_argument(
        "--kick",
        action="append",
        metavar="STEP:DQ1,...,DQn",
        help="velocity kick after step STEP's impact: n rates [rad/s], one per coordinate "
        "(repeatable)",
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


def _walk(p: argparse.ArgumentParser) -> None:
    """The options of ``walk``."""
    add_common(p, any_robot=True)
    add_walk_options(p)
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-html", action="store_true", help="skip the HTML replay")


def _optimize(p: argparse.ArgumentParser) -> None:
    """The options of ``optimize``."""
    add_common(p, gait=False, control=False, any_robot=True)
    add_problem_options(p)
    p.add_argument("--target-speed", type=SPEED, help="walking (or running) speed [m/s]")
    p.add_argument(
        "--gait-type",
        choices=("walking", "running"),
        default="walking",
        help="walking (the reduced-order design, the default) or running (stance and flight, "
        "by full-order collocation; the shipped robots' running problem unless --config)",
    )
    p.add_argument("--out", default="gait.json", help="gait file to write (default gait.json)")


def _analyze(p: argparse.ArgumentParser) -> None:
    """The options of ``analyze``."""
    add_common(p, any_robot=True)
    p.add_argument(
        "--steps", type=STUDY_STEPS, default=15, help="steps per robustness walk (default 15)"
    )
    p.add_argument(
        "--basin-points",
        type=nonnegative_int,
        default=7,
        help="grid points per basin axis (0: skip)",
    )
    add_spread(p)
    p.add_argument(
        "--out", default=DEFAULT_ANALYZE_OUT, help=f"figures folder (default {DEFAULT_ANALYZE_OUT})"
    )


def _library(p: argparse.ArgumentParser) -> None:
    """The options of ``library``."""
    add_common(p, gait=False, control=False, any_robot=True)
    add_problem_options(p)
    defaults = ", ".join(f"{k} {v}" for k, v in DEFAULT_LIBRARY_SPEEDS.items())
    p.add_argument(
        "--speeds",
        metavar="LOW:HIGH:STEP",
        help=f"target speeds [m/s], at most 200 (default: {defaults}: every speed each robot "
        "verifies at)",
    )
    p.add_argument(
        "--steps",
        type=WALK_STEPS,
        default=20,
        help="steps of each verification walk (default 20)",
    )
    add_spread(p)
    p.add_argument(
        "--out",
        default=DEFAULT_LIBRARY_OUT,
        help=f"library file to write (default {DEFAULT_LIBRARY_OUT})",
    )
    p.add_argument("--figures", metavar="DIR", help="also write library.png into this folder")


def _view(p: argparse.ArgumentParser) -> None:
    """The options of ``view``."""
    add_common(p, any_robot=True)
    add_walk_options(p)
    p.add_argument("--no-browser", action="store_true", help="print the viewer URL only")
    p.add_argument(
        "--hold",
        type=nonnegative_seconds,
        default=None,
        help="seconds to keep the viewer (default: until Ctrl+C)",
    )


def _seed(p: argparse.ArgumentParser) -> None:
    """The options of ``seed``."""
    add_common(p, gait=False, control=False)
    p.add_argument("--steps", type=WALK_STEPS, default=10, help="steps to reproduce (default 10)")


def _crosscheck(p: argparse.ArgumentParser) -> None:
    """The options of ``crosscheck``."""
    from ..mujoco.model import (
        DEFAULT_DAMPRATIO,
        DEFAULT_IMPEDANCE,
        DEFAULT_TIMESTEP,
        MUJOCO_IMPEDANCE,
    )
    from ..mujoco.sweep import DEFAULT_TIME_CONSTANTS

    add_common(p, control=False, any_robot=True)
    add_controller(p)
    add_gains(p)
    add_pd_gains(p)
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default=DEFAULT_BACKEND,
        help="the controller at every tick and the rigid walk: scipy (the default) or pinocchio "
        "(the controller's own law; the rigid walk on the default or the reference path) or "
        "numba (compiled: the same law, 1.3-1.7x faster walks; the first use compiles it)",
    )
    p.add_argument(
        "--contact-timeconst",
        type=TIME_CONSTANT,
        nargs="+",
        metavar="T",
        help="contact time constants [s] of the sweep (default "
        f"{' '.join(f'{t:g}' for t in DEFAULT_TIME_CONSTANTS)})",
    )
    p.add_argument("--steps", type=MUJOCO_STEPS, default=10, help="steps of each walk (default 10)")
    p.add_argument(
        "--no-period-update",
        action="store_true",
        help="a running gait: no event-based update of the touchdown posture between steps "
        "(the soft contact's period drift shows)",
    )
    p.add_argument(
        "--timestep",
        type=MUJOCO_TIMESTEP,
        default=DEFAULT_TIMESTEP,
        help=f"MuJoCo time step [s] (default {DEFAULT_TIMESTEP:g})",
    )
    p.add_argument(
        "--mu",
        type=FRICTION,
        default=None,
        help=f"friction coefficient (default {SimulationOptions.mu:g}; a running gait's: 0.7)",
    )
    p.add_argument(
        "--dampratio",
        type=DAMPING_RATIO,
        default=None,
        help=f"contact damping ratio (default {DEFAULT_DAMPRATIO:g})",
    )
    p.add_argument(
        "--impedance",
        metavar="DMIN,DMAX,WIDTH",
        help="contact impedance (MuJoCo's solimp; default "
        f"{','.join(f'{v:g}' for v in DEFAULT_IMPEDANCE)}; MuJoCo's own is "
        f"{','.join(f'{v:g}' for v in MUJOCO_IMPEDANCE)})",
    )
    p.add_argument(
        "--retraction-band",
        default="auto",
        metavar="auto|none|LOW:HIGH",
        help="phases where the swing foot does not collide (default auto: 0.4:0.6 for straight "
        "legs, none for legs with knees)",
    )
    p.add_argument(
        "--out",
        default=DEFAULT_CROSSCHECK_OUT,
        help=f"output folder (default {DEFAULT_CROSSCHECK_OUT})",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    p.add_argument("--no-html", action="store_true", help="skip the HTML replays")


def _info(p: argparse.ArgumentParser) -> None:
    """The options of ``info``."""
    add_common(p, gait=False, control=False, any_robot=True)
    p.add_argument(
        "--html", metavar="FILE", help="also write the robot in its sample posture as a web page"
    )


#: Every subcommand: its one-line help, the builder of its options, and the module and function
#: (under :mod:`biped_pin.cli`) that run it.
COMMANDS: dict[str, tuple[str, object, str, str]] = {
    "walk": (
        "simulate a gait, write figures and an HTML replay (the main job)",
        _walk,
        "walk",
        "walk_cmd",
    ),
    "optimize": (
        "design an energy-optimal, impact-invariant gait",
        _optimize,
        "design",
        "optimize_cmd",
    ),
    "analyze": (
        "restricted and full-order Poincare analysis, robustness",
        _analyze,
        "analyze",
        "analyze_cmd",
    ),
    "library": (
        "a family of verified optimal gaits over a speed range (gait library)",
        _library,
        "design",
        "library_cmd",
    ),
    "view": (
        "play the walk in the live meshcat viewer",
        _view,
        "walk",
        "view_cmd",
    ),
    "seed": (
        "the report's gait and its 10 steps, and what is wrong with them",
        _seed,
        "info",
        "seed_cmd",
    ),
    "crosscheck": (
        "walk the gait in MuJoCo (soft, frictional contact) beside the rigid prediction",
        _crosscheck,
        "crosscheck",
        "crosscheck_cmd",
    ),
    "info": (
        "print the model, its mass matrix and a sample impact",
        _info,
        "info",
        "info_cmd",
    ),
}

#: ``build_parser(command=ALL)`` builds every subcommand's options.
ALL = "*"


def _runner(module: str, function: str):
    """The command's function, imported when the command runs (not when the parser is built)."""

    def run(args: argparse.Namespace) -> int:
        return getattr(importlib.import_module(f"biped_pin.cli.{module}"), function)(args)

    run.__name__ = function
    return run


def build_parser(json_errors: bool = False, command: str = ALL) -> argparse.ArgumentParser:
    """The argument parser of ``biped-pin``.

    Args:
        json_errors: usage errors also as JSON on stdout.
        command: the subcommand whose options to build (:data:`ALL`: every one); the others
            get only their name and help, which is all ``biped-pin --help`` shows, so that it
            imports none of the dynamics.
    """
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
    commands = {}
    for name, (help_text, options, module, function) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text)
        if command in (ALL, name):
            options(p)
            p.add_argument(
                "--quiet",
                action="store_true",
                help="no progress lines (compiles, stages) on a terminal's stderr",
            )
            p.set_defaults(func=_runner(module, function))
            for action in p._actions:  # argparse's list of options (no public form)
                if isinstance(action.type, Ranged) and action.help:
                    action.help += f"; range {action.type.describe()}"
        commands[name] = p
    parser.commands = commands  # type: ignore[attr-defined]
    return parser


def command_of(argv: list[str]) -> str:
    """The subcommand an argument list runs (its first word that is not an option), or ``""``
    when it names none (only top-level options, or a word argparse then reports as unknown):
    no subcommand's options are needed then."""
    for word in argv:
        if not word.startswith("-"):
            return word if word in COMMANDS else ""
    return ""
