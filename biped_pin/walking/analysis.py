"""The stability analysis of a closed-loop gait in one call: :func:`analyze`.

What ``biped-pin analyze`` prints is this module's :class:`Analysis`: the restricted Poincare
map of the hybrid zero dynamics (its periodic orbit and slope), the full-order Poincare map
(fixed point and eigenvalues, by Newton's method), velocity kicks at impact and a basin of
attraction. The command line only adds the figures
(:func:`~biped_pin.views.plots.save_analysis_figures`) and prints :meth:`Analysis.summary` or
:meth:`Analysis.to_dict`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from .._log import PROGRESS_LOG, count_progress
from .._repr import compact_repr
from ..codec import to_json
from ..exceptions import ParameterError
from ..hzd.zero_dynamics import PeriodicOrbit, ZeroDynamics
from ..robot.model import PlanarBiped
from .backends import DEFAULT_BACKEND
from .controller import Controller
from .distributed import RunOptions
from .poincare import PoincareResult, poincare_analysis
from .robustness import (
    MAX_STUDY_WALKS,
    BasinResult,
    PerturbationStudy,
    basin_of_attraction,
    check_backend,
    check_pair,
    check_steps,
    kick_study,
)

__all__ = ["KICK_FRACTIONS", "NEWTON_OFFSET", "Analysis", "analyze"]

#: The velocity kicks of :func:`analyze`: fractions of the orbit's post-impact velocity [-].
KICK_FRACTIONS = (-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3)
#: :attr:`Analysis.newton` starts Newton's method this much faster than the orbit [-].
NEWTON_OFFSET = 0.1


@dataclass(frozen=True)
class Analysis:
    """The stability analysis of a gait under its controller (see :func:`analyze`).

    Attributes:
        orbit: the periodic orbit of the hybrid zero dynamics (the restricted Poincare map).
        poincare: the full-order Poincare map from the orbit's fixed point.
        newton: the same analysis from a touchdown rate :data:`NEWTON_OFFSET` off the orbit
            (its Newton history is what the figure shows); ``poincare`` when there is no orbit.
        kick_fractions: the kicks, as fractions of the orbit's post-impact velocity [-].
        kicks: one walk per kick (None without an orbit).
        basin: the basin of attraction (None without an orbit or with ``basin_points`` 0).
    """

    orbit: PeriodicOrbit
    poincare: PoincareResult
    newton: PoincareResult
    kick_fractions: tuple[float, ...]
    kicks: PerturbationStudy | None
    basin: BasinResult | None

    def __repr__(self) -> str:
        return compact_repr(
            self,
            "stable",
            orbit=self.orbit.exists,
            spectral_radius=self.poincare.spectral_radius,
            kicks=self.kicks,
            basin=self.basin,
        )

    @property
    def stable(self) -> bool:
        """True when the full-order Poincare map's fixed point is stable."""
        return bool(self.poincare.stable)

    @property
    def verdict(self) -> str:
        """``"stable"`` or ``"not stable"`` (of the full-order map)."""
        return "stable" if self.stable else "not stable"

    @property
    def restricted_slope(self) -> float:
        """Slope of the restricted Poincare map at its fixed point [-] (NaN without an orbit)."""
        return float(self.orbit.slope) if self.orbit.exists else math.nan

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the full-order Poincare map, largest modulus first [-]."""
        return self.poincare.eigenvalues

    def to_dict(self) -> dict:
        """The figures as strict JSON (NaN as null), what ``biped-pin analyze --json`` prints
        (beside its ``files``): ``restricted`` (the orbit's figures), ``poincare``
        (:meth:`~biped_pin.PoincareResult.to_dict`), ``verdict``, ``kicks`` (per kick:
        ``velocity_fraction``, ``status``, ``steps``, ``rate``) and ``basin`` (``axes``,
        ``values``, ``converged``, ``fraction_converged``)."""
        kicks = None
        if self.kicks is not None:
            kicks = [
                {
                    "velocity_fraction": float(k),
                    "status": t.status,
                    "steps": t.steps_completed,
                    "rate": t.rate,
                }
                for k, t in zip(self.kick_fractions, self.kicks.trials, strict=True)
            ]
        basin = None
        if self.basin is not None:
            basin = {
                "axes": self.basin.axes,
                "values": self.basin.values,
                "converged": self.basin.converged,
                "fraction_converged": self.basin.fraction_converged,
            }
        return to_json(
            {
                "restricted": self.orbit.figures(),
                "poincare": self.poincare.to_dict(),
                "verdict": self.verdict,
                "kicks": kicks,
                "basin": basin,
            }
        )

    def summary(self) -> str:
        """What ``biped-pin analyze`` prints: both maps, the verdict, kicks and basin."""
        o, p = self.orbit, self.poincare
        lines = [f"restricted Poincare map (zero dynamics): {o.message}"]
        if o.exists:
            lines.append(
                f"  dtheta- = {o.dtheta_minus:.6f} rad/s, period {o.period:.6f} s, "
                f"speed {o.speed:.4f} m/s, slope {o.slope:.6f}"
            )
        lines.append(f"full-order Poincare map: {p.message}")
        lines.append("  eigenvalue moduli: " + " ".join(f"{abs(e):.3e}" for e in p.eigenvalues))
        lines.append(f"verdict: {self.verdict}")
        if self.kicks is not None:
            lines.append("velocity kicks at impact (fraction of the orbit's post-impact velocity):")
            for k, t in zip(self.kick_fractions, self.kicks.trials, strict=True):
                # No ratio without an error to shrink: the unkicked walk, or a fall at once.
                if math.isfinite(t.rate):
                    ratio = f"convergence ratio {t.rate:.3f}"
                elif k == 0:
                    ratio = "on the orbit (no error to converge)"
                else:
                    ratio = "no convergence ratio (too few steps)"
                lines.append(f"  {k:+.0%}: {t.status} after {t.steps_completed} steps, {ratio}")
        if self.basin is not None:
            b = self.basin
            lines.append(
                f"basin of attraction ({b.axes[0]} x {b.axes[1]}): "
                f"{b.fraction_converged:.0%} of the grid converges"
            )
        return "\n".join(lines)


def _basin_points(points: object) -> int:
    if not isinstance(points, int) or isinstance(points, bool) or points < 0:
        raise ParameterError(f"basin_points must be an integer >= 0, got {points!r}")
    if points**2 > MAX_STUDY_WALKS:
        raise ParameterError(
            f"basin_points {points} makes {points**2} walks; at most {MAX_STUDY_WALKS} "
            f"(basin_points {math.isqrt(MAX_STUDY_WALKS)})"
        )
    return points


def analyze(
    biped: PlanarBiped,
    controller: Controller,
    *,
    steps: int = 15,
    basin_points: int = 7,
    guard: str = "foot",
    backend: str = DEFAULT_BACKEND,
    run: RunOptions | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    scheduler: str | None = None,
    journal: str | os.PathLike | None = None,
) -> Analysis:
    """Restricted and full-order Poincare analysis of a gait, velocity kicks and its basin.

    The kicks add :data:`KICK_FRACTIONS` of the orbit's post-impact velocity to the post-impact
    state; the basin is a ``basin_points`` x ``basin_points`` grid of
    :func:`~biped_pin.basin_of_attraction`'s default axes and ranges. Without a periodic orbit
    only the two Poincare maps are computed (they say why).

    Args:
        biped: the robot.
        controller: the controller and its gait.
        steps: steps of each kick and basin walk (>= 2).
        basin_points: grid points per basin axis (0: no basin).
        guard: the touchdown guard of the Poincare analysis (``"foot"`` or ``"phase"``).
        backend: the simulator (:func:`~biped_pin.simulate`), ``"pinocchio"`` or ``"numba"``.
        run: where the kick and basin walks run, as one :class:`~biped_pin.RunOptions` (give
            either it or ``workers``, ``progress``, ``scheduler`` and ``journal``).
        workers: as in :func:`~biped_pin.kick_study`.
        progress: likewise.
        scheduler: likewise.
        journal: likewise (the kicks' and the basin's walks share the file).

    Returns:
        An :class:`Analysis`.

    Raises:
        ParameterError: for a bad robot, controller, steps, basin size, backend or run options.
    """
    check_pair(biped, controller)
    runs = RunOptions.resolve(
        run, workers=workers, progress=progress, scheduler=scheduler, journal=journal
    )
    points = _basin_points(basin_points)
    n = check_steps(steps, max(points**2, 1))  # the basin's walks: the work, before any
    check_backend(backend, controller)
    if guard not in ("foot", "phase"):
        raise ParameterError(f"guard must be 'foot' or 'phase', got {guard!r}")
    gait = controller.gait
    say = PROGRESS_LOG.info
    stages = 2 + (3 if points > 0 else 2)  # orbit, Poincare [, kicks, basin], Newton
    say("analyze 1/%d: the restricted Poincare map (periodic orbit of the zero dynamics)", stages)
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    say(
        "analyze 2/%d: the full-order Poincare map (Newton on the fixed point, %s backend)",
        stages,
        backend,
    )
    poincare = poincare_analysis(biped, controller, guard=guard, backend=backend)
    if not orbit.exists:
        say("analyze: no periodic orbit (%s); no kicks or basin", orbit.message)
        return Analysis(orbit, poincare, poincare, KICK_FRACTIONS, None, None)
    direction = gait.velocity(gait.theta_plus, orbit.dtheta_plus)
    kicks = np.zeros((len(KICK_FRACTIONS), 2 * biped.nq))
    kicks[:, biped.nq :] = np.outer(KICK_FRACTIONS, direction)
    say("analyze 3/%d: %d velocity kicks, %d steps each", stages, len(KICK_FRACTIONS), n)
    counted = runs.progress is None  # a caller's own counter replaces these lines
    kick_runs = replace(runs, progress=count_progress("analyze: kicks")) if counted else runs
    study = kick_study(biped, controller, kicks, steps=n, backend=backend, run=kick_runs)
    basin = None
    if points > 0:
        say("analyze 4/%d: basin of attraction, %d walks of %d steps", stages, points**2, n)
        basin_runs = replace(runs, progress=count_progress("analyze: basin")) if counted else runs
        basin = basin_of_attraction(
            biped, controller, points=(points, points), steps=n, backend=backend, run=basin_runs
        )
    say(
        "analyze %d/%d: Newton's method from %+.0f%% off the orbit (the figure's history)",
        stages,
        stages,
        100 * NEWTON_OFFSET,
    )
    guess = gait.pre_impact_state((1.0 + NEWTON_OFFSET) * orbit.dtheta_minus)
    newton = poincare_analysis(biped, controller, x_minus=guess, guard=guard, backend=backend)
    return Analysis(orbit, poincare, newton, KICK_FRACTIONS, study, basin)
