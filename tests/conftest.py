"""Shared fixtures; puts this folder on sys.path for the symbolic reference module."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import biped_pin

REPO_ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def biped() -> biped_pin.ThreeLinkBiped:
    return biped_pin.ThreeLinkBiped()
