"""Object tracks: association across frames and robots, the filter, the SPRT of hits and misses, the bounded store."""

from __future__ import annotations

import math

import numpy as np
import pytest

from live_bt.detection import Detection
from live_bt.errors import InputError
from live_bt.fov import camera_triangle
from live_bt.geometry import Pose2D
from live_bt.team.object_tracks import ObjectTracks, TrackParams

DENSITY = 0.02     # prior objects per m^2 for these tests


def store(**params):
    return ObjectTracks(TrackParams(**params), object_density=DENSITY)


def det(x, y, t, robot="hsr", view=(0.0, 0.0), std=0.1, label="suitcase", rng=1.5):
    return Detection(label, x, y, t, robot, robot_pose=Pose2D(view[0], view[1], 0.0), position_std=std, range=rng)


def frame(origin=(0.0, 0.0), yaw=0.0):
    """An HSR camera frame: 58 degrees, 4 m, from ``origin`` facing ``yaw``."""
    return camera_triangle(Pose2D(origin[0], origin[1], yaw), math.radians(58.0), 4.0)


def watch(tracks, x, y, hits, t0=0.0, walls=None):
    """A camera at the origin watching (x, y) for len(hits) frames; frame k detects it when hits[k]. Returns
    whether any track there was ever confirmed."""
    confirmed = False
    for k, hit in enumerate(hits):
        touched = {tracks.add(det(x, y, t0 + 0.2 * k, rng=math.hypot(x, y))).id} if hit else set()
        tracks.look(frame(), touched)
        confirmed |= any(t.confirmed for t in tracks.tracks())
    return confirmed


def test_a_decoy_beside_a_target_keeps_its_own_track():
    rng = np.random.default_rng(3)
    tracks = store()
    for k in range(30):          # both in every frame, 1 m apart, noise 0.1 m
        for x in (2.0, 3.0):
            tracks.add(det(x + 0.1 * rng.standard_normal(), 1.0 + 0.1 * rng.standard_normal(), 0.2 * k))
    a, b = sorted(tracks.tracks(), key=lambda t: t.x)
    assert len(tracks) == 2 and a.detections == b.detections == 30
    assert abs(a.x - 2.0) < 0.08 and abs(b.x - 3.0) < 0.08 and a.confirmed and b.confirmed


def test_a_decoy_seen_at_a_low_rate_over_many_frames_is_never_confirmed():
    """A look-alike in view for 60 s, detected in every 6th frame (a sixth of the frames; P_D at 1.5 m is 0.8):
    it dies on the frames between and comes back, never confirmed; with every frame a detection, it would be."""
    tracks = store()
    assert not watch(tracks, 1.5, 0.0, [k % 6 == 0 for k in range(300)])
    assert tracks.deleted >= 40 and all(not t.confirmed for t in tracks.tracks())
    assert watch(store(), 1.5, 0.0, [True] * 10)


def test_a_lone_false_alarm_is_never_confirmed_and_dies_on_frames_that_see_nothing_there():
    tracks = store()
    alarm = tracks.add(det(1.5, 0.2, 0.0, rng=1.5))
    assert not alarm.confirmed
    dead = []
    for k in range(20):
        dead += tracks.look(frame(), stamp=1.0 + 0.2 * k)
    assert dead == [alarm] and alarm.id not in tracks and tracks.deleted == 1
    assert tracks.deleted_tracks() == [alarm] and 1.0 < alarm.deleted_at <= 2.0, "the record keeps it, with when"
    assert alarm.misses <= 5, "a second of frames that see nothing there at 1.5 m suffices"
    assert not alarm.confirmed


def test_a_true_target_seen_in_a_few_consecutive_frames_is_confirmed():
    tracks = store()
    for k in range(10):                   # 2 s in view at 1.5 m, a miss in every 4th frame (P_D 0.8)
        if k % 4 != 3:
            tracks.add(det(1.5, 0.2, 0.2 * k, rng=1.5))
        tracks.look(frame(), {t.id for t in tracks.tracks()} if k % 4 != 3 else set())
    (track,) = tracks.tracks()
    assert track.confirmed and track.confirmed_at <= 2.0 and track.misses == 2
    for _ in range(50):                   # confirmed is final: frames that miss it later do not delete it
        tracks.look(frame())
    assert track.id in tracks and track.confirmed


def test_a_track_behind_a_mapped_wall_is_not_penalised_by_frames_that_cannot_see_it():
    wall = np.array([[1.0, -2.0, 1.0, 2.0]])          # a wall 1 m ahead of the camera
    tracks = ObjectTracks(TrackParams(), wall, object_density=DENSITY)
    behind = tracks.add(det(2.5, 0.0, 0.0, rng=2.5))
    for _ in range(30):
        assert tracks.look(frame()) == []
    assert behind.misses == 0 and behind.id in tracks
    open_view = store()
    seen = open_view.add(det(2.5, 0.0, 0.0, rng=2.5))
    for _ in range(30):
        open_view.look(frame())
    assert seen.id not in open_view, "without the wall the same frames delete it"


def test_a_grazing_view_into_a_slot_is_no_look_but_a_view_along_it_is():
    # a slot 0.8 m wide, walls along y = +-0.4 from x = 1.5 to 3.5, open towards the camera at the origin
    slot = np.array([[1.5, -0.4, 3.5, -0.4], [1.5, 0.4, 3.5, 0.4], [3.5, -0.4, 3.5, 0.4]])
    tracks = ObjectTracks(TrackParams(), slot, object_density=DENSITY)
    deep = tracks.add(det(2.8, 0.2, 0.0, rng=2.8))                # against the north wall, deep in the slot
    grazing = frame((0.0, -1.0), math.atan2(1.2, 2.8))           # from the side: the sight line skims the wall's end
    along = frame((0.0, 0.0), 0.0)                               # straight into the slot's mouth
    xy = np.array([[deep.x, deep.y]])
    assert not tracks.in_view(grazing, xy)[0], "the band's wall-side edge is cut by the slot's south wall"
    thin = ObjectTracks(TrackParams(los_width=0.01), slot, object_density=DENSITY)
    assert thin.in_view(grazing, xy)[0], "a single sight line clears the wall's end"
    assert tracks.in_view(along, xy)[0]
    for _ in range(30):
        tracks.look(grazing)
    assert deep.misses == 0 and deep.id in tracks


def test_a_frame_taken_turning_fast_counts_no_miss():
    tracks = store()
    seen = tracks.add(det(1.5, 0.0, 0.0, rng=1.5))
    for _ in range(30):
        assert tracks.look(frame(), turn_rate=1.2) == []         # blurred: twice the default max_turn_rate
    assert seen.misses == 0 and seen.id in tracks
    tracks.look(frame(), turn_rate=0.3)
    assert seen.misses == 1


def test_frames_that_barely_or_never_cover_a_track_do_not_count():
    tracks = store()
    edge = tracks.add(det(2.0, 2.0 * math.tan(math.radians(29.0)) - 0.1, 0.0, rng=2.0))  # 0.1 m inside the edge
    far = tracks.add(det(4.5, 0.0, 0.0, rng=4.5))                                       # beyond the range
    behind = tracks.add(det(-2.0, 0.0, 0.0, rng=2.0))                                   # behind the camera
    for _ in range(30):
        tracks.look(frame())
    assert edge.misses == far.misses == behind.misses == 0 and len(tracks) == 3


def test_the_score_is_the_sprt_of_hits_and_misses():
    p = TrackParams()
    tracks = store()
    t = tracks.add(det(2.0, 0.0, 0.0, rng=2.0))
    pd = p.detect_probability(2.0)
    assert t.clutter_score == pytest.approx(math.log(pd * DENSITY / p.false_alarm_density))
    assert t.lookalike_score == pytest.approx(-math.log(p.lookalike_factor))
    tracks.look(frame())
    assert t.clutter_score == pytest.approx(math.log(pd * DENSITY / p.false_alarm_density) + math.log(1 - pd))
    assert t.lookalike_score == pytest.approx(-math.log(p.lookalike_factor) + math.log(1 - pd)
                                              - math.log(1 - p.lookalike_factor * pd))
    assert t.score == min(t.clutter_score, t.lookalike_score)
    assert p.confirm_score == pytest.approx(math.log((1 - p.beta) / p.alpha))
    assert p.delete_score == pytest.approx(math.log(p.beta / (1 - p.alpha)))


def test_p_detect_is_read_between_bin_centres_and_falls_to_zero_at_the_table_end():
    p = TrackParams(p_detect=[0.9, 0.5, 0.3], p_detect_bin=1.0)
    assert p.detect_probability(0.0) == p.detect_probability(0.5) == pytest.approx(0.9)
    assert p.detect_probability(1.5) == pytest.approx(0.5)          # a bin's centre holds its value
    assert p.detect_probability(1.25) == pytest.approx(0.6)         # a quarter of the way from 0.9 to 0.5
    assert p.detect_probability(2.0) == pytest.approx(0.4)          # a bin's far end: between it and the next
    assert p.detect_probability(2.75) == pytest.approx(0.15)        # last centre to 0 at the table's end
    assert p.detect_probability(3.0) == p.detect_probability(7.0) == 0.0
    # a far viewpoint's misses weigh what the detector's rate there is, not its bin's mean
    q = TrackParams()
    assert q.detect_probability(3.45) < q.p_detect[6] and q.detect_probability(3.05) > q.p_detect[6]


def test_the_filter_is_the_inverse_variance_mean_and_narrows():
    tracks = store(pose_std=0.0)      # the camera's spread alone
    t = tracks.add(det(1.0, 0.0, 0.0, std=0.1))
    tracks.add(det(1.2, 0.0, 0.1, std=0.2))
    assert t.x == pytest.approx((1.0 / 0.01 + 1.2 / 0.04) / (1 / 0.01 + 1 / 0.04))
    assert t.std == pytest.approx(1.0 / math.sqrt(1 / 0.01 + 1 / 0.04)) and t.std < 0.1


def test_a_far_detection_or_another_class_starts_a_track():
    tracks = store()
    tracks.add(det(0.0, 0.0, 0.0))
    tracks.add(det(0.8, 0.0, 0.1))            # 3.1 sigma of the combined spread away (0.1 m camera, 0.15 m pose)
    tracks.add(det(0.0, 0.0, 0.2, label="chair"))
    assert len(tracks) == 3 and len(tracks.tracks("suitcase")) == 2


def test_the_store_is_bounded_keeping_confirmed_tracks():
    tracks = store(max_tracks=5)
    for k in range(8):
        tracks.add(det(0.0, 0.0, 0.2 * k))    # confirmed
    for k in range(20):
        tracks.add(det(2.0 * k + 5, 0.0, 10.0 + k))
    assert len(tracks) == 5 and tracks.dropped == 16
    assert len(tracks.confirmed()) == 1 and {t.x for t in tracks.tracks()} >= {0.0, 43.0}


def test_bad_params_name_the_key():
    with pytest.raises(InputError, match="gate"):
        TrackParams(gate=0)
    with pytest.raises(InputError, match="alpha"):
        TrackParams(alpha=0.7)
    with pytest.raises(InputError, match="p_detect"):
        TrackParams(p_detect=[0.5, 1.0])
    with pytest.raises(InputError, match="min_viewpoints"):
        TrackParams.from_dict({"min_viewpoints": 2})
    with pytest.raises(InputError, match="object_density"):
        ObjectTracks(TrackParams())


def test_detections_shifted_by_drift_stay_one_track():
    """One robot's pose estimate drifting 0.3 m while it watches one object: one track, not two."""
    tracks = store()
    for k in range(20):
        tracks.add(det(2.0 + 0.015 * k, 1.0, 0.2 * k, std=0.06))
    assert len(tracks) == 1 and tracks.tracks()[0].detections == 20


def test_a_teammate_seeing_a_well_watched_object_through_its_own_drift_joins_its_track():
    """Ten HSR frames make the mean's filter variance small, but not the HSR's pose error in it: an A1 detection
    0.62 m off (the two robots' drifts apart) is the same object, not a second one."""
    tracks = store()
    for k in range(10):
        tracks.add(det(2.0, 1.0, 0.2 * k))
    (track,) = tracks.tracks()
    assert track.variance < 0.005                             # the filter alone: 3 sigma would be under 0.55 m
    tracks.add(det(2.62, 1.0, 5.0, robot="a1"))
    assert len(tracks) == 1 and track.detections == 11 and track.robots == {"hsr", "a1"}
    tracks.add(det(3.6, 1.0, 6.0, robot="a1"))                # 1.6 m off: another object
    assert len(tracks) == 2
