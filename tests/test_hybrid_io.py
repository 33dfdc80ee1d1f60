"""Gait files of hybrid gaits (format version 3): round trip, old files, bad fields."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import biped_pin as bp
from biped_pin import RunningController
from biped_pin.exceptions import GaitError
from biped_pin.hzd.collocation import OUTPUT_RATE
from biped_pin.hzd.gait import OutputMap
from biped_pin.hzd.hybrid_gait import DomainGait, HybridGait
from biped_pin.hzd.hybrid_io import (
    hybrid_gait_document,
    load_any_gait,
    load_hybrid_gait,
    save_hybrid_gait,
)


def _gait(robot) -> HybridGait:
    """A running gait's shape with arbitrary numbers (the file format does not judge them)."""
    rng = np.random.default_rng(3)
    omap = OutputMap.of_robot(robot)
    n, m, nu = robot.nq, len(omap.outputs), robot.nu
    stance = DomainGait(
        "stance", "stance", "liftoff", rng.normal(size=(m, 6)), 0.4, -0.2, 0.3,
        np.linspace(0, 0.4, 7), rng.normal(size=(2 * n, 7)), rng.normal(size=(nu, 7)),
        rng.normal(size=(2, 7)),
    )  # fmt: skip
    flight = DomainGait(
        "flight", "flight", "touchdown", rng.normal(size=(m, 5)), 0.06, math.nan, math.nan,
        np.linspace(0, 0.06, 4), rng.normal(size=(2 * n + 4, 4)), rng.normal(size=(nu, 4)),
        np.zeros((2, 4)),
    )  # fmt: skip
    return HybridGait("running", (stance, flight), omap, 0.46, 0.5, 1.087, 1300.0, {"a": 1})


def test_round_trip_keeps_every_field(tmp_path):
    robot = bp.rabbit()
    gait = _gait(robot)
    path = save_hybrid_gait(tmp_path / "run.json", gait, robot)
    back = load_hybrid_gait(path)
    assert back.gait_type == "running"
    assert (back.period, back.step_length, back.speed, back.cost) == (0.46, 0.5, 1.087, 1300.0)
    assert back.flight_time == pytest.approx(0.06)
    assert back.outputs == gait.outputs
    for a, b in zip(gait.domains, back.domains, strict=True):
        assert (a.name, a.kind, a.guard, a.duration) == (b.name, b.kind, b.guard, b.duration)
        for key in ("alpha", "t", "x", "u", "grf"):
            assert np.array_equal(getattr(a, key), getattr(b, key))
    assert math.isnan(back.domains[1].theta_start)
    assert back.metadata["a"] == 1
    assert back.metadata["model"]["name"] == "rabbit"
    assert np.array_equal(back.initial_state, gait.domains[0].x[:, 0])
    assert isinstance(load_any_gait(path), HybridGait)


def test_the_output_rate_is_kept_and_sets_the_controllers_gains(tmp_path):
    """The rate a gait was collocated with travels with it; a file written before the field
    has it in its collocation settings; the running controller's default gains follow it."""
    robot = bp.rabbit()
    gait = dataclasses.replace(_gait(robot), output_rate=20.0)
    path = save_hybrid_gait(tmp_path / "run.json", gait, robot)
    assert load_hybrid_gait(path).output_rate == 20.0
    doc = json.loads(path.read_text())
    del doc["output_rate"]
    doc["metadata"]["settings"] = {"output_rate": 15.0}
    path.write_text(json.dumps(doc))
    assert load_hybrid_gait(path).output_rate == 15.0
    del doc["metadata"]["settings"]
    path.write_text(json.dumps(doc))
    assert load_hybrid_gait(path).output_rate == OUTPUT_RATE
    shipped = bp.shipped_hybrid_gait("rabbit", "running")
    assert shipped.output_rate == shipped.metadata["settings"]["output_rate"] == 10.0
    fast = dataclasses.replace(shipped, output_rate=20.0)
    controller = RunningController(robot, fast)
    assert (controller.kp, controller.kd) == (400.0, 40.0)  # r^2, 2 r
    assert RunningController(robot, fast, kp=9.0).kp == 9.0
    for bad in (0.0, -1.0, math.inf, "10", True):
        with pytest.raises(GaitError, match="output_rate"):
            dataclasses.replace(shipped, output_rate=bad)


def test_old_files_still_load_and_the_bezier_reader_names_the_hybrid_one(tmp_path):
    assert isinstance(load_any_gait(bp.default_gait_path()), bp.BezierGait)
    assert load_any_gait(bp.default_gait_path()).alpha.shape == bp.default_gait().alpha.shape
    robot = bp.rabbit()
    path = save_hybrid_gait(tmp_path / "run.json", _gait(robot), robot)
    with pytest.raises(GaitError, match="load_hybrid_gait"):
        bp.load_gait(path)
    with pytest.raises(GaitError, match="load_gait"):
        load_hybrid_gait(bp.default_gait_path())


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d.pop("domains"), "'domains' is missing"),
        (lambda d: d.update(gait_type="hopping"), "gait_type"),
        (lambda d: d["domains"][0].update(kind="double"), "kind"),
        (lambda d: d["domains"][1].update(guard="never"), "guard"),
        (lambda d: d["domains"][0].update(duration=-1.0), "duration"),
        (lambda d: d["domains"][0].update(bezier_order=3), "bezier_order"),
        (lambda d: d["domains"][0]["points"].update(x=[[1.0]]), "points"),
        (lambda d: d["domains"][0]["points"]["t"].pop(), "same number of columns"),
        (lambda d: d["orbit"].update(period="long"), "period"),
        (lambda d: d["phase"]["coefficients"].update(knee=1.0), "unknown coordinates"),
        (lambda d: d["domains"][0].update(bezier_order=0), "bezier_order must be from"),
        (lambda d: d["domains"][0]["phase"].update(theta_end=-0.2), "must differ"),
        (lambda d: d["domains"][0]["points"]["t"].reverse(), "increase from 0"),
        (lambda d: d["domains"][0]["points"]["t"].__setitem__(1, "x"), "matrix of numbers"),
        (lambda d: d["domains"][0]["points"]["u"].pop(), "rows"),
        (lambda d: d.update(model="rabbit"), "'model' must be dict"),
        (lambda d: d["model"].pop("urdf_sha256"), "urdf_sha256"),
        (lambda d: d["domains"].reverse(), "domains are"),
        (lambda d: d.update(gait_type="walking"), "domains are"),
        (lambda d: d.update(output_rate=-10.0), "'output_rate' must be positive"),
        (lambda d: d.update(output_rate="fast"), "output_rate"),
        (lambda d: d.update(output_rate=None), "output_rate"),
    ],
)
def test_a_bad_field_is_named(tmp_path, change, match):
    robot = bp.rabbit()
    doc = json.loads(json.dumps(hybrid_gait_document(_gait(robot), robot), allow_nan=True))
    change(doc)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(GaitError, match=match):
        load_hybrid_gait(path)


def test_missing_and_broken_files(tmp_path):
    with pytest.raises(GaitError, match="not found"):
        load_hybrid_gait(tmp_path / "none.json")
    (tmp_path / "x.json").write_text("{")
    with pytest.raises(GaitError, match="not valid JSON"):
        load_any_gait(tmp_path / "x.json")
    with pytest.raises(GaitError, match="HybridGait"):
        save_hybrid_gait(tmp_path / "y.json", bp.default_gait(), bp.rabbit())
    with pytest.raises(GaitError, match="folder"):
        save_hybrid_gait(tmp_path / "no" / "y.json", _gait(bp.rabbit()), bp.rabbit())
