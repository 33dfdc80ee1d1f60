"""``biped-pin analyze``: what :func:`~biped_pin.analyze` gives, printed, and its figures."""

from __future__ import annotations

import argparse
from pathlib import Path

from .._io import all_or_nothing
from .._log import PROGRESS_LOG
from ..walking.analysis import analyze
from .base import EXIT_FAILED, EXIT_OK, UsageError, output_folder
from .common import emit, make_controller, parse_terrain, robot_and_gait, run_options

__all__ = ["analyze_cmd"]


def analyze_cmd(args: argparse.Namespace) -> int:
    """``biped-pin analyze``: :func:`~biped_pin.analyze`, its figures, its summary or JSON."""
    from ..views.plots import save_analysis_figures
    from ..walking.robustness import MAX_STUDY_WALKS
    from .run import is_hybrid_gait_file

    if is_hybrid_gait_file(args.gait):
        from .run import analyze_run_cmd

        return analyze_run_cmd(args)

    if args.basin_points**2 > MAX_STUDY_WALKS:  # before any walk
        raise UsageError(
            f"--basin-points {args.basin_points} makes {args.basin_points**2} walks; at most "
            f"{MAX_STUDY_WALKS} (--basin-points {int(MAX_STUDY_WALKS**0.5)})"
        )
    out = output_folder(args.out)  # before any work; made only when the figures are written
    run = run_options(args)
    if not parse_terrain(args.terrain).flat:  # a periodic orbit needs the same ground every step
        raise UsageError(
            f"analyze --terrain {args.terrain}: the Poincare analysis and the studies here run on "
            "flat ground (walk --terrain walks other ground; the API has terrain_study)"
        )
    biped, gait = robot_and_gait(args)
    controller = make_controller(args, biped, gait)
    result = analyze(
        biped,
        controller,
        steps=args.steps,
        basin_points=args.basin_points,
        guard=args.guard,
        backend=args.backend,
        run=run,
    )
    slope = result.orbit.slope if result.orbit.exists else None
    PROGRESS_LOG.info("analyze: the figures")
    with all_or_nothing(out, UsageError) as stage:  # every figure or none
        figures = save_analysis_figures(stage, result.newton, slope, result.basin)
        files = {k: str(out / Path(v).relative_to(stage)) for k, v in figures.items()}
    if args.json:
        emit({**result.to_dict(), "files": files})
    else:
        print(result.summary())
        for name, path in files.items():
            print(f"wrote {name}: {path}")
    return EXIT_OK if result.stable else EXIT_FAILED
