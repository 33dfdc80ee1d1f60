"""The Pinocchio model against an independent sympy derivation of the report's equations 1-25."""

from __future__ import annotations

import numpy as np
import pytest

import biped_pin

from symbolic_reference import derive

N_STATES = 120
TOL = 1e-10


def random_states(rng: np.random.Generator, n: int) -> np.ndarray:
    """States spread well beyond a walking gait (both legs forward/back, torso +-1.2 rad)."""
    lo = np.array([-0.8, -1.6, np.pi - 1.2, -4.0, -4.0, -4.0])
    hi = np.array([0.8, 1.6, np.pi + 1.2, 4.0, 4.0, 4.0])
    return rng.uniform(lo, hi, size=(n, 6))


@pytest.fixture(scope="module")
def sym():
    return derive()


@pytest.fixture(scope="module")
def states():
    return random_states(np.random.default_rng(20261211), N_STATES)


def test_mass_matrix_matches_symbolic(biped, sym, states):
    for x in states:
        np.testing.assert_allclose(biped.mass_matrix(x[:3]), sym.D(*x[:3]), rtol=0, atol=TOL)


def test_coriolis_matches_christoffel_symbols(biped, sym, states):
    for x in states:
        np.testing.assert_allclose(biped.coriolis_matrix(x[:3], x[3:]), sym.C(*x), rtol=0, atol=TOL)


def test_gravity_matches_symbolic(biped, sym, states):
    for x in states:
        np.testing.assert_allclose(biped.gravity_vector(x[:3]), sym.G(*x[:3]), rtol=0, atol=TOL)


def test_positions_and_com_match_symbolic(biped, sym, states):
    for x in states:
        q = x[:3]
        ref = sym.positions(*q)
        np.testing.assert_allclose(biped.hip_position(q), ref[0], rtol=0, atol=TOL)
        np.testing.assert_allclose(biped.torso_position(q), ref[1], rtol=0, atol=TOL)
        np.testing.assert_allclose(biped.swing_foot_position(q), ref[2], rtol=0, atol=TOL)
        np.testing.assert_allclose(biped.com_position(q), ref[3], rtol=0, atol=TOL)


def test_forward_dynamics_matches_symbolic(biped, sym, states):
    rng = np.random.default_rng(7)
    for x in states:
        u = rng.uniform(-50, 50, size=2)
        np.testing.assert_allclose(
            biped.forward_dynamics(x[:3], x[3:], u),
            sym.forward_dynamics(x[:3], x[3:], u),
            rtol=0,
            atol=1e-9,
        )


def test_other_parameters_match_symbolic():
    params = biped_pin.BipedParameters(
        leg_mass=3.0, hip_mass=12.0, torso_mass=7.5, leg_length=0.8, torso_length=0.35, gravity=9.7
    )
    robot = biped_pin.ThreeLinkBiped.from_parameters(params)
    sym = derive(m=3.0, Mh=12.0, Mt=7.5, r=0.8, l=0.35, g=9.7)
    for x in random_states(np.random.default_rng(3), 30):
        np.testing.assert_allclose(robot.mass_matrix(x[:3]), sym.D(*x[:3]), rtol=0, atol=TOL)
        np.testing.assert_allclose(robot.coriolis_matrix(x[:3], x[3:]), sym.C(*x), rtol=0, atol=TOL)
        np.testing.assert_allclose(robot.gravity_vector(x[:3]), sym.G(*x[:3]), rtol=0, atol=TOL)
