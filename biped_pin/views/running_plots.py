"""Matplotlib figures of a run (:func:`~biped_pin.walking.running.simulate_running`): the
domains' phases, the ground reaction with its flight gaps and the friction cone, and the
centre of mass's path with its flight arcs.

Every ``plot_running_*`` helper draws into a given ``matplotlib.axes.Axes`` from the run's
dense :class:`~biped_pin.walking.running.RunSamples` and returns it; :func:`save_running_figures`
writes them as PNG files (atomically, :func:`~biped_pin.views.plots.save_figure`). In plots
against time every flight is shaded. Colours follow the URDF: the leg that starts as stance leg
blue, the other orange.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ..exceptions import ParameterError
from .plots import LEG_COLORS, PlotError, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..hzd.hybrid_gait import HybridGait
    from ..walking.running import RunResult, RunSamples

__all__ = [
    "RUNNING_FIGURES",
    "plot_running_com_path",
    "plot_running_ground_reaction",
    "plot_running_phase",
    "save_running_figures",
]

#: The figures :func:`save_running_figures` writes (file name without ``.png``); the phase
#: figure needs the gait.
RUNNING_FIGURES = ("running_phase", "running_ground_reaction", "running_com_path")
STANCE_COLOR = "tab:blue"
FLIGHT_COLOR = "tab:red"
_FLIGHT_SHADE = {"color": "tab:red", "alpha": 0.12, "lw": 0, "zorder": 0}
DOMAIN_NAMES = ("stance", "flight")


def _samples(run: object) -> RunSamples:
    """The run's samples, checked: a RunResult recorded with at least one sample."""
    from ..walking.running import RunResult

    if not isinstance(run, RunResult):
        raise ParameterError(f"run must be a RunResult, got {type(run).__name__}")
    if run.samples is None:
        raise ParameterError(
            "the run was simulated with record=False and keeps no samples to plot: simulate it "
            "with record=True"
        )
    if len(run.samples.t) == 0:
        raise ParameterError("the run has no samples to plot")
    return run.samples


def _running_gait(gait: object, what: str) -> HybridGait:
    from ..hzd.hybrid_gait import check_running_gait  # CasADi loads only when a gait is drawn

    return check_running_gait(gait, what)


def _shade_flights(ax: Axes, samples: RunSamples) -> None:
    """Shade every flight's time span (one legend entry for them all)."""
    first = True
    for a, b, _, domain in samples.segments():
        if domain == 1:
            ax.axvspan(
                samples.t[a], samples.t[b - 1], **_FLIGHT_SHADE, label="flight" if first else None
            )
            first = False


def plot_running_phase(ax: Axes, run: RunResult, gait: HybridGait) -> Axes:
    """Each domain's phase against time, flights shaded.

    In stance the phase is the controller's ``s = (theta(q) - theta_start) / (theta_end -
    theta_start)`` [-] with ``theta(q) = c . q + c0`` the gait's phase variable; in flight it is
    ``t_flight / T`` [-], T the gait's flight duration [s] (past 1 the outputs hold the
    touchdown posture). Each domain starts at 0.

    Args:
        ax: the axes to draw into.
        run: the run (recorded).
        gait: the running gait it ran.

    Returns:
        ``ax``.

    Raises:
        ParameterError: for a run that is not a RunResult or has no samples.
        GaitError: for a gait that is not a running gait.
    """
    samples = _samples(run)
    gait = _running_gait(gait, "plot_running_phase")
    stance, flight = gait.domains
    c = np.array(gait.outputs.c, dtype=float)
    theta = samples.q @ c + float(gait.outputs.phase_offset)
    s_stance = (theta - stance.theta_start) / (stance.theta_end - stance.theta_start)
    labels = {0: "stance: $s = (\\theta - \\theta^+)/(\\theta^- - \\theta^+)$", 1: "flight: $t/T$"}
    for a, b, _, domain in samples.segments():
        t = samples.t[a:b]
        s = s_stance[a:b] if domain == 0 else (t - t[0]) / flight.duration
        color = STANCE_COLOR if domain == 0 else FLIGHT_COLOR
        ax.plot(t, s, color=color, lw=1.4, label=labels.pop(domain, None))
    _shade_flights(ax, samples)
    ax.axhline(1.0, color="0.6", lw=0.6, ls="--", zorder=0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("phase [-]")
    ax.set_title(f"Phase of each domain (flight T = {flight.duration:.3g} s)")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_running_ground_reaction(ax: Axes, run: RunResult, mu: float | None = None) -> Axes:
    """The stance foot's F_N and F_T [N] against time with the friction cone ``+-mu F_N``;
    in flight both are zero (the shaded gaps).

    Args:
        ax: the axes to draw into.
        run: the run (recorded).
        mu: the friction coefficient [-] of the cone (None:
            :data:`~biped_pin.walking.running.DEFAULT_MU`, the simulation's default).

    Returns:
        ``ax``.

    Raises:
        ParameterError: for a run that is not a RunResult or has no samples, or a bad mu.
    """
    from .._validation import positive
    from ..walking.running import DEFAULT_MU

    samples = _samples(run)
    mu = DEFAULT_MU if mu is None else positive(mu, "mu", "(friction coefficient)")
    t, f = samples.t, samples.grf
    ax.plot(t, f[:, 1], color="tab:purple", lw=1.3, label="$F_N$")
    ax.plot(t, f[:, 0], color="tab:brown", lw=1.3, label="$F_T$")
    cone = mu * f[:, 1]
    ax.plot(t, cone, color="tab:red", lw=0.8, ls="--", label=rf"$\pm\mu F_N$ ($\mu$ = {mu:g})")
    ax.plot(t, -cone, color="tab:red", lw=0.8, ls="--")
    _shade_flights(ax, samples)
    ax.axhline(0.0, color="0.5", lw=0.6, zorder=0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.set_title("Ground reaction on the stance foot (zero in flight)")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_running_com_path(ax: Axes, run: RunResult) -> Axes:
    """The centre of mass's path, z against x in the world [m], its flight arcs marked, and
    the feet's touchdown points (at the foot of the axes, in the leg's colour).

    Args:
        ax: the axes to draw into.
        run: the run (recorded).

    Returns:
        ``ax``.

    Raises:
        ParameterError: for a run that is not a RunResult or has no samples.
    """
    samples = _samples(run)
    com = samples.com
    labels = {0: "stance", 1: "flight"}
    lift_label, legs_labelled = "lift-off", set()
    bottom = ax.get_xaxis_transform()  # x in data, y in axes fraction
    for a, b, step, domain in samples.segments():
        stroke = (
            {"color": STANCE_COLOR, "lw": 1.2}
            if domain == 0
            else {"color": FLIGHT_COLOR, "lw": 2.4}
        )
        ax.plot(com[a:b, 0], com[a:b, 1], **stroke, label=labels.pop(domain, None))
        if domain == 1:
            ax.plot(*com[a], "o", ms=4, mfc="white", mec=FLIGHT_COLOR, label=lift_label)
            lift_label = None
            if step < len(run.steps):  # a completed step: its flight ended in a touchdown
                leg = (step + 1) % 2  # the step's second leg, physically
                name = "first stance leg" if leg == 0 else "other leg"
                label = None if leg in legs_labelled else f"touchdown ({name})"
                legs_labelled.add(leg)
                x_td = samples.swing_foot[b - 1, 0]
                ax.plot(x_td, 0.02, "^", ms=7, color=LEG_COLORS[leg], transform=bottom, label=label)
                ax.plot(*com[b - 1], "s", ms=4, color=FLIGHT_COLOR)
    ax.plot(samples.stance_foot[0, 0], 0.02, "^", ms=7, color=LEG_COLORS[0], transform=bottom)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("centre of mass height z [m]")
    ax.set_title("Centre of mass path (flight arcs thick; feet's touchdowns below)")
    ax.legend(loc="best", fontsize="small")
    return ax


def save_running_figures(
    out_dir: str | os.PathLike,
    run: RunResult,
    gait: HybridGait | None = None,
    mu: float | None = None,
) -> list[Path]:
    """Write the figures of a run as PNG files into ``out_dir`` (see :data:`RUNNING_FIGURES`).

    Args:
        out_dir: existing folder for the PNG files.
        run: the run (simulated with ``record=True``).
        gait: its running gait; without it the phase figure is not written.
        mu: the friction coefficient [-] of the drawn cone (None: the simulation's default).

    Returns:
        The files written, in the order of :data:`RUNNING_FIGURES`.

    Raises:
        PlotError: when ``out_dir`` is not a folder or a file cannot be written.
        ParameterError: for a run that is not a RunResult or has no samples, or a bad mu.
        GaitError: for a gait that is not a running gait.
    """
    _samples(run)
    if gait is not None:
        _running_gait(gait, "save_running_figures")
    out = Path(out_dir)
    if not out.is_dir():
        raise PlotError(f"output folder {out} does not exist")
    draws = {
        "running_phase": None if gait is None else lambda ax: plot_running_phase(ax, run, gait),
        "running_ground_reaction": lambda ax: plot_running_ground_reaction(ax, run, mu),
        "running_com_path": lambda ax: plot_running_com_path(ax, run),
    }
    files = []
    for name in RUNNING_FIGURES:
        draw = draws[name]
        if draw is None:
            continue
        fig = Figure(figsize=(9.0, 4.0))
        draw(fig.subplots())
        fig.tight_layout()
        files.append(save_figure(fig, out / f"{name}.png"))
    return files
