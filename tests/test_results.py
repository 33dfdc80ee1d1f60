"""Results people can use: a walk as one time series (arrays, CSV, DataFrame), the results'
``to_dict()`` behind every ``--json``, and one-line reprs."""

from __future__ import annotations

import csv
import json
import sys

import numpy as np
import pytest

import biped_pin
from biped_pin._repr import MAX_ITEMS, MAX_TEXT, compact_repr
from biped_pin.walking.reports import optimization_to_dict, view_to_dict, walk_to_dict

STEPS = 3
#: A repr this long or longer is not "short" (the default ones were tens of kilobytes).
MAX_REPR = 300


@pytest.fixture(scope="module")
def walk(biped, controller, orbit, gait) -> biped_pin.WalkResult:
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    return biped_pin.simulate(biped, controller, x0, steps=STEPS)


@pytest.fixture(scope="module")
def series(walk) -> biped_pin.WalkSeries:
    return walk.series()


# ---------------------------------------------------------------------- the whole-walk arrays
def test_the_series_is_every_step_end_to_end(walk, series):
    """Built here from ``walk.steps`` by hand: every sample of every step, in order."""
    steps = walk.steps
    assert len(steps) == STEPS
    np.testing.assert_array_equal(series.t, np.concatenate([s.t for s in steps]))
    np.testing.assert_array_equal(series.x, np.concatenate([s.x for s in steps]))
    np.testing.assert_array_equal(series.u, np.concatenate([s.u for s in steps]))
    np.testing.assert_array_equal(series.y, np.concatenate([s.y for s in steps]))
    np.testing.assert_array_equal(series.dy, np.concatenate([s.dy for s in steps]))
    np.testing.assert_array_equal(series.grf, np.concatenate([s.grf for s in steps]))
    np.testing.assert_array_equal(series.saturated, np.concatenate([s.saturated for s in steps]))
    counts = [len(s.t) for s in steps]
    np.testing.assert_array_equal(series.step_index, np.repeat([s.index for s in steps], counts))
    np.testing.assert_array_equal(series.stance_leg, np.repeat([0, 1, 0], counts))
    np.testing.assert_array_equal(
        series.stance_foot_x, np.repeat([s.stance_foot_x for s in steps], counts)
    )
    np.testing.assert_array_equal(series.stance_foot_z, np.zeros(sum(counts)))  # flat ground
    assert len(series) == sum(counts)
    n = 3
    np.testing.assert_array_equal(series.q, series.x[:, :n])
    np.testing.assert_array_equal(series.dq, series.x[:, n:])
    assert series.coordinate_names == ("q1", "q2", "q3")
    assert series.input_names == ("q2", "q3") and series.output_names == ("q2", "q3")
    assert series.stance_foot_x[-1] > 0  # the stance foot moves ahead step by step


def test_the_phase_is_the_stance_leg_angle(series):
    """CONVENTIONS.md: for the 3-link biped theta = q1, so dtheta/dt = dq1."""
    np.testing.assert_allclose(series.phase, series.x[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(series.phase_rate, series.x[:, 3], rtol=0, atol=1e-15)
    assert (series.phase_rate < 0).all()  # walking toward +x: q1 decreases


def test_the_phase_of_a_robot_with_knees(rabbit):
    """CONVENTIONS.md: RABBIT's theta = pitch + q1_right + q2_right / 2 - pi."""
    gait = biped_pin.rabbit_gait()
    controller = biped_pin.FeedbackLinearization(rabbit, gait)
    orbit = biped_pin.ZeroDynamics(rabbit, gait).periodic_orbit()
    walk = biped_pin.simulate(rabbit, controller, gait.state(gait.theta_plus, orbit.dtheta_plus), 2)
    assert walk.completed, walk.message
    series = walk.series()
    names = series.coordinate_names
    q = {name: series.q[:, i] for i, name in enumerate(names)}
    dq = {name: series.dq[:, i] for i, name in enumerate(names)}
    theta = q["pitch"] + q["q1_right"] + q["q2_right"] / 2 - np.pi
    np.testing.assert_allclose(series.phase, theta, rtol=0, atol=1e-12)
    rate = dq["pitch"] + dq["q1_right"] + dq["q2_right"] / 2
    np.testing.assert_allclose(series.phase_rate, rate, rtol=0, atol=1e-12)
    assert series.columns()[7:9] == ("pitch [rad]", "q1_right [rad]")
    assert "u_q2_left [N m]" in series.columns()


def test_both_sides_of_each_impact_are_kept_at_one_time(walk, series, gait):
    starts = np.flatnonzero(np.diff(series.step_index)) + 1
    assert len(starts) == STEPS - 1
    for k, row in enumerate(starts):
        before, after = walk.steps[k], walk.steps[k + 1]
        assert series.t[row - 1] == series.t[row] == before.t[-1] == after.t[0]
        np.testing.assert_array_equal(series.x[row - 1], before.x_minus)
        np.testing.assert_array_equal(series.x[row], before.x_plus)
        # the jump: theta from its touchdown value to its start value, legs swapped
        assert series.phase[row - 1] == pytest.approx(gait.theta_minus, abs=1e-6)
        assert series.phase[row] == pytest.approx(gait.theta_plus, abs=1e-6)
    assert (np.diff(series.t) >= 0).all()
    assert (np.diff(series.t) == 0).sum() == STEPS - 1  # no other repeated time


def test_the_series_is_new_read_only_arrays(walk, series):
    before = walk.steps[0].x.copy()
    for name in ("t", "x", "u", "grf", "phase", "step_index", "stance_foot_x"):
        array = getattr(series, name)
        assert not array.flags.writeable, name
        with pytest.raises(ValueError):
            array[0] = 0
    assert not np.shares_memory(series.x, walk.steps[0].x)
    np.testing.assert_array_equal(walk.steps[0].x, before)
    assert walk.series() is not series  # built anew; the walk stores nothing


def test_the_series_of_a_touchdowns_record_holds_each_steps_ends(biped, controller, orbit, gait):
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    walk = biped_pin.simulate(biped, controller, x0, steps=STEPS, record="touchdowns")
    series = walk.series()
    assert len(series) == 2 * STEPS
    np.testing.assert_array_equal(series.step_index, np.repeat(np.arange(STEPS), 2))
    np.testing.assert_array_equal(series.x[1::2], walk.x_minus())


def test_the_series_of_a_walk_that_fell(biped, controller, orbit, gait):
    """A walk that ends early: its steps (the last one unfinished) are the series."""
    x0 = gait.state(gait.theta_plus, 3.0 * orbit.dtheta_plus)
    walk = biped_pin.simulate(biped, controller, x0, steps=STEPS)
    assert not walk.completed
    series = walk.series()
    assert len(series) == sum(len(s.t) for s in walk.steps)
    assert series.t[-1] == walk.steps[-1].t[-1]


# ------------------------------------------------------------------------------------- CSV
def test_csv_round_trip(tmp_path, walk, series):
    path = walk.to_csv(tmp_path / "walk.csv")
    assert path == tmp_path / "walk.csv"
    with open(path, newline="", encoding="utf-8") as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == series.columns()
    assert header[:7] == [
        "step",
        "stance_leg",
        "t [s]",
        "stance_foot_x [m]",
        "stance_foot_z [m]",
        "theta [rad]",
        "dtheta [rad/s]",
    ]
    assert {"q1 [rad]", "dq3 [rad/s]", "u_q2 [N m]", "F_N [N]", "y_q3 [rad]"} <= set(header)
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table, series.table())  # every digit back
    column = {name: table[:, i] for i, name in enumerate(header)}
    np.testing.assert_array_equal(column["t [s]"], series.t)
    np.testing.assert_array_equal(column["dq2 [rad/s]"], series.x[:, 4])
    np.testing.assert_array_equal(column["u_q3 [N m]"], series.u[:, 1])
    np.testing.assert_array_equal(column["F_T [N]"], series.grf[:, 0])
    np.testing.assert_array_equal(column["step"], series.step_index)
    np.testing.assert_array_equal(column["stance_leg"], series.stance_leg)
    assert len(header) == series.table().shape[1] == 7 + 2 * 3 + 2 + 2 * 2 + 2 + 1


def test_csv_is_written_all_or_nothing(tmp_path, series, monkeypatch):
    path = tmp_path / "walk.csv"
    path.write_text("old\n")

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savetxt", broken)
    with pytest.raises(biped_pin.ParameterError, match="disk full"):
        series.to_csv(path)
    assert path.read_text() == "old\n"  # the old file stands, and no temporary file is left
    assert [p.name for p in tmp_path.iterdir()] == ["walk.csv"]


def test_csv_into_a_missing_folder(tmp_path, series):
    with pytest.raises(biped_pin.ParameterError, match="does not exist"):
        series.to_csv(tmp_path / "nowhere" / "walk.csv")
    assert not (tmp_path / "nowhere").exists()


# ------------------------------------------------------------------------------- DataFrame
def test_to_dataframe(walk, series):
    pandas = pytest.importorskip("pandas")
    frame = walk.to_dataframe()
    assert isinstance(frame, pandas.DataFrame)
    assert tuple(frame.columns) == series.columns()
    np.testing.assert_array_equal(frame.to_numpy(dtype=float), series.table())
    assert frame["step"].dtype.kind == "i" and frame["stance_leg"].dtype.kind == "i"
    assert frame["saturated"].dtype == bool
    np.testing.assert_array_equal(frame["theta [rad]"].to_numpy(), series.phase)
    frame.loc[0, "t [s]"] = -1.0  # the frame is the user's: it does not write into the series
    assert series.t[0] == walk.steps[0].t[0]


def test_to_dataframe_without_pandas_names_what_to_install(series, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    with pytest.raises(biped_pin.DependencyError, match="pip install pandas"):
        series.to_dataframe()
    with pytest.raises(ImportError):  # a DependencyError is an ImportError too
        series.to_dataframe()


# ----------------------------------------------------------------------------- to_dict
def test_the_walks_record_is_its_to_dict(walk):
    data = walk.to_dict()
    assert json.loads(json.dumps(data, allow_nan=False)) == data
    assert walk_to_dict(walk) == data
    assert data["status"] == "completed" and len(data["steps"]) == STEPS
    assert data["steps"][2]["period"] == walk.steps[2].period
    assert data["distance"] == walk.distance


def test_the_viewers_record(walk):
    data = view_to_dict(walk, "http://127.0.0.1:7000/static/")
    assert data == {
        "url": "http://127.0.0.1:7000/static/",
        "status": "completed",
        "message": walk.message,
    }


def test_every_cli_json_is_an_api_record():
    """No subcommand builds its JSON fields itself: each ``emit`` is given a result's
    ``to_dict()`` or a record function of :mod:`biped_pin.walking.reports` (plus the files the
    command wrote)."""
    import ast
    from pathlib import Path

    folder = Path(biped_pin.__file__).parent / "cli"
    allowed_keys = {"files", "gait_file"}  # what only the command knows: the files it wrote
    found = []
    for path in sorted(folder.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not (isinstance(node, ast.Call) and ast.unparse(node.func) == "emit"):
                continue
            (arg,) = node.args
            parts = arg.values if isinstance(arg, ast.Dict) else [arg]
            keys = arg.keys if isinstance(arg, ast.Dict) else [None]
            for key, value in zip(keys, parts, strict=True):
                if key is not None:
                    assert ast.literal_eval(key) in allowed_keys, (path.name, ast.unparse(key))
                    continue
                call = ast.unparse(value.func) if isinstance(value, ast.Call) else ""
                assert call.endswith(".to_dict") or call.endswith("_to_dict"), (
                    path.name,
                    ast.unparse(value),
                )
                found.append((path.stem, call))
    assert ("walk", "walk.to_dict") in found and ("walk", "view_to_dict") in found
    assert ("design", "result.to_dict") in found


@pytest.mark.slow
def test_the_optimizations_record_is_its_to_dict(biped):
    result = biped_pin.optimize_gait(biped, biped_pin.GaitProblem(max_iterations=3))
    data = result.to_dict()
    assert json.loads(json.dumps(data, allow_nan=False)) == data
    assert optimization_to_dict(result) == data
    assert data["iterations"] == result.iterations
    text = repr(result)
    assert "\n" not in text and len(text) < MAX_REPR


# ------------------------------------------------------------------------------- reprs
def _is_short(text: str) -> bool:
    return "\n" not in text and len(text) < MAX_REPR


def test_results_have_one_line_reprs(biped, controller, orbit, gait, walk, series):
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    batch = biped_pin.simulate_batch(
        biped, controller, np.array([x0, x0]), steps=2, backend="scipy"
    )  # not the compiled backend: compiling its kernels takes minutes
    kicks = np.zeros((2, 6))
    kicks[:, 3] = (0.05, -0.05)
    study = biped_pin.kick_study(biped, controller, kicks, steps=2)
    results = {
        "walk": walk,
        "step": walk.steps[0],
        "series": series,
        "impact": walk.steps[0].impact,
        "batch": batch,
        "poincare": biped_pin.poincare_analysis(biped, controller),
        "portrait": biped_pin.phase_portrait(walk, gait),
        "gait": gait,
        "orbit": orbit,
        "kick study": study,
        "trial": study.trials[0],
        "seed": biped_pin.analyze_seed_gait(biped),
        "report walk": biped_pin.report_walk(biped, steps=2),
        "control": controller.control(x0),
        "stance dynamics": biped.stance_dynamics(x0[:3], x0[3:]),
    }
    for name, result in results.items():
        text = repr(result)
        assert _is_short(text), f"{name}: {len(text)} characters, {text.count(chr(10))} lines"
        assert text.startswith(type(result).__name__ + "("), name
    assert "steps=2" in repr(batch) and "completed=2" in repr(batch)
    assert "index=0" in repr(walk.steps[0]) and "t=<array 51>" in repr(walk.steps[0])
    assert "spectral_radius=" in repr(results["poincare"])


def test_compact_repr_rules():
    from dataclasses import dataclass, field

    @dataclass(frozen=True)
    class Record:
        big: np.ndarray
        small: np.ndarray
        text: str
        many: tuple
        few: tuple
        status: biped_pin.WalkStatus
        number: float
        hidden: np.ndarray = field(default=None, repr=False)

    record = Record(
        big=np.zeros((51, 6)),
        small=np.array([1.5, -2.0]),
        text="x" * (2 * MAX_TEXT),
        many=tuple(range(MAX_ITEMS + 1)),
        few=(1, "a"),
        status=biped_pin.WalkStatus.FELL,
        number=1 / 3,
        hidden=np.zeros(1000),
    )
    text = compact_repr(record)
    assert text.startswith("Record(big=<array 51x6>, small=[1.5, -2], text='xxx")
    assert "text='" + "x" * (MAX_TEXT - 3) + "...'," in text  # cut to MAX_TEXT characters
    assert f"many=<{MAX_ITEMS + 1} items>" in text and "few=(1, 'a')" in text
    assert "status='fell'" in text and "number=0.333333" in text and "hidden" not in text
    assert compact_repr(record, "number", n=3) == "Record(number=0.333333, n=3)"
