"""``biped-pin crosscheck``: MuJoCo against the rigid prediction from the command line.

Exit codes as every subcommand's: 0 when every MuJoCo walk completed, 1 when one fell, 2 on bad
input with one line on stderr. The walks are short (2 steps) to keep the suite quick.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging

import pytest
from test_cli import run

import biped_pin
from biped_pin.cli import main

pytestmark = [pytest.mark.mujoco, pytest.mark.slow]

pytest.importorskip("mujoco")

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def crosscheck_run(tmp_path_factory):
    """One sweep of two time constants, 2 steps each, with the figure and the replays."""
    out = tmp_path_factory.mktemp("crosscheck")
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = main(
            ["crosscheck", "--steps", "2", "--contact-timeconst", "0.002", "0.02", "--out",
             str(out), "--json"]
        )  # fmt: skip
    return code, json.loads(stdout.getvalue()), out


def test_sweep_writes_the_table_figure_and_replays(crosscheck_run, orbit):
    code, doc, out = crosscheck_run
    assert code == 0
    assert [p["contact_timeconst"] for p in doc["sweep"]] == [0.002, 0.02]
    assert all(p["status"] == "completed" and len(p["steps"]) == 2 for p in doc["sweep"])
    # The prediction is the zero dynamics' orbit (computed independently here).
    assert doc["prediction"]["period"] == pytest.approx(orbit.period, rel=1e-12)
    stiff, soft = doc["sweep"]
    assert stiff["period_error"] == pytest.approx(stiff["period"] / orbit.period - 1, rel=1e-9)
    assert abs(stiff["period_error"]) < abs(soft["period_error"])
    assert doc["model_check"]["mass_matrix"] <= doc["model_check"]["tolerance"]
    assert (out / "crosscheck.png").read_bytes()[:8] == PNG_SIGNATURE
    page = (out / "crosscheck.html").read_text(encoding="utf-8")
    assert "rigid.html" in page and "mujoco.html" in page
    for name in ("rigid.html", "mujoco.html"):
        assert "biped-pin-hud" in (out / name).read_text(encoding="utf-8")


def test_text_output_has_the_table(capsys, tmp_path):
    code, out, _ = run(
        capsys, "crosscheck", "--steps", "1", "--contact-timeconst", "0.002", "--no-figures",
        "--no-html", "--out", str(tmp_path / "none"),
    )  # fmt: skip
    assert code == 0
    assert "MuJoCo against the rigid-impact prediction" in out
    assert "prediction" in out and "T = 0.002 s" in out
    assert not (tmp_path / "none").exists()  # nothing to write, no folder


def test_a_walk_that_falls_exits_1(capsys, tmp_path):
    """RABBIT's gait on a slippery floor (mu 0.05) does not keep its stance foot."""
    code, out, _ = run(
        capsys, "crosscheck", "--robot", "rabbit", "--steps", "1", "--contact-timeconst",
        "0.002", "--mu", "0.05", "--no-figures", "--no-html",
    )  # fmt: skip
    assert code == 1
    assert "stance foot slipped" in out or "fell" in out


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--contact-timeconst", "0.0001"], "twice the time step"),
        (["--contact-timeconst", "-1"], "--contact-timeconst"),
        (["--retraction-band", "sometimes"], "--retraction-band"),
        (["--retraction-band", "0.7:0.2"], "retraction_band"),
        (["--impedance", "0.9,0.95"], "--impedance"),
        (["--impedance", "0.9,2,0.001"], "contact_impedance"),
        (["--timestep", "0"], "timestep"),
        (["--robot", "rabbit", "--urdf", "x.urdf"], "either --robot or --urdf"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, match):
    code, out, err = run(capsys, "crosscheck", "--no-figures", "--no-html", *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and match in err
    assert out == ""


def test_help_lists_the_subcommand(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "crosscheck" in out
    code, out, _ = run(capsys, "crosscheck", "--help")
    assert code == 0 and "--contact-timeconst" in out and "--retraction-band" in out


def test_the_package_reexports_the_layer():
    import biped_pin.mujoco as layer

    assert callable(layer.crosscheck) and callable(layer.mujoco_walk)
    assert issubclass(biped_pin.DependencyError, ImportError)


def test_crosscheck_says_each_walk_of_its_sweep(biped, controller, caplog):
    from biped_pin.mujoco import crosscheck

    with caplog.at_level(logging.INFO, logger="biped_pin.progress"):
        crosscheck(biped, controller, (0.002, 0.02), steps=1)
    lines = [r.getMessage() for r in caplog.records if r.name == "biped_pin.progress"]
    assert lines == [
        "crosscheck: the rigid walk, 1 steps (scipy backend)",
        "crosscheck: MuJoCo walk 1/2, contact time constant 0.002 s, 1 steps",
        "crosscheck: MuJoCo walk 2/2, contact time constant 0.02 s, 1 steps",
    ]
