"""``biped-pin walk`` (simulate, figures, HTML replay) and ``biped-pin view`` (meshcat)."""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from .._io import all_or_nothing
from .._log import PROGRESS_LOG
from ..hzd.zero_dynamics import ZeroDynamics
from ..walking.reports import view_to_dict
from ..walking.simulation import simulate
from .base import EXIT_FAILED, EXIT_OK, UsageError, output_folder
from .common import (
    FIGURE_SPEEDUP,
    emit,
    make_controller,
    parse_kicks,
    robot_and_gait,
    walk_from_orbit,
)

__all__ = ["view_cmd", "walk_cmd"]


def walk_cmd(args: argparse.Namespace) -> int:
    """``biped-pin walk``: simulate, write the figures and the HTML replay."""
    from .run import is_hybrid_gait_file

    if is_hybrid_gait_file(args.gait):
        from .run import walk_run_cmd

        return walk_run_cmd(args)
    out = output_folder(args.out)  # before any work; nothing is made until written
    biped, gait = robot_and_gait(args)  # inputs first: a bad one leaves nothing behind
    controller = make_controller(args, biped, gait)
    kicks = parse_kicks(args.kick, args.steps, biped.nq)
    writes = not (args.no_figures and args.no_html)
    PROGRESS_LOG.info("walk: %d steps on the %s backend", args.steps, args.backend)
    # Nothing to keep but the table: only the touchdowns are recorded (any number of steps).
    walk, x0 = walk_from_orbit(
        args, biped, gait, controller, kicks, "full" if writes else "touchdowns"
    )
    if not args.json:  # the walk's table now: the figures and the replay take longer
        print(walk.summary(), flush=True)
    files: dict[str, str] = {}
    if writes:  # every file together or none, and no folder: a failing figure leaves nothing
        with all_or_nothing(out, UsageError) as stage:
            _write(args, biped, gait, controller, walk, x0, kicks, stage, files)
            files = {k: str(out / Path(v).relative_to(stage)) for k, v in files.items()}
    if args.json:
        emit({**walk.to_dict(), "files": files})
    else:
        if not args.no_figures and not args.perturb and not kicks:
            print(
                f"figures: a start {FIGURE_SPEEDUP:.0%} faster than the orbit converging to it, "
                f"and Newton's method from a touchdown rate {FIGURE_SPEEDUP:.0%} off"
            )
        for name, path in files.items():
            print(f"wrote {name}: {path}")
    return EXIT_OK if walk.completed else EXIT_FAILED


def _write(args, biped, gait, controller, walk, x0, kicks, stage: Path, files: dict) -> None:
    """The walk's figures and its replay into the folder ``stage``; their paths into ``files``."""
    from ..views.plots import save_walk_figures
    from ..views.visualization import export_walk_html
    from ..walking.poincare import poincare_analysis

    if not args.no_figures:
        PROGRESS_LOG.info("walk: the figures")
        orbit = ZeroDynamics(biped, gait).periodic_orbit()
        # On the orbit every step looks the same: the figures then show a start FIGURE_SPEEDUP
        # faster converging to it, and Newton's method from a guess as far off.
        shown = walk
        if not args.perturb and not kicks:
            PROGRESS_LOG.info(
                "walk: figures: a walk from %.0f%% off the orbit", 100 * FIGURE_SPEEDUP
            )
            fast = x0.copy()
            fast[biped.nq :] *= 1.0 + FIGURE_SPEEDUP
            shown = simulate(
                biped, controller, fast, steps=args.steps, guard=args.guard, backend=args.backend
            )
        guess = gait.pre_impact_state((1.0 + FIGURE_SPEEDUP) * orbit.dtheta_minus)
        if walk.completed:
            PROGRESS_LOG.info("walk: figures: the Poincare analysis (Newton from a guess off)")
        poincare = (
            poincare_analysis(
                biped, controller, x_minus=guess, guard=args.guard, backend=args.backend
            )
            if walk.completed
            else None
        )
        PROGRESS_LOG.info("walk: figures: drawing the PNGs")
        figs = save_walk_figures(stage, biped, shown, gait, poincare, orbit.slope, controller.u_max)
        files.update({k: str(v) for k, v in figs.items()})
    if not args.no_html:
        PROGRESS_LOG.info("walk: the HTML replay at %d frames per second", args.fps)
        files["replay"] = str(export_walk_html(biped, walk, stage / "walk.html", fps=args.fps))


def view_cmd(args: argparse.Namespace) -> int:
    """``biped-pin view``: play the walk in the live meshcat viewer."""
    import time

    from ..views.visualization import close_visualizer, view_walk

    biped, gait = robot_and_gait(args)
    controller = make_controller(args, biped, gait)
    walk, _ = walk_from_orbit(
        args, biped, gait, controller, parse_kicks(args.kick, args.steps, biped.nq)
    )

    def stop(signum, frame):  # SIGTERM, SIGHUP: end like Ctrl+C, so the server is stopped
        raise KeyboardInterrupt

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, stop)
    viz = view_walk(biped, walk, fps=args.fps, open_browser=not args.no_browser)
    url = viz.viewer.url()
    if args.json:
        emit(view_to_dict(walk, url))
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
