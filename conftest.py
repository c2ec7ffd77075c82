"""Shared fixtures: where the real maps of ../shared/data are (tests using them skip when absent, and fail
under CI=true, where a missing data folder is a broken set-up rather than a laptop without the maps)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent
SHARED_DATA = (ROOT / ".." / "shared" / "data").resolve()


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """../shared/data from the project root; skips the test (saying why) where it is absent, fails under CI=true."""
    if not SHARED_DATA.is_dir():
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"CI=true but the real maps are not at {SHARED_DATA}: the CI set-up must provide them")
        pytest.skip(f"real maps not present at {SHARED_DATA} (only in the project workspace)")
    return SHARED_DATA


def pytest_collection_modifyitems(config, items):
    """DDS tests (marker ``ros``) get one rerun: discovery and delivery timing over real DDS depend on
    process scheduling on a loaded 2-core machine; a second failure still fails the suite."""
    for item in items:
        if item.get_closest_marker("ros") is not None and item.get_closest_marker("flaky") is None:
            item.add_marker(pytest.mark.flaky(reruns=1))
