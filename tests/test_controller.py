"""The feedback-linearizing controller, checked against the model and the zero dynamics.

References: Pinocchio's forward dynamics (ABA) through ``biped.forward_dynamics`` for the
closed-loop acceleration, the chain rule on the gait's Bernstein-form ``h, h', h''`` for the
output accelerations (computed here, not by the controller), the zero dynamics' surface torque
and the brute-force surface solve of ``hzd_reference`` for the torque on the constraint surface.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import biped_pin
from biped_pin.hzd.gait import BezierGait
from biped_pin.hzd.gait_io import default_gait
from biped_pin.hzd.zero_dynamics import ZeroDynamics
from biped_pin.walking.controller import (
    DEFAULT_EPSILON,
    DEFAULT_KD,
    DEFAULT_KP,
    REPORT_GAINS,
    ControlOutput,
    FeedbackLinearization,
)

from hzd_reference import surface_solve

GAINS = {
    "default": (DEFAULT_KP, DEFAULT_KD, DEFAULT_EPSILON),
    "report": REPORT_GAINS,
}
SEEDS = {
    ("default", "default"): 1,
    ("default", "report"): 2,
    ("report", "default"): 3,
    ("report", "report"): 4,
}


@pytest.fixture(scope="module")
def gaits():
    # The shipped impact-invariant gait and the report's (non-invariant) gait.
    return {"default": default_gait(), "report": BezierGait.from_seed_vector()}


def near_surface_states(gait, n, seed):
    """States with q perturbed by up to 0.1 rad and dq by up to 0.5 rad/s off the surface."""
    rng = np.random.default_rng(seed)
    states = []
    for _ in range(n):
        s = rng.uniform(-0.05, 1.05)
        x = gait.state(gait.theta_plus + s * gait.delta_theta, rng.uniform(-1.5, -0.6))
        x[:3] += rng.uniform(-0.1, 0.1, 3)
        x[3:] += rng.uniform(-0.5, 0.5, 3)
        states.append(x)
    return states


def output_acceleration(gait, x, ddq):
    """ddy from the chain rule: ddq_b - h'(s)/delta ddq1 - h''(s)/delta^2 dq1^2."""
    s = (x[0] - gait.theta_plus) / gait.delta_theta
    d = gait.delta_theta
    return ddq[1:] - gait.dh(s) / d * ddq[0] - gait.ddh(s) / d**2 * x[3] ** 2


def outputs(gait, x):
    """y and dy from the CONVENTIONS.md definition, with the gait's Bernstein evaluation."""
    s = (x[0] - gait.theta_plus) / gait.delta_theta
    y = x[1:3] - gait.h(s)
    dy = x[4:6] - gait.dh(s) * x[3] / gait.delta_theta
    return y, dy


# ------------------------------------------------------------- the law and its fast path
@pytest.mark.parametrize("gait_name", ["default", "report"])
@pytest.mark.parametrize("gains", ["default", "report"])
def test_closed_loop_fast_path_equals_the_explicit_law_and_forward_dynamics(
    biped, gaits, gait_name, gains
):
    gait = gaits[gait_name]
    ctrl = FeedbackLinearization(biped, gait, *GAINS[gains])
    for x in near_surface_states(gait, 150, seed=SEEDS[gait_name, gains]):
        out = ctrl.control(x)
        dx, (u1, u2), saturated = ctrl.closed_loop(x)
        assert not saturated and not out.saturated
        scale = max(1.0, float(np.abs(out.u).max()))
        np.testing.assert_allclose([u1, u2], out.u, rtol=0, atol=1e-9 * scale)
        np.testing.assert_array_equal(dx[:3], x[3:])
        ddq_ref = biped.forward_dynamics(x[:3], x[3:], [u1, u2])
        np.testing.assert_allclose(dx[3:], ddq_ref, rtol=0, atol=1e-9 * scale)


def test_control_output_reports_the_outputs_of_the_state(biped, gait):
    ctrl = FeedbackLinearization(biped, gait)
    for x in near_surface_states(gait, 40, seed=7):
        out = ctrl.control(x)
        assert isinstance(out, ControlOutput)
        y, dy = outputs(gait, x)
        np.testing.assert_allclose(out.y, y, rtol=0, atol=1e-12)
        np.testing.assert_allclose(out.dy, dy, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(out.u, out.u_requested)
        np.testing.assert_array_equal(ctrl(x), out.u)


@pytest.mark.parametrize("gains", ["default", "report"])
def test_closed_loop_output_dynamics_are_the_linear_pd_loop(biped, gait, gains):
    kp, kd, eps = GAINS[gains]
    ctrl = FeedbackLinearization(biped, gait, kp, kd, eps)
    for x in near_surface_states(gait, 150, seed=11):
        out = ctrl.control(x)
        ddq = biped.forward_dynamics(x[:3], x[3:], out.u)
        ddy = output_acceleration(gait, x, ddq)
        y, dy = outputs(gait, x)
        target = -kp / eps**2 * y - kd / eps * dy
        scale = max(1.0, float(np.abs(ddq).max()))
        np.testing.assert_allclose(ddy, target, rtol=0, atol=1e-8 * scale)


def test_report_gains_are_the_reports_values():
    assert REPORT_GAINS == (700.0, 25.0, 0.5)
    kp, kd, eps = REPORT_GAINS
    # ddy + 50 dy + 2800 y = 0 as the module says.
    assert kd / eps == pytest.approx(50.0) and kp / eps**2 == pytest.approx(2800.0)


def test_gains_change_the_torque_off_the_surface(biped, gait):
    # A sanity check that the gains enter the law: off the surface different gains must give a
    # different torque (and on it, the same one).
    x = near_surface_states(gait, 1, seed=3)[0]
    u_default = FeedbackLinearization(biped, gait).control(x).u
    u_report = FeedbackLinearization(biped, gait, *REPORT_GAINS).control(x).u
    assert np.abs(u_default - u_report).max() > 1.0


# ------------------------------------------------------------------ on the surface
@pytest.mark.parametrize("gains", ["default", "report"])
def test_on_the_surface_the_torque_is_the_zero_dynamics_torque(biped, gait, orbit, gains):
    ctrl = FeedbackLinearization(biped, gait, *GAINS[gains])
    zd = ZeroDynamics(biped, gait)
    for s in np.linspace(0.0, 1.0, 11):
        q1 = gait.theta_plus + s * gait.delta_theta
        for dq1 in (orbit.dtheta_plus, orbit.dtheta_minus, -0.7):
            x = gait.state(q1, dq1)
            out = ctrl.control(x)
            np.testing.assert_allclose(out.y, 0.0, atol=1e-13)
            np.testing.assert_allclose(out.dy, 0.0, atol=1e-13)
            np.testing.assert_allclose(out.u, zd.torque(q1, dq1), rtol=0, atol=1e-9)
            # ... and the brute-force surface solve (full D, C, G with ddy = 0).
            ddq1_ref, u_ref, *_ = surface_solve(biped, gait, q1, dq1)
            np.testing.assert_allclose(out.u, u_ref, rtol=0, atol=1e-9)
            dx = ctrl.closed_loop(x)[0]
            assert dx[3] == pytest.approx(ddq1_ref, abs=1e-9)
            assert dx[3] == pytest.approx(zd.acceleration(q1, dq1), abs=1e-9)


# ------------------------------------------------------------------------ saturation
def off_surface_state(gait, orbit):
    x = gait.state(gait.theta_plus + 0.3 * gait.delta_theta, orbit.dtheta_plus)
    return x + np.array([0.0, 0.08, -0.06, 0.0, 0.4, -0.3])


def test_saturation_clips_the_torque_and_reports_the_request(biped, gait, orbit):
    x = off_surface_state(gait, orbit)
    free = FeedbackLinearization(biped, gait).control(x)
    assert not free.saturated
    u_max = 0.5 * float(np.abs(free.u).min())  # both components exceed it
    assert u_max > 0.1
    ctrl = FeedbackLinearization(biped, gait, u_max=u_max)
    out = ctrl.control(x)
    assert out.saturated is True
    np.testing.assert_allclose(out.u_requested, free.u, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(out.u, np.sign(free.u) * u_max)
    assert np.abs(out.u_requested).min() > u_max

    dx, (u1, u2), saturated = ctrl.closed_loop(x)
    assert saturated is True
    np.testing.assert_array_equal([u1, u2], out.u)
    np.testing.assert_allclose(dx[3:], biped.forward_dynamics(x[:3], x[3:], out.u), atol=1e-9)
    # The clipped law no longer linearizes: ddy differs from the PD target.
    ddy = output_acceleration(gait, x, dx[3:])
    target = -ctrl.kp / ctrl.epsilon**2 * out.y - ctrl.kd / ctrl.epsilon * out.dy
    assert np.abs(ddy - target).max() > 1.0


def test_saturation_of_one_component_leaves_the_other(biped, gait, orbit):
    x = off_surface_state(gait, orbit)
    free = FeedbackLinearization(biped, gait).control(x).u
    lo, hi = sorted(np.abs(free))
    assert hi - lo > 1.0
    u_max = 0.5 * (lo + hi)
    ctrl = FeedbackLinearization(biped, gait, u_max=u_max)
    out = ctrl.control(x)
    big = int(np.argmax(np.abs(free)))
    assert out.saturated
    assert out.u[big] == pytest.approx(math.copysign(u_max, free[big]), abs=0)
    assert out.u[1 - big] == pytest.approx(free[1 - big], abs=1e-12)
    dx, (u1, u2), saturated = ctrl.closed_loop(x)
    assert saturated
    np.testing.assert_allclose([u1, u2], out.u, atol=1e-12)
    np.testing.assert_allclose(dx[3:], biped.forward_dynamics(x[:3], x[3:], out.u), atol=1e-9)


def test_a_limit_above_the_request_does_not_saturate(biped, gait, orbit):
    x = off_surface_state(gait, orbit)
    free = FeedbackLinearization(biped, gait).control(x)
    ctrl = FeedbackLinearization(biped, gait, u_max=2.0 * float(np.abs(free.u).max()))
    out = ctrl.control(x)
    assert out.saturated is False
    np.testing.assert_array_equal(out.u, out.u_requested)
    np.testing.assert_allclose(out.u, free.u, atol=1e-12)
    dx, (u1, u2), saturated = ctrl.closed_loop(x)
    assert saturated is False
    np.testing.assert_allclose([u1, u2], free.u, atol=1e-9)
    np.testing.assert_allclose(dx[3:], biped.forward_dynamics(x[:3], x[3:], free.u), atol=1e-9)


def test_with_gait_keeps_the_gains(biped, gait):
    ctrl = FeedbackLinearization(biped, gait, 30.0, 11.0, 0.3, u_max=40.0)
    other = BezierGait.from_seed_vector()
    moved = ctrl.with_gait(other)
    assert moved.gait is other and moved.biped is biped
    assert (moved.kp, moved.kd, moved.epsilon, moved.u_max) == (30.0, 11.0, 0.3, 40.0)
    x = near_surface_states(other, 1, seed=5)[0]
    fresh = FeedbackLinearization(biped, other, 30.0, 11.0, 0.3, u_max=40.0)
    np.testing.assert_array_equal(moved.control(x).u, fresh.control(x).u)


# ------------------------------------------------------------------------- bad input
BAD_GAINS = {
    "zero": 0,
    "zero-float": 0.0,
    "negative": -1.0,
    "nan": math.nan,
    "inf": math.inf,
    "-inf": -math.inf,
    "string": "fast",
    "none": None,
    "list": [1.0, 2.0],
}
BAD_GAIN_CASES = [
    pytest.param(name, value, id=f"{name}-{label}")
    for name in ("kp", "kd", "epsilon", "u_max")
    for label, value in BAD_GAINS.items()
    if not (name == "u_max" and value is None)  # u_max=None means no limit
]


@pytest.mark.parametrize(("name", "bad"), BAD_GAIN_CASES)
def test_bad_gains_raise_parameter_error(biped, gait, name, bad):
    with pytest.raises(biped_pin.ParameterError, match=name):
        FeedbackLinearization(biped, gait, **{name: bad})


@pytest.mark.parametrize("bad", ["25", True], ids=["numeric-string", "bool"])
def test_numeric_string_or_bool_gain_is_rejected(biped, gait, bad):
    with pytest.raises(biped_pin.ParameterError):
        FeedbackLinearization(biped, gait, kp=bad)


def test_parameter_error_is_a_value_error(biped, gait):
    with pytest.raises(ValueError, match="kp"):
        FeedbackLinearization(biped, gait, kp=-3.0)


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros(5),
        np.zeros(7),
        np.zeros((2, 3)),
        [0.2, -0.4, 2.9, -0.8, 0.1, math.nan],
        [0.2, -0.4, math.inf, -0.8, 0.1, 0.0],
        ["a", "b", "c", "d", "e", "f"],
        None,
    ],
    ids=["short", "long", "matrix", "nan", "inf", "strings", "none"],
)
def test_bad_state_raises_state_error(biped, gait, bad):
    ctrl = FeedbackLinearization(biped, gait)
    with pytest.raises(biped_pin.StateError):
        ctrl.control(bad)
    with pytest.raises(biped_pin.StateError):
        ctrl(bad)


def test_control_does_not_modify_its_input(biped, gait):
    ctrl = FeedbackLinearization(biped, gait)
    x = near_surface_states(gait, 1, seed=9)[0]
    keep = x.copy()
    ctrl.control(x)
    ctrl.closed_loop(x)
    np.testing.assert_array_equal(x, keep)


def test_three_link_scalar_fast_path_equals_the_generic_closed_loop(biped, gaits):
    """The 3-link chart's float path and the generic z-coordinate path give the same numbers."""
    for name, gait in gaits.items():
        for u_max in (None, 5.0):
            ctrl = FeedbackLinearization(biped, gait, u_max=u_max)
            assert ctrl._scalar
            for x in near_surface_states(gait, 60, seed=11):
                fast = ctrl._closed_loop_3(x)
                generic = ctrl._closed_loop_generic(x)
                scale = max(1.0, float(np.abs(generic[1]).max()))
                np.testing.assert_allclose(fast[0], generic[0], rtol=0, atol=1e-9 * scale)
                np.testing.assert_allclose(fast[1], generic[1], rtol=0, atol=1e-9 * scale)
                assert fast[2] == generic[2], name


def test_rabbit_takes_the_generic_path(rabbit):
    ctrl = FeedbackLinearization(rabbit, biped_pin.rabbit_gait())
    assert not ctrl._scalar
