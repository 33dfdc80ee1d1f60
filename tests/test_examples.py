"""Every script in examples/ runs as it is, from a clean working directory (and example 08, the
user's own robot, prints figures that say its gait verified and its walk completed)."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys

import pytest

from conftest import REPO_ROOT

pytestmark = [pytest.mark.slow]

EXAMPLES = sorted((REPO_ROOT / "examples").glob("*.py"))
#: Steps example 08 walks at least (the design's check walk is 10).
MIN_WALK_STEPS = 10


def _figure(pattern: str, text: str) -> re.Match:
    found = re.search(pattern, text, re.MULTILINE)
    assert found, f"no line matching {pattern!r} in:\n{text}"
    return found


def _check_your_robot(out: str) -> None:
    """Example 08's figures say what they claim: the gait verified, every step walked, every
    Poincare eigenvalue inside the unit circle, the speed the problem's."""
    assert "--- figures ---" in out, out
    figures = out.split("--- figures ---", 1)[1]
    assert _figure(r"^gait verified: (\w+)$", figures).group(1) == "yes"
    walk = _figure(r"^walk: (.+), (\d+) of (\d+) steps$", figures)
    assert walk.group(1) == "completed" and walk.group(2) == walk.group(3), walk.group(0)
    assert int(walk.group(2)) >= MIN_WALK_STEPS
    moduli = [float(v) for v in _figure(r"^Poincare eigenvalue moduli: (.+)$", figures)[1].split()]
    assert moduli and max(moduli) < 1.0, moduli
    assert _figure(r"^stable: (\w+)$", figures).group(1) == "True"
    speed = _figure(r"^speed: (\S+) m/s \(target (\S+) m/s; walked (\S+) m/s\)$", figures)
    orbit, target, walked = (float(v) for v in speed.groups())
    assert abs(orbit - target) < 0.01 * target and abs(walked - orbit) < 1e-3 * orbit
    cost = float(_figure(r"^cost: (\S+) N\^2 m s", figures).group(1))
    period = float(_figure(r"^period: (\S+) s;", figures).group(1))
    assert math.isfinite(cost) and cost > 0 and math.isfinite(period) and period > 0
    assert _figure(r"^verified walk: (\w+)$", figures).group(1) == "yes"


#: What an example's output must say, beside its exit status 0, by script name.
OUTPUT_CHECKS = {"08_your_robot.py": _check_your_robot}


def test_there_are_examples():
    assert EXAMPLES, "examples/ holds no scripts"


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(script, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg", BIPED_PIN_EXAMPLE_OUT=str(tmp_path))
    proc = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, f"{script.name} failed:\n{proc.stdout}\n{proc.stderr}"
    assert proc.stdout.strip(), f"{script.name} printed nothing"
    check = OUTPUT_CHECKS.get(script.name)
    if check is not None:
        check(proc.stdout)


def test_the_output_checks_name_examples():
    assert set(OUTPUT_CHECKS) <= {p.name for p in EXAMPLES}


#: Example 08's figures as one run printed them (the check's own test).
EXAMPLE_08_FIGURES = (
    "--- figures ---\n"
    "cost: 539.79 N^2 m s (torque_squared)\n"
    "speed: 0.6990 m/s (target 0.7 m/s; walked 0.6990 m/s)\n"
    "period: 0.5501 s; step length 0.3845 m\n"
    "Poincare eigenvalue moduli: 0.7414 0.0001917 0.0001917 2.737e-05 1.589e-05 1.589e-05 "
    "9.964e-06 1.169e-06 7.656e-09\n"
    "spectral radius: 0.7414; zero-dynamics slope 0.7414\n"
    "stable: True\n"
    "walk: completed, 12 of 12 steps\n"
    "gait verified: yes\n"
    "verified walk: yes\n"
)


def test_example_08_check_refuses_a_walk_that_failed():
    """The check can fail: the figures of a walk that slipped after 3 steps are refused."""
    good = EXAMPLE_08_FIGURES
    _check_your_robot(good)
    for bad in (
        good.replace("walk: completed, 12 of 12 steps", "walk: stance foot slipped, 3 of 12 steps"),
        good.replace("gait verified: yes", "gait verified: no"),
        good.replace("moduli: 0.7414", "moduli: 1.2"),
    ):
        with pytest.raises(AssertionError):
            _check_your_robot(bad)
