"""Full-order Poincare analysis: fixed point, Jacobian, eigenvalues against independent figures."""

from __future__ import annotations

import math

import numpy as np
import pytest

import biped_pin
from biped_pin import FeedbackLinearization, poincare_analysis, return_map


@pytest.fixture(scope="module")
def result(biped, setup):
    gait, controller, orbit = setup
    guess = gait.pre_impact_state(1.1 * orbit.dtheta_minus) + np.array([0, 0, 0.02, 0, 0.1, -0.1])
    return poincare_analysis(biped, controller, x_minus=guess, warmup_steps=0)


def test_newton_converges_from_a_perturbed_guess(result):
    assert result.converged, result.message
    assert result.history[-1] <= 1e-10
    assert result.history[0] > 1e-2  # it really started away from the orbit
    # Newton's method converges quadratically near the fixed point.
    h = result.history
    assert h[-2] < 1e-6 and h[-1] < 1e-3 * h[-2]


def test_fixed_point_is_the_zero_dynamics_orbit(biped, setup, result):
    gait, _, orbit = setup
    np.testing.assert_allclose(
        result.fixed_point, gait.pre_impact_state(orbit.dtheta_minus), atol=1e-8
    )
    assert result.period == pytest.approx(orbit.period, abs=1e-8)
    z = math.cos(result.fixed_point[0]) - math.cos(result.fixed_point[0] + result.fixed_point[1])
    assert abs(z) < 1e-12  # on the touchdown section (r = 1 m)


def test_one_eigenvalue_is_the_restricted_map_slope_the_rest_small(setup, result):
    _, _, orbit = setup
    moduli = np.abs(result.eigenvalues)
    assert result.eigenvalues[0].real == pytest.approx(orbit.slope, abs=1e-5)
    assert abs(result.eigenvalues[0].imag) < 1e-9
    # Transverse errors decay as exp(-20 rad/s * 0.85 s) ~ 4e-8 per step under the default gains.
    assert np.all(moduli[1:] < 1e-5)
    assert result.stable and result.spectral_radius < 1


def test_jacobian_predicts_a_small_perturbation(biped, setup, result):
    """Independent of the central differences: a forward step of another size."""
    _, controller, _ = setup
    keep = list(result.section_coordinates)
    x_star = result.fixed_point
    delta = np.zeros(6)
    delta[3], delta[5] = 3e-5, -2e-5  # dq1 and dq3 stay on the foot-guard section
    nxt, _ = return_map(biped, controller, x_star + delta, rtol=1e-12, atol=1e-12)
    predicted = x_star[keep] + result.jacobian @ delta[keep]
    np.testing.assert_allclose(nxt[keep], predicted, atol=1e-8)


def test_phase_guard_gives_the_same_eigenvalue(biped, setup):
    _, controller, orbit = setup
    res = poincare_analysis(biped, controller, guard="phase")
    assert res.converged and res.stable
    assert res.eigenvalues[0].real == pytest.approx(orbit.slope, abs=1e-5)
    assert res.section_coordinates == (1, 2, 3, 4, 5)


def test_slower_controller_has_larger_transverse_eigenvalues(biped, setup):
    gait, _, orbit = setup
    slow = FeedbackLinearization(biped, gait, kp=1.0, kd=2.0, epsilon=0.25)  # 4 rad/s loop
    res = poincare_analysis(biped, slow)
    assert res.converged
    moduli = np.abs(res.eigenvalues)
    assert moduli[1] > 1e-4  # exp(-4 * 0.85) ~ 3e-2 scale: no longer negligible
    # The orbit is the same (invariant gait), so one eigenvalue is still the zero-dynamics slope.
    assert np.min(np.abs(res.eigenvalues - orbit.slope)) < 1e-4


def test_a_failing_walk_is_reported_not_raised(biped):
    gait = biped_pin.BezierGait.from_seed_vector()
    controller = FeedbackLinearization(biped, gait, *biped_pin.REPORT_GAINS)
    # With the contact checks on (the default runs without them: see poincare_analysis) it slips.
    res = poincare_analysis(biped, controller, guard="phase", contact_checks=True)
    assert not res.converged and not res.stable
    assert "slipped" in res.message


def test_phase_portrait(biped, setup):
    gait, controller, orbit = setup
    walk = biped_pin.simulate(
        biped, controller, gait.state(gait.theta_plus, 0.9 * orbit.dtheta_plus), 6
    )
    portrait = biped_pin.phase_portrait(walk)
    assert len(portrait.theta) == len(portrait.dtheta) == 6
    assert portrait.x_minus.shape == (6, 6)
    for q1, s in zip(portrait.theta, walk.steps, strict=True):
        np.testing.assert_array_equal(q1, s.x[:, 0])


@pytest.mark.parametrize(
    "kwargs", [{"tol": 0.0}, {"fd_step": -1.0}, {"max_iterations": 0}, {"warmup_steps": -1}]
)
def test_bad_settings_raise(biped, setup, kwargs):
    _, controller, _ = setup
    with pytest.raises(biped_pin.ParameterError):
        poincare_analysis(biped, controller, **kwargs)
