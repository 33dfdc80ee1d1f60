"""Running on Pinocchio: the running controller, the hybrid simulation and the Poincare map
(biped_pin.walking.running) against the collocated RABBIT running gait.

The gait comes from a module-scoped fixture that collocates the shipped running problem (about
15 s, so the tests using it are slow).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

import biped_pin
from biped_pin.exceptions import GaitError, ParameterError, StateError
from biped_pin.hzd.gait import OutputMap
from biped_pin.hzd.hybrid_gait import DomainGait, HybridGait
from biped_pin.robot.flight import com_state
from biped_pin.robot.robots import shipped_robot
from biped_pin.walking.running import (
    FLIGHT_PHASE_LIMIT,
    RUN_STATUSES,
    RunningController,
    running_poincare,
    simulate_running,
)

#: The collocation's accuracy, measured: with Hermite-Simpson (30 stance intervals) the closed
#: loop from the gait's post-impact state lifts off 5e-6 s early with |dq| 1.2e-3 rad/s and
#: |q| 8e-6 rad from the collocation's last stance point; with Radau (degree 5, the default
#: since) 4e-12 s, 9e-10 rad/s, 2e-11 rad. The bounds hold for both [s, rad, rad/s, m, m/s].
TIME_TOL = 5e-5
POSITION_TOL = 1e-4
RATE_TOL = 5e-3
#: From the collocation's own flight start the flight alone is reproduced to 5e-7.
FLIGHT_TOL = 1e-5
#: The law is the collocation's: its inputs at the points agree to round-off [N m].
INPUT_TOL = 1e-7
#: Conservation in flight (integrator tolerance 1e-10) [m, m/s, kg m^2/s].
CONSERVATION_TOL = 1e-9
#: The located lift-off's normal force [N].
LIFTOFF_FORCE_TOL = 1e-6
#: The closed loop's periodic orbit is not the collocated one but near it (measured: the step
#: 5.5e-5 s shorter, the post-impact state 1.5e-4 away) [s].
ORBIT_PERIOD_TOL = 2e-4
#: 20 steps on the fixed point repeat the period to this [s].
PERIOD_TOL = 1e-6


# ------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def biped():
    return biped_pin.rabbit()


@pytest.fixture(scope="module")
def gait(biped):
    """The shipped running problem collocated afresh (its points are what the simulator is
    compared with), verified."""
    from biped_pin.hzd.hybrid_gait import collocate_gait, shipped_collocation

    problem, settings = shipped_collocation("rabbit", "running")
    result = collocate_gait(biped, problem, "running", settings)
    assert result.success, f"the running collocation is not verified: {result.message}"
    return result.gait


@pytest.fixture(scope="module")
def one_step(biped, gait):
    return simulate_running(biped, gait, steps=1)


@pytest.fixture(scope="module")
def poincare(biped, gait):
    return running_poincare(biped, gait)


@pytest.fixture(scope="module")
def run20(biped, gait, poincare):
    return simulate_running(biped, gait, x0=poincare.fixed_point, steps=20)


def _fake_gait(biped) -> HybridGait:
    """A running gait of the right shapes (no dynamics): enough for the argument checks."""
    omap = OutputMap(biped.coordinate_names, (1.0, 1.0, 0.5, 0.0, 0.0), -math.pi, biped.input_names)
    n, m = biped.nq, biped.nu

    def domain(name, kind, guard, order, th0, th1, size):
        return DomainGait(
            name, kind, guard, np.zeros((m, order + 1)), 0.1, th0, th1,
            np.linspace(0, 0.1, 3), np.zeros((size, 3)), np.zeros((m, 3)), np.zeros((2, 3)),
        )  # fmt: skip

    domains = (
        domain("stance", "stance", "liftoff", 5, -0.3, 0.3, 2 * n),
        domain("flight", "flight", "touchdown", 4, math.nan, math.nan, 2 * n + 4),
    )
    return HybridGait("running", domains, omap, 0.2, 0.2, 1.0, 1.0)


# ------------------------------------------------------------------------------ bad input
def test_bad_input_raises_package_errors(biped):
    fake = _fake_gait(biped)
    with pytest.raises(ParameterError):
        simulate_running(object(), fake)
    with pytest.raises(GaitError):
        simulate_running(biped, object())
    with pytest.raises(GaitError):
        simulate_running(biped, dataclasses.replace(fake, gait_type="walking"))
    with pytest.raises(GaitError):
        simulate_running(biped, dataclasses.replace(fake, domains=fake.domains[:1]))
    with pytest.raises(GaitError):  # another robot's coordinates
        simulate_running(shipped_robot("three_link"), fake)
    with pytest.raises(StateError):
        simulate_running(biped, fake, x0=np.zeros(3))
    with pytest.raises(StateError):
        simulate_running(biped, fake, x0=np.full(2 * biped.nq, np.nan))
    for steps in (0, -1, 2.5, True):
        with pytest.raises(ParameterError):
            simulate_running(biped, fake, steps=steps)
    for kwargs in ({"mu": 0.0}, {"mu": math.nan}, {"rtol": -1.0}, {"max_flight_time": 0.0}):
        with pytest.raises(ParameterError):
            simulate_running(biped, fake, **kwargs)
    with pytest.raises(ParameterError):
        simulate_running(biped, fake, controller="fl")
    other = RunningController(biped, _fake_gait(biped))
    with pytest.raises(ParameterError):  # a controller of another gait
        simulate_running(biped, fake, controller=other)
    with pytest.raises(ParameterError):
        RunningController(biped, fake, kp=-1.0)
    with pytest.raises(ParameterError):
        RunningController(biped, fake, kd=math.inf)
    with pytest.raises(GaitError):
        RunningController(biped, fake, flight_alpha=np.zeros((2, 2)))
    ctrl = RunningController(biped, fake)
    with pytest.raises(StateError):
        ctrl.stance_inputs(np.zeros(2), np.zeros(5))
    with pytest.raises(StateError):
        ctrl.flight_inputs(np.zeros(7), np.full(7, np.inf), 0.0)
    with pytest.raises(ParameterError):
        ctrl.flight_inputs(np.zeros(7), np.zeros(7), math.nan)
    with pytest.raises(ParameterError):
        running_poincare(biped, fake, fd_step=0.0)
    with pytest.raises(ParameterError):
        running_poincare(biped, fake, max_iterations=0)


def test_default_gains_are_the_collocations(biped):
    from biped_pin.hzd.collocation import OUTPUT_RATE

    ctrl = RunningController(biped, _fake_gait(biped))
    assert ctrl.kp == OUTPUT_RATE**2
    assert ctrl.kd == 2 * OUTPUT_RATE


# ------------------------------------------------------------------------------ the gait
@pytest.mark.slow
def test_controller_is_the_collocations_law(biped, gait):
    """At every collocation point the controller's inputs are the collocated ones."""
    ctrl = RunningController(biped, gait)
    stance, flight = gait.domains
    n = biped.nq
    for k in range(stance.x.shape[1]):
        u = ctrl.stance_inputs(stance.x[:n, k], stance.x[n:, k])
        np.testing.assert_allclose(u, stance.u[:, k], rtol=0, atol=INPUT_TOL)
    for k in range(flight.x.shape[1]):
        u = ctrl.flight_inputs(flight.x[: n + 2, k], flight.x[n + 2 :, k], flight.t[k])
        np.testing.assert_allclose(u, flight.u[:, k], rtol=0, atol=INPUT_TOL)


@pytest.mark.slow
def test_simulation_reproduces_the_collocation(biped, gait, one_step):
    """(a) From the orbit's x0, lift-off, touchdown and the step's times are the
    collocation's to its accuracy."""
    assert one_step.status == "completed", one_step.message
    step = one_step.steps[0]
    stance, flight = gait.domains
    n = biped.nq
    assert abs(step.stance_time - stance.duration) < TIME_TOL
    assert abs(step.flight_time - flight.duration) < TIME_TOL
    assert abs(step.period - gait.period) < TIME_TOL
    assert abs(step.step_length - gait.step_length) < POSITION_TOL
    np.testing.assert_allclose(step.liftoff_state[:n], stance.x[:n, -1], atol=POSITION_TOL)
    np.testing.assert_allclose(step.liftoff_state[n:], stance.x[n:, -1], atol=RATE_TOL)
    m = n + 2
    np.testing.assert_allclose(step.touchdown_minus[:m], flight.x[:m, -1], atol=POSITION_TOL)
    np.testing.assert_allclose(step.touchdown_minus[m:], flight.x[m:, -1], atol=RATE_TOL)
    np.testing.assert_allclose(step.touchdown_plus[:n], stance.x[:n, 0], atol=POSITION_TOL)
    np.testing.assert_allclose(step.touchdown_plus[n:], stance.x[n:, 0], atol=RATE_TOL)


@pytest.mark.slow
def test_flight_alone_reproduces_the_collocation(biped, gait):
    """From the collocation's own lift-off state the flight lands where it does."""
    stance, flight = gait.domains
    n = biped.nq
    x_lo = np.concatenate([flight.x[2 : n + 2, 0], flight.x[n + 4 :, 0]])
    np.testing.assert_allclose(x_lo, stance.x[:, -1], atol=1e-9)  # continuity at lift-off
    # Integrate the flight by itself through the simulator's flight (a stance of zero time is
    # not a step), so compare its closed loop at the points with solve_ivp here.
    from scipy.integrate import solve_ivp

    ctrl = RunningController(biped, gait)
    m = n + 2

    def rhs(t, z):
        return np.concatenate([z[m:], ctrl.flight_closed_loop(z[:m], z[m:], t)[0]])

    sol = solve_ivp(
        rhs, (0.0, flight.duration), flight.x[:, 0], method="DOP853", rtol=1e-12, atol=1e-12,
        t_eval=flight.t,
    )  # fmt: skip
    assert np.abs(sol.y - flight.x).max() < FLIGHT_TOL


@pytest.mark.slow
def test_liftoff_where_the_normal_force_vanishes(run20):
    """(d) The recorded F_N at lift-off is zero and it was positive before."""
    assert run20.status == "completed", run20.message
    for step in run20.steps:
        assert abs(step.liftoff_force) < LIFTOFF_FORCE_TOL
        assert step.force_before_liftoff > 0.0
    s = run20.samples
    stance = s.domain == 0
    assert s.grf[stance, 1].min() > -LIFTOFF_FORCE_TOL
    assert np.all(s.grf[~stance] == 0.0)


@pytest.mark.slow
def test_flight_is_ballistic_and_conserves_angular_momentum(biped, run20):
    """(c) In every flight the COM follows the parabola of its lift-off state and the
    angular momentum about it is constant."""
    s = run20.samples
    g = biped.gravity
    t_start = 0.0
    flights = 0
    for step in run20.steps:
        t0 = t_start + step.stance_time
        sel = np.flatnonzero((s.domain == 1) & (s.t >= t0 - 1e-12))
        sel = sel[s.t[sel] <= t0 + step.flight_time + 1e-12]
        assert len(sel) > 3
        n = biped.nq
        x_lo = step.liftoff_state
        com0 = com_state(biped, np.r_[0.0, 0.0, x_lo[:n]], np.r_[0.0, 0.0, x_lo[n:]])
        t = s.t[sel] - t0
        x0 = com0.position + np.array([s.stance_foot[sel[0], 0], 0.0])
        v0 = com0.velocity
        parabola = np.c_[x0[0] + v0[0] * t, x0[1] + v0[1] * t - g * t**2 / 2]
        assert np.abs(s.com[sel] - parabola).max() < CONSERVATION_TOL
        velocity = np.c_[v0[0] + 0 * t, v0[1] - g * t]
        assert np.abs(s.com_velocity[sel] - velocity).max() < CONSERVATION_TOL
        assert np.ptp(s.angular_momentum[sel]) < CONSERVATION_TOL
        t_start += step.period
        flights += 1
    assert flights == 20


@pytest.mark.slow
def test_fixed_point_repeats_the_period(gait, run20, poincare):
    """(b) 20 steps from the closed loop's fixed point repeat its period."""
    assert run20.status == "completed", run20.message
    assert len(run20.steps) == 20
    periods = run20.periods
    assert np.abs(periods - poincare.period).max() < PERIOD_TOL
    assert abs(poincare.period - gait.period) < ORBIT_PERIOD_TOL
    assert np.abs(run20.final_state - poincare.fixed_point).max() < 1e-6
    assert run20.samples.t[-1] == pytest.approx(periods.sum(), abs=1e-12)
    d = run20.to_dict()
    assert d["status"] == "completed" and len(d["steps"]) == 20


@pytest.mark.slow
def test_poincare_map_is_stable(gait, poincare):
    """(e) The closed loop's orbit is a fixed point of the map and every eigenvalue of the
    map's Jacobian lies inside the unit circle (no event-based update needed)."""
    assert poincare.residual < 1e-9
    assert poincare.start_residual < RATE_TOL  # the collocated orbit is near the closed loop's
    assert poincare.jacobian.shape == (10, 10)
    assert poincare.stable
    assert np.all(np.abs(poincare.eigenvalues) < 1.0)
    mags = np.abs(poincare.eigenvalues)
    assert np.all(np.diff(mags) <= 1e-15)  # sorted, largest first


@pytest.mark.slow
@pytest.mark.parametrize("rate", [-1.0, 1.5, -4.0])
def test_perturbed_start_ends_with_a_status(biped, gait, rate):
    """(f) A start far from the orbit ends the run with a fall status, not an exception."""
    x0 = np.array(gait.domains[0].x[:, 0])
    x0[biped.nq] += rate  # pitch rate [rad/s]
    result = simulate_running(biped, gait, x0=x0, steps=5)
    assert result.status in RUN_STATUSES
    assert result.status != "completed"
    assert result.message
    assert len(result.steps) < 5


def _bernstein(alpha: np.ndarray, s: float) -> np.ndarray:
    """The Bezier curves at s by de Casteljau's recursion (affine combinations: it extends the
    polynomial past s = 1 too), written apart from the package's power sums."""
    points = [alpha[:, k].astype(float) for k in range(alpha.shape[1])]
    while len(points) > 1:
        points = [(1 - s) * a + s * b for a, b in itertools.pairwise(points)]
    return points[0]


def test_flight_outputs_continue_the_curves_past_the_flight(biped):
    """A late touchdown's reference is the flight curves' polynomial continuation, smooth at
    s = 1 (the reference and its rate as de Casteljau's, the rate the time derivative of the
    reference); past FLIGHT_PHASE_LIMIT the posture at that phase is held, at rest."""
    fake = _fake_gait(biped)
    alpha = np.sin(np.arange(20.0)).reshape(4, 5)
    ctrl = RunningController(biped, fake, flight_alpha=alpha)
    q, dq = np.full(biped.nq, 0.3), np.zeros(biped.nq)
    H0 = np.array(fake.outputs.H0)
    T = fake.domains[1].duration
    dt = 1e-4 * T  # the differences' truncation (dt^2 terms) and round-off both ~1e-8
    ref = lambda t: H0 @ q - ctrl.flight_outputs(q, dq, t)[0]  # noqa: E731
    for s in (0.5, 1.0, 1.1, FLIGHT_PHASE_LIMIT - 0.01):
        y, dy, ddh = ctrl.flight_outputs(q, dq, s * T)
        np.testing.assert_allclose(H0 @ q - y, _bernstein(alpha, s), atol=1e-12)
        # with dq = 0: dy = -dh/dt; central differences of the reference in time
        rate = (ref(s * T + dt) - ref(s * T - dt)) / (2 * dt)
        np.testing.assert_allclose(-dy, rate, rtol=1e-6, atol=1e-6 * np.abs(dy).max())
        accel = (ref(s * T + dt) - 2 * ref(s * T) + ref(s * T - dt)) / dt**2
        np.testing.assert_allclose(ddh, accel, rtol=1e-5, atol=1e-5 * np.abs(ddh).max())
    y, dy, ddh = ctrl.flight_outputs(q, dq, 3.0 * T)
    np.testing.assert_allclose(H0 @ q - y, _bernstein(alpha, FLIGHT_PHASE_LIMIT), atol=1e-12)
    assert np.all(dy == 0.0) and np.all(ddh == 0.0)
    assert ctrl.with_flight_alpha(alpha * 0).flight_alpha.sum() == 0.0


@pytest.mark.slow
def test_the_step_map_is_differentiable_at_its_fixed_point(biped, gait, poincare):
    """The orbit's touchdown is at the end of the flight's curves, s = 1: the map must be
    smooth across it for its Jacobian (and so the eigenvalues) to mean anything. Forward and
    backward differences of a differentiable map agree as the step shrinks, linearly; at a
    kink (the reference held at s = 1 had one) they differ by O(1) however small the step."""

    def image(x):
        run = simulate_running(biped, gait, x0=x, steps=1, rtol=1e-12, atol=1e-12)
        assert run.status == "completed", run.message
        return run.steps[0].touchdown_plus

    x = poincare.fixed_point
    center = image(x)
    gaps = []
    for h in (1e-5, 2.5e-6):
        gap = 0.0
        for i in range(len(x)):
            e = np.zeros(len(x))
            e[i] = h
            forward = (image(x + e) - center) / h
            backward = (center - image(x - e)) / h
            gap = max(gap, float(np.abs(forward - backward).max()))
        gaps.append(gap)
    scale = float(np.abs(poincare.jacobian).max())
    assert gaps[0] < 1e-3 * scale
    assert gaps[1] < 0.5 * gaps[0]  # shrinks with the step (measured: by 4, as h)


@pytest.mark.slow
def test_a_perturbation_decays_at_the_dominant_eigenvalue(biped, gait, poincare):
    """The linearization against the nonlinear closed loop: a small push along the dominant
    eigenvector shrinks by the dominant eigenvalue every step once the other modes (|lambda|
    <= 0.08) have died out."""
    values, vectors = np.linalg.eig(poincare.jacobian)
    k = int(np.argmax(np.abs(values)))
    lam = values[k]
    assert abs(lam.imag) < 1e-12  # real, with a real eigenvector
    v = np.real(vectors[:, k])
    x0 = poincare.fixed_point + 1e-5 * v / np.abs(v).max()
    run = simulate_running(biped, gait, x0=x0, steps=6, rtol=1e-12, atol=1e-12)
    assert run.status == "completed", run.message
    d = [float(v @ (s.touchdown_plus - poincare.fixed_point)) for s in run.steps]
    ratios = np.array(d[1:]) / np.array(d[:-1])
    assert ratios[-3:] == pytest.approx(lam.real, rel=1e-3)
