"""Shared fixtures; puts this folder on sys.path for the symbolic reference module."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import biped_pin

REPO_ROOT = Path(__file__).resolve().parents[1]


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    """``biped_pin.cli.main(argv)`` -> (exit code, stdout, stderr); argparse's SystemExit
    counts as a code. The CLI tests' one way of running a command."""
    from biped_pin.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="session")
def biped() -> biped_pin.ThreeLinkBiped:
    return biped_pin.ThreeLinkBiped()


@pytest.fixture(scope="session")
def gait() -> biped_pin.BezierGait:
    """The shipped gait."""
    return biped_pin.default_gait()


@pytest.fixture(scope="session")
def controller(biped, gait) -> biped_pin.FeedbackLinearization:
    """The default controller on the shipped gait."""
    return biped_pin.FeedbackLinearization(biped, gait)


@pytest.fixture(scope="session")
def orbit(biped, gait) -> biped_pin.PeriodicOrbit:
    """The shipped gait's periodic orbit (it exists and is stable)."""
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    assert orbit.exists and orbit.stable, orbit.message
    return orbit


@pytest.fixture(scope="session")
def setup(gait, controller, orbit):
    """(gait, controller, orbit) of the shipped gait."""
    return gait, controller, orbit


@pytest.fixture(scope="session")
def rabbit() -> biped_pin.PlanarBiped:
    """The shipped RABBIT (5 links, knees, 4 motors)."""
    return biped_pin.rabbit()
