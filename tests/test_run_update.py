"""The period update's law (biped_pin.walking.run_update): its arithmetic and its checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

import biped_pin
from biped_pin.exceptions import ParameterError
from biped_pin.walking.run_update import MAX_FLIGHT_SHIFT, PeriodUpdate
from biped_pin.walking.running import simulate_running

ALPHA = np.arange(10.0).reshape(2, 5) / 10


def _update(**changes) -> PeriodUpdate:
    fields = {
        "base_alpha": ALPHA,
        "direction": [3.0, 4.0],
        "target_period": 0.6,
        "integral_gain": 0.04,
        "proportional_gain": 0.1,
    }
    return PeriodUpdate(**{**fields, **changes})


def test_the_shift_moves_only_the_touchdown_coefficients_along_a_unit_direction():
    u = _update()
    assert np.allclose(u.direction, [0.6, 0.8])
    assert u.max_shift == MAX_FLIGHT_SHIFT
    moved = u.flight_alpha(0.05)
    assert np.array_equal(moved[:, :-1], ALPHA[:, :-1])
    assert np.allclose(moved[:, -1] - ALPHA[:, -1], [0.03, 0.04])
    assert np.array_equal(u.flight_alpha(0.0), ALPHA)
    assert np.array_equal(u.base_alpha, ALPHA)  # not mutated
    with pytest.raises(ValueError):
        u.base_alpha[0, 0] = 1.0  # frozen


def test_the_law_is_proportional_integral_on_the_period_error_within_its_bound():
    u = _update()
    z, shift = u.after_step(0.0, 0.61)  # 10 ms too long
    assert z == pytest.approx(-0.04 * 0.01)
    assert shift == pytest.approx(-0.04 * 0.01 - 0.1 * 0.01)
    z2, shift2 = u.after_step(z, 0.6)  # on the period: the integral stays, no proportional part
    assert z2 == pytest.approx(z) and shift2 == pytest.approx(z)
    # a persistent error integrates until the bound, which also stops the integral's wind-up
    z = 0.0
    for _ in range(10_000):
        z, shift = u.after_step(z, 0.7)
    assert z == -MAX_FLIGHT_SHIFT and shift == -MAX_FLIGHT_SHIFT
    z, shift = u.after_step(z, 0.6)
    assert z == -MAX_FLIGHT_SHIFT  # not beyond: one step back on the period starts recovering


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"base_alpha": np.zeros(3)}, "base_alpha"),
        ({"base_alpha": np.full((2, 5), np.nan)}, "base_alpha"),
        ({"direction": [1.0, 0.0, 0.0]}, "direction"),
        ({"direction": [0.0, 0.0]}, "zero"),
        ({"target_period": 0.0}, "target_period"),
        ({"target_period": "long"}, "target_period"),
        ({"integral_gain": -1.0}, "integral_gain"),
        ({"proportional_gain": math.inf}, "proportional_gain"),
        ({"max_shift": 0.0}, "max_shift"),
        ({"max_shift": True}, "max_shift"),
        ({"base_alpha": "ab"}, "base_alpha"),
        ({"base_alpha": [[1.0, 2.0], [3.0]]}, "base_alpha"),
        ({"direction": "xy"}, "direction"),
    ],
)
def test_bad_parameters_are_named(changes, match):
    with pytest.raises(ParameterError, match=match):
        _update(**changes)


def test_numpy_numbers_are_numbers_and_the_dict_rebuilds_the_update():
    u = _update(target_period=np.float32(0.6), integral_gain=np.int64(1))
    assert u.target_period == pytest.approx(0.6) and u.integral_gain == 1.0
    again = PeriodUpdate(**u.to_dict())
    assert np.array_equal(again.base_alpha, u.base_alpha)
    assert np.array_equal(again.direction, u.direction)
    assert again.after_step(0.0, 0.7) == u.after_step(0.0, 0.7)


def test_a_bad_update_is_refused_by_the_simulator():
    robot = biped_pin.rabbit()
    gait = biped_pin.shipped_hybrid_gait("rabbit", "running")
    with pytest.raises(ParameterError, match="PeriodUpdate"):
        simulate_running(robot, gait, steps=1, update="yes")
    with pytest.raises(ParameterError, match="shape"):
        simulate_running(robot, gait, steps=1, update=_update())


def test_at_zero_gain_the_update_changes_nothing():
    """The update's first step is the gait's own, and a zero-gain update never moves: the run
    is the run without it, to the last digit."""
    robot = biped_pin.rabbit()
    gait = biped_pin.shipped_hybrid_gait("rabbit", "running")
    alpha = gait.domains[1].alpha
    idle = PeriodUpdate(alpha, np.ones(alpha.shape[0]), gait.period, 0.0)
    plain = simulate_running(robot, gait, steps=2, record=False)
    updated = simulate_running(robot, gait, steps=2, record=False, update=idle)
    for a, b in zip(plain.steps, updated.steps, strict=True):
        assert np.array_equal(a.touchdown_plus, b.touchdown_plus)
        assert b.flight_shift == 0.0
