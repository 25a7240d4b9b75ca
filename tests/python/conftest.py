"""Shared fixtures of the Python tests."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parent / "data"

# The package is importable once installed (maturin develop / pip install -e .); running from
# a fresh checkout works too.
if str(ROOT / "python") not in sys.path:
    sys.path.insert(0, str(ROOT / "python"))


@pytest.fixture
def small_toml() -> Path:
    """A small lumped-winder scenario file (0.5 s of physics)."""
    return DATA / "small-winder.toml"


@pytest.fixture
def small_scenario(small_toml):
    from contactroll import load_scenario

    return load_scenario(small_toml)
