"""``biped-pin library`` and ``analyze --scheduler/--journal``: exit codes, files, errors."""

from __future__ import annotations

import json
import sys

import pytest

import biped_pin

from conftest import run_cli as run

pytestmark = [pytest.mark.slow]


def test_library_writes_the_file_the_table_and_the_figure(capsys, tmp_path, biped, monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)  # the progress line is a terminal's
    out = tmp_path / "lib.json"
    code, stdout, stderr = run(
        capsys,
        "library",
        "--speeds", "0.45:0.5:0.05",
        "--steps", "4",
        "--workers", "1",
        "--out", str(out),
        "--figures", str(tmp_path / "figs"),
    )  # fmt: skip
    assert code == 0, stderr
    assert "verified 2 of 2 speeds" in stderr  # the progress line
    assert "0.450 yes" in stdout and "0.500 yes" in stdout
    lib = biped_pin.load_library(out, biped)
    assert [e.target_speed for e in lib.entries] == [0.45, 0.5]
    assert (tmp_path / "figs" / "library.png").stat().st_size > 0


def test_library_takes_the_problems_options(capsys, tmp_path, rabbit):
    """--config, --order and --objective shape every speed's problem; the entries say what
    decides each optimum."""
    config = tmp_path / "problem.toml"
    config.write_text("[problem]\nmu = 0.5\nmax_touchdown_swing_speed = 0.3\n", encoding="utf-8")
    out = tmp_path / "lib.json"
    code, stdout, stderr = run(
        capsys,
        "library", "--robot", "rabbit",
        "--speeds", "0.7:0.7:0.1",
        "--config", str(config),
        "--order", "5",
        "--objective", "cost_of_transport",
        "--steps", "3",
        "--workers", "1",
        "--out", str(out),
        "--json",
    )  # fmt: skip
    assert code == 0, stderr
    lib = biped_pin.load_library(out, rabbit)
    assert lib.problem.order == 5 and lib.problem.objective == "cost_of_transport"
    assert lib.problem.mu == 0.5 and lib.problem.max_touchdown_swing_speed == 0.3
    for e in lib.entries:
        assert e.success and e.gait.order == 5
        assert e.cost == pytest.approx(e.cost_of_transport, rel=1e-6)
        assert e.active and e.solver_status
        assert e.checks["max_friction_ratio"] <= 0.5
    assert json.loads(stdout)["entries"][0]["active"]


def test_library_json_and_a_failed_speed_is_exit_1(capsys, tmp_path):
    out = tmp_path / "lib.json"
    code, stdout, _ = run(
        capsys,
        "library",
        "--speeds", "0.5:5.0:4.5",
        "--steps", "3",
        "--workers", "1",
        "--out", str(out),
        "--json",
    )  # fmt: skip
    assert code == 1  # 5 m/s cannot be walked: the job ran, a speed failed
    data = json.loads(stdout)
    assert data["verified_speeds"] == [0.5]
    assert [e["success"] for e in data["entries"]] == [True, False]
    assert out.is_file()  # the library is written with the failed entry flagged


@pytest.mark.parametrize(
    "speeds",
    ["1:2", "0.5:0.4:0.1", "0.4:0.5:0", "0.4:0.5:-0.1", "0:0.5:0.1", "a:b:c", "0.001:10:0.001",
     "0.4:nan:0.1", "0.4:0.5:0.1:0.2"],
)  # fmt: skip
def test_bad_speeds_are_exit_2_with_one_line(capsys, tmp_path, speeds):
    code, _, stderr = run(
        capsys, "library", f"--speeds={speeds}", "--out", str(tmp_path / "l.json")
    )
    assert code == 2
    assert len(stderr.strip().splitlines()) == 1 and "error" in stderr
    assert not (tmp_path / "l.json").exists()


@pytest.mark.parametrize(
    "extra",
    [
        ["--scheduler", "udp://127.0.0.1:1"],
        ["--scheduler", "tcp://nowhere"],
        ["--workers", "0"],
        ["--journal", "{tmp}"],
        ["--out", "{tmp}/missing/l.json"],
        ["--out", "{tmp}"],
        ["--steps", "1"],
    ],
)
def test_bad_library_options_are_exit_2_with_one_line(capsys, tmp_path, extra):
    args = [a.replace("{tmp}", str(tmp_path)) for a in extra]
    code, _, stderr = run(capsys, "library", "--speeds", "0.5:0.5:0.1", *args)
    assert code == 2, stderr
    assert len(stderr.strip().splitlines()) == 1


def test_a_user_robot_needs_speeds(capsys):
    urdf, toml = biped_pin.shipped_robot_files("rabbit")  # given as a user's robot
    code, _, stderr = run(capsys, "library", "--urdf", str(urdf), "--description", str(toml))
    assert code == 2 and "--speeds" in stderr


def test_ctrl_c_is_exit_130_with_one_line(capsys, tmp_path, monkeypatch):
    import biped_pin.walking.library as library

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(library, "build_library", interrupted)
    journal = tmp_path / "j.jsonl"
    code, _, stderr = run(
        capsys, "library", "--speeds", "0.5:0.5:0.1", "--journal", str(journal),
        "--out", str(tmp_path / "l.json"),
    )  # fmt: skip
    assert code == 130
    assert stderr.strip().splitlines() == [
        f"biped-pin: interrupted; the finished walks are in {journal}, rerun with it to resume"
    ]


def test_analyze_keeps_its_walks_in_the_journal(capsys, tmp_path):
    journal = tmp_path / "analyze.jsonl"
    argv = [
        "analyze", "--steps", "3", "--basin-points", "2", "--workers", "1",
        "--journal", str(journal), "--out", str(tmp_path / "figs"), "--json",
    ]  # fmt: skip
    code, stdout, stderr = run(capsys, *argv)
    assert code == 0, stderr
    first = json.loads(stdout)
    records = journal.read_text().splitlines()[1:]
    assert len(records) == 7 + 4  # the kicks and the 2 x 2 basin, one line each
    code, stdout, _ = run(capsys, *argv)  # a rerun reads them back
    assert code == 0
    assert json.loads(stdout)["kicks"] == first["kicks"]
    assert len(journal.read_text().splitlines()) == 1 + 11


def test_analyze_rejects_a_bad_scheduler_before_any_walk(capsys, tmp_path):
    code, _, stderr = run(capsys, "analyze", "--scheduler", "tcp://h:99999")
    assert code == 2 and len(stderr.strip().splitlines()) == 1
