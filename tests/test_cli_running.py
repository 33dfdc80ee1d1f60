"""The CLI of running gaits: optimize --gait-type running, and walk, analyze and crosscheck of
a version-3 gait file; each prints what its API result holds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import biped_pin as bp
from biped_pin.hzd.hybrid_io import shipped_hybrid_gait_path

from conftest import run_cli as run

SHIPPED = str(shipped_hybrid_gait_path("rabbit", "running"))


@pytest.mark.slow
def test_optimize_running_writes_a_verified_gait(capsys, tmp_path):
    out = tmp_path / "running.json"
    code, text, err = run(
        capsys, "optimize", "--robot", "rabbit", "--gait-type", "running", "--out", str(out),
        "--json",
    )  # fmt: skip
    assert code == 0, err
    doc = json.loads(text)
    assert doc["success"] and doc["gait_file"] == str(out)
    assert doc["flight_time"] >= 0.05
    assert abs(doc["speed"] - 1.0) <= 1e-3 + 1e-9  # the problem's speed tolerance
    assert doc["run"]["status"] == "completed"
    gait = bp.load_hybrid_gait(out)
    assert gait.cost == pytest.approx(doc["cost"])


@pytest.mark.slow
def test_optimize_running_at_another_speed(capsys, tmp_path):
    out = tmp_path / "r.json"
    code, text, err = run(
        capsys, "optimize", "--robot", "rabbit", "--gait-type", "running", "--target-speed",
        "1.2", "--out", str(out),
    )  # fmt: skip
    assert code == 0, err + text
    assert "speed 1.19" in text or "speed 1.20" in text
    assert abs(bp.load_hybrid_gait(out).speed - 1.2) <= 1e-3 + 1e-9


def test_walk_a_running_gait_prints_its_steps(capsys, tmp_path):
    code, text, err = run(
        capsys, "walk", "--gait", SHIPPED, "--steps", "3", "--no-figures", "--no-html",
        "--out", str(tmp_path / "o"), "--json",
    )  # fmt: skip
    assert code == 0, err
    doc = json.loads(text)
    assert doc["status"] == "completed" and len(doc["steps"]) == 3
    period = bp.shipped_hybrid_gait("rabbit").period
    assert all(abs(s["period"] - period) < 1e-6 for s in doc["steps"])


@pytest.mark.slow
def test_analyze_a_running_gait(capsys):
    code, text, err = run(capsys, "analyze", "--gait", SHIPPED)
    assert code == 0, err
    recorded = bp.shipped_hybrid_gait("rabbit").metadata["verification"]["poincare"]
    assert text.startswith(f"stable: largest |eigenvalue| {recorded['spectral_radius']:.4f}")
    assert "with the period update: stable: largest |eigenvalue| 0.5" in text


@pytest.mark.slow
def test_crosscheck_a_running_gait_in_mujoco(capsys):
    pytest.importorskip("mujoco")
    code, text, err = run(capsys, "crosscheck", "--gait", SHIPPED, "--steps", "10", "--json")
    assert code == 0, err + text
    doc = json.loads(text)
    assert doc["completed"] and doc["max_period_deviation"] < 0.05
    assert doc["update"]["integral_gain"] > 0  # the period update ran (the default)
    assert any(s["flight_shift"] != 0.0 for s in doc["steps"])


def test_the_period_update_option_is_a_running_gaits(capsys):
    code, _, err = run(capsys, "crosscheck", "--no-period-update", "--steps", "1")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--no-period-update" in err


def test_bad_running_input_is_one_line_and_exit_2(capsys, tmp_path):
    code, _, err = run(
        capsys, "optimize", "--robot", "three_link", "--gait-type", "running", "--out",
        str(tmp_path / "x.json"),
    )  # fmt: skip
    assert code == 2 and len(err.strip().splitlines()) == 1 and "running" in err
    broken = tmp_path / "broken.json"
    doc = json.loads(Path(SHIPPED).read_text(encoding="utf-8"))
    doc["domains"][0]["guard"] = "never"
    broken.write_text(json.dumps(doc))
    code, _, err = run(capsys, "walk", "--gait", str(broken), "--no-html", "--no-figures")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "guard" in err
    assert not (tmp_path / "x.json").exists()
