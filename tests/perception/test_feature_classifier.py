"""LTF / STF / DF classification (eqs. 2-4): scans simulated here by ray casting the static map plus
unmapped boxes and people, with a little range noise from a seeded Generator."""

import math

import numpy as np
import pytest

from live_bt.errors import InputError
from live_bt.geometry import Pose2D
from live_bt.perception.feature_classifier import (
    DF,
    LTF,
    STF,
    ClassifierParams,
    FeatureClassifier,
    distance_for_threshold,
    threshold_for_distance,
)
from live_bt.scan import LaserScan
from live_bt.testing.scans import ROOM, box, person, simulate_scan


def truth_of(classification, idx, n_static) -> np.ndarray:
    """True segment index of each classified point."""
    t = idx[classification.beams]
    assert np.all(t >= 0)
    return t


def test_walls_are_ltf_and_a_box_becomes_stf_from_the_second_pose():
    rng = np.random.default_rng(1)
    world = np.vstack([ROOM, box(6.5, 4.0, yaw=0.3)])
    clf = FeatureClassifier(ROOM)
    poses = [Pose2D(2, 2, 0.3), Pose2D(3, 3, 0.1), Pose2D(7.5, 1.5, 1.8)]
    box_labels = []
    for k, pose in enumerate(poses):
        scan, idx = simulate_scan(world, pose, rng, stamp=1.0 * k)
        c = clf.classify(scan, pose)
        t = truth_of(c, idx, len(ROOM))
        wall, on_box = t < len(ROOM), t >= len(ROOM)
        assert np.mean(c.labels[wall] == LTF) > 0.99
        assert on_box.sum() >= 10
        assert np.all(c.labels[on_box] != LTF)
        box_labels.append(c.labels[on_box])
    assert np.all(box_labels[0] == DF)               # nothing to match yet
    assert np.mean(box_labels[1] == STF) > 0.9       # the same faces seen again from elsewhere
    assert np.mean(box_labels[2] == STF) > 0.5       # the far side is new (DF) until seen twice


def test_a_person_walking_through_is_dynamic_while_a_box_stays_short_term():
    rng = np.random.default_rng(2)
    clf = FeatureClassifier(ROOM)
    thebox = box(7.0, 2.0)
    pose = Pose2D(2.0, 3.0, 0.0)
    person_labels, box_labels = [], []
    for k in range(6):
        walker = person(5.0, 1.0 + 0.65 * k)  # walking 1.3 m/s: 0.65 m per 0.5 s scan
        world = np.vstack([ROOM, thebox, walker])
        scan, idx = simulate_scan(world, pose, rng, stamp=0.5 * k)
        c = clf.classify(scan, pose)
        t = truth_of(c, idx, len(ROOM))
        on_person = t >= len(ROOM) + len(thebox)
        on_box = (t >= len(ROOM)) & ~on_person
        if k >= 2:                               # matched against key scans at least min_match_age old
            person_labels.append(c.labels[on_person])
            box_labels.append(c.labels[on_box])
    person_labels, box_labels = np.concatenate(person_labels), np.concatenate(box_labels)
    assert len(person_labels) > 30 and len(box_labels) > 30
    assert np.mean(person_labels == DF) > 0.95
    assert np.mean(box_labels == STF) > 0.95


def test_a_walker_is_not_matched_with_itself_a_moment_ago():
    # a robot standing still at 40 Hz with a person walking 1.2 m/s (3 cm per scan): matched only with
    # key scans a second old, the person is DF; matched with every previous scan it would look static
    def person_labels(params):
        rng = np.random.default_rng(4)
        clf = FeatureClassifier(ROOM, params)
        pose = Pose2D(2.0, 3.0, 0.0)
        labels = []
        for k in range(60):
            world = np.vstack([ROOM, person(5.0, 1.5 + 0.03 * k)])
            scan, idx = simulate_scan(world, pose, rng, stamp=k / 40.0)
            c = clf.classify(scan, pose)
            if k >= 45:
                labels.append(c.labels[idx[c.beams] >= len(ROOM)])
        return np.concatenate(labels)

    aged = person_labels(ClassifierParams())
    every = person_labels(ClassifierParams(keyframe_interval=0.0, min_match_age=0.0))
    assert np.mean(aged == DF) > 0.95
    assert np.mean(every == DF) < 0.25


def test_ltf_threshold_is_the_distance_to_the_map_line():
    # one wall x = 5 facing the sensor; a pose error along x moves every point off the line by that much
    wall = np.array([[5.0, -10.0, 5.0, 10.0]])
    rng = np.random.default_rng(5)
    params = ClassifierParams.from_dict({"ltf_max_distance": 0.2, "refine_pose": False})
    for error, expect in ((0.1, True), (0.17, True), (0.25, False), (0.4, False)):
        scan, _ = simulate_scan(wall, Pose2D(0.0, 0.0, 0.0), rng, noise=0.002, fov=math.radians(90), beams=91)
        c = FeatureClassifier(wall, params).classify(scan, Pose2D(-error, 0.0, 0.0))
        assert len(c.labels) == 91
        assert np.all((c.labels == LTF) == expect), error


def test_line_not_segment_a_point_past_a_segment_end_on_its_line_is_ltf():
    # two collinear pieces with a gap: the beam through the gap hits the far wall in the map, but the
    # scan (a door leaf closed in the gap) returns on the line of the pieces
    segs = np.array([[3.0, -5.0, 3.0, -0.3], [3.0, 0.3, 3.0, 5.0], [8.0, -5.0, 8.0, 5.0]])
    clf = FeatureClassifier(segs, ClassifierParams(neighbour_beams=0))
    scan = LaserScan(0.0, 0.0, 0.05, 20.0, np.array([3.0], np.float32))
    c = clf.classify(scan, Pose2D(0.0, 0.0, 0.0))
    assert c.labels.tolist() == [DF]            # its beam corresponds to the far wall's line
    clf = FeatureClassifier(segs, ClassifierParams(neighbour_beams=1))
    angles = np.array([-0.2, 0.0, 0.2])
    scan = LaserScan(-0.2, 0.2, 0.05, 20.0, np.array([3.0 / math.cos(a) for a in angles], np.float32))
    c = clf.classify(scan, Pose2D(0.0, 0.0, 0.0))
    assert c.labels.tolist() == [LTF, LTF, LTF]  # neighbours' line x = 3 explains the middle point


def test_invalid_and_limit_readings_are_dropped_before_classifying():
    rng = np.random.default_rng(6)
    scan, _ = simulate_scan(ROOM, Pose2D(2, 2, 0), rng, beams=11, fov=math.radians(100))
    r = scan.ranges.copy()
    r[0], r[1], r[2], r[3], r[4] = np.nan, np.inf, scan.range_min, scan.range_max, -1.0
    scan.ranges = r
    c = FeatureClassifier(ROOM).classify(scan, Pose2D(2, 2, 0))
    assert c.beams.tolist() == [5, 6, 7, 8, 9, 10]
    assert c.points.shape == (6, 2) and c.labels.shape == (6,) and c.labels.dtype == np.uint8
    c = FeatureClassifier(ROOM, ClassifierParams(max_range=3.0)).classify(scan, Pose2D(2, 2, 0))
    assert np.all(np.hypot(c.points[:, 0] - 2, c.points[:, 1] - 2) < 3.0)
    # world frame: points lie on the walls
    c = FeatureClassifier(ROOM).classify(scan, Pose2D(2, 2, 0))
    on_wall = (np.abs(c.points[:, 0] - 10) < 0.05) | (np.abs(c.points[:, 1] - 8) < 0.05) | \
        (np.abs(c.points[:, 1]) < 0.05) | (np.abs(c.points[:, 0] - 4) < 0.05)
    assert on_wall.all()
    assert c.counts()["LTF"] == 6


def test_history_is_k_key_scans():
    rng = np.random.default_rng(8)
    thebox = box(7.0, 2.0)
    clf = FeatureClassifier(ROOM, ClassifierParams(history=2, min_match_age=0.0))
    pose = Pose2D(2.0, 3.0, 0.0)
    scan, _ = simulate_scan(np.vstack([ROOM, thebox]), pose, rng, stamp=0.0)
    clf.classify(scan, pose)
    for k in (1, 2):  # two scans without the box push it out of a 2-scan history
        scan, _ = simulate_scan(ROOM, pose, rng, stamp=float(k))
        clf.classify(scan, pose)
    scan, idx = simulate_scan(np.vstack([ROOM, thebox]), pose, rng, stamp=3.0)
    c = clf.classify(scan, pose)
    assert np.all(c.labels[idx[c.beams] >= len(ROOM)] == DF)
    clf.reset()
    assert clf.classify(scan, pose).counts()["STF"] == 0


def test_parameters_from_yaml_mapping():
    p = ClassifierParams()
    assert p.sigma_s == pytest.approx(0.05 ** 2)
    assert p.ltf_max_distance == pytest.approx(0.2)
    assert p.stf_max_distance == pytest.approx(0.15)
    p = ClassifierParams.from_dict({"sigma_s": 0.0016, "stf_max_distance": 0.1, "history": 5})
    assert p.stf_threshold == pytest.approx(threshold_for_distance(0.1, 0.0016))
    assert distance_for_threshold(p.stf_threshold, 0.0016) == pytest.approx(0.1)
    assert p.history == 5
    with pytest.raises(InputError, match=r"mission.yaml:4: 'histroy'"):
        ClassifierParams.from_dict({"histroy": 3}, "mission.yaml:4")
    with pytest.raises(InputError, match="ltf_max_distance"):
        ClassifierParams.from_dict({"ltf_max_distance": 0.2, "ltf_threshold": 0.1})
    with pytest.raises(InputError, match="ltf_threshold"):
        ClassifierParams.from_dict({"ltf_threshold": 1.5}, "m.yaml:2")
    with pytest.raises(InputError, match="history"):
        ClassifierParams(history=0)


def test_empty_scans_and_an_empty_map():
    c = FeatureClassifier(np.zeros((0, 4))).classify(
        LaserScan(0.0, 0.01, 0.05, 20.0, np.array([1.0, 2.0, np.nan], np.float32)), Pose2D(0, 0, 0))
    assert c.labels.tolist() == [DF, DF] and np.isnan(c.expected).all()   # nothing is mapped
    c = FeatureClassifier(ROOM).classify(LaserScan(0.0, 0.01, 0.05, 20.0, np.full(3, np.nan, np.float32)),
                                         Pose2D(2, 2, 0))
    assert c.points.shape == (0, 2) and c.labels.shape == (0,)


def test_pose_refinement_aligns_a_drifted_estimate_to_the_map():
    rng = np.random.default_rng(12)
    world = np.vstack([ROOM, box(6.5, 4.0, yaw=0.3)])
    for k in range(8):
        truth = Pose2D(rng.uniform(1.5, 8.5), rng.uniform(1.0, 3.5), rng.uniform(-3, 3))
        th = rng.uniform(0, 2 * math.pi)
        est = Pose2D(truth.x + 0.3 * math.cos(th), truth.y + 0.3 * math.sin(th), truth.yaw + math.radians(3.0))
        scan, idx = simulate_scan(world, truth, rng, stamp=float(k))
        wall = idx >= 0
        wall &= idx < len(ROOM)
        raw = FeatureClassifier(ROOM, ClassifierParams(refine_pose=False)).classify(scan, est)
        fixed = FeatureClassifier(ROOM).classify(scan, est)
        on_wall = wall[fixed.beams]
        assert np.mean(raw.labels[on_wall] == LTF) < 0.9                 # the error really hurts
        assert np.mean(fixed.labels[on_wall] == LTF) > 0.98
        assert fixed.estimate == est and fixed.pose != est
        assert fixed.pose.distance_to(truth) < 0.03
        assert abs(math.remainder(fixed.pose.yaw - truth.yaw, 2 * math.pi)) < math.radians(0.3)
        assert np.all(fixed.labels[~on_wall] != LTF)                     # the box is not pulled onto the map


def test_pose_refinement_leaves_an_unconstrained_direction_alone():
    # two parallel walls: a scan constrains y and yaw, not x along the corridor
    corridor = np.array([[-50.0, 1.0, 50.0, 1.0], [-50.0, -1.0, 50.0, -1.0]])
    rng = np.random.default_rng(13)
    truth = Pose2D(0.0, 0.0, 0.0)
    scan, _ = simulate_scan(corridor, truth, rng, range_max=8.0)
    est = Pose2D(0.4, 0.15, 0.02)
    c = FeatureClassifier(corridor).classify(scan, est)
    assert abs(c.pose.x - 0.4) < 0.02 and abs(c.pose.y) < 0.02 and abs(c.pose.yaw) < 0.005
    # a correction beyond the plausible is refused: the estimate is kept
    far = Pose2D(0.0, 0.9, 0.0)
    c = FeatureClassifier(corridor, ClassifierParams(refine_max_shift=0.5)).classify(scan, far)
    assert c.pose == far
