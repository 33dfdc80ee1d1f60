"""What a walk returns and how it is set up: options, steps, results, statuses and endings.

Shared by every simulation backend (:mod:`biped_pin.walking.backends`), so that they report
walks in the same records with the same words. Besides the public records, the module holds the
backends' internal API (documented, not re-exported by the package): :class:`Failure` codes,
:class:`Ending`, :func:`ending_of`, :func:`impact_ending`, :func:`make_step`,
:func:`walk_labels`, :func:`ended_walk` and :func:`batch_tables`.
"""

from __future__ import annotations

import csv
import enum
import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write
from .._repr import compact_repr
from .._validation import is_real, phase_band
from ..codec import to_json
from ..exceptions import DependencyError, ParameterError
from ..robot.impact import ImpactResult
from ..robot.terrain import Flat, Terrain

_FLAT = Flat()  # the default ground (frozen: one instance serves every options object)

__all__ = [
    "MAX_FULL_RECORD_STEPS",
    "MAX_STEPS",
    "RECORDS",
    "RISING_FOOT_PENETRATION",
    "BatchResult",
    "SimulationOptions",
    "Step",
    "WalkOutcome",
    "WalkResult",
    "WalkSeries",
    "WalkStatus",
]

GUARDS = ("foot", "phase")


class WalkStatus(enum.Enum):
    """How a walk ended."""

    COMPLETED = "completed"
    FELL = "fell"
    STALLED = "stalled"
    STANCE_FOOT_LIFTED = "stance foot lifted"
    STANCE_FOOT_SLIPPED = "stance foot slipped"
    IMPACT_INVALID = "impact invalid"
    INTEGRATION_FAILED = "integration failed"
    TIME_LIMIT = "time limit"
    CONTROLLER_FAILED = "controller failed"


#: Most steps one walk may ask for; recording every sample, fewer (memory: about 30 kB a step).
MAX_STEPS = 100_000
MAX_FULL_RECORD_STEPS = 5_000
RECORDS = ("full", "touchdowns")
#: A swing foot rising out of the ground from less than this depth is not a trip [m] (a robot
#: whose legs differ from the gait's design model starts a fraction of a millimetre under it).
RISING_FOOT_PENETRATION = 1e-3


@dataclass(frozen=True)
class SimulationOptions:
    """Tunables of :func:`simulate` (all validated).

    Attributes:
        guard: ``"foot"`` (the swing foot's height crosses zero from above, ahead of the stance
            foot, past the mid-stance band) or ``"phase"`` (s reaches 1, the report's choice).
        rtol: relative tolerance of the integrator [-].
        atol: absolute tolerance of the integrator [rad, rad/s].
        event_tolerance: touchdown time accuracy [s].
        max_step_duration: a step with no touchdown within this time has stalled [s].
        mu: friction coefficient of the stance foot and of the impact [-].
        scuff_band: phases where the legs cross and the swing foot may brush the ground; the foot
            guard is armed only past its upper end [-]. ``None`` takes the robot's: (0.4, 0.6)
            for straight legs (one joint per leg), none for legs with knees (armed past
            mid-step, s > 0.5).
        ground_tolerance: penetration of the swing foot before the band that is still not a
            trip [m].
        min_hip_height: the robot has fallen when the hip is lower than this fraction of its
            standing hip height [-] (0.6: 0.6 m for the 3-link biped).
        max_torso_lean: ... or the torso leans further from upright (either way) [rad].
        max_stance_angle: ... or the line from the stance foot to the hip leans further than
            this from vertical [rad] (for the 3-link biped ``|q1|``).
        min_normal_force: the stance foot lifts when the normal force drops below this [N].
        contact_checks: end the walk when the stance foot lifts or slips or an impact is
            invalid; ``False`` only records the forces (the report's code checked nothing, so
            reproducing it needs this off).
        max_walk_duration: the walk ends with status ``TIME_LIMIT`` when its simulated time
            reaches this [s] (bounds the wall time of very long walks).
        record: ``"full"`` keeps every accepted integrator sample of every step (at most
            :data:`MAX_FULL_RECORD_STEPS` steps); ``"touchdowns"`` keeps each step's first and
            last sample only, so memory grows by a few hundred bytes a step (at most
            :data:`MAX_STEPS`).
        terrain: the ground (:class:`~biped_pin.Flat` by default; :class:`~biped_pin.Slope`,
            :class:`~biped_pin.Ledge`, :class:`~biped_pin.Profile`): the foot guard is the swing
            foot's height above it, the contact checks and the impact are judged in its frame.
            Other than flat it needs ``guard="foot"`` and the pinocchio backend.
    """

    guard: str = "foot"
    rtol: float = 1e-9
    atol: float = 1e-10
    event_tolerance: float = 1e-12
    max_step_duration: float = 3.0
    mu: float = 0.6
    scuff_band: tuple[float, float] | None = None
    ground_tolerance: float = 1e-4
    min_hip_height: float = 0.6
    max_torso_lean: float = 1.2
    max_stance_angle: float = 1.2
    min_normal_force: float = 0.0
    contact_checks: bool = True
    max_walk_duration: float = 3600.0
    record: str = "full"
    terrain: Terrain = _FLAT

    def __post_init__(self) -> None:
        if not isinstance(self.terrain, Terrain):
            raise ParameterError(
                "terrain must be a Terrain (Flat, Slope, Ledge, Profile), got "
                f"{type(self.terrain).__name__}"
            )
        if self.guard == "phase" and not self.terrain.flat:
            raise ParameterError("a terrain other than flat needs guard='foot'")
        if self.record not in RECORDS:
            raise ParameterError(f"record must be one of {RECORDS}, got {self.record!r}")
        if self.guard not in GUARDS:
            raise ParameterError(f"guard must be one of {GUARDS}, got {self.guard!r}")
        for name in (
            "rtol", "atol", "event_tolerance", "max_step_duration", "mu", "max_walk_duration"
        ):  # fmt: skip
            value = getattr(self, name)
            if not (is_real(value) and math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
        for name in (
            "ground_tolerance",
            "min_hip_height",
            "max_torso_lean",
            "max_stance_angle",
            "min_normal_force",
        ):
            value = getattr(self, name)
            if not (is_real(value) and math.isfinite(value) and value >= 0):
                raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.min_hip_height >= 1.0:  # a fraction of the standing hip height
            raise ParameterError(
                "min_hip_height is a fraction of the standing hip height and must be < 1, got "
                f"{self.min_hip_height!r}"
            )
        if not isinstance(self.contact_checks, bool):
            raise ParameterError(
                f"contact_checks must be True or False, got {self.contact_checks!r}"
            )
        band = self.scuff_band
        if band is None:
            return
        object.__setattr__(self, "scuff_band", phase_band(band, "scuff_band"))


@dataclass(frozen=True)
class Step:
    """One step of a walk (continuous phase and the impact that ends it).

    Arrays are sampled at the integrator's accepted steps (and at the touchdown event).

    Attributes:
        index: step number, from 0.
        t: absolute time [s], shape (N,).
        x: states ``[q, dq]``, shape (N, 2 n).
        u: inputs [N m], shape (N, m).
        y, dy: virtual-constraint errors [rad] and rates [rad/s], shape (N, m).
        grf: ground reaction ``[F_T, F_N]`` on the stance foot [N], shape (N, 2).
        friction_ratio: ``|F_T| / F_N`` [-], shape (N,).
        saturated: True where the torque limit acted, shape (N,).
        stance_foot_x: world position of this step's stance foot [m].
        stance_foot_z: its height [m] (0 on flat ground; the terrain's height there otherwise).
        period: duration of the continuous phase [s] (NaN when it did not end in touchdown).
        x_minus: pre-impact state (None when the step did not end in touchdown).
        x_plus: post-impact state after the leg swap (None likewise).
        impact: the impact (impulse, lift-off velocity) or None.
        step_length: horizontal distance from the stance foot to the touchdown point [m].
        swing_height_at_touchdown: swing-foot height at the touchdown event [m].
        dtheta_minus: phase-variable rate at touchdown [rad/s] (NaN without touchdown).
        work: actuator work ``int sum |u_i dq_i| dt`` over the step [J], by the trapezoidal
            rule on every accepted integrator sample (also when only the ends are recorded).
        peak_torque: max ``|u|`` over every sample of the step [N m] (likewise).
        max_friction_ratio: max ``|F_T| / F_N`` over every sample of the step [-] (likewise).
    """

    index: int
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    grf: np.ndarray
    friction_ratio: np.ndarray
    saturated: np.ndarray
    stance_foot_x: float
    stance_foot_z: float = 0.0
    period: float = math.nan
    x_minus: np.ndarray | None = None
    x_plus: np.ndarray | None = None
    impact: ImpactResult | None = None
    step_length: float = math.nan
    swing_height_at_touchdown: float = math.nan
    dtheta_minus: float = math.nan
    work: float = math.nan
    peak_torque: float = math.nan
    max_friction_ratio: float = math.nan

    def __repr__(self) -> str:
        return compact_repr(
            self,
            "index",
            "t",
            "stance_foot_x",
            "period",
            "step_length",
            "dtheta_minus",
            "peak_torque",
        )

    @property
    def impulse(self) -> np.ndarray:
        """``[F_T, F_N]`` of the impact [N s] (NaN when there was none)."""
        return self.impact.impulse if self.impact is not None else np.full(2, np.nan)


class WalkOutcome:
    """What every walk record says (both simulators' and MuJoCo's): completed or not, and the
    steps that ended in a touchdown (records with ``status`` and ``steps``, each step with
    ``x_plus``)."""

    @property
    def completed(self) -> bool:
        """True when every requested step was taken."""
        return self.status is WalkStatus.COMPLETED  # type: ignore[attr-defined]

    @property
    def finished_steps(self) -> list:
        """The steps that ended in a touchdown and a valid impact."""
        return [s for s in self.steps if s.x_plus is not None]  # type: ignore[attr-defined]


#: Digits that give every float64 back exactly from text (``%.17g``).
CSV_DIGITS = 17


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, repr=False)
class WalkSeries:
    """A whole walk as one time series: every recorded sample of every step, in order.

    Made by :meth:`WalkResult.series` (new read-only arrays; the walk is not changed). Row ``i``
    of every array is one sample; ``N`` is the number of samples of all steps together.

    Impacts: a hybrid walk jumps at touchdown, and both sides of each jump are kept. The last
    sample of step ``k`` is its pre-impact state (:attr:`Step.x_minus`, in step ``k``'s
    coordinates) and the first sample of step ``k + 1`` is the state that step starts from
    (:attr:`Step.x_plus` of step ``k`` after the impact and the leg swap, and after the
    perturbation of :func:`~biped_pin.simulate` if one was given), at the same time: ``t`` is
    non-decreasing, not strictly increasing. Take one step with ``step_index == k``; the rows
    where a step starts are ``np.flatnonzero(np.diff(step_index)) + 1`` (and row 0).

    Coordinates: the states are those of the model (CONVENTIONS.md), with the stance foot at
    the origin, so each step is in its own stance leg's coordinates: after the leg swap the
    legs' coordinates trade places, and the stance foot moves ahead. :attr:`stance_foot_x` and
    :attr:`stance_foot_z` give the world position of each sample's stance foot: a point at
    ``p`` in the model's frame is at ``p + [stance_foot_x, stance_foot_z]`` in the world [m].
    With ``record="touchdowns"`` each step holds only its first and last sample.

    Attributes:
        t: absolute time [s], shape (N,).
        x: states ``[q, dq]`` [rad, rad/s], shape (N, 2 n), in each step's stance coordinates.
        u: inputs (generalized forces on :attr:`input_names`) [N m], shape (N, m).
        y, dy: virtual-constraint errors [rad] and rates [rad/s], shape (N, m) (NaN for a
            MuJoCo walk, which does not record them).
        grf: ground reaction ``[F_T, F_N]`` on the stance foot [N], shape (N, 2).
        phase: the phase variable ``theta = c . q + c0`` [rad] of the gait (``c`` and ``c0``
            are :attr:`WalkResult.phase_coefficients` and :attr:`WalkResult.phase_offset`),
            shape (N,); NaN when the walk does not carry them.
        phase_rate: ``dtheta / dt = c . dq`` [rad/s], shape (N,).
        saturated: True where the torque limit acted, shape (N,).
        step_index: the step each sample belongs to (:attr:`Step.index`), shape (N,).
        stance_leg: the physical leg on the ground, shape (N,): 0 for the robot's first leg
            (the stance leg of step 0), 1 for the other, on whose steps the model's first-leg
            coordinates hold that other leg (``step_index % 2``).
        stance_foot_x: world x of that step's stance foot [m], shape (N,).
        stance_foot_z: its height [m], shape (N,) (0 on flat ground).
        coordinate_names: names of the n coordinates (the columns of ``q`` and ``dq``).
        input_names: names of the m inputs (the columns of ``u``).
        output_names: names of the m outputs (the columns of ``y`` and ``dy``).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    grf: np.ndarray
    phase: np.ndarray
    phase_rate: np.ndarray
    saturated: np.ndarray
    step_index: np.ndarray
    stance_leg: np.ndarray
    stance_foot_x: np.ndarray
    stance_foot_z: np.ndarray
    coordinate_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]

    def __repr__(self) -> str:
        steps = len(np.unique(self.step_index))
        span = f"{self.t[0]:.4g}..{self.t[-1]:.4g} s" if len(self) else "empty"
        return f"WalkSeries(samples={len(self)}, steps={steps}, t={span})"

    def __len__(self) -> int:
        return len(self.t)

    @property
    def q(self) -> np.ndarray:
        """Configurations [rad], shape (N, n) (a view of :attr:`x`)."""
        return self.x[:, : len(self.coordinate_names)]

    @property
    def dq(self) -> np.ndarray:
        """Velocities [rad/s], shape (N, n) (a view of :attr:`x`)."""
        return self.x[:, len(self.coordinate_names) :]

    def columns(self) -> tuple[str, ...]:
        """The table's column names with their units, in order: ``step``, ``stance_leg``,
        ``t [s]``, ``stance_foot_x [m]``, ``stance_foot_z [m]``, ``theta [rad]``,
        ``dtheta [rad/s]``, per coordinate ``<name> [rad]`` then per coordinate
        ``d<name> [rad/s]``, per input ``u_<name> [N m]``, per output ``y_<name> [rad]`` then
        ``dy_<name> [rad/s]``, ``F_T [N]``, ``F_N [N]``, ``saturated`` (0 or 1)."""
        return (
            "step",
            "stance_leg",
            "t [s]",
            "stance_foot_x [m]",
            "stance_foot_z [m]",
            "theta [rad]",
            "dtheta [rad/s]",
            *(f"{c} [rad]" for c in self.coordinate_names),
            *(f"d{c} [rad/s]" for c in self.coordinate_names),
            *(f"u_{i} [N m]" for i in self.input_names),
            *(f"y_{o} [rad]" for o in self.output_names),
            *(f"dy_{o} [rad/s]" for o in self.output_names),
            "F_T [N]",
            "F_N [N]",
            "saturated",
        )

    def _blocks(self) -> list[np.ndarray]:
        """The table's columns as 2-D blocks, in the order of :meth:`columns`."""
        vectors = (
            self.step_index,
            self.stance_leg,
            self.t,
            self.stance_foot_x,
            self.stance_foot_z,
            self.phase,
            self.phase_rate,
        )
        return [
            *(v[:, None] for v in vectors),
            self.x,
            self.u,
            self.y,
            self.dy,
            self.grf,
            self.saturated[:, None],
        ]

    def table(self) -> np.ndarray:
        """Every column of :meth:`columns` as floats, shape (N, number of columns) (the step
        index, the stance leg and ``saturated`` as whole numbers)."""
        return np.hstack([b.astype(float) for b in self._blocks()])

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write the table as CSV: one header line of :meth:`columns`, then one line a sample,
        every number with 17 significant digits (read back exactly), NaN as ``nan``.

        The file appears complete or not at all (written to a temporary name and renamed).
        No pandas needed; ``np.loadtxt(path, delimiter=",", skiprows=1)`` reads it back.

        Args:
            path: the file to write; its folder must exist.

        Returns:
            The path written.

        Raises:
            ParameterError: when the folder does not exist or the file cannot be written.
        """
        header = io.StringIO()
        csv.writer(header, lineterminator="\n").writerow(self.columns())
        table = self.table()

        def write(tmp: str) -> None:
            with open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write(header.getvalue())
                np.savetxt(fh, table, fmt=f"%.{CSV_DIGITS}g", delimiter=",")

        return atomic_write(path, write, ParameterError, "the walk's CSV", suffix=".csv")

    def to_dataframe(self) -> Any:  # a pandas.DataFrame: pandas is optional, so not imported
        """The table as a ``pandas.DataFrame``: the columns of :meth:`columns`, one row a sample
        (``step`` and ``stance_leg`` as integers, ``saturated`` as booleans, the rest as
        floats), in new arrays.

        Raises:
            DependencyError: when pandas is not installed (``pip install pandas``, or the
                extra ``biped-pin[pandas]``).
        """
        try:
            import pandas
        except ImportError as exc:
            raise DependencyError(
                "to_dataframe needs pandas: pip install pandas (or pip install "
                f"'biped-pin[pandas]'; to_csv needs no pandas); importing it failed: {exc}"
            ) from exc
        columns = [column.copy() for block in self._blocks() for column in block.T]
        return pandas.DataFrame(dict(zip(self.columns(), columns, strict=True)))


def walk_series(walk: WalkResult) -> WalkSeries:
    """The :class:`WalkSeries` of ``walk`` (see :meth:`WalkResult.series`)."""
    steps = walk.steps
    n = len(walk.coordinate_names) or (steps[0].x.shape[1] // 2 if steps else 0)
    m = len(walk.input_names) or (steps[0].u.shape[1] if steps else 0)
    names = walk.coordinate_names or tuple(f"q{i + 1}" for i in range(n))
    inputs = walk.input_names or tuple(f"u{i + 1}" for i in range(m))
    outputs = walk.output_names or tuple(f"y{i + 1}" for i in range(m))

    def join(get, width: int, dtype: type = float) -> np.ndarray:
        if not steps:
            return np.zeros((0, width) if width else 0, dtype=dtype)
        return np.concatenate([np.asarray(get(s), dtype=dtype) for s in steps])

    def per_step(get, dtype: type = float) -> np.ndarray:
        return join(lambda s: np.full(len(s.t), get(s), dtype=dtype), 0, dtype)

    x = join(lambda s: s.x, 2 * n)
    step_index = per_step(lambda s: s.index, int)
    if len(walk.phase_coefficients) == n:
        c = np.asarray(walk.phase_coefficients, dtype=float)
        phase = x[:, :n] @ c + walk.phase_offset
        rate = x[:, n:] @ c
    else:  # a record without the gait's phase
        phase = np.full(len(x), np.nan)
        rate = np.full(len(x), np.nan)
    return WalkSeries(
        t=_read_only(join(lambda s: s.t, 0)),
        x=_read_only(x),
        u=_read_only(join(lambda s: s.u, m)),
        y=_read_only(join(lambda s: s.y, m)),
        dy=_read_only(join(lambda s: s.dy, m)),
        grf=_read_only(join(lambda s: s.grf, 2)),
        phase=_read_only(phase),
        phase_rate=_read_only(rate),
        saturated=_read_only(join(lambda s: s.saturated, 0, bool)),
        step_index=_read_only(step_index),
        stance_leg=_read_only(step_index % 2),
        stance_foot_x=_read_only(per_step(lambda s: s.stance_foot_x)),
        stance_foot_z=_read_only(per_step(lambda s: s.stance_foot_z)),
        coordinate_names=tuple(names),
        input_names=tuple(inputs),
        output_names=tuple(outputs),
    )


@dataclass(frozen=True)
class WalkResult(WalkOutcome):
    """The outcome of :func:`simulate`.

    Attributes:
        status: how the walk ended; :attr:`WalkStatus.COMPLETED` for all requested steps.
        message: the same in words, with the step and time.
        steps: the steps, the last one possibly unfinished.
        failed_step: index of the step where the walk ended early (None when completed).
        failed_time: time of the failure [s] (None when completed).
        options: the options used.
    """

    status: WalkStatus
    message: str
    steps: list[Step]
    failed_step: int | None
    failed_time: float | None
    options: SimulationOptions
    robot_mass: float = field(default=math.nan, repr=False)
    gravity: float = field(default=math.nan, repr=False)
    input_matrix: np.ndarray | None = field(default=None, repr=False)
    coordinate_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    phase_coefficients: tuple[float, ...] = ()
    phase_offset: float = 0.0

    def __repr__(self) -> str:
        # One line: the steps hold every sample (tens of kB); they are in ``steps``.
        return (
            f"WalkResult(status={self.status.value!r}, steps={len(self.steps)}, "
            f"failed_step={self.failed_step}, message={self.message!r})"
        )

    @property
    def distance(self) -> float:
        """Distance walked: sum of the finished steps' lengths [m]."""
        return float(sum(s.step_length for s in self.finished_steps))

    @property
    def total_time(self) -> float:
        """Time from the start to the end of the walk [s]."""
        return float(self.steps[-1].t[-1] - self.steps[0].t[0]) if self.steps else 0.0

    @property
    def average_speed(self) -> float:
        """Distance over the time of the finished steps [m/s]."""
        done = self.finished_steps
        if not done:
            return math.nan
        return self.distance / float(sum(s.period for s in done))

    @property
    def cost_of_transport(self) -> float:
        """Mechanical cost of transport ``int sum |u_i dq_i| dt / (m g distance)`` [-].

        The finished steps' :attr:`Step.work` (trapezoidal rule on every accepted integrator
        sample, whatever was recorded).
        """
        done = self.finished_steps
        if not done or self.distance <= 0:
            return math.nan
        work = float(sum(s.work for s in done))
        return work / (self.robot_mass * self.gravity * self.distance)

    def series(self) -> WalkSeries:
        """The whole walk as one time series (every step's samples in order, both sides of each
        impact kept, in each step's stance coordinates; see :class:`WalkSeries`).

        New read-only arrays on each call; the walk is not changed.
        """
        return walk_series(self)

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write :meth:`series` as CSV, all or nothing (see :meth:`WalkSeries.to_csv`)."""
        return self.series().to_csv(path)

    def to_dataframe(self) -> Any:  # a pandas.DataFrame: pandas is optional, so not imported
        """:meth:`series` as a pandas DataFrame (see :meth:`WalkSeries.to_dataframe`).

        Raises:
            DependencyError: when pandas is not installed.
        """
        return self.series().to_dataframe()

    def to_dict(self) -> dict:
        """The walk's figures as strict JSON (:func:`~biped_pin.codec.to_json`, NaN as null;
        ``biped-pin walk --json``): ``status`` and ``message``; per step ``index``,
        ``dtheta_minus`` [rad/s], ``period`` [s], ``step_length`` [m], ``peak_torque`` [N m],
        ``max_friction_ratio`` [-] and ``impulse`` [N s]; ``distance`` [m], ``average_speed``
        [m/s] and ``cost_of_transport`` [-]. The samples are in :meth:`series`."""
        return to_json(
            {
                "status": self.status.value,
                "message": self.message,
                "steps": [
                    {
                        "index": s.index,
                        "dtheta_minus": s.dtheta_minus,
                        "period": s.period,
                        "step_length": s.step_length,
                        "peak_torque": s.peak_torque,
                        "max_friction_ratio": s.max_friction_ratio,
                        "impulse": s.impulse,
                    }
                    for s in self.steps
                ],
                "distance": self.distance,
                "average_speed": self.average_speed,
                "cost_of_transport": self.cost_of_transport,
            }
        )

    def x_minus(self) -> np.ndarray:
        """Pre-impact states of the finished steps, shape (k, 2 n)."""
        width = self.steps[0].x.shape[1] if self.steps else 0
        return np.array([s.x_minus for s in self.finished_steps]).reshape(-1, width)

    def summary(self) -> str:
        """A per-step table and the final status."""
        header = ("step", "dtheta- [rad/s]", "period [s]", "length [m]", "peak |u| [N m]")
        widths = (4, 16, 11, 11, 15)
        lines = [" ".join(f"{h:>{w}}" for h, w in zip(header, widths, strict=True))]
        for s in self.steps:
            lines.append(
                f"{s.index:>4} {s.dtheta_minus:>16.6f} {s.period:>11.6f} {s.step_length:>11.5f} "
                f"{s.peak_torque:>15.3f}"
            )
        lines.append(f"status: {self.status.value}: {self.message}")
        if self.finished_steps:
            lines.append(
                f"distance {self.distance:.4f} m, average speed {self.average_speed:.4f} m/s, "
                f"cost of transport {self.cost_of_transport:.4f}"
            )
        return "\n".join(lines)


@dataclass(frozen=True)
class Ending:
    """Why and when a walk ended early (the backends' internal API: each backend reports its
    endings with it, so that every backend words them alike)."""

    status: WalkStatus
    reason: str
    t: float


class Failure(enum.IntEnum):
    """The ways a step ends early, as codes (the backends' internal API; the compiled
    backend's kernels return these numbers)."""

    NONE = 0
    HIP = 1
    LEAN = 2
    STANCE = 3
    ROCK = 4
    TRIP = 5
    LIFT = 6
    SLIP = 7
    INTEGRATOR = 8
    TIME_STEP = 9
    STALL = 10
    IMPACT = 11
    TIME_WALK = 12
    CONTROLLER = 13
    RISER = 14


STATUS_OF_FAILURE = {
    Failure.HIP: WalkStatus.FELL,
    Failure.LEAN: WalkStatus.FELL,
    Failure.STANCE: WalkStatus.FELL,
    Failure.ROCK: WalkStatus.FELL,
    Failure.TRIP: WalkStatus.FELL,
    Failure.LIFT: WalkStatus.STANCE_FOOT_LIFTED,
    Failure.SLIP: WalkStatus.STANCE_FOOT_SLIPPED,
    Failure.INTEGRATOR: WalkStatus.INTEGRATION_FAILED,
    Failure.TIME_STEP: WalkStatus.TIME_LIMIT,
    Failure.STALL: WalkStatus.STALLED,
    Failure.IMPACT: WalkStatus.IMPACT_INVALID,
    Failure.TIME_WALK: WalkStatus.TIME_LIMIT,
    Failure.CONTROLLER: WalkStatus.CONTROLLER_FAILED,
    Failure.RISER: WalkStatus.FELL,
}


def ending_of(code: int, figure: float, t: float, opts: SimulationOptions) -> Ending:
    """The ending of a failure code and its figure (hip height, lean, phase, force, ratio)."""
    code = Failure(code)
    reason = {
        Failure.HIP: lambda: f"the hip dropped to {figure:.3f} m",
        Failure.LEAN: lambda: f"the torso leans {figure:+.3f} rad from upright",
        Failure.STANCE: lambda: f"the stance leg is {figure:+.3f} rad from vertical (foot to hip)",
        Failure.ROCK: lambda: (
            f"the robot rocked back past the start of the step (s = {figure:.3f}) and its swing "
            "foot struck the ground behind: it stalled and fell back"
        ),
        Failure.TRIP: lambda: (
            f"the swing foot struck the ground before mid-stance (s = {figure:.3f}): tripped"
        ),
        Failure.LIFT: lambda: f"the stance foot's normal force is {figure:.3f} N",
        Failure.SLIP: lambda: f"|F_T|/F_N = {figure:.3f} exceeds mu = {opts.mu}",
        Failure.INTEGRATOR: lambda: "the integrator failed",
        Failure.TIME_STEP: lambda: (
            f"the walk reached max_walk_duration = {opts.max_walk_duration:g} s"
        ),
        Failure.TIME_WALK: lambda: (
            f"the walk reached max_walk_duration = {opts.max_walk_duration:g} s"
        ),
        Failure.STALL: lambda: (
            f"no touchdown within {opts.max_step_duration} s (the robot stalled)"
        ),
        Failure.CONTROLLER: lambda: "the controller could not compute its law",
        Failure.RISER: lambda: (
            f"the swing foot struck the riser of a step up at x = {figure:.3f} m: tripped"
        ),
    }[code]()
    return Ending(STATUS_OF_FAILURE[code], reason, t)


def impact_ending(impact: ImpactResult, t: float, opts: SimulationOptions) -> Ending:
    """The ending of an invalid impact at time ``t`` [s], with its impulse in words."""
    why = (
        f"impulse F_N = {impact.normal_impulse:.4g} N s, |F_T|/F_N = "
        f"{impact.friction_ratio:.3f} (mu = {opts.mu}), new swing foot vz = "
        f"{impact.swing_foot_velocity[1]:+.4f} m/s"
    )
    return Ending(WalkStatus.IMPACT_INVALID, why, t)


def make_step(
    index: int,
    t: np.ndarray,
    x: np.ndarray,
    info: np.ndarray,
    m: int,
    foot_x: float,
    figures: tuple[float, float, float],
    extra: dict,
) -> Step:
    """A :class:`Step` from its recorded samples and its figures (work, peak, ratio)."""
    grf = info[:, 3:5]
    fn = grf[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(fn > 0, np.abs(grf[:, 0]) / fn, np.inf)
    work, peak, worst = figures
    return Step(
        index=index,
        t=t,
        x=x,
        u=info[:, 8 : 8 + m].copy(),
        y=info[:, 8 + m : 8 + 2 * m].copy(),
        dy=info[:, 8 + 2 * m : 8 + 3 * m].copy(),
        grf=grf.copy(),
        friction_ratio=ratio,
        saturated=info[:, 5].astype(bool),
        stance_foot_x=foot_x,
        work=work,
        peak_torque=peak,
        max_friction_ratio=worst,
        **extra,
    )


def walk_labels(biped, controller) -> dict:
    """The robot's figures and names a walk record carries (for its plots and tables)."""
    omap = controller.gait.outputs
    return {
        "robot_mass": biped.total_mass,
        "gravity": biped.gravity,
        "input_matrix": biped.input_matrix,
        "coordinate_names": tuple(biped.coordinate_names),
        "input_names": tuple(biped.input_names),
        "output_names": tuple(omap.outputs),
        "phase_coefficients": tuple(omap.phase),
        "phase_offset": omap.phase_offset,
    }


def ended_walk(done, failure: Ending, k: int, opts, biped, controller) -> WalkResult:
    """The :class:`WalkResult` of a walk that ended early at step ``k`` with ``done`` steps."""
    return WalkResult(
        status=failure.status,
        message=f"{failure.status.value} at step {k}, t = {failure.t:.4f} s: {failure.reason}",
        steps=done,
        failed_step=k,
        failed_time=float(failure.t),
        options=opts,
        **walk_labels(biped, controller),
    )


@dataclass(frozen=True)
class BatchResult:
    """The outcome of :func:`simulate_batch`: one row per start.

    Attributes:
        statuses: how each walk ended.
        messages: the same in words (as :attr:`~biped_pin.WalkResult.message`).
        steps_completed: finished steps (touchdown and a valid impact) per walk.
        x_minus: pre-impact states, shape (N, steps, 2 n) [rad, rad/s]; NaN past a walk's end.
        x_plus: post-impact states after the leg swap, likewise.
        dtheta_minus: phase-variable rate at each touchdown [rad/s], shape (N, steps).
        period: duration of each step [s], shape (N, steps).
        step_length: length of each step [m], shape (N, steps).
        end_time: time at which each walk ended [s], shape (N,).
        backend: the backend that walked them.
    """

    statuses: tuple[WalkStatus, ...]
    messages: tuple[str, ...]
    steps_completed: np.ndarray
    x_minus: np.ndarray
    x_plus: np.ndarray
    dtheta_minus: np.ndarray
    period: np.ndarray
    step_length: np.ndarray
    end_time: np.ndarray
    backend: str

    def __repr__(self) -> str:
        return compact_repr(
            self,
            walks=len(self),
            completed=int(self.completed.sum()),
            steps=self.x_minus.shape[1],
            backend=self.backend,
        )

    @property
    def completed(self) -> np.ndarray:
        """True for each walk that took every step, shape (N,)."""
        return np.array([s is WalkStatus.COMPLETED for s in self.statuses], dtype=bool)

    def __len__(self) -> int:
        return len(self.statuses)


def batch_tables(walks: int, steps: int, n2: int) -> dict[str, np.ndarray]:
    """The touchdown tables of a :class:`BatchResult`, NaN until a backend fills them:
    ``x_minus`` and ``x_plus`` (walks, steps, n2), ``dtheta_minus``, ``period`` and
    ``step_length`` (walks, steps) (the backends' internal API)."""
    shape = (walks, steps)
    return {
        "x_minus": np.full((*shape, n2), np.nan),
        "x_plus": np.full((*shape, n2), np.nan),
        "dtheta_minus": np.full(shape, np.nan),
        "period": np.full(shape, np.nan),
        "step_length": np.full(shape, np.nan),
    }
