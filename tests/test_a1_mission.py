"""missions/team_a1_can.yaml: the `live` mission with the A1 on its CAN plugin (emulated base), HSR simulated."""

from __future__ import annotations

from live_bt.mission.loader import load_mission


def test_team_a1_can_differs_from_live_by_one_word():
    can, live = load_mission("team_a1_can"), load_mission("live")
    assert [r.name for r in can.team] == [r.name for r in live.team] == ["a1", "hsr"]
    assert {r.name: r.plugin for r in can.team} == {"a1": "a1", "hsr": "sim"}
    assert {r.name: r.plugin for r in live.team} == {"a1": "sim", "hsr": "sim"}
    for a, b in zip(can.team, live.team):
        assert a.model == b.model, f"{a.name}: the model must stay the one of the shared team"
        assert a.params == b.params
    assert (can.setting, can.live, can.server, can.run["tick_rate"]) == (live.setting, live.live, live.server,
                                                                         live.run["tick_rate"])
    # the same swap from the command line
    swapped = load_mission("live", overrides={"a1": "a1"})
    assert {r.name: r.plugin for r in swapped.team} == {"a1": "a1", "hsr": "sim"}
