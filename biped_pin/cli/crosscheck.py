"""``biped-pin crosscheck``: the gait in MuJoCo (soft, frictional contact) against the rigid
prediction."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from .._io import all_or_nothing
from .._log import PROGRESS_LOG
from ..mujoco.sweep import DEFAULT_TIME_CONSTANTS
from ..walking.results import SimulationOptions
from .base import EXIT_FAILED, EXIT_OK, UsageError, output_folder
from .common import emit, make_controller, robot_and_gait, vector

__all__ = ["crosscheck_cmd"]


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
    """--impedance: ``DMIN,DMAX,WIDTH`` (MuJoCo's solimp)."""
    return tuple(vector(text, 3, "--impedance"))  # type: ignore[return-value]


def crosscheck_cmd(args: argparse.Namespace) -> int:
    """``biped-pin crosscheck``: walk the gait in MuJoCo beside the rigid prediction."""
    from ..mujoco import MujocoOptions, crosscheck, export_crosscheck_html, plot_crosscheck
    from .run import is_hybrid_gait_file

    if is_hybrid_gait_file(args.gait):
        from .run import crosscheck_run_cmd

        return crosscheck_run_cmd(args)

    if args.no_period_update:
        raise UsageError("--no-period-update: the option of a running gait's cross-check")
    out = output_folder(args.out)  # before any work; made only when something is written
    biped, gait = robot_and_gait(args)  # inputs first: a bad one leaves nothing behind
    controller = make_controller(args, biped, gait)
    fields: dict[str, Any] = {
        "timestep": args.timestep,
        "mu": args.mu if args.mu is not None else SimulationOptions.mu,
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
    check = crosscheck(biped, controller, times, args.steps, options, backend=args.backend)
    files: dict[str, str] = {}
    if not (args.no_figures and args.no_html):
        with all_or_nothing(out, UsageError) as stage:  # every file or none
            if not args.no_figures:
                PROGRESS_LOG.info("crosscheck: the figure")
                files["figure"] = str(plot_crosscheck(check, stage / "crosscheck.png"))
            if not args.no_html:
                PROGRESS_LOG.info("crosscheck: the replays (each walk's frames)")
                pages = export_crosscheck_html(biped, controller, check, stage)
                files.update({k: str(v) for k, v in pages.items()})
            files = {k: str(out / Path(v).relative_to(stage)) for k, v in files.items()}
    if args.json:
        emit({**check.to_dict(), "files": files})
    else:
        print(check.points[0].walk.check.summary())
        print(check.table())
        print()
        print(check.steps_table())
        for name, path in files.items():
            print(f"wrote {name}: {path}")
    return EXIT_OK if check.completed else EXIT_FAILED
