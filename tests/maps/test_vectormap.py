"""AMRL vector maps: txt and json read/write, EnML clean-up, real maps, and errors naming file and line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from live_bt.errors import MapFormatError
from live_bt.maps.raycast import RayCaster
from live_bt.maps.vectormap import (
    VectorMap,
    clean_segments,
    load_vectormap,
    merge_collinear,
    read_segments,
    save_vectormap,
)

REAL = {"AHG_Apartment": 343, "GDC1": 1289, "Joydeepb-Home": 79, "Briefcase_Obstacles": 8}


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_maps_load(shared_data, name):
    path = shared_data / "amrl_maps" / f"{name}.vectormap.txt"
    assert len(read_segments(path)) == REAL[name]
    vmap = load_vectormap(path)
    assert vmap.name == name
    assert 0 < len(vmap) <= REAL[name]
    assert (vmap.lengths() >= 0.05).all()
    xmin, ymin, xmax, ymax = vmap.bounds()
    assert xmax - xmin > 3 and ymax - ymin > 1


def test_real_json_twin_equals_txt(shared_data):
    d = shared_data / "amrl_maps"
    np.testing.assert_array_equal(read_segments(d / "AHG_Apartment.vectormap.json"),
                                  read_segments(d / "AHG_Apartment.vectormap.txt"))
    np.testing.assert_allclose(load_vectormap(d / "AHG_Apartment.vectormap.json").segments,
                               load_vectormap(d / "AHG_Apartment.vectormap.txt").segments)


def test_cleanup_keeps_what_a_laser_sees_on_a_real_map(shared_data):
    """Merging and dropping change ranges only on a vanishing fraction of beams (the dropped < 5 cm bits)."""
    path = shared_data / "amrl_maps" / "AHG_Apartment.vectormap.txt"
    raw, clean = read_segments(path), load_vectormap(path).segments
    assert len(clean) < len(raw)  # the scanned map has overlapping collinear pieces
    rng = np.random.default_rng(0)
    lo, hi = raw[:, :2].min(axis=0), raw[:, :2].max(axis=0)
    poses = np.column_stack([rng.uniform(lo, hi, (50, 2)), np.zeros(50)])
    angles = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    r_raw, _ = RayCaster(raw).cast_scans(poses, angles, 0.0, 30.0)
    r_clean, _ = RayCaster(clean).cast_scans(poses, angles, 0.0, 30.0)
    assert np.mean(np.abs(r_raw - r_clean) > 0.01) < 1e-3


def test_merge_overlapping_and_touching_collinear():
    seg = np.array([[0, 0, 2, 0], [1.5, 0, 3, 0], [3, 0, 4, 0],  # overlap, then touch: one wall 0..4
                    [4.9, 0, 6, 0],  # a 0.9 m doorway away: stays apart
                    [0, 0.1, 2, 0.1],  # parallel 10 cm away: stays apart
                    [2, 0, 2, 1]], dtype=float)  # perpendicular: stays apart
    out = merge_collinear(seg)
    assert len(out) == 4
    assert np.allclose(out[0], [0, 0, 4, 0])
    assert any(np.allclose(s, [4.9, 0, 6, 0]) for s in out)


def test_merge_reversed_and_contained_pieces():
    seg = np.array([[5, 5, 1, 1], [2, 2, 3, 3], [0, 0, 1.5, 1.5]], dtype=float)
    out = merge_collinear(seg)
    assert len(out) == 1
    ends = sorted([tuple(np.round(out[0][:2], 9)), tuple(np.round(out[0][2:], 9))])
    assert ends == [(0, 0), (5, 5)]


def test_short_segments_dropped_after_merging():
    seg = np.array([[0, 0, 0.04, 0], [0.04, 0, 0.08, 0],  # two 4 cm pieces that make one 8 cm wall
                    [5, 5, 5.03, 5],  # a lone 3 cm piece: dropped
                    [7, 7, 7, 7.06]], dtype=float)  # 6 cm: kept
    out = clean_segments(seg)
    assert len(out) == 2
    assert np.allclose(out[0], [0, 0, 0.08, 0]) and np.allclose(out[1], [7, 7, 7, 7.06])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), pieces=st.integers(2, 8))
def test_wall_split_into_overlapping_pieces_merges_back(seed, pieces):
    """A wall cut into overlapping collinear pieces (shuffled, some reversed) merges into that wall."""
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-10, 10, 2), rng.uniform(-10, 10, 2)
    if np.hypot(*(b - a)) < 1.0:
        b = a + np.array([1.0, 0.5])
    cuts = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, pieces - 1)]))
    segs = []
    for t0, t1 in zip(cuts[:-1], cuts[1:]):
        t0, t1 = max(0.0, t0 - 0.02), min(1.0, t1 + 0.02)  # neighbours overlap
        p, q = a + t0 * (b - a), a + t1 * (b - a)
        segs.append(np.concatenate([q, p]) if rng.random() < 0.5 else np.concatenate([p, q]))
    segs = np.array(segs)[rng.permutation(len(segs))]
    other = np.array([[a[0] + 50, a[1], a[0] + 52, a[1] + 1]])  # an unrelated wall far away
    out = merge_collinear(np.vstack([segs, other]))
    assert len(out) == 2
    wall = out[0] if np.allclose(out[1], other[0]) else out[1]
    ends = {tuple(np.round(wall[:2], 6)), tuple(np.round(wall[2:], 6))}
    assert ends == {tuple(np.round(a, 6)), tuple(np.round(b, 6))}


@pytest.mark.parametrize("suffix", [".vectormap.txt", ".vectormap.json"])
def test_save_load_round_trip_is_exact(tmp_path, suffix):
    rng = np.random.default_rng(1)
    seg = rng.uniform(-20, 20, (30, 4))
    path = save_vectormap(VectorMap(seg, "x"), tmp_path / f"m{suffix}")
    back = load_vectormap(path, clean=False)
    np.testing.assert_array_equal(back.segments, seg)
    assert back.name == "m"
    if suffix.endswith("json"):
        items = json.loads(path.read_text())
        assert set(items[0]) == {"p0", "p1"} and set(items[0]["p0"]) == {"x", "y"}


def test_txt_accepts_blanks_comments_and_spaces(tmp_path):
    p = tmp_path / "a.vectormap.txt"
    p.write_text("# a comment\n0, 0, 1, 0\n\n  1 0 1 1  # trailing comment\n")
    np.testing.assert_array_equal(read_segments(p), [[0, 0, 1, 0], [1, 0, 1, 1]])


def test_empty_map(tmp_path):
    p = tmp_path / "e.vectormap.txt"
    p.write_text("\n")
    vmap = load_vectormap(p)
    assert len(vmap) == 0
    with pytest.raises(ValueError, match="no segments"):
        vmap.bounds()


@pytest.mark.parametrize("text, line, what", [
    ("0, 0, 1, 0\n0, 0, 1\n", 2, "4 columns"),
    ("0, 0, 1, 0\n\n0, 0, 1, 0, 5\n", 3, "4 columns"),
    ("0, 0, 1, 0\n0, zero, 1, 0\n", 2, "non-numeric"),
    ("0, 0, nan, 0\n", 1, "non-finite"),
    ("0, 0, 1, 0\n1, 1, 2,", 2, "4 columns"),  # truncated last line
])
def test_bad_txt_names_file_and_line(tmp_path, text, line, what):
    p = tmp_path / "bad.vectormap.txt"
    p.write_text(text)
    with pytest.raises(MapFormatError, match=what) as e:
        load_vectormap(p)
    assert str(e.value).startswith(f"{p}:{line}:") and e.value.location.line == line


@pytest.mark.parametrize("text, line, what", [
    ('[\n{"p0": {"x": 0, "y": 0}, "p1": {"x": 1, "y": 0}},\n{"p0": {"x": 0, "y": 0}, "p1": {"x": 1', 3, "invalid JSON"),
    ('[\n{"p0": {"x": 0, "y": 0}, "p1": {"x": 1, "y": 0}},\n{"p0": {"x": 0, "y": 0}}\n]', 3, "p1"),
    ('[\n{"p0": {"x": 0, "y": 0}, "p1": {"x": 1, "y": 0}},\n\n{"p0": {"x": "a", "y": 0}, "p1": {"x": 1, "y": 0}}]',
     4, "p0.x"),
    ('{"p0": 1}', 1, "JSON list"),
])
def test_bad_json_names_file_and_line(tmp_path, text, line, what):
    p = tmp_path / "bad.vectormap.json"
    p.write_text(text)
    with pytest.raises(MapFormatError, match=what) as e:
        load_vectormap(p)
    assert e.value.location.file == str(p) and e.value.location.line == line


def test_missing_file(tmp_path):
    with pytest.raises(MapFormatError, match="cannot read") as e:
        load_vectormap(tmp_path / "nope.vectormap.txt")
    assert "nope.vectormap.txt" in str(e.value)
