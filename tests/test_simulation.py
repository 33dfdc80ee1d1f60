"""The hybrid simulator, checked against independent references.

References: the periodic orbit of the zero dynamics (itself checked against brute force in
test_zero_dynamics) for the on-orbit walk; the CONVENTIONS.md formulas for the swing-foot
position, the hip height and the torso lean; Newton's law on the point masses of CONVENTIONS.md
(positions written out here, accelerations by central differences) for the ground reaction; an
independent ``solve_ivp`` integration of ``biped.forward_dynamics`` under ``controller.control``
for the continuous phase; ``biped.impact_map`` for the impacts; and the brute-force restricted
Poincare map of ``hzd_reference`` for the step-to-step map.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import biped_pin
from biped_pin.hzd.gait import BezierGait
from biped_pin.hzd.gait_io import default_gait
from biped_pin.hzd.zero_dynamics import ZeroDynamics
from biped_pin.robot.parameters import BipedParameters
from biped_pin.robot.robots import ThreeLinkBiped
from biped_pin.walking.controller import REPORT_GAINS, FeedbackLinearization
from biped_pin.walking.simulation import SimulationOptions, Step, WalkResult, WalkStatus, simulate

from hzd_reference import brute_force_map

N_STEPS = 10
PERTURBATION = np.array([0.0, -0.02, -0.03, 0.1, 0.2, -0.2])


# ------------------------------------------------------------------ independent formulas
def swing_foot(x, r=1.0):
    """[x, z] of the swing foot (CONVENTIONS.md)."""
    q1, q2 = x[0], x[1]
    return np.array(
        [-r * math.sin(q1) + r * math.sin(q1 + q2), r * math.cos(q1) - r * math.cos(q1 + q2)]
    )


def phase(gait, x):
    return (x[0] - gait.theta_plus) / (gait.theta_minus - gait.theta_plus)


def outputs(gait, x):
    s = phase(gait, x)
    return x[1:3] - gait.h(s), x[4:6] - gait.dh(s) * x[3] / gait.delta_theta


def point_masses(q, p: BipedParameters):
    """(mass, [x, z]) of the four point masses of CONVENTIONS.md."""
    q1, q2, q3 = q
    r, l = p.leg_length, p.torso_length
    hip = np.array([-r * math.sin(q1), r * math.cos(q1)])
    swing_dir = np.array([math.sin(q1 + q2), -math.cos(q1 + q2)])
    torso_dir = np.array([math.sin(q1 + q3), -math.cos(q1 + q3)])
    return [
        (p.leg_mass, hip / 2),
        (p.hip_mass, hip),
        (p.leg_mass, hip + r / 2 * swing_dir),
        (p.torso_mass, hip + l * torso_dir),
    ]


def newton_grf(q, dq, ddq, p: BipedParameters):
    """Ground reaction [F_T, F_N] = sum m_i (a_i + g e_z), a_i by central differences in time."""
    h = 1e-3

    def mass_moment(t):  # sum m_i p_i along q(t) = q + dq t + ddq t^2 / 2
        qt = q + dq * t + 0.5 * ddq * t**2
        return sum(m * pos for m, pos in point_masses(qt, p))

    acc = (mass_moment(h) - 2 * mass_moment(0.0) + mass_moment(-h)) / h**2
    total = 2 * p.leg_mass + p.hip_mass + p.torso_mass
    return acc + np.array([0.0, total * p.gravity])


# --------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def ctrl(biped, gait):
    return FeedbackLinearization(biped, gait)


@pytest.fixture(scope="module")
def x0(gait, orbit):
    return gait.state(gait.theta_plus, orbit.dtheta_plus)


@pytest.fixture(scope="module")
def walk(biped, ctrl, x0):
    return simulate(biped, ctrl, x0, N_STEPS)


@pytest.fixture(scope="module")
def perturbed_walk(biped, ctrl, x0):
    return simulate(biped, ctrl, x0 + PERTURBATION, N_STEPS)


def variant_gait(biped, q2_interior):
    """An impact-invariant gait with the default gait's torso profile and touchdown posture and
    the given interior swing-leg coefficients ``alpha[0, 2:4]``."""
    g = default_gait()
    return BezierGait.impact_invariant(
        biped, g.theta_minus, [q2_interior, g.alpha[1, 2:4]], [-2 * g.theta_minus, g.alpha[1, 4]]
    )


def on_orbit_start(biped, gait):
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    assert orbit.exists, orbit.message
    return gait.state(gait.theta_plus, orbit.dtheta_plus), orbit


# ------------------------------------------------------------------------ the on-orbit walk
def test_on_orbit_walk_repeats_the_periodic_orbit(walk, gait, orbit):
    assert isinstance(walk, WalkResult)
    assert walk.status is WalkStatus.COMPLETED
    assert walk.failed_step is None and walk.failed_time is None
    assert str(N_STEPS) in walk.message
    assert len(walk.steps) == N_STEPS == len(walk.finished_steps)
    for k, step in enumerate(walk.steps):
        assert isinstance(step, Step) and step.index == k
        assert step.x_minus[3] == pytest.approx(orbit.dtheta_minus, abs=1e-6)
        assert step.dtheta_minus == step.x_minus[3]
        assert step.period == pytest.approx(orbit.period, abs=1e-6)
        np.testing.assert_allclose(
            step.x_minus, gait.pre_impact_state(orbit.dtheta_minus), atol=1e-6
        )
        # r = 1 and q2- = -2 q1-: the step length is 2 sin(-q1-).
        assert step.step_length == pytest.approx(2 * math.sin(-step.x_minus[0]), abs=1e-9)
        assert step.step_length == pytest.approx(orbit.step_length, abs=1e-6)


def test_walk_totals_are_consistent_with_the_steps(walk, orbit):
    lengths = [s.step_length for s in walk.steps]
    periods = [s.period for s in walk.steps]
    assert walk.distance == pytest.approx(sum(lengths), rel=1e-14)
    assert walk.distance == pytest.approx(N_STEPS * orbit.step_length, abs=1e-5)
    duration = walk.steps[-1].t[-1] - walk.steps[0].t[0]
    assert sum(periods) == pytest.approx(duration, abs=1e-12)
    assert walk.total_time == pytest.approx(duration, abs=1e-12)
    assert walk.average_speed == pytest.approx(walk.distance / duration, rel=1e-12)
    assert walk.average_speed == pytest.approx(orbit.speed, rel=1e-6)
    np.testing.assert_array_equal(walk.x_minus(), np.array([s.x_minus for s in walk.steps]))
    # Trapezoidal rule on the integrator's samples vs the orbit's Chebyshev quadrature.
    assert walk.cost_of_transport == pytest.approx(orbit.cost_of_transport, rel=1e-2)
    for step in walk.steps:
        assert step.peak_torque == pytest.approx(float(np.abs(step.u).max()))
        assert step.peak_torque <= orbit.peak_torque * (1 + 1e-6)
        assert step.peak_torque == pytest.approx(orbit.peak_torque, rel=1e-3)


def test_touchdown_events_are_on_the_ground_past_the_band(walk, biped, gait):
    band_hi = walk.options.scuff_band[1]
    for step in walk.steps:
        foot_x, foot_z = swing_foot(step.x_minus)
        assert abs(foot_z) < 1e-9
        assert step.swing_height_at_touchdown == pytest.approx(foot_z, abs=1e-12)
        assert foot_x > 0 and step.step_length == pytest.approx(foot_x, abs=1e-12)
        assert phase(gait, step.x_minus) > band_hi
        # The foot guard: the last sample before the event is above the ground.
        assert swing_foot(step.x[-2])[1] > 0
        # The event is the last sample of the step.
        np.testing.assert_array_equal(step.x[-1], step.x_minus)
        assert step.t[-1] - step.t[0] == pytest.approx(step.period, abs=1e-12)
        assert np.all(np.diff(step.t) > 0)
        impact = biped.impact_map(step.x_minus)
        np.testing.assert_allclose(step.x_plus, impact.x_plus, rtol=0, atol=1e-12)
        np.testing.assert_allclose(step.impulse, impact.impulse, rtol=0, atol=1e-12)
        assert impact.is_valid(walk.options.mu)


def test_touchdown_is_located_to_the_event_tolerance_in_few_reintegrations(
    biped, ctrl, x0, monkeypatch
):
    """Newton from the guard's Hermite root: at most three re-integrations a touchdown, and the
    touchdown time equal to an independent one (SciPy's event location at rtol 1e-13 from the
    last sample before touchdown, on the closed-form foot height) to the tolerance, 1e-12 s.

    Before, a Newton update smaller than the time's rounding left the bracket and the locator
    bisected to the tolerance: 12 re-integrations a touchdown on average, up to 22.
    """
    from biped_pin.walking.backends import reference as sim

    per_touchdown = []
    original_locate = sim._StepRunner.locate
    original_integrate = sim._StepRunner.integrate_to

    def locate(self, *args):
        per_touchdown.append(0)
        return original_locate(self, *args)

    def integrate_to(self, *args):
        if per_touchdown:
            per_touchdown[-1] += 1
        return original_integrate(self, *args)

    monkeypatch.setattr(sim._StepRunner, "locate", locate)
    monkeypatch.setattr(sim._StepRunner, "integrate_to", integrate_to)
    result = simulate(biped, ctrl, x0, 10)
    assert result.status is WalkStatus.COMPLETED
    assert len(per_touchdown) == 10 and max(per_touchdown) <= 3

    def height(t, x):
        return swing_foot(x)[1]

    height.terminal = True
    height.direction = -1
    for step in result.steps:
        ta, xa = step.t[-2], step.x[-2]
        ref = solve_ivp(
            lambda t, x: ctrl.closed_loop(x)[0],
            (ta, ta + 0.1),
            xa,
            method="DOP853",
            rtol=1e-13,
            atol=1e-14,
            events=height,
        )
        (t_ref,) = ref.t_events[0]
        assert step.t[-1] == pytest.approx(t_ref, abs=result.options.event_tolerance)


def test_steps_chain_in_state_time_and_position(walk, x0):
    np.testing.assert_array_equal(walk.steps[0].x[0], x0)
    assert walk.steps[0].t[0] == 0.0
    assert walk.steps[0].stance_foot_x == 0.0
    foot = 0.0
    for prev, step in zip(walk.steps, walk.steps[1:], strict=False):
        np.testing.assert_array_equal(step.x[0], prev.x_plus)
        assert step.t[0] == prev.t[-1]
        foot += prev.step_length
        assert step.stance_foot_x == pytest.approx(foot, abs=1e-12)


def test_swing_foot_stays_above_the_ground_outside_the_scuff_band(walk, gait):
    lo, hi = walk.options.scuff_band
    for step in walk.steps:
        for x in step.x[1:-1]:
            s = phase(gait, x)
            if not lo <= s <= hi:
                assert swing_foot(x)[1] > -1e-9, (step.index, s)


def test_phase_guard_gives_the_same_steps_on_an_invariant_gait(biped, ctrl, x0, walk):
    by_phase = simulate(biped, ctrl, x0, N_STEPS, guard="phase")
    assert by_phase.status is WalkStatus.COMPLETED
    assert by_phase.options.guard == "phase" and walk.options.guard == "foot"
    for a, b in zip(walk.steps, by_phase.steps, strict=True):
        np.testing.assert_allclose(b.x_minus, a.x_minus, atol=1e-6)
        np.testing.assert_allclose(b.x_plus, a.x_plus, atol=1e-6)
        assert b.period == pytest.approx(a.period, abs=1e-6)
        assert b.step_length == pytest.approx(a.step_length, abs=1e-6)


def test_continuous_phase_matches_an_independent_integration(biped, ctrl, walk):
    step = walk.steps[0]

    def rhs(t, x):
        return np.r_[x[3:], biped.forward_dynamics(x[:3], x[3:], ctrl.control(x).u)]

    span = (step.t[0], step.t[-1])
    sol = solve_ivp(rhs, span, step.x[0], method="DOP853", rtol=1e-11, atol=1e-12, t_eval=step.t)
    np.testing.assert_allclose(sol.y.T, step.x, rtol=0, atol=1e-7)


# ------------------------------------------------------------------------ along the steps
def test_outputs_torques_and_forces_along_the_orbit(walk, biped, ctrl, gait):
    p = biped.params
    for step in walk.steps:
        assert step.x.shape == (step.t.size, 6)
        assert step.u.shape == step.y.shape == step.dy.shape == step.grf.shape == (step.t.size, 2)
        for i, x in enumerate(step.x):
            y, dy = outputs(gait, x)
            np.testing.assert_allclose(step.y[i], y, atol=1e-12)
            np.testing.assert_allclose(step.dy[i], dy, atol=1e-12)
        assert np.abs(step.y).max() < 1e-6
        assert np.abs(step.dy).max() < 1e-6
        assert not step.saturated.any()
        assert np.all(step.grf[:, 1] > 0)
        np.testing.assert_allclose(
            step.friction_ratio, np.abs(step.grf[:, 0]) / step.grf[:, 1], rtol=1e-15
        )
    for step in walk.steps[::3]:
        for i in range(0, step.t.size, 5):
            x = step.x[i]
            u = ctrl.control(x).u
            np.testing.assert_allclose(step.u[i], u, rtol=0, atol=1e-9)
            ddq = biped.forward_dynamics(x[:3], x[3:], u)
            np.testing.assert_allclose(step.grf[i], newton_grf(x[:3], x[3:], ddq, p), atol=1e-3)


def test_ground_reaction_matches_the_zero_dynamics_on_the_orbit(walk, biped, gait):
    zd = ZeroDynamics(biped, gait)
    step = walk.steps[4]
    for i in range(0, step.t.size, 4):
        x = step.x[i]
        np.testing.assert_allclose(step.grf[i], zd.ground_reaction(x[0], x[3]), atol=1e-5)


# ------------------------------------------------------------------- a perturbed start
def test_perturbed_start_converges_at_the_rate_of_the_zero_dynamics(perturbed_walk, orbit):
    walk = perturbed_walk
    assert walk.status is WalkStatus.COMPLETED, walk.message
    errors = np.array([s.dtheta_minus - orbit.dtheta_minus for s in walk.steps])
    assert abs(errors[0]) > 1e-2
    assert abs(errors[-1]) < 0.2 * abs(errors[0])
    assert np.all(np.abs(errors[1:]) < np.abs(errors[:-1]))
    ratios = errors[1:] / errors[:-1]
    np.testing.assert_allclose(ratios[-4:], orbit.slope, atol=0.05)
    # ... and tighter: the ratio tends to the slope monotonically (the map's curvature).
    assert np.all(np.abs(ratios[-4:] - orbit.slope) < np.abs(ratios[:4] - orbit.slope))
    # The transverse error is gone after the first step...
    assert np.abs(walk.steps[0].y).max() > 1e-2
    for step in walk.steps[2:]:
        assert np.abs(step.y).max() < 1e-6


def test_late_steps_follow_the_brute_force_restricted_map(perturbed_walk, biped, gait):
    steps = perturbed_walk.steps
    for k in (N_STEPS - 3, N_STEPS - 2):
        predicted, period = brute_force_map(biped, gait, steps[k].dtheta_minus)
        assert steps[k + 1].dtheta_minus == pytest.approx(predicted, abs=1e-7)
        assert steps[k + 1].period == pytest.approx(period, abs=1e-7)


def test_same_input_gives_bit_identical_walks(biped, ctrl, x0):
    a = simulate(biped, ctrl, x0 + PERTURBATION, 4)
    b = simulate(biped, ctrl, x0 + PERTURBATION, 4)
    assert a.status is b.status and a.message == b.message
    assert len(a.steps) == len(b.steps) == 4
    for sa, sb in zip(a.steps, b.steps, strict=True):
        for name in ("t", "x", "u", "y", "dy", "grf", "x_minus", "x_plus"):
            assert np.array_equal(getattr(sa, name), getattr(sb, name)), name
        assert sa.period == sb.period


def test_perturbation_callback_is_applied_to_the_next_start(biped, ctrl, x0):
    kick = np.array([0.0, 0.0, 0.0, -0.05, 0.1, -0.1])
    calls = []

    def perturb(k, x):
        calls.append((k, x.copy()))
        out = x + kick if k == 2 else x.copy()
        x[:] = 123.0  # the callback gets a copy: scribbling on it changes nothing
        return out

    kicked = simulate(biped, ctrl, x0, 6, perturbation=perturb)
    plain = simulate(biped, ctrl, x0, 6)
    assert kicked.status is WalkStatus.COMPLETED, kicked.message
    steps = kicked.steps
    assert [k for k, _ in calls[:5]] == [0, 1, 2, 3, 4]
    for k, x in calls[:5]:
        np.testing.assert_array_equal(x, steps[k].x_plus)
        np.testing.assert_array_equal(steps[k].x_plus, biped.impact_map(steps[k].x_minus).x_plus)
    np.testing.assert_array_equal(steps[3].x[0], steps[2].x_plus + kick)
    for k in (0, 1, 3, 4):
        np.testing.assert_array_equal(steps[k + 1].x[0], steps[k].x_plus)
    # Before the kick the walk is the plain one; after it, it differs.
    for k in range(3):
        np.testing.assert_array_equal(steps[k].x, plain.steps[k].x)
    assert abs(steps[3].dtheta_minus - plain.steps[3].dtheta_minus) > 1e-3


def test_perturbation_returning_a_bad_state_raises_state_error(biped, ctrl, x0):
    with pytest.raises(biped_pin.StateError):
        simulate(biped, ctrl, x0, 3, perturbation=lambda k, x: x[:5])
    with pytest.raises(biped_pin.StateError):
        simulate(biped, ctrl, x0, 3, perturbation=lambda k, x: x * math.nan)


# ------------------------------------------------------------------------ model mismatch
@pytest.fixture(scope="module")
def heavy_torso():
    return ThreeLinkBiped.from_parameters(BipedParameters(torso_mass=11.0))


def test_model_mismatch_runs_and_uses_the_true_impact(heavy_torso, ctrl, x0):
    result = simulate(heavy_torso, ctrl, x0, 4)
    assert isinstance(result, WalkResult)
    assert result.status is WalkStatus.COMPLETED, result.message
    for step in result.steps:
        np.testing.assert_allclose(
            step.x_plus, heavy_torso.impact_map(step.x_minus).x_plus, atol=1e-12
        )
    # The true robot is heavier: the walk leaves the nominal orbit.
    assert result.steps[-1].dtheta_minus != pytest.approx(result.steps[0].dtheta_minus, abs=1e-4)


def test_model_mismatch_integrates_the_true_robot(heavy_torso, ctrl, x0):
    result = simulate(heavy_torso, ctrl, x0, 1)
    step = result.steps[0]

    def rhs(t, x):
        return np.r_[x[3:], heavy_torso.forward_dynamics(x[:3], x[3:], ctrl.control(x).u)]

    i = step.t.size // 2
    sol = solve_ivp(rhs, (0.0, step.t[i]), x0, method="DOP853", rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(step.x[i], sol.y[:, -1], atol=1e-6)


# --------------------------------------------------------------------------- failures
def check_failure(result, status, step_index):
    """A failed walk: reported in the result, with step, time and a message."""
    assert isinstance(result, WalkResult)
    assert result.status is status, result.message
    assert result.failed_step == step_index
    assert isinstance(result.failed_time, float) and math.isfinite(result.failed_time)
    assert f"step {step_index}, t = {result.failed_time:.4f} s" in result.message
    assert len(result.steps) == step_index + 1
    last = result.steps[-1]
    assert last.index == step_index and last.x_plus is None
    assert result.failed_time == pytest.approx(last.t[-1], abs=1e-12)
    assert len(result.finished_steps) == step_index
    assert status.value in result.summary()
    return last


def test_fell_torso_far_off(biped, ctrl, x0):
    x = x0 + np.array([0.0, 0.0, 1.5, 0.0, 0.0, 0.0])
    assert abs(math.pi - x[0] - x[2]) > SimulationOptions().max_torso_lean
    result = simulate(biped, ctrl, x, 5)
    last = check_failure(result, WalkStatus.FELL, 0)
    assert last.t.tolist() == [0.0] and "torso" in result.message


def test_fell_swing_foot_starts_under_the_ground(biped, ctrl, x0):
    # q2 + 0.02 at s = 0 puts the swing foot 4 mm under the ground: a trip at once.
    x = x0 + np.array([0.0, 0.02, -0.03, 0.1, 0.2, -0.2])
    assert swing_foot(x)[1] < -SimulationOptions().ground_tolerance
    result = simulate(biped, ctrl, x, 5)
    check_failure(result, WalkStatus.FELL, 0)
    assert result.failed_time == 0.0 and "swing foot" in result.message


def test_fell_too_slow_to_vault_over(biped, ctrl, gait, orbit):
    # At 40 % of the orbit's speed the robot falls back; its swing foot strikes the ground
    # behind the start of the step.
    x = gait.state(gait.theta_plus, 0.4 * orbit.dtheta_plus)
    result = simulate(biped, ctrl, x, 5)
    last = check_failure(result, WalkStatus.FELL, 0)
    assert result.failed_time > 0.1
    assert phase(gait, last.x[-1]) < biped_pin.STRAIGHT_LEG_SCUFF_BAND[0]
    assert swing_foot(last.x[-1])[1] < -SimulationOptions().ground_tolerance
    assert np.all(last.x[1:, 3] > last.x[0, 3])  # decelerated from the start


def test_fell_after_a_backward_kick_in_a_later_step(biped, ctrl, x0):
    def kick(k, x):
        return x + np.array([0.0, 0.0, 0.0, 0.6, 0.0, 0.0]) if k == 1 else x

    result = simulate(biped, ctrl, x0, 5, perturbation=kick)
    check_failure(result, WalkStatus.FELL, 2)
    assert result.failed_time > result.steps[2].t[0]
    assert result.steps[1].x_plus is not None


def test_stalled_when_the_step_takes_too_long(biped, ctrl, x0, gait):
    result = simulate(biped, ctrl, x0, 5, max_step_duration=0.2)
    last = check_failure(result, WalkStatus.STALLED, 0)
    assert result.failed_time == pytest.approx(0.2, abs=1e-12)
    assert last.x_minus is None and math.isnan(last.period) and math.isnan(last.step_length)
    assert phase(gait, last.x[-1]) < 1.0


def test_stance_foot_lifted_at_once(biped, ctrl, x0):
    result = simulate(biped, ctrl, x0, 5, min_normal_force=1e4)
    last = check_failure(result, WalkStatus.STANCE_FOOT_LIFTED, 0)
    assert result.failed_time == 0.0 and last.grf[-1, 1] < 1e4


def test_stance_foot_lifted_mid_step(biped, ctrl, x0, orbit):
    # The orbit's normal force dips to ~247 N near touchdown.
    limit = orbit.min_normal_force + 12.0
    result = simulate(biped, ctrl, x0, 5, min_normal_force=limit)
    last = check_failure(result, WalkStatus.STANCE_FOOT_LIFTED, 0)
    assert result.failed_time > 0.5
    assert last.grf[-1, 1] < limit and np.all(last.grf[:-1, 1] >= limit)
    x = last.x[-1]
    ddq = biped.forward_dynamics(x[:3], x[3:], last.u[-1])
    assert newton_grf(x[:3], x[3:], ddq, biped.params)[1] < limit


def test_stance_foot_slipped_at_once(biped, ctrl, x0):
    result = simulate(biped, ctrl, x0, 5, mu=0.05)
    last = check_failure(result, WalkStatus.STANCE_FOOT_SLIPPED, 0)
    assert last.friction_ratio[-1] > 0.05 and "mu = 0.05" in result.message


def test_stance_foot_slipped_mid_step(biped, ctrl, x0, orbit):
    # The orbit needs up to ~0.30 during the step but only ~0.24 at the impact.
    mu = 0.25
    assert orbit.impact_friction_ratio < mu < orbit.max_friction_ratio
    result = simulate(biped, ctrl, x0, 5, mu=mu)
    last = check_failure(result, WalkStatus.STANCE_FOOT_SLIPPED, 0)
    assert result.failed_time > 0.5
    assert last.friction_ratio[-1] > mu and np.all(last.friction_ratio[:-1] <= mu)


def test_impact_invalid_impulse_outside_the_friction_cone(biped, ctrl):
    # A gait whose impact needs more friction than its stance phase: with mu in between, the
    # walk reaches touchdown and the impulse leaves the cone.
    gait = variant_gait(biped, [-0.2, 0.1])  # stance needs ~0.45, the impact ~0.50
    x, orbit = on_orbit_start(biped, gait)
    mu = 0.5 * (orbit.max_friction_ratio + orbit.impact_friction_ratio)
    assert orbit.max_friction_ratio + 0.005 < mu < orbit.impact_friction_ratio - 0.005
    result = simulate(biped, ctrl.with_gait(gait), x, 5, guard="phase", mu=mu)
    last = check_failure(result, WalkStatus.IMPACT_INVALID, 0)
    assert np.all(last.friction_ratio <= mu)
    assert phase(gait, last.x_minus) == pytest.approx(1.0, abs=1e-9)
    impact = biped.impact_map(last.x_minus)
    assert impact.friction_ratio > mu and impact.normal_impulse > 0
    assert not impact.is_valid(mu)
    assert last.impact is not None and "impulse" in result.message
    # The same walk with the default mu = 0.6 is fine.
    fine = simulate(biped, ctrl.with_gait(gait), x, 3, guard="phase")
    assert fine.status is WalkStatus.COMPLETED, fine.message


def test_impact_invalid_early_touchdown_with_the_foot_guard(biped, ctrl):
    # This gait's swing foot dips under the ground after the scuff band, well before s = 1;
    # the foot guard catches the early touchdown, whose impulse needs |F_T|/F_N ~ 0.66 > 0.6.
    gait = variant_gait(biped, [0.2, 0.1])
    x, _ = on_orbit_start(biped, gait)
    result = simulate(biped, ctrl.with_gait(gait), x, 5)
    last = check_failure(result, WalkStatus.IMPACT_INVALID, 0)
    foot_x, foot_z = swing_foot(last.x_minus)
    assert abs(foot_z) < 1e-9 and foot_x > 0
    assert biped_pin.STRAIGHT_LEG_SCUFF_BAND[1] < phase(gait, last.x_minus) < 0.9
    impact = biped.impact_map(last.x_minus)
    assert impact.friction_ratio > 0.6
    assert np.all(last.friction_ratio <= 0.6)


def test_foot_guard_never_fires_inside_the_scuff_band(biped, ctrl):
    # Here the legs cross (q2 = 0, swing foot at the stance foot, height 0) at s ~ 0.58 with the
    # swing foot going under the ground: inside the band, so no touchdown (CONVENTIONS.md).
    gait = variant_gait(biped, [0.0, 0.1])
    x, _ = on_orbit_start(biped, gait)
    result = simulate(biped, ctrl.with_gait(gait), x, 2)
    band_hi = result.options.scuff_band[1]
    for step in result.steps:
        if step.x_minus is not None:
            assert phase(gait, step.x_minus) > band_hi
            assert swing_foot(step.x_minus)[0] > 0


# ---------------------------------------------------------------------- other gains
def test_report_gains_walk_the_same_orbit(biped, gait, orbit, x0):
    result = simulate(biped, FeedbackLinearization(biped, gait, *REPORT_GAINS), x0, 3)
    assert result.status is WalkStatus.COMPLETED
    for step in result.steps:
        assert step.dtheta_minus == pytest.approx(orbit.dtheta_minus, abs=1e-6)


def test_torque_limit_below_the_orbit_peak_saturates(biped, gait, orbit, x0):
    u_max = 0.8 * orbit.peak_torque
    ctrl = FeedbackLinearization(biped, gait, u_max=u_max)
    result = simulate(biped, ctrl, x0, 1)
    step = result.steps[0]
    assert step.saturated.any() and not step.saturated.all()
    assert np.abs(step.u).max() <= u_max
    for i in np.flatnonzero(step.saturated)[:5]:
        out = ctrl.control(step.x[i])
        assert out.saturated
        np.testing.assert_allclose(step.u[i], out.u, atol=1e-9)


# ------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "bad",
    [
        np.zeros(5),
        np.zeros(7),
        np.zeros((2, 3)),
        [0.2, -0.4, 2.9, -0.8, 0.1, math.nan],
        [0.2, -0.4, 2.9, math.inf, 0.1, 0.0],
        ["a"] * 6,
        None,
    ],
    ids=["short", "long", "matrix", "nan", "inf", "strings", "none"],
)
def test_bad_initial_state_raises_state_error(biped, ctrl, bad):
    with pytest.raises(biped_pin.StateError):
        simulate(biped, ctrl, bad, 3)


@pytest.mark.parametrize("steps", [0, -1, 1.5, 2.0, True, "3", None])
def test_bad_number_of_steps_raises_parameter_error(biped, ctrl, x0, steps):
    with pytest.raises(biped_pin.ParameterError, match="steps"):
        simulate(biped, ctrl, x0, steps)


def test_unknown_option_raises_parameter_error(biped, ctrl, x0):
    with pytest.raises(biped_pin.ParameterError, match="unknown simulation option"):
        simulate(biped, ctrl, x0, 3, frobnicate=1)


def test_unknown_guard_raises_parameter_error(biped, ctrl, x0):
    with pytest.raises(biped_pin.ParameterError, match="guard"):
        simulate(biped, ctrl, x0, 3, guard="x")
    with pytest.raises(biped_pin.ParameterError, match="guard"):
        SimulationOptions(guard="x")


@pytest.mark.parametrize(
    "kwargs",
    [
        {"rtol": 0.0},
        {"atol": -1e-9},
        {"event_tolerance": math.nan},
        {"max_step_duration": math.inf},
        {"mu": 0.0},
        {"mu": "0.6"},
        {"min_normal_force": -1.0},
        {"min_hip_height": math.nan},
        {"scuff_band": (0.7, 0.3)},
        {"scuff_band": (-0.1, 0.5)},
        {"scuff_band": (0.4, 1.2)},
    ],
    ids=lambda kw: "-".join(f"{k}={v}" for k, v in kw.items()),
)
def test_bad_options_raise_parameter_error(biped, ctrl, x0, kwargs):
    name = next(iter(kwargs))
    with pytest.raises(biped_pin.ParameterError, match=name):
        SimulationOptions(**kwargs)
    with pytest.raises(biped_pin.ParameterError, match=name):
        simulate(biped, ctrl, x0, 1, **kwargs)


@pytest.mark.parametrize("band", [0.5, (0.4, "x"), (0.1, 0.2, 0.3)], ids=["scalar", "str", "3"])
def test_malformed_scuff_band_raises_parameter_error(band):
    with pytest.raises(biped_pin.ParameterError, match="scuff_band"):
        SimulationOptions(scuff_band=band)


def test_options_object_and_overrides_combine(biped, ctrl, x0):
    opts = SimulationOptions(guard="phase", mu=0.7)
    result = simulate(biped, ctrl, x0, 1, options=opts, max_step_duration=2.0)
    assert result.options.guard == "phase" and result.options.mu == 0.7
    assert result.options.max_step_duration == 2.0
    assert opts.max_step_duration == 3.0  # the caller's options are not changed


# --------------------------------------------------------------------------- summary
def test_summary_has_a_row_per_step_and_the_status(walk):
    text = walk.summary()
    lines = text.splitlines()
    assert lines[0].split()[0] == "step"
    rows = lines[1 : 1 + N_STEPS]
    for k, (row, step) in enumerate(zip(rows, walk.steps, strict=True)):
        fields = row.split()
        assert int(fields[0]) == k
        assert float(fields[1]) == pytest.approx(step.dtheta_minus, abs=1e-6)
        assert float(fields[2]) == pytest.approx(step.period, abs=1e-6)
        assert float(fields[3]) == pytest.approx(step.step_length, abs=1e-5)
    assert lines[1 + N_STEPS].startswith("status: completed")
    assert f"distance {walk.distance:.4f} m" in text


def test_summary_of_a_failed_walk(biped, ctrl, x0):
    result = simulate(biped, ctrl, x0, 5, max_step_duration=0.2)
    lines = result.summary().splitlines()
    assert len(lines) == 3  # header, the unfinished step, the status; nothing walked
    assert lines[1].split()[0] == "0" and "nan" in lines[1]
    assert lines[2] == f"status: stalled: {result.message}"


def test_a_walks_repr_is_one_short_line(biped, ctrl, x0):
    """Not every sample array (it was 36 kB for two steps): the status, steps and message."""
    walk = simulate(biped, ctrl, x0, 2)
    text = repr(walk)
    assert "\n" not in text and len(text) < 200
    assert "status='completed'" in text and "steps=2" in text
