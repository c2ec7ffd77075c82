"""Shared fixtures: where the real maps of ../shared/data are (tests using them skip when absent)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = (ROOT / ".." / "shared" / "data").resolve()


@pytest.fixture
def shared_data() -> Path:
    """../shared/data from the project root; skips the test (saying why) where it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real maps not present at {SHARED_DATA} (only in the project workspace)")
    return SHARED_DATA
