"""A world's ``map_crop``: segments clipped to the box, its border added as walls, bad boxes at file:line:column."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from live_bt.errors import InputError
from live_bt.maps.vectormap import VectorMap, save_vectormap
from live_bt.maps.visibility import reachable_free
from live_bt.world.crop import CropBox, clip_segments, crop_map
from live_bt.world.loader import load_world

# two rooms side by side, 10 m x 8 m each, joined by a 1 m door at x = 10, y 3.5..4.5
TWO_ROOMS = [[0, 0, 20, 0], [20, 0, 20, 8], [20, 8, 0, 8], [0, 8, 0, 0],
             [10, 0, 10, 3.5], [10, 4.5, 10, 8], [14, 2, 16, 6]]

WORLD = """\
name: west room
map: rooms.vectormap.txt
map_crop: {x: [-1, 12], y: [-1, 9]}
target_size: [0.55, 0.35]
targets:
  A: {x: 2.0, y: 2.0, difficulty: easy}
initial_conditions:
  - a1: {x: 5.0, y: 4.0}
"""


def _world(tmp_path: Path, text: str = WORLD) -> Path:
    save_vectormap(VectorMap(np.array(TWO_ROOMS, dtype=float), "rooms"), tmp_path / "rooms.vectormap.txt")
    path = tmp_path / "world.yaml"
    path.write_text(text)
    return path


def test_clip_keeps_the_inside_piece_of_each_segment():
    box = CropBox(0.0, 4.0, 0.0, 2.0)
    seg = np.array([[-1, 1, 5, 1],      # crosses the box: its middle stays
                    [1, 0.5, 2, 0.5],   # inside: unchanged
                    [5, 5, 6, 6],       # outside: dropped
                    [-1, -1, 5, 3],     # diagonal through two sides
                    [2, 3, 2, 2.5],     # vertical above the box: dropped
                    [3, 1, 3, 5]])      # starts inside, leaves through the top
    out = clip_segments(seg, box)
    assert out == pytest.approx(np.array([[0, 1, 4, 1], [1, 0.5, 2, 0.5], [0.5, 0, 3.5, 2], [3, 1, 3, 2]]))


def test_crop_map_adds_the_border_and_merges_it_with_lines_on_it():
    box = CropBox(0.0, 4.0, 0.0, 2.0)
    vmap = crop_map(VectorMap(np.array([[-1, 0, 2, 0], [1, 1, 9, 1]], dtype=float), "m"), box)
    # the wall along y = 0 lies on the border: merged into the border's bottom side
    assert len(vmap.segments) == 5 and vmap.bounds() == pytest.approx((0, 0, 4, 2))
    assert vmap.name == "m"


def test_a_cropped_world_is_closed_and_holds_only_the_box(tmp_path):
    w = load_world(_world(tmp_path))
    xmin, ymin, xmax, ymax = w.map.bounds()
    assert (xmin, ymin, xmax, ymax) == pytest.approx((-1, -1, 12, 9))
    assert not (w.map.segments[:, [0, 2]] > 13).any()   # the east room's pillar is gone
    # the robot reaches the west room and the 1 m strip east of the door, nothing beyond the box
    grid = w.static_grid(0.1)
    reach = reachable_free(grid, 0.3, np.array([[5.0, 4.0]]))
    xs = grid.cell_centers()[reach][:, 0]
    assert xs.max() < 12.0 and xs.max() > 10.5


def test_a_world_without_the_key_keeps_the_whole_map(tmp_path):
    w = load_world(_world(tmp_path, WORLD.replace("map_crop: {x: [-1, 12], y: [-1, 9]}\n", "")))
    assert len(w.map.segments) == len(TWO_ROOMS) and w.map.bounds() == pytest.approx((0, 0, 20, 8))


@pytest.mark.parametrize("crop, column, key, words", [
    ("[1, 2]", 11, "map_crop", "expected a mapping"),
    ("{x: [-1, 12]}", 11, "map_crop", "missing required key 'y'"),
    ("{x: [-1, 12], y: [-1, 9], z: [0, 1]}", 40, "map_crop.z", "unknown key"),
    ("{x: [-1, 12, 3], y: [-1, 9]}", 15, "map_crop.x", "expected [xmin, xmax]"),
    ("{x: [-1, 12], y: [9, -1]}", 28, "map_crop.y", "ymin < ymax"),
    ("{x: [-1, twelve], y: [-1, 9]}", 20, "map_crop.x", "expected a number"),
    ("{x: [30, 40], y: [-1, 9]}", 11, "map_crop", "holds no segment"),
])
def test_bad_crops_name_file_line_column_and_key(tmp_path, crop, column, key, words):
    path = _world(tmp_path, WORLD.replace("{x: [-1, 12], y: [-1, 9]}", crop))
    with pytest.raises(InputError) as exc:
        load_world(path)
    e = exc.value
    assert (e.location.line, e.location.column, e.key) == (3, column, key), str(e)
    assert words in str(e) and str(e).startswith(f"{path}:3:{column}: ")


def test_a_target_outside_the_crop_is_refused(tmp_path):
    path = _world(tmp_path, WORLD.replace("A: {x: 2.0, y: 2.0,", "A: {x: 15.0, y: 6.5,"))
    with pytest.raises(InputError, match="overlaps a wall or lies inside") as exc:
        load_world(path)
    assert exc.value.key == "targets.A"
