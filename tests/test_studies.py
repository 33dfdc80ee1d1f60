"""Terrain and torque-limit studies: each trial is the walk a direct simulate gives, and the
reported thresholds follow from the trials."""

from __future__ import annotations

import math

import numpy as np
import pytest

import biped_pin
from biped_pin import FeedbackLinearization, Ledge, Slope, simulate


@pytest.fixture(scope="module")
def setup():
    biped, gait = biped_pin.ThreeLinkBiped(), biped_pin.default_gait()
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    return biped, FeedbackLinearization(biped, gait), orbit, x0


def test_each_terrain_trial_is_the_direct_walk(setup):
    biped, fl, _, x0 = setup
    terrains = [Slope(math.radians(-1.0)), Slope(math.radians(2.0))]
    study = biped_pin.terrain_study(biped, fl, terrains, steps=4, workers=2)
    for terrain, trial in zip(terrains, study.trials, strict=True):
        walk = simulate(biped, fl, x0, 4, terrain=terrain)
        assert trial.status == walk.status.value
        np.testing.assert_array_equal(
            trial.dtheta_minus, [s.dtheta_minus for s in walk.finished_steps]
        )
    assert study.survived.tolist() == [True, False]


def test_the_largest_ledge_is_the_last_height_before_the_first_failure(setup):
    biped, fl, orbit, x0 = setup
    heights = [0.004, 0.006, 0.007, 0.012]
    result = biped_pin.largest_ledge(biped, fl, "down", heights, steps=6, workers=1)
    direct = [simulate(biped, fl, x0, 6, terrain=Ledge(result.at, -h)).completed for h in heights]
    assert [t.survived for t in result.trials] == direct
    first = direct.index(False) if False in direct else None
    assert result.largest == (heights[first - 1] if first else heights[-1])
    assert result.at == pytest.approx(2.5 * orbit.step_length)


def test_the_torque_limit_study_rebuilds_the_limited_controller(setup):
    biped, fl, orbit, x0 = setup
    limits = orbit.peak_torque * np.array([0.9, 0.2])
    study = biped_pin.torque_limit_study(biped, fl, limits, steps=5, workers=1)
    for u, trial in zip(study.limits, study.trials, strict=True):
        walk = simulate(biped, FeedbackLinearization(biped, fl.gait, u_max=u), x0, 5)
        assert trial.status == walk.status.value
    assert study.smallest == pytest.approx(0.9 * orbit.peak_torque)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda b, c: biped_pin.largest_ledge(b, c, "sideways"), "direction"),
        (lambda b, c: biped_pin.largest_ledge(b, c, "up", [0.01, 0.005]), "increase"),
        (lambda b, c: biped_pin.terrain_study(b, c, ["flat"]), "Terrain objects"),
        (lambda b, c: biped_pin.torque_limit_study(b, c, [-1.0]), "positive torques"),
    ],
)
def test_bad_study_arguments_are_refused(setup, call, match):
    biped, fl, _, _ = setup
    with pytest.raises(biped_pin.ParameterError, match=match):
        call(biped, fl)
