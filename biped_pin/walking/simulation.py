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

import math
import numbers
from collections.abc import Callable
from dataclasses import replace

import numpy as np
from scipy.integrate import ode

from .._validation import as_vector
from ..exceptions import BipedError, ParameterError
from ..hzd.gait import default_scuff_band
from ..robot.model import PlanarBiped
from .backends import BACKENDS
from .backends.compiled import simulate_compiled
from .controller import Controller, FeedbackLinearization
from .events import hermite_root, newton_update
from .results import (
    MAX_FULL_RECORD_STEPS,
    MAX_STEPS,
    RISING_FOOT_PENETRATION,
    SimulationOptions,
    Step,
    WalkResult,
    WalkStatus,
    _ended,
    _Ending,
    _ending,
    _Failure,
    _impact_ending,
    _labels,
    _step,
)

__all__ = ["SimulationOptions", "Step", "WalkResult", "WalkStatus", "simulate"]

_MAX_INTEGRATOR_STEPS = 200_000  # per step; the time limit normally ends a stalled step first
_NEWTON_ITERATIONS = 30  # event location; converges in 2-4 near a transversal crossing


class _IntegrationFailedError(BipedError):
    """Internal: DOP853 gave up (too many steps or a step size underflow)."""

    def __init__(self, t: float) -> None:
        super().__init__(f"the integrator failed at t = {t}")
        self.t = t


class _StepRunner:
    """Integrates one continuous phase; the watchers run at every accepted integrator step."""

    def __init__(self, biped: PlanarBiped, controller: Controller, opts: SimulationOptions):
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
        self.terrain = opts.terrain
        self.stance = (0.0, 0.0)  # world (x, z) [m] of the stance foot (set for every step)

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
        foot_x, height, rate, _, _ = self.biped._swing_foot_state(x[:n], x[n:])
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

    def failure(self, t: float, x: np.ndarray, info: tuple) -> _Ending | None:
        """The failure the sample shows, if any."""
        code, figure = self.failure_code(x, info)
        if code == _Failure.NONE and self.controller.can_fail:
            out = self.controller.control(x)
            if out.failed:
                why = f"{_ending(_Failure.CONTROLLER, 0.0, t, self.opts).reason}: {out.message}"
                return _Ending(WalkStatus.CONTROLLER_FAILED, why, t)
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
        rising_out = foot_vz > 0.0 and (
            foot_z > -RISING_FOOT_PENETRATION or not self.terrain.flat
        )  # on uneven ground a first step may start with the swing foot under it: lifting off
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
            if not self.terrain.flat and self._struck_riser(xa, xb):
                ts.append(t_event)
                xs.append(x_event)
                infos.append(info_event)
                edge = _ending(_Failure.RISER, self.stance[0] + info_event[0], t_event, self.opts)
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


def _check_controller(controller: object, backend: str) -> None:
    """A :class:`~biped_pin.Controller`, and one the backend runs (ParameterError if not)."""
    if not isinstance(controller, Controller):
        raise ParameterError(
            "controller must be a Controller (FeedbackLinearization, JointPD, ClfQp, ...), got "
            f"{type(controller).__name__}"
        )
    if backend == "numba" and type(controller) is not FeedbackLinearization:
        raise ParameterError(
            f"the numba backend runs FeedbackLinearization only, not {type(controller).__name__}"
            " (use backend='pinocchio')"
        )


def simulate(
    biped: PlanarBiped,
    controller: Controller,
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
    _check_controller(controller, backend)
    controller.gait.outputs.check_robot(biped, "simulate")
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
    if backend == "numba" and not opts.terrain.flat:
        raise ParameterError(
            f"the numba backend walks on flat ground only, not on {opts.terrain.describe()} "
            "(use backend='pinocchio')"
        )
    if backend == "numba":
        return simulate_compiled(biped, controller, x, steps, opts, perturbation)
    runner = _StepRunner(biped, controller, opts)
    done: list[Step] = []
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
        return _step(index, t, x, info, m, foot_x, (work, peak, worst), extra)

    for k in range(steps):
        if t0 >= opts.max_walk_duration:
            limit = _ending(_Failure.TIME_STEP, 0.0, t0, opts)
            return _ended(done, limit, k, opts, biped, controller)
        runner.stance = (foot_x, foot_z)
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
        lifts_off = impact.lifts_off
        if not terrain.flat:  # the impulse in the frame of the ground it lands on
            ft, fn = terrain.in_frame(foot_x + info_minus[0], impact.impulse)
            lifts_off = float(terrain.frame(foot_x)[1] @ impact.swing_foot_velocity) >= 0.0
        valid = fn > 0 and abs(ft) <= opts.mu * fn and lifts_off
        if opts.contact_checks and not valid:
            done.append(replace(step, x_plus=None))
            return _ended(done, _impact_ending(impact, t_event, opts), k, opts, biped, controller)
        done.append(step)
        foot_x += info_minus[0]
        foot_z = terrain.height(foot_x)  # on the ground, to the event tolerance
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
