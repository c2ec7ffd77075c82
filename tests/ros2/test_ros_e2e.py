"""End to end over real DDS: the server, sim-ros and two robot processes complete the short apartment mission.

Four separate processes in the private loopback namespace, talking only over ROS 2 topics: sim-ros
serves the simulated A1 and HSR behind Nav2-like topics and publishes /clock (4x real time), the
server plans and keeps the search map, each robot process runs its behavior tree through the HSR
(Nav2 bridge) plugin and LIVE perception. Both targets of the run must be found.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from live_bt.ros2.team_auth import TOKEN_FILE_ENV
from live_bt.testing.ros_standins import need_private_dds

# Four processes share two cores with the rest of the suite; a starved process can still miss the
# mission's time limit, so this one test gets up to two reruns (marked, reported by pytest as "rerun").
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.flaky(reruns=2)]

RUN = ["live_short", "--initial-condition", "2", "--targets", "1", "--time-limit", "300"]  # margin: timing is not
# deterministic across processes (in process this run ends at t = 83 s, over DDS it ended at 149 s and 182 s)


def test_server_sim_ros_and_two_robot_processes_find_both_targets(tmp_path):
    need_private_dds()
    out = tmp_path / "run"
    cmds = {"sim-ros": ["sim-ros", *RUN, "--speed", "4"],
            "server": ["server", *RUN, "--out", str(out)],
            "a1": ["robot", *RUN, "--name", "a1"],
            "hsr": ["robot", *RUN, "--name", "hsr"]}
    token = tmp_path / "team.token"
    token.write_text("e2e-test-team-token-0123456789\n")
    env = {**os.environ, TOKEN_FILE_ENV: str(token)}
    procs = {k: subprocess.Popen([sys.executable, "-m", "live_bt.cli", *c], stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True, env=env) for k, c in cmds.items()}
    logs = {}
    try:
        for k in ("server", "a1", "hsr", "sim-ros"):
            logs[k], _ = procs[k].communicate(timeout=240)
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    lines = {k: [ln for ln in v.splitlines() if ln.startswith("live-bt") or "ERROR" in ln or "WARN" in ln]
             for k, v in logs.items()}
    why = "\n".join(f"{k} (rc {procs[k].returncode}): " + " | ".join(lines[k][-6:]) for k in procs)
    assert all(procs[k].returncode == 0 for k in procs), why
    result = json.loads((out / "result.json").read_text())
    assert result["success"] and all(t["found"] for t in result["targets"]) and len(result["targets"]) == 2, why
    assert (out / "COMPLETE").exists() and result["robot_failures"] == [] and result["end_reason"] == \
        "objects_confirmed", (result["robot_failures"], why)
    assert all(r["path_length_true_m"] > 5.0 for r in result["robots"].values()), "poses received over DDS are logged"
    assert all(r["status"] == "done" for r in result["robots"].values()), result["robots"]
    assert "2/2 objects confirmed; dropped messages: none" in logs["server"], why
    for robot in ("a1", "hsr"):
        assert f"{robot}: mission over: objects confirmed" in logs[robot], why
        assert "reaching it through 'hsr'" in logs[robot]
    from live_bt.ros2.convert import nav2_available

    if nav2_available():            # the HSR plugin drives the simulated robots through the real action
        assert "with the NavigateToPose action" in logs["sim-ros"], why
        goals = next(ln for ln in lines["sim-ros"] if "NavigateToPose goals:" in ln)
        assert " succeeded" in goals, goals
        assert "objects confirmed" in lines["sim-ros"][-2], why
    else:
        assert "objects confirmed" in lines["sim-ros"][-1], why
