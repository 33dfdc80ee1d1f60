"""The published figures do not move: values of the 0.1 release, pinned.

They were produced by 0.1's fixed-base model rooted at the stance foot (a different model path
from today's floating model with the stance foot held) and are written here as constants. The
walk-level figures carry integration and root-finding error of order 1e-11, hence the
tolerances; the transverse Poincare eigenvalues (~1e-7, the finite-difference noise floor of the
Jacobian) are not pinned, only the dominant one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import biped_pin

PIN = 1e-9  # the bound for "unchanged"

ORBIT_0_1 = {  # dq1-, dq1+ [rad/s], period [s], speed [m/s], slope, cost [N^2 m s]
    "dtheta_minus": -1.0380964417418936,
    "dtheta_plus": -0.8456823417907172,
    "period": 0.8485667852664363,
    "speed": 0.49763024862442046,
    "slope": 0.7999999999999962,
    "cost": 111.23191086404049,
}
POINCARE_DOMINANT_0_1 = 0.7999999999019847
FIXED_POINT_0_1 = [
    -0.2127372699346408,
    0.42547453986928224,
    3.2512136530872446,
    -1.0380964417420082,
    0.30568567621249765,
    1.8595638888039674,
]
WALK_DQ1_0_1 = [
    -1.0380964417898157,
    -1.0380964417848868,
    -1.0380964417809426,
    -1.0380964417777856,
    -1.0380964417688758,
    -1.0380964417647423,
    -1.0380964417678282,
    -1.0380964417673044,
    -1.0380964417668785,
    -1.0380964417744056,
]
WALK_PEAK_TORQUE_0_1 = 25.49028111855683  # N m
REPORT_DQ1_0_1 = [
    -1.756867873639628,
    -1.727495643529551,
    -1.7086561265305362,
    -1.696686613171026,
    -1.689135654505241,
    -1.6843925374537567,
    -1.6814208279343679,
    -1.679561859350924,
    -1.67840007685637,
    -1.6776744324495803,
]
REPORT_PERIOD_0_1 = [
    0.27049448811911425,
    0.27748531740247273,
    0.2821105113373015,
    0.28508271999287893,
    0.2869721522102573,
    0.2881650469383148,
    0.28891491365753197,
    0.28938499599085254,
    0.2896791765808455,
    0.28986307744901474,
]
REPORT_PEAK_TORQUE_0_1 = [  # N m
    6716.137619279357,
    6731.214574456339,
    6725.535882023119,
    6721.636608856943,
    6719.148730106371,
    6717.591991516262,
    6716.62290219684,
    6716.02003121552,
    6715.644779117928,
    6715.411040788849,
]
SEED_0_1 = {
    "map_of_claimed": -1.8379459335988995,
    "fixed_point": -1.9332155461152971,
    "slope": 0.8610101432488512,
    "torso_jump": -1.2207000000000003,
    "swing_height_end": -0.007837160482354055,
}
IMPACT_X_MINUS = [-0.25, 0.5, math.pi + 0.25, -1.2, 1.5, 1.2]
IMPACT_0_1 = {
    "x_plus": [
        0.25,
        -0.5,
        2.891592653589793,
        -1.0032422780849153,
        0.4423864208879309,
        0.6219602764228862,
    ],
    "impulse": [-6.374657352049128, 17.876794970505944],
}


def test_shipped_gait_orbit(biped, orbit):
    for name, value in ORBIT_0_1.items():
        assert getattr(orbit, name) == pytest.approx(value, rel=PIN, abs=PIN), name


def test_sample_impact(biped):
    impact = biped.impact_map(IMPACT_X_MINUS)
    np.testing.assert_allclose(impact.x_plus, IMPACT_0_1["x_plus"], rtol=0, atol=PIN)
    np.testing.assert_allclose(impact.impulse, IMPACT_0_1["impulse"], rtol=0, atol=PIN)


def test_ten_steps_on_the_orbit(biped, setup):
    gait, controller, orbit = setup
    walk = biped_pin.simulate(biped, controller, gait.state(gait.theta_plus, orbit.dtheta_plus), 10)
    assert walk.completed
    np.testing.assert_allclose([s.dtheta_minus for s in walk.steps], WALK_DQ1_0_1, rtol=0, atol=PIN)
    assert max(s.peak_torque for s in walk.steps) == pytest.approx(WALK_PEAK_TORQUE_0_1, abs=PIN)


def test_poincare_analysis(biped, controller):
    result = biped_pin.poincare_analysis(biped, controller)
    assert max(abs(result.eigenvalues)) == pytest.approx(POINCARE_DOMINANT_0_1, abs=PIN)
    np.testing.assert_allclose(result.fixed_point, FIXED_POINT_0_1, rtol=0, atol=PIN)


def test_report_ten_steps():
    rep = biped_pin.report_walk()
    steps = rep.walk.steps
    np.testing.assert_allclose([s.dtheta_minus for s in steps], REPORT_DQ1_0_1, rtol=0, atol=PIN)
    np.testing.assert_allclose(
        [s.t[-1] - s.t[0] for s in steps], REPORT_PERIOD_0_1, rtol=0, atol=PIN
    )
    # kN m torques over ms-long transients: pinned relative to their size.
    np.testing.assert_allclose(
        [s.peak_torque for s in steps], REPORT_PEAK_TORQUE_0_1, rtol=PIN, atol=0
    )


def test_seed_gait_analysis():
    sa = biped_pin.analyze_seed_gait()
    assert sa.map_of_claimed == pytest.approx(SEED_0_1["map_of_claimed"], abs=PIN)
    assert sa.orbit.dtheta_minus == pytest.approx(SEED_0_1["fixed_point"], abs=PIN)
    assert sa.orbit.slope == pytest.approx(SEED_0_1["slope"], abs=PIN)
    assert sa.residual.output_jump[1] == pytest.approx(SEED_0_1["torso_jump"], abs=PIN)
    assert sa.residual.swing_height_end == pytest.approx(SEED_0_1["swing_height_end"], abs=PIN)
