"""The ``biped-pin`` command line: every subcommand's output, files and exit codes.

Exit codes: 0 success, 1 the job ran but did not succeed, 2 bad input with a one-line reason
on stderr. The slow calls (walk with figures, optimize) run once per module.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import biped_pin
from biped_pin.cli import main
from biped_pin.cli.info import sample_states
from biped_pin.cli.parser import build_parser
from biped_pin.views.plots import FIGURES

from conftest import REPO_ROOT
from conftest import run_cli as run

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
ROW = re.compile(r"^\s*(\d+)\s+-?\d+\.\d+\s")  # a row of the per-step table


# ----------------------------------------------------------------------------------- helpers
def run_captured(*argv: str) -> tuple[int, str, str]:
    """The same for module-scoped fixtures (no capsys there)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as exc:
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def strict_json(text: str):
    """Parse JSON, rejecting NaN and Infinity (not JSON)."""

    def reject(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=reject)


def json_error_or_nothing(out: str, argv) -> None:
    """With --json a bad input also prints {"error": ..., "exit_code": 2}; without, nothing."""
    if "--json" in argv:
        data = json.loads(out)
        assert data["exit_code"] == 2 and data["error"]
    else:
        assert out == ""


def one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("biped-pin: error: "), err
    assert "Traceback" not in err
    return lines[0]


def orbit_start(biped, gait) -> np.ndarray:
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    return gait.state(gait.theta_plus, orbit.dtheta_plus)


def _meshcat_servers(parent: int | None = None) -> set[int]:
    """Process ids of meshcat servers that are children of ``parent`` (default: this process)."""
    pids = set()
    me = os.getpid() if parent is None else parent
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
            cmd = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        fields = text.rsplit(")", 1)[1].split()
        server = b"meshcat.servers.zmqserver" in cmd or b"_meshcat_server" in cmd
        if int(fields[1]) == me and fields[0] != "Z" and server:
            pids.add(int(stat.parent.name))
    return pids


@pytest.fixture
def new_meshcat_servers():
    """Lists the meshcat servers the test leaves behind, and stops them afterwards."""
    if not Path("/proc/self/stat").exists():
        pytest.skip("needs /proc to list child processes")
    before = _meshcat_servers()
    yield lambda: _meshcat_servers() - before
    for pid in _meshcat_servers() - before:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGTERM)


# ---------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def walk_text(tmp_path_factory):
    """``walk --out DIR --steps 3 --no-html``: (exit code, stdout, stderr, DIR)."""
    out = tmp_path_factory.mktemp("walk") / "figures"
    code, stdout, stderr = run_captured("walk", "--out", str(out), "--steps", "3", "--no-html")
    return code, stdout, stderr, out


@pytest.fixture(scope="module")
def optimal(biped):
    return biped_pin.optimize_gait(biped)


@pytest.fixture(scope="module")
def optimize_text(tmp_path_factory):
    """``optimize --out FILE``: (exit code, stdout, stderr, FILE)."""
    path = tmp_path_factory.mktemp("optimize") / "gait.json"
    code, stdout, stderr = run_captured("optimize", "--out", str(path))
    return code, stdout, stderr, path


def walk_json(capsys, tmp_path, *extra: str) -> tuple[int, dict]:
    code, out, err = run(
        capsys,
        "walk",
        "--out",
        str(tmp_path / "w"),
        "--no-html",
        "--no-figures",
        "--json",
        *extra,
    )
    assert err == ""
    return code, strict_json(out)


# -------------------------------------------------------------------------------------- walk
def test_walk_prints_a_table_with_one_row_per_step_and_the_status(walk_text):
    code, out, err, _ = walk_text
    assert code == 0, err
    rows = [int(m.group(1)) for line in out.splitlines() if (m := ROW.match(line))]
    assert rows == [0, 1, 2]
    assert "status: completed: walked 3 steps" in out
    assert "Traceback" not in err


def test_walk_writes_every_figure_as_a_png(walk_text):
    code, out, _, folder = walk_text
    assert code == 0
    assert "poincare" in FIGURES
    for name in FIGURES:
        path = folder / f"{name}.png"
        assert path.is_file(), name
        data = path.read_bytes()
        assert len(data) > 1000, name
        assert data.startswith(PNG_SIGNATURE), name
        assert f"wrote {name}: {path}" in out
    assert {p.name for p in folder.iterdir()} == {f"{n}.png" for n in FIGURES}  # no HTML


def test_walk_json_agrees_with_a_direct_simulation(capsys, tmp_path, biped, gait, controller):
    code, data = walk_json(capsys, tmp_path, "--steps", "3")
    assert code == 0
    assert data["status"] == "completed"
    direct = biped_pin.simulate(biped, controller, orbit_start(biped, gait), steps=3)
    assert [s["index"] for s in data["steps"]] == [0, 1, 2]
    np.testing.assert_allclose(
        [s["dtheta_minus"] for s in data["steps"]],
        [s.dtheta_minus for s in direct.steps],
        atol=1e-12,
    )
    np.testing.assert_allclose(
        [s["period"] for s in data["steps"]], [s.period for s in direct.steps], atol=1e-12
    )
    assert data["distance"] == pytest.approx(direct.distance, abs=1e-12)
    assert data["files"] == {}  # --no-figures --no-html


def test_walk_perturb_offsets_the_initial_state(capsys, tmp_path, biped, gait, controller):
    offset = np.array([0.0, 0.0, 0.0, -0.1, 0.1, -0.05])
    code, data = walk_json(
        capsys, tmp_path, "--steps", "4", "--perturb", ",".join(map(str, offset))
    )
    assert code == 0
    direct = biped_pin.simulate(biped, controller, orbit_start(biped, gait) + offset, steps=4)
    plain = biped_pin.simulate(biped, controller, orbit_start(biped, gait), steps=4)
    got = [s["dtheta_minus"] for s in data["steps"]]
    np.testing.assert_allclose(got, [s.dtheta_minus for s in direct.steps], atol=1e-12)
    assert abs(got[0] - plain.steps[0].dtheta_minus) > 1e-3  # the perturbation really acted


def test_walk_kicks_add_velocity_after_the_given_steps(capsys, tmp_path, biped, gait, controller):
    code, data = walk_json(
        capsys, tmp_path, "--steps", "4", "--kick", "0:-0.1,0,0", "--kick", "2:0,0.2,-0.1"
    )
    assert code == 0
    kicks = {0: np.array([0, 0, 0, -0.1, 0, 0]), 2: np.array([0, 0, 0, 0, 0.2, -0.1])}
    direct = biped_pin.simulate(
        biped,
        controller,
        orbit_start(biped, gait),
        steps=4,
        perturbation=lambda k, x: x + kicks[k] if k in kicks else x,
    )
    plain = biped_pin.simulate(biped, controller, orbit_start(biped, gait), steps=4)
    got = [s["dtheta_minus"] for s in data["steps"]]
    np.testing.assert_allclose(got, [s.dtheta_minus for s in direct.steps], atol=1e-12)
    assert got[0] == pytest.approx(plain.steps[0].dtheta_minus, abs=1e-12)  # kicks come later
    assert abs(got[1] - plain.steps[1].dtheta_minus) > 1e-3


def test_a_walk_that_falls_exits_1_and_reports_its_status(capsys, tmp_path):
    out_dir = tmp_path / "fall"
    code, out, err = run(
        capsys, "walk", "--out", str(out_dir), "--no-html", "--perturb", "0,0,0,0.6,0,0"
    )
    assert code == 1
    assert err == ""
    assert "status: fell: fell at step 0" in out
    # The figures of what happened are still written; there is no limit cycle to analyse.
    written = {p.stem for p in out_dir.iterdir()}
    assert written == set(FIGURES) - {"poincare"}


def test_a_walk_that_falls_reports_its_status_in_json(capsys, tmp_path):
    code, data = walk_json(capsys, tmp_path, "--perturb", "0,0,0,0.6,0,0")
    assert code == 1
    assert data["status"] == "fell"
    assert "step 0" in data["message"]
    assert data["steps"][0]["dtheta_minus"] is None  # NaN becomes null, the JSON stays valid


def test_walk_html_replay(capsys, tmp_path, new_meshcat_servers):
    code, out, err = run(
        capsys, "walk", "--out", str(tmp_path), "--steps", "1", "--no-figures", "--json"
    )
    assert code == 0, err
    html = tmp_path / "walk.html"
    assert strict_json(out)["files"] == {"replay": str(html)}
    assert html.stat().st_size > 100_000
    assert "meshcat" in html.read_text(encoding="utf-8")
    assert {p.name for p in tmp_path.iterdir()} == {"walk.html"}  # no temporary file left
    assert new_meshcat_servers() == set()  # the export stops its server


# ---------------------------------------------------------------------------------- optimize
def test_optimize_writes_the_optimal_gait(optimize_text, optimal):
    code, out, err, path = optimize_text
    assert code == 0, err
    assert path.is_file()
    assert f"wrote {path}" in out
    assert "Traceback" not in err
    assert optimal.success
    np.testing.assert_allclose(biped_pin.load_gait(path).alpha, optimal.gait.alpha, atol=1e-9)


def test_optimize_json(capsys, tmp_path, optimal):
    path = tmp_path / "g.json"
    code, out, _ = run(capsys, "optimize", "--out", str(path), "--json")
    assert code == 0
    data = strict_json(out)
    assert data["success"] is True
    assert data["cost"] == pytest.approx(optimal.cost, rel=1e-9)
    assert [c["name"] for c in data["constraints"]] == [c.name for c in optimal.constraints]
    assert all({"value", "bound", "kind", "unit", "margin"} <= set(c) for c in data["constraints"])
    assert data["gait_file"] == str(path)
    assert path.is_file()


@pytest.mark.slow
@pytest.mark.parametrize("table", ["[problem]\n", ""], ids=["problem-table", "top-level"])
def test_optimize_honours_a_toml_config(capsys, tmp_path, biped, table):
    config = tmp_path / "problem.toml"
    config.write_text(f"{table}target_speed = 0.6\n", encoding="utf-8")
    path = tmp_path / "g.json"
    code, _, err = run(capsys, "optimize", "--config", str(config), "--out", str(path), "--json")
    assert code == 0, err
    orbit = biped_pin.ZeroDynamics(biped, biped_pin.load_gait(path)).periodic_orbit()
    assert orbit.exists
    assert abs(orbit.speed - 0.6) <= 0.001 + 1e-9  # GaitProblem.speed_tolerance


def test_optimize_options_override_the_config(capsys, tmp_path, biped):
    config = tmp_path / "problem.toml"
    config.write_text("[problem]\ntarget_speed = 0.6\n", encoding="utf-8")
    path = tmp_path / "g.json"
    code, *_ = run(
        capsys,
        "optimize",
        "--config",
        str(config),
        "--target-speed",
        "0.45",
        "--out",
        str(path),
        "--json",
    )
    assert code == 0
    orbit = biped_pin.ZeroDynamics(biped, biped_pin.load_gait(path)).periodic_orbit()
    assert abs(orbit.speed - 0.45) <= 0.01 + 1e-9


@pytest.mark.slow
def test_infeasible_optimization_exits_1_and_writes_nothing(capsys, tmp_path):
    path = tmp_path / "g.json"
    code, out, err = run(
        capsys,
        "optimize",
        "--max-torque",
        "2",
        "--max-iterations",
        "20",
        "--out",
        str(path),
        "--json",
    )
    assert code == 1
    assert "Traceback" not in err
    data = strict_json(out)
    assert data["success"] is False
    assert data["gait_file"] is None
    assert not path.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_infeasible_optimization_says_so_in_text(capsys, tmp_path):
    path = tmp_path / "g.json"
    code, out, _ = run(
        capsys, "optimize", "--max-torque", "2", "--max-iterations", "20", "--out", str(path)
    )
    assert code == 1
    assert "no gait written (not feasible)" in out
    assert not path.exists()


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("[problem]\ntarget_speed = 0.6\nwarp_drive = 1\n", "warp_drive"),
        ("[problem\ntarget_speed = ", "not valid TOML"),
        ('[problem]\ntarget_speed = "fast"\n', "target_speed must be"),
    ],
    ids=["unknown-key", "invalid-toml", "wrong-type"],
)
def test_bad_config_exits_2_with_one_line(capsys, tmp_path, text, needle):
    config = tmp_path / "problem.toml"
    config.write_text(text, encoding="utf-8")
    code, out, err = run(
        capsys, "optimize", "--config", str(config), "--out", str(tmp_path / "g.json")
    )
    assert code == 2
    assert out == ""
    line = one_line_error(err)
    assert needle in line
    assert not (tmp_path / "g.json").exists()


def test_missing_config_exits_2_with_one_line(capsys, tmp_path):
    config = tmp_path / "nope.toml"
    code, out, err = run(capsys, "optimize", "--config", str(config))
    assert code == 2
    assert out == ""
    line = one_line_error(err)
    assert "config file not found" in line and str(config) in line


def test_config_whose_problem_is_not_a_table_exits_2(capsys, tmp_path):
    config = tmp_path / "problem.toml"
    config.write_text("problem = 3\n", encoding="utf-8")
    code, out, err = run(
        capsys, "optimize", "--config", str(config), "--out", str(tmp_path / "g.json")
    )
    assert code == 2
    assert out == ""
    assert "problem" in one_line_error(err)


def test_bad_fps_is_rejected_before_any_work(capsys, tmp_path):
    code, out, err = run(capsys, "walk", "--out", str(tmp_path), "--steps", "1", "--fps", "0")
    assert code == 2
    assert out == ""
    assert "fps" in one_line_error(err)
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------------- analyze
@pytest.mark.slow
def test_analyze_json_is_stable_with_the_zero_dynamics_eigenvalue(capsys, biped, gait, tmp_path):
    code, out, err = run(
        capsys, "analyze", "--basin-points", "3", "--steps", "6", "--workers", "2", "--json",
        "--out", str(tmp_path),
    )  # fmt: skip
    assert code == 0, err
    data = strict_json(out)
    assert data["verdict"] == "stable"
    assert data["poincare"]["stable"] is True
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    assert data["restricted"]["slope"] == pytest.approx(orbit.slope, abs=1e-12)
    moduli = [abs(complex(re_, im)) for re_, im in data["poincare"]["eigenvalues"]]
    assert max(moduli) == pytest.approx(abs(orbit.slope), abs=1e-5)
    assert data["poincare"]["spectral_radius"] == pytest.approx(max(moduli), abs=1e-12)
    assert len(data["kicks"]) == 7
    assert np.asarray(data["basin"]["values"][0]).size == 3
    assert np.asarray(data["basin"]["converged"]).shape == (3, 3)
    # analyze writes its figures: Newton from a 10 % off guess, the eigenvalues, the basin.
    assert data["files"] == {"poincare": str(tmp_path / "poincare.png"),
                             "basin": str(tmp_path / "basin.png")}  # fmt: skip
    assert all((tmp_path / f"{n}.png").stat().st_size > 1000 for n in ("poincare", "basin"))


# ------------------------------------------------------------------------------ seed, view
def test_seed_json(capsys):
    code, out, err = run(capsys, "seed", "--json")
    assert code == 0, err
    data = strict_json(out)
    assert data["walk"]["status"] == "completed"
    assert len(data["walk"]["steps"]) == 10
    assert data["physical_walk"]["status"] == "stance foot slipped"


def test_view_prints_the_viewer_url(capsys, new_meshcat_servers):
    code, out, err = run(capsys, "view", "--no-browser", "--hold", "0", "--steps", "2", "--json")
    assert code == 0, err
    data = strict_json(out)
    assert data["url"].startswith("http://127.0.0.1")
    assert data["status"] == "completed"


@pytest.mark.parametrize(
    ("extra", "expected"), [([], 0), (["--fps", "0"], 2)], ids=["success", "bad-fps"]
)
def test_view_stops_its_meshcat_server_when_done(capsys, new_meshcat_servers, extra, expected):
    code, *_ = run(capsys, "view", "--no-browser", "--hold", "0", "--steps", "1", "--json", *extra)
    assert code == expected
    assert new_meshcat_servers() == set()


# -------------------------------------------------------------------------------------- info
def test_info_prints_model_mass_matrix_and_impact(capsys):
    code, out, _ = run(capsys, "info")
    assert code == 0
    assert "three_link_biped" in out
    assert "Mass matrix" in out
    assert "impulse" in out


def test_info_json_is_consistent_with_the_model(capsys, biped):
    code, out, _ = run(capsys, "info", "--json")
    assert code == 0
    data = strict_json(out)
    np.testing.assert_allclose(data["mass_matrix"], biped.mass_matrix(np.array(data["q"])))
    np.testing.assert_allclose(data["gravity_vector"], biped.gravity_vector(np.array(data["q"])))
    x_minus = np.array(data["impact"]["x_minus"])
    np.testing.assert_allclose(data["impact"]["x_plus"], biped.impact_map(x_minus).x_plus)
    assert data["model"]["coordinates"] == ["q1", "q2", "q3"]
    assert data["model"]["params"]["torso_mass"] == 10.0


def test_info_samples_are_the_documented_three_link_states(biped):
    """The generic sample states give the 3-link's familiar ones (the report's posture)."""
    q, _, x_minus = sample_states(biped)
    np.testing.assert_allclose(q, [0.1, -0.2, math.pi - 0.1], atol=1e-15)
    np.testing.assert_allclose(
        x_minus, [-0.25, 0.5, math.pi + 0.25, -1.2, 1.5, 1.2], rtol=0, atol=1e-15
    )
    assert abs(biped.swing_foot_position(x_minus[:3])[1]) < 1e-15  # both feet on the ground


@pytest.mark.parametrize(
    "argv",
    [
        ["--robot", "rabbit"],
        ["--urdf", "{frost}", "--description", "{rabbit_toml}"],
    ],
)
def test_info_for_rabbit_and_a_users_robot(capsys, rabbit, argv):
    from biped_pin import shipped_robot_files

    subs = {
        "{frost}": str(Path(__file__).parent / "data" / "five_link_walker_frost_style.urdf"),
        "{rabbit_toml}": str(shipped_robot_files("rabbit")[1]),
    }
    argv = [subs.get(a, a) for a in argv]
    code, out, _ = run(capsys, "info", *argv, "--json")
    assert code == 0
    data = strict_json(out)
    assert data["model"]["name"] == "rabbit"
    assert data["model"]["coordinates"] == list(rabbit.coordinate_names)
    assert data["model"]["total_mass"] == pytest.approx(32.0)
    assert data["model"]["params"] is None
    q = np.array(data["q"])
    np.testing.assert_allclose(data["mass_matrix"], rabbit.mass_matrix(q), atol=1e-12)
    x_minus = np.array(data["impact"]["x_minus"])
    assert abs(rabbit.swing_foot_position(x_minus[:5])[1]) < 1e-12
    assert data["impact"]["valid"] is True
    code, out, _ = run(capsys, "info", *argv)
    assert code == 0 and "rabbit: 5 coordinates" in out and "q2_left" in out


def test_no_subcommand_prints_help_and_exits_0(capsys):
    code, out, err = run(capsys)
    assert code == 0
    assert err == ""
    for command in ("walk", "optimize", "analyze", "view", "seed", "info"):
        assert command in out


def test_console_script_runs():
    exe = shutil.which("biped-pin")
    assert exe is not None, "the biped-pin console script is not installed"
    proc = subprocess.run(
        [exe, "info", "--json"], capture_output=True, text=True, timeout=120, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "mass_matrix" in strict_json(proc.stdout)


def test_module_entry_point_reports_bad_input_with_exit_2():
    proc = subprocess.run(
        [sys.executable, "-m", "biped_pin", "walk", "--steps", "x"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert "--steps" in one_line_error(proc.stderr)


# --------------------------------------------------------------------------------- bad input
def _garbage(tmp_path: Path) -> Path:
    path = tmp_path / "garbage.json"
    path.write_text('{"format": "biped-pin gait", alpha: [1, 2', encoding="utf-8")
    return path


def _not_a_gait(tmp_path: Path) -> Path:
    path = tmp_path / "list.json"
    path.write_text("[1, 2, 3]", encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["walk", "--gait", "{tmp}/missing.json"], ["gait file not found", "missing.json"]),
        (["analyze", "--gait", "{tmp}/missing.json"], ["gait file not found"]),
        (["walk", "--gait", "{garbage}"], ["not valid JSON", "garbage.json"]),
        (["view", "--no-browser", "--hold", "0", "--gait", "{garbage}"], ["not valid JSON"]),
        (["walk", "--gait", "{list}"], ["list.json", "JSON object"]),
        (["walk", "--kick", "1:0.1,0"], ["--kick"]),
        (
            ["walk", "--controller", "pd", "--backend", "numba"],
            ["--controller pd with --backend numba", "FeedbackLinearization only"],
        ),
        (["walk", "--kick", "one:0.1,0,0"], ["--kick", "STEP:dq1,...,dq3"]),
        (["walk", "--kick", "0.1,0,0"], ["--kick"]),
        (["walk", "--kick", "1:a,b,c"], ["--kick"]),
        (["walk", "--kick", "1:nan,0,0"], ["--kick"]),
        (["walk", "--perturb", "0,0,0,0.1,0"], ["--perturb", "6"]),
        (["walk", "--perturb", "0,0,0,0.1,0,0,0"], ["--perturb", "6"]),
        (["walk", "--perturb", "0,0,0,x,0,0"], ["--perturb"]),
        (["walk", "--steps", "0"], ["steps"]),
        (
            ["info", "--urdf", "{tmp}/nope.urdf", "--description", "{three_toml}"],
            ["URDF file not found", "nope.urdf"],
        ),
        (["info", "--description", "{tmp}/d.toml"], ["--description needs --urdf"]),
        (["info", "--robot", "rabbit", "--urdf", "{tmp}/x.urdf"], ["either --robot or --urdf"]),
        (["info", "--robot", "atlas"], ["invalid choice", "atlas"]),
        (
            ["info", "--urdf", "{tmp}/nope.urdf", "--description", "{tmp}/nope.toml"],
            ["robot description file not found"],
        ),
        (
            ["walk", "--urdf", "{tmp}/nope.urdf", "--description", "{three_toml}"],
            ["URDF file not found"],
        ),
        (["optimize", "--out", "{tmp}/no/such/folder/g.json"], ["does not exist"]),
        (["optimize", "--order", "2", "--out", "{tmp}/g.json"], ["order"]),
        (
            ["analyze", "--workers", "0", "--basin-points", "0", "--steps", "2", "--out", "{tmp}"],
            ["workers"],
        ),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, argv, needles):
    subs = {
        "{tmp}": str(tmp_path),
        "{garbage}": str(_garbage(tmp_path)),
        "{list}": str(_not_a_gait(tmp_path)),
        "{three_toml}": str(biped_pin.shipped_robot_files("three_link")[1]),
    }
    args = []
    for a in argv:
        for key, value in subs.items():
            a = a.replace(key, value)
        args.append(a)
    if args[0] == "walk":
        args += ["--out", str(tmp_path / "out"), "--no-html", "--no-figures"]
    code, out, err = run(capsys, *args, "--json")
    assert code == 2
    json_error_or_nothing(out, [*args, "--json"])
    line = one_line_error(err)
    for needle in needles:
        assert needle in line


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["walk", "--steps", "x"], "--steps"),
        (["walk", "--guard", "sideways"], "--guard"),
        (["analyze", "--guard", "sideways"], "--guard"),
        (["view", "--hold", "soon"], "--hold"),
        (["optimize", "--objective", "speed"], "--objective"),
        (["optimize", "--max-torque", "lots"], "--max-torque"),
        (["seed", "--steps", "1.5"], "--steps"),
        (["walk", "--kick"], "--kick"),
    ],
)
def test_bad_option_values_exit_2_with_one_line_and_no_stdout(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    line = one_line_error(err)
    assert needle in line
    assert f"see biped-pin {argv[0]} --help" in line


@pytest.mark.parametrize(
    ("argv", "needle", "hint"),
    [
        (["bogus"], "bogus", "(see biped-pin --help)"),
        (["info", "--frobnicate"], "--frobnicate", "(see biped-pin info --help)"),
        (["walk", "--steps", "2", "extra"], "extra", "(see biped-pin walk --help)"),
    ],
    ids=["unknown-command", "unknown-option", "extra-argument"],
)
def test_usage_errors_point_to_the_right_help(capsys, argv, needle, hint):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    line = one_line_error(err)
    assert needle in line
    assert hint in line


def test_kick_with_a_non_decimal_digit_exits_2(capsys, tmp_path):
    code, out, err = run(
        capsys,
        "walk",
        "--out",
        str(tmp_path),
        "--no-html",
        "--no-figures",
        "--kick",
        "\u00b2:0.1,0,0",
    )
    assert code == 2
    assert out == ""
    assert "--kick" in one_line_error(err)


# ------------------------------------------------------------------- --urdf, --description
def _subcommands() -> dict[str, argparse.ArgumentParser]:
    """Every subcommand of the parser, read from argparse's subparsers action (not from a list
    kept by hand: a new command cannot escape the tests below)."""
    parser = build_parser()
    found: dict[str, argparse.ArgumentParser] = {}
    for action in parser._actions:  # argparse keeps its subparsers here (no public form)
        if isinstance(action, argparse._SubParsersAction):
            found.update(action.choices)
    return found


def _options(command: argparse.ArgumentParser) -> set[str]:
    return {o for action in command._actions for o in action.option_strings}


SUBCOMMANDS = _subcommands()
URDF_COMMANDS = sorted(name for name, cmd in SUBCOMMANDS.items() if "--urdf" in _options(cmd))


def test_the_urdf_commands_are_found():
    """The discovery works: every command that loads a robot takes --urdf (so the test below
    covers them), and each of those takes --description beside it."""
    assert {"walk", "optimize", "analyze", "library", "view", "seed", "crosscheck", "info"} <= set(
        URDF_COMMANDS
    )
    for name in URDF_COMMANDS:
        assert "--description" in _options(SUBCOMMANDS[name]), name


@pytest.mark.parametrize("json_flag", [[], ["--json"]], ids=["text", "json"])
@pytest.mark.parametrize("command", URDF_COMMANDS)
def test_urdf_without_description_is_refused_before_any_work(
    capsys, tmp_path, monkeypatch, command, json_flag
):
    """``--urdf`` alone is exit 2 with one line that says what is missing, before any work: no
    robot is loaded (a shipped description never stands in for the user's), nothing written."""
    from biped_pin.cli import common

    def loaded(*args, **kwargs):
        raise AssertionError("a robot was loaded")

    monkeypatch.setattr(common, "load_robot", loaded)
    monkeypatch.setattr(common, "shipped_robot", loaded)
    monkeypatch.chdir(tmp_path)  # the commands' default outputs land here, if anywhere
    urdf = str(biped_pin.shipped_robot_files("rabbit")[0])
    code, out, err = run(capsys, command, "--urdf", urdf, *json_flag)
    assert code == 2
    line = one_line_error(err)
    assert "--urdf needs --description" in line
    assert "is not in the URDF" not in line
    json_error_or_nothing(out, json_flag)
    if json_flag:
        assert "--urdf needs --description" in json.loads(out)["error"]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", URDF_COMMANDS)
def test_description_without_urdf_is_refused(capsys, command):
    toml = str(biped_pin.shipped_robot_files("rabbit")[1])
    code, _out, err = run(capsys, command, "--description", toml)
    assert code == 2
    assert "--description needs --urdf" in one_line_error(err)


def test_seed_takes_a_three_link_urdf_with_its_description():
    """seed's robot: a 3-link URDF with a description in the report's coordinates."""
    from biped_pin.cli.common import UsageError, three_link_robot

    urdf, toml = biped_pin.shipped_robot_files("three_link")
    biped = three_link_robot(argparse.Namespace(urdf=str(urdf), description=str(toml)))
    assert biped.coordinate_names == ("q1", "q2", "q3")
    rabbit_urdf, rabbit_toml = biped_pin.shipped_robot_files("rabbit")
    args = argparse.Namespace(urdf=str(rabbit_urdf), description=str(rabbit_toml))
    with pytest.raises(UsageError, match="coordinates q1, q2, q3"):
        three_link_robot(args)


# -------------------------------------------------------------------------------------- help
@pytest.mark.parametrize(
    ("command", "options"),
    [
        (
            "walk",
            ["--steps", "--perturb", "--kick", "--out", "--no-html", "--no-figures", "--gait"],
        ),
        ("optimize", ["--config", "--target-speed", "--max-torque", "--max-iterations", "--out"]),
        ("analyze", ["--basin-points", "--steps", "--workers", "--guard", "--json"]),
        ("view", ["--no-browser", "--hold", "--steps", "--kick", "--fps"]),
        ("seed", ["--steps", "--json", "--urdf"]),
        ("info", ["--json", "--urdf"]),
    ],
)
def test_every_subcommand_has_help(capsys, command, options):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert f"usage: biped-pin {command}" in out
    for option in options:
        assert option in out


def test_top_level_help(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage: biped-pin" in out
    assert "walk" in out and "optimize" in out


def test_info_html_writes_the_pose_page(capsys, tmp_path):
    path = tmp_path / "rabbit.html"
    code, _, _ = run(capsys, "info", "--robot", "rabbit", "--html", str(path))
    assert code == 0
    html = path.read_text(encoding="utf-8")
    assert "<html" in html.lower() and len(html) > 50_000  # meshcat's page with the scene
    assert [p.name for p in tmp_path.iterdir()] == ["rabbit.html"]
    code, _, err = run(capsys, "info", "--html", str(tmp_path / "no" / "x.html"))
    assert code == 2 and "does not exist" in err


# ------------------------------------------------------------------------------ any robot
@pytest.mark.slow
def test_walk_analyze_and_view_take_the_robot(capsys, tmp_path, new_meshcat_servers):
    code, out, _ = run(
        capsys, "walk", "--robot", "rabbit", "--steps", "2", "--no-html", "--no-figures",
        "--json", "--out", str(tmp_path / "w"),
    )  # fmt: skip
    assert code == 0
    data = strict_json(out)
    assert len(data["steps"]) == 2 and data["steps"][0]["dtheta_minus"] > 0  # RABBIT's theta rises
    code, out, _ = run(
        capsys, "analyze", "--robot", "rabbit", "--basin-points", "0", "--steps", "3",
        "--workers", "1", "--json", "--out", str(tmp_path / "analysis"),
    )  # fmt: skip
    assert code == 0
    data = strict_json(out)
    # The full-order map's spectral radius is the zero dynamics' slope (the shipped gait's).
    slope = biped_pin.ZeroDynamics(biped_pin.rabbit(), biped_pin.rabbit_gait()).periodic_orbit()
    assert data["poincare"]["spectral_radius"] == pytest.approx(slope.slope, abs=1e-4)
    assert len(data["kicks"]) == 7
    code, out, _ = run(
        capsys, "view", "--robot", "rabbit", "--no-browser", "--hold", "0", "--steps", "1", "--json"
    )
    assert code == 0 and strict_json(out)["status"] == "completed"
    assert new_meshcat_servers() == set()


def test_a_gait_file_walks_on_the_robot_it_records(capsys, tmp_path):
    from biped_pin.hzd.gait_io import rabbit_gait_path

    code, out, _ = run(
        capsys, "walk", "--gait", str(rabbit_gait_path()), "--steps", "1", "--no-html",
        "--no-figures", "--json", "--out", str(tmp_path / "w"),
    )  # fmt: skip
    assert code == 0
    assert strict_json(out)["steps"][0]["dtheta_minus"] > 0  # walked as RABBIT
    code, _, err = run(capsys, "walk", "--robot", "three_link", "--gait", str(rabbit_gait_path()))
    assert code == 2 and "another URDF" in err
    frost = Path(__file__).parent / "data" / "five_link_walker_frost_style.urdf"
    toml = biped_pin.shipped_robot_files("rabbit")[1]
    code, _, err = run(capsys, "walk", "--urdf", str(frost), "--description", str(toml))
    assert code == 2 and "no gait is shipped for this robot" in err


# ---------------------------------------------------------------------- the viewer's server
def _listening(pid: int) -> list[tuple[str, int]]:
    """(address, port) of the TCP sockets process ``pid`` listens on (Linux /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        with contextlib.suppress(OSError):
            target = os.readlink(fd)
            if target.startswith("socket:["):
                inodes.add(target[8:-1])
    found = []
    for table, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        for line in Path(table).read_text().splitlines()[1:]:
            cols = line.split()
            local, state, inode = cols[1], cols[3], cols[9]
            if state == "0A" and inode in inodes:  # 0A: LISTEN
                addr, port = local.split(":")
                if width == 8:
                    raw = bytes.fromhex(addr)[::-1]
                    host = ".".join(str(b) for b in raw)
                else:
                    words = [bytes.fromhex(addr[i : i + 8])[::-1].hex() for i in range(0, 32, 8)]
                    host = "::1" if words == ["0" * 8] * 3 + ["00000001"] else ":".join(words)
                found.append((host, int(port, 16)))
    return found


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_view_listens_on_loopback_only_and_its_server_dies_with_it(sig):
    if not Path("/proc/net/tcp").exists():
        pytest.skip("needs Linux /proc")
    proc = subprocess.Popen(
        [sys.executable, "-m", "biped_pin", "view", "--no-browser", "--hold", "60", "--steps", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        for line in proc.stdout:
            if "meshcat viewer:" in line:
                break
        servers = _meshcat_servers(proc.pid)
        assert len(servers) == 1, "view starts one meshcat server"
        (server,) = servers
        sockets = _listening(server)
        assert sockets, "the server listens"
        assert all(host == "127.0.0.1" for host, _ in sockets), sockets
        proc.send_signal(sig)
        assert proc.wait(timeout=20) in (0, 1)
        deadline = time.monotonic() + 10
        while Path(f"/proc/{server}").exists() and time.monotonic() < deadline:
            stat = Path(f"/proc/{server}/stat").read_text().rsplit(")", 1)[1].split()
            if stat[0] == "Z":
                break
            time.sleep(0.1)
        alive = Path(f"/proc/{server}").exists() and (
            Path(f"/proc/{server}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
        )
        assert not alive, "the meshcat server outlived the command"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.slow
def test_a_compile_is_said_on_stderr_before_it_starts(monkeypatch, capsys, tmp_path):
    """On a terminal the CLI prints the compile logger's lines on stderr (the compile itself is
    the fast path's, faked here by a log line where it would start: a real cold compile is
    test_jit.py's), and takes its handler away when the command ends."""
    from biped_pin._jit import COMPILE_LOG
    from biped_pin.walking.backends import reference

    real = reference.compiled_closed_loop

    def announced(*args):
        COMPILE_LOG.info("compiling stage for this robot's shape (once; about 5 s)")
        return real(*args)

    monkeypatch.setattr(reference, "compiled_closed_loop", announced)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)  # a terminal's stderr
    handlers = list(COMPILE_LOG.handlers)
    assert main(["walk", "--steps", "1", "--out", str(tmp_path / "w")]) == 0
    err = capsys.readouterr().err
    assert "biped-pin: compiling stage for this robot's shape" in err
    assert COMPILE_LOG.handlers == handlers


@pytest.mark.parametrize(
    "argv",
    [
        ["walk", "--perturb", ""],
        ["walk", "--gait", " "],
        ["walk", "--out", ""],
        ["walk", "--kick", "1:0.1,0,0", "--kick", ""],
        ["optimize", "--config", ""],
        ["analyze", "--scheduler", ""],
        ["library", "--speeds", ""],
        ["info", "--urdf", ""],
    ],
)
def test_an_option_given_empty_is_refused_not_ignored(capsys, argv):
    """The class: an option given a blank text (a script's unset variable) is named and
    refused before any work, never taken as if it were not given."""
    code, _out, err = run(capsys, *argv)
    assert code == 2
    line = one_line_error(err)
    assert f"{argv[-2]} is empty" in line


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_terminated_command_takes_its_worker_processes_with_it(tmp_path, sig):
    """The class: a command ended by SIGTERM or SIGHUP (a scheduler, a closed terminal) ends
    as on Ctrl+C: no worker process of it outlives it."""
    psutil = pytest.importorskip("psutil")
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    argv = [sys.executable, "-m", "biped_pin", "analyze", "--workers", "2", "--steps", "40"]
    argv += ["--basin-points", "25", "--out", str(tmp_path / "out")]
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    def walking(children) -> bool:  # two workers with a second of CPU each: mid-study
        try:
            return len(children) >= 2 and all(c.cpu_times().user > 1.0 for c in children)
        except psutil.Error:
            return False

    try:
        parent = psutil.Process(proc.pid)
        deadline = time.monotonic() + 240.0
        workers: list = []
        while time.monotonic() < deadline and not walking(workers) and proc.poll() is None:
            time.sleep(0.2)
            workers = parent.children(recursive=True)
        assert walking(workers), "the command's workers are walking"
        proc.send_signal(sig)
        proc.wait(timeout=60)
        _, still = psutil.wait_procs(workers, timeout=10)
        assert not still, f"workers outlived the command: {still}"
        assert not (tmp_path / "out").exists()  # an interrupted analysis writes nothing
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _numeric_options():
    """Every numeric option of every subcommand with its Ranged type (the class)."""
    from biped_pin.cli import build_parser
    from biped_pin.cli.parser import Ranged

    parser = build_parser()
    for name, command in parser.commands.items():
        for action in command._actions:
            if isinstance(action.type, Ranged):
                yield name, action.option_strings[-1], action.type


NUMERIC = sorted({(c, o): r for c, o, r in _numeric_options()}.items())


def test_every_numeric_option_has_a_documented_range():
    from biped_pin.cli import build_parser

    parser = build_parser()
    typed = {
        (name, a.option_strings[-1])
        for name, command in parser.commands.items()
        for a in command._actions
        if a.type in (int, float)
    }
    assert not typed, f"numeric options without a range: {sorted(typed)}"
    assert len(NUMERIC) >= 20
    for (command, option), ranged in NUMERIC:
        help_text = next(
            a.help for a in parser.commands[command]._actions if option in a.option_strings
        )
        assert f"range {ranged.describe()}" in help_text


@pytest.mark.parametrize(("key", "ranged"), NUMERIC, ids=[f"{c} {o}" for (c, o), _ in NUMERIC])
def test_a_number_beyond_its_range_is_refused_before_any_work(capsys, key, ranged):
    command, option = key
    above = ranged.high * 10 + 1
    below = ranged.low if ranged.open_low else ranged.low - 1
    for value in (above, below, "nan", "inf"):
        argv = [
            command,
            option,
            str(int(value) if ranged.integer and isinstance(value, float) else value),
        ]
        code, _, err = run(capsys, *argv)
        assert code == 2, (argv, err)
        line = one_line_error(err)
        assert option in line and ranged.describe() in line


def test_walk_prints_its_table_before_it_draws_the_figures(monkeypatch, capsys, tmp_path):
    """The walk's own table comes first: the figures and the replay take longer than the walk
    (a newcomer waited 18 s for RABBIT's table)."""
    from biped_pin.cli import walk as cli_walk

    seen = {}

    def write(*args, **kwargs):
        seen["stdout"] = capsys.readouterr().out  # what was printed before the files

    monkeypatch.setattr(cli_walk, "_write", write)
    assert main(["walk", "--steps", "2", "--out", str(tmp_path / "w")]) == 0
    assert "status: completed: walked 2 steps" in seen["stdout"]
