"""RABBIT's running gait: its collocation (defects, dense re-integration, constraints on a dense
grid of an independent simulation), the shipped gait's figures and its stability."""

from __future__ import annotations

import numpy as np
import pytest

import biped_pin as bp
from biped_pin.hzd.hybrid_gait import shipped_collocation
from biped_pin.walking.running import simulate_running

#: The shipped running gait's figures, as recorded when it was made (must not move).
SHIPPED = {"cost": 1417.5407272942844, "period": 0.5997095636646438, "flight": 0.06307815565180419}


@pytest.fixture(scope="module")
def running():
    robot = bp.rabbit()
    problem, settings = shipped_collocation("rabbit", "running")
    return robot, problem, bp.collocate_gait(robot, problem, "running", settings)


@pytest.mark.slow
def test_running_collocation_is_verified_from_the_built_in_start(running):
    _, _, result = running
    assert result.success, result.message
    assert result.max_defect < 1e-9
    assert result.reintegration_error < 1e-6
    gait = result.gait
    assert gait.flight_time >= 0.05
    assert [d.kind for d in gait.domains] == ["stance", "flight"]
    stance = gait.domains[0]
    assert abs(stance.grf[1, -1]) < 1e-6 * 320  # the normal force is zero at lift-off
    assert stance.grf[1, :-1].min() > 0.0


@pytest.mark.slow
def test_the_fresh_solution_is_the_shipped_gait(running):
    _, _, result = running
    shipped = bp.shipped_hybrid_gait("rabbit", "running")
    for a, b in zip(shipped.domains, result.gait.domains, strict=True):
        assert np.max(np.abs(a.alpha - b.alpha)) < 1e-6
    assert shipped.cost == pytest.approx(SHIPPED["cost"], rel=1e-12)
    assert shipped.period == pytest.approx(SHIPPED["period"], rel=1e-12)
    assert result.gait.cost == pytest.approx(SHIPPED["cost"], rel=1e-7)
    assert result.gait.period == pytest.approx(SHIPPED["period"], rel=1e-7)
    assert shipped.flight_time == pytest.approx(SHIPPED["flight"], rel=1e-12)
    assert result.gait.flight_time == pytest.approx(SHIPPED["flight"], rel=1e-6)


@pytest.mark.slow
def test_constraints_hold_on_a_dense_grid_of_the_pinocchio_run(running):
    """The gait's limits checked on the Pinocchio simulator's own dense samples (not the
    collocation's model): friction cone and unilateral contact in stance, both feet above the
    ground in flight, motor torques within the URDF's limits."""
    robot, problem, result = running
    run = simulate_running(robot, result.gait, steps=3, sample_step=5e-4)
    assert run.completed, run.message
    s = run.samples
    stance, flight = s.domain == 0, s.domain == 1
    weight = robot.total_mass * robot.gravity
    fn, ft = s.grf[stance, 1], s.grf[stance, 0]
    assert fn.min() >= -1e-6 * weight
    assert np.all(np.abs(ft) <= problem.mu * fn + 1e-6 * weight)
    assert np.all(s.grf[flight] == 0.0)
    assert s.stance_foot[flight, 1].min() >= -1e-9 and s.swing_foot[flight, 1].min() >= -1e-9
    assert s.swing_foot[stance, 1].min() >= -1e-9
    torques = np.array([robot.motor_torques(u) for u in s.u])
    assert np.all(np.abs(torques) <= robot.effort_limits() + 1e-9)
    # every flight lasts the designed time
    assert np.allclose([st.flight_time for st in run.steps], result.gait.flight_time, atol=1e-6)


@pytest.mark.slow
def test_twenty_steps_of_the_shipped_gait_repeat_its_period():
    robot = bp.rabbit()
    gait = bp.shipped_hybrid_gait("rabbit", "running")
    run = simulate_running(robot, gait, steps=20, record=False)
    assert run.completed, run.message
    periods = np.array([st.period for st in run.steps])
    assert np.max(np.abs(periods - gait.period)) < 1e-6
    liftoff = np.array([st.liftoff_force for st in run.steps])
    assert np.max(np.abs(liftoff)) < 1e-6


@pytest.mark.slow
def test_the_shipped_running_gait_is_stable():
    robot = bp.rabbit()
    gait = bp.shipped_hybrid_gait("rabbit", "running")
    result = bp.running_poincare(robot, gait)
    assert result.stable
    assert np.all(np.abs(result.eigenvalues) < 1.0)
    recorded = gait.metadata["verification"]["poincare"]["spectral_radius"]
    assert result.spectral_radius == pytest.approx(recorded, rel=1e-4)
    assert result.period == pytest.approx(gait.period, rel=1e-7)  # the collocation: 1e-8


@pytest.mark.slow
def test_the_flight_is_ballistic_with_its_apex_in_the_air():
    """A push-off: at lift-off the centre of mass rises (the problem asks 0.1 m/s), so its
    apex, v_z / g later on the parabola, falls inside the flight; on the Pinocchio run."""
    robot = bp.rabbit()
    gait = bp.shipped_hybrid_gait("rabbit", "running")
    run = simulate_running(robot, gait, steps=2, sample_step=2e-4)
    s = run.samples
    for first, stop, _, domain in s.segments():
        if domain != 1:
            continue
        vz = s.com_velocity[first, 1]
        assert vz >= 0.1 - 1e-6
        apex = first + int(np.argmax(s.com[first:stop, 1]))
        assert s.t[first] < s.t[apex] < s.t[stop - 1]
        assert s.t[apex] - s.t[first] == pytest.approx(vz / robot.gravity, abs=5e-4)
