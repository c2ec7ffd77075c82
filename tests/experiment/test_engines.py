"""The bench's engines: a Dask LocalCluster gives the in-process engine's outputs for the same trial, resumes, and
a worker without the out folder sends its files back whole."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from live_bt.experiment.engines import PROBE_FILE, DaskEngine, Engine, deliver, run_remote
from live_bt.experiment.harness import ERROR_FILE, Trial, run_bench, run_mission_trial, run_trial, trial_grid
from live_bt.experiment.inputs import BenchInputs
from live_bt.results.atomic import COMPLETE_MARK, is_complete

SHIPPED = BenchInputs.shipped()
RUN_ONLY = ("wall_time_s", "out_dir")     # how long and where a trial ran, not what it did


def _outcome(out, trial: Trial) -> dict:
    result = json.loads((out / "trials" / trial.key / "result.json").read_text())
    return {k: v for k, v in result.items() if k not in RUN_ONLY}


def brief_inputs(folder: Path) -> BenchInputs:
    """The shipped live_short mission cut to 20 s of mission time: what an engine is judged on here (the same
    record and files as in process, resumption) does not need a whole search."""
    folder.mkdir()
    live_short = SHIPPED.missions["live_short"]
    (folder / "live_short.yaml").write_text(yaml.safe_dump({"name": "live_short", "include": [str(live_short)],
                                                            "run": {"time_limit": 20}}))
    return BenchInputs.from_dir(folder)


@pytest.mark.slow
def test_dask_local_cluster_matches_the_local_pool_and_resumes(tmp_path):
    pytest.importorskip("distributed", reason="the dask extra is not installed")
    inputs = brief_inputs(tmp_path / "missions")
    trials = trial_grid(["live_short"], [1, 2], [1], [3])
    pool_out, dask_out = tmp_path / "pool", tmp_path / "dask"
    run_bench(pool_out, trials[:1], inputs, run_mission_trial, engine=Engine(), progress=False)
    with DaskEngine("local", 2, dask_out) as engine:
        assert "2 workers" in engine.describe()
        res = run_bench(dask_out, trials, inputs, run_mission_trial, engine=engine, progress=False)
        assert res["ran"] == 2 and not res["errors"]
        again = run_bench(dask_out, trials, inputs, run_mission_trial, engine=engine, progress=False)
    assert again["ran"] == 0 and again["skipped"] == 2
    for t in trials:
        assert is_complete(dask_out / "trials" / t.key)
        result = json.loads((dask_out / "trials" / t.key / "result.json").read_text())
        assert result["out_dir"] == str(dask_out / "trials" / t.key)       # where it is, not where it ran
        assert result["end_time_s"] <= 20.5 and result["robots"]["a1"]["path_length_true_m"] > 1.0   # it drove
    t = trials[0]                                       # one trial in this process: the same record, the same files
    assert _outcome(dask_out, t) == _outcome(pool_out, t)
    names = sorted(p.name for p in (dask_out / "trials" / t.key).iterdir())
    assert names == sorted(p.name for p in (pool_out / "trials" / t.key).iterdir())
    assert not (dask_out / PROBE_FILE).exists() and not list(dask_out.glob("trials/**/.remote.*"))


def _crash(trial, trial_dir, inputs):
    raise RuntimeError("no such robot")


def _ok(trial, trial_dir, inputs):
    (trial_dir / "note.txt").write_text(trial.key)
    return {"success": True}


def test_a_worker_without_the_out_folder_returns_the_files_and_the_client_writes_them(tmp_path):
    trial = Trial("live", 1, 2, 3)
    trial_dir = tmp_path / "out" / "trials" / trial.key
    item = (_crash, trial, str(trial_dir), SHIPPED)
    (outcome, payload) = run_remote(run_trial, item, str(tmp_path / "nowhere" / PROBE_FILE), "token")
    assert outcome[1] is None and "no such robot" in outcome[2] and set(payload["files"]) == {ERROR_FILE}
    assert not trial_dir.exists()                       # nothing written on the worker's side
    deliver(trial_dir, payload)
    assert "no such robot" in (trial_dir / ERROR_FILE).read_text() and not is_complete(trial_dir)
    (outcome, payload) = run_remote(run_trial, (_ok, trial, str(trial_dir), SHIPPED), "/nonexistent", "token")
    assert set(payload["files"]) == {"note.txt", "result.json", COMPLETE_MARK}
    deliver(trial_dir, payload)                         # replaces the crashed attempt, COMPLETE last
    assert sorted(p.name for p in trial_dir.iterdir()) == sorted(["note.txt", "result.json", COMPLETE_MARK])
    assert json.loads((trial_dir / "result.json").read_text())["trial"] == trial.key


def test_a_worker_on_the_shared_filesystem_runs_beside_the_trial_folder(tmp_path):
    trial = Trial("live", 1, 1, 0)
    out = tmp_path / "out"
    trial_dir = out / "trials" / trial.key
    (out / PROBE_FILE).parent.mkdir(parents=True)
    (out / PROBE_FILE).write_text("token")
    (outcome, payload) = run_remote(run_trial, (_ok, trial, str(trial_dir), SHIPPED), str(out / PROBE_FILE), "token")
    assert "files" not in payload and payload["dir"].startswith(str(trial_dir.parent / ".remote."))
    deliver(trial_dir, payload)
    assert is_complete(trial_dir) and (trial_dir / "note.txt").read_text() == trial.key
    assert not list(trial_dir.parent.glob(".remote.*"))
