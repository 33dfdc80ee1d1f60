"""Hybrid simulation of a walking biped: continuous phases, touchdown events, impacts.

Each step integrates the closed-loop Pinocchio dynamics from a post-impact state with SciPy's
Fortran DOP853 (``scipy.integrate.ode``), watches every accepted integrator step for touchdown
and for the ways a walk can fail, locates the event by Newton's method on re-integrations from
the last accepted step (to ``event_tolerance`` in time), applies the impact map, and starts the
next step from the relabelled post-impact state.

A walk that falls returns a :class:`WalkResult` whose ``status`` says how; nothing raises for a
failed walk.
"""

from __future__ import annotations

import enum
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import ode

from .._validation import as_vector, is_real, phase_band
from ..exceptions import BipedError, ParameterError
from ..hzd.gait import BezierGait, default_scuff_band
from ..robot.impact import ImpactResult
from ..robot.model import PlanarBiped
from .backends import BACKENDS

if TYPE_CHECKING:
    from .controller import FeedbackLinearization

__all__ = ["SimulationOptions", "Step", "WalkResult", "WalkStatus", "simulate"]

GUARDS = ("foot", "phase")
_MAX_INTEGRATOR_STEPS = 200_000  # per step; the time limit normally ends a stalled step first
_NEWTON_ITERATIONS = 30  # event location; converges in 2-4 near a transversal crossing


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

    def __post_init__(self) -> None:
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
        period: duration of the continuous phase [s] (NaN when it did not end in touchdown).
        x_minus: pre-impact state (None when the step did not end in touchdown).
        x_plus: post-impact state after the leg swap (None likewise).
        impact: the impact (impulse, lift-off velocity) or None.
        step_length: horizontal distance from the stance foot to the touchdown point [m].
        swing_height_at_touchdown: swing-foot height at the touchdown event [m].
        dtheta_minus: phase-variable rate at touchdown [rad/s] (NaN without touchdown).
        work: actuator work ``int sum |u_i dq_i| dt`` over the step [J], by the trapezoidal
            rule on every accepted integrator sample (also when only the ends are recorded).
        peak_torque: max |u| over every sample of the step [N m] (likewise).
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

    @property
    def impulse(self) -> np.ndarray:
        """``[F_T, F_N]`` of the impact [N s] (NaN when there was none)."""
        return self.impact.impulse if self.impact is not None else np.full(2, np.nan)


@dataclass(frozen=True)
class WalkResult:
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

    @property
    def completed(self) -> bool:
        """True when every requested step was taken."""
        return self.status is WalkStatus.COMPLETED

    @property
    def finished_steps(self) -> list[Step]:
        """The steps that ended in a touchdown and a valid impact."""
        return [s for s in self.steps if s.x_plus is not None]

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


class _IntegrationFailedError(BipedError):
    """Internal: DOP853 gave up (too many steps or a step size underflow)."""

    def __init__(self, t: float) -> None:
        super().__init__(f"the integrator failed at t = {t}")
        self.t = t


@dataclass(frozen=True)
class _Ending:
    """Internal: why and when a walk ended early."""

    status: WalkStatus
    reason: str
    t: float


class _Failure(enum.IntEnum):
    """Internal: the ways a step ends early (shared with the compiled backend's kernels)."""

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


_STATUS_OF_FAILURE = {
    _Failure.HIP: WalkStatus.FELL,
    _Failure.LEAN: WalkStatus.FELL,
    _Failure.STANCE: WalkStatus.FELL,
    _Failure.ROCK: WalkStatus.FELL,
    _Failure.TRIP: WalkStatus.FELL,
    _Failure.LIFT: WalkStatus.STANCE_FOOT_LIFTED,
    _Failure.SLIP: WalkStatus.STANCE_FOOT_SLIPPED,
    _Failure.INTEGRATOR: WalkStatus.INTEGRATION_FAILED,
    _Failure.TIME_STEP: WalkStatus.TIME_LIMIT,
    _Failure.STALL: WalkStatus.STALLED,
    _Failure.IMPACT: WalkStatus.IMPACT_INVALID,
    _Failure.TIME_WALK: WalkStatus.TIME_LIMIT,
}


def _ending(code: int, figure: float, t: float, opts: SimulationOptions) -> _Ending:
    """The ending of a failure code and its figure (hip height, lean, phase, force, ratio)."""
    code = _Failure(code)
    reason = {
        _Failure.HIP: lambda: f"the hip dropped to {figure:.3f} m",
        _Failure.LEAN: lambda: f"the torso leans {figure:+.3f} rad from upright",
        _Failure.STANCE: lambda: f"the stance leg is {figure:+.3f} rad from vertical (foot to hip)",
        _Failure.ROCK: lambda: (
            f"the robot rocked back past the start of the step (s = {figure:.3f}) and its swing "
            "foot struck the ground behind: it stalled and fell back"
        ),
        _Failure.TRIP: lambda: (
            f"the swing foot struck the ground before mid-stance (s = {figure:.3f}): tripped"
        ),
        _Failure.LIFT: lambda: f"the stance foot's normal force is {figure:.3f} N",
        _Failure.SLIP: lambda: f"|F_T|/F_N = {figure:.3f} exceeds mu = {opts.mu}",
        _Failure.INTEGRATOR: lambda: "the integrator failed",
        _Failure.TIME_STEP: lambda: (
            f"the walk reached max_walk_duration = {opts.max_walk_duration:g} s"
        ),
        _Failure.TIME_WALK: lambda: (
            f"the walk reached max_walk_duration = {opts.max_walk_duration:g} s"
        ),
        _Failure.STALL: lambda: (
            f"no touchdown within {opts.max_step_duration} s (the robot stalled)"
        ),
    }[code]()
    return _Ending(_STATUS_OF_FAILURE[code], reason, t)


def _impact_ending(impact: ImpactResult, t: float, opts: SimulationOptions) -> _Ending:
    why = (
        f"impulse F_N = {impact.normal_impulse:.4g} N s, |F_T|/F_N = "
        f"{impact.friction_ratio:.3f} (mu = {opts.mu}), new swing foot vz = "
        f"{impact.swing_foot_velocity[1]:+.4f} m/s"
    )
    return _Ending(WalkStatus.IMPACT_INVALID, why, t)


def _step(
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


class _StepRunner:
    """Integrates one continuous phase; the watchers run at every accepted integrator step."""

    def __init__(
        self, biped: PlanarBiped, controller: FeedbackLinearization, opts: SimulationOptions
    ):
        self.biped = biped
        self.controller = controller
        self.gait = controller.gait
        self.opts = opts
        self.rhs_fn = self._rhs
        self._B = biped.input_matrix
        self.n = biped.nq
        self.m = biped.nu
        omap = self.gait.outputs
        self._c = np.array(omap.c)
        self._c0 = omap.phase_offset
        self._H0 = omap.H0
        self.same_model = controller.biped is biped
        self.scuff_band = opts.scuff_band or default_scuff_band(biped)  # resolved by simulate
        self.min_hip_height = opts.min_hip_height * float(
            biped.hip_position(biped.standing_configuration())[1]
        )

    # -- dynamics ----------------------------------------------------------------------------
    def _rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        return self.closed_loop(x)[0]

    def closed_loop(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """(dx/dt, u, saturated) of the simulated robot under the controller.

        When the simulated robot is the controller's own model, the controller's closed-loop
        form is exact and cheapest. Otherwise (model mismatch) the controller computes u on its
        model and the simulated robot's own dynamics move.
        """
        dx, u, sat = self.controller.closed_loop(x)
        if self.same_model:
            return dx, u, sat
        n = self.n
        D, h, _, _ = self.biped._stance(x[:n], x[n:])
        ddq = np.linalg.solve(D, self._B @ u - h)
        return np.concatenate([x[n:], ddq]), u, sat

    def integrate_to(self, t0: float, x0: np.ndarray, t1: float) -> np.ndarray:
        if t1 == t0:
            return x0.copy()
        r = ode(self.rhs_fn).set_integrator(
            "dop853", rtol=self.opts.rtol, atol=self.opts.atol, nsteps=_MAX_INTEGRATOR_STEPS
        )
        r.set_initial_value(x0, t0)
        x = r.integrate(t1)
        if not r.successful():
            raise _IntegrationFailedError(t1)
        return np.array(x, dtype=float)

    # -- one sample: everything the watchers and the step record need -----------------------
    def sample(self, x: np.ndarray) -> tuple:
        """(foot_x, foot_z, hip_z, grf_T, grf_N, saturated, foot_vz, hip_x, *u, *y, *dy)."""
        b = self.biped
        n = self.n
        q, dq = x[:n], x[n:]
        dx, u, sat = self.closed_loop(x)
        # The ground reaction is the stance constraint's force on the simulated robot.
        _, _, W, w = b._stance(q, dq)
        grf_t, grf_n = (W @ dx[n:] + w).tolist()
        foot_x, foot_z, foot_vz, hip_z, hip_x = b._swing_foot_state(q, dq)
        g = self.gait
        h, dh, _ = g.evaluate(self.phase(x))
        rate = float(self._c @ dq) / g.delta_theta
        y = self._H0 @ q - h
        dy = self._H0 @ dq - np.array(dh) * rate
        return (
            foot_x, foot_z, hip_z, grf_t, grf_n, float(sat), foot_vz, hip_x, *u.tolist(), *y, *dy
        )  # fmt: skip

    def phase(self, x: np.ndarray) -> float:
        return (float(self._c @ x[: self.n]) + self._c0 - self.gait.theta_plus) / (
            self.gait.delta_theta
        )

    def guard_value(self, x: np.ndarray, info: tuple) -> float:
        """Positive before touchdown, zero at it."""
        return 1.0 - self.phase(x) if self.opts.guard == "phase" else info[1]

    def guard(self, x: np.ndarray) -> tuple[float, float]:
        """Guard value and its time derivative (for Newton's method)."""
        n = self.n
        if self.opts.guard == "phase":
            return 1.0 - self.phase(x), -float(self._c @ x[n:]) / self.gait.delta_theta
        _, height, rate, _, _ = self.biped._swing_foot_state(x[:n], x[n:])
        return height, rate

    def armed(self, x: np.ndarray, info: tuple) -> bool:
        if self.opts.guard == "phase":
            return True
        return info[0] > 0.0 and self.phase(x) > self.scuff_band[1]

    def failure(self, t: float, x: np.ndarray, info: tuple) -> _Ending | None:
        """The failure the sample shows, if any."""
        code, figure = self.failure_code(x, info)
        return None if code == _Failure.NONE else _ending(code, figure, t, self.opts)

    def failure_code(self, x: np.ndarray, info: tuple) -> tuple[_Failure, float]:
        """(failure code, its figure) of a sample; ``_Failure.NONE`` when it is fine."""
        o = self.opts
        q = x[: self.n]
        _, foot_z, hip_z, ft, fn = info[:5]
        lean = self.biped._torso_lean(q)
        foot_vz, hip_x = info[6], info[7]
        # The stance leg's angle from vertical: the line from the stance foot to the hip.
        stance_angle = math.atan2(hip_x, hip_z)
        if hip_z < self.min_hip_height:
            return _Failure.HIP, hip_z
        if abs(lean) > o.max_torso_lean:
            return _Failure.LEAN, lean
        if abs(stance_angle) > o.max_stance_angle:
            return _Failure.STANCE, stance_angle
        s = self.phase(x)
        if o.guard == "foot" and s < 0.0 and foot_z < -o.ground_tolerance:
            return _Failure.ROCK, s
        # A trip is the swing foot striking the ground; a foot that rises out of less than
        # RISING_FOOT_PENETRATION (a mismatched robot's first instant) is not one.
        rising_out = foot_vz > 0.0 and foot_z > -RISING_FOOT_PENETRATION
        if (
            o.guard == "foot"
            and s < self.scuff_band[0]
            and foot_z < -o.ground_tolerance
            and not rising_out
        ):
            return _Failure.TRIP, s
        if not o.contact_checks:
            return _Failure.NONE, 0.0
        if fn < o.min_normal_force:
            return _Failure.LIFT, fn
        if abs(ft) > o.mu * fn:
            return _Failure.SLIP, abs(ft) / fn
        return _Failure.NONE, 0.0

    # -- one continuous phase ----------------------------------------------------------------
    def run(self, t0: float, x0: np.ndarray):
        """Integrate from (t0, x0) to touchdown, failure or the walk's time limit.

        Returns (ts, xs, infos, event) with event = ("touchdown", t, x, info) or
        ("failure", _Ending).
        """
        ts: list[float] = []
        xs: list[np.ndarray] = []
        infos: list[tuple] = []
        guards: list[float] = []
        outcome: list = []
        # The step's own limit, or the walk's if that comes first (the walk ends there exactly).
        walk_ends = self.opts.max_walk_duration < t0 + self.opts.max_step_duration
        t_limit = min(t0 + self.opts.max_step_duration, self.opts.max_walk_duration)

        def solout(t: float, x: np.ndarray) -> int:
            xc = np.array(x, dtype=float)
            info = self.sample(xc)
            # The touchdown crossing first: a sample past it (the swing foot already under the
            # ground) must not be checked, or the outcome would depend on where the integrator's
            # steps fall. The located touchdown state is checked instead (see run).
            g_now = self.guard_value(xc, info)
            if guards and guards[-1] > 0.0 >= g_now and self.armed(xc, info):
                outcome.append(("crossing", ts[-1], xs[-1], t, xc))
                return -1
            failure = self.failure(t, xc, info)
            if failure is not None:
                ts.append(t)
                xs.append(xc)
                infos.append(info)
                outcome.append(("failure", failure))
                return -1
            ts.append(t)
            xs.append(xc)
            infos.append(info)
            guards.append(g_now)
            return 0

        t_start, x_start = t0, x0
        while True:
            r = ode(self.rhs_fn).set_integrator(
                "dop853", rtol=self.opts.rtol, atol=self.opts.atol, nsteps=_MAX_INTEGRATOR_STEPS
            )
            r.set_solout(solout)
            r.set_initial_value(x_start, t_start)
            r.integrate(t_limit)
            if not outcome:
                if not r.successful():
                    failed = _ending(_Failure.INTEGRATOR, 0.0, float(r.t), self.opts)
                    return ts, xs, infos, ("failure", failed)
                code = _Failure.TIME_WALK if walk_ends else _Failure.STALL
                return ts, xs, infos, ("failure", _ending(code, 0.0, t_limit, self.opts))
            if outcome[0][0] == "failure":
                return ts, xs, infos, outcome[0]
            _, ta, xa, tb, xb = outcome.pop()
            try:
                t_event, x_event = self.locate(ta, xa, tb, xb)
            except _IntegrationFailedError as exc:
                failed = _ending(_Failure.INTEGRATOR, 0.0, exc.t, self.opts)
                return ts, xs, infos, ("failure", failed)
            info_event = self.sample(x_event)
            if self.armed(x_event, info_event):
                failure = self.failure(t_event, x_event, info_event)
                if failure is not None:  # the part of the step before touchdown fails
                    ts.append(t_event)
                    xs.append(x_event)
                    infos.append(info_event)
                    return ts, xs, infos, ("failure", failure)
                break
            # The zero lies inside the mid-stance band (legs crossing) or behind the stance
            # foot: not a touchdown. Go on from the sample after it; the guard must be crossed
            # from above again.
            guards.clear()
            t_start, x_start = tb, xb
        return ts, xs, infos, ("touchdown", t_event, x_event, info_event)

    def locate(
        self, ta: float, xa: np.ndarray, tb: float, xb: np.ndarray
    ) -> tuple[float, np.ndarray]:
        """Touchdown time in (ta, tb]: Newton on g(x(t)) with re-integration from (ta, xa)."""
        ga, _ = self.guard(xa)
        gb, _ = self.guard(xb)
        lo, hi = ta, tb
        t = ta + (tb - ta) * ga / (ga - gb)  # secant start
        x = self.integrate_to(ta, xa, t)
        for _ in range(_NEWTON_ITERATIONS):
            g, rate = self.guard(x)
            if g > 0:
                lo = t
            else:
                hi = t
            step = -g / rate if rate != 0 else math.inf
            t_new = t + step
            if not lo < t_new < hi or not math.isfinite(t_new):
                t_new = 0.5 * (lo + hi)  # keep the bracket
            converged = abs(t_new - t) <= self.opts.event_tolerance
            t = t_new
            x = self.integrate_to(ta, xa, t)
            if converged or hi - lo <= self.opts.event_tolerance:
                break
        return t, x


def simulate(
    biped: PlanarBiped,
    controller: FeedbackLinearization,
    x0: object,
    steps: int = 10,
    options: SimulationOptions | None = None,
    perturbation: Callable[[int, np.ndarray], np.ndarray] | None = None,
    backend: str = "pinocchio",
    **option_overrides: object,
) -> WalkResult:
    """Walk ``steps`` steps from the post-impact state ``x0``.

    Args:
        biped: the robot that is simulated (it may differ from the one the gait was designed
            for: model mismatch).
        controller: the feedback controller (its gait defines the phase and the guard).
        x0: initial state ``[q, dq]`` right after an impact (rad, rad/s).
        steps: number of steps to take (>= 1).
        options: :class:`SimulationOptions`; keyword overrides (``guard="phase"``, ``rtol=...``)
            are applied on top.
        perturbation: optional ``f(step_index, x_plus) -> x_plus`` applied to each post-impact
            state before the next step (velocity kicks, state perturbations).
        backend: ``"pinocchio"`` (the reference: Pinocchio's algorithms and SciPy's DOP853 in
            every sample) or ``"numba"`` (the same walk compiled, see
            :mod:`biped_pin.walking.backends`; equal to the reference to about 1e-9, tens of
            times faster once compiled; the first use in a fresh environment compiles it).

    Returns:
        A :class:`WalkResult`; failures are reported in its status, never raised.

    Raises:
        StateError: for a malformed ``x0``.
        ParameterError: for bad options or a bad number of steps.
    """
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    gait = getattr(controller, "gait", None)
    if getattr(controller, "biped", None) is None or not isinstance(gait, BezierGait):
        raise ParameterError(
            f"controller must be a FeedbackLinearization, got {type(controller).__name__}"
        )
    gait.outputs.check_robot(biped, "simulate")
    x = as_vector(x0, 2 * biped.nq, "x0")
    if not isinstance(steps, numbers.Integral) or isinstance(steps, bool) or steps < 1:
        raise ParameterError(f"steps must be a positive integer, got {steps!r}")
    steps = int(steps)
    if steps > MAX_STEPS:
        raise ParameterError(f"steps must be at most {MAX_STEPS}, got {steps}")
    if options is not None and not isinstance(options, SimulationOptions):
        raise ParameterError(
            f"options must be a SimulationOptions, got {type(options).__name__} (keyword "
            "overrides such as rtol=1e-6 go directly to simulate)"
        )
    if backend not in BACKENDS:
        raise ParameterError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if perturbation is not None and not callable(perturbation):
        raise ParameterError(
            "perturbation must be a function f(step_index, x_plus) -> x_plus, got "
            f"{type(perturbation).__name__}"
        )
    opts = options if options is not None else SimulationOptions()
    if option_overrides:
        try:
            opts = replace(opts, **option_overrides)
        except TypeError as exc:
            raise ParameterError(f"unknown simulation option: {exc}") from exc
    if opts.record == "full" and steps > MAX_FULL_RECORD_STEPS:
        raise ParameterError(
            f"{steps} steps with record='full' would keep every sample of every step (about "
            f"{steps * 30 / 1e3:.0f} MB); ask for at most {MAX_FULL_RECORD_STEPS} steps or use "
            "record='touchdowns'"
        )
    if opts.scuff_band is None:  # the robot's own: straight legs cross, knees clear
        opts = replace(opts, scuff_band=default_scuff_band(biped))
    if backend == "numba":
        from .backends.compiled import simulate_compiled

        return simulate_compiled(biped, controller, x, steps, opts, perturbation)
    runner = _StepRunner(biped, controller, opts)
    done: list[Step] = []
    t0 = 0.0
    foot_x = 0.0

    n, m = biped.nq, biped.nu

    B = biped.input_matrix

    def record(index, ts, xs, infos, extra) -> Step:
        t = np.array(ts, dtype=float)
        x = np.array(xs, dtype=float).reshape(-1, 2 * n)
        info = np.array(infos, dtype=float).reshape(-1, 8 + 3 * m)
        u = info[:, 8 : 8 + m]
        # The step's figures from every sample, before a "touchdowns" record drops the inner ones.
        power = np.abs(u * (x[:, n:] @ B)).sum(axis=1)  # u times its coordinates' rates
        work = float(np.trapezoid(power, t)) if len(t) > 1 else 0.0
        fn = info[:, 4]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(fn > 0, np.abs(info[:, 3]) / fn, np.inf)
        peak = float(np.abs(u).max()) if len(u) else math.nan
        worst = float(ratio.max()) if len(ratio) else math.nan
        if opts.record == "touchdowns" and len(t) > 2:  # the step's ends only
            ends = [0, -1]
            t, x, info = t[ends], x[ends], info[ends]
        return _step(index, t, x, info, m, foot_x, (work, peak, worst), extra)

    for k in range(steps):
        if t0 >= opts.max_walk_duration:
            limit = _ending(_Failure.TIME_STEP, 0.0, t0, opts)
            return _ended(done, limit, k, opts, biped, controller)
        info0 = runner.sample(x)
        failure = runner.failure(t0, x, info0)
        if failure is not None:
            done.append(record(k, [t0], [x], [info0], {}))
            return _ended(done, failure, k, opts, biped, controller)
        ts, xs, infos, event = runner.run(t0, x)
        if event[0] == "failure":
            if not ts:
                ts, xs, infos = [t0], [x], [info0]
            done.append(record(k, ts, xs, infos, {}))
            return _ended(done, event[1], k, opts, biped, controller)
        _, t_event, x_minus, info_minus = event
        ts.append(t_event)
        xs.append(x_minus)
        infos.append(info_minus)
        impact = biped.impact_map(x_minus)
        step = record(
            k,
            ts,
            xs,
            infos,
            {
                "period": t_event - t0,
                "x_minus": x_minus,
                "x_plus": impact.x_plus,
                "impact": impact,
                "step_length": info_minus[0],
                "swing_height_at_touchdown": info_minus[1],
                "dtheta_minus": float(runner._c @ x_minus[n:]),
            },
        )
        fn, ft = impact.normal_impulse, impact.tangential_impulse
        valid = fn > 0 and abs(ft) <= opts.mu * fn and impact.lifts_off
        if opts.contact_checks and not valid:
            done.append(replace(step, x_plus=None))
            return _ended(done, _impact_ending(impact, t_event, opts), k, opts, biped, controller)
        done.append(step)
        foot_x += info_minus[0]
        t0 = t_event
        x = impact.x_plus
        if perturbation is not None:
            x = as_vector(perturbation(k, x.copy()), 2 * biped.nq, "perturbed state")
    return WalkResult(
        status=WalkStatus.COMPLETED,
        message=f"walked {steps} step{'s' if steps != 1 else ''}",
        steps=done,
        failed_step=None,
        failed_time=None,
        options=opts,
        **_labels(biped, controller),
    )


def _labels(biped: PlanarBiped, controller: FeedbackLinearization) -> dict:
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


def _ended(done, failure: _Ending, k: int, opts, biped, controller) -> WalkResult:
    return WalkResult(
        status=failure.status,
        message=f"{failure.status.value} at step {k}, t = {failure.t:.4f} s: {failure.reason}",
        steps=done,
        failed_step=k,
        failed_time=float(failure.t),
        options=opts,
        **_labels(biped, controller),
    )
