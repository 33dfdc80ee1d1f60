"""The report's gait and its 10 steps, against figures computed independently here."""

from __future__ import annotations

import math

import numpy as np
import pytest

import biped_pin

F = biped_pin.REPORT_SEED_VECTOR


def test_seed_analysis_figures(biped):
    analysis = biped_pin.analyze_seed_gait(biped)
    f1, _, _, _, f5, f6, _, f8 = F
    # Torso output jump at impact: (R q-)_3 - alpha3[0] = (f8 - f5) - (2 f6 - f8).
    assert analysis.residual.output_jump[1] == pytest.approx((f8 - f5) - (2 * f6 - f8), abs=1e-12)
    # Swing foot at touchdown (r = 1): cos q1- - cos(q1- + q2-).
    assert analysis.residual.swing_height_end == pytest.approx(
        math.cos(f1) - math.cos(f1 + f5), abs=1e-12
    )
    assert analysis.min_swing_height <= analysis.residual.swing_height_end + 1e-12
    assert analysis.orbit.exists
    # The claimed f2 is not a fixed point of the correct map, the computed one is.
    zd = biped_pin.ZeroDynamics(biped, analysis.gait)
    assert abs(analysis.map_of_claimed - F[1]) > 1e-2
    assert zd.restricted_map(analysis.orbit.dtheta_minus) == pytest.approx(
        analysis.orbit.dtheta_minus, abs=1e-9
    )
    names = " ".join(c.name for c in analysis.violated())
    assert "slope" in names and "height" in names
    assert "not impact invariant" in analysis.summary()


def test_report_pre_impact_state_is_equation_70():
    f1, f2, _, f4, f5, _, f7, f8 = F
    delq = 2 * f1
    expected = [f1, f5, f8, f2, 4 * (f5 - f4) * f2 / delq, 4 * (f8 - f7) * f2 / delq]
    np.testing.assert_allclose(biped_pin.report_pre_impact_state(), expected, rtol=0, atol=1e-15)


def test_report_walk_runs_ten_steps_and_slips_when_checked(biped):
    rep = biped_pin.report_walk(biped)
    assert rep.walk.completed and len(rep.walk.steps) == 10
    assert rep.gait.theta_plus == pytest.approx(rep.x_plus[0])  # phase from the first impact
    np.testing.assert_allclose(rep.x_plus, biped.impact_map(rep.x_minus).x_plus)
    # Phase guard: every touchdown at s = 1, i.e. q1 = f1.
    for s in rep.walk.steps:
        assert s.x_minus[0] == pytest.approx(F[0], abs=1e-9)
    # The torso output error left by each impact is ~1.22 rad and the torques are huge.
    assert all(np.abs(s.y).max() > 1.0 for s in rep.walk.steps)
    assert min(s.peak_torque for s in rep.walk.steps) > 1000.0
    assert min(s.grf[:, 1].min() for s in rep.walk.steps) < 0.0  # it would pull on the ground
    assert rep.physical_walk.status is biped_pin.WalkStatus.STANCE_FOOT_SLIPPED
    assert rep.physical_walk.failed_step == 0
    # The touchdown rates converge (the closed loop has a stable cycle on paper).
    rates = np.array([s.dtheta_minus for s in rep.walk.steps])
    steps = np.abs(np.diff(rates))
    assert np.all(steps[1:] < steps[:-1])
