"""Every code block of the docs' Getting started page runs, in order, in an empty folder."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

PAGE = Path(__file__).resolve().parent.parent / "docs" / "getting-started.md"


def python_blocks(text: str) -> list[str]:
    """The ```python blocks of a Markdown page, in order."""
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def test_the_page_has_its_four_steps():
    blocks = python_blocks(PAGE.read_text(encoding="utf-8"))
    assert len(blocks) == 4, "walk, look, design, prove"


@pytest.mark.slow
def test_every_code_block_of_getting_started_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "getting_started"}
    for k, block in enumerate(python_blocks(PAGE.read_text(encoding="utf-8"))):
        exec(compile(block, f"{PAGE.name} block {k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "status: completed" in out
    assert (tmp_path / "walk.png").stat().st_size > 0
    assert (tmp_path / "walk.html").stat().st_size > 0
    assert (tmp_path / "my_gait.json").stat().st_size > 0
    assert namespace["analysis"].stable
    # The target speed is a constraint within GaitProblem.speed_tolerance (1 mm/s), held to
    # the solver's constraint tolerance (1e-8):
    assert abs(namespace["result"].orbit.speed - 0.6) <= 1e-3 + 1e-8
