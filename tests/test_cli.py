"""The command line: exit codes, text and JSON output."""

from __future__ import annotations

import json

import numpy as np

from biped_pin.cli import SAMPLE_X_MINUS, main


def test_info_prints_model_mass_matrix_and_impact(capsys, biped):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "three_link_biped" in out
    assert "Mass matrix" in out
    assert "impulse" in out


def test_default_command_is_info(capsys):
    assert main([]) == 0
    assert "Mass matrix" in capsys.readouterr().out


def test_info_json_is_consistent_with_the_model(capsys, biped):
    assert main(["info", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(data["mass_matrix"], biped.mass_matrix(data["q"]))
    np.testing.assert_allclose(
        data["impact"]["x_plus"], biped.impact_map(np.array(SAMPLE_X_MINUS)).x_plus
    )


def test_missing_urdf_gives_exit_code_2_and_one_line(capsys, tmp_path):
    assert main(["info", "--urdf", str(tmp_path / "nope.urdf")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not found" in err[0]
