"""A run in MuJoCo: a running gait's stance and flight laws at every physics tick, soft contact.

:func:`mujoco_run` runs the robot's MuJoCo model (:class:`~biped_pin.mujoco.MujocoBiped`) from
a running gait's post-impact state (``gait.domains[0].x[:, 0]``, the stance foot at the origin
at rest). At every tick it reads MuJoCo's state in the package's coordinates (the pitch and the
joint angles, the legs relabelled so that the first leg's slots hold the step's stance leg, as
in the package's model), evaluates the gait's :class:`~biped_pin.walking.running.
RunningController` in the current domain, applies the torques and steps the physics. Nothing
holds the stance foot: it stands, slips or lifts on the contact alone.

Domains and events, all from MuJoCo's contacts:

- Stance: the stance law (:meth:`~biped_pin.walking.running.RunningController.
  stance_closed_loop`). Lift-off is armed past :data:`LIFTOFF_ARM_PHASE` of the stance phase
  and once the impact that began the step has ended; it is the first tick of a run of
  :data:`LIFTOFF_HOLD` seconds in which the stance foot's normal force stays below
  :data:`LIFTOFF_FORCE_SHARE` of the robot's weight (hysteresis: a soft contact that unloads
  towards zero may flicker on and off for a few ticks; the flight clock starts at the run's
  first tick, and the flight law already acts during the hold).
- Flight: the flight law (:meth:`~biped_pin.walking.running.RunningController.
  flight_closed_loop`) on the extended state ``[p, q, dp, dq]``, p the lift-off foot's world
  position and velocity as MuJoCo has them, its clock ``t - t_liftoff``. Touchdown is the
  first contact of the second leg's foot; the legs swap (relabel) and the next stance begins.
- Impact: from touchdown until the new stance foot stops sinking (its downward speed below
  :data:`~biped_pin.mujoco.walk.IMPACT_END_FRACTION` of its speed at touchdown, as in
  :func:`~biped_pin.mujoco.mujoco_walk`); the stance law acts throughout, and a bounce of the
  foot inside that window is not a lift-off.

A run that falls ends with a status (never an exception), the statuses of
:data:`~biped_pin.walking.running.RUN_STATUSES`: ``"fell"`` (the hip below ``min_hip_height``
of its standing height, the torso leaning past ``max_torso_lean``), ``"slipped"`` (the stance
foot slid further than ``max_slip`` in a stance), ``"impact invalid"`` (the stance foot
rebounded: it lifted before the arming phase for longer than ``max_lift_time``), ``"no
lift-off"`` (none within ``max_stance_time``), ``"no touchdown"`` (none within
``max_flight_time``), ``"wrong foot touchdown"`` (the lift-off foot landed first), ``"swing
foot scuffed"`` (the swing foot touched the ground in stance), ``"integration failed"``
(MuJoCo's accelerations blew up or the control law was singular).

MuJoCo's positional data (sites, contacts, centre of mass) after ``mj_step`` belong to the state
before the step; events and samples are stamped with that tick's start time.
"""

from __future__ import annotations

import math
import numbers
import time
from dataclasses import dataclass, field

import numpy as np

from .._repr import compact_repr
from .._validation import as_vector, positive
from ..exceptions import BipedError, ParameterError
from ..hzd.hybrid_gait import HybridGait
from ..robot.model import PlanarBiped
from ..walking.results import MAX_STEPS
from ..walking.run_update import PeriodUpdate
from ..walking.running import DEFAULT_MU, RUN_STATUSES, RunningController, check_update
from .chart import MujocoChart
from .model import ModelCheck, MujocoBiped, MujocoOptions
from .walk import IMPACT_END_FRACTION

__all__ = [
    "DEFAULT_MAX_FLIGHT_TIME",
    "DEFAULT_MAX_STANCE_TIME",
    "LIFTOFF_ARM_PHASE",
    "LIFTOFF_FORCE_SHARE",
    "LIFTOFF_HOLD",
    "RUN_CONTACT_DAMPRATIO",
    "MujocoRun",
    "MujocoRunSamples",
    "MujocoRunStep",
    "mujoco_run",
    "running_options",
]

#: Lift-off is armed past this stance phase [-] (the gait lifts off at s = 1).
LIFTOFF_ARM_PHASE = 0.5
#: The stance foot is unloaded below this share of the robot's weight [-].
LIFTOFF_FORCE_SHARE = 1e-3
#: The stance foot must stay unloaded this long for a lift-off [s] (hysteresis).
LIFTOFF_HOLD = 0.002
#: Longest stance without lift-off [s].
DEFAULT_MAX_STANCE_TIME = 2.0
#: Longest flight without touchdown [s].
DEFAULT_MAX_FLIGHT_TIME = 1.0
#: Damping ratio of the contact of :func:`running_options` [-]: overdamped. At MuJoCo's
#: critical damping (1) a 2 m/s touchdown rebounds (the soft contact's restitution, about 0.1:
#: the foot leaves the ground again ~10 ms after the impact for ~15 ms), which the rigid
#: impact of the gait's design (restitution 0) does not have; at 2 it does not rebound.
RUN_CONTACT_DAMPRATIO = 2.0
_STANCE, _FLIGHT = 0, 1


@dataclass(frozen=True)
class MujocoRunStep:
    """One step of a MuJoCo run: a stance (with the impact that began it), a flight.

    Attributes:
        index: step number, from 0.
        stance_leg: the physical stance leg (0: the description's first leg).
        start_time: the step's start: the previous touchdown, or 0 [s].
        stance_time: from the start to lift-off [s] (NaN without lift-off).
        flight_time: from lift-off to touchdown [s] (NaN without touchdown).
        airborne_time: time in the flight with neither foot in contact [s].
        stance_lifted_time: time the stance foot was unloaded in stance before the lift-off
            was armed, summed [s]: a rebound after the impact, and the soft contact's flicker
            (at sub-micron penetration the contact drops out for single ticks).
        period: stance plus flight time [s] (NaN without touchdown).
        step_length: the new stance foot's distance ahead of the old one at touchdown [m].
        speed: ``step_length / period`` [m/s].
        stance_foot_x: where the stance foot stood at the step's start [m].
        impact_duration: from the step's touchdown to the end of its impact [s] (0 for the
            first step).
        stance_slip: largest horizontal distance the stance foot slid in stance after the
            impact [m].
        max_friction_ratio: largest ``|F_T| / F_N`` on the stance foot in stance after the
            impact [-].
        peak_torque: largest ``|motor torque|`` over the step [N m].
        liftoff_state: the stance state ``[q, dq]`` at lift-off [rad, rad/s] (None without).
        touchdown_state: the flight state ``[p, q, dp, dq]`` at touchdown [m, rad, m/s,
            rad/s] (None without).
        flight_shift: the touchdown posture's shift the step's flight ran with [rad] (0
            without a :class:`~biped_pin.walking.run_update.PeriodUpdate`).
    """

    index: int
    stance_leg: int
    start_time: float
    stance_time: float = math.nan
    flight_time: float = math.nan
    airborne_time: float = 0.0
    stance_lifted_time: float = 0.0
    period: float = math.nan
    step_length: float = math.nan
    speed: float = math.nan
    stance_foot_x: float = 0.0
    impact_duration: float = 0.0
    stance_slip: float = 0.0
    max_friction_ratio: float = 0.0
    peak_torque: float = 0.0
    liftoff_state: np.ndarray | None = field(default=None, repr=False)
    touchdown_state: np.ndarray | None = field(default=None, repr=False)
    flight_shift: float = 0.0

    def __repr__(self) -> str:
        return compact_repr(
            self, "index", "stance_leg", "stance_time", "flight_time", "period", "step_length"
        )

    @property
    def finished(self) -> bool:
        """The step reached its touchdown."""
        return self.touchdown_state is not None

    def to_dict(self) -> dict:
        """The step as JSON-ready numbers and lists."""
        out: dict = {}
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if isinstance(v, np.ndarray):
                out[name] = v.tolist()
            elif v is None or isinstance(v, int):
                out[name] = v
            else:
                out[name] = float(v)
        return out


@dataclass(frozen=True)
class MujocoRunSamples:
    """Samples of a MuJoCo run every ``record_interval``, for figures.

    The feet and forces are by physical leg (index 0: the description's first leg).

    Attributes:
        t: time [s], (K,).
        domain: 0 in stance, 1 in flight, (K,).
        stance_leg: the physical leg of the step's stance (its first leg), (K,).
        com: the centre of mass ``[x, z]`` in the world [m], (K, 2).
        feet: both feet's ``[x, z]`` in the world [m], (K, 2, 2).
        forces: both feet's contact force ``[F_x, F_z]`` in the world [N], (K, 2, 2).
        u: the inputs [N m], (K, nu).
    """

    t: np.ndarray
    domain: np.ndarray
    stance_leg: np.ndarray
    com: np.ndarray
    feet: np.ndarray
    forces: np.ndarray
    u: np.ndarray

    def __repr__(self) -> str:
        return compact_repr(self)

    def to_dict(self) -> dict:
        """The samples as JSON-ready lists."""
        return {name: getattr(self, name).tolist() for name in self.__dataclass_fields__}


@dataclass(frozen=True)
class MujocoRun:
    """The outcome of :func:`mujoco_run`.

    Attributes:
        status: one of :data:`~biped_pin.walking.running.RUN_STATUSES` (``"completed"``: every
            step asked for ran).
        message: the same in words, with the step and time.
        steps: the steps, the last one possibly unfinished.
        requested: steps asked for.
        gait_period: the gait's period [s]; gait_flight_time: its flight time [s].
        options: the MuJoCo options used.
        check: the MuJoCo model's check against the package's model.
        samples: :class:`MujocoRunSamples`.
        ticks: physics steps taken; wall_time: wall-clock time of the run [s].
        update: the :class:`~biped_pin.walking.run_update.PeriodUpdate` the run used, or None.
    """

    status: str
    message: str
    steps: tuple[MujocoRunStep, ...]
    requested: int
    gait_period: float
    gait_flight_time: float
    options: MujocoOptions = field(repr=False)
    check: ModelCheck = field(repr=False)
    samples: MujocoRunSamples = field(repr=False)
    ticks: int = 0
    wall_time: float = 0.0
    update: PeriodUpdate | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        return compact_repr(self, "status", "steps", "mean_period", "message")

    @property
    def completed(self) -> bool:
        """Every step asked for ran."""
        return self.status == "completed"

    @property
    def finished_steps(self) -> tuple[MujocoRunStep, ...]:
        """The steps that reached their touchdown."""
        return tuple(s for s in self.steps if s.finished)

    @property
    def periods(self) -> np.ndarray:
        """Each finished step's period [s]."""
        return np.array([s.period for s in self.finished_steps])

    @property
    def flight_times(self) -> np.ndarray:
        """Each finished step's flight time [s]."""
        return np.array([s.flight_time for s in self.finished_steps])

    @property
    def mean_period(self) -> float:
        """Mean period of the finished steps [s] (NaN without one)."""
        p = self.periods
        return float(p.mean()) if p.size else math.nan

    @property
    def period_deviation(self) -> float:
        """``(mean_period - gait_period) / gait_period`` [-]."""
        return (self.mean_period - self.gait_period) / self.gait_period

    @property
    def max_period_deviation(self) -> float:
        """Largest ``|period - gait_period| / gait_period`` over the finished steps [-]."""
        p = self.periods
        if not p.size:
            return math.nan
        return float(np.abs(p - self.gait_period).max() / self.gait_period)

    @property
    def average_speed(self) -> float:
        """Distance over time of the finished steps [m/s]."""
        done = self.finished_steps
        if not done:
            return math.nan
        return float(sum(s.step_length for s in done) / sum(s.period for s in done))

    def summary(self) -> str:
        """A per-step table and the final status."""
        lines = [
            f"{'step':>4} {'leg':>3} {'stance [s]':>10} {'flight [s]':>10} {'air [s]':>8} "
            f"{'period [s]':>10} {'length [m]':>10} {'speed [m/s]':>11} {'slip [mm]':>9}"
            + (f" {'shift [mrad]':>12}" if self.update is not None else "")
        ]
        for s in self.steps:
            lines.append(
                f"{s.index:>4} {s.stance_leg:>3} {s.stance_time:>10.4f} {s.flight_time:>10.4f} "
                f"{s.airborne_time:>8.4f} {s.period:>10.4f} {s.step_length:>10.4f} "
                f"{s.speed:>11.4f} {1e3 * s.stance_slip:>9.3f}"
                + (f" {1e3 * s.flight_shift:>12.3f}" if self.update is not None else "")
            )
        lines.append(f"status: {self.status}: {self.message}")
        if self.update is not None:
            u = self.update
            lines.append(
                f"period update: the touchdown posture shifted between steps (k_i "
                f"{u.integral_gain:.4g} rad/s, k_p {u.proportional_gain:.4g} rad/s) to hold "
                f"{u.target_period:.4f} s"
            )
        lines.append(
            f"mean period {self.mean_period:.4f} s against the gait's {self.gait_period:.4f} s "
            f"({100 * self.period_deviation:+.2f} %); {self.ticks} ticks of "
            f"{self.options.timestep:g} s in {self.wall_time:.2f} s wall time"
        )
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The run as JSON-ready numbers and lists (the samples included)."""
        return {
            "status": self.status,
            "message": self.message,
            "completed": self.completed,
            "requested": self.requested,
            "steps": [s.to_dict() for s in self.steps],
            "gait_period": float(self.gait_period),
            "gait_flight_time": float(self.gait_flight_time),
            "mean_period": self.mean_period,
            "period_deviation": self.period_deviation,
            "max_period_deviation": self.max_period_deviation,
            "average_speed": self.average_speed,
            "contact_timeconst": self.options.contact_timeconst,
            "timestep": self.options.timestep,
            "ticks": self.ticks,
            "wall_time": self.wall_time,
            "update": None if self.update is None else self.update.to_dict(),
            "samples": self.samples.to_dict(),
        }


def running_options(**changes) -> MujocoOptions:
    """The :class:`MujocoOptions` :func:`mujoco_run` takes by default: the default contact
    time constant (:data:`~biped_pin.mujoco.DEFAULT_CONTACT_TIMECONST`, 0.002 s) with the
    damping ratio :data:`RUN_CONTACT_DAMPRATIO`, and the running simulation's friction
    coefficient (:data:`~biped_pin.walking.running.DEFAULT_MU`); ``changes`` replace fields.

    Raises:
        ParameterError: for an unknown field or a bad value.
    """
    fields = {"contact_dampratio": RUN_CONTACT_DAMPRATIO, "mu": DEFAULT_MU}
    unknown = set(changes) - set(MujocoOptions.__dataclass_fields__)
    if unknown:
        raise ParameterError(f"MujocoOptions has no field {sorted(unknown)}")
    fields.update(changes)
    return MujocoOptions(**fields)


def _check_steps(steps: object) -> int:
    if not isinstance(steps, numbers.Integral) or isinstance(steps, bool) or steps < 1:
        raise ParameterError(f"steps must be a positive integer, got {steps!r}")
    if steps > MAX_STEPS:
        raise ParameterError(f"steps must be at most {MAX_STEPS}, got {steps}")
    return int(steps)


def mujoco_run(
    biped: PlanarBiped,
    gait: HybridGait,
    steps: int = 10,
    options: MujocoOptions | None = None,
    x0: object | None = None,
    controller: RunningController | None = None,
    model: MujocoBiped | None = None,
    max_stance_time: float = DEFAULT_MAX_STANCE_TIME,
    max_flight_time: float = DEFAULT_MAX_FLIGHT_TIME,
    update: PeriodUpdate | None = None,
) -> MujocoRun:
    """Run ``steps`` steps of a running gait in MuJoCo (see the module's docstring).

    Args:
        biped: the robot (its MuJoCo model is generated from its URDF and description).
        gait: the running gait (:class:`~biped_pin.hzd.hybrid_gait.HybridGait`, domains
            stance and flight).
        steps: number of steps (stance and flight) to run (>= 1).
        options: :class:`MujocoOptions` (contact, time step, fall limits; the retraction band
            and ``max_step_duration`` are not used); None: :func:`running_options`.
        x0: the first stance state ``[q, dq]`` [rad, rad/s] right after an impact, the stance
            foot on the ground at rest (None: ``gait.domains[0].x[:, 0]``).
        controller: the :class:`~biped_pin.walking.running.RunningController` of ``gait``
            (None: its default gains, the collocation's law).
        model: a compiled :class:`MujocoBiped` of ``biped`` with the same options to reuse.
        max_stance_time: longest stance without lift-off [s].
        max_flight_time: longest flight without touchdown [s].
        update: a :class:`~biped_pin.walking.run_update.PeriodUpdate`: after every step the
            flight's touchdown posture moves to hold the period (None: fixed).

    Returns:
        A :class:`MujocoRun`; falls are reported in its status, never raised.

    Raises:
        DependencyError: when MuJoCo is not installed.
        ParameterError: for a robot that is not a PlanarBiped, bad steps, options, limits, a
            controller of another gait, a model of another robot or options, or an update
            that is not a PeriodUpdate of the controller's flight.
        GaitError: for a gait that is not a running gait of this robot.
        StateError: for a malformed ``x0``.
    """
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    if controller is None:
        controller = RunningController(biped, gait)  # checks the gait
    elif not isinstance(controller, RunningController):
        raise ParameterError(
            f"controller must be a RunningController, got {type(controller).__name__}"
        )
    elif controller.biped is not biped or controller.gait is not gait:
        raise ParameterError("the controller must be for this robot and gait")
    check_update(update, controller)  # before the model is compiled
    steps = _check_steps(steps)
    o = options if options is not None else running_options()
    if not isinstance(o, MujocoOptions):
        raise ParameterError(f"options must be MujocoOptions, got {type(o).__name__}")
    if not o.terrain.flat:
        raise ParameterError("mujoco_run runs on flat ground only")
    t_stance = positive(max_stance_time, "max_stance_time", "[s]")
    t_flight = positive(max_flight_time, "max_flight_time", "[s]")
    x_start = (
        np.array(gait.domains[0].x[:, 0], dtype=float)
        if x0 is None
        else as_vector(x0, 2 * biped.nq, "x0")
    )
    if model is None:
        model = MujocoBiped(biped, o)
    elif not isinstance(model, MujocoBiped) or model.biped is not biped or model.options != o:
        raise ParameterError("model must be the MujocoBiped of this biped with these options")
    return _Runner(biped, controller, model, o, t_stance, t_flight, update).run(x_start, steps)


class _StopError(BipedError):
    """The run ends at this tick (internal: caught by the runner, reported as a status)."""

    def __init__(self, status: str, reason: str) -> None:
        super().__init__(reason)
        if status not in RUN_STATUSES:
            raise ValueError(f"unknown run status {status!r}")
        self.status, self.reason = status, reason


class _Step:
    """The running figures of one step (internal)."""

    def __init__(self, index: int, stance: int, t0: float, foot_x: float, impact: bool) -> None:
        self.index, self.stance, self.t0, self.foot_x = index, stance, t0, foot_x
        self.in_impact = impact
        self.impact_duration = 0.0
        self.slip_origin = foot_x
        self.slip = 0.0
        self.ratio = 0.0
        self.peak = 0.0
        self.unloaded_since: float | None = None  # start of the current unloaded run
        self.liftoff: float | None = None
        self.liftoff_state: np.ndarray | None = None
        self.airborne = 0.0
        self.lifted = 0.0
        self.touchdown: float | None = None
        self.touchdown_state: np.ndarray | None = None
        self.length = math.nan
        self.shift = 0.0

    def record(self) -> MujocoRunStep:
        stance = math.nan if self.liftoff is None else self.liftoff - self.t0
        if self.touchdown is None or self.liftoff is None:
            flight = period = speed = math.nan
        else:
            flight = self.touchdown - self.liftoff
            period = self.touchdown - self.t0
            speed = self.length / period
        return MujocoRunStep(
            index=self.index,
            stance_leg=self.stance,
            start_time=self.t0,
            stance_time=stance,
            flight_time=flight,
            airborne_time=self.airborne,
            stance_lifted_time=self.lifted,
            period=period,
            step_length=self.length,
            speed=speed,
            stance_foot_x=self.foot_x,
            impact_duration=self.impact_duration,
            stance_slip=self.slip,
            max_friction_ratio=self.ratio,
            peak_torque=self.peak,
            liftoff_state=self.liftoff_state,
            touchdown_state=self.touchdown_state,
            flight_shift=self.shift,
        )


class _Runner:
    """The tick loop (internal)."""

    def __init__(self, biped, controller, mjb: MujocoBiped, o: MujocoOptions, t_st, t_fl, update):
        self.biped, self.ctrl, self.mjb, self.o = biped, controller, mjb, o
        self.update = update
        self.max_stance, self.max_flight = t_st, t_fl
        self.mj = mjb.mujoco
        n = biped.nq
        self.n = n
        omap = controller.gait.outputs
        d = controller.gait.domains[0]
        self.c = np.array(omap.c, dtype=float)
        self.c0 = float(omap.phase_offset)
        self.theta0 = float(d.theta_start)
        self.inv_delta = 1.0 / float(d.theta_end - d.theta_start)
        self.chart = MujocoChart(mjb)
        self.state, self.contacts = self.chart.state, self.chart.contacts
        self.min_hip = o.min_hip_height * float(
            biped.hip_position(biped.standing_configuration())[1]
        )
        self.unloaded = LIFTOFF_FORCE_SHARE * biped.total_mass * biped.gravity
        m = mjb.model
        self.root_body = self.mj.mj_name2id(m, self.mj.mjtObj.mjOBJ_BODY, biped.urdf.root)
        self._vel = np.zeros(6)

    # -------------------------------------------------------------------- state
    def foot(self, data, leg: int) -> tuple[np.ndarray, np.ndarray]:
        """World position and velocity ``[x, z]`` of a physical leg's foot point [m, m/s]."""
        mj, mjb = self.mj, self.mjb
        site = mjb.foot_sites[leg]
        # The site's position by forward kinematics of the current qpos (site_xpos after
        # mj_step is the previous tick's); its velocity about that point, world axes.
        mj.mj_kinematics(mjb.model, data)
        mj.mj_comPos(mjb.model, data)
        mj.mj_objectVelocity(mjb.model, data, mj.mjtObj.mjOBJ_SITE, site, self._vel, 0)
        pos = data.site_xpos[site]
        return np.array([pos[0], pos[2]]), np.array([self._vel[3], self._vel[5]])

    def phase(self, x: np.ndarray) -> float:
        return (float(self.c @ x[: self.n]) + self.c0 - self.theta0) * self.inv_delta

    # -------------------------------------------------------------------- the loop
    def run(self, x0: np.ndarray, steps: int) -> MujocoRun:
        mj, mjb, o, b, base = self.mj, self.mjb, self.o, self.biped, self.ctrl
        update = self.update
        ctrl = base if update is None else base.with_flight_alpha(update.flight_alpha(0.0))
        integral = 0.0  # the update's
        m = mjb.model
        data = mj.MjData(m)
        qpos, qvel = mjb.state_of(x0)
        data.qpos[:] = qpos
        data.qvel[:] = qvel
        mj.mj_forward(m, data)
        n, dt = self.n, o.timestep
        every = max(1, round(o.record_interval / dt))
        sites = mjb.foot_sites
        site_xpos, qfrc = data.site_xpos, data.qfrc_applied
        G, K = self.chart.input_force, self.chart.motor_map
        force = np.zeros((2, 2))
        touching = [False, False]
        stance, domain = 0, _STANCE
        rec = _Step(0, stance, 0.0, float(site_xpos[sites[stance]][0]), impact=False)
        done: list[MujocoRunStep] = []
        rows: list[tuple] = []
        ticks = 0
        touchdown_vz = 0.0
        wall = time.perf_counter()
        status, reason = "completed", ""
        try:
            while True:
                t_before = float(data.time)
                x = self.state(data, stance)
                try:
                    if domain == _STANCE:
                        _, u, _ = ctrl.stance_closed_loop(x[:n], x[n:])
                    else:
                        pf, vf = self.foot(data, stance)
                        qe = np.concatenate([pf, x[:n]])
                        dqe = np.concatenate([vf, x[n:]])
                        _, u = ctrl.flight_closed_loop(qe, dqe, t_before - rec.liftoff)
                except np.linalg.LinAlgError as exc:
                    raise _StopError(
                        "integration failed", f"the control law is singular: {exc}"
                    ) from exc
                qfrc[:] = 0.0
                qfrc[self.chart.dof_index[stance]] = G @ u
                rec.peak = max(rec.peak, float(np.abs(K @ u).max()))
                mj.mj_step(m, data)
                ticks += 1
                if data.warning[mj.mjtWarning.mjWARN_BADQACC].number > 0 or not (
                    np.isfinite(data.qvel).all()
                ):
                    raise _StopError("integration failed", "MuJoCo's accelerations blew up")
                # Positional data now: the tick's start (t_before).
                self.contacts(data, force, touching)
                swing = 1 - stance
                if ticks % every == 0:
                    rows.append(
                        (
                            t_before,
                            domain,
                            stance,
                            np.array(data.subtree_com[self.root_body][[0, 2]]),
                            np.array(site_xpos[list(sites)][:, [0, 2]]),
                            force.copy(),
                            np.array(u, dtype=float),
                        )
                    )
                stance_x = float(site_xpos[sites[stance]][0])
                stance_z = float(site_xpos[sites[stance]][2])
                fx, fz = float(force[stance, 0]), float(force[stance, 1])
                self.falls(data, x)
                if domain == _STANCE:
                    if touching[swing]:
                        raise _StopError(
                            "swing foot scuffed",
                            f"the swing foot touched the ground in stance at t = {t_before:.4f} s",
                        )
                    if rec.in_impact:
                        rec.impact_duration += dt
                        vz = float(self.foot(data, stance)[1][1])
                        if vz >= -IMPACT_END_FRACTION * abs(touchdown_vz):
                            rec.in_impact = False
                            rec.slip_origin = stance_x
                        continue
                    rec.slip = max(rec.slip, abs(stance_x - rec.slip_origin))
                    if rec.slip > o.max_slip:
                        raise _StopError(
                            "slipped",
                            f"the stance foot slid {1e3 * rec.slip:.1f} mm (max_slip = "
                            f"{1e3 * o.max_slip:g} mm)",
                        )
                    if fz > self.unloaded:
                        rec.ratio = max(rec.ratio, abs(fx) / fz)
                        rec.unloaded_since = None
                    elif rec.unloaded_since is None:
                        rec.unloaded_since = t_before
                        rec.liftoff_state = x
                    if rec.unloaded_since is not None:
                        held = t_before + dt - rec.unloaded_since
                        if self.phase(x) < LIFTOFF_ARM_PHASE:
                            rec.lifted += dt
                            if held > o.max_lift_time:
                                raise _StopError(
                                    "impact invalid",
                                    "the stance foot rebounded: it lifted early in stance (phase "
                                    f"{self.phase(x):.3f}) for more than "
                                    f"{1e3 * o.max_lift_time:g} ms",
                                )
                        elif held >= LIFTOFF_HOLD - 0.5 * dt:
                            rec.liftoff = rec.unloaded_since
                            domain = _FLIGHT
                            continue
                    if t_before - rec.t0 > self.max_stance:
                        raise _StopError("no lift-off", f"no lift-off within {self.max_stance:g} s")
                    continue
                # -- flight
                if not touching[stance] and not touching[swing]:
                    rec.airborne += dt
                if touching[stance] and t_before - rec.liftoff > LIFTOFF_HOLD:
                    raise _StopError(
                        "wrong foot touchdown",
                        f"the lift-off foot came down first at t = {t_before:.4f} s",
                    )
                if t_before - rec.liftoff > self.max_flight:
                    raise _StopError("no touchdown", f"no touchdown within {self.max_flight:g} s")
                if not touching[swing]:
                    continue
                # -- touchdown: the legs swap, the next stance begins with its impact
                swing_x = float(site_xpos[sites[swing]][0])
                rec.touchdown = t_before
                rec.length = swing_x - rec.foot_x
                rec.touchdown_state = np.concatenate(
                    [[stance_x, stance_z], x[:n], self.foot(data, stance)[1], x[n:]]
                )
                done.append(rec.record())
                if len(done) == steps:
                    break
                touchdown_vz = self.foot(data, swing)[1][1]
                stance, domain = swing, _STANCE
                rec = _Step(len(done), stance, t_before, swing_x, impact=True)
                if update is not None:  # the next flight: the posture the periods ask for
                    integral, rec.shift = update.after_step(integral, done[-1].period)
                    ctrl = base.with_flight_alpha(update.flight_alpha(rec.shift))
        except _StopError as stop:
            status, reason = stop.status, stop.reason
            done.append(rec.record())
        wall = time.perf_counter() - wall
        if status == "completed":
            message = f"ran {steps} step{'s' if steps != 1 else ''}"
        else:
            message = f"{status} at step {rec.index}, t = {float(data.time):.4f} s: {reason}"
        return MujocoRun(
            status=status,
            message=message,
            steps=tuple(done),
            requested=steps,
            gait_period=float(ctrl.gait.period),
            gait_flight_time=float(ctrl.gait.flight_time),
            options=o,
            check=mjb.check,
            samples=_samples(rows, b.nu),
            ticks=ticks,
            wall_time=wall,
            update=update,
        )

    def falls(self, data, x: np.ndarray) -> None:
        """Raise :class:`_StopError` when the robot has fallen."""
        hip_z = float(data.xpos[self.root_body][2])
        if hip_z < self.min_hip:
            raise _StopError("fell", f"the hip dropped to {hip_z:.3f} m")
        lean = self.biped.torso_lean(x[: self.n])
        if abs(lean) > self.o.max_torso_lean:
            raise _StopError("fell", f"the torso leans {lean:+.3f} rad from upright")


def _samples(rows: list, nu: int) -> MujocoRunSamples:
    if not rows:
        return MujocoRunSamples(
            t=np.zeros(0),
            domain=np.zeros(0, dtype=int),
            stance_leg=np.zeros(0, dtype=int),
            com=np.zeros((0, 2)),
            feet=np.zeros((0, 2, 2)),
            forces=np.zeros((0, 2, 2)),
            u=np.zeros((0, nu)),
        )
    cols = list(zip(*rows, strict=True))
    return MujocoRunSamples(
        t=np.array(cols[0], dtype=float),
        domain=np.array(cols[1], dtype=int),
        stance_leg=np.array(cols[2], dtype=int),
        com=np.array(cols[3], dtype=float),
        feet=np.array(cols[4], dtype=float),
        forces=np.array(cols[5], dtype=float),
        u=np.array(cols[6], dtype=float),
    )
