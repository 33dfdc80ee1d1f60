"""The exact zero dynamics and the closed-form restricted Poincare map, checked independently.

The reference here is the full model with the outputs held at zero: on the surface
``q = [q1, h(s)]`` the three equations ``D ddq + C dq + G = B u`` with
``ddq_b = h'/delta ddq1 + h''/delta^2 dq1^2`` are solved for the three unknowns ``(ddq1, u)``
directly (no a/b coefficients), and the step is integrated in time with solve_ivp; the fixed
point comes from a root search and the slope from a central difference of that brute-force map.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq

import biped_pin
from biped_pin import BezierGait, ZeroDynamics

from hzd_reference import brute_force_map, surface_solve


def gaits(biped):
    built = BezierGait.impact_invariant(
        biped, -0.25, [[0.0, 0.3], [3.0, 3.1]], [0.5, 3.2]
    )  # order 4, hand-made
    order6 = BezierGait.impact_invariant(
        biped,
        -0.22,
        [[-0.2, 0.0, 0.2, 0.35], [3.0, 3.05, 3.1, 3.15]],
        [0.44, 3.25],
    )
    return {"default": biped_pin.default_gait(), "built": built, "order6": order6}


@pytest.fixture(scope="module")
def gait_set(biped):
    return gaits(biped)


@pytest.mark.parametrize("name", ["default", "built", "order6"])
def test_closed_form_fixed_point_slope_and_period_match_brute_force(biped, gait_set, name):
    gait = gait_set[name]
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    assert orbit.exists, orbit.message

    def residual(v):
        return brute_force_map(biped, gait, v)[0] - v

    guess = orbit.dtheta_minus
    root = brentq(residual, guess * 0.9, guess * 1.1, xtol=1e-13, rtol=1e-13)
    assert orbit.dtheta_minus == pytest.approx(root, abs=1e-6)
    h = 1e-4  # rad/s; the map is smooth, the central difference error is O(h^2) ~ 1e-8
    slope = (
        brute_force_map(biped, gait, root + h)[0] - brute_force_map(biped, gait, root - h)[0]
    ) / (2 * h)
    assert orbit.slope == pytest.approx(slope, abs=1e-6)
    _, period = brute_force_map(biped, gait, root)
    assert orbit.period == pytest.approx(period, abs=1e-6)
    assert orbit.t[-1] == pytest.approx(period, abs=1e-6)


def test_restricted_map_matches_brute_force_off_the_orbit(biped, gait_set):
    zd = ZeroDynamics(biped, gait_set["default"])
    for v in (-0.9, -1.2, -1.6):
        assert zd.restricted_map(v) == pytest.approx(
            brute_force_map(biped, zd.gait, v)[0], abs=1e-8
        )


def test_zero_dynamics_equal_full_dynamics_with_outputs_held_at_zero(biped, gait_set):
    rng = np.random.default_rng(5)
    for gait in gait_set.values():
        zd = ZeroDynamics(biped, gait)
        for _ in range(25):
            q1 = rng.uniform(
                min(gait.theta_plus, gait.theta_minus), max(gait.theta_plus, gait.theta_minus)
            )
            dq1 = rng.uniform(-2.5, -0.3)
            ddq1, u, q, dq, ddq = surface_solve(biped, gait, q1, dq1)
            assert zd.acceleration(q1, dq1) == pytest.approx(ddq1, abs=1e-10)
            np.testing.assert_allclose(zd.torque(q1, dq1), u, atol=1e-9)
            # With that torque, the full forward dynamics keep the outputs' acceleration zero.
            np.testing.assert_allclose(biped.forward_dynamics(q, dq, u), ddq, atol=1e-9)


def test_ground_reaction_is_newtons_law_on_the_centre_of_mass(biped, gait_set):
    gait = gait_set["default"]
    zd = ZeroDynamics(biped, gait)
    total = biped.total_mass
    for q1 in np.linspace(gait.theta_plus, gait.theta_minus, 9):
        dq1 = -1.1
        _, _, q, dq, ddq = surface_solve(biped, gait, q1, dq1)
        pin.centerOfMass(biped.model, biped.data, *biped.floating_state(q, dq, ddq))
        acom = biped.data.acom[0][[0, 2]]  # subtree 0: the whole robot
        expected = total * (acom + np.array([0.0, biped.gravity]))
        np.testing.assert_allclose(zd.ground_reaction(q1, dq1), expected, atol=1e-9)


def test_orbit_samples_are_consistent(biped, gait_set):
    gait = gait_set["default"]
    orbit = ZeroDynamics(biped, gait).periodic_orbit(n_samples=51)
    assert orbit.s[0] == 0.0 and orbit.s[-1] == 1.0 and len(orbit.s) == 51
    # Closed-form step length of straight legs: 2 r sin(-q1-), r = 1 m.
    assert orbit.step_length == pytest.approx(2 * math.sin(-gait.theta_minus), abs=1e-12)
    assert orbit.speed == pytest.approx(orbit.step_length / orbit.period, rel=1e-12)
    assert orbit.dtheta_plus == pytest.approx(orbit.impact_gain * orbit.dtheta_minus, rel=1e-12)
    assert orbit.dq[-1, 0] == pytest.approx(orbit.dtheta_minus, abs=1e-9)
    assert orbit.dq[0, 0] == pytest.approx(orbit.dtheta_plus, abs=1e-9)
    assert np.all(np.diff(orbit.t) > 0)
    # Each sample is on the surface and its torque is the full dynamics' torque.
    for i in range(0, 51, 10):
        x = np.r_[orbit.q[i], orbit.dq[i]]
        y, dy = gait.outputs_of(x)
        np.testing.assert_allclose(y, 0.0, atol=1e-12)
        np.testing.assert_allclose(dy, 0.0, atol=1e-12)
        _, u, _, _, _ = surface_solve(biped, gait, orbit.q[i, 0], orbit.dq[i, 0])
        np.testing.assert_allclose(orbit.u[i], u, atol=1e-8)
    # Cost: trapezoid on a dense brute-force sampling, independent of the Chebyshev quadrature.
    dense = ZeroDynamics(biped, gait).periodic_orbit(n_samples=4001)
    u2 = (dense.u**2).sum(axis=1)
    cost = np.trapezoid(u2, dense.t) / dense.step_length
    assert orbit.cost == pytest.approx(cost, rel=1e-5)


def test_a_backward_leaning_gait_has_no_orbit(biped, gait_set):
    g = gait_set["default"]
    lean_back = 0.3  # rad
    gait = BezierGait.impact_invariant(
        biped,
        g.theta_minus,
        g.alpha[:, 2:4] + np.array([[0.0, 0.0], [lean_back, lean_back]]),
        [g.alpha[0, 4], g.alpha[1, 4] + lean_back],
    )
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    assert not orbit.exists
    assert "no orbit" in orbit.message
    assert math.isnan(orbit.dtheta_minus) and not orbit.stable
    # Brute force agrees: from any touchdown rate the robot does not come back faster.
    for v in (-0.8, -1.5, -2.5):
        nxt = brute_force_map(biped, gait, v)[0]
        assert math.isnan(nxt) or abs(nxt) < abs(v)


def test_too_slow_a_step_stalls(biped, gait_set):
    zd = ZeroDynamics(biped, gait_set["default"])
    v = -0.2  # rad/s at touchdown: not enough energy to vault over the stance leg
    assert math.isnan(zd.restricted_map(v))
    assert math.isnan(brute_force_map(biped, zd.gait, v)[0])
    with pytest.raises(biped_pin.ParameterError):
        zd.restricted_map(0.5)


def test_report_gait_under_the_correct_zero_dynamics(biped):
    """The report's f: its claimed fixed point dq1- = -1.8221 is not one of the correct map."""
    gait = BezierGait.from_seed_vector()
    zd = ZeroDynamics(biped, gait)
    orbit = zd.periodic_orbit()
    claimed = biped_pin.REPORT_SEED_VECTOR[1]
    assert abs(zd.restricted_map(claimed) - claimed) > 1e-2
    if orbit.exists:
        assert zd.restricted_map(orbit.dtheta_minus) == pytest.approx(orbit.dtheta_minus, abs=1e-9)


def test_interpolated_samples_equal_direct_evaluation(biped, gait_set):
    zd = ZeroDynamics(biped, gait_set["order6"])
    s = np.linspace(0.0, 1.0, 37)
    direct, interp = zd.surface_terms(s), zd.interpolated_terms(s)
    for name in ("q", "dq_dtheta", "a", "b", "u0", "u1", "f0", "f1", "swing_foot"):
        ref = getattr(direct, name)
        scale = max(1.0, float(np.abs(ref).max()))
        np.testing.assert_allclose(getattr(interp, name), ref, rtol=0, atol=1e-10 * scale)


@pytest.mark.parametrize("robot", ["three_link", "rabbit"])
def test_compiled_node_terms_equal_the_pinocchio_loop(robot, monkeypatch):
    """The zero dynamics' node terms from the compiled planar tree are Pinocchio's."""
    import biped_pin.hzd.zero_dynamics as zd_module

    if robot == "three_link":
        biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    else:
        biped, gait = biped_pin.rabbit(), biped_pin.rabbit_gait()
    fast = biped_pin.ZeroDynamics(biped, gait)
    assert fast._tree is not None
    monkeypatch.setattr(zd_module, "_tree_arrays", lambda b: None)
    slow = biped_pin.ZeroDynamics(biped, gait)
    assert slow._tree is None
    s = np.linspace(0.0, 1.0, 13)
    a, b = fast.surface_terms(s), slow.surface_terms(s)
    for name in ("a", "b", "u0", "u1", "f0", "f1", "denominator", "swing_foot"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-12, atol=1e-10)
    of, os_ = fast.periodic_orbit(), slow.periodic_orbit()
    assert of.dtheta_minus == pytest.approx(os_.dtheta_minus, rel=1e-13)
    assert of.slope == pytest.approx(os_.slope, rel=1e-12)
    assert of.period == pytest.approx(os_.period, rel=1e-13)
