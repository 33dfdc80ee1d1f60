"""The smooth program IPOPT solves (hzd/transcription.py) against the numeric evaluation of the
same problem (zero dynamics on the numba planar tree or Pinocchio), and its exact derivatives
against central differences."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

import biped_pin
from biped_pin import GaitProblem
from biped_pin.hzd.constraints import closed_form_orbit, evaluate_gait_constraints
from biped_pin.hzd.problem import GaitDesign
from biped_pin.hzd.transcription import ReducedOrderNLP

CASES = {
    # robot, problem, seed of the perturbation of the built-in start
    "three_link": (biped_pin.ThreeLinkBiped, GaitProblem(target_speed=0.5), 0),
    "three_link_cot": (biped_pin.ThreeLinkBiped, GaitProblem(objective="cost_of_transport"), 1),
    "rabbit": (biped_pin.rabbit, GaitProblem(target_speed=0.7, order=5), 2),
    "rabbit_slope": (biped_pin.rabbit, GaitProblem(ground_slope=-0.03), 3),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    make, problem, seed = CASES[request.param]
    robot = make()
    design = GaitDesign(robot, problem)
    nlp = ReducedOrderNLP(design)
    rng = np.random.default_rng(seed)
    base = biped_pin.solve_gait(
        robot, dataclasses.replace(problem, max_refinements=0, multistart=0)
    ).x
    for _ in range(20):  # a point near the optimum with a periodic orbit
        x = base + rng.uniform(-0.02, 0.02, problem.n_variables(design.m))
        gait = design.decode(x)
        zd = biped_pin.ZeroDynamics(robot, gait, nodes=problem.nodes)
        _, w_minus, w_nodes = closed_form_orbit(zd)
        # Off the stall bound: there both evaluations clip the rates, each at its own level.
        if not zd.singular and w_minus > 0 and w_nodes.min() > 2 * problem.min_speed_squared:
            break
    else:  # pragma: no cover - the starts have orbits
        pytest.fail("no start with an orbit")
    last = design.touchdown_outputs(x[0], x[1 + design.m * (design.M - 2) :])
    X = nlp.full_vector(x, last[design.k], w_minus)
    slots = nlp.slot_phases((0.123, 0.777))
    P = np.r_[problem.mu, slots]
    return robot, problem, design, nlp, zd, X, P, slots


def _rows(nlp, g, key):
    """The physical values of the rows with ``key`` (unscaled)."""
    for row in nlp.rows:
        if row.key == key:
            return np.asarray(g[row.start : row.stop]) * row.scale
    raise KeyError(key)


def test_the_program_is_the_numeric_evaluation(case):
    robot, problem, design, nlp, zd, X, P, slots = case
    cost, slope, _, period, step_length, speed, k, g = (
        np.asarray(v, dtype=float).ravel() for v in nlp.figures(X, P)
    )
    ref_cost, _, _ = evaluate_gait_constraints(zd, problem, design)
    lam, wm, _ = closed_form_orbit(zd)
    orbit = zd.periodic_orbit()
    assert cost[0] == pytest.approx(ref_cost, rel=1e-9)
    assert slope[0] == pytest.approx(lam, rel=1e-10, abs=1e-13)
    assert k[0] == pytest.approx(zd.impact_gain, rel=1e-12)
    assert period[0] == pytest.approx(orbit.period, rel=1e-10)
    assert step_length[0] == pytest.approx(orbit.step_length, rel=1e-12)
    assert speed[0] == pytest.approx(orbit.speed, rel=1e-10)
    # The fixed point and the touchdown height hold at the numeric solution.
    assert abs(_rows(nlp, g, "fixed_point")[0]) <= 1e-10 * wm
    assert abs(_rows(nlp, g, "touchdown")[0]) <= 1e-12
    # Path rows at the nodes, the ends and the slots: the numeric dynamics at those phases.
    phases = np.r_[zd.grid.nodes, 0.0, 1.0, slots]
    terms = zd.surface_terms(phases)
    w = zd.w_along_step(zd.impact_gain**2 * wm, phases)
    c, s = np.cos(problem.ground_slope), np.sin(problem.ground_slope)
    grf = (terms.f0 + terms.f1 * w[:, None]) @ np.array([[c, s], [-s, c]]).T
    u = terms.u0 + terms.u1 * w[:, None]
    np.testing.assert_allclose(_rows(nlp, g, "stall"), w, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(_rows(nlp, g, "normal_force"), grf[:, 1], rtol=1e-9, atol=1e-9)
    tau = u @ design.motor_matrix.T
    for j, motor in enumerate(design.motor_names):
        np.testing.assert_allclose(_rows(nlp, g, f"torque:{motor}"), tau[:, j], atol=1e-9)
    # Kinematic rows: the joints and the swing foot at their phases and the slots.
    limit_s = np.r_[nlp.limit_phases, slots]
    q = zd.surface_configurations(limit_s)
    generic = q @ design.generic_matrix.T - design.generic_offset
    names = robot.description.generic_names
    for kk, _, _ in design.joint_limits:
        np.testing.assert_allclose(_rows(nlp, g, f"joint:{names[kk]}"), generic[:, kk], atol=1e-12)
    clear_s = np.r_[nlp.clearance_phases, slots]
    feet = np.array([robot.swing_foot_position(qi) for qi in zd.surface_configurations(clear_s)])
    height = feet[:, 1] - np.tan(problem.ground_slope) * feet[:, 0]
    np.testing.assert_allclose(_rows(nlp, g, "clearance"), height, atol=1e-12)


def test_every_derivative_against_central_differences(case):
    """CasADi's exact Jacobian of every constraint and gradient of the cost, against central
    differences of the program's own values."""
    _, _, _, nlp, _, X, P, _ = case
    J = ca.Function("J", [nlp.X, nlp.P], [ca.jacobian(nlp.g, nlp.X), ca.gradient(nlp.cost, nlp.X)])
    jac, grad = (np.asarray(v, dtype=float) for v in J(X, P))
    value = ca.Function("v", [nlp.X, nlp.P], [nlp.g, nlp.cost])
    h = 1e-6
    columns = range(nlp.n_vars)  # the slacks enter linearly
    for i in columns:
        e = np.zeros_like(X)
        e[i] = h
        g_plus, f_plus = (np.asarray(v, dtype=float).ravel() for v in value(X + e, P))
        g_minus, f_minus = (np.asarray(v, dtype=float).ravel() for v in value(X - e, P))
        fd = (g_plus - g_minus) / (2 * h)
        scale = np.maximum(1.0, np.abs(jac[:, i]))
        assert np.max(np.abs(jac[:, i] - fd) / scale) <= 2e-6, i
        fd_f = (f_plus - f_minus)[0] / (2 * h)
        assert grad[i, 0] == pytest.approx(fd_f, rel=2e-6, abs=2e-6 * max(1.0, abs(fd_f)))
