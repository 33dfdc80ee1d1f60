"""The CLI of hybrid (running) gaits: ``optimize --gait-type running`` and ``walk``,
``analyze`` and ``crosscheck`` of a version-3 gait file (stance and flight domains).

Each command wraps one API call: :func:`~biped_pin.collocate_gait`,
:func:`~biped_pin.walking.running.simulate_running`,
:func:`~biped_pin.walking.running.running_poincare` and
:func:`~biped_pin.mujoco.run.mujoco_run`; ``--json`` prints its result's ``to_dict()``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .._io import all_or_nothing
from .._log import PROGRESS_LOG
from ..exceptions import GaitError
from .base import EXIT_FAILED, EXIT_OK, UsageError, output_file, output_folder
from .common import any_robot, emit, load_problem

__all__ = [
    "analyze_run_cmd",
    "crosscheck_run_cmd",
    "is_hybrid_gait_file",
    "optimize_run_cmd",
    "walk_run_cmd",
]


def is_hybrid_gait_file(path: str | None) -> bool:
    """Whether ``path`` names a version-3 (hybrid) gait file; anything else (a missing file, a
    FIFO, a file too large to be a gait, bad JSON) is left to the Bezier gait reader, whose
    errors name what is wrong."""
    if path is None:
        return False
    from ..hzd.hybrid_io import HYBRID_FORMAT_VERSION

    file = Path(path)
    try:
        if not file.is_file() or file.stat().st_size > MAX_GAIT_FILE_BYTES:
            return False
        doc = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        return False
    return isinstance(doc, dict) and doc.get("format_version") == HYBRID_FORMAT_VERSION


def _robot_and_gait(args: argparse.Namespace):
    """The robot (the one named, else the shipped robot the file records, with its motors if
    it records them) and the gait; never silently another robot."""
    from ..hzd.gait_io import robot_mismatch
    from ..hzd.hybrid_io import load_hybrid_gait
    from ..robot.robots import ROBOTS, shipped_robot

    gait = load_hybrid_gait(args.gait)
    model = gait.metadata["model"]  # the reader checks it records name and URDF digest
    named = any(getattr(args, k, None) is not None for k in ("robot", "urdf", "description"))
    if named:
        biped = any_robot(args)
        mismatch = robot_mismatch(gait, biped)
        if mismatch is not None:
            raise UsageError(mismatch)
    else:
        motors = True if model.get("motors") else None
        found = [
            robot
            for robot in (shipped_robot(name, motors=motors) for name in ROBOTS)
            if robot_mismatch(gait, robot) is None
        ]
        if not found:
            raise UsageError(
                f"the gait was designed for a robot of your own (named {model['name']!r}, URDF "
                f"sha256 {model['urdf_sha256'][:12]}...): give its --urdf and --description"
            )
        biped = found[0]
    gait.outputs.check_robot(biped, "the gait file")
    _refuse_walking_options(args)
    return biped, gait


#: Options of walk, analyze and crosscheck that a running gait does not take, and the value
#: each has when not given.
_WALKING_ONLY = (
    ("perturb", None),
    ("kick", None),
    ("u_max", None),
    ("controller", "fl"),
    ("backend", None),
    ("guard", None),
)


def _refuse_walking_options(args: argparse.Namespace) -> None:
    """A running gait runs on its own simulator and controller: the walking options are refused
    by name rather than silently ignored."""
    from ..walking.backends import DEFAULT_BACKEND
    from ..walking.results import SimulationOptions

    given = []
    for name, default in _WALKING_ONLY:
        default = SimulationOptions().guard if name == "guard" else default
        value = getattr(args, name, default)
        if name == "backend" and value in (None, DEFAULT_BACKEND):
            continue
        if value not in (default, [], ()):
            given.append("--" + name.replace("_", "-"))
    terrain = getattr(args, "terrain", None)
    if terrain not in (None, "flat"):
        given.append("--terrain")
    if given:
        raise UsageError(
            f"{', '.join(given)}: a running gait runs on flat ground with its own simulator and "
            "feedback-linearizing controller; these options are the walking gaits'"
        )


def _gait_mu(gait) -> float | None:
    """The friction coefficient the gait was designed (and verified) with, if it records it."""
    mu = (gait.metadata.get("problem") or {}).get("mu")
    return float(mu) if isinstance(mu, (int, float)) and not isinstance(mu, bool) else None


def optimize_run_cmd(args: argparse.Namespace) -> int:
    """``biped-pin optimize --gait-type running``: collocate, verify, write the gait file."""
    from ..hzd.hybrid_gait import collocation_settings_from_toml, shipped_collocation_path
    from ..hzd.hybrid_io import save_hybrid_gait
    from ..walking.run_design import optimize_running_gait

    biped = any_robot(args)
    out = output_file(args.out)  # before any work
    name = getattr(args, "robot", None)
    config = args.config
    if config is None:
        if name is None:
            raise UsageError("give --config PROBLEM.toml for the running gait of your robot")
        config = str(shipped_collocation_path(name, "running"))
    # The file's [problem] with the command line's options on top, and its [collocation].
    problem = load_problem(argparse.Namespace(**{**vars(args), "config": config}))
    settings = collocation_settings_from_toml(config)
    PROGRESS_LOG.info("optimize: running gait by collocation (about 10-30 s)")
    design = optimize_running_gait(biped, problem, settings)
    result = design.collocation
    if design.success:
        save_hybrid_gait(out, design.gait, biped)
    if args.json:
        emit({**design.to_dict(), "gait_file": str(out) if design.success else None})
        return EXIT_OK if design.success else EXIT_FAILED
    g = design.gait
    print(design.message)
    print(
        f"{'success' if design.success else 'FAILED'}; cost {g.cost:.6g} N^2 m s; speed "
        f"{g.speed:.4f} m/s, period {g.period:.4f} s (stance {g.domains[0].duration:.4f} s, "
        f"flight {g.flight_time:.4f} s), step {g.step_length:.4f} m; {result.iterations} "
        f"iterations, {result.solve_time:.1f} s"
    )
    print(
        f"collocation defects {result.max_defect:.1e}; dense re-integration off the nodes by "
        f"{result.reintegration_error:.1e}"
    )
    print(f"wrote {out}" if design.success else "no gait written (not verified)")
    return EXIT_OK if design.success else EXIT_FAILED


def walk_run_cmd(args: argparse.Namespace) -> int:
    """``biped-pin walk --gait running.json``: run it on Pinocchio, write figures and replay."""
    from ..walking.running import simulate_running

    out = output_folder(args.out)
    biped, gait = _robot_and_gait(args)
    PROGRESS_LOG.info("walk: %d running steps on Pinocchio", args.steps)
    # Samples on a grid finer than the replay's frames, so that the replay is smooth.
    mu = _gait_mu(gait)
    run = simulate_running(
        biped, gait, steps=args.steps, sample_step=REPLAY_SAMPLE_STEP, **({"mu": mu} if mu else {})
    )
    files: dict[str, str] = {}
    if not args.json:
        print(run.summary(), flush=True)
    writes = not (args.no_figures and args.no_html)
    if writes and run.samples is not None:
        with all_or_nothing(out, UsageError) as stage:
            _write_run_files(args, biped, gait, run, stage, files)
            files = {k: str(out / Path(v).relative_to(stage)) for k, v in files.items()}
    if args.json:
        emit({**run.to_dict(), "files": files})
    else:
        for name, path in files.items():
            print(f"wrote {name}: {path}")
    return EXIT_OK if run.completed else EXIT_FAILED


def _write_run_files(args, biped, gait, run, stage: Path, files: dict) -> None:
    """The run's figures and replay into ``stage``; their paths into ``files``."""
    if not args.no_figures:
        from ..views.running_plots import save_running_figures

        PROGRESS_LOG.info("walk: the figures")
        for path in save_running_figures(stage, run, gait=gait):
            files[Path(path).stem.replace("_", " ")] = str(path)
    if not args.no_html:
        from ..views.visualization import export_run_html

        PROGRESS_LOG.info("walk: the replay")
        files["replay"] = str(export_run_html(biped, run, stage / "run.html"))


def analyze_run_cmd(args: argparse.Namespace) -> int:
    """``biped-pin analyze --gait running.json``: the full-order Poincare map of the run."""
    from ..walking.run_design import analyze_running

    biped, gait = _robot_and_gait(args)
    PROGRESS_LOG.info("analyze: the running orbit's Poincare map and period update (about 15 s)")
    analysis = analyze_running(biped, gait)
    result = analysis.poincare
    verified = analysis.stable and analysis.update is not None and analysis.update.stable
    if args.json:
        emit(analysis.to_dict())
    elif result is None or analysis.update is None:
        print(f"FAILED: {analysis.message}")
    else:
        moduli = ", ".join(f"{abs(v):.4f}" for v in result.eigenvalues[:4])
        print(
            f"{'stable' if result.stable else 'UNSTABLE'}: largest |eigenvalue| "
            f"{result.spectral_radius:.4f} (the first: {moduli}); fixed point found to "
            f"{result.residual:.1e} in {result.iterations} Newton iterations, "
            f"{result.start_residual:.1e} from the gait's own state"
        )
        print(
            f"orbit: period {result.period:.6f} s (stance {result.stance_time:.6f} s, flight "
            f"{result.flight_time:.6f} s), speed {result.speed:.4f} m/s"
        )
        update = analysis.update
        if update is not None:
            moduli = ", ".join(f"{abs(v):.4f}" for v in update.eigenvalues[:4])
            u = update.update
            print(
                f"with the period update: {'stable' if update.stable else 'UNSTABLE'}: largest "
                f"|eigenvalue| {update.spectral_radius:.4f} (the first: {moduli}); k_i "
                f"{u.integral_gain:.4g} rad/s, k_p {u.proportional_gain:.4g} rad/s"
            )
    return EXIT_OK if verified else EXIT_FAILED


def crosscheck_run_cmd(args: argparse.Namespace) -> int:
    """``biped-pin crosscheck --gait running.json``: the run in MuJoCo against the gait."""
    from ..mujoco.run import mujoco_run, running_options

    biped, gait = _robot_and_gait(args)
    changes = {"timestep": args.timestep}
    mu = args.mu if args.mu is not None else _gait_mu(gait)
    if mu is not None:
        changes["mu"] = mu
    if args.contact_timeconst:
        if len(args.contact_timeconst) != 1:
            raise UsageError("a running cross-check takes one --contact-timeconst")
        changes["contact_timeconst"] = args.contact_timeconst[0]
    if args.dampratio is not None:
        changes["contact_dampratio"] = args.dampratio
    options = running_options(**changes)
    update = None
    if not args.no_period_update:
        from ..walking.run_regulation import design_period_update

        PROGRESS_LOG.info("crosscheck: the period update, from the rigid step map (about 10 s)")
        try:
            design = design_period_update(biped, gait, mu=options.mu)
        except GaitError as exc:  # the gait was checked: this is the rigid analysis failing
            print(f"FAILED: no period update ({exc}); --no-period-update runs without it")
            return EXIT_FAILED
        if not design.stable:  # an outcome of the analysis, not bad input
            if args.json:
                emit(design.to_dict())
            else:
                print(
                    "FAILED: the period update designed for this gait does not close a stable "
                    f"loop (largest |eigenvalue| {design.spectral_radius:.4f}); "
                    "--no-period-update runs without it"
                )
            return EXIT_FAILED
        update = design.update
    PROGRESS_LOG.info("crosscheck: %d running steps in MuJoCo", args.steps)
    run = mujoco_run(biped, gait, steps=args.steps, options=options, update=update)
    if args.json:
        emit(run.to_dict())
    else:
        print(run.summary())
    within = run.completed and run.max_period_deviation <= PERIOD_BAND
    return EXIT_OK if within else EXIT_FAILED


#: A gait file larger than this is not read to find its format version [bytes].
MAX_GAIT_FILE_BYTES = 64 * 2**20
#: The time between the samples of a run the CLI plots and replays [s] (the replay's frames are
#: 1/30 s apart).
REPLAY_SAMPLE_STEP = 1 / 240
#: The running cross-check passes when every MuJoCo step's period is within this fraction of
#: the gait's [-].
PERIOD_BAND = 0.05
