"""ROS map_server maps (YAML + PGM): the pixel rules of every mode, frames, write/read, real Nav2 maps, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from live_bt.errors import MapFormatError
from live_bt.geometry import Pose2D
from live_bt.maps.occupancy import OccupancyGrid, load_ros_map, read_pgm, save_ros_map, write_pgm


def write_map(tmp_path, pixels, yaml_extra="", mode="trinary", maxval=255, p2=False, name="m"):
    """A map_server map from image rows (top row first) with the given YAML fields."""
    pixels = np.asarray(pixels)
    pgm = tmp_path / f"{name}.pgm"
    if p2:
        h, w = pixels.shape
        body = "\n".join(" ".join(str(v) for v in row) for row in pixels)
        pgm.write_text(f"P2\n# a comment\n{w} {h}\n{maxval}\n{body}\n")
    else:
        write_pgm(pgm, pixels, maxval)
    y = tmp_path / f"{name}.yaml"
    y.write_text(f"image: {name}.pgm\nmode: {mode}\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\n"
                 f"occupied_thresh: 0.65\nfree_thresh: 0.196\n{yaml_extra}")
    return y


def test_trinary_pixels_rows_flipped_and_origin(tmp_path):
    # image top row first: black (occupied), mid grey (unknown) / white (free)
    y = write_map(tmp_path, [[0, 0, 0], [205, 254, 255]])
    g = load_ros_map(y)
    assert g.shape == (2, 3) and g.resolution == 0.1 and g.origin == Pose2D(1.0, 2.0, 0.0)
    assert g.data.dtype == np.int8
    np.testing.assert_array_equal(g.data, [[-1, 0, 0], [100, 100, 100]])  # grid row 0 = image bottom
    assert g.world_to_cell((1.05, 2.05)) == (0, 0)
    assert g.world_to_cell((1.25, 2.15)) == (1, 2)


def test_negate_and_thresholds(tmp_path):
    # with negate, white is occupied; occ = p / 255
    y = write_map(tmp_path, [[255, 0, 128]], "negate: 1\n")
    np.testing.assert_array_equal(load_ros_map(y).data, [[100, 0, -1]])
    # thresholds decide the in-between grey: occ = 1 - 100/255 = 0.608
    y = write_map(tmp_path, [[100]], "", name="t1")
    assert load_ros_map(y).data[0, 0] == -1
    y.write_text(y.read_text().replace("occupied_thresh: 0.65", "occupied_thresh: 0.6"))
    assert load_ros_map(y).data[0, 0] == 100
    y.write_text(y.read_text().replace("occupied_thresh: 0.6", "occupied_thresh: 0.65")
                 .replace("free_thresh: 0.196", "free_thresh: 0.61"))
    assert load_ros_map(y).data[0, 0] == 0


def test_scale_mode_maps_in_between_linearly(tmp_path):
    # occ = 1 - p/255; in (0.196, 0.65) -> rint((occ - 0.196) / (0.65 - 0.196) * 100)
    p = np.array([[0, 255, 150]])
    g = load_ros_map(write_map(tmp_path, p, mode="scale"))
    occ = 1 - 150 / 255
    assert list(g.data[0]) == [100, 0, round((occ - 0.196) / (0.65 - 0.196) * 100)]
    assert 0 < g.data[0, 2] < 100


def test_raw_mode_keeps_values_and_ignores_negate(tmp_path):
    g = load_ros_map(write_map(tmp_path, [[0, 37, 100, 101, 255]], "negate: 1\n", mode="raw"))
    assert list(g.data[0]) == [0, 37, 100, -1, -1]


def test_p2_and_16_bit_p5(tmp_path):
    g2 = load_ros_map(write_map(tmp_path, [[0, 254], [205, 254]], p2=True, name="a"))
    np.testing.assert_array_equal(g2.data, [[-1, 0], [100, 0]])
    g16 = load_ros_map(write_map(tmp_path, [[0, 65535], [52685, 65535]], maxval=65535, name="b"))
    np.testing.assert_array_equal(g16.data, g2.data)
    pix, maxval = read_pgm(tmp_path / "b.pgm")
    assert maxval == 65535 and pix[1, 0] == 52685


def test_origin_with_yaw_frames(tmp_path):
    y = write_map(tmp_path, np.full((4, 6), 254))
    y.write_text(y.read_text().replace("origin: [1.0, 2.0, 0.0]", "origin: [1.0, 2.0, 1.5707963267948966]"))
    g = load_ros_map(y)
    assert g.origin.yaw == pytest.approx(math.pi / 2)
    # cell (0, 0) centre: origin + R(90 deg) (0.05, 0.05) = (0.95, 2.05); x of the grid runs along world +y
    np.testing.assert_allclose(g.cell_to_world(0, 0), [0.95, 2.05])
    np.testing.assert_allclose(g.cell_to_world(0, 5), [0.95, 2.55])
    centres = g.cell_centers()
    assert centres.shape == (4, 6, 2)
    rows, cols = g.world_to_cell(centres.reshape(-1, 2))
    np.testing.assert_array_equal(rows.reshape(4, 6), np.mgrid[0:4, 0:6][0])
    np.testing.assert_array_equal(cols.reshape(4, 6), np.mgrid[0:4, 0:6][1])
    assert g.in_bounds(np.array([0.95, 2.05])) and not g.in_bounds(np.array([1.05, 2.05]))
    xmin, ymin, xmax, ymax = g.bounds()
    assert (xmin, ymin, xmax, ymax) == pytest.approx((0.6, 2.0, 1.0, 2.6))


def test_grid_helpers():
    g = OccupancyGrid(np.array([[0, 100, -1], [0, 0, 60]], dtype=np.int8), 0.5, Pose2D(-1.0, 0.0))
    assert (g.width, g.height) == (3, 2)
    assert g.in_bounds(1, 2) and not g.in_bounds(2, 0) and not g.in_bounds(0, -1)
    np.testing.assert_array_equal(g.in_bounds(np.array([0, 5]), np.array([0, 0])), [True, False])
    np.testing.assert_array_equal(g.occupied, [[False, True, False], [False, False, True]])
    np.testing.assert_array_equal(g.free, [[True, False, False], [True, True, False]])
    np.testing.assert_array_equal(g.value_at(np.array([[-0.75, 0.25], [0.25, 0.75], [9.0, 9.0]])), [0, 60, -1])
    np.testing.assert_allclose(g.cell_centers()[1, 2], [0.25, 0.75])
    with pytest.raises(ValueError, match="0..100"):
        OccupancyGrid(np.array([[101]]), 0.1)
    with pytest.raises(ValueError, match="2-D"):
        OccupancyGrid(np.zeros(3), 0.1)
    with pytest.raises(ValueError, match="bool mask"):
        OccupancyGrid(np.zeros((2, 2), dtype=bool), 0.1)
    with pytest.raises(ValueError, match="positive"):
        OccupancyGrid(np.zeros((2, 2)), 0.0)


@pytest.mark.parametrize("mode", ["trinary", "raw", "scale"])
def test_save_load_round_trip(tmp_path, mode):
    rng = np.random.default_rng(0)
    values = [-1, 0, 100] if mode == "trinary" else list(range(0, 101))
    if mode == "raw":
        values.append(-1)  # scale cannot store unknown in a PGM (no alpha channel)
    data = rng.choice(values, (7, 9)).astype(np.int8)
    g = OccupancyGrid(data, 0.05, Pose2D(-3.0, 4.5, 0.25))
    pgm = save_ros_map(g, tmp_path / "out.yaml", mode=mode)
    assert pgm.name == "out.pgm" and read_pgm(pgm)[0].shape == (7, 9)
    back = load_ros_map(tmp_path / "out.yaml")
    np.testing.assert_array_equal(back.data, g.data)
    assert back.resolution == g.resolution and back.origin == g.origin


@pytest.mark.parametrize("name, shape, origin, has_unknown", [
    ("depot", (307, 604), (0.0, 0.0, 0.0), False),
    ("tb3_sandbox", (384, 384), (-10.0, -10.0, 0.0), True),
])
def test_nav2_maps_load_and_round_trip(shared_data, tmp_path, name, shape, origin, has_unknown):
    g = load_ros_map(shared_data / "nav2_maps" / f"{name}.yaml")
    assert g.shape == shape and g.resolution == 0.05 and g.origin.as_tuple() == origin
    assert set(np.unique(g.data)) <= {-1, 0, 100}
    assert g.occupied.sum() > 500 and g.free.sum() > 5000
    assert bool(g.unknown.any()) == has_unknown
    save_ros_map(g, tmp_path / f"{name}.yaml")
    np.testing.assert_array_equal(load_ros_map(tmp_path / f"{name}.yaml").data, g.data)


def _errs(fn):
    with pytest.raises(MapFormatError) as e:
        fn()
    return e.value


@pytest.mark.parametrize("edit, line, key, what", [
    (lambda t: t.replace("resolution: 0.1", "resolution: fine"), 3, "resolution", "expected a number"),
    (lambda t: t.replace("resolution: 0.1", "resolution: -0.1"), 3, "resolution", "positive"),
    (lambda t: t.replace("origin: [1.0, 2.0, 0.0]", "origin: [1.0, 2.0]"), 4, "origin", "x, y, yaw"),
    (lambda t: t.replace("origin: [1.0, 2.0, 0.0]", "origin: [1.0, b, 0]"), 4, "origin", "non-numeric"),
    (lambda t: t.replace("mode: trinary", "mode: fancy"), 2, "mode", "unknown mode"),
    (lambda t: t.replace("free_thresh: 0.196", "free_thresh: 0.9"), 6, "free_thresh", "exceeds"),
    (lambda t: t.replace("occupied_thresh: 0.65", "occupied_thresh: 1.5"), 5, "occupied_thresh", "0..1"),
    (lambda t: t.replace("image: m.pgm\n", ""), 0, "image", "required key missing"),
    (lambda t: t.replace("image: m.pgm", "image: other.pgm"), 1, "image", "not found"),
    (lambda t: t.replace("image: m.pgm", "image: m.bmp"), 1, "image", "not supported"),
    (lambda t: t + "negate: 2\n", 7, "negate", "0 or 1"),
    (lambda t: t + "width: 5\n", 7, "width", "image m.pgm has 3"),
    (lambda t: t + "height: 1\n", 7, "height", "image m.pgm has 2"),
])
def test_bad_yaml_names_file_line_and_key(tmp_path, edit, line, key, what):
    y = write_map(tmp_path, [[0, 0, 0], [205, 254, 255]])
    y.write_text(edit(y.read_text()))
    err = _errs(lambda: load_ros_map(y))
    assert err.location.file == str(y) and err.location.line == line and err.key == key
    assert what in str(err)


def test_yaml_syntax_error_and_missing_file(tmp_path):
    y = tmp_path / "m.yaml"
    y.write_text("image: m.pgm\nresolution: [0.1\norigin: [0, 0, 0]\n")
    err = _errs(lambda: load_ros_map(y))
    assert "invalid YAML" in str(err) and err.location.line >= 2
    err = _errs(lambda: load_ros_map(tmp_path / "none.yaml"))
    assert "none.yaml" in str(err) and "cannot read" in str(err)


def test_bad_images_name_the_image_file(tmp_path):
    y = write_map(tmp_path, [[0, 0, 0], [205, 254, 255]])
    pgm = tmp_path / "m.pgm"
    good = pgm.read_bytes()
    pgm.write_bytes(good[:-2])  # truncated pixels
    err = _errs(lambda: load_ros_map(y))
    assert err.location.file == str(pgm) and "truncated" in str(err) and "3 x 2" in str(err)
    assert f"the image of {y}:1" in str(err)
    pgm.write_bytes(b"\x89PNG\r\n\x1a\n....")  # a PNG named .pgm
    assert "PNG" in str(_errs(lambda: load_ros_map(y)))
    pgm.write_bytes(b"P5\n3 ")  # header cut short
    assert "truncated PGM header" in str(_errs(lambda: load_ros_map(y)))
    pgm.write_bytes(b"P5\n3 x\n255\n")
    assert "non-numeric PGM header" in str(_errs(lambda: load_ros_map(y)))
    pgm.write_text("P2\n3 2\n255\n0 0 0\n205 zz 255\n")
    err = _errs(lambda: load_ros_map(y))
    assert err.location.line == 5 and "zz" in str(err)
    pgm.write_text("P2\n3 2\n255\n0 0 0\n205 254\n")
    assert "6 pixels but the file has 5" in str(_errs(lambda: load_ros_map(y)))
    pgm.write_text("P2\n3 2\n100\n0 0 0\n205 254 255\n")
    assert "exceeds maxval" in str(_errs(lambda: load_ros_map(y)))


def test_raw_mode_needs_8_bit(tmp_path):
    y = write_map(tmp_path, [[0, 65535]], mode="raw", maxval=65535)
    err = _errs(lambda: load_ros_map(y))
    assert err.key == "mode" and err.location.line == 2


def test_png_image_grey_and_alpha(tmp_path):
    from matplotlib.image import imsave

    pix = np.array([[0, 0, 0], [205, 254, 255]], dtype=np.uint8)
    y = write_map(tmp_path, pix)
    rgba = np.zeros((2, 3, 4))
    rgba[..., :3] = (pix / 255.0)[..., None]
    rgba[..., 3] = 1.0
    imsave(tmp_path / "m.png", rgba)
    y.write_text(y.read_text().replace("image: m.pgm", "image: m.png"))
    np.testing.assert_array_equal(load_ros_map(y).data, load_ros_map(write_map(tmp_path, pix, name="p")).data)
    # scale mode: a transparent pixel is unknown, whatever its colour
    rgba[0, 1, 3] = 0.0
    imsave(tmp_path / "m.png", rgba)
    y.write_text(y.read_text().replace("mode: trinary", "mode: scale"))
    g = load_ros_map(y)
    assert g.data[1, 1] == -1 and g.data[1, 0] == 100 and g.data[0, 2] == 0
    (tmp_path / "m.png").write_bytes(b"\x89PNG\r\n\x1a\nbroken")
    err = _errs(lambda: load_ros_map(y))
    assert err.location.file == str(tmp_path / "m.png") and "PNG" in str(err)
