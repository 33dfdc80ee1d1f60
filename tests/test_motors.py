"""Motor models: the description's [motors] table and URDF transmissions, the reflected rotor
inertia in the dynamics against independent formulas, and gaits designed with motors."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

import biped_pin
from biped_pin import GaitProblem, ModelError, RobotDescription
from biped_pin.robot.planar_tree import planar_tree

import rabbit_reference as ref

N, I_ROTOR = 50.0, 3.32e-4  # RABBIT's published drive: gears [-], rotor inertia [kg m^2]
ARMATURE = N**2 * I_ROTOR  # 0.83 kg m^2 at each joint
EXAMPLE_K, EXAMPLE_R = 0.1, 1.0  # N m/A, Ohm: illustration values, not RABBIT's data


@pytest.fixture(scope="module")
def geared():
    return biped_pin.rabbit(motors=True)


def _states(n, count=5, seed=0):
    rng = np.random.default_rng(seed)
    base = biped_pin.rabbit().standing_configuration(0.2)
    return [(base + rng.uniform(-0.3, 0.3, n), rng.uniform(-2, 2, n)) for _ in range(count)]


def test_rabbit_is_rigid_by_default_and_declares_its_drive(rabbit, geared):
    assert rabbit.motors is None
    assert rabbit.description.motors is not None and not rabbit.description.motors.enabled
    assert [m.joint for m in geared.motors] == list(rabbit.description.actuated)
    for m in geared.motors:
        assert m.gear_ratio == N and m.rotor_inertia == I_ROTOR
        assert m.armature == pytest.approx(0.83, rel=1e-12)


def test_mass_matrix_gains_n2_i_rotor_on_the_actuated_joints(rabbit, geared):
    """N^2 I_rotor on the actuated joints' diagonal, in the URDF joint coordinates (RABBIT's
    coordinates are the generic ones: pitch, then the joints); against the sympy model too."""
    expected = np.diag([0.0] + [ARMATURE] * 4)
    for q, _ in _states(5):
        np.testing.assert_allclose(
            geared.mass_matrix(q) - rabbit.mass_matrix(q), expected, rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            geared.mass_matrix(q), ref.mass_matrix(q) + expected, rtol=0, atol=1e-9
        )


def test_impact_with_rotors_against_the_sympy_kkt_system(geared):
    """The extended model's mass matrix with the rotors added: [[De + A, -E^T], [E, 0]]."""
    armature = np.diag([0.0, 0.0, 0.0] + [ARMATURE] * 4)
    for q, dq in _states(5, seed=1):
        De = ref.extended_mass_matrix(q) + armature
        E = ref.extended_swing_toe_jacobian(q)
        K = np.block([[De, -E.T], [E, np.zeros((2, 2))]])
        sol = np.linalg.solve(K, np.r_[De @ np.r_[0.0, 0.0, dq], 0.0, 0.0])
        result = geared.impact_map(np.r_[q, dq])
        np.testing.assert_allclose(result.impulse, sol[7:], atol=1e-9)
        np.testing.assert_allclose(result.x_plus[5:], ref.swap_legs(sol[2:7]), atol=1e-9)


def test_the_planar_tree_carries_the_rotors(geared):
    tree = planar_tree(geared)
    assert tree.check_error <= 1e-9
    assert len(tree.mass) == len(planar_tree(biped_pin.rabbit()).mass) + 4
    for q, dq in _states(5, seed=2):
        D = np.empty((5, 5))
        h, W, w = np.empty(5), np.empty((2, 5)), np.empty(2)
        from biped_pin.robot.planar_tree import stance_terms

        stance_terms(tree.arrays, q, dq, D, h, W, w)
        np.testing.assert_allclose(D, geared.mass_matrix(q), atol=1e-10)


def _description(extra: str) -> RobotDescription:
    base = biped_pin.rabbit_description().to_toml()
    base = base.split("\n[motors]")[0]
    import tomllib

    return RobotDescription.from_dict(tomllib.loads(base + textwrap.dedent(extra)), "test")


def test_motor_tables_per_joint_and_from_the_urdf_transmissions(tmp_path):
    d = _description(
        """
        [motors]
        rotor_inertia = 1e-4
        [motors.q2_right]
        rotor_inertia = 2e-4
        [motors.q2_left]
        rotor_inertia = 2e-4
        """
    )
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    text = urdf.read_text(encoding="utf-8").replace(
        "</robot>",
        "".join(
            f'<transmission name="t_{j}"><type>transmission_interface/SimpleTransmission</type>'
            f'<joint name="{j}"><hardwareInterface>EffortJointInterface</hardwareInterface>'
            f'</joint><actuator name="m_{j}"><mechanicalReduction>{r}</mechanicalReduction>'
            "</actuator></transmission>"
            for j, r in (("q1_right", 40), ("q2_right", 60), ("q1_left", 40), ("q2_left", 60))
        )
        + "</robot>",
    )
    path = tmp_path / "geared.urdf"
    path.write_text(text, encoding="utf-8")
    robot = biped_pin.load_robot(path, d)
    got = {m.joint: (m.gear_ratio, m.rotor_inertia) for m in robot.motors}
    assert got == {
        "q1_right": (40.0, 1e-4),
        "q2_right": (60.0, 2e-4),
        "q1_left": (40.0, 1e-4),
        "q2_left": (60.0, 2e-4),
    }
    # The gear ratio in the description wins over the transmission.
    d2 = _description("[motors]\ngear_ratio = 10.0\nrotor_inertia = 1e-4\n")
    assert {m.gear_ratio for m in biped_pin.load_robot(path, d2).motors} == {10.0}
    assert RobotDescription.from_dict(__import__("tomllib").loads(d.to_toml())) == d


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        ("[motors]\ngear_ratio = -5.0\nrotor_inertia = 1e-4\n", "gear_ratio must be a finite"),
        ("[motors]\ngear_ratio = 50.0\nrotor_inertia = 5.0\n", "check the unit"),
        ("[motors]\ngear_ratio = 50.0\nrotor_inertia = 1e-4\nvoltage = 24\n", "unknown field"),
        ("[motors]\nenabled = 1\n", "motors.enabled must be true or false"),
        (
            "[motors]\ngear_ratio = 50.0\nrotor_inertia = 1e-4\n"
            "[motors.q2_right]\ngear_ratio = 9\n",
            "the leg swap needs the same drive",
        ),
        ("[motors]\ngear_ratio = 50.0\nrotor_inertia = 1e-4\n[motors.elbow]\n", "without a motor"),
    ],
)
def test_bad_motor_tables_name_the_field(extra, match):
    with pytest.raises(ModelError, match=match):
        _description(extra)


def test_motors_asked_for_without_a_table_or_without_a_rotor_are_refused():
    with pytest.raises(ModelError, match="declares no motors"):
        biped_pin.shipped_robot("three_link", motors=True)
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError, match="has no gear_ratio"):
        biped_pin.load_robot(urdf, _description("[motors]\nrotor_inertia = 1e-4\n"))


@pytest.fixture(scope="module")
def geared_gait(geared):
    result = biped_pin.optimize_gait(geared, GaitProblem(target_speed=0.5))
    assert result.success, result.message
    return result


def test_a_gait_designed_with_motors_says_so_and_walks_only_with_them(
    tmp_path, geared, geared_gait, rabbit
):
    path = biped_pin.save_gait(tmp_path / "geared.json", geared_gait.gait, geared)
    gait = biped_pin.load_gait(path)
    assert gait.metadata["motors"][0]["armature"] == pytest.approx(ARMATURE)
    assert gait.metadata["model"]["motors"] is not None
    rebuilt = biped_pin.design_robot(gait)
    assert rebuilt.motors is not None and biped_pin.robot_mismatch(gait, rebuilt) is None
    assert "motors=True" in biped_pin.robot_mismatch(gait, rabbit)
    # The rotors change the gait: the rigid optimum at the same speed is another one.
    rigid = biped_pin.optimize_gait(rabbit, GaitProblem(target_speed=0.5))
    assert np.abs(rigid.gait.alpha - geared_gait.gait.alpha).max() > 1e-3


def _electrical_cot(robot, gait, loss, samples=4001):
    """Electrical cost of transport by the trapezoidal rule in time over the orbit's samples
    (independent of the optimizer's Chebyshev quadrature and slack variables)."""
    o = biped_pin.ZeroDynamics(robot, gait).periodic_orbit(samples)
    tau = np.array([robot.motor_torques(u) for u in o.u])
    names = robot.description.generic_names
    rows = [names.index(j) for j in robot.description.actuated]
    omega = np.array([robot.to_generic(dq) - robot.to_generic(0 * dq) for dq in o.dq])[:, rows]
    power = np.maximum(tau * omega + loss * tau**2, 0.0).sum(axis=1)
    energy = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(o.t)))
    return energy / (robot.total_mass * robot.gravity * o.step_length)


@pytest.mark.slow
def test_electrical_cost_of_transport_is_optimal_for_itself():
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    d = _description(
        f"[motors]\ngear_ratio = {N}\nrotor_inertia = {I_ROTOR}\n"
        f"torque_constant = {EXAMPLE_K}\nresistance = {EXAMPLE_R}\n"
    )
    robot = biped_pin.load_robot(urdf, d)
    loss = EXAMPLE_R / (N * EXAMPLE_K) ** 2
    assert [m.copper_loss for m in robot.motors] == pytest.approx([loss] * 4)
    electric = biped_pin.optimize_gait(
        robot, GaitProblem(target_speed=0.5, objective="electrical_cost_of_transport")
    )
    assert electric.success, electric.message
    assert electric.cost == pytest.approx(_electrical_cot(robot, electric.gait, loss), rel=2e-3)
    torque = biped_pin.optimize_gait(robot, GaitProblem(target_speed=0.5))
    assert torque.success, torque.message
    assert electric.cost <= _electrical_cot(robot, torque.gait, loss) * (1 + 1e-3)


def test_electrical_cost_needs_the_motor_constants(rabbit, geared):
    for robot in (rabbit, geared):
        with pytest.raises(biped_pin.ParameterError, match="electrical cost of transport"):
            biped_pin.optimize_gait(robot, GaitProblem(objective="electrical_cost_of_transport"))
    assert math.isfinite(ARMATURE)
