"""The CasADi planar tree (robot/symbolic.py) against Pinocchio's model, term by term."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import biped_pin
from biped_pin.robot.planar_tree import planar_tree
from biped_pin.robot.symbolic import SymbolicTree

TOL = 1e-11  # relative to the terms' scale: round-off of two formulations


def _robots():
    return {
        "three_link": biped_pin.ThreeLinkBiped(),
        "rabbit": biped_pin.rabbit(),
        "rabbit_motors": biped_pin.rabbit(motors=True),
    }


@pytest.fixture(scope="module", params=["three_link", "rabbit", "rabbit_motors"])
def robot(request):
    return _robots()[request.param]


def _functions(robot):
    tree = SymbolicTree(planar_tree(robot))
    n = robot.nq
    q, dq, d2 = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("d2", n)
    st = tree.stance(q, dq)
    imp = tree.impact(q, dq)
    sp = tree.surface_products(q, dq, d2)
    stance = ca.Function(
        "stance",
        [q, dq],
        [st.D, st.h, st.W, st.w, tree.swing_foot(q), tree.swing_foot_jacobian(q)],
    )
    impact = ca.Function("impact", [q, dq], [imp.dq_plus, imp.impulse, imp.swing_foot_velocity])
    products = ca.Function(
        "products", [q, dq, d2], [sp.D_d1, sp.D_d2, sp.h_rate, sp.G, sp.W_d1, sp.W_d2, sp.w_rate]
    )
    return stance, impact, products


def _close(ours, theirs):
    ours = np.asarray(ours, dtype=float).reshape(np.shape(theirs))
    scale = max(1.0, float(np.abs(theirs).max()))
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=TOL * scale)


def test_stance_terms_feet_and_impact_are_pinocchios(robot):
    stance, impact, _ = _functions(robot)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = robot.standing_configuration(0.2) + rng.uniform(-0.3, 0.3, robot.nq)
        dq = rng.uniform(-2.0, 2.0, robot.nq)
        D, h, W, w, foot, J = stance(q, dq)
        ref = robot.stance_dynamics(q, dq)
        _close(D, ref.D)
        _close(h, ref.h)
        _close(W, ref.grf_matrix)
        _close(w, ref.grf_bias)
        _close(foot, robot.swing_foot_position(q))
        _close(J, robot.swing_foot_jacobian(q))
        dq_plus, impulse, velocity = impact(q, dq)
        expected = robot.impact_map(np.r_[q, dq])
        _close(dq_plus, expected.x_plus[robot.nq :])
        _close(impulse, expected.impulse)
        _close(velocity, expected.swing_foot_velocity)


def test_surface_products_are_the_matrix_products(robot):
    """D d1, D d2, the velocity-product term, gravity and the ground reaction's parts from the
    body-angle sums equal the products with Pinocchio's matrices."""
    _, _, products = _functions(robot)
    rng = np.random.default_rng(4)
    n = robot.nq
    for _ in range(5):
        q = robot.standing_configuration(0.2) + rng.uniform(-0.3, 0.3, n)
        d1, d2 = rng.uniform(-1.5, 1.5, n), rng.uniform(-3.0, 3.0, n)
        Dd1, Dd2, h_rate, G, Wd1, Wd2, w_rate = products(q, d1, d2)
        moving, rest = robot.stance_dynamics(q, d1), robot.stance_dynamics(q, np.zeros(n))
        _close(Dd1, moving.D @ d1)
        _close(Dd2, moving.D @ d2)
        _close(h_rate, moving.h - rest.h)
        _close(G, rest.h)
        _close(Wd1, moving.grf_matrix @ d1)
        _close(Wd2, moving.grf_matrix @ d2)
        _close(w_rate, moving.grf_bias - rest.grf_bias)
