"""RABBIT through the HZD and walking layers, checked against brute force and other engines.

References: ``rabbit_hzd_reference`` (the full dynamics held on the surface and integrated in
time, the sympy KKT impact and kinematics), Pinocchio's centre of mass for Newton's law, and the
hybrid simulator for the full-order Poincare map.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rabbit_hzd_reference import brute_force_map, independent_orbit_check

import biped_pin

import rabbit_reference as ref

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def rgait():
    return biped_pin.rabbit_gait()


@pytest.fixture(scope="module")
def rorbit(rabbit, rgait):
    orbit = biped_pin.ZeroDynamics(rabbit, rgait).periodic_orbit()
    assert orbit.exists and orbit.stable, orbit.message
    return orbit


@pytest.fixture(scope="module")
def check(rabbit, rgait, rorbit):
    return independent_orbit_check(rabbit, rgait, rorbit.dtheta_minus)


def test_gait_is_for_rabbit(rabbit, rgait):
    assert rgait.outputs.coordinates == rabbit.coordinate_names
    assert rgait.outputs.outputs == ("q1_right", "q2_right", "q1_left", "q2_left")
    assert rgait.alpha.shape == (4, rgait.order + 1)
    assert biped_pin.design_robot(rgait).description == rabbit.description


def test_restricted_map_matches_brute_force(rabbit, rgait, rorbit):
    zd = biped_pin.ZeroDynamics(rabbit, rgait)
    for factor in (0.95, 1.0, 1.3, 2.0):
        rate = factor * rorbit.dtheta_minus
        brute, _ = brute_force_map(rabbit, rgait, rate)
        assert np.isfinite(brute)
        assert zd.restricted_map(rate) == pytest.approx(brute, abs=1e-9)
    # Too slow a touchdown and the robot stalls: both say so.
    slow = 0.5 * rorbit.dtheta_minus
    assert np.isnan(brute_force_map(rabbit, rgait, slow)[0])
    assert np.isnan(zd.restricted_map(slow))


def test_orbit_fixed_point_slope_and_period(rorbit, check):
    assert rorbit.dtheta_minus == pytest.approx(check["dtheta_minus"], abs=1e-9)
    assert rorbit.slope == pytest.approx(check["slope"], abs=1e-7)  # a central difference
    assert rorbit.period == pytest.approx(check["period"], abs=1e-9)
    assert rorbit.step_length == pytest.approx(check["step_length"], abs=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_built_gaits_are_impact_invariant_for_any_rate(rabbit, rgait, seed):
    """Random interior coefficients around the shipped gait: the post-impact state of every
    touchdown rate lies on the surface again."""
    rng = np.random.default_rng(seed)
    interior = rgait.alpha[:, 2:-1] + rng.uniform(-0.05, 0.05, rgait.alpha[:, 2:-1].shape)
    gait = biped_pin.BezierGait.impact_invariant(
        rabbit, rgait.theta_minus, interior, rgait.alpha[:, -1]
    )
    assert biped_pin.impact_invariance_residual(rabbit, gait).max_abs < 1e-9
    for rate in (0.1, 0.5, 2.0):
        x_plus = rabbit.impact_map(gait.pre_impact_state(rate)).x_plus
        y, dy = gait.outputs_of(x_plus)
        assert np.abs(y).max() < 1e-9
        assert np.abs(dy).max() < 1e-9 * max(1.0, rate)


def test_shipped_gait_passes_an_independent_check_of_every_constraint(rabbit, rgait, check):
    p = biped_pin.GaitProblem()
    fn, ft = check["grf"][:, 1], check["grf"][:, 0]
    assert fn.min() >= p.min_normal_force
    assert np.max(np.abs(ft) / fn) <= p.mu
    F_T, F_N = check["impulse"]
    assert F_N > 0 and abs(F_T) <= p.mu * F_N
    assert check["liftoff"] >= 0.0
    vx, vz = check["touchdown_velocity"]
    assert -vz >= p.min_touchdown_speed
    assert abs(vx) <= p.max_touchdown_swing_speed + 1e-6
    assert abs(check["slope"]) <= p.max_slope + 1e-6
    assert np.min(check["dtheta"] ** 2) >= p.min_speed_squared - 1e-6
    motor = np.array([rabbit.motor_torques(u) for u in check["u"]])
    assert np.abs(motor).max() <= rabbit.effort_limits().min()
    # The swing toe clears the ground by the required margin (2 cm at mid-step for legs with
    # knees, ramping to 0 at the ends), everywhere (heights from the sympy kinematics).
    s = check["s"]
    required = 0.02 * np.clip(np.minimum(s, 1.0 - s) / 0.5, 0.0, 1.0)
    assert np.all(check["height"] >= required - 1e-6)
    # Knees within their design range, 0 to 2.5 rad (imposed at 101 phases; between them the
    # stance knee may dip by a few microradians).
    knees = check["q"][:, [2, 4]]
    assert knees.min() >= -1e-5 and knees.max() <= 2.5


def test_full_order_poincare_eigenvalue_equals_the_restricted_slope(rabbit, rgait, rorbit):
    controller = biped_pin.FeedbackLinearization(rabbit, rgait)
    result = biped_pin.poincare_analysis(rabbit, controller)
    assert result.converged and result.stable
    assert max(abs(result.eigenvalues)) == pytest.approx(rorbit.slope, abs=1e-7)


def test_rabbit_walks_ten_steps_on_its_orbit(rabbit, rgait, rorbit):
    controller = biped_pin.FeedbackLinearization(rabbit, rgait)
    walk = biped_pin.simulate(
        rabbit, controller, rgait.state(rgait.theta_plus, rorbit.dtheta_plus), 10
    )
    assert walk.completed, walk.message
    periods = [s.period for s in walk.steps]
    np.testing.assert_allclose(periods, rorbit.period, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        [s.dtheta_minus for s in walk.steps], rorbit.dtheta_minus, rtol=0, atol=1e-9
    )
    for s in walk.steps:  # touchdown on the ground, impacts from the KKT system
        assert abs(s.swing_height_at_touchdown) < 1e-9
        kkt = ref.impact(s.x_minus[:5], s.x_minus[5:])
        np.testing.assert_allclose(s.impulse, kkt["impulse"], atol=1e-8)


def test_rabbit_converges_from_a_perturbed_start(rabbit, rgait, rorbit):
    controller = biped_pin.FeedbackLinearization(rabbit, rgait)
    x0 = rgait.state(rgait.theta_plus, rorbit.dtheta_plus)
    x0[5:] *= 1.1  # 10 % faster
    x0[1] += 0.02  # and a 0.02 rad error on the stance hip
    walk = biped_pin.simulate(rabbit, controller, x0, 20)
    assert walk.completed, walk.message
    errors = np.abs(np.array([s.dtheta_minus for s in walk.steps]) - rorbit.dtheta_minus)
    assert errors[-1] < 0.05 * errors[0]


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "biped_pin", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


@pytest.mark.slow
def test_frost_style_robot_is_optimized_and_walks_from_the_cli(tmp_path):
    """A user's FROST-style URDF (torso root, continuous joints, no foot frames) with its TOML:
    optimize, then walk 10 steps, from the command line."""
    urdf = DATA / "five_link_walker_frost_style.urdf"
    _, toml = biped_pin.shipped_robot_files("rabbit")
    robot = ["--urdf", str(urdf), "--description", str(toml)]
    opt = _cli("optimize", *robot, "--out", str(tmp_path / "g.json"), "--json", cwd=tmp_path)
    assert opt.returncode == 0, opt.stderr
    assert json.loads(opt.stdout)["success"] is True
    walk = _cli(
        "walk", *robot, "--gait", str(tmp_path / "g.json"), "--steps", "10", "--no-html",
        "--no-figures", "--json", "--out", str(tmp_path / "out"), cwd=tmp_path,
    )  # fmt: skip
    assert walk.returncode == 0, walk.stderr
    steps = json.loads(walk.stdout)["steps"]
    assert len(steps) == 10
    assert np.std([s["period"] for s in steps]) < 1e-6
    # The gait file records that robot: the shipped RABBIT (another URDF) is refused.
    other = _cli("walk", "--robot", "rabbit", "--gait", str(tmp_path / "g.json"), cwd=tmp_path)
    assert other.returncode == 2 and "another URDF" in other.stderr


@pytest.mark.parametrize("u_max", [None, 20.0])
def test_generic_closed_loop_equals_the_explicit_law_on_rabbit(rabbit, rgait, rorbit, u_max):
    """RABBIT's z = [theta, y] path (H^-1 not the identity) against control() followed by the
    forward dynamics, with and without saturation."""
    controller = biped_pin.FeedbackLinearization(rabbit, rgait, u_max=u_max)
    rng = np.random.default_rng(5)
    saturated = 0
    for theta in np.linspace(rgait.theta_plus, rgait.theta_minus, 40):
        x = rgait.state(theta, rorbit.dtheta_minus * rng.uniform(0.8, 1.2))
        x = x + rng.normal(0.0, 0.02, x.size)  # off the surface
        out = controller.control(x)
        dx, u, sat = controller.closed_loop(x)
        scale = max(1.0, float(np.abs(out.u_requested).max()))
        np.testing.assert_allclose(u, out.u, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(
            dx[5:], rabbit.forward_dynamics(x[:5], x[5:], out.u), rtol=0, atol=1e-8 * scale
        )
        assert sat == out.saturated
        saturated += sat
    assert (saturated > 0) == (u_max is not None)
