"""live_bt.testing.grids are as described: the door is the only way through, the closet is sealed."""

from __future__ import annotations

from scipy import ndimage

from live_bt.testing.grids import rooms_with_closet, two_rooms


def test_two_rooms_door_is_the_only_way_through():
    d = two_rooms().data
    free = d == 0
    lab, n = ndimage.label(free)
    assert n == 1                                     # one free region: the rooms connect
    sealed = free.copy()
    sealed[25:36, 60:62] = False                      # close the door
    assert ndimage.label(sealed)[1] == 2


def test_closet_is_sealed():
    lab, n = ndimage.label(rooms_with_closet().data == 0)
    assert n == 2
    assert lab[50, 8] != lab[10, 30]                  # inside the closet vs the left room
