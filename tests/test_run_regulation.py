"""The period update designed from the rigid step map (biped_pin.walking.run_regulation):
the augmented loop's eigenvalues against the nonlinear closed loop it linearizes."""

from __future__ import annotations

import numpy as np
import pytest

import biped_pin
from biped_pin.exceptions import ParameterError
from biped_pin.walking.run_design import analyze_running
from biped_pin.walking.run_regulation import augmented_matrix, design_period_update
from biped_pin.walking.running import simulate_running

pytestmark = [pytest.mark.slow]  # a Poincare map and ~30 steps of central differences


@pytest.fixture(scope="module")
def robot():
    return biped_pin.rabbit()


@pytest.fixture(scope="module")
def gait():
    return biped_pin.shipped_hybrid_gait("rabbit", "running")


@pytest.fixture(scope="module")
def design(robot, gait):
    return design_period_update(robot, gait)


def test_the_updated_loop_is_proven_stable_and_faster(design):
    """Every eigenvalue of the augmented map inside the unit circle, the largest below the
    loop's own without the update (0.81: the update also speeds the return)."""
    assert design.stable
    assert design.spectral_radius < design.poincare.spectral_radius
    assert design.spectral_radius == pytest.approx(0.521, abs=0.01)  # the figure the docs quote
    assert design.update.integral_gain > 0.0  # an integral: no steady period error
    with pytest.raises(ValueError):
        design.eigenvalues[0] = 0.0  # frozen
    d = design.to_dict()
    assert d["stable"] is True and d["spectral_radius"] == pytest.approx(design.spectral_radius)


def test_the_augmented_matrix_is_the_law_written_out(design):
    """One step of the matrix against the update's own arithmetic on a linear model."""
    rng = np.random.default_rng(1)
    u = design.update
    J = design.poincare.jacobian
    dx, z, beta = rng.normal(size=J.shape[0]) * 1e-3, 1e-3, -2e-3
    A = augmented_matrix(
        J, design.shift_response, design.period_gradient, design.period_sensitivity,
        u.integral_gain, u.proportional_gain,
    )  # fmt: skip
    out = A @ np.r_[dx, z, beta]
    error = design.period_gradient @ dx + design.period_sensitivity * beta
    z_next, beta_next = u.after_step(z, u.target_period + error)
    assert np.allclose(out[:-2], J @ dx + design.shift_response * beta)
    assert out[-2] == pytest.approx(z_next) and out[-1] == pytest.approx(beta_next)


def test_the_nonlinear_updated_loop_follows_its_linearization(robot, gait, design):
    """A push off the orbit, run on Pinocchio with the update: step by step the period errors
    and the shifts are those the augmented matrix predicts from the push (to the push's
    square), and they die out; without the update the return is slower."""
    u = design.update
    J = design.poincare.jacobian
    push = np.zeros(J.shape[0])
    push[robot.nq] = 2e-3  # the pitch rate [rad/s]
    x0 = design.poincare.fixed_point + push
    kw = {"rtol": 1e-12, "atol": 1e-12, "record": False}
    run = simulate_running(robot, gait, x0=x0, steps=16, update=u, **kw)
    assert run.status == "completed", run.message
    A = augmented_matrix(
        J, design.shift_response, design.period_gradient, design.period_sensitivity,
        u.integral_gain, u.proportional_gain,
    )  # fmt: skip
    state = np.r_[push, 0.0, 0.0]
    predicted, shifts = [], []
    for _ in run.steps:
        predicted.append(
            design.period_gradient @ state[:-2] + design.period_sensitivity * state[-1]
        )
        shifts.append(state[-1])
        state = A @ state
    errors = run.periods - u.target_period
    scale = np.abs(errors).max()
    assert np.abs(errors - predicted).max() < 0.05 * scale
    measured_shifts = np.array([s.flight_shift for s in run.steps])
    assert np.abs(measured_shifts - shifts).max() < 0.05 * np.abs(shifts).max()
    assert np.abs(errors[-4:]).max() < 1e-2 * scale  # dying out (measured: 3e-3 of it)
    plain = simulate_running(robot, gait, x0=x0, steps=16, **kw)
    plain_errors = np.abs(plain.periods - design.poincare.period)
    assert np.abs(errors[-4:]).max() < 0.1 * plain_errors[-4:].max()  # the faster return


def test_given_gains_are_used_and_bad_ones_refused(robot, gait, design):
    u = design.update
    slow = design_period_update(
        robot, gait, gains=(u.integral_gain / 10, 0.0), poincare=design.poincare
    )
    assert slow.update.integral_gain == pytest.approx(u.integral_gain / 10)
    listed = design_period_update(
        robot, gait, gains=[u.integral_gain / 10, 0.0], poincare=design.poincare
    )  # a list is a pair too
    assert listed.spectral_radius == pytest.approx(slow.spectral_radius)
    assert slow.spectral_radius > design.spectral_radius  # the chosen gains are the better
    with pytest.raises(ParameterError, match="gains"):
        design_period_update(robot, gait, gains=0.1, poincare=design.poincare)
    with pytest.raises(ParameterError, match="integral_gain"):
        design_period_update(robot, gait, gains=(-1.0, 0.0), poincare=design.poincare)
    with pytest.raises(ParameterError, match="poincare"):
        design_period_update(robot, gait, poincare="cached")
    other = biped_pin.RunningController(robot, gait, kp=50.0, kd=14.0)  # another loop
    with pytest.raises(ParameterError, match="not this controller's"):
        design_period_update(robot, gait, controller=other, poincare=design.poincare)
    with pytest.raises(ParameterError, match="not this controller's"):
        design_period_update(robot, gait, mu=0.9, poincare=design.poincare)
    moved = other.with_flight_alpha(gait.domains[1].alpha + 0.01)  # flies other curves
    with pytest.raises(ParameterError, match="not the controller's"):
        simulate_running(robot, gait, steps=1, controller=moved, update=u)


def test_analyze_running_proves_both_loops(robot, gait, design):
    analysis = analyze_running(robot, gait)
    assert analysis.stable and analysis.update is not None and analysis.update.stable
    assert analysis.update.spectral_radius == pytest.approx(design.spectral_radius, rel=1e-9)
    assert "with the period update stable" in analysis.message
    d = analysis.to_dict()
    assert d["period_update"]["stable"] is True
    assert analyze_running(robot, gait, period_update=False).update is None
