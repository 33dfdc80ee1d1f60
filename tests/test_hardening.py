"""Bad input gets the package's own errors, walks are bounded, and outcomes do not depend on
where the integrator's steps fall."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import biped_pin
from biped_pin import BipedError
from biped_pin.cli import main
from biped_pin.hzd import bezier

#: The shipped 3-link biped's description (a URDF on the command line needs one).
_THREE_LINK_TOML = biped_pin.shipped_robot_files("three_link")[1]


@pytest.fixture(scope="module")
def three(biped, gait, controller, orbit):
    return biped, gait, controller, gait.state(gait.theta_plus, orbit.dtheta_plus)


BAD_CALLS = {
    "phase of a string": lambda b, g, c, x: g.phase("abc"),
    "h of a string": lambda b, g, c, x: g.h("x"),
    "h of NaN": lambda b, g, c, x: g.dh(math.nan),
    "h of a bool": lambda b, g, c, x: g.ddh(True),
    "state at NaN": lambda b, g, c, x: g.state(math.nan, -1.0),
    "state of a string": lambda b, g, c, x: g.state("0", -1.0),
    "controller without a gait": lambda b, g, c, x: biped_pin.FeedbackLinearization(b, None),
    "controller without a robot": lambda b, g, c, x: biped_pin.FeedbackLinearization(None, g),
    "controller gain as text": lambda b, g, c, x: biped_pin.FeedbackLinearization(b, g, kp="1"),
    "options as a dict": lambda b, g, c, x: biped_pin.simulate(b, c, x, 1, options={"rtol": 1}),
    "perturbation not callable": lambda b, g, c, x: biped_pin.simulate(b, c, x, 2, perturbation=5),
    "unknown option": lambda b, g, c, x: biped_pin.simulate(b, c, x, 1, warp=2),
    "steps as a float": lambda b, g, c, x: biped_pin.simulate(b, c, x, 2.0),
    "robot as an int": lambda b, g, c, x: biped_pin.ThreeLinkBiped(123),
    "problem with text": lambda b, g, c, x: biped_pin.GaitProblem(target_speed="fast"),
    "torque as text": lambda b, g, c, x: biped_pin.GaitProblem(max_torque="100"),
    "start of letters": lambda b, g, c, x: biped_pin.GaitProblem(start=["a"] * 6),
    "mu as a bool": lambda b, g, c, x: biped_pin.GaitProblem(mu=True),
    "scuff band of three": lambda b, g, c, x: biped_pin.GaitProblem(scuff_band=(0.1, 0.2, 0.3)),
    "scuff band a number": lambda b, g, c, x: biped_pin.SimulationOptions(scuff_band=0.5),
    "record mode unknown": lambda b, g, c, x: biped_pin.SimulationOptions(record="some"),
    "kicks of letters": lambda b, g, c, x: biped_pin.kick_study(b, c, [["a"] * 6]),
    "kicks of None": lambda b, g, c, x: biped_pin.kick_study(b, c, None),
    "kicks without a controller": lambda b, g, c, x: biped_pin.kick_study(b, None, [[0.0] * 6]),
    "Poincare without a controller": lambda b, g, c, x: biped_pin.poincare_analysis(b, None),
    "optimize without a robot": lambda b, g, c, x: biped_pin.optimize_gait(None),
    "save a non-gait": lambda b, g, c, x: biped_pin.save_gait("/nonexistent/x.json", None),
    "zero dynamics without a gait": lambda b, g, c, x: biped_pin.ZeroDynamics(b, None),
    "restricted map of text": lambda b, g, c, x: biped_pin.ZeroDynamics(b, g).restricted_map("a"),
    "impact of text": lambda b, g, c, x: b.impact_map("abc"),
    "walk of 10^6 steps": lambda b, g, c, x: biped_pin.simulate(b, c, x, 10**6),
    "full record of 10^4 steps": lambda b, g, c, x: biped_pin.simulate(b, c, x, 10**4),
    "configuration of text": lambda b, g, c, x: g.configuration("x"),
    "phase of theta as text": lambda b, g, c, x: g.phase_of_theta("x"),
    "fast path of text": lambda b, g, c, x: g.evaluate("x"),
    "fast path of NaN": lambda b, g, c, x: g.evaluate(math.nan),
    "phase of NaN": lambda b, g, c, x: g.phase([math.nan, 0.0, 3.0]),
    "phase of booleans": lambda b, g, c, x: g.phase([True, False, True]),
    "velocity of mismatched shapes": lambda b, g, c, x: g.velocity([1.0, 2.0], [1.0, 2.0, 3.0]),
    "load a None path": lambda b, g, c, x: biped_pin.load_gait(None),
    "save to a None path": lambda b, g, c, x: biped_pin.save_gait(None, g, b),
    "standing stride of text": lambda b, g, c, x: b.standing_configuration(stride="x"),
    "standing stride of NaN": lambda b, g, c, x: b.standing_configuration(stride=math.nan),
    "standing stride of 100 rad": lambda b, g, c, x: b.standing_configuration(stride=100.0),
    "Bezier of text": lambda b, g, c, x: bezier.bezier("abc", 0.5),
    "Bernstein of order -1": lambda b, g, c, x: bezier.bernstein(-1, 0.5),
    "gait of order 1000": lambda b, g, c, x: biped_pin.BezierGait(np.zeros((2, 1001)), 0.2, -0.2),
    "problem of order 1000": lambda b, g, c, x: biped_pin.GaitProblem(order=1000),
    "problem of 10^9 nodes": lambda b, g, c, x: biped_pin.GaitProblem(nodes=10**9),
    "problem of 10^12 iterations": lambda b, g, c, x: biped_pin.GaitProblem(max_iterations=10**12),
    "zero dynamics of 10^8 nodes": lambda b, g, c, x: biped_pin.ZeroDynamics(b, g, nodes=10**8),
    "kicks with a progress number": lambda b, g, c, x: biped_pin.kick_study(
        b, c, [[0.0] * 6], progress=5
    ),
    "kicks with options as a dict": lambda b, g, c, x: biped_pin.kick_study(
        b, c, [[0.0] * 6], options={"guard": "bogus"}
    ),
    "kicks with 10^6 workers": lambda b, g, c, x: biped_pin.kick_study(
        b, c, [[0.0] * 6], workers=10**6
    ),
    "10^7 kicks": lambda b, g, c, x: biped_pin.kick_study(b, c, np.zeros((10**7, 6)), 3),
    "basin points a number": lambda b, g, c, x: biped_pin.basin_of_attraction(b, c, points=5),
    "basin of 10^10 points": lambda b, g, c, x: biped_pin.basin_of_attraction(
        b, c, points=(10**5, 10**5)
    ),
    "basin ranges as text": lambda b, g, c, x: biped_pin.basin_of_attraction(b, c, ranges="x"),
    "basin range reversed": lambda b, g, c, x: biped_pin.basin_of_attraction(
        b, c, ranges=((1.0, 0.0), (0.0, 1.0))
    ),
    "basin range of NaN": lambda b, g, c, x: biped_pin.basin_of_attraction(
        b, c, ranges=((math.nan, 0.0), (0.0, 1.0))
    ),
    "mismatch variants a number": lambda b, g, c, x: biped_pin.mismatch_study(b, c, 5),
    "phase portrait of None": lambda b, g, c, x: biped_pin.phase_portrait(None),
    "phase portrait of text": lambda b, g, c, x: biped_pin.phase_portrait("walk"),
    "design robot of None": lambda b, g, c, x: biped_pin.design_robot(None),
    "invariance residual of None": lambda b, g, c, x: biped_pin.impact_invariance_residual(b, None),
    "constraints of text": lambda b, g, c, x: biped_pin.evaluate_gait_constraints(
        "zd", biped_pin.GaitProblem()
    ),
    "constraints without a problem": lambda b, g, c, x: biped_pin.evaluate_gait_constraints(
        biped_pin.ZeroDynamics(b, g), None
    ),
    "scuff band of None": lambda b, g, c, x: biped_pin.default_scuff_band(None),
    "simulate mu as a bool": lambda b, g, c, x: biped_pin.simulate(b, c, x, 1, mu=True),
    "options mu as a bool": lambda b, g, c, x: biped_pin.SimulationOptions(mu=True),
    "hip height above standing": lambda b, g, c, x: biped_pin.SimulationOptions(min_hip_height=5),
    "robot written outside its folder": lambda b, g, c, x: biped_pin.write_robot(
        "/tmp", "../evil", b.urdf_xml, b.description
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_CALLS))
def test_bad_input_raises_the_packages_own_error(three, case):
    with pytest.raises(BipedError) as info:
        BAD_CALLS[case](*three)
    assert str(info.value)  # a message that says what was wrong


def test_deeply_nested_gait_file(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000, encoding="utf-8")
    with pytest.raises(biped_pin.GaitError, match="nested too deeply"):
        biped_pin.load_gait(path)


def test_a_long_walk_is_bounded_in_time_and_memory(three):
    biped, _, controller, x0 = three
    walk = biped_pin.simulate(
        biped, controller, x0, 1000, record="touchdowns", max_walk_duration=5.0
    )
    assert walk.status is biped_pin.WalkStatus.TIME_LIMIT
    assert "max_walk_duration" in walk.message
    assert walk.steps[-1].t[-1] == pytest.approx(5.0, abs=1e-12)  # ends at the limit itself
    assert all(s.t.size == 2 for s in walk.steps)  # only each step's ends are kept
    full = biped_pin.simulate(biped, controller, x0, 3)
    short = biped_pin.simulate(biped, controller, x0, 3, record="touchdowns")
    for a, b in zip(full.steps, short.steps, strict=True):  # the same walk, less kept
        np.testing.assert_array_equal(a.x_minus, b.x_minus)
        assert b.period == a.period
        # Figures of the whole step come from every sample, whatever was kept.
        assert b.work == a.work and b.peak_torque == a.peak_torque
        assert b.max_friction_ratio == a.max_friction_ratio
    assert short.cost_of_transport == full.cost_of_transport
    # ... and they are those of the full record's samples (trapezoid, max).
    a = full.steps[1]
    power = np.abs(a.u * (a.x[:, biped.nq :] @ biped.input_matrix)).sum(axis=1)
    assert a.work == pytest.approx(np.trapezoid(power, a.t), rel=1e-12)
    assert a.peak_torque == np.abs(a.u).max()
    assert a.max_friction_ratio == a.friction_ratio.max()


def test_steps_may_be_any_integer_type(three):
    biped, _, controller, x0 = three
    walk = biped_pin.simulate(biped, controller, x0, np.int64(2))
    assert walk.completed and len(walk.steps) == 2


def test_contact_is_checked_only_up_to_the_located_touchdown(rabbit):
    """RABBIT's shipped gait: past touchdown, with the foot under the ground, the stance force
    leaves the friction cone; a sample there must not end the walk (it did before)."""
    gait = biped_pin.rabbit_gait()
    orbit = biped_pin.ZeroDynamics(rabbit, gait).periodic_orbit()
    controller = biped_pin.FeedbackLinearization(rabbit, gait)
    walk = biped_pin.simulate(rabbit, controller, gait.state(gait.theta_plus, orbit.dtheta_plus), 3)
    assert walk.completed, walk.message
    step = walk.steps[0]
    assert step.friction_ratio.max() < 0.6  # inside the cone up to touchdown
    # Continue the same closed loop 20 ms past touchdown without the impact: the foot goes
    # under the ground and the ratio exceeds mu, so a step-size-dependent check would fail.
    n = rabbit.nq

    def rhs(t, x):
        return controller.closed_loop(x)[0]

    past = solve_ivp(rhs, (0.0, 0.02), step.x_minus, rtol=1e-9, atol=1e-10, max_step=1e-3)
    ratios = []
    for x in past.y.T:
        ddq = controller.closed_loop(x)[0][n:]
        st = rabbit.stance_dynamics(x[:n], x[n:])
        ft, fn = st.grf_matrix @ ddq + st.grf_bias
        ratios.append(abs(ft) / fn if fn > 0 else math.inf)
    assert max(ratios) > 0.6
    assert rabbit.swing_foot_position(past.y[:n, -1])[1] < 0.0


# ------------------------------------------------------------------------------- the CLI
def _cli(*args, cwd=None):
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "biped_pin", *args],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        cwd=cwd,
    )


@pytest.mark.parametrize("hold", ["-5", "nan", "inf", "soon", "1e300"])
def test_view_hold_must_be_finite_seconds(hold):
    proc = _cli("view", "--no-browser", "--hold", hold)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "--hold" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    "argv",
    [["walk", "--gait", "/nonexistent.json"], ["view", "--hold", "-1"], ["info", "--robot", "x"]],
)
def test_json_bad_input_prints_a_json_error_object(argv):
    import json

    proc = _cli(*argv, "--json")
    assert proc.returncode == 2
    data = json.loads(proc.stdout)
    assert data["exit_code"] == 2 and data["error"]
    assert proc.stderr.strip().startswith("biped-pin: error:")


def test_version():
    proc = _cli("--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"biped-pin {biped_pin.__version__}"


def test_optimize_out_problems_are_found_before_the_run(tmp_path):
    folder = tmp_path / "a_folder"
    folder.mkdir()
    proc = _cli("optimize", "--out", str(folder))
    assert proc.returncode == 2 and "is a folder" in proc.stderr


@pytest.mark.parametrize(
    "argv",
    [
        ["optimize", "--order", "1000"],
        ["analyze", "--basin-points", "100000"],
        ["walk", "--steps", "6000"],
    ],
)
def test_requests_beyond_the_bounds_are_one_line_errors(argv, tmp_path):
    proc = _cli(*argv, "--out", str(tmp_path / "out"))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()


def test_a_walk_with_nothing_to_write_makes_no_folder(tmp_path):
    out = tmp_path / "table_only"
    proc = _cli("walk", "--steps", "2", "--no-figures", "--no-html", "--out", str(out))
    assert proc.returncode == 0 and "walked 2 steps" in proc.stdout
    assert not out.exists()


def test_a_walk_that_cannot_start_leaves_no_folder(tmp_path):
    out = tmp_path / "figures"
    proc = _cli("walk", "--out", str(out), "--perturb", "0,0,0,0,0,x")
    assert proc.returncode == 2
    assert not out.exists()


def test_a_urdf_with_a_12_mb_comment_loads_quietly(tmp_path, biped):
    from biped_pin.robot.writers import shipped_urdf_path

    text = shipped_urdf_path().read_text(encoding="utf-8")
    big = text.replace(
        '<robot name="three_link_biped">',
        '<robot name="three_link_biped">\n<!-- ' + "x" * 12_000_000 + " -->",
        1,
    )
    path = tmp_path / "big.urdf"
    path.write_text(big, encoding="utf-8")
    proc = _cli("info", "--urdf", str(path), "--description", str(_THREE_LINK_TOML), "--json")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # no parser noise
    np.testing.assert_allclose(
        biped_pin.ThreeLinkBiped(path).mass_matrix([0.1, 0.2, 3.0]),
        biped.mass_matrix([0.1, 0.2, 3.0]),
    )


def test_parser_noise_stays_out_of_the_one_error_line(tmp_path):
    """A URDF that urdfdom complains about: one line on stderr, the package's own."""
    from biped_pin.robot.writers import shipped_urdf_path

    text = shipped_urdf_path().read_text(encoding="utf-8")
    bad = text.replace('<mass value="5.0"/>', '<mass value="heavy"/>', 1)
    path = tmp_path / "bad.urdf"
    path.write_text(bad, encoding="utf-8")
    proc = _cli("info", "--urdf", str(path), "--description", str(_THREE_LINK_TOML))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("biped-pin: error:")


# ------------------------------------------------------------------- review findings, HZD
def test_rabbit_leg_length_variants_are_walked_not_tripped_at_the_start(rabbit):
    """A longer thigh starts with the swing toe a hair under the ground, rising: not a trip."""
    gait = biped_pin.rabbit_gait()
    controller = biped_pin.FeedbackLinearization(rabbit, gait)
    study = biped_pin.mismatch_study(
        rabbit,
        controller,
        {"thigh 0.41 m": biped_pin.RabbitParameters(thigh_length=0.41)},
        steps=4,
        workers=1,
    )
    (trial,) = study.trials
    assert trial.steps_completed >= 1, trial.status


def test_an_infeasible_start_is_a_parameter_error(rabbit):
    with pytest.raises(biped_pin.ParameterError, match="start does not give a gait"):
        biped_pin.optimize_gait(rabbit, biped_pin.GaitProblem(theta_minus_bounds=(1.1, 1.2)))


def test_a_scuff_band_over_the_whole_step_is_handled(biped):
    res = biped_pin.optimize_gait(
        biped, biped_pin.GaitProblem(scuff_band=(0.0, 1.0), max_iterations=3)
    )
    assert not any("clearance" in c.name for c in res.constraints)


def test_a_phase_variable_that_is_not_zero_at_standing(tmp_path, rabbit):
    """RABBIT's description without the -pi offset: the same robot, the phase shifted by pi."""
    from biped_pin import RobotDescription, shipped_robot_files

    urdf, toml = shipped_robot_files("rabbit")
    text = toml.read_text(encoding="utf-8").replace("offset = -3.141592653589793\n", "")
    shifted = tmp_path / "rabbit_no_offset.toml"
    shifted.write_text(text, encoding="utf-8")
    robot = biped_pin.load_robot(urdf, shifted)
    assert RobotDescription.from_toml(shifted).phase.offset == 0.0
    gait = biped_pin.rabbit_gait()
    moved = biped_pin.BezierGait(
        gait.alpha,
        gait.theta_plus + math.pi,
        gait.theta_minus + math.pi,
        outputs=biped_pin.OutputMap.of_robot(robot),
    )
    orbit = biped_pin.ZeroDynamics(robot, moved).periodic_orbit()
    controller = biped_pin.FeedbackLinearization(robot, moved)
    walk = biped_pin.simulate(
        robot, controller, moved.state(moved.theta_plus, orbit.dtheta_plus), 3
    )
    assert walk.completed, walk.message
    design = biped_pin.GaitDesign(robot, biped_pin.GaitProblem())
    low, high = biped_pin.hzd.problem.DEFAULT_STEP_ANGLE_RANGE
    assert design.theta_bounds == pytest.approx((math.pi + low, math.pi + high))


def test_the_cli_refuses_a_gait_designed_for_another_description(tmp_path):
    from biped_pin import shipped_robot_files
    from biped_pin.hzd.gait_io import rabbit_gait_path

    urdf, toml = shipped_robot_files("rabbit")
    moved = tmp_path / "rabbit_short_feet.toml"
    moved.write_text(
        toml.read_text(encoding="utf-8").replace("[0.0, 0.0, 0.4]", "[0.0, 0.0, 0.39]"),
        encoding="utf-8",
    )
    proc = _cli(
        "walk", "--urdf", str(urdf), "--description", str(moved), "--gait", str(rabbit_gait_path())
    )
    assert proc.returncode == 2 and "another description" in proc.stderr


# ------------------------------------------------------- outputs checked before any work
@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["optimize", "--out", "{file}/gait.json"], "does not exist"),
        (["optimize", "--out", "{tmp}"], "is a folder"),
        (["library", "--speeds", "0.4:0.5:0.1", "--out", "{file}/lib.json"], "does not exist"),
        (
            ["library", "--speeds", "0.4:0.5:0.1", "--figures", "{file}/figs"],
            "is a file, not a folder",
        ),
        (["walk", "--out", "{file}"], "is a file, not a folder"),
        (["walk", "--out", "{file}/sub"], "is a file, not a folder"),
        (["analyze", "--out", "{file}/sub"], "is a file, not a folder"),
    ],
)
def test_an_output_that_cannot_be_written_is_refused_before_any_work(
    capsys, tmp_path, monkeypatch, argv, needle
):
    """The class: --out/--figures that cannot be written are found before the optimizer, the
    library or a walk starts (each would fail this test if it ran)."""
    import biped_pin.cli.analyze
    import biped_pin.cli.design
    import biped_pin.cli.walk
    import biped_pin.walking.library

    def no_work(*args, **kwargs):
        raise AssertionError("work started before the output was checked")

    for module, name in [
        (biped_pin.cli.design, "optimize_gait"),
        (biped_pin.cli.walk, "walk_from_orbit"),
        (biped_pin.cli.analyze, "analyze"),
    ]:
        monkeypatch.setattr(module, name, no_work)
    monkeypatch.setattr(biped_pin.walking.library, "build_library", no_work)
    blocker = tmp_path / "a-file"
    blocker.write_text("x", encoding="utf-8")
    args = [a.replace("{file}", str(blocker)).replace("{tmp}", str(tmp_path)) for a in argv]
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2
    assert needle in err and len(err.strip().splitlines()) == 1, err


def test_out_through_dot_dot_makes_no_folder_on_the_way(capsys, tmp_path):
    out = tmp_path / "a" / ".." / "b"
    assert main(["walk", "--steps", "1", "--no-figures", "--out", str(out)]) == 0
    assert (tmp_path / "b" / "walk.html").is_file()
    assert not (tmp_path / "a").exists()


@pytest.mark.parametrize(("command", "fail_at"), [("walk", 3), ("analyze", 2)])
def test_a_failing_figure_leaves_no_file_and_no_folder(
    capsys, tmp_path, monkeypatch, command, fail_at
):
    """The class: the figures and the replay appear together or not at all; the first figures
    written before the failing one are gone, and so is the folder the command made."""
    from biped_pin.views import plots
    from biped_pin.views.plots import PlotError

    calls = []

    def fails_on_third(fig, path):
        calls.append(path)
        if len(calls) == fail_at:
            raise PlotError(f"cannot write figure to {path}: disk full")
        return real(fig, path)

    real = plots.save_figure
    monkeypatch.setattr(plots, "save_figure", fails_on_third)
    out = tmp_path / "new" / "figs"
    extra = ["--steps", "2"] if command == "walk" else ["--steps", "3", "--basin-points", "3"]
    code = main([command, *extra, "--out", str(out)])
    assert code == 2
    assert len(calls) == fail_at  # figures were written before the failure
    assert not (tmp_path / "new").exists()
    assert "disk full" in capsys.readouterr().err


# ------------------------------------------------------------ inputs nested too deeply
DEEP = 100_000  # Python's parsers recurse: this deep a nesting was a RecursionError


def _deep_toml() -> str:
    return "x = " + "[" * DEEP + "]" * DEEP + "\n"


def _deep_json() -> str:
    return "[" * DEEP + "]" * DEEP


def test_deeply_nested_files_are_one_error_of_the_package_each(tmp_path):
    """The class: every file the package reads (descriptions, problem files and --config,
    gait files, libraries, journals), nested deeper than a parser recurses, is refused with
    the package's own error naming the file."""
    from biped_pin.walking.distributed import distribute

    description = tmp_path / "robot.toml"
    description.write_text(_deep_toml(), encoding="utf-8")
    with pytest.raises(biped_pin.ModelError, match="nested too deeply"):
        biped_pin.RobotDescription.from_toml(description)
    problem = tmp_path / "problem.toml"
    problem.write_text(_deep_toml(), encoding="utf-8")
    with pytest.raises(biped_pin.ParameterError, match="nested too deeply"):
        biped_pin.GaitProblem.from_toml(problem)
    for name, load in [("gait.json", biped_pin.load_gait), ("lib.json", biped_pin.load_library)]:
        path = tmp_path / name
        path.write_text(_deep_json(), encoding="utf-8")
        with pytest.raises(biped_pin.GaitError, match="nested too deeply"):
            load(path)
    journal = tmp_path / "j.jsonl"
    distribute(abs, [(1.0,)], journal=journal, workers=1)
    with open(journal, "a", encoding="utf-8") as fh:
        fh.write(_deep_json() + "\n{}\n")  # a malformed line, not the last one
    with pytest.raises(biped_pin.ParameterError, match="line 3 is malformed"):
        distribute(abs, [(1.0,), (2.0,)], journal=journal, workers=1)
    header = tmp_path / "h.jsonl"
    header.write_text(_deep_json() + "\n", encoding="utf-8")
    with pytest.raises(biped_pin.ParameterError, match="not a biped-pin journal"):
        distribute(abs, [(1.0,)], journal=header, workers=1)


@pytest.mark.parametrize("option", ["--config", "--description"])
def test_a_deeply_nested_toml_on_the_command_line_is_exit_2(capsys, tmp_path, option):
    path = tmp_path / "deep.toml"
    path.write_text(_deep_toml(), encoding="utf-8")
    argv = ["optimize", option, str(path), "--out", str(tmp_path / "g.json")]
    if option == "--description":
        argv += ["--urdf", str(biped_pin.shipped_robot_files("three_link")[0])]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "nested too deeply" in err and len(err.strip().splitlines()) == 1, err


# ------------------------------------------------------------------------ extreme values
@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["walk", "--kick", "0:1e308,0,0", "--steps", "2"], "--kick"),
        (["walk", "--perturb", "0,0,0,1e300,0,0", "--steps", "2"], "out of range"),
        (["walk", "--perturb", "1e300,0,0,0,0,0", "--steps", "2"], "out of range"),
        (["library", "--speeds", "1e-300:1:1e-300"], "1e+300 speeds"),
        (["library", "--speeds", "0.3:1e308:0.1"], "(0, 10] m/s"),
        (["library", "--speeds", "0.3:0.5:1e-12"], "speeds; a library holds at most"),
    ],
)
def test_extreme_values_are_one_line_errors_before_any_work(capsys, tmp_path, argv, needle):
    """The class: numbers far out of any robot's range (1e300 rad/s, a speed grid whose count
    overflows) are refused by the package, not by an OverflowError or the integrator."""
    if argv[0] == "walk":
        argv = [*argv, "--no-figures", "--no-html", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err


def test_states_out_of_range_are_state_errors_in_the_api(biped, controller, orbit, gait):
    from biped_pin.walking.batch import simulate_batch

    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    for i, value in [(3, 1e300), (0, -1e10)]:
        x = x0.copy()
        x[i] = value
        with pytest.raises(biped_pin.StateError, match=rf"x0\[{i}\]"):
            biped_pin.simulate(biped, controller, x, 1)
        with pytest.raises(biped_pin.StateError, match=rf"starts\[1\]\[{i}\]"):
            simulate_batch(biped, controller, np.vstack([x0, x]), 1, backend="scipy")

    def kick(k, x):
        x[4] = 1e308
        return x

    with pytest.raises(biped_pin.StateError, match="perturbed state"):
        biped_pin.simulate(biped, controller, x0, 2, perturbation=kick)


def test_numpys_warnings_of_a_failing_command_stay_out_of_stderr(capsys, monkeypatch, tmp_path):
    """The class: a command that meets a near-degenerate input (numpy divides by zero on the
    way, as the zero dynamics of a singular gait do) says its one-line error and nothing else:
    no numpy RuntimeWarning beside it. The degenerate computation is stood in for here."""
    import warnings

    import biped_pin.cli.walk as cli_walk

    def degenerate(*args, **kwargs):
        np.log(np.zeros(1))  # numpy: "divide by zero encountered in log"
        raise biped_pin.GaitError("the gait has no periodic orbit to start on")

    monkeypatch.setattr(cli_walk, "walk_from_orbit", degenerate)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        code = main(["walk", "--no-figures", "--no-html", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert not [w for w in seen if issubclass(w.category, RuntimeWarning)]
