"""Atomic writes: a file appears whole or not at all; a run directory is complete only when marked."""

from __future__ import annotations

import json

import pytest

from live_bt.results import atomic


def test_write_json_and_text_replace_whole(tmp_path):
    p = tmp_path / "sub" / "r.json"
    atomic.write_json(p, {"a": 1})
    assert json.loads(p.read_text()) == {"a": 1}
    atomic.write_json(p, {"a": 2, "b": [1, 2]})
    assert json.loads(p.read_text()) == {"a": 2, "b": [1, 2]}
    assert [f.name for f in p.parent.iterdir()] == ["r.json"]  # no temporaries left behind


def test_interrupted_write_leaves_old_file_and_no_temp(tmp_path):
    p = tmp_path / "r.json"
    atomic.write_text(p, "old\n")
    with pytest.raises(RuntimeError), atomic.atomic_path(p) as tmp:
        tmp.write_text("half of the new con")
        raise RuntimeError("killed mid-write")
    assert p.read_text() == "old\n"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["r.json"]


def test_unserialisable_object_does_not_clobber(tmp_path):
    p = tmp_path / "r.json"
    atomic.write_json(p, {"ok": True})
    with pytest.raises(TypeError):
        atomic.write_json(p, {"bad": object()})
    assert json.loads(p.read_text()) == {"ok": True}


def test_numpy_values_serialise(tmp_path):
    import numpy as np

    p = atomic.write_json(tmp_path / "n.json", {"x": np.float64(1.5), "v": np.arange(3), "i": np.int64(2)})
    assert json.loads(p.read_text()) == {"x": 1.5, "v": [0, 1, 2], "i": 2}


def test_complete_mark(tmp_path):
    assert not atomic.is_complete(tmp_path)
    atomic.mark_complete(tmp_path)
    assert atomic.is_complete(tmp_path)
    atomic.clear_complete(tmp_path)
    assert not atomic.is_complete(tmp_path)
    atomic.clear_complete(tmp_path)  # idempotent
