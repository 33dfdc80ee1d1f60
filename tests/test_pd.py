"""The joint-space PD baseline: its torques from the joint errors alone, checked on states built
from the gait, and its walks as statuses; the controller interface with a user's own law."""

from __future__ import annotations

import numpy as np
import pytest

import biped_pin
from biped_pin import Controller, ControlOutput, JointPD, WalkStatus, simulate


@pytest.mark.parametrize("make", [biped_pin.ThreeLinkBiped, biped_pin.rabbit])
def test_torques_are_stiffness_times_the_joint_error(make):
    biped = make()
    gait = biped_pin.default_gait() if biped.nq == 3 else biped_pin.rabbit_gait()
    pd = JointPD(biped, gait, kp=300.0, kd=30.0)
    theta = gait.theta_plus + 0.3 * gait.delta_theta
    x = gait.state(theta, 0.0)  # on the gait, at rest: no error, no torque
    np.testing.assert_allclose(biped.motor_torques(pd(x)), 0.0, atol=1e-9)
    # Bend one actuated joint (the URDF's joint angle, through the model's chart) by 0.01 rad
    # along the direction that keeps the phase variable: the gait's target stays, so that
    # motor alone answers, with -kp * 0.01.
    S = biped._Q[biped._motor_rows]  # model coordinates -> actuated joint angles
    c = np.array(gait.outputs.c)
    for k, joint in enumerate(biped.description.actuated):
        target = np.zeros(biped.nu + 1)
        target[k] = 0.01
        d = np.linalg.solve(np.vstack([S, c]), target)
        xq = x.copy()
        xq[: biped.nq] += d
        tau = biped.motor_torques(pd(xq))
        expected = np.zeros(biped.nu)
        expected[k] = -300.0 * 0.01
        np.testing.assert_allclose(tau, expected, atol=1e-9, err_msg=joint)


def test_the_limit_clips_and_says_so():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    x = gait.state(gait.theta_plus + 0.3 * gait.delta_theta, 0.0)
    x[1] += 0.5  # rad
    out = JointPD(biped, gait, u_max=5.0).control(x)
    assert out.saturated and np.abs(out.u).max() == pytest.approx(5.0)
    assert np.abs(out.u_requested).max() > 5.0


@pytest.mark.parametrize("bad", [0.0, -1.0, np.inf, "x"])
def test_bad_gains_are_refused(bad):
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    with pytest.raises(biped_pin.ParameterError, match="kp"):
        JointPD(biped, gait, kp=bad)


class Limp(Controller):
    """A user's controller: no torque at all."""

    name = "limp"

    def control(self, x):
        m = self.biped.nu
        return ControlOutput(np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), False)

    def with_gait(self, gait):
        return Limp(self.biped, gait)


def test_a_users_controller_runs_in_the_simulator_and_its_fall_is_a_status():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    walk = simulate(biped, Limp(biped, gait), np.r_[orbit.q[0], orbit.dq[0]], 3)
    assert walk.status == WalkStatus.FELL
    assert np.all(walk.steps[0].u == 0.0)


def test_the_simulator_refuses_what_is_not_a_controller():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    with pytest.raises(biped_pin.ParameterError, match="controller must be a Controller"):
        simulate(biped, object(), np.r_[orbit.q[0], orbit.dq[0]], 1)
