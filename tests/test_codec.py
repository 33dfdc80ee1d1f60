"""biped_pin.codec: the package's one JSON codec, and the results' to_dict() through it."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import biped_pin
from biped_pin.codec import dumps, to_json
from biped_pin.walking.reports import optimization_to_dict, robot_to_dict, walk_to_dict


def _strict_round_trip(data):
    text = json.dumps(data, allow_nan=False)
    assert json.loads(text) == data
    return data


def test_to_json_rules():
    value = {
        1: (np.float64(1.5), np.int64(2), np.bool_(True), math.nan, -math.inf),
        "a": np.array([[1.0, np.nan], [3.0, 4.0]]),
        "z": complex(1.0, -2.0),
        "n": None,
        "s": "text",
        "b": False,
    }
    out = to_json(value)
    assert out == {
        "1": [1.5, 2, True, None, None],
        "a": [[1.0, None], [3.0, 4.0]],
        "z": [1.0, -2.0],
        "n": None,
        "s": "text",
        "b": False,
    }
    assert type(out["1"][1]) is int and type(out["1"][2]) is bool
    assert math.isnan(value[1][3])  # the input is not changed
    assert json.loads(dumps(value)) == out


def test_to_json_refuses_what_it_cannot_write():
    with pytest.raises(TypeError, match="object"):
        to_json({"bad": object()})


def test_dumps_is_strict_json_with_an_indent():
    assert dumps([math.nan, 1], indent=None) == "[null, 1]"
    assert dumps({"a": 1}) == '{\n  "a": 1\n}'


def test_gait_files_go_through_the_codec(tmp_path, biped, gait):
    path = biped_pin.save_gait(tmp_path / "g.json", gait.with_metadata(w=np.float32(0.5)), biped)
    loaded = json.loads(path.read_text())
    assert loaded["metadata"]["w"] == 0.5


def test_records_of_the_walk_the_model_and_the_poincare_map(biped, controller, orbit, gait):
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    walk = biped_pin.simulate(biped, controller, x0, steps=2)
    data = _strict_round_trip(walk_to_dict(walk))
    assert data["status"] == "completed" and len(data["steps"]) == 2
    assert data["steps"][1]["period"] == walk.steps[1].period
    q = biped.standing_configuration(-0.1)
    x_minus = np.r_[q, np.zeros(biped.nq)]
    info = _strict_round_trip(robot_to_dict(biped, q, np.zeros(biped.nq), x_minus))
    assert info["model"]["params"]["torso_mass"] == biped.params.torso_mass
    assert np.asarray(info["mass_matrix"]).shape == (biped.nq, biped.nq)
    poincare = biped_pin.poincare_analysis(biped, controller)
    p = _strict_round_trip(poincare.to_dict())
    assert p["spectral_radius"] == poincare.spectral_radius
    assert p["eigenvalues"] == [[e.real, e.imag] for e in poincare.eigenvalues]


def test_seed_records(biped):
    analysis = biped_pin.analyze_seed_gait(biped)
    data = _strict_round_trip(analysis.to_dict())
    assert data["claimed_dq1_minus"] == analysis.claimed_dq1_minus
    assert data["violated_constraints"] == [c.name for c in analysis.violated()]
    rep = biped_pin.report_walk(biped, steps=2)
    walk = _strict_round_trip(rep.to_dict())
    assert len(walk["walk"]["steps"]) == 2
    assert walk["physical_walk"]["status"] == rep.physical_walk.status.value


def test_optimization_record(biped):
    problem = biped_pin.GaitProblem(max_iterations=3)
    result = biped_pin.optimize_gait(biped, problem)
    data = _strict_round_trip(optimization_to_dict(result))
    assert data["success"] == result.success
    assert data["solver"] == problem.solver
    assert [c["name"] for c in data["constraints"]] == [c.name for c in result.constraints]
