"""Fixtures shared by the whole suite: the design model, the shipped libraries, a short walk.

Tests are grouped like the package (``tests/control/`` for ``gaitlib/control/`` and so on);
helpers only tests use (``numeric_text``) live in this folder, which pytest puts on the path.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from gaitlib.model.cassie import CassieModel, load_cassie

REPO_ROOT = Path(__file__).resolve().parents[1]
LIBRARY_DIR = REPO_ROOT / "library"
SCENARIO_DIR = REPO_ROOT / "recipes" / "scenarios"


@pytest.fixture(scope="session")
def robot() -> CassieModel:
    """gaitlib's Cassie design model (loaded once for the session; treat it as read-only)."""
    return load_cassie()


@pytest.fixture(scope="session")
def walking_library_path() -> Path:
    """The shipped library the controller walks on (``library/walking.h5``)."""
    return LIBRARY_DIR / "walking.h5"


@pytest.fixture(scope="session")
def paper_library_path() -> Path:
    """The shipped library of the paper's six gaits (``library/paper.h5``)."""
    return LIBRARY_DIR / "paper.h5"


@pytest.fixture(scope="session")
def walking_library(walking_library_path):
    """``library/walking.h5`` opened (read-only)."""
    from gaitlib.library import GaitLibrary

    return GaitLibrary.open(walking_library_path)


@pytest.fixture(scope="session")
def scenario_dir() -> Path:
    """The shipped scenario files (``recipes/scenarios``)."""
    return SCENARIO_DIR
