"""analyze(): the API behind ``biped-pin analyze``, its Analysis and to_dict() through JSON."""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import sys

import numpy as np
import pytest

import biped_pin
from biped_pin.cli import main
from biped_pin.walking.analysis import KICK_FRACTIONS

STEPS = 4  # steps per kick and basin walk: short walks
POINTS = 2  # a 2 x 2 basin


@pytest.fixture(scope="module")
def analysis(biped, controller) -> biped_pin.Analysis:
    return biped_pin.analyze(biped, controller, steps=STEPS, basin_points=POINTS, workers=1)


def _cli(capsys, tmp_path, *extra: str) -> tuple[int, str]:
    argv = ["analyze", "--steps", str(STEPS), "--basin-points", str(POINTS), "--workers", "1"]
    code = main([*argv, "--out", str(tmp_path), *extra])
    out, _ = capsys.readouterr()
    return code, out


def test_analysis_holds_the_zero_dynamics_and_the_full_order_eigenvalues(analysis, orbit):
    assert dataclasses.is_dataclass(analysis)
    with pytest.raises(dataclasses.FrozenInstanceError):
        analysis.basin = None  # type: ignore[misc]
    assert analysis.stable and analysis.verdict == "stable"
    assert analysis.restricted_slope == orbit.slope
    # The full-order map's largest eigenvalue is the zero dynamics' slope (HZD).
    assert np.abs(analysis.eigenvalues).max() == pytest.approx(abs(orbit.slope), abs=1e-5)
    assert analysis.kick_fractions == KICK_FRACTIONS
    assert len(analysis.kicks.trials) == len(KICK_FRACTIONS)
    assert analysis.basin.converged.shape == (POINTS, POINTS)
    assert analysis.newton.converged  # Newton from 10 % off reaches the same fixed point
    np.testing.assert_allclose(
        analysis.newton.fixed_point, analysis.poincare.fixed_point, rtol=0, atol=1e-8
    )


def test_to_dict_round_trips_through_strict_json(analysis):
    data = analysis.to_dict()
    text = json.dumps(data, allow_nan=False)  # strict JSON: no NaN, no arrays, no tuples
    assert json.loads(text) == data
    assert data["verdict"] == "stable"
    assert data["restricted"]["slope"] == analysis.orbit.slope
    moduli = [abs(complex(re_, im)) for re_, im in data["poincare"]["eigenvalues"]]
    assert moduli == [abs(e) for e in analysis.eigenvalues]
    assert [k["velocity_fraction"] for k in data["kicks"]] == list(KICK_FRACTIONS)
    assert data["basin"]["fraction_converged"] == analysis.basin.fraction_converged


def test_the_cli_prints_the_api_result(capsys, tmp_path, analysis):
    """The CLI only wraps analyze(): its --json is to_dict() plus the figures' files, its text
    the summary plus the files written."""
    code, out = _cli(capsys, tmp_path, "--json")
    assert code == 0
    data = json.loads(out)
    files = data.pop("files")
    assert files == {
        "poincare": str(tmp_path / "poincare.png"),
        "basin": str(tmp_path / "basin.png"),
    }
    assert data == analysis.to_dict()
    code, out = _cli(capsys, tmp_path)
    assert code == 0
    lines = out.splitlines()
    assert "\n".join(lines[: -len(files)]) == analysis.summary()
    assert lines[-len(files) :] == [f"wrote {k}: {v}" for k, v in files.items()]


def test_a_gait_without_an_orbit_gives_the_maps_only(biped, gait):
    alpha = gait.alpha.copy()
    alpha[1] += 0.3  # the torso 0.3 rad further forward: no forward orbit (dtheta-^2 < 0)
    leaning = biped_pin.BezierGait(alpha, gait.theta_plus, gait.theta_minus, outputs=gait.outputs)
    fl = biped_pin.FeedbackLinearization(biped, leaning)
    result = biped_pin.analyze(biped, fl, steps=STEPS, basin_points=POINTS, workers=1)
    assert not result.orbit.exists
    assert result.kicks is None and result.basin is None
    assert result.newton is result.poincare
    assert math.isnan(result.restricted_slope)
    data = result.to_dict()
    assert json.loads(json.dumps(data, allow_nan=False)) == data
    assert data["restricted"]["exists"] is False and data["kicks"] is None
    assert "no orbit" in result.summary()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"basin_points": -1}, "basin_points"),
        ({"basin_points": 1000}, "at most"),
        ({"steps": 1}, "steps"),
        ({"guard": "sideways"}, "guard"),
        ({"backend": "gpu"}, "backend"),
        ({"workers": 0}, "workers"),
        ({"run": biped_pin.RunOptions(workers=1), "workers": 1}, "not both"),
        ({"run": {"workers": 1}}, "RunOptions"),
    ],
)
def test_bad_arguments_are_parameter_errors(biped, controller, kwargs, match):
    with pytest.raises(biped_pin.ParameterError, match=match):
        biped_pin.analyze(biped, controller, **kwargs)


def test_bad_robot_or_controller(biped, controller):
    with pytest.raises(biped_pin.ParameterError, match="biped"):
        biped_pin.analyze("robot", controller)  # type: ignore[arg-type]
    with pytest.raises(biped_pin.ParameterError, match="controller"):
        biped_pin.analyze(biped, "fl")  # type: ignore[arg-type]


def test_analyze_says_each_stage_and_counts_its_walks(biped, controller, caplog):
    """Five stages (orbit, Poincare, kicks, basin, Newton), and the kicks' and the basin's
    walks counted up to how many there are."""
    with caplog.at_level(logging.INFO, logger="biped_pin.progress"):
        biped_pin.analyze(biped, controller, steps=STEPS, basin_points=POINTS, workers=1)
    lines = [r.getMessage() for r in caplog.records if r.name == "biped_pin.progress"]
    stages = [line for line in lines if line.startswith("analyze ")]
    assert [line.split(":")[0] for line in stages] == [f"analyze {k}/5" for k in range(1, 6)]
    assert f"analyze: kicks: {len(KICK_FRACTIONS)}/{len(KICK_FRACTIONS)} walks done" in lines
    assert f"analyze: basin: {POINTS**2}/{POINTS**2} walks done" in lines


@pytest.mark.slow
@pytest.mark.parametrize("quiet", [False, True])
def test_the_cli_shows_the_stages_on_a_terminal_unless_quiet(monkeypatch, capsys, tmp_path, quiet):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    argv = ["analyze", "--steps", str(STEPS), "--basin-points", "0", "--workers", "1"]
    code = main([*argv, "--out", str(tmp_path), *(["--quiet"] if quiet else [])])
    err = capsys.readouterr().err
    assert code == 0
    # On a terminal each line first clears the line (a progress bar may be drawn there).
    lines = [line.removeprefix("\x1b[K") for line in err.splitlines()]  # "\r" splits too
    said = [line for line in lines if line.startswith("biped-pin: analyze")]
    if quiet:
        assert said == []
    else:
        assert said[0].startswith("biped-pin: analyze 1/4: the restricted Poincare map")
        assert "biped-pin: analyze: the figures" in said
