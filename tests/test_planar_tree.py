"""The compiled backend's planar tree against independent derivations (not against Pinocchio).

The tree's arrays are read from Pinocchio's model, so the checks here use the symbolic models
written separately in the tests: the report's 3-link equations (sympy), RABBIT's Lagrangian
(sympy) and the awkward user robot's complex-step reference read from the URDF text.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_rabbit import states as rabbit_states
from test_user_robot import VARIANTS, _load, _reference, _samples, awkward_urdf

import biped_pin
from biped_pin.exceptions import ModelError
from biped_pin.robot.planar_tree import (
    CHECK_TOLERANCE,
    impact,
    planar_tree,
    stance_terms,
    swing_state,
)

import rabbit_reference as rref
import symbolic_reference


def _terms(tree, q, dq):
    n = tree.nq
    D, h, W, w = np.empty((n, n)), np.empty(n), np.empty((2, n)), np.empty(2)
    stance_terms(tree.arrays, np.asarray(q, float), np.asarray(dq, float), D, h, W, w)
    return D, h, W, w


def _foot(tree, q, dq):
    out = np.empty(5)
    swing_state(tree.arrays, np.asarray(q, float), np.asarray(dq, float), out)
    return out


def test_three_link_tree_matches_the_report_equations(biped):
    sym = symbolic_reference.derive()
    tree = planar_tree(biped)
    assert tree.check_error <= CHECK_TOLERANCE
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(-0.6, 0.6, 3) + np.array([0.0, 0.0, np.pi])
        dq = rng.uniform(-2, 2, 3)
        D, h, W, w = _terms(tree, q, dq)
        np.testing.assert_allclose(D, sym.D(*q), rtol=0, atol=1e-11)
        np.testing.assert_allclose(h, sym.C(*q, *dq) @ dq + sym.G(*q).ravel(), atol=1e-10)
        pos = sym.positions(*q)  # hip, torso, swing foot, com
        foot = _foot(tree, q, dq)
        np.testing.assert_allclose(foot[[0, 1]], pos[2], atol=1e-13)
        np.testing.assert_allclose(foot[[4, 3]], pos[0], atol=1e-13)
        # The ground reaction is the total momentum rate plus the weight: with ddq = 0 it is
        # M times the COM's velocity-product acceleration, by finite differences of the COM.
        eps = 1e-4  # rounding ~1e-16/eps^2, truncation ~eps^2: both below 1e-6 m/s^2
        com = [sym.positions(*(q + s * eps * dq))[3] for s in (-1, 0, 1)]
        drift = (com[0] - 2 * com[1] + com[2]) / eps**2
        mass = biped.total_mass
        np.testing.assert_allclose(w, mass * drift + [0, mass * biped.gravity], atol=1e-5)
        # ... and its response to ddq is M times the COM's Jacobian (central differences).
        J = np.column_stack(
            [
                (sym.positions(*(q + eps * e))[3] - sym.positions(*(q - eps * e))[3]) / (2 * eps)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(W, mass * J, atol=1e-6)


def test_rabbit_tree_matches_its_lagrangian(rabbit):
    tree = planar_tree(rabbit)
    for q, dq in rabbit_states(8, seed=5):
        D, h, _, _ = _terms(tree, q, dq)
        np.testing.assert_allclose(D, rref.mass_matrix(q), rtol=0, atol=1e-10)
        np.testing.assert_allclose(
            h, rref.coriolis_times_dq(q, dq) + rref.gravity_vector(q), rtol=0, atol=1e-10
        )
        x_plus, impulse, foot_v, dqe_plus = impact(tree.arrays, np.r_[q, dq])
        expected = rref.impact(q, dq)  # the reference's own KKT solve
        np.testing.assert_allclose(impulse, expected["impulse"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(dqe_plus[2:], expected["dq_plus"], rtol=0, atol=1e-10)
        np.testing.assert_allclose(foot_v, expected["right_toe_velocity"], atol=1e-10)
        np.testing.assert_allclose(x_plus[:5], expected["q_swapped"], atol=1e-14)
        np.testing.assert_allclose(x_plus[5:], expected["dq_swapped"], atol=1e-10)


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_user_robot_tree_matches_the_urdf_reference(name, tmp_path):
    robot = _load(tmp_path, awkward_urdf(**VARIANTS[name][0]))
    tree = planar_tree(robot)
    ref = _reference(robot)
    for q, dq in _samples(robot, 3, seed=2):
        D, h, _, _ = _terms(tree, q, dq)
        np.testing.assert_allclose(D, ref.D(q), rtol=0, atol=1e-11)
        np.testing.assert_allclose(h, ref.h(q, dq), atol=1e-7)
        np.testing.assert_allclose(_foot(tree, q, dq)[:2], ref.swing_foot(q), atol=1e-13)
        _, impulse, _, dqe_plus = impact(tree.arrays, np.r_[q, dq])
        dqe, ref_impulse = ref.impact(q, dq)
        np.testing.assert_allclose(impulse, ref_impulse, atol=1e-9)
        np.testing.assert_allclose(dqe_plus, dqe, atol=1e-10)


def test_the_tree_is_cached_on_the_robot_and_refuses_other_objects(biped):
    assert planar_tree(biped) is planar_tree(biped)
    with pytest.raises(ModelError, match="PlanarBiped"):
        planar_tree("robot.urdf")


def test_a_tree_that_disagrees_with_pinocchio_is_refused(biped, monkeypatch):
    """The load check can fail: a wrong inertia read off the model is caught there."""
    import biped_pin.robot.planar_tree as pt

    fresh = biped_pin.ThreeLinkBiped()
    build = pt._build

    def wrong(robot):
        tree = build(robot)
        return pt.PlanarTree(**{**tree.__dict__, "mass": tree.mass * 1.01})

    monkeypatch.setattr(pt, "_build", wrong)
    with pytest.raises(ModelError, match="differs from Pinocchio"):
        planar_tree(fresh)
