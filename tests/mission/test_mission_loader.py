"""Loading missions: locations kept, includes merged, shipped missions, generated docs and JSON Schema."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import jsonschema
import pytest
import yaml

from live_bt.cli import main as cli_main
from live_bt.located import YList, YMap, load_located
from live_bt.mission import load_mission
from live_bt.mission.docs import render
from live_bt.mission.loader import resolve_mission, shipped_missions
from live_bt.mission.schema import mission_json_schema

ROOT = Path(__file__).resolve().parents[2]
PAPER_MISSIONS = ("lidar_cpp", "visual_cpp", "live")


def test_located_yaml_keeps_line_and_column_of_everything(tmp_path):
    p = tmp_path / "a.yaml"
    p.write_text("top:\n  x: 1\n  list:\n    - a\n    -   b: 2.5\n")
    data = load_located(p)
    assert isinstance(data, YMap) and data["top"]["x"] == 1
    top = data["top"]
    assert (top.key_loc["x"].line, top.key_loc["x"].column) == (2, 3)
    assert (top.val_loc["x"].line, top.val_loc["x"].column) == (2, 6)
    lst = top["list"]
    assert isinstance(lst, YList) and lst.item_loc[1].line == 5 and lst.item_loc[1].column == 9
    assert lst[1].val_loc["b"].column == 12 and lst[1]["b"] == 2.5


def test_shipped_missions_resolve_by_name_and_path():
    names = set(shipped_missions())
    assert {"lidar_cpp", "visual_cpp", "live", "live_realloc", "live_short"} <= names
    assert resolve_mission("live") == (ROOT / "missions" / "live.yaml").resolve()
    assert resolve_mission(str(ROOT / "missions" / "live.yaml")).name == "live.yaml"


def test_paper_missions_share_one_tree_and_differ_only_in_planner_and_live():
    missions = {n: load_mission(n) for n in PAPER_MISSIONS}
    trees = {m.tree.files[0] for m in missions.values()}
    assert len(trees) == 1 and next(iter(trees)).endswith("trees/search.yaml")
    settings = {n: (m.setting, m.live["enabled"]) for n, m in missions.items()}
    assert settings == {"lidar_cpp": ("lidar_cpp", False), "visual_cpp": ("visual_cpp", False),
                        "live": ("lidar_cpp", True)}

    def rest(m):
        return (m.world_path, [(r.name, r.plugin, r.model, r.params) for r in m.team], m.server, m.run)

    first = rest(missions["lidar_cpp"])
    assert all(rest(m) == first for m in missions.values())
    realloc = load_mission("live_realloc")
    assert realloc.server["reallocate_on_failure"] and realloc.live == missions["live"].live
    assert not missions["live"].server["reallocate_on_failure"]


def test_include_merges_mappings_and_including_file_wins(tmp_path):
    shipped = shipped_missions()["live"].parent
    (tmp_path / "base.yaml").write_text(textwrap.dedent(f"""\
        world: {shipped / 'apartment' / 'world.yaml'}
        tree: {shipped / 'trees' / 'search.yaml'}
        team: [{{name: a1}}, {{name: hsr}}]
        planner: {{setting: lidar_cpp}}
        run: {{time_limit: 100, tick_rate: 5}}
        """))
    (tmp_path / "base.yaml").write_text((tmp_path / "base.yaml").read_text() + "name: base\ndescription: b\n")
    (tmp_path / "m.yaml").write_text("include: [base.yaml]\nrun: {time_limit: 42}\nlive: {enabled: true}\n")
    m = load_mission(tmp_path / "m.yaml")
    assert m.run["time_limit"] == 42.0 and m.run["tick_rate"] == 5.0      # deep-merged, own key wins
    assert m.live["enabled"] and [r.plugin for r in m.team] == ["sim", "sim"]
    assert m.name == "m" and m.description == ""                          # name and description not inherited
    assert len(m.files) == 2


def test_include_cycle_is_an_error(tmp_path):
    (tmp_path / "a.yaml").write_text("include: [b.yaml]\n")
    (tmp_path / "b.yaml").write_text("include: [a.yaml]\n")
    with pytest.raises(Exception) as exc:
        load_mission(tmp_path / "a.yaml")
    assert "include cycle" in str(exc.value) and "b.yaml:1:" in str(exc.value).replace(str(tmp_path) + "/", "")


def test_tree_file_include_brings_subtrees(tmp_path):
    shipped = shipped_missions()["live"].parent
    (tmp_path / "lib.yaml").write_text("subtrees:\n  Pause: {Wait: {duration: 1.5}}\n")
    (tmp_path / "tree.yaml").write_text("include: [lib.yaml]\nroot:\n  Sequence:\n    children:\n"
                                        "      - Subtree: {tree: Pause}\n      - Stop\n")
    (tmp_path / "m.yaml").write_text(f"world: {shipped / 'apartment' / 'world.yaml'}\ntree: tree.yaml\n"
                                     "team: [{name: a1}, {name: hsr}]\nplanner: {setting: visual_cpp}\n")
    m = load_mission(tmp_path / "m.yaml")
    assert set(m.tree.subtrees) == {"Pause"} and m.tree.root.children[0].type == "Subtree"
    assert m.tree.subtrees["Pause"].params == {"duration": 1.5}


def test_generated_docs_are_committed():
    path = ROOT / "docs" / "missions.md"
    text = path.read_text(encoding="utf-8")
    assert render(text) == text, "docs/missions.md is out of date: run `live-bt docs`"
    from live_bt.bt.registry import node_types

    for name in node_types():
        assert f"##### `{name}`" in text


def test_json_schema_accepts_shipped_missions_and_rejects_typos():
    schema = mission_json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for path in sorted((ROOT / "missions").glob("*.yaml")) + [ROOT / "missions" / "common" / "apartment_team.yaml"]:
        errors = list(validator.iter_errors(yaml.safe_load(path.read_text())))
        assert not errors, (path, [e.message for e in errors])
    bad = yaml.safe_load((ROOT / "missions" / "common" / "apartment_team.yaml").read_text())
    bad["team"][0]["model"]["lidar"]["beam"] = 5
    assert list(validator.iter_errors(bad))
    tree = yaml.safe_load((ROOT / "missions" / "trees" / "search.yaml").read_text())
    tree_validator = jsonschema.Draft202012Validator({**schema["$defs"]["tree_file"], "$defs": schema["$defs"]})
    assert not list(tree_validator.iter_errors(tree))
    tree["root"]["Selector"]["children"][0] = "AllTargetFound"
    assert list(tree_validator.iter_errors(tree))


def test_cli_schema_and_tree(tmp_path, capsys):
    out = tmp_path / "mission.schema.json"
    assert cli_main(["schema", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["title"] == "live_bt mission"
    dot = tmp_path / "t.dot"
    assert cli_main(["tree", "live", "--dot", str(dot)]) == 0
    printed = capsys.readouterr().out
    assert "FollowCoverage" in printed and "⟨subtree Inspect⟩" in printed and "└── ▶ ReportFailure" in printed
    text = dot.read_text()
    assert text.startswith('digraph "live"') and text.count("->") == text.count("[label=") - 1


def test_cli_delegates_bench_and_ros_commands(monkeypatch, capsys):
    import sys
    import types

    seen = {}
    fake_bench = types.ModuleType("live_bt.experiment.cli")
    fake_bench.main = lambda argv: seen.setdefault("bench", argv) and 0
    monkeypatch.setitem(sys.modules, "live_bt.experiment.cli", fake_bench)
    assert cli_main(["bench", "--quick", "--seeds", "2"]) == 0
    assert seen["bench"] == ["--quick", "--seeds", "2"]
    fake_ros = types.ModuleType("live_bt.ros2.commands")
    fake_ros.main = lambda cmd, argv: seen.setdefault("ros", (cmd, argv)) and 0
    monkeypatch.setitem(sys.modules, "live_bt.ros2.commands", fake_ros)
    assert cli_main(["sim-ros", "live"]) == 0 and seen["ros"] == ("sim-ros", ["live"])
    monkeypatch.setitem(sys.modules, "live_bt.ros2.commands", None)      # the ROS layer not installed
    assert cli_main(["server", "live"]) == 2
    assert "needs the ROS 2 layer" in capsys.readouterr().err


def test_committed_schemas_are_generated_and_named_by_the_shipped_files():
    from live_bt.mission.schema import schema_text

    for name, tree_file in (("mission.schema.json", False), ("tree.schema.json", True)):
        committed = (ROOT / "missions" / name).read_text(encoding="utf-8")
        assert committed == schema_text(tree_file), f"missions/{name} is stale: run live-bt schema --out ..."
    assert (ROOT / "missions" / "live.yaml").read_text().startswith("# yaml-language-server: $schema=")


def test_every_shipped_mission_loads():
    for name in shipped_missions():
        m = load_mission(name)
        assert m.tree.root is not None and len(m.team) == 2 and m.world is not None, name
