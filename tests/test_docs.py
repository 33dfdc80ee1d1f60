"""The API reference builds from the docstrings with the README's one command."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "build_docs.py"


@pytest.mark.slow
def test_api_reference_builds(tmp_path):
    out = tmp_path / "site"
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    pages = {p.relative_to(out).as_posix() for p in out.rglob("*.html")}
    for page in (
        "biped_pin.html",
        "biped_pin/robot/model.html",
        "biped_pin/hzd/zero_dynamics.html",
        "biped_pin/walking/simulation.html",
        "biped_pin/views/visualization.html",
        "biped_pin/mujoco/walk.html",
    ):
        assert page in pages, sorted(pages)
    model = (out / "biped_pin/robot/model.html").read_text(encoding="utf-8")
    assert "PlanarBiped" in model and "stance_dynamics" in model
    assert "Warn" not in proc.stderr, proc.stderr
    assert "biped_pin/views/_meshcat_server.html" not in pages  # private modules stay out
