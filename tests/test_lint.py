"""The code base is clean under the ruff configuration of pyproject.toml."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from conftest import REPO_ROOT


def _ruff() -> list[str]:
    exe = shutil.which("ruff")
    if exe is None:
        pytest.fail("ruff is not installed; it is part of the test extra: pip install -e '.[test]'")
    return [exe]


def test_ruff_check():
    proc = subprocess.run([*_ruff(), "check", "."], cwd=REPO_ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_ruff_format():
    proc = subprocess.run(
        [*_ruff(), "format", "--check", "."], cwd=REPO_ROOT, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
