"""Shared paths: the repository's model files and example scripts."""

import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODELS = ROOT / "examples" / "models"
sys.path.insert(0, str(ROOT / "examples" / "python"))


@pytest.fixture
def models() -> pathlib.Path:
    return MODELS
