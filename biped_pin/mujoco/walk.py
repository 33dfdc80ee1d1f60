"""A walk in MuJoCo: the package's controller at every physics tick, soft frictional contact.

:func:`mujoco_walk` runs the robot's MuJoCo model (:class:`~biped_pin.mujoco.MujocoBiped`) from a
post-impact state. At every tick it reads MuJoCo's state in the package's coordinates (the pitch
and the joint angles, the legs relabelled so that the first leg's slots hold the stance leg, as
in the package's model), evaluates the package's :class:`~biped_pin.FeedbackLinearization` on it,
applies the torques, and steps the physics. Nothing holds the stance foot: it stands, slips or
lifts on the contact alone.

Touchdown is the swing foot's first contact with the ground past mid-stance (and past the
retraction band), ahead of the stance foot; the legs swap there. The pre-impact state ``x_minus``
is the tick before the contact (the contact changes the velocities within a few ticks). The
impact lasts until the new stance foot stops sinking (its downward speed below
:data:`IMPACT_END_FRACTION` of its speed at touchdown); ``x_plus`` is read there and the impulse
is the contact force on the new stance foot integrated over those ticks.

A walk that falls, slips or stalls returns a :class:`MujocoWalk` whose status (the package's
:class:`~biped_pin.WalkStatus`) says how; nothing raises for a failed walk.
"""

from __future__ import annotations

import math
import numbers
import time
from dataclasses import dataclass, field

import numpy as np

from .._repr import compact_repr
from .._validation import as_vector
from ..exceptions import ParameterError
from ..hzd.gait import BezierGait, default_scuff_band
from ..hzd.zero_dynamics import ZeroDynamics
from ..robot.impact import ImpactResult
from ..robot.model import PlanarBiped
from ..walking.backends import Backend, get_backend
from ..walking.controller import Controller, FeedbackLinearization
from ..walking.results import (
    MAX_STEPS,
    SimulationOptions,
    Step,
    WalkOutcome,
    WalkResult,
    WalkStatus,
)
from .chart import MujocoChart
from .model import ModelCheck, MujocoBiped, MujocoOptions

__all__ = ["IMPACT_END_FRACTION", "MujocoStep", "MujocoWalk", "mujoco_walk"]

#: The impact ends when the new stance foot sinks slower than this fraction of its speed at
#: touchdown [-] (a rigid impact ends when it has stopped: fraction 0).
IMPACT_END_FRACTION = 0.01
#: Mid-stance: touchdown is armed only past this phase (and past the retraction band) [-].
MID_STANCE = 0.5


@dataclass(frozen=True)
class MujocoStep:
    """One step of a MuJoCo walk: the stance phase and the impact that ends it.

    The recorded samples (every ``record_interval``) are in the package's coordinates, with the
    legs relabelled for this step's stance leg; the figures use every tick.

    Attributes:
        index: step number, from 0.
        stance_leg: the physical stance leg (0: the description's first leg).
        t: sample times [s], shape (N,).
        x: states ``[q, dq]`` [rad, rad/s], shape (N, 2 n).
        u: inputs [N m], shape (N, m).
        grf: contact force on the stance foot ``[F_T, F_N]`` [N], shape (N, 2).
        stance_foot: stance foot point ``[x, z]`` in the world [m], shape (N, 2).
        start_time: when the step began: the previous touchdown, or the start [s].
        stance_foot_x: where the stance foot stood when the step began [m].
        period: time from the step's start to its touchdown [s] (NaN without touchdown).
        step_length: horizontal distance from the stance foot to the touchdown point [m].
        speed: ``step_length / period`` [m/s].
        x_minus: the state at the tick before touchdown (None without touchdown).
        x_plus: the state at the end of the impact, legs swapped: the next step's start (None
            when the walk ended before).
        dtheta_minus: phase-variable rate of ``x_minus`` [rad/s].
        dtheta_plus: phase-variable rate of ``x_plus`` [rad/s].
        impulse: contact force on the new stance foot integrated over the impact ``[F_T, F_N]``
            [N s] (NaN without one).
        rigid_impact: the package's rigid impact map at ``x_minus`` (None without touchdown).
        impact_duration: from touchdown to the end of the impact [s].
        stance_slip: largest horizontal distance of the stance foot from where it stood after
            the impact that began the step [m].
        max_friction_ratio: largest ``|F_T| / F_N`` of the stance foot over the step, after the
            impact [-].
        min_normal_force: smallest normal force on the stance foot over the step, after the
            impact [N] (0 when it lifted).
        max_penetration: deepest the stance foot went into the ground [m].
        scuffs: contacts of the swing foot with the ground before touchdown (each run of ticks
            in contact counts once), after it first left the ground.
        scuff_force: largest normal force of those contacts [N].
        stance_flight: time the stance foot spent off the ground after the impact (a bounce)
            [s].
        liftoff_time: time from the step's start until the swing foot (the previous stance
            foot) left the ground [s] (a rigid impact lifts it at once).
        liftoff_drag: horizontal friction impulse on the swing foot until it left the ground
            [N s].
        peak_torque: largest ``|motor torque|`` over the step [N m].
    """

    index: int
    stance_leg: int
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    grf: np.ndarray
    stance_foot: np.ndarray
    start_time: float
    stance_foot_x: float
    period: float = math.nan
    step_length: float = math.nan
    speed: float = math.nan
    x_minus: np.ndarray | None = None
    x_plus: np.ndarray | None = None
    dtheta_minus: float = math.nan
    dtheta_plus: float = math.nan
    impulse: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    rigid_impact: ImpactResult | None = None
    impact_duration: float = math.nan
    stance_slip: float = math.nan
    max_friction_ratio: float = math.nan
    min_normal_force: float = math.nan
    max_penetration: float = math.nan
    scuffs: int = 0
    scuff_force: float = 0.0
    stance_flight: float = 0.0
    liftoff_time: float = math.nan
    liftoff_drag: float = 0.0
    peak_torque: float = math.nan

    def __repr__(self) -> str:
        return compact_repr(
            self,
            "index",
            "stance_leg",
            "t",
            "stance_foot_x",
            "period",
            "step_length",
            "dtheta_minus",
            "peak_torque",
        )

    @property
    def impact_ratio(self) -> float:
        """``dtheta_plus / dtheta_minus`` [-]: how much of the phase rate the impact keeps."""
        return self.dtheta_plus / self.dtheta_minus


@dataclass(frozen=True)
class MujocoWalk(WalkOutcome):
    """The outcome of :func:`mujoco_walk` (the same statuses as :class:`~biped_pin.WalkResult`).

    Attributes:
        status: how the walk ended; :attr:`WalkStatus.COMPLETED` for all requested steps.
        message: the same in words, with the step and time.
        steps: the steps, the last one possibly unfinished.
        failed_step: index of the step where the walk ended early (None when completed).
        failed_time: time of the failure [s] (None when completed).
        options: the options used.
        check: the MuJoCo model's check against the package's model.
        ticks: physics steps taken [-].
        wall_time: wall-clock time of the walk [s].
        peak_torque: largest ``|motor torque|`` commanded [N m].
    """

    status: WalkStatus
    message: str
    steps: tuple[MujocoStep, ...]
    failed_step: int | None
    failed_time: float | None
    options: MujocoOptions
    check: ModelCheck
    ticks: int
    wall_time: float
    peak_torque: float

    def __repr__(self) -> str:
        return compact_repr(self, "status", "steps", "failed_step", "wall_time", "message")

    @property
    def average_speed(self) -> float:
        """Distance over time of the finished steps [m/s]."""
        done = self.finished_steps
        if not done:
            return math.nan
        return float(sum(s.step_length for s in done) / sum(s.period for s in done))

    def settled(self, count: int | None = None) -> dict[str, float]:
        """Means over the last ``count`` finished steps (default: the later half) of the period
        [s], speed [m/s], ``dtheta_minus`` [rad/s], impact ratio [-] and stance slip [m], and the
        period's drift over them, relative per step [-] (near 0 once the walk has settled)."""
        done = self.finished_steps
        if not done:
            nan = math.nan
            return dict(
                period=nan, speed=nan, dtheta_minus=nan, impact_ratio=nan, slip=nan, drift=nan
            )
        k = max(1, len(done) // 2) if count is None else max(1, min(count, len(done)))
        last = done[-k:]
        return {
            "period": float(np.mean([s.period for s in last])),
            "speed": float(np.mean([s.speed for s in last])),
            "dtheta_minus": float(np.mean([s.dtheta_minus for s in last])),
            "impact_ratio": float(np.mean([s.impact_ratio for s in last])),
            "slip": float(np.mean([s.stance_slip for s in last])),
            "drift": (
                float((last[-1].period - last[0].period) / (k - 1) / last[-1].period)
                if k > 1
                else math.nan
            ),
        }

    def summary(self) -> str:
        """A per-step table and the final status."""
        head = (
            f"{'step':>4} {'period [s]':>10} {'speed [m/s]':>11} {'dth- [rad/s]':>12} "
            f"{'dth+/dth-':>9} {'F_N imp [N s]':>13} {'slip [mm]':>9} {'|F_T|/F_N':>9} "
            f"{'min F_N [N]':>11} {'scuffs':>6}"
        )
        lines = [head]
        for s in self.steps:
            lines.append(
                f"{s.index:>4} {s.period:>10.4f} {s.speed:>11.4f} {s.dtheta_minus:>12.4f} "
                f"{s.impact_ratio:>9.4f} {s.impulse[1]:>13.3f} {1e3 * s.stance_slip:>9.3f} "
                f"{s.max_friction_ratio:>9.3f} {s.min_normal_force:>11.1f} {s.scuffs:>6}"
            )
        lines.append(f"status: {self.status.value}: {self.message}")
        lines.append(
            f"{self.ticks} ticks of {self.options.timestep:g} s in {self.wall_time:.2f} s wall "
            f"time; peak torque {self.peak_torque:.1f} N m; {self.check.summary()}"
        )
        return "\n".join(lines)

    def as_walk_result(self, biped: PlanarBiped, controller: Controller) -> WalkResult:
        """The walk as a :class:`~biped_pin.WalkResult` of its recorded samples, for the
        package's plots and browser replay (the stance foot drawn where it stood at each step's
        start; MuJoCo's millimetres of slip and penetration are not drawn). The output errors
        ``y``, ``dy`` are not recorded (NaN), nor is saturation (False).
        """
        out = []
        m = biped.nu
        for s in self.steps:
            n_samples = len(s.t)
            fn = s.grf[:, 1]
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(fn > 0, np.abs(s.grf[:, 0]) / fn, np.inf)
            out.append(
                Step(
                    index=s.index,
                    t=s.t,
                    x=s.x,
                    u=s.u,
                    y=np.full((n_samples, m), np.nan),
                    dy=np.full((n_samples, m), np.nan),
                    grf=s.grf,
                    friction_ratio=ratio,
                    saturated=np.zeros(n_samples, dtype=bool),
                    stance_foot_x=s.stance_foot_x,
                    period=s.period,
                    x_minus=s.x_minus,
                    x_plus=s.x_plus,
                    step_length=s.step_length,
                    dtheta_minus=s.dtheta_minus,
                    peak_torque=s.peak_torque,
                    max_friction_ratio=s.max_friction_ratio,
                )
            )
        omap = controller.gait.outputs
        return WalkResult(
            status=self.status,
            message=f"MuJoCo: {self.message}",
            steps=out,
            failed_step=self.failed_step,
            failed_time=self.failed_time,
            options=SimulationOptions(mu=self.options.mu),
            robot_mass=biped.total_mass,
            gravity=biped.gravity,
            input_matrix=biped.input_matrix,
            coordinate_names=tuple(biped.coordinate_names),
            input_names=tuple(biped.input_names),
            output_names=tuple(omap.outputs),
            phase_coefficients=tuple(omap.phase),
            phase_offset=omap.phase_offset,
        )


class _Recorder:
    """The samples and running figures of one step."""

    def __init__(self, index: int, stance: int, t0: float, foot_x: float) -> None:
        self.index, self.stance, self.t0, self.foot_x = index, stance, t0, foot_x
        self.t: list[float] = []
        self.x: list[np.ndarray] = []
        self.u: list[np.ndarray] = []
        self.grf: list[tuple[float, float]] = []
        self.foot: list[tuple[float, float]] = []
        self.in_impact = index > 0  # a step after a touchdown begins with its impact
        self.impulse = np.zeros(2)
        self.impact_duration = 0.0
        self.slip_origin = foot_x
        self.slip = 0.0
        self.ratio = 0.0
        self.min_fn = math.inf
        self.penetration = 0.0
        self.swing_left_ground = False
        self.swing_touching = False
        self.scuffs = 0
        self.scuff_force = 0.0
        self.peak = 0.0
        self.lifted_since: float | None = None
        self.flight = 0.0
        self.liftoff = math.nan
        self.drag = 0.0

    def step(self, extra: dict) -> MujocoStep:
        width_x = len(self.x[0]) if self.x else 0
        width_u = len(self.u[0]) if self.u else 0
        return MujocoStep(
            index=self.index,
            stance_leg=self.stance,
            t=np.array(self.t),
            x=np.array(self.x).reshape(-1, width_x),
            u=np.array(self.u).reshape(-1, width_u),
            grf=np.array(self.grf).reshape(-1, 2),
            stance_foot=np.array(self.foot).reshape(-1, 2),
            start_time=self.t0,
            stance_foot_x=self.foot_x,
            stance_slip=self.slip,
            max_friction_ratio=self.ratio,
            min_normal_force=self.min_fn if math.isfinite(self.min_fn) else math.nan,
            max_penetration=self.penetration,
            scuffs=self.scuffs,
            scuff_force=self.scuff_force,
            stance_flight=self.flight,
            liftoff_time=self.liftoff,
            liftoff_drag=self.drag,
            peak_torque=self.peak,
            **extra,
        )


def _check_steps(steps: object) -> int:
    if not isinstance(steps, numbers.Integral) or isinstance(steps, bool) or steps < 1:
        raise ParameterError(f"steps must be a positive integer, got {steps!r}")
    if steps > MAX_STEPS:
        raise ParameterError(f"steps must be at most {MAX_STEPS}, got {steps}")
    return int(steps)


def mujoco_walk(
    biped: PlanarBiped,
    controller: FeedbackLinearization,
    x0: object | None = None,
    steps: int = 10,
    options: MujocoOptions | None = None,
    model: MujocoBiped | None = None,
    backend: str | Backend = "pinocchio",
) -> MujocoWalk:
    """Walk ``steps`` steps in MuJoCo from the post-impact state ``x0``.

    Args:
        biped: the robot (its MuJoCo model is generated from its URDF and description).
        controller: the package's controller, evaluated at every physics tick.
        x0: the start ``[q, dq]`` right after an impact (rad, rad/s), with both feet on the
            ground; ``None``: the gait's periodic orbit (the rigid model's fixed point).
        steps: number of steps to take (>= 1).
        options: :class:`MujocoOptions` (contact, time step, retraction band, failure limits).
        model: a compiled :class:`MujocoBiped` of ``biped`` with the same options to reuse
            (default: compiled and checked here). The walk switches its swing foot's contact
            flags in the retraction band and restores them at the end: one model walks one walk
            at a time (not shared between threads).
        backend: whose :meth:`~biped_pin.walking.backends.Backend.control_law` is evaluated
            at every tick: ``"pinocchio"`` or ``"scipy"`` (the controller's own law;
            feedback linearization's exact closed-loop form) or ``"numba"`` (the compiled
            backend's controller, the same law, about 5-10 times cheaper a tick; the first use
            in a fresh environment compiles it, ~15 s), or a Backend object.

    Returns:
        A :class:`MujocoWalk`; failures are reported in its status, never raised.

    Raises:
        DependencyError: when MuJoCo is not installed.
        ParameterError: for bad options or a bad number of steps.
        StateError: for a malformed ``x0``.
        GaitError: when the controller's gait is not the robot's.
    """
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    if not isinstance(controller, Controller):
        raise ParameterError(f"controller must be a Controller, got {type(controller).__name__}")
    get_backend(backend).check(
        biped, controller, SimulationOptions(scuff_band=default_scuff_band(biped))
    )
    gait: BezierGait = controller.gait
    gait.outputs.check_robot(biped, "mujoco_walk")
    steps = _check_steps(steps)
    o = options if options is not None else MujocoOptions()
    if not isinstance(o, MujocoOptions):
        raise ParameterError(f"options must be MujocoOptions, got {type(o).__name__}")
    if x0 is None:
        orbit = ZeroDynamics(biped, gait).periodic_orbit()
        if not orbit.exists:
            raise ParameterError(
                f"the gait has no periodic orbit to start on ({orbit.message}): give x0"
            )
        x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    x_start = as_vector(x0, 2 * biped.nq, "x0")
    if model is None:
        model = MujocoBiped(biped, o)
    elif not isinstance(model, MujocoBiped) or model.biped is not biped or model.options != o:
        raise ParameterError("model must be the MujocoBiped of this biped with these options")
    return _Walker(biped, controller, model, o, backend).run(x_start, steps)


class _Walker:
    """The tick loop (internal)."""

    def __init__(
        self, biped, controller, mjb: MujocoBiped, o: MujocoOptions, backend: str = "pinocchio"
    ) -> None:
        self.biped, self.controller, self.mjb, self.o = biped, controller, mjb, o
        self.control = self._control_function(backend)
        self.mj = mjb.mujoco
        n = biped.nq
        self.n = n
        omap = controller.gait.outputs
        self.c = np.array(omap.c, dtype=float)
        self.c0 = omap.phase_offset
        self.theta_plus = controller.gait.theta_plus
        self.inv_delta = 1.0 / controller.gait.delta_theta
        self.chart = MujocoChart(mjb)
        self.state, self.contacts = self.chart.state, self.chart.contacts
        band = o.band_for(biped)
        self.band = band
        self.arm_phase = max(MID_STANCE, band[1]) if band is not None else MID_STANCE
        self.min_hip = o.min_hip_height * float(
            biped.hip_position(biped.standing_configuration())[1]
        )
        m = mjb.model
        self.root_body = self.mj.mj_name2id(m, self.mj.mjtObj.mjOBJ_BODY, biped.urdf.root)

    def _control_function(self, backend: str):
        """``x -> u`` [N m]: the controller as ``backend`` computes it."""
        self.control_failure = ""  # what a failing controller said at the last tick
        b = self.biped
        options = SimulationOptions(scuff_band=default_scuff_band(b))
        law = get_backend(backend).control_law(b, self.controller, options)

        def control(x: np.ndarray) -> np.ndarray:
            u, failure = law(x)
            if failure:
                self.control_failure = failure
            return u

        return control

    def phase(self, x: np.ndarray) -> float:
        return (float(self.c @ x[: self.n]) + self.c0 - self.theta_plus) * self.inv_delta

    def run(self, x0: np.ndarray, steps: int) -> MujocoWalk:
        mj, mjb, o, b = self.mj, self.mjb, self.o, self.biped
        terrain = o.terrain
        m = mjb.model
        contype = m.geom_contype.copy()  # restored at the end: the model is reusable
        data = mj.MjData(m)
        qpos, qvel = mjb.state_of(x0)
        data.qpos[:] = qpos
        data.qvel[:] = qvel
        mj.mj_forward(m, data)
        n, dt = self.n, o.timestep
        every = max(1, round(o.record_interval / dt))
        site_xpos, qfrc = data.site_xpos, data.qfrc_applied
        sites = mjb.foot_sites
        geoms = mjb.foot_geoms
        band = self.band
        control = self.control
        G, K, c = self.chart.input_force, self.chart.motor_map, self.c
        force = np.zeros((2, 2))
        touching = [False, False]
        stance = 0
        done: list[MujocoStep] = []
        rec = _Recorder(0, stance, 0.0, float(site_xpos[sites[0]][0]))
        ticks = 0
        peak_all = 0.0
        wall = time.perf_counter()
        x = self.state(data, stance)
        status, reason = WalkStatus.COMPLETED, ""
        touchdown_vz = 0.0
        pending: dict | None = None  # the finished step waiting for its impact's end
        dof_idx = self.chart.dof_index
        try:
            while True:
                t_before = float(data.time)
                s = self.phase(x)
                swing = 1 - stance
                if band is not None:
                    retract = band[0] <= s <= band[1]
                    m.geom_contype[geoms[swing]] = 0 if retract else contype[geoms[swing]]
                u = control(x)
                qfrc[dof_idx[stance]] = G @ u
                peak = float(np.abs(K @ u).max())
                if peak > rec.peak:
                    rec.peak = peak
                x_before = x
                z_before = (float(site_xpos[sites[0]][2]), float(site_xpos[sites[1]][2]))
                mj.mj_step(m, data)
                ticks += 1
                t = float(data.time)
                if data.warning[mj.mjtWarning.mjWARN_BADQACC].number > 0 or not (
                    np.isfinite(data.qvel).all()
                ):
                    status, reason = WalkStatus.INTEGRATION_FAILED, "MuJoCo's accelerations blew up"
                    break
                x = self.state(data, stance)
                self.contacts(data, force, touching)
                stance_x, stance_z = (
                    float(site_xpos[sites[stance]][0]),
                    float(site_xpos[sites[stance]][2]),
                )
                swing_x = float(site_xpos[sites[swing]][0])
                fx, fz = float(force[stance, 0]), float(force[stance, 1])
                depth = -stance_z  # below the ground [m]
                if not terrain.flat:  # [F_T, F_N] in the ground's frame, the depth below it
                    fx, fz = terrain.in_frame(stance_x, np.array([fx, fz]))
                    depth += terrain.height(stance_x)
                if ticks % every == 0:
                    rec.t.append(t)
                    rec.x.append(x)
                    rec.u.append(u)
                    rec.grf.append((fx, fz))
                    rec.foot.append((stance_x, stance_z))
                if depth > rec.penetration:
                    rec.penetration = depth
                s = self.phase(x)
                armed = s > self.arm_phase and swing_x > stance_x
                if not touching[swing]:
                    if not rec.swing_left_ground:
                        rec.liftoff = t - rec.t0
                    rec.swing_left_ground = True
                    rec.swing_touching = False
                elif not rec.swing_left_ground:  # the new swing foot still on the ground
                    rec.drag += abs(float(force[swing, 0])) * dt
                touchdown = touching[swing] and rec.swing_left_ground and armed
                # -- the impact that began this step
                if rec.in_impact:
                    rec.impulse += force[stance] * dt
                    rec.impact_duration += dt
                    vz = (stance_z - z_before[stance]) / dt
                    if vz >= -IMPACT_END_FRACTION * abs(touchdown_vz):
                        rec.in_impact = False
                        rec.slip_origin = stance_x
                        if pending is not None:
                            pending["x_plus"] = x
                            pending["dtheta_plus"] = float(c @ x[n:])
                            pending["impulse"] = rec.impulse.copy()
                            pending["impact_duration"] = rec.impact_duration
                            done.append(pending.pop("recorder").step(pending))
                            pending = None
                            if len(done) == steps:
                                break
                elif not touchdown:  # the stance phase's figures
                    slip = abs(stance_x - rec.slip_origin)
                    if slip > rec.slip:
                        rec.slip = slip
                    if touching[stance]:
                        rec.lifted_since = None
                        if fz > 0 and abs(fx) > rec.ratio * fz:
                            rec.ratio = abs(fx) / fz
                        if fz < rec.min_fn:
                            rec.min_fn = fz
                    else:
                        rec.min_fn = 0.0
                        rec.flight += dt
                        if rec.lifted_since is None:
                            rec.lifted_since = t
                if not touchdown:
                    if touching[swing] and rec.swing_left_ground:  # a scuff
                        if not rec.swing_touching:
                            rec.scuffs += 1
                        rec.swing_touching = True
                        rec.scuff_force = max(rec.scuff_force, float(force[swing, 1]))
                    failure = self.failure(data, x, rec, t)
                    if failure is not None:
                        status, reason = failure
                        break
                    if t >= o.max_walk_duration:
                        status, reason = (
                            WalkStatus.TIME_LIMIT,
                            f"the walk reached max_walk_duration = {o.max_walk_duration:g} s",
                        )
                        break
                    continue
                # -- touchdown: the tick before it is x_minus; the legs swap
                if pending is not None:  # the previous impact had not ended
                    status, reason = (
                        WalkStatus.IMPACT_INVALID,
                        "the next touchdown came before the impact ended",
                    )
                    break
                period = t_before - rec.t0
                length = swing_x - stance_x
                pending = {
                    "recorder": rec,
                    "period": period,
                    "step_length": length,
                    "speed": length / period,
                    "x_minus": x_before,
                    "dtheta_minus": float(c @ x_before[n:]),
                    "rigid_impact": b.impact_map(x_before),
                }
                touchdown_vz = (float(site_xpos[sites[swing]][2]) - z_before[swing]) / dt
                stance = swing
                x = self.state(data, stance)
                rec = _Recorder(len(done) + 1, stance, t_before, swing_x)
                rec.impulse += force[stance] * dt
                rec.impact_duration += dt
        finally:
            m.geom_contype[:] = contype
        wall = time.perf_counter() - wall
        if status is WalkStatus.COMPLETED:
            message = f"walked {steps} step{'s' if steps != 1 else ''}"
            failed_step = failed_time = None
        else:
            if pending is not None:
                done.append(pending.pop("recorder").step(pending))
            done.append(rec.step({}))
            failed_step, failed_time = len(done) - 1, float(data.time)
            message = f"{status.value} at step {failed_step}, t = {failed_time:.4f} s: {reason}"
        for step in done:
            peak_all = max(peak_all, step.peak_torque)
        return MujocoWalk(
            status=status,
            message=message,
            steps=tuple(done),
            failed_step=failed_step,
            failed_time=failed_time,
            options=o,
            check=mjb.check,
            ticks=ticks,
            wall_time=wall,
            peak_torque=peak_all,
        )

    def failure(self, data, x: np.ndarray, rec: _Recorder, t: float):
        """(status, reason) when the walk must end at this tick, else None."""
        o = self.o
        if self.control_failure:
            return (
                WalkStatus.CONTROLLER_FAILED,
                f"the controller could not compute its law: {self.control_failure}",
            )
        hip = data.xpos[self.root_body]
        foot = data.site_xpos[self.mjb.foot_sites[rec.stance]]
        hip_z = float(hip[2])
        if hip_z < self.min_hip:
            return WalkStatus.FELL, f"the hip dropped to {hip_z:.3f} m"
        lean = self.biped.torso_lean(x[: self.n])
        if abs(lean) > o.max_torso_lean:
            return WalkStatus.FELL, f"the torso leans {lean:+.3f} rad from upright"
        angle = math.atan2(float(hip[0] - foot[0]), float(hip[2] - foot[2]))
        if abs(angle) > o.max_stance_angle:
            return WalkStatus.FELL, f"the stance leg is {angle:+.3f} rad from vertical"
        if rec.slip > o.max_slip:
            return (
                WalkStatus.STANCE_FOOT_SLIPPED,
                f"the stance foot slid {1e3 * rec.slip:.1f} mm "
                f"(max_slip = {1e3 * o.max_slip:g} mm)",
            )
        if rec.lifted_since is not None and t - rec.lifted_since > o.max_lift_time:
            return (
                WalkStatus.STANCE_FOOT_LIFTED,
                f"the stance foot was off the ground for more than {1e3 * o.max_lift_time:g} ms",
            )
        if t - rec.t0 > o.max_step_duration:
            return (
                WalkStatus.STALLED,
                f"no touchdown within {o.max_step_duration:g} s (the robot stalled)",
            )
        return None
