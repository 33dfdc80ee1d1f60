"""Robustness studies: parallel runs equal serial ones and direct simulations."""

from __future__ import annotations

import numpy as np
import pytest

import biped_pin

KICKS = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, -0.1, 0.0, 0.0],
        [0.0, -0.02, -0.05, -0.05, 0.3, -0.3],
        [0.0, 0.0, 0.0, 0.3, 0.0, 0.0],  # too slow: the robot falls back
    ]
)


def test_kicks_parallel_equals_serial_and_direct(biped, setup):
    gait, controller, orbit = setup
    seen = []
    par = biped_pin.kick_study(
        biped, controller, KICKS, steps=12, workers=2, progress=lambda k, n: seen.append((k, n))
    )
    ser = biped_pin.kick_study(biped, controller, KICKS, steps=12, workers=1)
    assert sorted(seen) == [(k, 4) for k in range(1, 5)]
    for a, b in zip(par.trials, ser.trials, strict=True):
        assert a.status == b.status
        np.testing.assert_array_equal(a.dtheta_minus, b.dtheta_minus)
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    direct = biped_pin.simulate(biped, controller, x0 + KICKS[2], steps=12)
    expected = [s.dtheta_minus for s in direct.finished_steps]
    np.testing.assert_array_equal(par.trials[2].dtheta_minus, expected)


def test_kick_outcomes(biped, setup):
    _, controller, orbit = setup
    study = biped_pin.kick_study(biped, controller, KICKS, steps=15, workers=2)
    unkicked, small, mixed, slow = study.trials
    assert unkicked.survived and unkicked.converged and unkicked.final_error < 1e-8
    for trial in (small, mixed):
        assert trial.survived and trial.converged
        # The touchdown-rate error shrinks by the zero dynamics' slope per step.
        assert trial.rate == pytest.approx(orbit.slope, abs=0.02)
    assert not slow.survived and slow.steps_completed < 15
    np.testing.assert_array_equal(study.steps_to_failure, [15, 15, 15, slow.steps_completed])
    assert study.survival_rate == pytest.approx(0.75)


def test_model_mismatch(biped, setup):
    gait, controller, orbit = setup
    variants = {
        "nominal": biped_pin.BipedParameters(),
        "heavy torso": biped_pin.BipedParameters(torso_mass=12.0),
    }
    study = biped_pin.mismatch_study(biped, controller, variants, steps=25, workers=2)
    nominal, heavy = study.trials
    assert nominal.survived and nominal.dtheta_minus[-1] == pytest.approx(
        orbit.dtheta_minus, abs=1e-8
    )
    assert heavy.survived and heavy.converged
    assert abs(heavy.dtheta_minus[-1] - orbit.dtheta_minus) > 1e-2  # a different cycle
    # The worker's walk is the direct one: the variant robot under the design-model controller.
    robot = biped_pin.ThreeLinkBiped.from_parameters(variants["heavy torso"])
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    direct = biped_pin.simulate(robot, controller, x0, steps=25)
    np.testing.assert_array_equal(
        heavy.dtheta_minus, [s.dtheta_minus for s in direct.finished_steps]
    )


def test_basin_grid(biped, setup):
    _, controller, _ = setup
    calls = []
    basin = biped_pin.basin_of_attraction(
        biped,
        controller,
        axes=("dq1", "q3"),
        ranges=((-0.2, 0.4), (-0.1, 0.1)),
        points=(3, 3),
        steps=8,
        workers=2,
        progress=lambda k, n: calls.append(n),
    )
    assert basin.survived.shape == basin.converged.shape == (3, 3)
    assert len(calls) == 9
    assert basin.converged[1, 1] or basin.values[0][1] != 0.0
    # dq1 offset +0.4 rad/s (much slower) falls back, -0.2 survives.
    assert not basin.survived[1, 2] and basin.survived[1, 0]
    assert 0.0 < basin.fraction_converged < 1.0


@pytest.mark.parametrize(
    "call",
    [
        lambda b, c: biped_pin.kick_study(b, c, np.zeros((2, 5))),
        lambda b, c: biped_pin.kick_study(b, c, np.zeros((1, 6)), steps=1),
        lambda b, c: biped_pin.kick_study(b, c, np.zeros((1, 6)), workers=0),
        lambda b, c: biped_pin.basin_of_attraction(b, c, axes=("dq1", "dq1")),
        lambda b, c: biped_pin.basin_of_attraction(b, c, axes=("x", "q3")),
        lambda b, c: biped_pin.mismatch_study(b, c, [1.0]),
    ],
)
def test_bad_input_raises(biped, setup, call):
    _, controller, _ = setup
    with pytest.raises(biped_pin.ParameterError):
        call(biped, controller)


@pytest.mark.parametrize(
    "call",
    [
        lambda b, c: biped_pin.kick_study(b, c, np.zeros((1000, 6)), steps=10_000),
        lambda b, c: biped_pin.terrain_study(b, c, [biped_pin.Flat()] * 100, steps=100_000),
        lambda b, c: biped_pin.torque_limit_study(b, c, np.linspace(1, 50, 60), steps=100_000),
        lambda b, c: biped_pin.analyze(b, c, steps=1_000, basin_points=100),
    ],
    ids=["kicks", "terrains", "torque limits", "analyze"],
)
def test_work_is_bounded_as_a_product_before_any_walk(biped, setup, call, monkeypatch):
    """The class: walks and steps each within their bound, their product not: refused before
    the first walk (a walk would fail this test)."""
    from biped_pin.walking import robustness

    _, controller, _ = setup

    def no_walk(*args, **kwargs):
        raise AssertionError("a walk started")

    monkeypatch.setattr(robustness, "simulate", no_walk)
    monkeypatch.setattr(biped_pin, "simulate", no_walk)
    with pytest.raises(biped_pin.ParameterError, match="walk-steps"):
        call(biped, controller)


def test_a_batch_is_bounded_as_a_product(biped, setup):
    from biped_pin.walking.batch import MAX_BATCH_WALK_STEPS, simulate_batch

    _, controller, _ = setup
    starts = np.zeros((MAX_BATCH_WALK_STEPS // 1000 + 1, 6))
    with pytest.raises(biped_pin.ParameterError, match="walk-steps"):
        simulate_batch(biped, controller, starts, 1000, backend="scipy")
