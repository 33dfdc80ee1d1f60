"""MuJoCo against the rigid-impact prediction: step by step, and over a sweep of contact stiffness.

:func:`crosscheck` walks a gait in MuJoCo once per contact time constant (:func:`mujoco_walk`)
and sets each walk beside the package's prediction: the hybrid zero dynamics' periodic orbit (a
pinned stance foot and an instantaneous rigid impact) and the package's own hybrid simulation of
the same steps. :func:`plot_crosscheck` draws it, :func:`export_crosscheck_html` writes the two
walks side by side as browser replays.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .._log import PROGRESS_LOG
from .._repr import compact_repr
from .._validation import is_real
from ..codec import to_json
from ..exceptions import ParameterError
from ..hzd.zero_dynamics import PeriodicOrbit, ZeroDynamics
from ..robot.model import PlanarBiped
from ..walking.backends import DEFAULT_BACKEND
from ..walking.controller import Controller
from ..walking.results import WalkResult
from ..walking.simulation import simulate
from .model import MujocoBiped, MujocoOptions
from .walk import MujocoWalk, mujoco_walk

__all__ = [
    "DEFAULT_TIME_CONSTANTS",
    "CrossCheck",
    "SweepPoint",
    "crosscheck",
    "export_crosscheck_html",
    "plot_crosscheck",
]

#: The sweep of contact time constants [s]: stiff, medium, and MuJoCo's default (0.02 s).
DEFAULT_TIME_CONSTANTS = (0.002, 0.005, 0.02)
#: Most time constants in one sweep [-].
MAX_TIME_CONSTANTS = 20
_FIGURE_SIZE = (12.0, 3.8)  # inches


@dataclass(frozen=True)
class SweepPoint:
    """One MuJoCo walk of the sweep and its settled figures against the prediction.

    Attributes:
        contact_timeconst: the contact's time constant [s].
        walk: the MuJoCo walk.
        period: settled step period (mean of the later half of the finished steps) [s].
        speed: settled speed [m/s].
        dtheta_minus: settled phase rate at touchdown [rad/s].
        impact_ratio: settled ``dtheta+ / dtheta-`` [-].
        slip: settled stance slip per step [m].
        drift: relative change of the period per step over those steps [-]: a walk whose drift
            is not near zero has not settled in its steps (its "settled" figures are a bound).
        period_error: ``period / predicted - 1`` [-].
        speed_error: ``speed / predicted - 1`` [-].
    """

    contact_timeconst: float
    walk: MujocoWalk
    period: float
    speed: float
    dtheta_minus: float
    impact_ratio: float
    slip: float
    drift: float
    period_error: float
    speed_error: float

    def __repr__(self) -> str:
        return compact_repr(
            self,
            "contact_timeconst",
            "period",
            "speed",
            "period_error",
            "speed_error",
            walk=self.walk.status,
        )


@dataclass(frozen=True)
class CrossCheck:
    """The MuJoCo walks of a sweep beside the rigid prediction.

    Attributes:
        robot: the robot's name.
        prediction: the hybrid zero dynamics' periodic orbit (pinned foot, rigid impact).
        rigid: the package's hybrid simulation of the same number of steps from the same start.
        points: one :class:`SweepPoint` per contact time constant, in the order given.
    """

    robot: str
    prediction: PeriodicOrbit
    rigid: WalkResult
    points: tuple[SweepPoint, ...]

    def __repr__(self) -> str:
        return compact_repr(self, "robot", "points", "completed", rigid=self.rigid.status)

    @property
    def completed(self) -> bool:
        """True when every MuJoCo walk took all its steps."""
        return all(p.walk.completed for p in self.points)

    def to_dict(self) -> dict:
        """The cross-check as strict JSON (NaN as null), what ``biped-pin crosscheck --json``
        prints beside its ``files``: ``robot``; ``prediction`` (``period`` [s], ``speed``
        [m/s], ``dtheta_minus`` [rad/s], ``impact_ratio``); ``model_check`` (the MuJoCo
        model's check); ``sweep`` (per time constant its settled figures and steps); and
        ``rigid_walk`` (``status``, ``periods`` [s])."""
        o = self.prediction
        return to_json(
            {
                "robot": self.robot,
                "prediction": {
                    "period": o.period,
                    "speed": o.speed,
                    "dtheta_minus": o.dtheta_minus,
                    "impact_ratio": o.impact_gain,
                },
                "model_check": dataclasses.asdict(self.points[0].walk.check),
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
                    for p in self.points
                ],
                "rigid_walk": {
                    "status": self.rigid.status.value,
                    "periods": [s.period for s in self.rigid.steps],
                },
            }
        )

    def table(self) -> str:
        """The sweep as a text table: prediction first, then one row per time constant."""
        o = self.prediction
        head = (
            f"{'contact T [s]':>13} {'status':>20} {'period [s]':>10} {'err':>7} "
            f"{'speed [m/s]':>11} {'err':>7} {'dth- [rad/s]':>12} {'dth+/dth-':>9} "
            f"{'slip [mm]':>9} {'drift/step':>10}"
        )
        lines = [
            f"{self.robot}: MuJoCo against the rigid-impact prediction (settled: mean of the "
            "later half of the steps; drift: the period's change per step over them)",
            head,
            f"{'rigid':>13} {'prediction':>20} {o.period:>10.4f} {'':>7} {o.speed:>11.4f} "
            f"{'':>7} {o.dtheta_minus:>12.4f} {o.impact_gain:>9.4f} {0.0:>9.3f} {0.0:>+10.2%}",
        ]
        for p in self.points:
            lines.append(
                f"{p.contact_timeconst:>13g} {p.walk.status.value:>20} {p.period:>10.4f} "
                f"{p.period_error:>+7.1%} {p.speed:>11.4f} {p.speed_error:>+7.1%} "
                f"{p.dtheta_minus:>12.4f} {p.impact_ratio:>9.4f} {1e3 * p.slip:>9.3f} "
                f"{p.drift:>+10.2%}"
            )
        for p in self.points:
            if not p.walk.completed:
                lines.append(f"T = {p.contact_timeconst:g} s: {p.walk.message}")
        return "\n".join(lines)

    def steps_table(self) -> str:
        """Step by step: the rigid simulation's period and touchdown rate beside each walk's."""
        lines = [
            "period [s] and dtheta- [rad/s] per step: rigid, then MuJoCo at each time constant",
            f"{'step':>4} {'rigid':>17} "
            + " ".join(f"{f'T = {p.contact_timeconst:g} s':>17}" for p in self.points),
        ]
        count = max([len(self.rigid.steps)] + [len(p.walk.steps) for p in self.points])
        for k in range(count):
            cells = []
            for steps in [self.rigid.steps] + [list(p.walk.steps) for p in self.points]:
                s = steps[k] if k < len(steps) else None
                cells.append(
                    f"{s.period:>8.4f} {s.dtheta_minus:>8.4f}" if s is not None else " " * 17
                )
            lines.append(f"{k:>4} " + " ".join(cells))
        return "\n".join(lines)


def _time_constants(values: object) -> tuple[float, ...]:
    if isinstance(values, (str, bytes)) or not isinstance(values, (list, tuple)) or not values:
        raise ParameterError(
            f"time_constants must be a non-empty list of contact time constants [s], got {values!r}"
        )
    if len(values) > MAX_TIME_CONSTANTS:
        raise ParameterError(f"at most {MAX_TIME_CONSTANTS} time constants, got {len(values)}")
    for v in values:
        if not (is_real(v) and math.isfinite(v) and v > 0):
            raise ParameterError(f"a contact time constant must be a number > 0 [s], got {v!r}")
    return tuple(float(v) for v in values)


def crosscheck(
    biped: PlanarBiped,
    controller: Controller,
    time_constants: tuple[float, ...] = DEFAULT_TIME_CONSTANTS,
    steps: int = 10,
    options: MujocoOptions | None = None,
    x0: object | None = None,
    backend: str = DEFAULT_BACKEND,
) -> CrossCheck:
    """Walk the controller's gait in MuJoCo at each contact time constant, beside the rigid
    prediction.

    Args:
        biped: the robot.
        controller: the package's controller (its gait is the one checked).
        time_constants: contact time constants [s] of the sweep.
        steps: steps of every walk (>= 1).
        options: the other MuJoCo tunables (their ``contact_timeconst`` is replaced by each
            value of the sweep).
        x0: the start (default: the gait's periodic orbit right after impact).
        backend: how the controller is evaluated at every tick (:func:`mujoco_walk`) and which
            simulator walks the rigid model (:func:`~biped_pin.simulate`).

    Returns:
        A :class:`CrossCheck`; a walk that falls is reported in its status.

    Raises:
        DependencyError: when MuJoCo is not installed.
        ParameterError: for bad time constants, options or steps.
    """
    values = _time_constants(time_constants)
    base = options if options is not None else MujocoOptions()
    if not isinstance(base, MujocoOptions):
        raise ParameterError(f"options must be MujocoOptions, got {type(base).__name__}")
    gait = controller.gait
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    if x0 is None:
        if not orbit.exists:
            raise ParameterError(f"the gait has no periodic orbit ({orbit.message}): give x0")
        x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    sweep = [replace(base, contact_timeconst=v) for v in values]  # validates every value
    PROGRESS_LOG.info("crosscheck: the rigid walk, %d steps (%s backend)", steps, backend)
    rigid = simulate(biped, controller, x0, steps=steps, backend=backend)
    points = []
    for k, o in enumerate(sweep, start=1):
        PROGRESS_LOG.info(
            "crosscheck: MuJoCo walk %d/%d, contact time constant %g s, %d steps",
            k,
            len(sweep),
            o.contact_timeconst,
            steps,
        )
        walk = mujoco_walk(biped, controller, x0, steps, o, MujocoBiped(biped, o), backend)
        settled = walk.settled()
        points.append(
            SweepPoint(
                contact_timeconst=o.contact_timeconst,
                walk=walk,
                period=settled["period"],
                speed=settled["speed"],
                dtheta_minus=settled["dtheta_minus"],
                impact_ratio=settled["impact_ratio"],
                slip=settled["slip"],
                drift=settled["drift"],
                period_error=settled["period"] / orbit.period - 1.0,
                speed_error=settled["speed"] / orbit.speed - 1.0,
            )
        )
    return CrossCheck(biped.description.name, orbit, rigid, tuple(points))


def plot_crosscheck(check: CrossCheck, path: str | os.PathLike) -> Path:
    """Save the cross-check figure: period per step (rigid and each MuJoCo walk), the settled
    period and speed errors against the time constant, and the impact's ratio ``dtheta+/dtheta-``
    against it (the rigid impact's as a line).

    Returns:
        The path written (PNG).

    Raises:
        PlotError: when the file cannot be written.
    """
    from matplotlib.figure import Figure

    from ..views.plots import save_figure

    o = check.prediction
    fig = Figure(figsize=_FIGURE_SIZE)
    a, b, c = fig.subplots(1, 3)
    a.axhline(o.period, color="k", lw=1, ls="--", label="rigid prediction")
    rigid = [s.period for s in check.rigid.finished_steps]
    a.plot(range(len(rigid)), rigid, "k.", label="rigid simulation")
    for p in check.points:
        periods = [s.period for s in p.walk.finished_steps]
        a.plot(
            range(len(periods)), periods, "o-", ms=3, label=f"MuJoCo T = {p.contact_timeconst:g} s"
        )
    a.set_xlabel("step")
    a.xaxis.get_major_locator().set_params(integer=True)
    a.set_ylabel("period [s]")
    a.legend(fontsize=7)
    a.set_title(f"{check.robot}: step period")
    T = np.array([p.contact_timeconst for p in check.points])
    b.semilogx(T, [100 * p.period_error for p in check.points], "o-", label="period")
    b.semilogx(T, [100 * p.speed_error for p in check.points], "s-", label="speed")
    b.axhline(0.0, color="k", lw=1)
    b.set_xlabel("contact time constant [s]")
    b.set_ylabel("settled error against the prediction [%]")
    b.legend(fontsize=7)
    b.set_title("how far the rigid prediction holds")
    c.semilogx(T, [p.impact_ratio for p in check.points], "o-", label="MuJoCo")
    c.axhline(o.impact_gain, color="k", lw=1, ls="--", label="rigid impact")
    c.set_xlabel("contact time constant [s]")
    c.set_ylabel("dtheta+ / dtheta- [-]")
    c.legend(fontsize=7)
    c.set_title("phase rate kept by the impact")
    for ax in (b, c):  # the sweep's own values as the ticks
        ax.set_xticks(T, [f"{t:g}" for t in T])
        ax.minorticks_off()
    fig.tight_layout()
    return save_figure(fig, Path(path))


def export_crosscheck_html(
    biped: PlanarBiped,
    controller: Controller,
    check: CrossCheck,
    folder: str | os.PathLike,
    point: int = 0,
) -> dict[str, Path]:
    """Write the rigid walk and one MuJoCo walk as browser replays, and a page that plays them
    side by side on one clock (``crosscheck.html``; plays from ``file://``).

    ``rigid.html`` and ``mujoco.html`` are each walk's own replay; ``crosscheck.html`` sets both
    scenes in one page, each pane half the window's width, driven by one clock and one set of
    controls (:func:`~biped_pin.views.visualization.export_side_by_side_html`): the two panes
    show the same instant of both walks at every frame.

    Args:
        biped, controller: the robot and controller of ``check``.
        check: the cross-check.
        folder: an existing folder.
        point: which MuJoCo walk of the sweep (index into ``check.points``).

    Returns:
        ``{"rigid": ..., "mujoco": ..., "crosscheck": ...}`` paths.

    Raises:
        VisualizationError: when meshcat fails or a file cannot be written.
    """
    from ..views.visualization import export_side_by_side_html, export_walk_html

    if not 0 <= point < len(check.points):
        raise ParameterError(f"point must index the sweep (0 to {len(check.points) - 1})")
    out = Path(folder)
    p = check.points[point]
    rigid = export_walk_html(biped, check.rigid, out / "rigid.html")
    mj = export_walk_html(biped, p.walk.as_walk_result(biped, controller), out / "mujoco.html")
    panes = [
        (f"rigid impact, pinned foot: {check.rigid.message}", rigid),
        (f"MuJoCo, contact T = {p.contact_timeconst:g} s: {p.walk.message}", mj),
    ]
    title = f"{check.robot}: rigid model and MuJoCo (T = {p.contact_timeconst:g} s)"
    both = export_side_by_side_html(panes, out / "crosscheck.html", title)
    return {"rigid": rigid, "mujoco": mj, "crosscheck": both}
