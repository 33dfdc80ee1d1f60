"""Gait design for RABBIT: the problems that broke SLSQP converge, constraints hold between the
nodes (refined until they do, checked against the independent sympy model), knees stay bent,
and the shipped gait is what its problem file says."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from rabbit_hzd_reference import independent_orbit_check

import biped_pin
from biped_pin import GaitProblem, UnlimitedJointWarning, optimize_gait
from biped_pin.hzd.problem import shipped_problem

pytestmark = [pytest.mark.slow]

#: The independent order-5 design the issue compares with: torque squared per metre at 0.7 m/s.
INDEPENDENT_COST = 603.0
KNEES = (("q2_right", 0.05, 2.5), ("q2_left", 0.05, 2.5))


@pytest.mark.parametrize("speed", [0.5, 0.7, 0.9])
def test_speeds_that_broke_slsqp_converge_and_walk(rabbit, speed):
    """SLSQP on finite differences broke down here ("Positive directional derivative for
    linesearch"), or reported a gait that slips between its nodes."""
    r = optimize_gait(rabbit, GaitProblem(target_speed=speed))
    assert r.success, r.message
    assert r.converged and r.dense.holds and r.walk.completed
    assert r.orbit.speed == pytest.approx(speed, abs=r.problem.speed_tolerance + 1e-9)
    assert not [a for a in r.active if a.startswith("box")]


def test_slsqps_gait_at_07_slips_and_is_not_called_a_success(rabbit):
    """Today's SLSQP at 0.7 m/s ends where its 48 nodes hold and the friction cone between them
    does not: the dense check finds it (the independent model agrees), and there is no success."""
    old = biped_pin.optimize_gait(
        rabbit, GaitProblem(target_speed=0.7, solver="slsqp", max_refinements=0, multistart=0)
    )
    assert not old.success and "dense check" in old.failed
    if old.converged:  # it converged at the nodes; between them the cone is left
        names = [m.name for m in old.dense.violated()]
        assert "max stance |F_T|/F_N" in names, old.dense.message
        friction = old.dense.margin("max stance |F_T|/F_N")
        # The independent model (sympy kinematics, brute-force integration) sees it too.
        check = independent_orbit_check(rabbit, old.gait, old.orbit.dtheta_minus, n_times=2001)
        ratio = np.abs(check["grf"][:, 0]) / check["grf"][:, 1]
        assert ratio.max() > 0.6
        assert ratio.max() == pytest.approx(friction.value, abs=2e-3)


def test_coarse_nodes_are_refined_until_friction_holds(rabbit):
    """16 Chebyshev nodes: the optimum at them leaves the path constraints between them; the
    refinement adds the violated phases until the dense check holds."""
    coarse = GaitProblem(target_speed=0.7, nodes=16)
    refined = optimize_gait(rabbit, coarse)
    assert refined.success, refined.message
    # Refinements ran: the first solve's gait failed the dense check between the nodes.
    assert refined.refinements >= 1 and refined.extra_phases
    check = independent_orbit_check(rabbit, refined.gait, refined.orbit.dtheta_minus, n_times=2001)
    ratio = np.abs(check["grf"][:, 0]) / check["grf"][:, 1]
    assert ratio.max() <= coarse.mu + 1e-6
    assert check["grf"][:, 1].min() >= coarse.min_normal_force - 1e-6


def _description_without_knee_limits():
    d = biped_pin.rabbit_description()
    legs = tuple(dataclasses.replace(leg, knee=None) for leg in d.legs)
    limits = tuple((j, lim) for j, lim in d.limits if not j.startswith("q2_"))
    return dataclasses.replace(d, legs=legs, limits=limits)


def test_a_leg_joint_without_limits_is_reported_and_a_marked_knee_stays_bent():
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    loose = biped_pin.load_robot(urdf, _description_without_knee_limits())
    with pytest.warns(UnlimitedJointWarning, match=r"\['q2_right', 'q2_left'\]"):
        biped_pin.GaitDesign(loose, GaitProblem())
    d = _description_without_knee_limits()
    marked = dataclasses.replace(
        d,
        legs=tuple(
            dataclasses.replace(leg, knee=knee)
            for leg, knee in zip(d.legs, ("q2_right", "q2_left"), strict=True)
        ),
    )
    robot = biped_pin.load_robot(urdf, marked)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnlimitedJointWarning)  # a marked knee has its limit
        r = optimize_gait(robot, GaitProblem(target_speed=0.7))
    assert r.success, r.message
    q = biped_pin.ZeroDynamics(robot, r.gait).surface_configurations(np.linspace(0, 1, 2001))
    assert q[:, [2, 4]].min() >= -1e-6  # the knees never bend backward (to 1e-6 rad)


def test_the_shipped_gait_is_its_problems_verified_optimum(rabbit):
    """The shipped problem is the issue's tight realistic one (mu 0.5, normal force >= 60 N,
    touchdown swing speed <= 0.3 m/s, knees >= 0.05 rad, and <= 0.35 m/s down), where the old
    solver's built-in start ended at slope 228 and a normal force of -6796 N: it converges from
    the built-in start to the shipped gait, below the independent design's cost."""
    gait = biped_pin.rabbit_gait()
    p = shipped_problem("rabbit")
    assert gait.order == p.order >= 5
    assert gait.metadata["problem"]["target_speed"] == p.target_speed >= 0.7
    assert gait.metadata["dense_check"]["holds"] and gait.metadata["walk"]["completed"]
    zd = biped_pin.ZeroDynamics(rabbit, gait)
    o = zd.periodic_orbit()
    assert o.speed == pytest.approx(0.7, abs=p.speed_tolerance + 1e-9)
    assert o.cost <= INDEPENDENT_COST
    dense = biped_pin.dense_check(zd, biped_pin.GaitDesign(rabbit, p))
    assert dense.holds, dense.message
    check = independent_orbit_check(rabbit, gait, o.dtheta_minus, n_times=2001)
    ratio = np.abs(check["grf"][:, 0]) / check["grf"][:, 1]
    assert ratio.max() <= p.mu + 1e-6
    assert check["grf"][:, 1].min() >= p.min_normal_force
    assert check["q"][:, [2, 4]].min() >= 0.05 - 1e-6
    vx, vz = check["touchdown_velocity"]
    assert -vz <= p.max_touchdown_speed + 1e-6 and abs(vx) <= p.max_touchdown_swing_speed + 1e-6
    # Re-solving the problem file from the built-in start gives the shipped coefficients.
    again = biped_pin.solve_gait(rabbit, p)
    assert again.designed and again.starts == 1
    np.testing.assert_allclose(again.gait.alpha, gait.alpha, atol=1e-6)
