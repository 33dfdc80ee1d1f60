"""Running: feedback-linearizing control of a stance-flight gait, its hybrid simulation on
Pinocchio and its full-order Poincare map.

A running gait (:class:`~biped_pin.hzd.hybrid_gait.HybridGait` of type ``"running"``) has two
domains: stance (the first leg's foot pinned, state ``x = [q, dq]``), ended by lift-off (the
stance normal force F_N reaches zero from above), and flight (state ``[p, q, dp, dq]``, p the
world position of the first leg's foot), ended by the touchdown of the second leg's foot, the
rigid impact and the leg swap (:func:`~biped_pin.robot.flight.flight_impact`).

:class:`RunningController` enforces the gait's virtual constraints ``y = H0 q - h(s)`` by
feedback linearization in both domains, ``ddy = -kd dy - kp y``: in stance on the pinned
dynamics ``D ddq + h = B u`` with the phase ``s = (theta(q) - theta_start) / (theta_end -
theta_start)``, in flight on the floating dynamics (:func:`~biped_pin.robot.flight.
flight_acceleration_map`) with the phase ``s = t_flight / T_flight``. Its default gains are the
collocation's (the gait's :attr:`~biped_pin.hzd.hybrid_gait.HybridGait.output_rate` r: kp =
r^2, kd = 2 r), so the collocated orbit is the closed loop's own.

:func:`simulate_running` integrates the hybrid closed loop with SciPy's DOP853 and locates the
events on its dense output; a fall is a :attr:`RunResult.status`, never an exception.
:func:`running_poincare` finds the closed loop's periodic orbit on the post-impact section by
Newton's method and linearizes the step map there by central differences.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .._repr import compact_repr
from .._validation import as_vector, finite, positive
from ..exceptions import BipedError, GaitError, ParameterError
from ..hzd.collocation import bezier_terms
from ..hzd.hybrid_gait import HybridGait, check_running_gait
from ..robot.flight import (
    angular_momentum,
    com_state,
    flight_acceleration_map,
    flight_impact,
    foot_points,
)
from ..robot.model import PlanarBiped
from .run_update import PeriodUpdate

__all__ = [
    "DEFAULT_MU",
    "FD_STEP",
    "FLIGHT_PHASE_LIMIT",
    "MAX_FLIGHT_TIME",
    "MAX_STANCE_TIME",
    "NEWTON_TOL",
    "POINCARE_RTOL",
    "RUN_STATUSES",
    "SIM_ATOL",
    "SIM_RTOL",
    "RunResult",
    "RunStep",
    "RunningController",
    "RunningPoincare",
    "check_update",
    "running_poincare",
    "simulate_running",
]

#: Relative and absolute tolerances of the simulation's DOP853 [-, state units].
SIM_RTOL = 1e-10
SIM_ATOL = 1e-10
#: Tolerances of the Poincare map's integrations (tighter: central differences divide the
#: integration error by the step) [-, state units].
POINCARE_RTOL = 1e-12
POINCARE_ATOL = 1e-12
#: Longest stance without lift-off and longest flight without touchdown [s].
MAX_STANCE_TIME = 2.0
MAX_FLIGHT_TIME = 1.0
#: Default Coulomb friction coefficient of the ground [-].
DEFAULT_MU = 0.7
#: The first leg's foot may sink this far below the ground in flight before it counts as
#: landing (it leaves the ground with zero velocity and acceleration) [m].
WRONG_FOOT_DEPTH = 1e-9
#: A friction-cone crossing where F_N is below this share of the robot's weight is the
#: lift-off's own (F_N and F_T vanish there, not exactly at once: the cone shrinks to a point,
#: and a slip over the last instant before the foot leaves moves nothing) [-].
SLIP_FORCE_SHARE = 1e-3
#: Default fall height: the hip below this share of its height at the start [-].
FALL_HIP_SHARE = 0.5
#: A flight longer than the gait's follows the flight curves' continuation up to this phase
#: (s = t / T_flight) and then holds its posture [-]: beyond the touchdowns of perturbed runs
#: (MuJoCo's reach s = 1.05), where the shipped gait's curves have moved at most 0.2 rad past
#: their touchdown values.
FLIGHT_PHASE_LIMIT = 1.2
#: Central-difference step of the Poincare map's Jacobian [rad, rad/s].
FD_STEP = 1e-6
#: Newton's method on the fixed point stops when the residual is below this [rad, rad/s].
NEWTON_TOL = 1e-10
#: Newton iterations at most.
NEWTON_ITERATIONS = 8

#: How a run ends (:attr:`RunResult.status`).
RUN_STATUSES = (
    "completed",
    "fell",
    "slipped",
    "stance foot pulled",
    "no lift-off",
    "no touchdown",
    "wrong foot touchdown",
    "swing foot scuffed",
    "impact invalid",
    "integration failed",
)


def _check_running(biped: object, gait: object, what: str) -> tuple[PlanarBiped, HybridGait]:
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    check_running_gait(gait, what)
    gait.outputs.check_robot(biped, what)
    return biped, gait


@dataclass(frozen=True)
class RunningController:
    """Feedback linearization of a running gait's virtual constraints in stance and flight.

    Both domains' outputs ``y = H0 q - h(s)`` obey ``ddy + kd dy + kp y = 0`` where the
    inputs can make them. A flight that lasts longer than the gait's follows the curves'
    polynomial continuation past ``s = 1`` (smooth: the step map stays differentiable at the
    orbit, whose touchdown is at ``s = 1``), up to :data:`FLIGHT_PHASE_LIMIT`, and then holds
    that posture.

    Attributes:
        biped: the robot.
        gait: the running gait (stance, flight).
        kp: proportional gain [1/s^2] (None: r^2 with r the gait's
            :attr:`~biped_pin.hzd.hybrid_gait.HybridGait.output_rate`).
        kd: derivative gain [1/s] (None: 2 r).
        flight_alpha: the flight's Bezier coefficients [rad] (None: the gait's), e.g. an
            event-based update of the touchdown posture.

    Raises:
        ParameterError: for a robot that is not a PlanarBiped or non-positive gains.
        GaitError: for a gait that is not a running gait of this robot, or flight
            coefficients of another shape.
    """

    biped: PlanarBiped
    gait: HybridGait
    kp: float | None = None
    kd: float | None = None
    flight_alpha: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        _check_running(self.biped, self.gait, "RunningController")
        rate = self.gait.output_rate  # the collocated closed loop's, so its orbit is ours
        kp = rate**2 if self.kp is None else positive(self.kp, "kp", "1/s^2")
        kd = 2 * rate if self.kd is None else positive(self.kd, "kd", "1/s")
        object.__setattr__(self, "kp", kp)
        object.__setattr__(self, "kd", kd)
        flight = self.gait.domains[1]
        alpha = flight.alpha if self.flight_alpha is None else self.flight_alpha
        alpha = np.array(alpha, dtype=float)
        if alpha.shape != flight.alpha.shape or not np.isfinite(alpha).all():
            raise GaitError(
                f"flight_alpha must be finite of shape {flight.alpha.shape}, got {alpha.shape}"
            )
        alpha.flags.writeable = False
        object.__setattr__(self, "flight_alpha", alpha)
        omap = self.gait.outputs
        object.__setattr__(self, "_c", np.array(omap.c, dtype=float))
        object.__setattr__(self, "_c0", float(omap.phase_offset))
        object.__setattr__(self, "_H0", np.array(omap.H0, dtype=float))
        object.__setattr__(self, "_B", self.biped.input_matrix)

    def __repr__(self) -> str:
        return f"RunningController(kp={self.kp:g}, kd={self.kd:g})"

    @property
    def stance_domain(self):
        """The gait's stance domain (:class:`~biped_pin.hzd.hybrid_gait.DomainGait`)."""
        return self.gait.domains[0]

    @property
    def flight_domain(self):
        """The gait's flight domain."""
        return self.gait.domains[1]

    def with_flight_alpha(self, alpha: object) -> RunningController:
        """The same gains with other flight coefficients [rad]."""
        return RunningController(self.biped, self.gait, self.kp, self.kd, alpha)

    # ------------------------------------------------------------------------------ stance
    def stance_outputs(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(y, dy, J, b, s)`` of the stance outputs: errors [rad], rates [rad/s], the
        Jacobian dy/dq, the drift ``ddy - J ddq`` [rad/s^2] and the phase [-]."""
        d = self.stance_domain
        delta = d.theta_end - d.theta_start
        s = (float(self._c @ q) + self._c0 - d.theta_start) / delta
        ds = float(self._c @ dq) / delta
        h, dh, ddh = bezier_terms(d.alpha, s, d.alpha.shape[1] - 1)
        y = self._H0 @ q - h
        dy = self._H0 @ dq - dh * ds
        J = self._H0 - np.outer(dh / delta, self._c)
        return y, dy, J, -ddh * ds**2, s

    def stance_closed_loop(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(ddq, u, grf)`` of the stance closed loop: accelerations [rad/s^2], inputs [N m]
        and the ground reaction ``[F_T, F_N]`` [N] (arrays not validated)."""
        y, dy, J, b, _ = self.stance_outputs(q, dq)
        st = self.biped.stance_dynamics_unchecked(q, dq)
        n, nu = len(q), self._B.shape[1]
        K = np.zeros((n + nu, n + nu))
        K[:n, :n] = st.D
        K[:n, n:] = -self._B
        K[n:, :n] = J
        rhs = np.concatenate([-st.h, -self.kp * y - self.kd * dy - b])
        sol = np.linalg.solve(K, rhs)
        ddq = sol[:n]
        return ddq, sol[n:], st.grf_matrix @ ddq + st.grf_bias

    def stance_inputs(self, q: object, dq: object) -> np.ndarray:
        """Stance inputs u [N m] at ``q`` [rad], ``dq`` [rad/s].

        Raises:
            StateError: for a q or dq of the wrong length or with a non-finite entry.
        """
        n = self.biped.nq
        return self.stance_closed_loop(as_vector(q, n, "q"), as_vector(dq, n, "dq"))[1]

    # ------------------------------------------------------------------------------ flight
    def flight_outputs(
        self, q: np.ndarray, dq: np.ndarray, t_flight: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(y, dy, ddh)`` of the flight outputs [rad, rad/s] and the reference's second time
        derivative [rad/s^2] at ``t_flight`` [s] since lift-off."""
        T = self.flight_domain.duration
        alpha = self.flight_alpha
        order = alpha.shape[1] - 1
        s = max(t_flight, 0.0) / T
        if s > FLIGHT_PHASE_LIMIT:
            h, _, _ = bezier_terms(alpha, FLIGHT_PHASE_LIMIT, order)
            dh_t = ddh_t = np.zeros(len(h))
        else:
            # Past s = 1 the polynomial's own continuation: a hold at s = 1 would make the
            # reference's rate jump there, where the orbit's touchdown is, and the step map
            # would have a kink at its fixed point (its one-sided derivatives differ by as
            # much as they are large), leaving its linearization undefined.
            h, dh, ddh = bezier_terms(alpha, s, order)
            dh_t, ddh_t = dh / T, ddh / T**2
        return self._H0 @ q - h, self._H0 @ dq - dh_t, ddh_t

    def flight_closed_loop(
        self, qe: np.ndarray, dqe: np.ndarray, t_flight: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(ddqe, u)`` of the flight closed loop [m/s^2, rad/s^2; N m] (not validated).

        The floating acceleration is affine in u: ``ddqe = a0 + A u``
        (:func:`~biped_pin.robot.flight.flight_acceleration_map`); u solves
        ``H0 ddq = ddh + v``."""
        a0, A = flight_acceleration_map(self.biped, qe, dqe)
        y, dy, ddh = self.flight_outputs(qe[2:], dqe[2:], t_flight)
        v = -self.kp * y - self.kd * dy
        u = np.linalg.solve(self._H0 @ A[2:], ddh + v - self._H0 @ a0[2:])
        return a0 + A @ u, u

    def flight_inputs(self, qe: object, dqe: object, t_flight: float) -> np.ndarray:
        """Flight inputs u [N m] at the extended state ``qe = [p, q]`` [m, rad], ``dqe``
        [m/s, rad/s], ``t_flight`` [s] after lift-off.

        Raises:
            StateError: for a qe or dqe of the wrong length or with a non-finite entry.
            ParameterError: for a non-finite t_flight.
        """
        size = self.biped.nq + 2
        t = finite(t_flight, "t_flight", "s")
        return self.flight_closed_loop(as_vector(qe, size, "qe"), as_vector(dqe, size, "dqe"), t)[1]


# ------------------------------------------------------------------------------ results
@dataclass(frozen=True)
class RunStep:
    """One step of a run: a stance, its lift-off, a flight and its touchdown.

    Attributes:
        stance_time: time from the step's start to lift-off [s].
        flight_time: time from lift-off to touchdown [s].
        period: their sum [s].
        step_length: the new stance foot's distance ahead of the old one [m].
        speed: step_length / period [m/s].
        start_state: the step's initial stance state ``[q, dq]`` [rad, rad/s].
        liftoff_state: the stance state ``[q, dq]`` at lift-off [rad, rad/s].
        liftoff_force: F_N at the located lift-off [N] (zero to the event tolerance).
        force_before_liftoff: F_N at the last integrator step before lift-off [N].
        touchdown_minus: the extended flight state ``[p, q, dp, dq]`` just before touchdown
            [m, rad, m/s, rad/s] (p from the lift-off foot's position).
        touchdown_plus: the stance state ``[q, dq]`` after the impact and the leg swap.
        impulse: ``[F_T, F_N]`` [N s] of the impact on the new stance foot.
        flight_shift: the touchdown posture's shift the step's flight ran with [rad] (0
            without a :class:`~biped_pin.walking.run_update.PeriodUpdate`).
    """

    stance_time: float
    flight_time: float
    period: float
    step_length: float
    speed: float
    start_state: np.ndarray = field(repr=False)
    liftoff_state: np.ndarray = field(repr=False)
    liftoff_force: float = 0.0
    force_before_liftoff: float = 0.0
    touchdown_minus: np.ndarray = field(default=None, repr=False)
    touchdown_plus: np.ndarray = field(default=None, repr=False)
    impulse: np.ndarray = field(default=None, repr=False)
    flight_shift: float = 0.0

    def __repr__(self) -> str:
        return compact_repr(self)

    def to_dict(self) -> dict:
        """The step as JSON-ready numbers and lists."""
        out = {}
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            out[name] = v.tolist() if isinstance(v, np.ndarray) else float(v)
        return out


@dataclass(frozen=True)
class RunSamples:
    """Dense samples of a run (the integrator's accepted steps and the events), for figures
    and replays.

    Every event is a sample of both domains it joins: lift-off ends the stance and starts the
    flight at the same time and state; touchdown ends the flight (before the impact, in the
    step's legs) and the next stance starts there (after the impact and the leg swap).

    Attributes:
        t: time [s] from the run's start, (K,).
        domain: 0 in stance, 1 in flight, (K,).
        step: index of the step each sample belongs to, from 0, (K,).
        q: the configuration in the model's coordinates [rad], (K, nq): the first-leg slots
            hold the step's stance (lift-off) leg.
        mirrored: True where the model's first-leg slots hold the other physical leg than at
            the run's start (the odd steps: every impact swaps the legs), (K,).
        com: the centre of mass ``[x, z]`` in the world [m], (K, 2).
        stance_foot: the step's first-leg foot ``[x, z]`` in the world [m], (K, 2): on the
            ground in stance, moving in flight.
        swing_foot: the step's second-leg foot [m], (K, 2).
        grf: ``[F_T, F_N]`` on the stance foot [N] (zero in flight), (K, 2).
        u: inputs [N m], (K, nu).
        com_velocity: the centre of mass's ``[vx, vz]`` [m/s], (K, 2).
        angular_momentum: about the centre of mass, world y [kg m^2/s]
            (:func:`~biped_pin.robot.flight.angular_momentum`), (K,).
    """

    t: np.ndarray
    domain: np.ndarray
    step: np.ndarray
    q: np.ndarray
    mirrored: np.ndarray
    com: np.ndarray
    stance_foot: np.ndarray
    swing_foot: np.ndarray
    grf: np.ndarray
    u: np.ndarray
    com_velocity: np.ndarray
    angular_momentum: np.ndarray

    def __repr__(self) -> str:
        return compact_repr(self)

    def segments(self) -> tuple[tuple[int, int, int, int], ...]:
        """``(first, stop, step, domain)`` of each stretch of samples in one step's one domain
        (the samples ``first:stop``), in time order."""
        key = self.step * 2 + self.domain
        cuts = np.flatnonzero(np.diff(key) != 0) + 1
        bounds = np.concatenate([[0], cuts, [len(key)]]) if len(key) else np.zeros(0, dtype=int)
        return tuple(
            (int(a), int(b), int(self.step[a]), int(self.domain[a]))
            for a, b in itertools.pairwise(bounds)
        )

    def to_dict(self) -> dict:
        """The samples as JSON-ready lists."""
        return {name: getattr(self, name).tolist() for name in self.__dataclass_fields__}


@dataclass(frozen=True)
class RunResult:
    """What :func:`simulate_running` returns.

    Attributes:
        status: one of :data:`RUN_STATUSES` (``"completed"``: every step asked for was run).
        message: what happened, in words.
        steps: the completed steps (:class:`RunStep`).
        x0: the initial stance state [rad, rad/s].
        final_state: the last post-impact state (x0 when no step completed).
        samples: :class:`RunSamples` (None when not recorded).
        duration: simulated time [s].
    """

    status: str
    message: str
    steps: tuple[RunStep, ...]
    x0: np.ndarray = field(repr=False)
    final_state: np.ndarray = field(repr=False)
    samples: RunSamples | None = field(default=None, repr=False)
    duration: float = 0.0

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def completed(self) -> bool:
        """Every step asked for ran."""
        return self.status == "completed"

    @property
    def periods(self) -> np.ndarray:
        """Each step's period [s]."""
        return np.array([s.period for s in self.steps])

    @property
    def speeds(self) -> np.ndarray:
        """Each step's average speed [m/s]."""
        return np.array([s.speed for s in self.steps])

    def summary(self) -> str:
        """A table of the steps and the outcome, for printing."""
        lines = [f"{'step':>4s} {'stance':>9s} {'flight':>9s} {'period':>9s} {'length':>8s} "
                 f"{'speed':>7s}   (s, s, s, m, m/s)"]  # fmt: skip
        for k, st in enumerate(self.steps):
            lines.append(
                f"{k:4d} {st.stance_time:9.5f} {st.flight_time:9.5f} {st.period:9.5f} "
                f"{st.step_length:8.4f} {st.speed:7.4f}"
            )
        lines.append(f"{self.status}: {self.message}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The run as JSON-ready numbers and lists."""
        return {
            "status": self.status,
            "message": self.message,
            "duration": float(self.duration),
            "x0": self.x0.tolist(),
            "final_state": self.final_state.tolist(),
            "steps": [s.to_dict() for s in self.steps],
            "samples": None if self.samples is None else self.samples.to_dict(),
        }


# ------------------------------------------------------------------------------ the simulator
class _StopError(BipedError):
    """A run ends (status, message) inside a step."""

    def __init__(self, status: str, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


class _Runner:
    """One controller, one set of options: integrates steps."""

    def __init__(
        self, controller, mu, min_hip, max_stance, max_flight, rtol, atol, sample_step=None
    ) -> None:
        self.ctrl = controller
        self.biped = controller.biped
        self.n = self.biped.nq
        self.mu, self.min_hip = mu, min_hip
        self.max_stance, self.max_flight = max_stance, max_flight
        self.rtol, self.atol = rtol, atol
        self.sample_step = sample_step
        self._key = None
        self._val = None

    # -------------------------------------------------------------- stance
    def _stance_eval(self, x: np.ndarray):
        key = x.tobytes()
        if key != self._key:
            n = self.n
            self._val = self.ctrl.stance_closed_loop(x[:n], x[n:])
            self._key = key
        return self._val

    def stance_rhs(self, t, x):
        ddq, _, _ = self._stance_eval(x)
        return np.concatenate([x[self.n :], ddq])

    def stance_events(self):
        n = self.n
        b = self.biped

        def liftoff(t, x):
            return self._stance_eval(x)[2][1]

        def fell(t, x):
            return b.hip_position(x[:n])[1] - self.min_hip

        def scuffed(t, x):
            return b.swing_foot_position(x[:n])[1]

        def slipped(t, x):
            ft, fn = self._stance_eval(x)[2]
            return self.mu * fn - abs(ft)

        for ev in (liftoff, fell, scuffed, slipped):
            ev.terminal = ev is not slipped  # see SLIP_FORCE_SHARE: judged after the stance
            ev.direction = -1
        return [liftoff, fell, scuffed, slipped]

    # -------------------------------------------------------------- flight
    def flight_rhs(self, t, z):
        m = self.n + 2
        ddqe, _ = self.ctrl.flight_closed_loop(z[:m], z[m:], t)
        return np.concatenate([z[m:], ddqe])

    def flight_events(self):
        m = self.n + 2
        b = self.biped

        def touchdown(t, z):
            return z[1] + b.swing_foot_position(z[2:m])[1]

        def wrong_foot(t, z):
            return z[1] + WRONG_FOOT_DEPTH

        def fell(t, z):
            return z[1] + b.hip_position(z[2:m])[1] - self.min_hip

        for ev in (touchdown, wrong_foot, fell):
            ev.terminal = True
            ev.direction = -1
        return [touchdown, wrong_foot, fell]

    # -------------------------------------------------------------- one step
    def _solve(self, rhs, y0, t_max, events, dense=False):
        sol = solve_ivp(
            rhs,
            (0.0, t_max),
            y0,
            method="DOP853",
            rtol=self.rtol,
            atol=self.atol,
            events=events,
            dense_output=dense,
        )
        if sol.status == -1:
            raise _StopError("integration failed", f"the integrator failed: {sol.message}")
        return sol

    def step(self, x: np.ndarray, record: list | None, t0: float, foot_x: float, index: int = 0):
        """One step (number ``index`` of the run) from the stance state x: ``(RunStep, new foot
        x)`` or :class:`_StopError`."""
        n, m, mu = self.n, self.n + 2, self.mu
        _, _, grf0 = self._stance_eval(x)
        if not grf0[1] > 0.0:
            raise _StopError(
                "stance foot pulled",
                f"the stance foot's normal force is {grf0[1]:.4g} N at the stance's start: the "
                "ground would have to pull it",
            )
        if abs(grf0[0]) > mu * grf0[1]:
            raise _StopError("slipped", f"|F_T| > mu F_N at the stance's start ({grf0})")
        dense = record is not None and self.sample_step is not None
        sol = self._solve(self.stance_rhs, x, self.max_stance, self.stance_events(), dense)
        floor = SLIP_FORCE_SHARE * self.biped.total_mass * self.biped.gravity
        for t_slip, x_slip in zip(sol.t_events[3], sol.y_events[3], strict=True):
            if self._stance_eval(np.array(x_slip))[2][1] > floor:
                raise _StopError(
                    "slipped", f"|F_T| > {mu:g} F_N in stance at t = {t0 + t_slip:.4f} s"
                )
        hits = [(float(sol.t_events[i][0]), i) for i in range(3) if len(sol.t_events[i])]
        if not hits:
            raise _StopError("no lift-off", f"no lift-off within {self.max_stance:g} s of stance")
        t_hit, which = min(hits)
        if which == 1:
            raise _StopError("fell", f"the hip fell below {self.min_hip:.3g} m in stance")
        if which == 2:
            raise _StopError("swing foot scuffed", "the swing foot touched the ground in stance")
        x_lo = np.array(sol.y_events[0][0])
        f_lo = float(self._stance_eval(x_lo)[2][1])
        f_before = float(self._stance_eval(np.array(sol.y[:, -2]))[2][1])
        if record is not None:
            self._record_stance(record, index, t0, foot_x, *self._grid(sol, t_hit))
            self._record_stance(record, index, t0, foot_x, [t_hit], x_lo[:, None])
        # Flight from the lift-off state: the foot at the origin, at rest.
        z0 = np.concatenate([[0.0, 0.0], x_lo[:n], [0.0, 0.0], x_lo[n:]])
        fsol = self._solve(self.flight_rhs, z0, self.max_flight, self.flight_events(), dense)
        hits = [(float(te[0]), i) for i, te in enumerate(fsol.t_events) if len(te)]
        if not hits:
            raise _StopError("no touchdown", f"no touchdown within {self.max_flight:g} s of flight")
        t_fl, which = min(hits)
        if which == 1:
            raise _StopError("wrong foot touchdown", "the lift-off foot came down first in flight")
        if which == 2:
            raise _StopError("fell", f"the hip fell below {self.min_hip:.3g} m in flight")
        z_td = np.array(fsol.y_events[0][0])
        if record is not None:
            t1 = t0 + t_hit
            self._record_flight(record, index, t1, foot_x, *self._grid(fsol, t_fl))
            self._record_flight(record, index, t1, foot_x, [t_fl], z_td[:, None])
        qe, dqe = z_td[:m], z_td[m:]
        imp = flight_impact(self.biped, qe, dqe)
        i_t, i_n = imp.impulse
        if not i_n > 0.0:
            raise _StopError(
                "impact invalid", f"the touchdown impulse pulls the foot (F_N {i_n:.4g} N s)"
            )
        if abs(i_t) > mu * i_n:
            raise _StopError(
                "impact invalid", f"the touchdown impulse slips: |{i_t:.4g}| > {mu:g} {i_n:.4g}"
            )
        length = float(qe[0] + self.biped.swing_foot_position(qe[2:])[0])
        period = t_hit + t_fl
        step = RunStep(
            stance_time=t_hit,
            flight_time=t_fl,
            period=period,
            step_length=length,
            speed=length / period,
            start_state=np.array(x),
            liftoff_state=x_lo,
            liftoff_force=f_lo,
            force_before_liftoff=f_before,
            touchdown_minus=z_td,
            touchdown_plus=np.array(imp.x_plus),
            impulse=np.array(imp.impulse),
        )
        return step, foot_x + length

    # -------------------------------------------------------------- samples
    def _grid(self, sol, t_end):
        """Sample times and states before the event: the integrator's steps, or a uniform
        grid of :attr:`sample_step` on the dense output."""
        if self.sample_step is None:
            return sol.t[:-1], sol.y[:, :-1]
        ts = np.arange(0.0, t_end, self.sample_step)
        return ts, sol.sol(ts)

    def _record_stance(self, record, index, t0, foot_x, ts, xs) -> None:
        n = self.n
        zero = np.zeros(2)
        for t, x in zip(ts, xs.T, strict=True):
            x = np.ascontiguousarray(x)
            _, u, grf = self._stance_eval(x)
            qe, dqe = np.concatenate([zero, x[:n]]), np.concatenate([zero, x[n:]])
            self._append(record, t0 + t, 0, index, foot_x, qe, dqe, grf, u)

    def _record_flight(self, record, index, t0, foot_x, ts, zs) -> None:
        m = self.n + 2
        for t, z in zip(ts, zs.T, strict=True):
            qe, dqe = z[:m], z[m:]
            _, u = self.ctrl.flight_closed_loop(qe, dqe, t)
            self._append(record, t0 + t, 1, index, foot_x, qe, dqe, np.zeros(2), u)

    def _append(self, record, t, domain, index, foot_x, qe, dqe, grf, u) -> None:
        b = self.biped
        base = np.array([foot_x, 0.0])
        feet = foot_points(b, qe, dqe)
        com = com_state(b, qe, dqe)
        record.append(
            (
                t,
                domain,
                index,
                np.array(qe[2:], dtype=float),
                index % 2 == 1,
                base + com.position,
                base + feet.stance_position,
                base + feet.swing_position,
                np.array(grf, dtype=float),
                np.array(u, dtype=float),
                com.velocity,
                angular_momentum(b, qe, dqe),
            )
        )


def _options(biped, controller, gait, mu, min_hip_height, x0, max_stance_time, max_flight_time):
    if controller is None:
        controller = RunningController(biped, gait)
    elif not isinstance(controller, RunningController):
        raise ParameterError(
            f"controller must be a RunningController, got {type(controller).__name__}"
        )
    elif controller.gait is not gait or controller.biped is not biped:
        raise ParameterError("the controller must be for this robot and gait")
    mu = positive(mu, "mu", "(friction coefficient)")
    if min_hip_height is None:
        min_hip_height = FALL_HIP_SHARE * float(biped.hip_position(x0[: biped.nq])[1])
    min_hip = finite(min_hip_height, "min_hip_height", "m")
    return (
        controller,
        mu,
        min_hip,
        positive(max_stance_time, "max_stance_time", "s"),
        positive(max_flight_time, "max_flight_time", "s"),
    )


def simulate_running(
    biped: PlanarBiped,
    gait: HybridGait,
    x0: object = None,
    steps: int = 20,
    controller: RunningController | None = None,
    mu: float = DEFAULT_MU,
    min_hip_height: float | None = None,
    max_stance_time: float = MAX_STANCE_TIME,
    max_flight_time: float = MAX_FLIGHT_TIME,
    rtol: float = SIM_RTOL,
    atol: float = SIM_ATOL,
    record: bool = True,
    sample_step: float | None = None,
    update: PeriodUpdate | None = None,
) -> RunResult:
    """Run a biped through stance, lift-off, flight, touchdown and impact, step after step.

    Each stance integrates the closed loop (:meth:`RunningController.stance_closed_loop`) until
    F_N crosses zero from above (lift-off), each flight the floating closed loop until the
    second leg's foot's world height crosses zero downward (touchdown), then
    :func:`~biped_pin.robot.flight.flight_impact` swaps the legs. A run that falls ends with a
    status: the hip below ``min_hip_height`` ("fell"), ``|F_T| > mu F_N`` in stance or an
    impulse outside the cone ("slipped", "impact invalid"), ``F_N <= 0`` at a stance's start
    ("stance foot pulled"), the swing foot on the ground in stance ("swing foot scuffed"), the
    lift-off foot landing first ("wrong foot touchdown"), no event in time ("no lift-off",
    "no touchdown").

    Args:
        biped: the robot.
        gait: the running gait.
        x0: the first stance state ``[q, dq]`` [rad, rad/s] (None: the gait's post-impact
            state ``gait.domains[0].x[:, 0]``).
        steps: steps to run (>= 1).
        controller: :class:`RunningController` (None: default gains).
        mu: friction coefficient [-].
        min_hip_height: hip height [m] below which the robot has fallen (None:
            :data:`FALL_HIP_SHARE` of the hip's height at x0).
        max_stance_time: longest stance [s]; max_flight_time: longest flight [s].
        rtol, atol: DOP853's tolerances [-, state units].
        record: keep the dense :class:`RunSamples`.
        sample_step: their spacing [s] in each domain (on the integrator's dense output; the
            events are always sampled); None: the integrator's accepted steps.
        update: a :class:`~biped_pin.walking.run_update.PeriodUpdate` of the gait's flight:
            after every step the touchdown posture moves to hold the period (None: fixed).

    Returns:
        The :class:`RunResult`.

    Raises:
        ParameterError: for a robot that is not a PlanarBiped, a controller of another gait,
            bad steps, tolerances or limits, an update that is not a PeriodUpdate of the
            gait's flight.
        GaitError: for a gait that is not a running gait of this robot.
        StateError: for an x0 of the wrong length or with a non-finite entry.
    """
    biped, gait = _check_running(biped, gait, "simulate_running")
    if not isinstance(steps, (int, np.integer)) or isinstance(steps, bool) or steps < 1:
        raise ParameterError(f"steps must be an integer >= 1, got {steps!r}")
    x = (
        np.array(gait.domains[0].x[:, 0], dtype=float)
        if x0 is None
        else as_vector(x0, 2 * biped.nq, "x0")
    )
    ctrl, mu, min_hip, t_st, t_fl = _options(
        biped, controller, gait, mu, min_hip_height, x, max_stance_time, max_flight_time
    )
    dt = None if sample_step is None else positive(sample_step, "sample_step", "s")
    check_update(update, ctrl)
    runner = _Runner(
        ctrl, mu, min_hip, t_st, t_fl, positive(rtol, "rtol", "-"), positive(atol, "atol", "-"), dt
    )
    samples: list | None = [] if record else None
    done: list[RunStep] = []
    status, message = "completed", f"{steps} steps run"
    t, foot_x, start = 0.0, 0.0, x.copy()
    integral = shift = 0.0
    for _ in range(int(steps)):
        if update is not None:  # the step's flight: the posture the last periods asked for
            runner.ctrl = ctrl.with_flight_alpha(update.flight_alpha(shift))
        try:
            step, foot_x = runner.step(x, samples, t, foot_x, len(done))
        except _StopError as stop:
            status, message = stop.status, f"step {len(done) + 1}: {stop.message}"
            break
        except (np.linalg.LinAlgError, ValueError) as exc:
            status, message = "integration failed", f"step {len(done) + 1}: {exc}"
            break
        if update is not None:
            step = dataclasses.replace(step, flight_shift=shift)
            integral, shift = update.after_step(integral, step.period)
        done.append(step)
        t += step.period
        x = step.touchdown_plus
    return RunResult(
        status=status,
        message=message,
        steps=tuple(done),
        x0=start,
        final_state=np.array(x),
        samples=_samples(samples, biped.nq, biped.nu),
        duration=float(samples[-1][0]) if samples else t,
    )


def check_update(update: object, controller: RunningController) -> None:
    """Refuse an ``update`` that is not None or a :class:`PeriodUpdate` of the controller's
    flight (its unshifted coefficients must be the ones the controller flies).

    Raises:
        ParameterError: naming what is wrong.
    """
    if update is None:
        return
    if not isinstance(update, PeriodUpdate):
        raise ParameterError(f"update must be a PeriodUpdate, got {type(update).__name__}")
    flight = controller.flight_alpha
    if update.base_alpha.shape != flight.shape:
        raise ParameterError(
            f"the update's flight coefficients have shape {update.base_alpha.shape}, the "
            f"controller's {flight.shape}"
        )
    if not np.array_equal(update.base_alpha, flight):
        raise ParameterError(
            "the update's flight coefficients are not the controller's: design the update "
            "for this controller (design_period_update)"
        )


def _samples(rows: list | None, nq: int, nu: int) -> RunSamples | None:
    if rows is None:
        return None
    if not rows:
        e = np.zeros((0, 2))
        none = np.zeros(0, dtype=int)
        return RunSamples(
            np.zeros(0),
            none,
            none,
            np.zeros((0, nq)),
            np.zeros(0, dtype=bool),
            e,
            e,
            e,
            e,
            np.zeros((0, nu)),
            e,
            np.zeros(0),
        )
    cols = list(zip(*rows, strict=True))
    return RunSamples(
        t=np.array(cols[0], dtype=float),
        domain=np.array(cols[1], dtype=int),
        step=np.array(cols[2], dtype=int),
        q=np.array(cols[3], dtype=float),
        mirrored=np.array(cols[4], dtype=bool),
        com=np.array(cols[5], dtype=float),
        stance_foot=np.array(cols[6], dtype=float),
        swing_foot=np.array(cols[7], dtype=float),
        grf=np.array(cols[8], dtype=float),
        u=np.array(cols[9], dtype=float),
        com_velocity=np.array(cols[10], dtype=float),
        angular_momentum=np.array(cols[11], dtype=float),
    )


# ------------------------------------------------------------------------------ Poincare
@dataclass(frozen=True)
class RunningPoincare:
    """The full-order Poincare map of a running gait's closed loop on the post-impact section.

    The map P takes a stance state ``x+ = [q, dq]`` right after an impact to the next one
    (stance, lift-off, flight, touchdown, impact and leg swap).

    Attributes:
        fixed_point: x* with ``P(x*) = x*`` [rad, rad/s] (Newton's method from the gait's
            post-impact state).
        residual: ``max |P(x*) - x*|`` [rad, rad/s].
        start_residual: the same at the gait's own post-impact state (the collocation's
            distance from the closed loop's orbit).
        jacobian: dP/dx at x* (2n x 2n), central differences of step ``fd_step``.
        eigenvalues: its eigenvalues, largest modulus first.
        period: the fixed point's step time [s]; stance_time, flight_time [s].
        step_length: [m]; speed: [m/s].
        iterations: Newton iterations.
        fd_step: the difference step [rad, rad/s].
        controller: the closed loop's :class:`RunningController`.
        mu: the friction coefficient of its steps [-].
    """

    fixed_point: np.ndarray = field(repr=False)
    residual: float
    start_residual: float
    jacobian: np.ndarray = field(repr=False)
    eigenvalues: np.ndarray
    period: float
    stance_time: float
    flight_time: float
    step_length: float
    speed: float
    iterations: int
    fd_step: float
    controller: RunningController | None = field(default=None, repr=False, compare=False)
    mu: float = DEFAULT_MU

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def spectral_radius(self) -> float:
        """``max |lambda|`` [-]."""
        return float(np.abs(self.eigenvalues).max())

    @property
    def stable(self) -> bool:
        """Every eigenvalue inside the unit circle: the orbit is locally exponentially stable."""
        return self.spectral_radius < 1.0

    def dominant(self, count: int = 3) -> np.ndarray:
        """The ``count`` eigenvalues of largest modulus."""
        return self.eigenvalues[:count]

    def to_dict(self) -> dict:
        """JSON-ready figures (eigenvalues as ``[re, im]`` pairs)."""
        return {
            "fixed_point": self.fixed_point.tolist(),
            "residual": self.residual,
            "start_residual": self.start_residual,
            "eigenvalues": [[float(v.real), float(v.imag)] for v in self.eigenvalues],
            "spectral_radius": self.spectral_radius,
            "stable": self.stable,
            "period": self.period,
            "stance_time": self.stance_time,
            "flight_time": self.flight_time,
            "step_length": self.step_length,
            "speed": self.speed,
            "iterations": self.iterations,
            "fd_step": self.fd_step,
        }


def running_poincare(
    biped: PlanarBiped,
    gait: HybridGait,
    controller: RunningController | None = None,
    x0: object = None,
    fd_step: float = FD_STEP,
    mu: float = DEFAULT_MU,
    rtol: float = POINCARE_RTOL,
    atol: float = POINCARE_ATOL,
    tolerance: float = NEWTON_TOL,
    max_iterations: int = NEWTON_ITERATIONS,
) -> RunningPoincare:
    """The closed loop's periodic orbit and its Poincare map's linearization.

    Newton's method on ``P(x) - x = 0`` from ``x0`` (each iteration's Jacobian by central
    differences; the last one's is the map's), then the eigenvalues of dP/dx at x*.

    Args:
        biped: the robot.
        gait: the running gait.
        controller: :class:`RunningController` (None: default gains).
        x0: the start of Newton's method (None: the gait's post-impact state).
        fd_step: central-difference step [rad, rad/s].
        mu: friction coefficient [-] (a step that slips has no map).
        rtol, atol: DOP853's tolerances.
        tolerance: Newton stops below this residual [rad, rad/s].
        max_iterations: Newton's iteration limit (>= 1).

    Returns:
        The :class:`RunningPoincare`.

    Raises:
        ParameterError: for bad arguments.
        GaitError: for a gait that is not a running gait of this robot, or when the analysis
            fails: a step of the map falls (the message says how), Newton's method does not
            converge or its step is singular.
        StateError: for an x0 of the wrong length or with a non-finite entry.
    """
    biped, gait = _check_running(biped, gait, "running_poincare")
    n2 = 2 * biped.nq
    x = np.array(gait.domains[0].x[:, 0], dtype=float) if x0 is None else as_vector(x0, n2, "x0")
    h = positive(fd_step, "fd_step", "rad, rad/s")
    tol = positive(tolerance, "tolerance", "rad, rad/s")
    if (
        not isinstance(max_iterations, int)
        or isinstance(max_iterations, bool)
        or max_iterations < 1
    ):
        raise ParameterError(f"max_iterations must be an integer >= 1, got {max_iterations!r}")
    ctrl, mu, min_hip, t_st, t_fl = _options(
        biped, controller, gait, mu, None, x, MAX_STANCE_TIME, MAX_FLIGHT_TIME
    )
    runner = _Runner(
        ctrl, mu, min_hip, t_st, t_fl, positive(rtol, "rtol", "-"), positive(atol, "atol", "-")
    )

    def step(z: np.ndarray) -> RunStep:
        try:
            return runner.step(z, None, 0.0, 0.0)[0]
        except _StopError as stop:
            raise GaitError(f"the Poincare map is undefined here: {stop.message}") from stop

    def jacobian(z: np.ndarray) -> np.ndarray:
        J = np.empty((n2, n2))
        for i in range(n2):
            e = np.zeros(n2)
            e[i] = h
            J[:, i] = (step(z + e).touchdown_plus - step(z - e).touchdown_plus) / (2 * h)
        return J

    first = step(x)
    start_residual = float(np.abs(first.touchdown_plus - x).max())
    current, residual, iterations = first, start_residual, 0
    J = None
    while residual > tol:
        if iterations >= max_iterations:
            raise GaitError(
                f"Newton's method on the running orbit did not converge in {max_iterations} "
                f"iterations (residual {residual:.3g})"
            )
        J = jacobian(x)
        try:
            x = x - np.linalg.solve(J - np.eye(n2), current.touchdown_plus - x)
        except np.linalg.LinAlgError as exc:  # an eigenvalue at 1: no isolated fixed point
            raise GaitError(f"the running orbit's Newton step is singular: {exc}") from exc
        current = step(x)
        residual = float(np.abs(current.touchdown_plus - x).max())
        iterations += 1
    J = jacobian(x)
    eig = np.linalg.eigvals(J)
    eig = eig[np.argsort(-np.abs(eig), kind="stable")]
    return RunningPoincare(
        fixed_point=x,
        residual=residual,
        start_residual=start_residual,
        jacobian=J,
        eigenvalues=eig,
        period=current.period,
        stance_time=current.stance_time,
        flight_time=current.flight_time,
        step_length=current.step_length,
        speed=current.speed,
        iterations=iterations,
        fd_step=h,
        controller=ctrl,
        mu=mu,
    )
