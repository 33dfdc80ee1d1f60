"""The SciPy backends: DOP853 from SciPy, touchdown located by Newton's method, impacts.

Each step integrates the closed-loop dynamics from a post-impact state with SciPy's Fortran
DOP853 (``scipy.integrate.ode``), watches every accepted integrator step for touchdown and for
the ways a walk can fail, locates the event by Newton's method on re-integrations from the last
accepted step (to ``event_tolerance`` in time), applies the impact map, and starts the next step
from the relabelled post-impact state.

Two backends share this module:

- :data:`PINOCCHIO` (``"pinocchio"``), the reference: Pinocchio's algorithms in every sample.
- :data:`SCIPY` (``"scipy"``, the default): the same walk, with the right-hand side and the
  samples from the planar tree compiled for the robot's shape
  (:func:`compiled_closed_loop`) wherever that fast path
  applies (:func:`fast_path_applies`); elsewhere it is the reference. Its first use for a robot
  shape compiles two functions (cached on disk).
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import ode

from ..._validation import as_state
from ...exceptions import BipedError, ParameterError
from ...robot.model import PlanarBiped
from ..controller import Controller, FeedbackLinearization
from ..events import hermite_root, newton_update
from ..results import (
    RISING_FOOT_PENETRATION,
    BatchResult,
    Ending,
    Failure,
    SimulationOptions,
    Step,
    WalkResult,
    WalkStatus,
    batch_tables,
    ended_walk,
    ending_of,
    impact_ending,
    make_step,
    walk_labels,
)
from .base import ControlLaw, Perturbation

__all__ = [
    "PINOCCHIO",
    "SCIPY",
    "ReferenceBackend",
    "compiled_closed_loop",
    "fast_path_applies",
]

_MAX_INTEGRATOR_STEPS = 200_000  # per step; the time limit normally ends a stalled step first
_NEWTON_ITERATIONS = 30  # event location; converges in 2-4 near a transversal crossing


@contextlib.contextmanager
def _quiet_dop853():
    """SciPy's DOP853 warns ("larger nsteps is needed", ...) when it gives up; the walk reports
    that as its status (INTEGRATION_FAILED), so the warning stays out of the user's stderr."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="dop853", category=UserWarning)
        yield


class _IntegrationFailedError(BipedError):
    """Internal: DOP853 gave up (too many steps or a step size underflow)."""

    def __init__(self, t: float) -> None:
        super().__init__(f"the integrator failed at t = {t}")
        self.t = t


class _StepRunner:
    """Integrates one continuous phase; the watchers run at every accepted integrator step."""

    def __init__(
        self, biped: PlanarBiped, controller: Controller, opts: SimulationOptions, fast=None
    ):
        self.biped = biped
        self.controller = controller
        self.gait = controller.gait
        self.opts = opts
        self.rhs_fn = self._rhs
        # Ctrl+C (or SIGTERM, which the CLI makes one) in the right-hand side, which SciPy's
        # DOP853 calls from Fortran: f2py keeps the exception but lets the integrator run on to
        # its step limit (a minute), so it is noted here and raised once the integrator returns.
        self.interrupted = False
        self._B = biped.input_matrix
        self.n = biped.nq
        self.m = biped.nu
        omap = self.gait.outputs
        self._c = np.array(omap.c)
        self.phase_row = self._c  # c: theta = c q (+ the offset)
        self._c0 = omap.phase_offset
        self._H0 = omap.H0
        self.same_model = controller.biped is biped
        self.scuff_band = opts.scuff_band  # resolved by simulate
        self.min_hip_height = opts.min_hip_height * float(
            biped.hip_position(biped.standing_configuration())[1]
        )
        self.terrain = opts.terrain
        self.stance = (0.0, 0.0)  # world (x, z) [m] of the stance foot (set for every step)
        if fast is not None:  # the compiled fast path: dx/dt and the samples in one C call each
            self._fast_rhs = fast.rhs
            self.rhs_fn = self._compiled_rhs
            self.sample = fast.sample

    # -- dynamics ----------------------------------------------------------------------------
    def _rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        try:
            return self._interrupt(x) if self.interrupted else self.closed_loop(x)[0]
        except KeyboardInterrupt:
            return self._interrupt(x)

    def _compiled_rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        try:
            return self._interrupt(x) if self.interrupted else self._fast_rhs(x)
        except KeyboardInterrupt:
            return self._interrupt(x)

    def _interrupt(self, x: np.ndarray) -> np.ndarray:
        """Note a Ctrl+C and give the integrator a derivative it steps over at once."""
        self.interrupted = True
        return np.zeros_like(x)

    def _raise_if_interrupted(self) -> None:
        if self.interrupted:
            self.interrupted = False
            raise KeyboardInterrupt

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
        D, h, _, _ = self.biped.stance_arrays(x[:n], x[n:])
        ddq = np.linalg.solve(D, self._B @ u - h)
        return np.concatenate([x[n:], ddq]), u, sat

    def integrate_to(self, t0: float, x0: np.ndarray, t1: float) -> np.ndarray:
        if t1 == t0:
            return x0.copy()
        r = ode(self.rhs_fn).set_integrator(
            "dop853", rtol=self.opts.rtol, atol=self.opts.atol, nsteps=_MAX_INTEGRATOR_STEPS
        )
        r.set_initial_value(x0, t0)
        with _quiet_dop853():
            x = r.integrate(t1)
        self._raise_if_interrupted()
        if not r.successful():
            raise _IntegrationFailedError(t1)
        return np.array(x, dtype=float)

    # -- one sample: everything the watchers and the step record need -----------------------
    def sample(self, x: np.ndarray) -> tuple:
        """(foot_x, foot_z, hip_z, grf_T, grf_N, saturated, foot_vz, hip_x, *u, *y, *dy)
        (replaced by the compiled fast path's, which returns the same figures)."""
        b = self.biped
        n = self.n
        q, dq = x[:n], x[n:]
        dx, u, sat = self.closed_loop(x)
        # The ground reaction is the stance constraint's force on the simulated robot.
        _, _, W, w = b.stance_arrays(q, dq)
        grf_t, grf_n = (W @ dx[n:] + w).tolist()
        foot_x, foot_z, foot_vz, hip_z, hip_x = b.swing_foot_state(q, dq)
        if not self.terrain.flat:  # clearance above the ground and its rate, the force in
            X, Z = self.stance  # the ground's frame
            foot_z = Z + foot_z - self.terrain.height(X + foot_x)
            vx = float(b.swing_foot_jacobian(q)[0] @ dq)
            foot_vz -= self.terrain.slope(X + foot_x) * vx
            grf_t, grf_n = self.terrain.in_frame(X, np.array([grf_t, grf_n]))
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
        foot_x, height, rate, _, _ = self.biped.swing_foot_state(x[:n], x[n:])
        if not self.terrain.flat:  # d/dt (z - ground(x)) = vz - slope vx
            X, Z = self.stance
            vx = float(self.biped.swing_foot_jacobian(x[:n])[0] @ x[n:])
            rate -= self.terrain.slope(X + foot_x) * vx
            height = Z + height - self.terrain.height(X + foot_x)
        return height, rate

    def armed(self, x: np.ndarray, info: tuple) -> bool:
        if self.opts.guard == "phase":
            return True
        return info[0] > 0.0 and self.phase(x) > self.scuff_band[1]

    def failure(self, t: float, x: np.ndarray, info: tuple) -> Ending | None:
        """The failure the sample shows, if any."""
        code, figure = self.failure_code(x, info)
        if code == Failure.NONE and self.controller.can_fail:
            out = self.controller.control(x)
            if out.failed:
                why = f"{ending_of(Failure.CONTROLLER, 0.0, t, self.opts).reason}: {out.message}"
                return Ending(WalkStatus.CONTROLLER_FAILED, why, t)
        return None if code == Failure.NONE else ending_of(code, figure, t, self.opts)

    def failure_code(self, x: np.ndarray, info: tuple) -> tuple[Failure, float]:
        """(failure code, its figure) of a sample; ``Failure.NONE`` when it is fine."""
        o = self.opts
        q = x[: self.n]
        _, foot_z, hip_z, ft, fn = info[:5]
        lean = self.biped.torso_lean(q)
        foot_vz, hip_x = info[6], info[7]
        # The stance leg's angle from vertical: the line from the stance foot to the hip.
        stance_angle = math.atan2(hip_x, hip_z)
        if hip_z < self.min_hip_height:
            return Failure.HIP, hip_z
        if abs(lean) > o.max_torso_lean:
            return Failure.LEAN, lean
        if abs(stance_angle) > o.max_stance_angle:
            return Failure.STANCE, stance_angle
        s = self.phase(x)
        if o.guard == "foot" and s < 0.0 and foot_z < -o.ground_tolerance:
            return Failure.ROCK, s
        # A trip is the swing foot striking the ground; a foot that rises out of less than
        # RISING_FOOT_PENETRATION (a mismatched robot's first instant) is not one.
        rising_out = foot_vz > 0.0 and (
            foot_z > -RISING_FOOT_PENETRATION or not self.terrain.flat
        )  # on uneven ground a first step may start with the swing foot under it: lifting off
        if (
            o.guard == "foot"
            and s < self.scuff_band[0]
            and foot_z < -o.ground_tolerance
            and not rising_out
        ):
            return Failure.TRIP, s
        if not o.contact_checks:
            return Failure.NONE, 0.0
        if fn < o.min_normal_force:
            return Failure.LIFT, fn
        if abs(ft) > o.mu * fn:
            return Failure.SLIP, abs(ft) / fn
        return Failure.NONE, 0.0

    # -- one continuous phase ----------------------------------------------------------------
    def run(self, t0: float, x0: np.ndarray):
        """Integrate from (t0, x0) to touchdown, failure or the walk's time limit.

        Returns (ts, xs, infos, event) with event = ("touchdown", t, x, info) or
        ("failure", Ending).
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
            if self.interrupted:  # stop the integrator: the interrupt is raised once it returns
                return -1
            try:
                return watch(t, x)
            except KeyboardInterrupt:
                self.interrupted = True
                return -1

        def watch(t: float, x: np.ndarray) -> int:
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
            with _quiet_dop853():
                r.integrate(t_limit)
            self._raise_if_interrupted()
            if not outcome:
                if not r.successful():
                    failed = ending_of(Failure.INTEGRATOR, 0.0, float(r.t), self.opts)
                    return ts, xs, infos, ("failure", failed)
                code = Failure.TIME_WALK if walk_ends else Failure.STALL
                return ts, xs, infos, ("failure", ending_of(code, 0.0, t_limit, self.opts))
            if outcome[0][0] == "failure":
                return ts, xs, infos, outcome[0]
            _, ta, xa, tb, xb = outcome.pop()
            try:
                t_event, x_event = self.locate(ta, xa, tb, xb)
            except _IntegrationFailedError as exc:
                failed = ending_of(Failure.INTEGRATOR, 0.0, exc.t, self.opts)
                return ts, xs, infos, ("failure", failed)
            info_event = self.sample(x_event)
            if not self.terrain.flat and self._struck_riser(xa, xb):
                ts.append(t_event)
                xs.append(x_event)
                infos.append(info_event)
                edge = ending_of(Failure.RISER, self.stance[0] + info_event[0], t_event, self.opts)
                return ts, xs, infos, ("failure", edge)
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

    def _struck_riser(self, xa: np.ndarray, xb: np.ndarray) -> bool:
        """True when a step up's riser lies between the samples before (xa) and after (xb) the
        guard's sign change: the foot hit the riser's face, not the step's top."""
        X = self.stance[0]
        before, after = X + self.sample(xa)[0], X + self.sample(xb)[0]
        rises = self.terrain.height(after) > self.terrain.height(before)
        return self.terrain.edge_between(before, after) and rises

    def locate(
        self, ta: float, xa: np.ndarray, tb: float, xb: np.ndarray
    ) -> tuple[float, np.ndarray]:
        """Touchdown time in (ta, tb]: Newton on g(x(t)) with re-integration from (ta, xa).

        Newton starts at the root of the guard's cubic Hermite interpolant between the two
        samples and stops when its next update is within ``event_tolerance``: the time it is
        at then is the touchdown to that tolerance (an update below the time's rounding would
        otherwise leave the bracket and fall back to bisection).
        """
        ga, ra = self.guard(xa)
        gb, rb = self.guard(xb)
        tol = self.opts.event_tolerance
        lo, hi = ta, tb
        t = ta + (tb - ta) * hermite_root(ga, ra, gb, rb, tb - ta)
        x = self.integrate_to(ta, xa, t)
        for _ in range(_NEWTON_ITERATIONS):
            g, rate = self.guard(x)
            t, lo, hi, done = newton_update(t, g, rate, lo, hi, ta, tol)
            if done:
                break
            x = self.integrate_to(ta, xa, t)
            if hi - lo <= tol:
                break
        return t, x


def fast_path_applies(biped: PlanarBiped, controller: Controller, opts: SimulationOptions) -> bool:
    """True when the compiled fast path computes this walk's right-hand side and samples: the
    simulated robot is the controller's model, feedback linearization on (theta, outputs) with
    as many motors as outputs, no torque limit, flat ground."""
    return (
        type(controller) is FeedbackLinearization
        and controller.biped is biped
        and controller.u_max is None
        and controller.outputs_are_coordinates
        and opts.terrain.flat
        and biped.nu == biped.nq - 1
    )


def compiled_closed_loop(biped, controller, opts):
    """The fast path of a walk of ``biped`` under its own feedback linearization, compiled for
    the robot's shape (a few seconds the first time, then from the disk cache): a
    :class:`~biped_pin.walking.backends.fast_path.CompiledClosedLoop`.

    Raises:
        ParameterError: when the fast path does not apply (see :func:`fast_path_applies`).
    """
    # Imported here: the compiled backend's module imports numba and its kernels' definitions.
    from .compiled import walk_kernel_inputs
    from .fast_path import CompiledClosedLoop

    inputs = walk_kernel_inputs(biped, controller, opts, addresses=False)
    plain, parameters, layout = inputs[8], inputs[9], inputs[10]
    if not plain:
        raise ParameterError("the compiled fast path does not apply to this walk")
    return CompiledClosedLoop(parameters, layout, biped.nq, biped.nu)


@dataclass(frozen=True)
class ReferenceBackend:
    """SciPy's DOP853 with the reference's events (see the module's description).

    Attributes:
        name: the backend's name.
        description: one line on what it is.
        compiled_dynamics: take the compiled fast path where it applies.
        parallel: False (the batches are walked one after the other).
    """

    name: str
    description: str
    compiled_dynamics: bool
    parallel: bool = False

    def check(self, biped: PlanarBiped, controller: Controller, options: SimulationOptions) -> None:
        """Every controller and terrain runs here."""

    def _fast(self, biped, controller, opts):
        if not (self.compiled_dynamics and fast_path_applies(biped, controller, opts)):
            return None
        return compiled_closed_loop(biped, controller, opts)

    def walk(
        self,
        biped: PlanarBiped,
        controller: Controller,
        x0: np.ndarray,
        steps: int,
        options: SimulationOptions,
        perturbation: Perturbation | None,
    ) -> WalkResult:
        """Walk ``steps`` steps from ``x0`` (arguments validated by :func:`~biped_pin.simulate`)."""
        return _walk(
            biped,
            controller,
            x0,
            steps,
            options,
            perturbation,
            self._fast(biped, controller, options),
        )

    def walk_batch(
        self,
        biped: PlanarBiped,
        controller: Controller,
        starts: np.ndarray,
        steps: int,
        options: SimulationOptions,
        threads: int | None,
    ) -> BatchResult:
        """One walk after the other (``threads`` is not used)."""
        fast = self._fast(biped, controller, options)
        n2 = 2 * biped.nq
        N = starts.shape[0]
        out = batch_tables(N, steps, n2)
        completed = np.zeros(N, dtype=int)
        end_time = np.full(N, np.nan)
        statuses: list[WalkStatus] = []
        messages: list[str] = []
        for i, x0 in enumerate(starts):
            walk = _walk(biped, controller, x0, steps, options, None, fast)
            for k, s in enumerate(walk.finished_steps):
                out["x_minus"][i, k] = s.x_minus
                out["x_plus"][i, k] = s.x_plus
                out["dtheta_minus"][i, k] = s.dtheta_minus
                out["period"][i, k] = s.period
                out["step_length"][i, k] = s.step_length
            completed[i] = len(walk.finished_steps)
            end_time[i] = walk.failed_time if walk.failed_time is not None else walk.steps[-1].t[-1]
            statuses.append(walk.status)
            messages.append(walk.message)
        return BatchResult(
            tuple(statuses), tuple(messages), completed, **out, end_time=end_time, backend=self.name
        )

    def control_law(
        self, biped: PlanarBiped, controller: Controller, options: SimulationOptions
    ) -> ControlLaw:
        """The controller's own law: feedback linearization's exact closed-loop form, any
        other controller's ``control`` with its failures named."""
        if type(controller) is FeedbackLinearization:
            closed_loop = controller.closed_loop
            return lambda x: (closed_loop(x)[1], "")
        law = controller.control

        def control_any(x: np.ndarray) -> tuple[np.ndarray, str]:
            out = law(x)
            return out.u, (out.message or "the controller failed") if out.failed else ""

        return control_any


#: The reference: Pinocchio's algorithms in every sample.
PINOCCHIO = ReferenceBackend(
    "pinocchio", "SciPy's DOP853, Pinocchio's algorithms in every sample (the reference)", False
)
#: The default: the reference with the compiled fast path where it applies.
SCIPY = ReferenceBackend(
    "scipy", "SciPy's DOP853, the planar tree compiled per robot shape where it applies", True
)


def _walk(biped, controller, x, steps, opts, perturbation, fast) -> WalkResult:
    """The walk loop (arguments validated; ``fast``: a compiled closed loop or None)."""
    done: list[Step] = []
    runner = _StepRunner(biped, controller, opts, fast)
    t0 = 0.0
    foot_x = foot_z = 0.0
    terrain = opts.terrain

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
        extra = {**extra, "stance_foot_z": foot_z}
        return make_step(index, t, x, info, m, foot_x, (work, peak, worst), extra)

    for k in range(steps):
        if t0 >= opts.max_walk_duration:
            limit = ending_of(Failure.TIME_STEP, 0.0, t0, opts)
            return ended_walk(done, limit, k, opts, biped, controller)
        runner.stance = (foot_x, foot_z)
        info0 = runner.sample(x)
        failure = runner.failure(t0, x, info0)
        if failure is not None:
            done.append(record(k, [t0], [x], [info0], {}))
            return ended_walk(done, failure, k, opts, biped, controller)
        ts, xs, infos, event = runner.run(t0, x)
        if event[0] == "failure":
            if not ts:
                ts, xs, infos = [t0], [x], [info0]
            done.append(record(k, ts, xs, infos, {}))
            return ended_walk(done, event[1], k, opts, biped, controller)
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
                "dtheta_minus": float(runner.phase_row @ x_minus[n:]),
            },
        )
        fn, ft = impact.normal_impulse, impact.tangential_impulse
        lifts_off = impact.lifts_off
        if not terrain.flat:  # the impulse in the frame of the ground it lands on
            ft, fn = terrain.in_frame(foot_x + info_minus[0], impact.impulse)
            lifts_off = float(terrain.frame(foot_x)[1] @ impact.swing_foot_velocity) >= 0.0
        valid = fn > 0 and abs(ft) <= opts.mu * fn and lifts_off
        if opts.contact_checks and not valid:
            done.append(replace(step, x_plus=None))
            return ended_walk(
                done, impact_ending(impact, t_event, opts), k, opts, biped, controller
            )
        done.append(step)
        foot_x += info_minus[0]
        foot_z = terrain.height(foot_x)  # on the ground, to the event tolerance
        t0 = t_event
        x = impact.x_plus
        if perturbation is not None:
            x = as_state(perturbation(k, x.copy()), biped.nq, "perturbed state")
    return WalkResult(
        status=WalkStatus.COMPLETED,
        message=f"walked {steps} step{'s' if steps != 1 else ''}",
        steps=done,
        failed_step=None,
        failed_time=None,
        options=opts,
        **walk_labels(biped, controller),
    )
