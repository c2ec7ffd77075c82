"""Shared fixtures and the suite's scheduling: where the real maps of ../shared/data are (tests using them skip
when absent, and fail under CI=true, where a missing data folder is a broken set-up rather than a laptop without
the maps); under pytest-xdist each worker talks DDS in its own domain and the long tests start first."""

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


def xdist_worker() -> int | None:
    """This process's pytest-xdist worker number (gw3: 3), None outside a worker."""
    name = os.environ.get("PYTEST_XDIST_WORKER", "")
    return int(name[2:]) if name.startswith("gw") and name[2:].isdigit() else None


def pytest_configure(config):
    """Each xdist worker gets DDS domain ROS_DOMAIN_ID + its number (set before any test starts rclpy or a child
    process), so the DDS tests of two workers, sharing the one loopback of the private namespace, never meet."""
    worker = xdist_worker()
    if worker is not None:
        os.environ["ROS_DOMAIN_ID"] = str(int(os.environ.get("ROS_DOMAIN_ID", "42")) + worker)


def pytest_collection_modifyitems(config, items):
    """DDS tests (marker ``ros``) get one rerun: discovery and delivery timing over real DDS depend on
    process scheduling on a loaded 2-core machine; a second failure still fails the suite. Under xdist the
    modules holding a ``slow`` test go first (each module kept whole), so no worker starts a long test last."""
    for item in items:
        if item.get_closest_marker("ros") is not None and item.get_closest_marker("flaky") is None:
            item.add_marker(pytest.mark.flaky(reruns=1))
    if xdist_worker() is not None:
        slow = {item.path for item in items if item.get_closest_marker("slow") is not None}
        items.sort(key=lambda item: item.path not in slow)
