"""Publication-ready matplotlib figures of gaits, walks and their analysis.

Every ``plot_*`` helper draws into a given ``matplotlib.axes.Axes`` and returns it, so figures
can be composed freely; :func:`save_walk_figures` writes the standard set as PNG files. Figures
are built with ``matplotlib.figure.Figure`` (no pyplot state), so saving works with any backend.
Colours follow the URDF: the leg that starts as stance leg blue, the other orange, torso green.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from .._io import atomic_write
from ..exceptions import BipedError
from ..robot.writers import COLORS

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..hzd.gait import BezierGait
    from ..robot.model import PlanarBiped
    from ..walking.library import GaitLibrary, SpeedChangeWalk
    from ..walking.poincare import PoincareResult
    from ..walking.robustness import BasinResult
    from ..walking.simulation import WalkResult
    from ..walking.studies import LedgeResult, TerrainStudy, TorqueLimitStudy

__all__ = [
    "FIGURES",
    "plot_basin",
    "plot_bezier",
    "plot_constraint_errors",
    "plot_eigenvalues",
    "plot_ground_reaction",
    "plot_joint_angles",
    "plot_joint_velocities",
    "plot_library",
    "plot_phase_portrait",
    "plot_poincare_convergence",
    "plot_speed_change",
    "plot_strobe",
    "plot_studies",
    "plot_torques",
    "save_analysis_figures",
    "save_library_figure",
    "save_studies_figure",
    "save_walk_figures",
]

LEG_COLORS = (COLORS["stance_leg"][:3], COLORS["swing_leg"][:3])
TORSO_COLOR = COLORS["torso"][:3]
JOINT_COLORS = ("tab:blue", "tab:orange", "tab:green")
_DPI = 150  # PNG resolution [dots per inch]


class PlotError(BipedError):
    """A figure could not be drawn or written."""


def _concat(walk: WalkResult, field: str) -> tuple[np.ndarray, np.ndarray]:
    t = np.concatenate([s.t for s in walk.steps])
    v = np.concatenate([getattr(s, field) for s in walk.steps])
    return t, v


def _time_axes(ax: Axes, walk: WalkResult, ylabel: str, title: str) -> Axes:
    """Finish a plot against time: the impact lines, labels, title and legend."""
    _step_lines(ax, walk)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="best", fontsize="small")
    return ax


def _step_lines(ax: Axes, walk: WalkResult) -> None:
    """A thin grey line at every impact (one legend entry for them all)."""
    for k, s in enumerate(walk.steps[1:]):
        ax.axvline(s.t[0], color="0.8", lw=0.6, zorder=0, label="impact" if k == 0 else None)


def _names(walk: WalkResult, field: str, count: int, prefix: str) -> tuple[str, ...]:
    names = getattr(walk, field, ())
    return tuple(names) if len(names) == count else tuple(f"{prefix}{i + 1}" for i in range(count))


def _tex(name: str, rate: bool = False) -> str:
    """``q2`` -> ``$q_2$`` (``$\\dot q_2$`` for a rate); other names as they are."""
    match = re.fullmatch(r"([a-z])(\d+)", name)
    if match:
        sym, idx = match.groups()
        return rf"$\dot {sym}_{idx}$" if rate else f"${sym}_{idx}$"
    return f"d{name}/dt" if rate else name


def _color(i: int) -> str:
    return JOINT_COLORS[i] if i < len(JOINT_COLORS) else f"C{i % 10}"


def _phase(walk: WalkResult, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(theta, dtheta) of states x (rows), from the walk's phase variable."""
    n = x.shape[-1] // 2
    c = np.array(walk.phase_coefficients) if walk.phase_coefficients else np.eye(n)[0]
    return x[..., :n] @ c + walk.phase_offset, x[..., n:] @ c


def _offsets(x: np.ndarray) -> np.ndarray:
    """Per coordinate, the multiple of pi nearest its mean: q3 near pi is drawn as q3 - pi, so
    that it shares an axis with angles near 0 without squashing them."""
    return np.round(np.mean(x, axis=0) / np.pi) * np.pi


def _offset_label(name: str, offset: float) -> str:
    if offset == 0:
        return _tex(name)
    k = round(offset / np.pi)
    return (
        f"{_tex(name)} $-$ {'' if k == 1 else k}$\\pi$"
        if k > 0
        else (f"{_tex(name)} + {'' if k == -1 else -k}$\\pi$")
    )


def plot_joint_angles(ax: Axes, walk: WalkResult) -> Axes:
    """The coordinates against time (the report's Fig. 4, left); a coordinate near a multiple
    of pi (3-link: q3, the torso, near pi) is drawn less that multiple."""
    t, x = _concat(walk, "x")
    n = x.shape[1] // 2
    offsets = _offsets(x[:, :n])
    for i, name in enumerate(_names(walk, "coordinate_names", n, "q")):
        label = _offset_label(name, offsets[i])
        ax.plot(t, x[:, i] - offsets[i], color=_color(i), lw=1.2, label=label)
    return _time_axes(ax, walk, "angle [rad]", "Joint angles")


def plot_joint_velocities(ax: Axes, walk: WalkResult) -> Axes:
    """The coordinates' rates against time (the report's Fig. 4, right)."""
    t, x = _concat(walk, "x")
    n = x.shape[1] // 2
    for i, name in enumerate(_names(walk, "coordinate_names", n, "q")):
        ax.plot(t, x[:, n + i], color=_color(i), lw=1.2, label=_tex(name, rate=True))
    return _time_axes(ax, walk, "velocity [rad/s]", "Joint velocities")


def plot_phase_portrait(ax: Axes, walk: WalkResult, limit_cycle: WalkResult | None = None) -> Axes:
    """The phase variable against its rate over the walk, with the limit cycle (the report's
    Fig. 6; for the 3-link biped q1 against dq1)."""
    n = len(walk.steps)
    cmap = _cmap()
    for k, s in enumerate(walk.steps):
        theta, rate = _phase(walk, s.x)
        ax.plot(theta, rate, color=cmap(k / max(n - 1, 1)), lw=1.0)
        if s.x_minus is not None and s.x_plus is not None:  # the impact jump
            (a, b), (da, db) = _phase(walk, np.array([s.x_minus, s.x_plus]))
            ax.plot([a, b], [da, db], color="0.6", lw=0.6, ls=":")
    if limit_cycle is not None and limit_cycle.steps:
        theta, rate = _phase(walk, limit_cycle.steps[0].x)
        ax.plot(theta, rate, color="k", lw=2.0, ls="--", label="limit cycle")
        ax.legend(loc="best", fontsize="small")
    ax.set_xlabel(r"phase variable $\theta$ [rad]")
    ax.set_ylabel(r"$\dot\theta$ [rad/s]")
    ax.set_title("Phase portrait (early steps light, late dark)")
    return ax


def _cmap():
    from matplotlib import colormaps

    return colormaps["viridis_r"]


def plot_torques(ax: Axes, walk: WalkResult, u_max: float | None = None) -> Axes:
    """The inputs against time (3-link: the torques on q2 and q3), with the limit."""
    t, u = _concat(walk, "u")
    for j, name in enumerate(_names(walk, "input_names", u.shape[1], "u")):
        ax.plot(t, u[:, j], color=_color(j + 1), lw=1.2, label=f"$u_{j + 1}$ (on {_tex(name)})")
    if u_max is not None:
        for sign in (-1, 1):
            ax.axhline(sign * u_max, color="tab:red", lw=0.8, ls="--")
    return _time_axes(ax, walk, "torque [N m]", "Torques")


def plot_ground_reaction(ax: Axes, walk: WalkResult, mu: float | None = None) -> Axes:
    """Stance-foot forces F_N, F_T and, on a twin axis, ``|F_T|/F_N`` against mu."""
    t, f = _concat(walk, "grf")
    _, ratio = _concat(walk, "friction_ratio")
    ax.plot(t, f[:, 1], color="tab:purple", lw=1.2, label="$F_N$")
    ax.plot(t, f[:, 0], color="tab:brown", lw=1.2, label="$F_T$")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    _step_lines(ax, walk)
    twin = ax.twinx()
    twin.plot(
        t,
        np.where(np.isfinite(ratio), ratio, np.nan),
        color="tab:gray",
        lw=1.0,
        label="$|F_T|/F_N$",
    )
    limit = mu if mu is not None else walk.options.mu
    twin.axhline(
        limit, color="tab:red", lw=0.8, ls="--", label=rf"$\mu$ = {limit:g} (limit of the ratio)"
    )
    twin.set_ylabel("friction ratio $|F_T|/F_N$ [-] (grey, red limit)", color="tab:gray")
    twin.tick_params(axis="y", colors="tab:gray")
    twin.set_ylim(
        0, max(1.2 * limit, float(np.nanmax(np.where(np.isfinite(ratio), ratio, 0))) * 1.1)
    )
    lines = ax.get_legend_handles_labels()
    lines2 = twin.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="best", fontsize="small")
    ax.set_title("Ground reaction on the stance foot")
    return ax


def plot_constraint_errors(ax: Axes, walk: WalkResult) -> Axes:
    """``|y|`` of every virtual constraint against time, log scale."""
    t, y = _concat(walk, "y")
    floor = 1e-16  # rad: keeps exact zeros on a log axis
    for j, name in enumerate(_names(walk, "output_names", y.shape[1], "y")):
        ax.semilogy(
            t,
            np.maximum(np.abs(y[:, j]), floor),
            color=_color(j + 1),
            lw=1.0,
            label=f"$|y_{j + 1}|$ ({_tex(name)})",
        )
    return _time_axes(ax, walk, "error [rad]", "Virtual-constraint errors")


def plot_poincare_convergence(ax: Axes, result: PoincareResult) -> Axes:
    """``|P(x) - x|`` at each Newton iterate."""
    h = np.asarray(result.history, dtype=float)
    ax.semilogy(np.arange(1, h.size + 1), np.maximum(h, 1e-18), "o-", color="tab:blue")
    ax.set_xlabel("Newton iteration")
    ax.set_ylabel(r"$\|P(x) - x\|$")
    ax.set_title("Fixed point of the return map")
    return ax


def plot_eigenvalues(ax: Axes, result: PoincareResult, zd_slope: float | None = None) -> Axes:
    """Eigenvalues of the return map's Jacobian against the unit circle."""
    theta = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(theta), np.sin(theta), color="0.5", lw=1.0, label="unit circle")
    e = result.eigenvalues
    ax.plot(e.real, e.imag, "x", color="tab:red", ms=9, mew=2, label="eigenvalues")
    if zd_slope is not None:
        ax.plot(
            [zd_slope],
            [0.0],
            "o",
            mfc="none",
            color="tab:green",
            ms=12,
            label="zero-dynamics slope",
        )
    ax.set_aspect("equal")
    # Wide enough for the unit circle and for unstable eigenvalues outside it.
    r = max(1.2, 1.1 * max(float(np.abs(e).max(initial=0.0)), abs(zd_slope or 0.0)))
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.axhline(0, color="0.85", lw=0.6)
    ax.axvline(0, color="0.85", lw=0.6)
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_title(f"Poincare eigenvalues ({'stable' if result.stable else 'not stable'})")
    ax.legend(loc="lower left", fontsize="small")
    return ax


def plot_bezier(ax: Axes, gait: BezierGait) -> Axes:
    """The gait's Bezier curves h_i(s) with their control points."""
    s = np.linspace(0, 1, 301)
    h = gait.h(s)
    k = np.arange(gait.order + 1) / gait.order
    for row, name in enumerate(gait.outputs.outputs):
        color = _color(row + 1)
        index = gait.outputs.coordinates.index(name) + 1  # h_i holds coordinate i
        ax.plot(s, h[row], color=color, lw=1.5, label=f"$h_{index}$ ({_tex(name)})")
        ax.plot(k, gait.alpha[row], "s--", color=color, lw=0.6, ms=5, mfc="white")
    ax.set_xlabel("phase $s$ [-]")
    ax.set_ylabel("angle [rad]")
    ax.set_title(f"Virtual constraints (Bezier order {gait.order})")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_strobe(ax: Axes, biped: PlanarBiped, walk: WalkResult, interval: float = 0.2) -> Axes:
    """Stick figures every ``interval`` seconds, with footprints; each leg keeps its colour."""
    n = biped.nq
    for step in walk.steps:
        leg = step.index % 2  # physical leg on the ground this step
        times = np.arange(step.t[0], step.t[-1], interval)
        for t in times:
            q = np.array([np.interp(t, step.t, step.x[:, i]) for i in range(n)])
            # The physical pose: on the other leg's steps the model's legs are swapped.
            pts = biped.skeleton(
                q, foot_at=(step.stance_foot_x, step.stance_foot_z), mirrored=leg == 1
            )
            for physical, line in enumerate(pts["legs"]):
                ax.plot(line[:, 0], line[:, 1], color=LEG_COLORS[physical], lw=1.0, alpha=0.8)
            torso = pts["torso"]
            ax.plot(torso[:, 0], torso[:, 1], color=TORSO_COLOR, lw=1.0, alpha=0.8)
        ax.plot([step.stance_foot_x], [step.stance_foot_z], "^", color=LEG_COLORS[leg], ms=7)
    # One legend entry per physical leg, the torso and the footprints (proxy artists).
    from matplotlib.lines import Line2D

    legs = biped.description.legs
    ax.legend(
        handles=[
            Line2D([], [], color=LEG_COLORS[0], label=f"{legs[0].name} leg"),
            Line2D([], [], color=LEG_COLORS[1], label=f"{legs[1].name} leg"),
            Line2D([], [], color=TORSO_COLOR, label="torso"),
            Line2D([], [], color="0.3", marker="^", ls="", label="footprint"),
        ],
        loc="upper left",
        fontsize="small",
        ncols=4,
    )
    ax.axhline(0.0, color="0.3", lw=1.0)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title("Walk (stick figures and footprints)")
    return ax


def plot_basin(ax: Axes, basin: BasinResult) -> Axes:
    """Basin of attraction: steps survived on the grid of offsets; converging starts marked."""
    a, b = basin.values
    mesh = ax.pcolormesh(a, b, basin.steps_completed, shading="nearest", cmap="Greens", vmin=0)
    ax.figure.colorbar(mesh, ax=ax, label="steps before failure")
    ys, xs = np.nonzero(basin.converged)
    ax.plot(a[xs], b[ys], "o", color="k", ms=4, label="converges back")
    ax.plot([0.0], [0.0], "*", color="tab:red", ms=12, label="nominal start")
    units = {"q": "rad", "d": "rad/s"}
    ax.set_xlabel(f"offset of {basin.axes[0]} [{units[basin.axes[0][0]]}]")
    ax.set_ylabel(f"offset of {basin.axes[1]} [{units[basin.axes[1][0]]}]")
    ax.set_title(f"Basin of attraction ({basin.fraction_converged:.0%} converge)")
    ax.legend(loc="upper right", fontsize="small")
    return ax


def plot_library(library: GaitLibrary) -> Figure:
    """A gait library against speed: cost, mechanical cost of transport, period, step length,
    peak torque per motor, the stability margins (``1 - |slope|`` of the restricted map,
    ``1 - rho`` of the full-order map), the walk's speed and which constraints are active (what
    decides each optimum). Verified entries are dots on lines; failed ones are red crosses (at
    their optimizer's figures when it gave any, else on the axis).

    Returns:
        A new ``Figure`` (2 x 4 panels).
    """
    fig = Figure(figsize=(17.0, 7.5))
    axes = fig.subplots(2, 4).ravel()
    good = [e for e in library.entries if e.success]
    bad = [e for e in library.entries if not e.success]
    v_good = np.array([e.target_speed for e in good])
    v_bad = np.array([e.target_speed for e in bad])

    def panel(ax, values, label, title, bad_values=None):
        ax.plot(v_good, values(good), "o-", color="tab:blue", label="verified")
        if bad:
            marks = np.asarray(bad_values(bad) if bad_values else values(bad), dtype=float)
            lo = ax.get_ylim()[0] if good else 0.0
            marks = np.where(np.isfinite(marks), marks, lo)
            ax.plot(v_bad, marks, "x", color="tab:red", ms=8, mew=2, label="failed")
        ax.set_xlabel("target speed [m/s]")
        ax.set_ylabel(label)
        ax.set_title(title)
        ax.grid(alpha=0.3)

    objective = library.problem.objective
    unit = "N$^2$ m s" if objective == "torque_squared" else "-"
    panel(axes[0], lambda es: [e.cost for e in es], f"cost [{unit}]", f"Cost ({objective})")
    panel(axes[1], lambda es: [e.period for e in es], "period [s]", "Step period")
    panel(axes[2], lambda es: [e.step_length for e in es], "step length [m]", "Step length")
    ax = axes[3]
    motors = max((len(e.peak_torque) for e in library.entries), default=0)
    for j in range(motors):
        ax.plot(
            v_good,
            [e.peak_torque[j] if j < len(e.peak_torque) else np.nan for e in good],
            "o-",
            color=_color(j),
            label=f"motor {j}",
        )
    if bad:
        ax.plot(v_bad, np.zeros(len(bad)), "x", color="tab:red", ms=8, mew=2, label="failed")
    ax.set_xlabel("target speed [m/s]")
    ax.set_ylabel("peak |u| [N m]")
    ax.set_title("Peak torque per motor (simulated walk)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    ax = axes[4]
    ax.plot(v_good, [e.stability_margin for e in good], "o-", label="1 - |slope| (restricted)")
    ax.plot(v_good, [1.0 - e.spectral_radius for e in good], "s--", label="1 - rho (full order)")
    if bad:
        ax.plot(v_bad, np.zeros(len(bad)), "x", color="tab:red", ms=8, mew=2, label="failed")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("target speed [m/s]")
    ax.set_ylabel("margin [-]")
    ax.set_title("Stability margin")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    ax = axes[5]
    panel(
        ax,
        lambda es: [e.measured_speed - e.target_speed for e in es],
        "measured - target [m/s]",
        "Speed of the simulated walk",
    )
    tol = library.problem.speed_tolerance
    ax.axhspan(-tol, tol, color="tab:green", alpha=0.15, label="tolerance")
    ax.legend(fontsize="small")
    panel(
        axes[6],
        lambda es: [e.cost_of_transport for e in es],
        "cost of transport [-]",
        "Mechanical cost of transport",
    )
    _active_panel(axes[7], library)
    fig.suptitle(
        f"Gait library of {library.name}: {len(good)} of {len(library.entries)} speeds verified"
    )
    fig.tight_layout()
    return fig


def _active_panel(ax, library: GaitLibrary) -> None:
    """Which constraints hold with no margin at each speed's optimum (a dot per active one)."""
    names = sorted({_short(a) for e in library.entries for a in e.active})
    for i, name in enumerate(names):
        speeds = [e.target_speed for e in library.entries if name in {_short(a) for a in e.active}]
        ax.plot(speeds, [i] * len(speeds), "o", color=_color(i), ms=5)
    ax.set_yticks(range(len(names)), names, fontsize="x-small")
    ax.set_xlabel("target speed [m/s]")
    ax.set_title("Active constraints (what decides the optimum)")
    ax.grid(alpha=0.3)


def _short(name: str) -> str:
    """A constraint's name for the active-constraint panel's axis."""
    cut = name.split(" (")[0].split(" over ")[0]
    return cut if len(cut) <= 34 else cut[:33] + "..."


def save_library_figure(out_dir: str | os.PathLike, library: GaitLibrary) -> Path:
    """Write :func:`plot_library`'s figure as ``library.png`` into the existing ``out_dir``."""
    out = Path(out_dir)
    if not out.is_dir():
        raise PlotError(f"output folder {out} does not exist")
    return save_figure(plot_library(library), out / "library.png")


def plot_studies(
    ledges: dict[str, tuple[LedgeResult, LedgeResult]],
    slopes: dict[str, TerrainStudy],
    limits: dict[str, TorqueLimitStudy],
    steps: int,
) -> Figure:
    """Steps walked per controller: against ledge height (down negative, up positive) and slope
    (of ``steps``), and against the torque limit (of the limit studies' own steps). Each dict
    maps a controller's label to its studies (a missing label is skipped in that panel).

    Returns:
        A new ``Figure`` (1 x 3 panels).
    """
    fig = Figure(figsize=(14.0, 4.2))
    ax_ledge, ax_slope, ax_limit = fig.subplots(1, 3)
    for i, (label, (down, up)) in enumerate(ledges.items()):
        h = np.r_[-down.heights[::-1], up.heights] * 100.0  # cm
        walked = [t.steps_completed for t in down.trials[::-1]] + [
            t.steps_completed for t in up.trials
        ]
        ax_ledge.plot(h, walked, "o-", ms=3, color=_color(i), label=label)
    for i, (label, study) in enumerate(slopes.items()):
        angles = [np.degrees(getattr(t, "angle", 0.0)) for t in study.terrains]
        walked = [t.steps_completed for t in study.trials]
        ax_slope.plot(angles, walked, "o-", ms=3, color=_color(i), label=label)
    for i, (label, study) in enumerate(limits.items()):
        walked = [t.steps_completed for t in study.trials]
        ax_limit.plot(study.limits, walked, "o-", ms=3, color=_color(i), label=label)
    limit_steps = next(iter(limits.values())).steps if limits else steps
    for ax, xlabel, title, asked in (
        (ax_ledge, "ledge height [cm] (down < 0 < up)", "Step down / step up", steps),
        (ax_slope, "slope [deg]", "Slopes", steps),
        (ax_limit, "torque limit u_max [N m]", "Torque limit", limit_steps),
    ):
        ax.axhline(asked, color="0.6", lw=0.8, ls="--")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(f"steps walked (of {asked})")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    return fig


def save_studies_figure(out_dir: str | os.PathLike, *args, **kwargs) -> Path:
    """Write :func:`plot_studies`'s figure as ``studies.png`` into the existing ``out_dir``."""
    out = Path(out_dir)
    if not out.is_dir():
        raise PlotError(f"output folder {out} does not exist")
    return save_figure(plot_studies(*args, **kwargs), out / "studies.png")


def plot_speed_change(ax: Axes, walk: SpeedChangeWalk) -> Axes:
    """Each step's speed (step length over period) of a speed-change walk, and the target speed
    of the gait it walked on."""
    done = walk.finished_steps
    index = np.array([s.index for s in done])
    ax.plot(index, walk.step_speeds, "o-", label="step speed (simulated)")
    targets = np.array(walk.target_speed)[index] if index.size else np.zeros(0)
    ax.step(index, targets, where="mid", color="k", ls="--", label="target (gait's speed)")
    ax.set_xlabel("step")
    ax.set_ylabel("speed [m/s]")
    ax.set_title(f"Speed change: {walk.status.value}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    return ax


#: The figures :func:`save_walk_figures` writes: file stem -> title.
FIGURES = {
    "joint_angles": "Joint angles and velocities",
    "phase_portrait": "Phase portrait",
    "torques": "Torques",
    "ground_reaction": "Ground reaction forces",
    "constraint_errors": "Virtual-constraint errors",
    "poincare": "Poincare analysis",
    "bezier": "Bezier virtual constraints",
    "strobe": "Stick-figure strobe",
}


def save_figure(fig: Figure, path: Path) -> Path:
    """Write a figure as a PNG file, atomically (internal API of the figure writers).

    Args:
        fig: the figure.
        path: the PNG file to write.

    Returns:
        ``path``.

    Raises:
        PlotError: when the file cannot be written.
    """
    # PNG by name: matplotlib picks the format from the temporary file's suffix.
    return atomic_write(
        path,
        lambda tmp: fig.savefig(tmp, dpi=_DPI, bbox_inches="tight"),
        PlotError,
        "figure",
        ".png",
    )


def save_walk_figures(
    out_dir: str | os.PathLike,
    biped: PlanarBiped,
    walk: WalkResult,
    gait: BezierGait,
    poincare: PoincareResult | None = None,
    zd_slope: float | None = None,
    u_max: float | None = None,
) -> dict[str, Path]:
    """Write the standard figures of a walk as PNG files into ``out_dir``.

    Args:
        out_dir: existing folder for the PNG files.
        biped: the simulated robot.
        walk: the walk.
        gait: its gait (Bezier curves).
        poincare: the Poincare analysis (convergence, eigenvalues, limit cycle), if any.
        zd_slope: the zero dynamics' restricted-map slope, marked among the eigenvalues.
        u_max: torque limit drawn on the torque plot [N m].

    Returns:
        A map from figure name (see :data:`FIGURES`) to the file written. The Poincare figure
        is written only when ``poincare`` is given.
    """
    out = Path(out_dir)
    if not out.is_dir():
        raise PlotError(f"output folder {out} does not exist")
    files: dict[str, Path] = {}

    def figure(name: str, draw, size=(7.0, 4.0), ncols=1) -> None:
        fig = Figure(figsize=size)
        axes = fig.subplots(1, ncols)
        draw(axes)
        fig.tight_layout()
        files[name] = save_figure(fig, out / f"{name}.png")

    def angles(axes):
        plot_joint_angles(axes[0], walk)
        plot_joint_velocities(axes[1], walk)

    figure("joint_angles", angles, size=(11.0, 4.0), ncols=2)
    limit = poincare.limit_cycle if poincare is not None else None
    figure("phase_portrait", lambda ax: plot_phase_portrait(ax, walk, limit), size=(6.0, 4.5))
    figure("torques", lambda ax: plot_torques(ax, walk, u_max))
    figure("ground_reaction", lambda ax: plot_ground_reaction(ax, walk))
    figure("constraint_errors", lambda ax: plot_constraint_errors(ax, walk))
    if poincare is not None:

        def pc(axes):
            plot_poincare_convergence(axes[0], poincare)
            plot_eigenvalues(axes[1], poincare, zd_slope)

        figure("poincare", pc, size=(10.0, 4.5), ncols=2)
    figure("bezier", lambda ax: plot_bezier(ax, gait))
    figure("strobe", lambda ax: plot_strobe(ax, biped, walk), size=(12.0, 3.0))
    return files


def save_analysis_figures(
    out_dir: str | os.PathLike,
    poincare: PoincareResult,
    zd_slope: float | None = None,
    basin: BasinResult | None = None,
) -> dict[str, Path]:
    """Write the figures of a stability analysis as PNG files into ``out_dir``: ``poincare``
    (Newton's convergence and the eigenvalues) and, when given, ``basin``.

    Returns:
        A map from figure name to the file written.
    """
    out = Path(out_dir)
    if not out.is_dir():
        raise PlotError(f"output folder {out} does not exist")
    files: dict[str, Path] = {}
    fig = Figure(figsize=(10.0, 4.5))
    axes = fig.subplots(1, 2)
    plot_poincare_convergence(axes[0], poincare)
    plot_eigenvalues(axes[1], poincare, zd_slope)
    fig.tight_layout()
    files["poincare"] = save_figure(fig, out / "poincare.png")
    if basin is not None:
        fig = Figure(figsize=(6.5, 5.0))
        plot_basin(fig.subplots(), basin)
        fig.tight_layout()
        files["basin"] = save_figure(fig, out / "basin.png")
    return files
