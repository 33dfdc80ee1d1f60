"""The command line's gait problem: a --config table with the options on top, built once by
GaitProblem.from_mapping."""

from __future__ import annotations

import pytest

import biped_pin
from biped_pin.cli import build_parser
from biped_pin.cli.common import UsageError, load_problem


def _args(*argv: str):
    return build_parser().parse_args(["optimize", *argv])


def test_the_options_go_on_top_of_the_config(tmp_path):
    config = tmp_path / "p.toml"
    config.write_text("[problem]\nmax_slope = 0.7\norder = 5\nscuff_band = [0.4, 0.6]\n")
    problem = load_problem(_args("--config", str(config), "--order", "6", "--mu", "0.5"))
    expected = biped_pin.GaitProblem.from_mapping(
        {"max_slope": 0.7, "order": 6, "scuff_band": [0.4, 0.6], "mu": 0.5}
    )
    assert problem == expected
    assert biped_pin.GaitProblem.toml_table(config) == {
        "max_slope": 0.7,
        "order": 5,
        "scuff_band": [0.4, 0.6],
    }
    assert load_problem(_args()) == biped_pin.GaitProblem()


def test_an_option_fixes_a_field_the_file_has_wrong(tmp_path):
    config = tmp_path / "p.toml"
    config.write_text("order = 2\n")  # no [problem] table: the whole file
    with pytest.raises(biped_pin.ParameterError, match="order"):
        load_problem(_args("--config", str(config)))
    assert load_problem(_args("--config", str(config), "--order", "4")).order == 4


def test_bad_configs(tmp_path):
    with pytest.raises(UsageError, match="config file not found"):
        load_problem(_args("--config", str(tmp_path / "missing.toml")))
    bad = tmp_path / "bad.toml"
    bad.write_text("[problem]\nbogus = 1\n")
    with pytest.raises(biped_pin.ParameterError, match="unknown GaitProblem fields"):
        load_problem(_args("--config", str(bad)))
    broken = tmp_path / "broken.toml"
    broken.write_text("order = \n")
    with pytest.raises(biped_pin.ParameterError, match="not valid TOML"):
        load_problem(_args("--config", str(broken)))
