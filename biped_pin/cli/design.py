"""``biped-pin optimize`` (one gait) and ``biped-pin library`` (a gait per speed)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from .._io import all_or_nothing
from ..hzd.gait_io import save_gait
from ..hzd.optimization import IterationReport
from ..walking.design import optimize_gait
from .base import (
    DEFAULT_LIBRARY_SPEEDS,
    EXIT_FAILED,
    EXIT_OK,
    UsageError,
    output_file,
    output_folder,
)
from .common import (
    ACTIVE_MARGIN,
    PROGRESS_WIDTH,
    any_robot,
    emit,
    load_problem,
    robot_warnings,
    run_options,
)

__all__ = ["library_cmd", "optimize_cmd", "speed_range"]


def optimize_cmd(args: argparse.Namespace) -> int:
    """``biped-pin optimize``: design a gait, print its constraints, write the gait file."""
    if args.gait_type == "running":
        from .run import optimize_run_cmd

        return optimize_run_cmd(args)
    biped = any_robot(args)
    problem = load_problem(args)
    robot_warnings(biped, problem)
    out = output_file(args.out)  # before any work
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

    # The bar is for a terminal: piped or captured, stderr keeps to the one-line errors.
    shown = interactive and not (args.json or args.quiet)
    result = optimize_gait(biped, problem, callback=progress if shown else None)
    if shown:  # the bar ends full, whatever the iteration count
        show(1.0, f"done: {result.iterations} iterations, {result.wall_time:.2f} s")
        print(file=sys.stderr)
    if result.success:
        save_gait(out, result.gait, biped)
    if args.json:
        emit({**result.to_dict(), "gait_file": str(out) if result.success else None})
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


def speed_range(text: str) -> np.ndarray:
    """``A:B:STEP`` [m/s] as the speed grid."""
    from ..walking.library import speed_grid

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


def library_cmd(args: argparse.Namespace) -> int:
    """``biped-pin library``: design and verify a gait per speed, write the library file."""
    from ..walking.library import build_library, save_library

    out = output_file(args.out)  # before any work
    figures = output_folder(args.figures, "--figures") if args.figures is not None else None
    run_options(args)  # checked before any work; the progress is added below
    if args.speeds is None:
        name = args.robot or (None if args.description is not None else "three_link")
        if name not in DEFAULT_LIBRARY_SPEEDS:
            raise UsageError("give --speeds LOW:HIGH:STEP for your robot")
        speeds = speed_range(DEFAULT_LIBRARY_SPEEDS[name])
    else:
        speeds = speed_range(args.speeds)
    biped = any_robot(args)
    problem = load_problem(args)
    robot_warnings(biped, problem)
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

    shown = interactive and not (args.json or args.quiet)  # a terminal's, as optimize's
    run = run_options(args, progress=progress if shown else None)
    library = build_library(biped, speeds, problem, steps=args.steps, run=run)
    if shown:
        print(file=sys.stderr)
    files = {"library": str(out)}
    if figures is None:
        save_library(library, out)
    else:  # the figure first, staged: a failure of either leaves neither behind
        from ..views.plots import save_library_figure

        with all_or_nothing(figures, UsageError) as stage:
            figure = save_library_figure(stage, library)
            save_library(library, out)
            files["figure"] = str(figures / Path(figure).relative_to(stage))
    ok = all(e.success for e in library.entries)
    if args.json:
        emit({**library.to_dict(), "files": files})
    else:
        print(library.summary())
        print(f"built in {library.build_time:.1f} s")
        for name, path in files.items():
            print(f"wrote {name}: {path}")
    return EXIT_OK if ok else EXIT_FAILED
