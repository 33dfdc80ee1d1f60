"""Gait libraries: a family of optimal gaits over a speed range, each verified by simulation.

:func:`build_library` designs one energy-optimal gait per target speed **by continuation**: the
speeds are sorted; the middle one is solved from the built-in start (the next ones outward
when it fails); every next speed, going up and then down from there, is warm-started from its
neighbour's solution (IPOPT's end state and multipliers), and retried from the built-in start
and a small multi-start when that fails. Each design is solved and checked densely
(:func:`~biped_pin.hzd.optimization.solve_gait`). The optimizations are sequential (each needs
its neighbour); the verification of every gait (a simulated walk from its orbit and a
full-order Poincare analysis) runs in parallel on
:func:`~biped_pin.walking.distributed.distribute` (local processes or a Dask cluster).

A gait that passes the dense check and the verification is kept even when the solver's exit
status was not "optimal" (the entry's message says so). A speed whose design or verification
fails stays in the library as an entry with ``success`` False and a message.
:func:`save_library` writes one self-describing JSON file (every gait inside is a complete gait
document, see :mod:`biped_pin.hzd.gait_io`), :func:`load_library` reads it back.
:func:`walk_speed_schedule` walks a schedule of speeds by switching the controller's gait
between steps.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write_text, parse_json, read_text_file
from .._repr import compact_repr
from .._validation import as_path, is_real
from .._version import __version__
from ..codec import to_json
from ..exceptions import BipedError, GaitError, ParameterError
from ..hzd.gait import BezierGait, impact_invariance_residual
from ..hzd.gait_io import gait_document, gait_from_document, robot_record, urdf_digest
from ..hzd.optimization import GaitDesign, GaitOptimizationResult, GaitProblem, solve_gait
from ..hzd.zero_dynamics import ZeroDynamics
from ..robot.model import PlanarBiped
from .controller import FeedbackLinearization
from .distributed import RunOptions, distribute
from .poincare import poincare_analysis
from .robustness import RobotSpec, build_robot, robot_spec
from .simulation import (
    MAX_FULL_RECORD_STEPS,
    MAX_STEPS,
    SimulationOptions,
    Step,
    WalkResult,
    WalkStatus,
    simulate,
)

__all__ = [
    "LIBRARY_FORMAT",
    "LIBRARY_VERSION",
    "MAX_LIBRARY_SPEEDS",
    "GaitLibrary",
    "LibraryEntry",
    "SpeedChangeWalk",
    "build_library",
    "library_mismatch",
    "load_library",
    "save_library",
    "speed_grid",
    "walk_speed_schedule",
]

LIBRARY_FORMAT = "biped-pin gait library"
LIBRARY_VERSION = 1
#: Most target speeds one library may hold.
MAX_LIBRARY_SPEEDS = 200
#: Steps of each verification walk by default.
DEFAULT_VERIFICATION_STEPS = 20
#: A verified gait's impact-invariance residual is at most this [rad, rad/s per rad/s of phase
#: rate]: the optimizer's gaits are invariant by construction, to round-off.
INVARIANCE_TOLERANCE = 1e-8
#: The walk's measured speed may differ from the target by the problem's speed tolerance plus
#: this [m/s]: the optimizer's speed is a Chebyshev quadrature of the zero dynamics, the walk's an
#: integration to rtol 1e-9, and an optimum sits on the tolerance band's edge.
SPEED_MEASUREMENT_SLACK = 1e-5
#: A motor's simulated peak torque may exceed its limit by this fraction [-] (the optimizer
#: imposes the limit at the Chebyshev nodes, the walk samples every integrator step).
TORQUE_LIMIT_TOLERANCE = 1e-3
#: Most characters of a speed grid's text [-].
_MAX_GRID_TEXT = 200


# ------------------------------------------------------------------------------ the entries
@dataclass(frozen=True)
class LibraryEntry:
    """One target speed of a :class:`GaitLibrary`.

    Attributes:
        target_speed: the speed asked for [m/s].
        optimized: the optimizer found a gait that passes the dense check of every constraint
            (its solver's status may still be short of "optimal": see ``solver_status``).
        verified: its simulated walk and Poincare analysis passed every check.
        message: what happened (the optimizer's or the failed check's words).
        gait: the gait (None when the optimization failed); it records its robot and orbit.
        cost: the optimizer's objective (unit of ``problem.objective``).
        speed: the orbit's speed from the zero dynamics (the optimizer's claim) [m/s].
        measured_speed: average speed of the simulated walk [m/s].
        period: step duration of the orbit [s].
        step_length: step length of the orbit [m].
        peak_torque: max ``|u|`` of each motor over the simulated walk [N m].
        slope: slope of the restricted Poincare map [-].
        spectral_radius: largest ``|eigenvalue|`` of the full-order Poincare map [-].
        iterations: optimizer iterations.
        cost_of_transport: the orbit's mechanical cost of transport [-].
        active: the constraints with no margin at the optimum (what decides it).
        solver_status: the solver's own status word.
        x: the optimizer's decision vector (a warm start for a neighbour speed).
        checks: the verification figures: invariance residual, friction ratios, minimum
            swing-foot height, torque ratios, walk status (JSON-ready).
        document: the gait's JSON document (what the library file holds for it).
    """

    target_speed: float
    optimized: bool
    verified: bool
    message: str
    gait: BezierGait | None = field(default=None, repr=False, compare=False)
    cost: float = math.nan
    speed: float = math.nan
    measured_speed: float = math.nan
    period: float = math.nan
    step_length: float = math.nan
    peak_torque: tuple[float, ...] = ()
    slope: float = math.nan
    spectral_radius: float = math.nan
    iterations: int = 0
    cost_of_transport: float = math.nan
    active: tuple[str, ...] = ()
    solver_status: str = ""
    x: tuple[float, ...] = field(default=(), repr=False)
    checks: dict = field(default_factory=dict, repr=False, compare=False)
    document: dict | None = field(default=None, repr=False, compare=False)

    def __repr__(self) -> str:
        return compact_repr(
            self, "target_speed", "optimized", "verified", "speed", "period", "cost", "message"
        )

    @property
    def success(self) -> bool:
        """True when the gait was optimized and verified."""
        return bool(self.optimized and self.verified)

    @property
    def stability_margin(self) -> float:
        """``1 - |slope|`` of the restricted Poincare map [-] (> 0: stable)."""
        return 1.0 - abs(self.slope)


@dataclass(frozen=True)
class GaitLibrary:
    """A family of verified optimal gaits over a speed range, for one robot.

    Attributes:
        entries: one :class:`LibraryEntry` per target speed, by increasing speed.
        robot: the robot's record (name, URDF SHA-256, description, parameters), as gait files
            record it.
        problem: the design problem (its ``target_speed`` and ``start`` are set per entry).
        steps: steps of each verification walk.
        version: the biped-pin version that built the library.
        build_time: wall time of the build [s].
    """

    entries: tuple[LibraryEntry, ...]
    robot: dict = field(repr=False)
    problem: GaitProblem = field(repr=False)
    steps: int = DEFAULT_VERIFICATION_STEPS
    version: str = __version__
    build_time: float = math.nan

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def name(self) -> str:
        """The robot's name."""
        return str(self.robot.get("name", "?"))

    @property
    def speeds(self) -> np.ndarray:
        """Target speeds of every entry [m/s]."""
        return np.array([e.target_speed for e in self.entries])

    @property
    def verified_speeds(self) -> np.ndarray:
        """Target speeds of the verified entries [m/s]."""
        return np.array([e.target_speed for e in self.entries if e.success])

    def entry_for(self, speed: float) -> LibraryEntry:
        """The verified entry whose target speed is nearest ``speed`` [m/s].

        Raises:
            ParameterError: for a speed that is not a finite number.
            GaitError: when the library holds no verified gait.
        """
        if not (is_real(speed) and math.isfinite(speed)):
            raise ParameterError(f"speed must be a finite number [m/s], got {speed!r}")
        good = [e for e in self.entries if e.success]
        if not good:
            raise GaitError(f"the library of {self.name} holds no verified gait")
        return min(good, key=lambda e: abs(e.target_speed - float(speed)))

    def gait_for(self, speed: float) -> BezierGait:
        """The gait of the verified entry nearest ``speed`` [m/s]; see :meth:`entry_for`."""
        gait = self.entry_for(speed).gait
        if gait is None:  # a verified entry has a gait; a hand-edited file may not
            raise GaitError(f"the library entry for {speed} m/s has no gait")
        return gait

    def table(self) -> str:
        """One line per entry: speeds, cost, period, step length, torques, stability."""
        head = (
            f"{'target':>7} {'ok':>3} {'measured':>9} {'cost':>10} {'period':>8} {'length':>7} "
            f"{'peak |u| [N m]':>16} {'1-|slope|':>9} {'rho':>7}  note"
        )
        units = (
            f"{'[m/s]':>7} {'':>3} {'[m/s]':>9} {'':>10} {'[s]':>8} {'[m]':>7} {'':>16} "
            f"{'':>9} {'':>7}"
        )
        lines = [head, units]
        for e in self.entries:
            torque = ",".join(f"{t:.1f}" for t in e.peak_torque) or "-"
            note = "" if e.success else e.message
            lines.append(
                f"{e.target_speed:7.3f} {'yes' if e.success else 'no':>3} {e.measured_speed:9.4f} "
                f"{e.cost:10.4g} {e.period:8.4f} {e.step_length:7.4f} {torque:>16} "
                f"{e.stability_margin:9.3f} {e.spectral_radius:7.3f}  {note}"
            )
        return "\n".join(lines)

    def summary(self) -> str:
        """The table and a line: how many speeds were verified, and the range."""
        good = self.verified_speeds
        span = (
            f"verified from {good.min():g} to {good.max():g} m/s" if good.size else "none verified"
        )
        return (
            f"gait library of {self.name}: {good.size} of {len(self.entries)} speeds {span} "
            f"({self.steps}-step walks)\n" + self.table()
        )

    def to_dict(self) -> dict:
        """The library's figures as strict JSON (NaN as null), what ``biped-pin library --json``
        prints beside its ``files``: ``robot`` (its name), ``build_time`` [s],
        ``verified_speeds`` [m/s] and ``entries`` (as in :meth:`to_document`)."""
        return to_json(
            {
                "robot": self.name,
                "build_time": self.build_time,
                "verified_speeds": self.verified_speeds,
                "entries": [_entry_document(e) for e in self.entries],
            }
        )

    def to_document(self) -> dict:
        """The library as a JSON-ready document (what :func:`save_library` writes)."""
        return to_json(
            {
                "format": LIBRARY_FORMAT,
                "format_version": LIBRARY_VERSION,
                "package_version": self.version,
                "robot": self.robot,
                "problem": _problem_document(self.problem),
                "verification_steps": self.steps,
                "build_time": self.build_time,
                "entries": [_entry_document(e) for e in self.entries],
            }
        )


# --------------------------------------------------------------------------- verification
@dataclass(frozen=True)
class _Check:
    """What a verification worker needs (picklable, canonical for the journal's digest)."""

    robot: RobotSpec
    alpha: tuple
    outputs: object
    theta_plus: float
    theta_minus: float
    steps: int
    target_speed: float
    speed_tolerance: float
    mu: float
    u_max: tuple[float, ...]
    scuff_band: tuple[float, float]


def _swing_heights(biped: PlanarBiped, gait: BezierGait, step: Step, band) -> float:
    """Lowest swing-foot height [m] over the step's samples outside the scuff band (the band
    is where straight legs cross and may brush the ground)."""
    omap = gait.outputs
    c = np.asarray(omap.c)
    q = step.x[:, : biped.nq]
    s = (q @ c + omap.phase_offset - gait.theta_plus) / gait.delta_theta
    outside = (s < band[0]) | (s > band[1])
    if not outside.any():
        return math.inf
    return float(min(biped.swing_foot_position(qi)[1] for qi in q[outside]))


def _verify(check: _Check) -> dict:
    """Walk the gait from its orbit and analyse it; the figures and the verdict as a dict."""
    biped = build_robot(check.robot)
    gait = BezierGait(
        np.array(check.alpha), check.theta_plus, check.theta_minus, outputs=check.outputs
    )
    out: dict[str, Any] = {"verified": False, "message": ""}
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    if not orbit.exists:
        out["message"] = f"no periodic orbit: {orbit.message}"
        return out
    residual = impact_invariance_residual(biped, gait)
    invariance = float(
        max(
            np.abs(residual.output_jump).max(),
            np.abs(residual.velocity_jump).max(),
            abs(residual.theta_jump),
        )
    )
    controller = FeedbackLinearization(biped, gait)
    options = SimulationOptions(mu=check.mu)
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    walk = simulate(biped, controller, x0, steps=check.steps, options=options)
    done = walk.finished_steps
    peaks = [
        float(max(np.abs(s.u[:, j]).max() for s in walk.steps)) if walk.steps else math.nan
        for j in range(biped.nu)
    ]
    friction = max((s.max_friction_ratio for s in walk.steps), default=math.nan)
    impact_friction = max((s.impact.friction_ratio for s in done), default=math.nan)
    height = min(
        (_swing_heights(biped, gait, s, check.scuff_band) for s in walk.steps), default=math.nan
    )
    poincare = poincare_analysis(biped, controller)
    out.update(
        measured_speed=walk.average_speed,
        peak_torque=peaks,
        status=walk.status.value,
        walk_message=walk.message,
        invariance_residual=invariance,
        max_friction_ratio=float(friction),
        max_impact_friction_ratio=float(impact_friction),
        min_swing_height=float(height),
        torque_ratio=[p / u for p, u in zip(peaks, check.u_max, strict=True)],
        spectral_radius=poincare.spectral_radius,
        poincare_converged=poincare.converged,
    )
    failures = []
    if not walk.completed:
        failures.append(f"the walk failed: {walk.message}")
    if not invariance <= INVARIANCE_TOLERANCE:
        failures.append(f"impact invariance residual {invariance:.3g} > {INVARIANCE_TOLERANCE:g}")
    if not (friction <= check.mu and impact_friction <= check.mu):
        failures.append(
            f"friction ratio {max(friction, impact_friction):.4g} outside the cone mu = {check.mu}"
        )
    if not height >= -options.ground_tolerance:
        failures.append(f"the swing foot goes {-1e3 * height:.3g} mm under the ground")
    for j, (p, u) in enumerate(zip(peaks, check.u_max, strict=True)):
        if not p <= u * (1.0 + TORQUE_LIMIT_TOLERANCE):
            failures.append(f"motor {j} peak torque {p:.4g} N m > limit {u:.4g} N m")
    measured = walk.average_speed
    allowed = check.speed_tolerance + SPEED_MEASUREMENT_SLACK
    if not abs(measured - check.target_speed) <= allowed:
        failures.append(
            f"measured speed {measured:.5f} m/s is not {check.target_speed:g} +- {allowed:.3g}"
        )
    if not poincare.stable:
        failures.append(f"not stable (full-order Poincare map: {poincare.message})")
    out["verified"] = not failures
    out["message"] = "; ".join(failures) if failures else "verified"
    return out


# -------------------------------------------------------------------------------- building
#: The fastest speed (and the largest step) a speed grid may name [m/s]: walking robots walk
#: well below it.
MAX_GRID_SPEED = 10.0


def speed_grid(low: float, high: float, step: float) -> np.ndarray:
    """Speeds from ``low`` to ``high`` (included when on the grid) every ``step`` [m/s].

    Raises:
        ParameterError: for non-finite or non-positive numbers, ``high < low`` or more than
            :data:`MAX_LIBRARY_SPEEDS` speeds.
    """
    for name, value in (("low", low), ("high", high), ("step", step)):
        if not (is_real(value) and math.isfinite(value) and 0 < value <= MAX_GRID_SPEED):
            raise ParameterError(
                f"the speed grid's {name} must be a number in (0, {MAX_GRID_SPEED:g}] m/s, got "
                f"{value!r}"
            )
    if high < low:
        raise ParameterError(f"the speed grid's high {high:g} m/s is below its low {low:g} m/s")
    span = (high - low) / step  # a float: a tiny step must not overflow an integer
    if not span + 1 <= MAX_LIBRARY_SPEEDS:
        raise ParameterError(
            f"{low:g} to {high:g} m/s every {step:g} m/s makes {span + 1:.3g} speeds; a library "
            f"holds at most {MAX_LIBRARY_SPEEDS}"
        )
    count = math.floor(span + 1e-9) + 1
    return np.round(low + step * np.arange(count), 12)


def _speeds(speeds: object) -> list[float]:
    try:
        values = np.atleast_1d(np.asarray(speeds, dtype=float))
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"speeds must be numbers [m/s], got {speeds!r}") from exc
    if values.ndim != 1 or values.size == 0:
        raise ParameterError("speeds must be a non-empty list of numbers [m/s]")
    if values.size > MAX_LIBRARY_SPEEDS:
        raise ParameterError(f"{values.size} speeds: a library holds at most {MAX_LIBRARY_SPEEDS}")
    if not (np.isfinite(values).all() and (values > 0).all()):
        raise ParameterError(f"speeds must be finite numbers > 0 m/s, got {values.tolist()}")
    return sorted({float(v) for v in values})


def _continuation(
    biped: PlanarBiped, speeds: list[float], base: GaitProblem, report: Callable[[], None]
) -> list[Any]:
    """One design (a :class:`GaitOptimizationResult`, or an error message) per speed, by
    continuation up and down from the middle speed."""
    builtin = tuple(GaitDesign(biped, base, warn=False).start())
    results: list[Any] = [None] * len(speeds)

    def solve(i: int, neighbour: GaitOptimizationResult | None) -> GaitOptimizationResult | None:
        """Design speed i from its neighbour (else the built-in start); the result if usable."""
        problem = replace(
            base, target_speed=speeds[i], start=tuple(neighbour.x) if neighbour else base.start
        )
        try:
            outcome: Any = solve_gait(
                biped,
                problem,
                starts=[builtin] if neighbour is not None else [],
                warm_start=neighbour.warm_start if neighbour is not None else None,
                phases=neighbour.extra_phases if neighbour is not None else (),
            )
        except BipedError as exc:
            outcome = f"the optimization could not start: {exc}"
        results[i] = outcome
        report()
        return outcome if _ok(outcome) else None

    middle = len(speeds) // 2
    order = sorted(range(len(speeds)), key=lambda i: (abs(i - middle), i))
    first, anchor = order[0], None
    for i in order:  # the middle speed, else the nearest one that can be designed cold
        anchor = solve(i, None)
        first = i
        if anchor is not None:
            break
    done = {i for i in order[: order.index(first) + 1]}
    last = anchor
    for i in range(first + 1, len(speeds)):  # up from the anchor ...
        if i not in done:
            last = solve(i, last) or last
    last = anchor
    for i in range(first - 1, -1, -1):  # ... and down from it
        if i not in done:
            last = solve(i, last) or last
    return results


def _ok(result: Any) -> bool:
    """A design worth verifying: it passes the dense check (converged or not)."""
    return not isinstance(result, str) and result is not None and result.dense_holds


def build_library(
    biped: PlanarBiped,
    speeds: Sequence[float],
    problem: GaitProblem | None = None,
    *,
    steps: int = DEFAULT_VERIFICATION_STEPS,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    journal: str | os.PathLike | None = None,
    run: RunOptions | None = None,
) -> GaitLibrary:
    """Design and verify one optimal gait per target speed, by continuation in speed.

    Args:
        biped: the robot.
        speeds: target speeds [m/s] (sorted and deduplicated; at most
            :data:`MAX_LIBRARY_SPEEDS`); see :func:`speed_grid`.
        problem: the design problem (``None``: the defaults); its ``target_speed`` is set per
            speed and its ``start`` is the warm start of the first speed only when the free
            optimum fails.
        steps: steps of each verification walk.
        scheduler: where the verifications run: ``None`` (local processes), ``"local"`` (an
            embedded Dask cluster) or ``"tcp://HOST:PORT"``.
        workers: processes for the verifications (``None``: every core).
        progress: called as ``progress(done, total)``: the optimizations, then the
            verifications (``total`` is twice the number of speeds).
        journal: a JSON-lines file keeping every finished verification (a rerun skips them).
        run: ``scheduler``, ``workers``, ``progress`` and ``journal`` as one
            :class:`~biped_pin.RunOptions` (give either it or those arguments).

    Returns:
        A :class:`GaitLibrary`; a speed that could not be optimized or verified is an entry with
        ``success`` False and a message (nothing raises for an infeasible speed).

    Raises:
        ParameterError: for bad speeds, problem, steps, scheduler, workers or journal.
    """
    t0 = time.perf_counter()
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    base = problem if problem is not None else GaitProblem()
    if not isinstance(base, GaitProblem):
        raise ParameterError(f"problem must be a GaitProblem, got {type(base).__name__}")
    targets = _speeds(speeds)
    if not isinstance(steps, int) or isinstance(steps, bool) or not 2 <= steps <= MAX_STEPS:
        raise ParameterError(f"steps must be an integer from 2 to {MAX_STEPS}, got {steps!r}")
    if steps > MAX_FULL_RECORD_STEPS:
        raise ParameterError(
            f"steps must be at most {MAX_FULL_RECORD_STEPS} (the verification records every "
            f"sample), got {steps}"
        )
    runs = RunOptions.resolve(
        run, workers=workers, progress=progress, scheduler=scheduler, journal=journal
    )
    progress = runs.progress
    design = GaitDesign(biped, base)  # the problem's limits, resolved for this robot
    total = 2 * len(targets)
    count = [0]

    def report() -> None:
        count[0] += 1
        if progress is not None:
            progress(count[0], total)

    results = _continuation(biped, targets, base, report)
    spec = robot_spec(biped)
    jobs, where = [], []
    for i, (v, r) in enumerate(zip(targets, results, strict=True)):
        if not _ok(r):
            continue
        g = r.gait
        check = _Check(
            robot=spec,
            alpha=tuple(map(tuple, g.alpha.tolist())),
            outputs=g.outputs,
            theta_plus=g.theta_plus,
            theta_minus=g.theta_minus,
            steps=steps,
            target_speed=v,
            speed_tolerance=base.speed_tolerance,
            mu=base.mu,
            u_max=tuple(float(u) for u in design.u_max),
            scuff_band=tuple(design.scuff_band),
        )
        jobs.append((check,))
        where.append(i)
    skipped = len(targets) - len(jobs)
    for _ in range(skipped):
        report()
    offset = count[0]

    def verified(done: int, _total: int) -> None:
        if progress is not None:
            progress(offset + done, total)

    checks = distribute(_verify, jobs, run=dataclasses.replace(runs, progress=verified))
    by_index = dict(zip(where, checks, strict=True))
    entries = []
    for i, (v, r) in enumerate(zip(targets, results, strict=True)):
        entries.append(_entry(biped, v, r, by_index.get(i)))
    return GaitLibrary(
        entries=tuple(entries),
        robot=robot_record(biped),
        problem=replace(base, target_speed=None, start=None),
        steps=steps,
        version=__version__,
        build_time=time.perf_counter() - t0,
    )


def _entry(biped: PlanarBiped, speed: float, result: Any, check: dict | None) -> LibraryEntry:
    if result is None or isinstance(result, str):
        return LibraryEntry(speed, False, False, result or "not optimized")
    o = result.orbit
    common = {
        "cost": float(result.cost),
        "speed": float(o.speed),
        "period": float(o.period),
        "step_length": float(o.step_length),
        "slope": float(o.slope),
        "iterations": int(result.iterations),
        "cost_of_transport": float(o.cost_of_transport),
        "active": tuple(result.active),
        "solver_status": result.solver_status,
        "x": tuple(float(v) for v in result.x),
    }
    if not result.dense_holds:
        return LibraryEntry(speed, False, False, f"not optimized: {result.message}", **common)
    document = to_json(gait_document(result.gait, biped))
    gait = gait_from_document(document, "library gait")
    check = check or {}
    message = str(check.get("message", "not verified"))
    if not result.converged and check.get("verified", False):
        message += (
            f" (kept: it passes every check although the solver ended with {result.solver_status})"
        )
    return LibraryEntry(
        speed,
        True,
        bool(check.get("verified", False)),
        message,
        gait=gait,
        measured_speed=float(check.get("measured_speed", math.nan)),
        peak_torque=tuple(float(t) for t in check.get("peak_torque", ())),
        spectral_radius=float(check.get("spectral_radius", math.nan)),
        checks={k: v for k, v in check.items() if k not in ("verified", "message")},
        document=document,
        **common,
    )


# ------------------------------------------------------------------------------ file format
def _problem_document(problem: GaitProblem) -> dict:
    return json.loads(json.dumps(dataclasses.asdict(problem)))


def _tuples(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    return value


def _entry_document(e: LibraryEntry) -> dict:
    return {
        "target_speed": e.target_speed,
        "optimized": e.optimized,
        "verified": e.verified,
        "success": e.success,
        "message": e.message,
        "cost": e.cost,
        "speed": e.speed,
        "measured_speed": e.measured_speed,
        "period": e.period,
        "step_length": e.step_length,
        "peak_torque": list(e.peak_torque),
        "slope": e.slope,
        "stability_margin": e.stability_margin,
        "spectral_radius": e.spectral_radius,
        "iterations": e.iterations,
        "cost_of_transport": e.cost_of_transport,
        "active": list(e.active),
        "solver_status": e.solver_status,
        "x": list(e.x),
        "checks": to_json(e.checks),
        "gait": e.document,
    }


def _figure(doc: dict, key: str, where: str) -> float:
    value = doc.get(key)
    if value is None:
        return math.nan  # written as null: NaN
    if not is_real(value):
        raise GaitError(f"{where}: field '{key}' must be a number or null, got {value!r}")
    return float(value)


def _flag(doc: dict, key: str, where: str) -> bool:
    value = doc.get(key)
    if not isinstance(value, bool):
        raise GaitError(f"{where}: field '{key}' must be true or false, got {value!r}")
    return value


def _numbers(doc: dict, key: str, where: str) -> tuple[float, ...]:
    value = doc.get(key, [])
    if not isinstance(value, list) or not all(is_real(v) or v is None for v in value):
        raise GaitError(f"{where}: field '{key}' must be a list of numbers")
    return tuple(math.nan if v is None else float(v) for v in value)


def _names(doc: dict, key: str, where: str) -> tuple[str, ...]:
    value = doc.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise GaitError(f"{where}: field '{key}' must be a list of strings")
    return tuple(value)


def library_from_document(doc: Any, where: str = "gait library") -> GaitLibrary:
    """Validate a parsed library document and build its :class:`GaitLibrary`.

    Raises:
        GaitError: naming the first field that is missing or wrong.
    """
    if not isinstance(doc, dict):
        raise GaitError(f"{where}: the top level must be a JSON object")
    if doc.get("format") != LIBRARY_FORMAT:
        raise GaitError(
            f"{where}: field 'format' is {doc.get('format')!r}, expected {LIBRARY_FORMAT!r}"
        )
    version = doc.get("format_version")
    if version != LIBRARY_VERSION or isinstance(version, bool):
        raise GaitError(
            f"{where}: format_version {version!r} is not supported (this biped-pin reads "
            f"version {LIBRARY_VERSION})"
        )
    robot = doc.get("robot")
    if not isinstance(robot, dict) or not isinstance(robot.get("urdf_sha256"), str):
        raise GaitError(f"{where}: field 'robot' must be an object with the robot's urdf_sha256")
    raw_problem = doc.get("problem")
    if not isinstance(raw_problem, dict):
        raise GaitError(f"{where}: field 'problem' must be an object of GaitProblem fields")
    try:
        problem = GaitProblem.from_mapping(raw_problem, f"{where}: field 'problem'")
    except BipedError as exc:
        raise GaitError(f"{where}: field 'problem' is not a valid GaitProblem: {exc}") from exc
    steps = doc.get("verification_steps")
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
        raise GaitError(f"{where}: field 'verification_steps' must be a positive integer")
    raw_entries = doc.get("entries")
    if not isinstance(raw_entries, list):
        raise GaitError(f"{where}: field 'entries' must be a list")
    if len(raw_entries) > MAX_LIBRARY_SPEEDS:
        raise GaitError(f"{where}: {len(raw_entries)} entries, at most {MAX_LIBRARY_SPEEDS}")
    entries = []
    for i, e in enumerate(raw_entries):
        at = f"{where}: entry {i}"
        if not isinstance(e, dict):
            raise GaitError(f"{at} must be an object")
        target = _figure(e, "target_speed", at)
        if not (math.isfinite(target) and target > 0):
            raise GaitError(f"{at}: field 'target_speed' must be a number > 0")
        message = e.get("message")
        if not isinstance(message, str):
            raise GaitError(f"{at}: field 'message' must be a string")
        optimized, verified = _flag(e, "optimized", at), _flag(e, "verified", at)
        raw_gait = e.get("gait")
        gait = None
        if raw_gait is not None:
            gait = gait_from_document(raw_gait, f"{at}: gait")
            if gait.metadata["model"].get("urdf_sha256") != robot["urdf_sha256"]:
                raise GaitError(f"{at}: the gait was designed for another robot than the library")
        elif optimized:
            raise GaitError(f"{at}: an optimized entry needs its 'gait'")
        checks = e.get("checks", {})
        if not isinstance(checks, dict):
            raise GaitError(f"{at}: field 'checks' must be an object")
        iterations = e.get("iterations", 0)
        if not isinstance(iterations, int) or isinstance(iterations, bool):
            raise GaitError(f"{at}: field 'iterations' must be an integer")
        entries.append(
            LibraryEntry(
                target_speed=target,
                optimized=optimized,
                verified=verified,
                message=message,
                gait=gait,
                cost=_figure(e, "cost", at),
                speed=_figure(e, "speed", at),
                measured_speed=_figure(e, "measured_speed", at),
                period=_figure(e, "period", at),
                step_length=_figure(e, "step_length", at),
                peak_torque=_numbers(e, "peak_torque", at),
                slope=_figure(e, "slope", at),
                spectral_radius=_figure(e, "spectral_radius", at),
                iterations=iterations,
                cost_of_transport=_figure(e, "cost_of_transport", at),
                active=_names(e, "active", at),
                solver_status=str(e.get("solver_status", "")),
                x=_numbers(e, "x", at),
                checks=checks,
                document=raw_gait,
            )
        )
    targets = [e.target_speed for e in entries]
    if targets != sorted(set(targets)):
        raise GaitError(f"{where}: the entries' target speeds must increase strictly")
    version_text = doc.get("package_version")
    return GaitLibrary(
        entries=tuple(entries),
        robot=robot,
        problem=problem,
        steps=steps,
        version=version_text if isinstance(version_text, str) else "?",
        build_time=_figure(doc, "build_time", where),
    )


def save_library(library: GaitLibrary, path: str | os.PathLike) -> Path:
    """Write ``library`` to ``path`` as one JSON file, atomically.

    Every gait inside is a complete gait document (:func:`~biped_pin.load_gait` format).

    Raises:
        GaitError: when the folder does not exist or cannot be written.
    """
    if not isinstance(library, GaitLibrary):
        raise GaitError(f"library must be a GaitLibrary, got {type(library).__name__}")
    dest = as_path(path, "path")
    text = json.dumps(library.to_document(), indent=1, allow_nan=False) + "\n"
    return atomic_write_text(dest, text, GaitError, "gait library")


def load_library(path: str | os.PathLike, biped: PlanarBiped | None = None) -> GaitLibrary:
    """Read a gait library written by :func:`save_library`.

    Args:
        path: the JSON file.
        biped: the robot to use it with; when given, a library designed for another robot (URDF
            or description) is an error.

    Raises:
        GaitError: for a missing or unreadable file, invalid JSON, any invalid field, or a
            library of another robot than ``biped``.
    """
    p = as_path(path, "path")
    text = read_text_file(p, "gait library", GaitError)
    doc = parse_json(text, f"gait library {p}", GaitError)
    library = library_from_document(doc, f"gait library {p}")
    if biped is not None:
        why = library_mismatch(library, biped)
        if why is not None:
            raise GaitError(f"gait library {p}: {why}")
    return library


def library_mismatch(library: GaitLibrary, biped: PlanarBiped) -> str | None:
    """Why ``library`` was not designed for ``biped`` (another URDF or description), or None."""
    from ..hzd.gait_io import robot_mismatch

    if not isinstance(library, GaitLibrary):
        raise ParameterError(f"library must be a GaitLibrary, got {type(library).__name__}")
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    digest = library.robot.get("urdf_sha256")
    if digest != urdf_digest(biped):
        return (
            f"the library was designed for robot '{library.name}' with another URDF "
            f"(sha256 {str(digest)[:12]}...) than {biped.source}"
        )
    for e in library.entries:
        if e.gait is not None:
            why = robot_mismatch(e.gait, biped)
            if why is not None:
                return why
    return None


# ---------------------------------------------------------------------------- speed change
@dataclass(frozen=True)
class SpeedChangeWalk:
    """A walk through a schedule of speeds, one library gait per segment.

    Attributes:
        status: how the walk ended (:attr:`WalkStatus.COMPLETED` when every step was taken).
        message: the same in words.
        steps: every step, numbered from 0, times continuous across segments [s] and stance
            feet continuous along the ground [m].
        segment: for each step, the index of its schedule segment.
        target_speed: for each step, the target speed of the gait it used [m/s].
        walks: each segment's own :class:`WalkResult` (times from 0).
    """

    status: WalkStatus
    message: str
    steps: list[Step]
    segment: tuple[int, ...]
    target_speed: tuple[float, ...]
    walks: list[WalkResult] = field(repr=False)

    def __repr__(self) -> str:
        return compact_repr(self, "status", "steps", "target_speed", "message")

    @property
    def completed(self) -> bool:
        """True when every scheduled step was taken."""
        return self.status is WalkStatus.COMPLETED

    @property
    def finished_steps(self) -> list[Step]:
        """The steps that ended in a touchdown and a valid impact."""
        return [s for s in self.steps if s.x_plus is not None]

    @property
    def step_speeds(self) -> np.ndarray:
        """Each finished step's speed, step length over period [m/s]."""
        return np.array([s.step_length / s.period for s in self.finished_steps])

    def average_speed(self, last: int | None = None) -> float:
        """Distance over time of the last ``last`` finished steps (all when None) [m/s]."""
        done = self.finished_steps if last is None else self.finished_steps[-last:]
        if not done:
            return math.nan
        return float(sum(s.step_length for s in done) / sum(s.period for s in done))


def _schedule(schedule: object) -> list[tuple[float, int]]:
    hint = "schedule must be a list of (speed [m/s], steps) pairs"
    if not isinstance(schedule, (list, tuple)) or not schedule:
        raise ParameterError(f"{hint}, got {schedule!r}")
    out = []
    for item in schedule:
        if not isinstance(item, (list, tuple)) or len(item) != 2:
            raise ParameterError(f"{hint}, got item {item!r}")
        speed, steps = item
        if not (is_real(speed) and math.isfinite(speed) and speed > 0):
            raise ParameterError(f"{hint}: speed must be a number > 0, got {speed!r}")
        if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
            raise ParameterError(f"{hint}: steps must be a positive integer, got {steps!r}")
        out.append((float(speed), steps))
    return out


def walk_speed_schedule(
    biped: PlanarBiped,
    library: GaitLibrary,
    schedule: Sequence[tuple[float, int]],
    x0: object | None = None,
    controller: FeedbackLinearization | None = None,
    options: SimulationOptions | None = None,
) -> SpeedChangeWalk:
    """Walk a schedule of speeds, switching the controller's gait between steps.

    Each segment ``(speed, steps)`` walks ``steps`` steps on the library's verified gait nearest
    ``speed``, starting from the previous segment's last post-impact state.

    Args:
        biped: the robot (the library's).
        library: the gaits.
        schedule: ``[(speed [m/s], steps), ...]``.
        x0: the first post-impact state; ``None``: on the first gait's periodic orbit.
        controller: its gains are used with every gait (``None``: the default gains).
        options: simulator options.

    Returns:
        A :class:`SpeedChangeWalk`; a fall ends it early with its status (nothing raises).

    Raises:
        ParameterError: for a bad schedule, controller or options.
        GaitError: for a library of another robot, or one with no verified gait.
    """
    if not isinstance(library, GaitLibrary):
        raise ParameterError(f"library must be a GaitLibrary, got {type(library).__name__}")
    why = library_mismatch(library, biped)
    if why is not None:
        raise GaitError(why)
    plan = _schedule(schedule)
    total = sum(n for _, n in plan)
    opts = options if options is not None else SimulationOptions()
    if not isinstance(opts, SimulationOptions):
        raise ParameterError(f"options must be a SimulationOptions, got {type(opts).__name__}")
    limit = MAX_FULL_RECORD_STEPS if opts.record == "full" else MAX_STEPS
    if total > limit:
        raise ParameterError(f"the schedule has {total} steps; at most {limit} with this record")
    if controller is not None and not isinstance(controller, FeedbackLinearization):
        raise ParameterError(
            f"controller must be a FeedbackLinearization, got {type(controller).__name__}"
        )
    gaits = [library.gait_for(v) for v, _ in plan]
    targets = [library.entry_for(v).target_speed for v, _ in plan]
    base = controller if controller is not None else FeedbackLinearization(biped, gaits[0])
    if x0 is None:
        orbit = ZeroDynamics(biped, gaits[0]).periodic_orbit()
        if not orbit.exists:
            raise GaitError(f"the first gait has no periodic orbit: {orbit.message}")
        x = gaits[0].state(gaits[0].theta_plus, orbit.dtheta_plus)
    else:
        x = x0
    steps: list[Step] = []
    segment: list[int] = []
    speed: list[float] = []
    walks: list[WalkResult] = []
    t_offset = foot_offset = 0.0
    status, message = WalkStatus.COMPLETED, f"walked {total} steps on {len(plan)} gaits"
    for k, ((_, n), gait, target) in enumerate(zip(plan, gaits, targets, strict=True)):
        walk = simulate(biped, base.with_gait(gait), x, steps=n, options=opts)
        walks.append(walk)
        for s in walk.steps:
            steps.append(
                replace(
                    s,
                    index=len(steps),
                    t=s.t + t_offset,
                    stance_foot_x=s.stance_foot_x + foot_offset,
                )
            )
            segment.append(k)
            speed.append(target)
        if not walk.completed:
            status = walk.status
            message = f"segment {k} ({target:g} m/s): {walk.message}"
            break
        last = walk.steps[-1]
        t_offset = float(last.t[-1] + t_offset)
        foot_offset += walk.distance
        x = last.x_plus
    return SpeedChangeWalk(status, message, steps, tuple(segment), tuple(speed), walks)
