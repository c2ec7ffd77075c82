"""The shared_data fixture (conftest.py): a test needing ../shared/data skips where it is absent, fails under CI."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

NEEDS_DATA = "def test_needs_the_maps(shared_data):\n    assert shared_data.is_dir()\n"


def _run(tmp_path: Path, ci: str | None) -> subprocess.CompletedProcess:
    project = tmp_path / "project"          # ../shared/data of this copy does not exist
    project.mkdir(exist_ok=True)
    shutil.copy(ROOT / "conftest.py", project / "conftest.py")
    (project / "test_x.py").write_text(NEEDS_DATA)
    env = {k: v for k, v in os.environ.items() if k != "CI"} | {"PYTEST_DISABLE_PLUGIN_AUTOLOAD": "1"}
    if ci is not None:
        env["CI"] = ci
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs", "test_x.py"],
                          cwd=project, env=env, capture_output=True, text=True, timeout=120)


def test_missing_data_skips_outside_ci_and_fails_under_ci(tmp_path):
    local = _run(tmp_path, None)
    assert local.returncode == 0 and "1 skipped" in local.stdout and "real maps not present" in local.stdout
    ci = _run(tmp_path, "true")
    assert ci.returncode == 1 and "1 error" in ci.stdout and "CI=true but the real maps are not at" in ci.stdout
