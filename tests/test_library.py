"""Gait libraries: continuation, verification by simulation, the file, the speed change."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import biped_pin
from biped_pin.walking.library import speed_grid

SPEEDS = (0.45, 0.5, 0.55)  # m/s, around the 3-link's free optimum (about 0.50 m/s)
STEPS = 10
#: The optimum sits on the edge of the speed band; the walk's speed is an integration
#: (rtol 1e-9) of what the optimizer computes by quadrature: they may differ by this [m/s].
MEASUREMENT = 1e-8


@pytest.fixture(scope="module")
def library(biped):
    return biped_pin.build_library(biped, SPEEDS, steps=STEPS, workers=2)


def test_every_speed_is_verified(library):
    assert [e.target_speed for e in library.entries] == list(SPEEDS)
    assert all(e.success for e in library.entries), library.summary()
    np.testing.assert_array_equal(library.verified_speeds, SPEEDS)


def test_the_simulated_walk_goes_at_the_target_speed(biped, library):
    tol = library.problem.speed_tolerance
    for e in library.entries:
        # Measured here, from a walk of our own on the entry's gait (not the library's figures).
        controller = biped_pin.FeedbackLinearization(biped, e.gait)
        orbit = biped_pin.ZeroDynamics(biped, e.gait).periodic_orbit()
        walk = biped_pin.simulate(
            biped, controller, e.gait.state(e.gait.theta_plus, orbit.dtheta_plus), steps=6
        )
        assert walk.completed
        speeds = [s.step_length / s.period for s in walk.finished_steps]
        assert abs(walk.average_speed - e.target_speed) <= tol + MEASUREMENT
        assert np.ptp(speeds) < 1e-8  # on the orbit: every step alike
        assert walk.average_speed == pytest.approx(e.measured_speed, abs=1e-9)


def test_the_entries_figures_are_the_walks(biped, library):
    for e in library.entries:
        limits = biped.effort_limits()
        assert all(0 < p <= u for p, u in zip(e.peak_torque, limits, strict=True))
        assert len(e.peak_torque) == biped.nu
        assert 0 < e.stability_margin < 1
        assert 0 < e.spectral_radius < 1
        assert e.checks["invariance_residual"] < 1e-10
        assert e.checks["max_friction_ratio"] <= library.problem.mu
        assert e.checks["status"] == "completed"
        # Period and step length from the zero dynamics agree with the walk's speed.
        assert e.step_length / e.period == pytest.approx(e.measured_speed, abs=1e-8)


def test_faster_gaits_take_shorter_steps_in_time(library):
    periods = [e.period for e in library.entries]
    assert periods == sorted(periods, reverse=True)


def test_a_start_at_a_gaits_own_vector_returns_it(biped, library):
    e = library.entries[1]
    cold = biped_pin.solve_gait(biped, biped_pin.GaitProblem(target_speed=e.target_speed))
    problem = biped_pin.GaitProblem(target_speed=e.target_speed, start=e.x)
    result = biped_pin.optimize_gait(biped, problem)
    assert result.success
    np.testing.assert_allclose(result.x, e.x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(result.gait.alpha, e.gait.alpha, atol=1e-6)
    assert result.iterations <= cold.iterations
    # IPOPT's own end state (primal and multipliers) as the start: back in a few iterations.
    again = biped_pin.solve_gait(biped, problem, warm_start=result.warm_start)
    assert again.designed and again.iterations <= 5
    np.testing.assert_allclose(again.x, result.x, rtol=0, atol=1e-8)


def test_the_decision_vector_is_theta_interior_and_touchdown_outputs(biped, library):
    """[theta-, interior coefficients row-major, touchdown outputs but the solved one]."""
    e = library.entries[0]
    g = e.gait
    design = biped_pin.GaitDesign(biped, biped_pin.GaitProblem())
    M = g.order
    last = np.delete(g.alpha[:, M], design.k)
    x = np.r_[g.theta_minus, g.alpha[:, 2:M].ravel(), last]
    np.testing.assert_allclose(x, e.x, atol=1e-12)
    np.testing.assert_allclose(design.decode(x).alpha, g.alpha, atol=1e-12)


def test_gait_for_takes_the_nearest_verified_speed(library):
    assert library.gait_for(0.47).theta_minus == library.entries[0].gait.theta_minus
    assert library.gait_for(0.48).theta_minus == library.entries[1].gait.theta_minus
    assert library.gait_for(5.0).theta_minus == library.entries[2].gait.theta_minus
    with pytest.raises(biped_pin.ParameterError):
        library.gait_for(math.nan)


@pytest.fixture(scope="module")
def mixed(biped):
    """A library with a speed the 3-link biped cannot walk (5 m/s)."""
    problem = biped_pin.GaitProblem(max_iterations=30)
    return biped_pin.build_library(biped, [0.5, 5.0], problem, steps=3, workers=1)


@pytest.mark.slow
def test_an_infeasible_speed_is_an_entry_not_an_error(mixed):
    lib = mixed
    slow, fast = lib.entries
    assert slow.success
    assert not fast.success and not fast.optimized and fast.message
    assert lib.gait_for(5.0) is slow.gait
    assert "no" in lib.table().splitlines()[3]


def test_save_and_load_round_trip(biped, library, tmp_path):
    path = biped_pin.save_library(library, tmp_path / "lib.json")
    loaded = biped_pin.load_library(path, biped)
    assert loaded.to_document() == library.to_document()
    for a, b in zip(library.entries, loaded.entries, strict=True):
        np.testing.assert_array_equal(a.gait.alpha, b.gait.alpha)
        assert a == b
    # Every gait inside is a gait document of its own.
    doc = json.loads(path.read_text())
    (tmp_path / "g.json").write_text(json.dumps(doc["entries"][0]["gait"]))
    gait = biped_pin.load_gait(tmp_path / "g.json")
    np.testing.assert_array_equal(gait.alpha, library.entries[0].gait.alpha)
    assert biped_pin.robot_mismatch(gait, biped) is None


def _write(tmp_path, doc):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
    return path


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: "{not json", "not valid JSON"),
        (lambda d: [], "top level"),
        (lambda d: {**d, "format": "x"}, "format"),
        (lambda d: {**d, "format_version": 99}, "format_version"),
        (lambda d: {**d, "robot": 3}, "robot"),
        (lambda d: {**d, "problem": {"order": 1}}, "problem"),
        (lambda d: {**d, "problem": {"colour": 1}}, "unknown"),
        (lambda d: {**d, "entries": {}}, "entries"),
        (lambda d: {**d, "verification_steps": "x"}, "verification_steps"),
        (lambda d: {**d, "entries": [{**d["entries"][0], "target_speed": -1}]}, "target_speed"),
        (lambda d: {**d, "entries": [{**d["entries"][0], "verified": "yes"}]}, "verified"),
        (lambda d: {**d, "entries": [{**d["entries"][0], "gait": {"a": 1}}]}, "gait"),
        (lambda d: {**d, "entries": [{**d["entries"][0], "gait": None}]}, "needs its 'gait'"),
        (lambda d: {**d, "entries": d["entries"][::-1]}, "increase"),
    ],
)
def test_malformed_files_are_gait_errors(library, tmp_path, edit, match):
    path = _write(tmp_path, edit(library.to_document()))
    with pytest.raises(biped_pin.GaitError, match=match):
        biped_pin.load_library(path)


def test_a_missing_file_and_another_robot_are_gait_errors(library, rabbit, tmp_path):
    with pytest.raises(biped_pin.GaitError, match="not found"):
        biped_pin.load_library(tmp_path / "none.json")
    path = biped_pin.save_library(library, tmp_path / "lib.json")
    with pytest.raises(biped_pin.GaitError, match="another URDF"):
        biped_pin.load_library(path, rabbit)
    assert biped_pin.library_mismatch(library, rabbit) is not None


def test_speeding_up_settles_at_the_new_speed(biped, library):
    schedule = [(0.45, 4), (0.55, 30)]
    walk = biped_pin.walk_speed_schedule(biped, library, schedule)
    assert walk.completed, walk.message
    assert len(walk.steps) == 34
    assert walk.segment == (0,) * 4 + (1,) * 30
    assert walk.target_speed[0] == 0.45 and walk.target_speed[-1] == 0.55
    t = np.concatenate([s.t for s in walk.steps])
    assert np.all(np.diff(t) >= 0)  # one clock across the gait switch
    # Speeds measured from the simulated steps.
    speeds = walk.step_speeds
    tol = library.problem.speed_tolerance
    assert abs(speeds[:4].mean() - 0.45) <= tol + MEASUREMENT  # on the first orbit
    assert abs(speeds[-1] - 0.55) < 0.002  # settled near the new gait's speed
    assert abs(speeds[-1] - 0.55) < abs(speeds[5] - 0.55)  # and getting there
    feet = [s.stance_foot_x for s in walk.steps]
    assert np.all(np.diff(feet) > 0)  # the feet move forward, also across the switch


def test_bad_schedules_and_speeds_are_parameter_errors(biped, library):
    for schedule in ([], [(0.5,)], [(0.5, 0)], [(-1.0, 3)], [(0.5, 2.5)], "fast"):
        with pytest.raises(biped_pin.ParameterError):
            biped_pin.walk_speed_schedule(biped, library, schedule)
    for speeds in ([], [0.0], [math.inf], ["a"], np.linspace(0.1, 1.0, 300)):
        with pytest.raises(biped_pin.ParameterError):
            biped_pin.build_library(biped, speeds)
    with pytest.raises(biped_pin.ParameterError):
        biped_pin.build_library(biped, [0.5], scheduler="udp://x:1")
    with pytest.raises(biped_pin.ParameterError):
        biped_pin.build_library(biped, [0.5], steps=1)


def test_speed_grid():
    np.testing.assert_allclose(speed_grid(0.3, 0.7, 0.1), [0.3, 0.4, 0.5, 0.6, 0.7])
    np.testing.assert_allclose(speed_grid(0.5, 0.5, 0.1), [0.5])
    for args in ((0.5, 0.4, 0.1), (0.1, 0.5, 0.0), (0.0, 0.5, 0.1), (0.001, 10.0, 0.001)):
        with pytest.raises(biped_pin.ParameterError):
            speed_grid(*args)


def test_the_library_figure_marks_failed_speeds(mixed):
    from biped_pin.views.plots import plot_library

    fig = plot_library(mixed)
    assert len(fig.axes) == 8
    *panels, active = fig.axes
    # The last panel marks the verified speed's active constraints (one dot per constraint).
    assert {float(x) for line in active.get_lines() for x in line.get_xdata()} == {0.5}
    labels = [t.get_text() for t in active.get_yticklabels()]
    assert any("speed" in name for name in labels), labels
    for ax in panels:
        failed = [line for line in ax.get_lines() if line.get_label() == "failed"]
        assert len(failed) == 1 and list(failed[0].get_xdata()) == [5.0]
        verified = [line for line in ax.get_lines() if line.get_label() == "verified"]
        assert all(list(line.get_xdata()) == [0.5] for line in verified)
