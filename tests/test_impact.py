"""The impact map against a separately solved KKT system and the laws an impact must obey."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import biped_pin

from symbolic_reference import derive, impact_kkt

R = np.array([[1.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, -1.0, 1.0]])


def touchdown_states(rng: np.random.Generator, n: int) -> np.ndarray:
    """Pre-impact states with the swing foot on the ground (q2 = -2 q1) ahead of the stance foot."""
    q1 = rng.uniform(-0.45, -0.1, n)
    q2 = -2.0 * q1
    q3 = rng.uniform(np.pi - 0.6, np.pi + 0.6, n)
    dq = rng.uniform(-3.0, 3.0, (n, 3))
    return np.column_stack([q1, q2, q3, dq])


@pytest.fixture(scope="module")
def sym():
    return derive()


@pytest.fixture(scope="module")
def states():
    return touchdown_states(np.random.default_rng(11), 100)


def cross2(a: np.ndarray, b: np.ndarray) -> float:
    """The y-component of a x b for planar [x, z] vectors (sign irrelevant for conservation)."""
    return float(a[1] * b[0] - a[0] * b[1])


def test_matches_separately_solved_kkt(biped, sym, states):
    for x in states:
        res = biped.impact_map(x)
        dqe_ref, F_ref, x_plus_ref = impact_kkt(sym, x)
        np.testing.assert_allclose(res.x_plus, x_plus_ref, rtol=0, atol=1e-10)
        np.testing.assert_allclose(res.impulse, F_ref, rtol=0, atol=1e-9)
        # Package order [dp_x, dp_z, dq]; report order [dq, dp_h, dp_v].
        np.testing.assert_allclose(res.dqe_plus[:2], dqe_ref[3:], rtol=0, atol=1e-10)
        np.testing.assert_allclose(res.dqe_plus[2:], dqe_ref[:3], rtol=0, atol=1e-10)
        np.testing.assert_allclose(res.swing_foot_velocity, dqe_ref[3:], rtol=0, atol=1e-10)


def test_impacting_foot_stops_dead(sym, biped, states):
    for x in states:
        res = biped.impact_map(x)
        dqe_report_order = np.concatenate([res.dqe_plus[2:], res.dqe_plus[:2]])
        foot_velocity = sym.E(*x[:3]) @ dqe_report_order
        np.testing.assert_allclose(foot_velocity, 0.0, rtol=0, atol=1e-12)


def test_angular_momentum_about_impact_point_is_conserved(sym, biped, states):
    masses = np.array(sym.masses)
    for x in states:
        q = x[:3]
        res = biped.impact_map(x)
        contact = sym.positions(*q)[2]
        pts = sym.mass_points(*q)
        J = sym.mass_jacobians(*q)  # (4, 2, 5) in report order [q, p_h, p_v]
        before = np.concatenate([x[3:], [0.0, 0.0]])
        after = np.concatenate([res.dqe_plus[2:], res.dqe_plus[:2]])

        def momentum(v, pts=pts, J=J, contact=contact):
            return sum(
                mi * cross2(p - contact, Ji @ v) for mi, p, Ji in zip(masses, pts, J, strict=True)
            )

        h_before, h_after = momentum(before), momentum(after)
        assert abs(h_after - h_before) <= 1e-10 * max(1.0, abs(h_before))


def test_relabelling_and_energy_loss(biped, states):
    for x in states:
        res = biped.impact_map(x)
        np.testing.assert_allclose(res.x_plus[:3], R @ x[:3], rtol=0, atol=0)
        np.testing.assert_allclose(R @ (R @ x[:3]), x[:3], rtol=0, atol=1e-15)
        # An inelastic impact cannot create kinetic energy (the relabelled pinned state carries
        # all of it, since the new stance foot is at rest).
        ke_before = biped.kinetic_energy(x[:3], x[3:])
        ke_after = biped.kinetic_energy(res.x_plus[:3], res.x_plus[3:])
        assert ke_after <= ke_before * (1 + 1e-12) + 1e-12


def test_relabel_twice_is_identity(biped):
    Rm = biped.relabel_matrix
    np.testing.assert_array_equal(Rm @ Rm, np.eye(3))
    np.testing.assert_array_equal(Rm, R)


@settings(max_examples=60, deadline=None)
@given(
    q1=st.floats(-0.45, -0.1),
    q3=st.floats(np.pi - 0.6, np.pi + 0.6),
    dq=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
)
def test_validity_flags_agree_with_numbers(biped, q1, q3, dq):
    res = biped.impact_map([q1, -2 * q1, q3, *dq])
    fn, ft = res.normal_impulse, res.tangential_impulse
    assert res.lifts_off == (res.swing_foot_velocity[1] >= 0)
    expected = fn > 0 and abs(ft) <= 0.6 * fn and res.swing_foot_velocity[1] >= 0
    assert res.is_valid(0.6) == expected


def test_typical_touchdown_is_a_valid_impact(biped):
    """A forward-walking touchdown: the foot comes down and forward, the new stance foot pushes."""
    # q1- < 0, legs symmetric, torso upright; hip moving forward (dq1 < 0), swing leg forward.
    x = np.array([-0.25, 0.5, np.pi + 0.25, -1.2, 1.5, 1.2])
    res = biped.impact_map(x)
    assert res.normal_impulse > 0
    assert res.is_valid(0.6)
    with pytest.raises(biped_pin.ParameterError):
        res.is_valid(-1.0)
