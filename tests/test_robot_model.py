"""The one model path, on every shipped robot and a user's awkward one: projected stance dynamics
against Pinocchio's own constrained dynamics, Newton's law, the chart, the mirror and the display
configurations.

The awkward robot (tests/data/awkward_biped.urdf, see test_user_robot.py) has its feet off the
plane y = 0 (hips at y = +-0.1), so positions are compared in x and z only.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import biped_pin

SEED = 7
DATA = Path(__file__).parent / "data"


def _states(robot, n, seed=SEED):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        if robot.description.name == "rabbit":
            q = np.array([0.0, math.pi, 0.3, math.pi, 0.3]) + rng.uniform(-0.4, 0.4, 5)
        elif robot.description.name == "awkward":
            q = robot.standing_configuration(0.2) + rng.uniform(-0.4, 0.4, robot.nq)
        else:
            q = np.array([0.0, 0.0, math.pi]) + rng.uniform(-0.4, 0.4, 3)
        yield q, rng.uniform(-2, 2, robot.nq), rng.uniform(-30, 30, robot.nu)


@pytest.fixture(scope="module", params=["three_link", "rabbit", "awkward"])
def robot(request):
    if request.param == "awkward":
        return biped_pin.load_robot(DATA / "awkward_biped.urdf", DATA / "awkward_biped.toml")
    return biped_pin.shipped_robot(request.param)


def _motor_tau(robot, u):
    """Floating-model joint torques of the inputs u (through the chart's motor map)."""
    model = robot.model
    tau = np.zeros(model.nv)
    for torque, joint in zip(robot.motor_torques(u), robot.description.actuated, strict=True):
        tau[model.joints[model.getJointId(joint)].idx_v] = torque
    return tau


def test_projection_matches_pinocchio_contact_dynamics(robot):
    """ABA-free check: Pinocchio's KKT forward dynamics with the stance foot's contact."""
    model, data = robot.model, robot.data
    frame = model.getFrameId("biped_pin/stance_foot")
    for q, dq, u in _states(robot, 15):
        ddq = robot.forward_dynamics(q, dq, u)
        qf, vf, _ = robot.floating_state(q, dq)
        J = pin.computeFrameJacobian(model, data, qf, frame, pin.LOCAL_WORLD_ALIGNED)[[0, 2]]
        pin.forwardKinematics(model, data, qf, vf, np.zeros(model.nv))
        gamma = pin.getFrameClassicalAcceleration(
            model, data, frame, pin.LOCAL_WORLD_ALIGNED
        ).linear[[0, 2]]
        a = pin.forwardDynamics(model, data, qf, vf, _motor_tau(robot, u), J, gamma, 0.0)
        lam = data.lambda_c.copy()
        np.testing.assert_allclose(a, robot.floating_state(q, dq, ddq)[2], rtol=0, atol=1e-8)
        np.testing.assert_allclose(lam, robot.ground_reaction(q, dq, u), rtol=0, atol=1e-7)


def test_ground_reaction_is_newtons_law_on_the_centre_of_mass(robot):
    model, data = robot.model, robot.data
    for q, dq, u in _states(robot, 10, SEED + 1):
        ddq = robot.forward_dynamics(q, dq, u)
        pin.centerOfMass(model, data, *robot.floating_state(q, dq, ddq))
        expected = robot.total_mass * (data.acom[0][[0, 2]] + [0.0, robot.gravity])
        np.testing.assert_allclose(robot.ground_reaction(q, dq, u), expected, atol=1e-8)


def test_floating_state_keeps_the_stance_foot_still(robot):
    model, data = robot.model, robot.data
    frame = model.getFrameId("biped_pin/stance_foot")
    for q, dq, u in _states(robot, 5, SEED + 2):
        ddq = robot.forward_dynamics(q, dq, u)
        qf, vf, af = robot.floating_state(q, dq, ddq)
        pin.forwardKinematics(model, data, qf, vf, af)
        pin.updateFramePlacements(model, data)
        np.testing.assert_allclose(data.oMf[frame].translation[[0, 2]], 0.0, atol=1e-14)
        v = pin.getFrameVelocity(model, data, frame, pin.LOCAL_WORLD_ALIGNED).linear
        a = pin.getFrameClassicalAcceleration(model, data, frame, pin.LOCAL_WORLD_ALIGNED).linear
        np.testing.assert_allclose(v, 0.0, atol=1e-13)
        np.testing.assert_allclose(a, 0.0, atol=1e-10)


def test_christoffel_form_and_energy_identity(robot):
    """dD/dt - 2C is skew-symmetric (central difference of D along dq)."""
    h = 1e-6
    for q, dq, _ in _states(robot, 8, SEED + 3):
        dD = (robot.mass_matrix(q + h * dq) - robot.mass_matrix(q - h * dq)) / (2 * h)
        N = dD - 2.0 * robot.coriolis_matrix(q, dq)
        np.testing.assert_allclose(N, -N.T, rtol=0, atol=1e-7)
        D = robot.mass_matrix(q)
        np.testing.assert_array_equal(D, D.T)
        assert np.linalg.eigvalsh(D).min() > 0


def test_gravity_is_the_gradient_of_the_potential(robot):
    h = 1e-6
    for q, _, _ in _states(robot, 5, SEED + 4):
        grad = [
            (robot.potential_energy(q + h * e) - robot.potential_energy(q - h * e)) / (2 * h)
            for e in np.eye(robot.nq)
        ]
        np.testing.assert_allclose(robot.gravity_vector(q), grad, rtol=0, atol=1e-6)


def test_swing_foot_jacobian_by_finite_differences(robot):
    h = 1e-7
    for q, _, _ in _states(robot, 5, SEED + 5):
        fd = np.column_stack(
            [
                (robot.swing_foot_position(q + h * e) - robot.swing_foot_position(q - h * e))
                / (2 * h)
                for e in np.eye(robot.nq)
            ]
        )
        np.testing.assert_allclose(robot.swing_foot_jacobian(q), fd, rtol=0, atol=1e-7)


def test_mirror_is_an_involution_and_a_symmetry(robot):
    R = robot.relabel_matrix
    np.testing.assert_allclose(R @ R, np.eye(robot.nq), atol=1e-15)
    for q, dq, _ in _states(robot, 5, SEED + 6):
        x = np.r_[q, dq]
        np.testing.assert_allclose(robot.relabel(robot.relabel(x)), x, atol=1e-14)
        # Swapping the legs swaps the feet: the swing foot seen from the other stance foot.
        qs = robot.relabel(x)[: robot.nq]
        np.testing.assert_allclose(
            robot.swing_foot_position(qs), -robot.swing_foot_position(q), atol=1e-12
        )
        # The swapped labelling, rooted at the other foot, is the same physical pose.
        qf_a = robot.floating_configuration(q)
        qf_b = robot.floating_configuration(qs, foot_at=robot.swing_foot_position(q), mirrored=True)
        np.testing.assert_allclose(qf_a, qf_b, atol=1e-12)


def test_floating_configuration_places_the_stance_foot(robot):
    model, data = robot.model, robot.data
    for q, _, _ in _states(robot, 3, SEED + 7):
        qf = robot.floating_configuration(q, foot_at=(1.5, 0.2))
        pin.framesForwardKinematics(model, data, qf)
        stance = data.oMf[model.getFrameId("biped_pin/stance_foot")].translation
        swing = data.oMf[model.getFrameId("biped_pin/swing_foot")].translation
        np.testing.assert_allclose(stance[[0, 2]], [1.5, 0.2], atol=1e-14)
        np.testing.assert_allclose(
            swing[[0, 2]] - [1.5, 0.2], robot.swing_foot_position(q), atol=1e-14
        )


def test_generic_coordinates_round_trip(robot):
    for q, _, _ in _states(robot, 3, SEED + 8):
        np.testing.assert_allclose(robot.from_generic(robot.to_generic(q)), q, atol=1e-14)


def test_three_link_chart_is_the_report_coordinates():
    """q1 = pitch + right_hip, q2 = left_hip - right_hip, q3 = pi - right_hip."""
    biped = biped_pin.ThreeLinkBiped()
    q = np.array([0.2, -0.5, 2.9])
    g = biped.to_generic(q)
    assert g[0] + g[1] == pytest.approx(q[0])
    assert g[2] - g[1] == pytest.approx(q[1])
    assert math.pi - g[1] == pytest.approx(q[2])
    np.testing.assert_array_equal(biped.relabel_matrix, [[1, 1, 0], [0, -1, 0], [0, -1, 1]])
    np.testing.assert_array_equal(biped.input_matrix, [[0, 0], [1, 0], [0, 1]])
    # Motor torques of the report's inputs (u2 on q2, u3 on q3): by virtual work.
    np.testing.assert_allclose(biped.motor_torques([1.0, 0.0]), [-1.0, 1.0])
    np.testing.assert_allclose(biped.motor_torques([0.0, 1.0]), [-1.0, 0.0])
