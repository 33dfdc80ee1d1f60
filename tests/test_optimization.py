"""Gait optimization on the 3-link biped: the optimum checked by an independent evaluation of
every constraint, the three parts of ``success``, and the problem's validation."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import biped_pin
from biped_pin import GaitProblem, optimize_gait

from hzd_reference import independent_orbit_check

# Tolerances of the independent check (a brute-force integration against the closed form):
CLEARANCE_TOL = 2e-5  # m; the brute force samples in time, the foot is ~1 cm high there


@pytest.fixture(scope="module")
def result(biped):
    return optimize_gait(biped)


@pytest.fixture(scope="module")
def check(biped, result):
    return independent_orbit_check(biped, result.gait, result.orbit.dtheta_minus)


def test_default_optimization_succeeds_on_all_three_counts(result):
    assert result.success, result.message
    assert result.failed == ()
    assert result.converged and result.solver_status == "Solve_Succeeded"
    assert result.dense is not None and result.dense.holds and result.dense.samples >= 2000
    assert result.walk.completed and result.walk.finished == result.problem.verify_steps >= 10
    assert result.orbit.exists and result.orbit.stable
    assert result.iterations > 0 and result.evaluations >= result.iterations
    assert result.wall_time >= sum(result.timings.values()) - 1e-9
    names = {c.name for c in result.constraints}
    for word in (
        "slope", "normal force", "F_T", "impact", "lift-off", "torque", "height", "stall",
        "horizontal speed at touchdown",
    ):  # fmt: skip
        assert any(word in n for n in names), word


def test_the_optimum_is_decided_by_physics_not_by_a_box(result):
    # The stability margin and the clearance at the scuff band's edges decide it.
    assert any("slope" in a for a in result.active)
    assert any("swing-foot height" in a for a in result.active)
    assert not [a for a in result.active if a.startswith("box")]


def test_every_constraint_holds_under_independent_evaluation(biped, result, check):
    p = result.problem
    u_max = biped.params.max_torque
    assert abs(check["slope"]) <= p.max_slope + 1e-6
    assert result.orbit.slope == pytest.approx(check["slope"], abs=1e-6)
    assert result.orbit.dtheta_minus == pytest.approx(check["dtheta_minus"], abs=1e-6)
    assert np.min(check["dq1"] ** 2) >= p.min_speed_squared - 1e-6
    fn, ft = check["grf"][:, 1], check["grf"][:, 0]
    assert fn.min() >= p.min_normal_force
    assert np.max(np.abs(ft) / fn) <= p.mu
    F_T, F_N = check["impulse"]
    assert F_N > 0 and abs(F_T) <= p.mu * F_N
    assert check["liftoff"] >= 0.0
    assert -check["touchdown_vz"] >= p.min_touchdown_speed
    motor = np.array([biped.motor_torques(u) for u in check["u"]])
    assert np.abs(motor).max() <= u_max
    band = biped_pin.default_scuff_band(biped)
    outside = (check["s"] < band[0]) | (check["s"] > band[1])
    assert check["height"][outside].min() >= -CLEARANCE_TOL
    # The reported figures are the independent ones.
    assert result.orbit.period == pytest.approx(check["period"], abs=1e-6)
    assert result.orbit.step_length == pytest.approx(check["step_length"], abs=1e-12)
    assert result.cost == pytest.approx(check["cost"], rel=1e-5)
    np.testing.assert_allclose(result.orbit.impact_impulse, check["impulse"], atol=1e-8)


def test_shipped_default_gait_is_the_default_optimum(result):
    """IPOPT finds the optimum SLSQP found (the shipped gait) to the coefficients' 1e-6 rad
    that scripts/make_default_gait.py states, and no higher cost."""
    shipped = biped_pin.default_gait()
    assert np.abs(shipped.alpha - result.gait.alpha).max() <= 1e-6
    assert shipped.theta_minus == pytest.approx(result.gait.theta_minus, abs=1e-6)
    zd = biped_pin.ZeroDynamics(biped_pin.ThreeLinkBiped(), shipped)
    assert result.cost <= zd.periodic_orbit().cost * (1 + 1e-9)


def test_slsqp_stays_an_option_and_reaches_the_same_optimum(biped, result):
    old = optimize_gait(biped, GaitProblem(solver="slsqp"))
    assert old.success, old.message
    assert old.message.startswith("SLSQP")
    assert np.abs(old.gait.alpha - result.gait.alpha).max() <= 1e-6
    assert old.cost == pytest.approx(result.cost, rel=1e-8)


@pytest.mark.slow
def test_infeasible_problem_names_the_binding_constraint(biped, result):
    """2 N m cannot walk the 3-link; the solver's last iterate violates other constraints more
    (clearance, slope), so the limit is named by solving again without it (``result``, the same
    problem without the torque limit, is the independent evidence that it solves)."""
    res = optimize_gait(biped, GaitProblem(max_torque=2.0, multistart=0, max_iterations=200))
    assert not res.success
    assert "solver" in res.failed
    assert res.binding == ("the torque limits",)
    assert "binding: the torque limits" in res.message
    assert result.success and result.problem.max_torque is None
    assert res.walk is None  # an undesigned gait is not walked


def test_target_speed(biped):
    target = 0.6  # m/s, faster than the free optimum
    res = optimize_gait(biped, GaitProblem(target_speed=target))
    assert res.success, res.message
    check = independent_orbit_check(biped, res.gait, res.orbit.dtheta_minus)
    speed = check["step_length"] / check["period"]
    assert abs(speed - target) <= res.problem.speed_tolerance + 1e-6
    assert res.walk.measured_speed == pytest.approx(target, abs=res.problem.speed_tolerance + 1e-5)


def test_each_objective_is_optimal_for_itself(biped, result):
    cot = optimize_gait(biped, GaitProblem(objective="cost_of_transport"))
    assert cot.success, cot.message
    assert cot.orbit.cost_of_transport <= result.orbit.cost_of_transport * (1 + 1e-6)
    assert result.orbit.cost <= cot.orbit.cost * (1 + 1e-6)
    assert cot.cost == pytest.approx(cot.orbit.cost_of_transport, rel=1e-6)


@pytest.mark.slow
def test_order_five(biped, result):
    res = optimize_gait(biped, GaitProblem(order=5))
    assert res.success, res.message
    assert res.gait.order == 5
    assert res.cost <= result.cost * (1 + 1e-6)  # more freedom cannot cost more


def test_a_breakdown_of_slsqp_is_restarted_where_it_stopped(biped, monkeypatch):
    """SLSQP's exit 4 (incompatible linearized constraints) next to the optimum is a numerical
    breakdown: the optimizer starts again from that point, with central differences."""
    import biped_pin.hzd.solvers.slsqp as module

    calls = []
    real = module.minimize

    def broken_once(fun, x0, **kwargs):
        res = real(fun, x0, **kwargs)
        calls.append((np.array(x0), kwargs.get("jac"), res.x.copy()))
        if len(calls) == 1:
            res.status, res.success, res.message = 4, False, "Inequality constraints incompatible"
        return res

    monkeypatch.setattr(module, "minimize", broken_once)
    res = optimize_gait(biped, GaitProblem(solver="slsqp"))
    assert len(calls) == 2 and res.success, res.message
    np.testing.assert_array_equal(calls[1][0], calls[0][2])  # restarted where it stopped
    assert calls[0][1] is None and calls[1][1] == "3-point"


@pytest.mark.parametrize("solver", ["ipopt", "slsqp"])
def test_progress_callback(biped, solver):
    seen = []
    res = optimize_gait(biped, GaitProblem(solver=solver, max_iterations=5), callback=seen.append)
    assert [r.iteration for r in seen if r.stage == "solve"][:5] == list(range(1, 6))
    assert all(math.isfinite(r.cost) and r.worst_constraint and r.elapsed >= 0 for r in seen)
    assert not res.converged and "solver" in res.failed  # 5 iterations are not enough


def test_start_of_the_wrong_length_is_refused(biped):
    with pytest.raises(biped_pin.ParameterError, match="start must hold 6 numbers"):
        optimize_gait(biped, GaitProblem(start=(0.0, 1.0)))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"order": 2},
        {"objective": "speed"},
        {"solver": "fmincon"},
        {"theta_minus_bounds": (-0.2, 0.1)},
        {"theta_minus_bounds": (-0.1, -0.2)},
        {"scuff_band": (0.6, 0.4)},
        {"mu": -0.1},
        {"max_slope": 0.0},
        {"max_torque": -5.0},
        {"target_speed": float("nan")},
        {"nodes": 4},
        {"start": ("a", 1.0)},
        {"output_bounds": ((0.0, 1.0), (2.0, 1.0))},
        {"max_touchdown_swing_speed": 0.0},
        {"mu": True},
        {"dense_samples": 100},
        {"max_refinements": -1},
        {"verify_steps": 3},
        {"multistart": 100},
        {"tolerance": 0.5},
        {"joint_limits": (("q2_right", 0.5, 0.1),)},
        {"joint_limits": (("q2_right", 0.0),)},
        {"joint_limits": (("q2_right", 0.0, 1.0), ("q2_right", 0.0, 2.0))},
        {"joint_limits": "knees"},
    ],
)
def test_bad_problem_raises_parameter_error(kwargs):
    with pytest.raises(biped_pin.ParameterError):
        GaitProblem(**kwargs)


def test_joint_limits_naming_an_unknown_joint_are_refused(biped):
    with pytest.raises(biped_pin.ParameterError, match="not joints of three_link_biped"):
        optimize_gait(biped, GaitProblem(joint_limits=(("knee", 0.0, 1.0),)))


def test_the_walk_can_be_left_out_and_then_success_says_so(biped):
    from biped_pin.walking.design import optimize_gait as verified

    res = verified(biped, walk=False)
    assert res.designed and not res.success and res.failed == ("walk",)
    assert "walk: not run" in res.message


@pytest.mark.parametrize("solver", ["ipopt", "slsqp"])
def test_ctrl_c_during_a_solve_ends_it_and_is_raised(solver):
    """CasADi catches what an IPOPT callback raises and lets the solve go on: Ctrl+C (and the
    CLI's SIGTERM, which becomes one) must still end the optimization, not be swallowed."""
    robot = biped_pin.ThreeLinkBiped()
    reports = []

    def interrupt_at_the_third(report):
        reports.append(report.iteration)
        if len(reports) == 3:
            raise KeyboardInterrupt

    problem = biped_pin.GaitProblem(target_speed=0.6, solver=solver)
    with pytest.raises(KeyboardInterrupt):
        biped_pin.optimize_gait(robot, problem, callback=interrupt_at_the_third)
    assert len(reports) == 3  # nothing ran on after it


def test_an_interrupted_optimize_exits_130_and_writes_no_gait(monkeypatch, capsys, tmp_path):
    from biped_pin.cli import design as cli_design
    from biped_pin.cli import main

    real = cli_design.optimize_gait

    def interrupted(biped, problem, callback=None, **kwargs):
        def third(report, seen=[]):  # noqa: B006 - the count of this one call
            seen.append(report)
            if len(seen) == 3:
                raise KeyboardInterrupt

        return real(biped, problem, callback=third, **kwargs)

    monkeypatch.setattr(cli_design, "optimize_gait", interrupted)
    out = tmp_path / "gait.json"
    assert main(["optimize", "--target-speed", "0.6", "--out", str(out)]) == 130
    assert not out.exists()
    assert "biped-pin: interrupted" in capsys.readouterr().err


_REAL_CTRL_C = """
import os, signal, sys, threading
import biped_pin
reports = []
def report(r):
    reports.append(r.iteration)
    if len(reports) == 1:  # IPOPT is running: the signal arrives while it is in C++
        threading.Timer(0.02, os.kill, (os.getpid(), signal.SIGINT)).start()
problem = biped_pin.GaitProblem(target_speed=0.6, solver=sys.argv[1])
try:
    result = biped_pin.optimize_gait(biped_pin.ThreeLinkBiped(), problem, callback=report)
    print("returned", result.success, len(reports))
except KeyboardInterrupt:
    print("interrupted", len(reports))
"""


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["ipopt", "slsqp"])
def test_a_real_ctrl_c_during_the_solver_is_raised(solver):
    """A real SIGINT, delivered while the solver runs (not raised from the callback): CasADi
    would catch the KeyboardInterrupt where Python raises it and let IPOPT go on."""
    out = subprocess.run(
        [sys.executable, "-c", _REAL_CTRL_C, solver],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    ).stdout.split()
    assert out[:1] == ["interrupted"], out
    assert int(out[1]) <= 3  # IPOPT stopped within an iteration or two of the signal
