"""Full-order collocation (biped_pin.hzd.collocation, hybrid_gait, hybrid_check): the scheme's
matrices against polynomial calculus, and the collocated RABBIT walking optimum against the
reduced-order (closed-form zero dynamics) optimum of the same problem, the zero dynamics of its
own virtual constraints and the Pinocchio simulator."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly

import biped_pin as bp
from biped_pin.exceptions import ParameterError
from biped_pin.hzd.bezier import bezier, bezier_derivative, bezier_second_derivative
from biped_pin.hzd.collocation import Domain, bezier_terms, radau_matrices
from biped_pin.hzd.hybrid_gait import CollocationSettings, collocate_gait, shipped_collocation
from biped_pin.hzd.problem import shipped_problem


@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5, 6])
def test_radau_differentiation_and_quadrature_are_exact_for_polynomials(degree):
    tau, C, w = radau_matrices(degree)
    assert tau[0] == 0.0 and tau[-1] == pytest.approx(1.0, abs=1e-15)
    rng = np.random.default_rng(degree)
    coeffs = rng.normal(size=degree + 1)  # degree d: the collocation polynomial's own
    derivative = npoly.polyval(tau[1:], npoly.polyder(coeffs))
    assert np.allclose(C @ npoly.polyval(tau, coeffs), derivative, atol=1e-11)
    # Radau quadrature with d points is exact to degree 2 d - 2.
    c2 = rng.normal(size=2 * degree - 1)
    exact = npoly.polyval(1.0, npoly.polyint(c2)) - npoly.polyval(0.0, npoly.polyint(c2))
    assert w @ npoly.polyval(tau[1:], c2) == pytest.approx(exact, abs=1e-12)


@pytest.mark.parametrize("scheme", ["radau", "hermite-simpson"])
def test_domain_quadrature_integrates_smooth_functions(scheme):
    d = Domain("stance", "stance", 8, 5, "touchdown", scheme=scheme, degree=4)
    t = d.fractions
    assert t[0] == 0.0 and t[-1] == pytest.approx(1.0) and np.all(np.diff(t) > 0)
    assert d.quadrature() @ np.cos(3 * t) == pytest.approx(math.sin(3.0) / 3, abs=1e-6)


def test_bezier_terms_match_the_bezier_module():
    alpha = np.random.default_rng(0).normal(size=(4, 6))
    for s in (0.0, 0.3, 0.77, 1.0):
        h, dh, ddh = bezier_terms(alpha, s, 5)
        assert np.allclose(h, bezier(alpha, s).ravel())
        assert np.allclose(dh, bezier_derivative(alpha, s).ravel())
        assert np.allclose(ddh, bezier_second_derivative(alpha, s).ravel())


def test_bad_input_is_the_package_error():
    robot = bp.rabbit()
    problem = shipped_problem("rabbit")
    with pytest.raises(ParameterError, match="gait_type"):
        collocate_gait(robot, problem, "hopping")
    with pytest.raises(ParameterError, match="torque_squared"):
        collocate_gait(robot, dataclasses.replace(problem, objective="cost_of_transport"))
    with pytest.raises(ParameterError, match="stance_intervals"):
        CollocationSettings(stance_intervals=1)
    with pytest.raises(ParameterError, match="scheme"):
        CollocationSettings(scheme="euler")


@pytest.fixture(scope="module")
def walking():
    robot = bp.rabbit()
    problem, settings = shipped_collocation("rabbit", "walking")
    return robot, problem, collocate_gait(robot, problem, "walking", settings)


@pytest.mark.slow
def test_collocated_walking_agrees_with_the_reduced_order_optimum(walking):
    """Two formulations of one problem: the full-order collocation and the closed-form zero
    dynamics (the package's reduced-order optimizer), with the kinematic limits imposed at the
    same phases (the collocation's refinement phases), agree."""
    robot, problem, result = walking
    assert result.success, result.message
    reduced = bp.solve_gait(
        robot, dataclasses.replace(problem, max_refinements=0), phases=result.extra_phases
    )
    assert reduced.converged, reduced.message  # (its dense check may dip 1e-7 between phases)
    orbit = reduced.orbit
    gait = result.gait
    assert abs(gait.cost / orbit.cost - 1) < 1e-3
    assert abs(gait.period / orbit.period - 1) < 1e-4
    # The shipped gait is that problem's optimum with the refinement's tightened bounds: the
    # cost is flat along the step length there, so only the cost is compared with it.
    shipped = bp.rabbit_gait().metadata["orbit"]
    assert abs(gait.cost / shipped["cost"] - 1) < 1e-3


@pytest.mark.slow
def test_collocation_defects_vanish_and_the_closed_loop_reproduces_the_nodes(walking):
    _, _, result = walking
    assert result.converged
    assert result.max_defect < 1e-9
    assert result.reintegration_error < 1e-6
    assert all(v >= -1e-6 for v in result.dense_margins.values()), result.dense_margins


@pytest.mark.slow
def test_collocated_walking_is_the_zero_dynamics_orbit_of_its_virtual_constraints(walking):
    """The stance domain's virtual constraints, handed to the reduced-order tools: their
    periodic orbit is the collocated motion (period, touchdown rate, cost)."""
    robot, _, result = walking
    gait = result.gait
    zd = bp.ZeroDynamics(robot, gait.stance_gait())
    orbit = zd.periodic_orbit()
    assert orbit.exists and orbit.stable
    assert orbit.period == pytest.approx(gait.period, rel=1e-6)
    assert orbit.cost == pytest.approx(gait.cost, rel=1e-5)
    stance = gait.domains[0]
    c = np.asarray(gait.outputs.c)
    assert orbit.dtheta_minus == pytest.approx(c @ stance.x[robot.nq :, -1], rel=1e-6)


@pytest.mark.slow
def test_collocated_walking_walks_on_pinocchio(walking):
    """The Pinocchio reference simulator under feedback linearization of the collocated
    stance gait, from the first point: the steps repeat the collocated period."""
    robot, _, result = walking
    gait = result.gait
    controller = bp.FeedbackLinearization(robot, gait.stance_gait())
    walk = bp.simulate(robot, controller, gait.domains[0].x[:, 0], steps=5, backend="pinocchio")
    assert walk.completed, walk.message
    periods = np.array([s.period for s in walk.steps])
    assert np.max(np.abs(periods - gait.period)) < 1e-6


_REAL_CTRL_C = """
import logging, os, signal, threading
import biped_pin
from biped_pin._log import PROGRESS_LOG
from biped_pin.hzd.hybrid_gait import shipped_collocation
seen = []
class Signal(logging.Handler):
    def emit(self, record):
        seen.append(record.getMessage())
        if len(seen) == 1:  # IPOPT is running: the signal arrives while it is in C++
            threading.Timer(0.02, os.kill, (os.getpid(), signal.SIGINT)).start()
PROGRESS_LOG.addHandler(Signal())
PROGRESS_LOG.setLevel(logging.INFO)
problem, settings = shipped_collocation("rabbit", "running")
try:
    result = biped_pin.collocate_gait(biped_pin.rabbit(), problem, "running", settings)
    print("returned", result.iterations)
except KeyboardInterrupt:
    print("interrupted", len(seen))
"""


@pytest.mark.slow
def test_a_real_ctrl_c_during_the_collocation_is_raised():
    """A real SIGINT while IPOPT runs the collocation stops it within an iteration or two and
    raises KeyboardInterrupt (CasADi would otherwise swallow it and IPOPT go on)."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", _REAL_CTRL_C],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    ).stdout.split()
    assert out[:2] == ["interrupted", "1"], out
