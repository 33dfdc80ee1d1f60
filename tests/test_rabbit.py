"""RABBIT's dynamics against an independent sympy derivation, and its model path.

``rabbit_reference`` derives the Lagrangian from the published parameters without the package;
here Pinocchio's floating model with the stance foot held must reproduce it to 1e-10.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import biped_pin

import rabbit_reference as ref

DATA = Path(__file__).parent / "data"
FROST_STYLE = DATA / "five_link_walker_frost_style.urdf"
N_STATES = 60
SEED = 20261212
TOL = 1e-10


def states(n: int = N_STATES, seed: int = SEED):
    """Walking-like states: torso near upright, legs down (pitch + hip near pi), knees bent."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = np.array(
            [
                rng.uniform(-0.4, 0.4),
                math.pi + rng.uniform(-0.6, 0.6),
                rng.uniform(-0.8, 0.8),
                math.pi + rng.uniform(-0.6, 0.6),
                rng.uniform(-0.8, 0.8),
            ]
        )
        yield q, rng.uniform(-2.0, 2.0, 5)


def test_coordinates_and_motors(rabbit):
    assert rabbit.coordinate_names == ("pitch", "q1_right", "q2_right", "q1_left", "q2_left")
    assert rabbit.nq == 5 and rabbit.nu == 4
    np.testing.assert_array_equal(rabbit.input_matrix, np.vstack([np.zeros(4), np.eye(4)]))
    assert rabbit.total_mass == pytest.approx(ref.total_mass(), abs=1e-12)
    np.testing.assert_array_equal(rabbit.effort_limits(), [150.0] * 4)


def test_mass_matrix_coriolis_gravity(rabbit):
    for q, dq in states():
        np.testing.assert_allclose(rabbit.mass_matrix(q), ref.mass_matrix(q), rtol=0, atol=TOL)
        np.testing.assert_allclose(rabbit.gravity_vector(q), ref.gravity_vector(q), atol=TOL)
        np.testing.assert_allclose(
            rabbit.nonlinear_effects(q, dq),
            ref.coriolis_times_dq(q, dq) + ref.gravity_vector(q),
            rtol=0,
            atol=TOL,
        )
        np.testing.assert_allclose(
            rabbit.coriolis_matrix(q, dq), ref.coriolis_matrix(q, dq), rtol=0, atol=TOL
        )


def test_positions_com_and_jacobian(rabbit):
    for q, _ in states(20):
        p = ref.positions(q)
        np.testing.assert_allclose(rabbit.frame_position("stance_foot", q), [0, 0], atol=1e-15)
        np.testing.assert_allclose(rabbit.hip_position(q), p["hip"], atol=TOL)
        np.testing.assert_allclose(rabbit.torso_position(q), p["torso_com"], atol=TOL)
        np.testing.assert_allclose(rabbit.swing_foot_position(q), p["toe_left"], atol=TOL)
        # Knees: the shins' link frames sit at the knees.
        np.testing.assert_allclose(
            rabbit.frame_position("right_shin", q), p["knee_right"], atol=TOL
        )
        np.testing.assert_allclose(rabbit.frame_position("left_shin", q), p["knee_left"], atol=TOL)
        np.testing.assert_allclose(rabbit.com_position(q), ref.com(q), atol=TOL)
        np.testing.assert_allclose(
            rabbit.swing_foot_jacobian(q), ref.swing_toe_jacobian(q), atol=TOL
        )


def test_energy(rabbit):
    for q, dq in states(20):
        assert rabbit.kinetic_energy(q, dq) == pytest.approx(ref.kinetic_energy(q, dq), abs=TOL)
        assert rabbit.potential_energy(q) == pytest.approx(ref.potential_energy(q), abs=1e-9)


def test_energy_is_conserved_without_torque(rabbit):
    """Passive stance dynamics conserve kinetic plus potential energy."""
    q0, dq0 = next(states(1, SEED + 1))
    zero = np.zeros(4)

    def rhs(t, x):
        return np.r_[x[5:], rabbit.forward_dynamics(x[:5], x[5:], zero)]

    sol = solve_ivp(rhs, (0.0, 0.5), np.r_[q0, dq0], method="DOP853", rtol=1e-11, atol=1e-12)
    assert sol.success
    energy = [rabbit.total_energy(x) for x in sol.y.T]
    assert max(abs(e - energy[0]) for e in energy) < 1e-7  # J, against ~200 J


def test_impact_against_the_kkt_system(rabbit):
    for q, dq in states(20):
        result = rabbit.impact_map(np.r_[q, dq])
        expected = ref.impact(q, dq)
        np.testing.assert_allclose(result.impulse, expected["impulse"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(result.dqe_plus[2:], expected["dq_plus"], rtol=0, atol=TOL)
        np.testing.assert_allclose(
            result.swing_foot_velocity, expected["right_toe_velocity"], rtol=0, atol=TOL
        )
        np.testing.assert_allclose(result.x_plus[:5], expected["q_swapped"], atol=1e-15)
        np.testing.assert_allclose(result.x_plus[5:], expected["dq_swapped"], rtol=0, atol=TOL)


def test_impacting_foot_stops_dead_and_momentum_about_it_is_kept(rabbit):
    for q, dq in states(10):
        result = rabbit.impact_map(np.r_[q, dq])
        q_plus, dq_plus = result.x_plus[:5], result.x_plus[5:]
        # The new stance foot is still, so the pinned model of the swapped state sees the new
        # swing foot (the old stance foot) move exactly as the floating impact says.
        np.testing.assert_allclose(
            rabbit.swing_foot_velocity(q_plus, dq_plus), result.swing_foot_velocity, atol=1e-10
        )
        toe = ref.positions(q)["toe_left"]
        before = ref.angular_momentum(q, np.r_[0.0, 0.0, dq], toe)
        after = ref.angular_momentum(q, result.dqe_plus, toe)
        assert after == pytest.approx(before, abs=1e-9)


def test_left_toe_velocity_after_impact_is_zero(rabbit):
    for q, dq in states(10):
        result = rabbit.impact_map(np.r_[q, dq])
        E = ref.extended_swing_toe_jacobian(q)
        assert np.abs(E @ result.dqe_plus).max() < 1e-12


def test_relabel_is_the_left_right_mirror(rabbit):
    R = rabbit.relabel_matrix
    np.testing.assert_array_equal(R, np.eye(5)[[0, 3, 4, 1, 2]])
    np.testing.assert_array_equal(R @ R, np.eye(5))
    np.testing.assert_array_equal(rabbit.relabel_offset, np.zeros(5))


def test_shipped_files_are_the_writers_output():
    urdf, toml = biped_pin.shipped_robot_files("rabbit")
    assert urdf.read_text(encoding="utf-8") == biped_pin.rabbit_urdf()
    assert toml.read_text(encoding="utf-8") == biped_pin.rabbit_description().to_toml()
    assert biped_pin.RobotDescription.from_toml(toml) == biped_pin.rabbit_description()


def test_frost_style_urdf_gives_the_same_dynamics(rabbit):
    """Torso root, continuous joints in shuffled order, legs along +z, no foot frames."""
    text = FROST_STYLE.read_text(encoding="utf-8")
    assert "continuous" in text and "toe" not in text.split("-->", 1)[1]
    _, toml = biped_pin.shipped_robot_files("rabbit")
    frost = biped_pin.load_robot(FROST_STYLE, toml)
    names = list(frost.model.names[1:])
    assert names != ["root_joint", "q1_right", "q2_right", "q1_left", "q2_left"]  # another order
    for q, dq in states(15):
        np.testing.assert_allclose(frost.mass_matrix(q), rabbit.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(
            frost.nonlinear_effects(q, dq), rabbit.nonlinear_effects(q, dq), atol=1e-11
        )
        np.testing.assert_allclose(
            frost.swing_foot_position(q), rabbit.swing_foot_position(q), atol=1e-14
        )
        a, b = frost.impact_map(np.r_[q, dq]), rabbit.impact_map(np.r_[q, dq])
        np.testing.assert_allclose(a.x_plus, b.x_plus, atol=1e-11)
        np.testing.assert_allclose(a.impulse, b.impulse, atol=1e-10)


def test_rabbit_parameters_change_the_model():
    heavy = biped_pin.rabbit(biped_pin.RabbitParameters(torso_mass=20.0))
    assert heavy.total_mass == pytest.approx(40.0)
    with pytest.raises(biped_pin.ParameterError, match="torso_mass"):
        biped_pin.RabbitParameters(torso_mass=-1.0)
