"""A running gait in MuJoCo (biped_pin.mujoco.run): the collocated RABBIT running gait run with
soft contact (time constant 0.002 s) under the package's running controller at every tick.

The gait is the shipped running gait (biped_pin.shipped_hybrid_gait("rabbit", "running")).
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

import biped_pin
from biped_pin.exceptions import GaitError, ParameterError, StateError

pytestmark = [pytest.mark.mujoco]

mujoco = pytest.importorskip("mujoco")

from biped_pin.mujoco import (  # noqa: E402  (after the importorskip)
    DEFAULT_CONTACT_TIMECONST,
    MujocoOptions,
    mujoco_run,
    running_options,
)
from biped_pin.mujoco.run import LIFTOFF_HOLD  # noqa: E402
from biped_pin.walking.run_regulation import design_period_update  # noqa: E402
from biped_pin.walking.running import RUN_STATUSES  # noqa: E402

#: The acceptance bounds: steps (the issue's 10, twice), the shortest flight with both feet
#: off the ground [s] and every step's period against the gait's [-].
STEPS = 20
MIN_AIRBORNE = 0.03
PERIOD_BOUND = 0.05
#: With the period update the last half of the run holds the period to this on average [-]
#: (measured: 0.13 %, every step within 2.4 %); without it the soft contact's drift passes
#: this by step 12 [-] (measured: +5.5 %, and +6.7 % by step 20).
HELD = 0.005
DRIFT = 0.03


@pytest.fixture(scope="module")
def biped():
    return biped_pin.rabbit()


@pytest.fixture(scope="module")
def gait(biped):
    """The shipped running gait: the one the guide's MuJoCo figures are about."""
    return biped_pin.shipped_hybrid_gait("rabbit", "running")


@pytest.fixture(scope="module")
def update(biped, gait):
    """The event-based period update designed for the gait (proven stable on the rigid
    model: test_run_regulation.py)."""
    return design_period_update(biped, gait).update


@pytest.fixture(scope="module")
def run(biped, gait, update):
    return mujoco_run(biped, gait, steps=STEPS, update=update)


# ------------------------------------------------------------------------------ the run
@pytest.mark.slow
def test_the_period_update_holds_the_period_that_the_soft_contact_drifts_from(
    biped, gait, run, update
):
    """Without the update the soft contact's energy loss lengthens the steps step after step;
    with it the period returns to the orbit's."""
    periods = run.periods
    assert abs(periods[STEPS // 2 :].mean() - update.target_period) < HELD * update.target_period
    shifts = np.array([s.flight_shift for s in run.finished_steps])
    assert shifts[0] == 0.0 and np.abs(shifts).max() > 0.0  # the posture moved
    assert np.abs(shifts).max() < update.max_shift  # within the bound: the linear regime
    free = mujoco_run(biped, gait, steps=12, model=None)
    assert free.completed, free.message
    assert free.periods[-1] - gait.period > DRIFT * gait.period
    assert all(s.flight_shift == 0.0 for s in free.steps) and free.update is None


@pytest.mark.slow
def test_runs_twenty_steps_each_with_a_flight_near_the_gaits_period(run, gait):
    assert run.options.contact_timeconst == DEFAULT_CONTACT_TIMECONST == 0.002
    assert run.completed, run.message
    steps = run.finished_steps
    assert len(steps) == STEPS
    for s in steps:
        assert s.airborne_time > MIN_AIRBORNE, s
        assert s.flight_time >= s.airborne_time
        assert abs(s.period - gait.period) / gait.period < PERIOD_BOUND, s
        assert math.isclose(s.period, s.stance_time + s.flight_time, rel_tol=1e-12)
        assert s.speed > 0.0
    assert abs(run.period_deviation) < PERIOD_BOUND
    assert run.max_period_deviation < PERIOD_BOUND
    # The legs alternate, and each step starts at the previous touchdown.
    assert [s.stance_leg for s in steps] == [k % 2 for k in range(STEPS)]
    for a, b in itertools.pairwise(steps):
        assert math.isclose(b.start_time, a.start_time + a.period, abs_tol=1e-12)
        assert math.isclose(b.stance_foot_x, a.stance_foot_x + a.step_length, abs_tol=1e-12)


@pytest.mark.slow
def test_samples_show_the_flights(run):
    S = run.samples
    assert S.t.ndim == 1 and np.all(np.diff(S.t) > 0)
    assert S.feet.shape == S.forces.shape == (len(S.t), 2, 2)
    assert set(np.unique(S.domain)) == {0, 1}
    # In stance the stance foot carries the robot (the soft contact flickers off for single
    # ticks at sub-micron penetration: not every sample is loaded).
    loaded = S.forces[np.arange(len(S.t)), S.stance_leg, 1] > 0
    assert loaded[S.domain == 0].mean() > 0.9
    # Between lift-off (and its hold) and touchdown no foot touches the ground.
    for s in run.finished_steps:
        lift = s.start_time + s.stance_time
        inside = (S.t > lift + LIFTOFF_HOLD) & (S.t < s.start_time + s.period)
        assert inside.sum() >= MIN_AIRBORNE / run.options.record_interval
        assert (S.domain[inside] == 1).all()
        assert (S.forces[inside] == 0).all()
        assert (S.feet[inside, :, 1] > 0).all()


@pytest.mark.slow
def test_to_dict_is_json(run):
    d = json.loads(json.dumps(run.to_dict()))
    assert d["status"] == "completed" and d["completed"] is True
    assert len(d["steps"]) == STEPS
    assert d["mean_period"] == pytest.approx(run.mean_period)
    assert "flight_time" in d["steps"][0]
    assert "summary" not in d
    assert "status: completed" in run.summary()


@pytest.mark.slow
def test_a_badly_perturbed_start_is_a_fall_status(biped, gait):
    x0 = np.array(gait.domains[0].x[:, 0], dtype=float)
    n = biped.nq
    x0[n] += 4.0  # the pitch rate [rad/s]: the torso pitches over
    result = mujoco_run(biped, gait, steps=3, x0=x0)
    assert not result.completed
    assert result.status in RUN_STATUSES and result.status != "completed"
    assert result.status in result.message
    assert result.steps  # the unfinished step is kept


# ------------------------------------------------------------------------------ bad input
def test_bad_robot_and_gait_raise(biped):
    with pytest.raises(ParameterError):
        mujoco_run("rabbit", None)
    with pytest.raises(GaitError):
        mujoco_run(biped, "not a gait")


def test_running_options():
    o = running_options()
    assert o.contact_timeconst == DEFAULT_CONTACT_TIMECONST
    assert o.contact_dampratio > 1.0
    assert running_options(mu=0.5).mu == 0.5
    with pytest.raises(ParameterError):
        running_options(no_such_field=1.0)
    with pytest.raises(ParameterError):
        running_options(contact_timeconst=-1.0)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"steps": 0}, ParameterError),
        ({"steps": 2.5}, ParameterError),
        ({"options": "stiff"}, ParameterError),
        ({"x0": np.zeros(3)}, StateError),
        ({"max_stance_time": -1.0}, ParameterError),
        ({"max_flight_time": math.nan}, ParameterError),
        ({"controller": object()}, ParameterError),
        ({"options": MujocoOptions(), "model": object()}, ParameterError),
    ],
)
def test_bad_arguments_raise(biped, gait, kwargs, error):
    with pytest.raises(error):
        mujoco_run(biped, gait, **kwargs)
