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


@pytest.mark.slow
def test_the_studies_rebuild_the_controller_in_their_workers():
    """A kick study with the PD controller in two worker processes: each trial equals the same
    walk run here (the workers rebuild the controller from its recipe)."""
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    x0 = np.r_[orbit.q[0], orbit.dq[0]]
    pd = JointPD(biped, gait, kp=350.0, kd=35.0)
    kicks = np.zeros((2, 2 * biped.nq))
    kicks[1, biped.nq] = 0.05  # rad/s
    study = biped_pin.kick_study(biped, pd, kicks, 3, x0, workers=2)
    for trial, kick in zip(study.trials, kicks, strict=True):
        walk = simulate(biped, pd, x0 + kick, 3)
        np.testing.assert_array_equal(
            trial.dtheta_minus, [s.dtheta_minus for s in walk.finished_steps]
        )


def test_a_controller_without_a_recipe_is_refused_by_the_studies():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    with pytest.raises(biped_pin.ParameterError, match="recipe"):
        biped_pin.kick_study(biped, Limp(biped, gait), np.zeros((1, 6)), 2)
