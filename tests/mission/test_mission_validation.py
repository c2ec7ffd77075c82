"""Every validation error of a mission file, with its file:line:column, the key, and the suggested name."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from live_bt.cli import main as cli_main
from live_bt.mission import ValidationFailed, load_mission
from live_bt.mission.loader import shipped_missions

MISSIONS = shipped_missions()["live"].parent
WORLD = MISSIONS / "apartment" / "world.yaml"

BASE = f"""\
name: t
world: {WORLD}
planner: {{setting: lidar_cpp}}
live: {{enabled: true}}
team:
  - name: a1
    plugin: sim
    model: {{kind: a1}}
  - name: hsr
    plugin: sim
tree:
  root:
    Sequence:
      children:
        - RobotHealthy
        - FollowCoverage
"""


def write(tmp_path: Path, text: str, name: str = "m.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def line_of(path: Path, needle: str, nth: int = 0) -> int:
    hits = [i + 1 for i, line in enumerate(path.read_text().splitlines()) if needle in line]
    return hits[nth]


def errors(path: Path, **kw) -> list:
    with pytest.raises(ValidationFailed) as exc:
        load_mission(path, **kw)
    return exc.value.errors


def one(path: Path, **kw):
    errs = errors(path, **kw)
    assert len(errs) == 1, [str(e) for e in errs]
    return errs[0]


def test_base_mission_is_valid(tmp_path):
    m = load_mission(write(tmp_path, BASE))
    assert [r.name for r in m.team] == ["a1", "hsr"] and m.setting == "lidar_cpp"


def test_unknown_node_type_suggests_closest(tmp_path):
    p = write(tmp_path, BASE.replace("- FollowCoverage", "- FolowCoverage"))
    e = one(p)
    assert e.location.line == line_of(p, "FolowCoverage") and e.location.column == 11
    assert e.key == "FolowCoverage" and "unknown node type" in str(e) and "Did you mean 'FollowCoverage'" in str(e)
    assert str(e).startswith(f"{p.name}:{e.location.line}:11") or f"m.yaml:{e.location.line}:11" in str(e)


def test_unknown_node_parameter_suggests_closest(tmp_path):
    p = write(tmp_path, BASE.replace("- FollowCoverage", "- Recovery: {numer_of_retries: 2, children: "
                                     "[FollowCoverage, Stop]}"))
    e = one(p)
    assert e.location.line == line_of(p, "numer_of_retries") and e.key == "numer_of_retries"
    assert "Did you mean 'number_of_retries'" in str(e)


def test_missing_required_parameter(tmp_path):
    p = write(tmp_path, BASE.replace("- FollowCoverage", "- Wait: {}"))
    e = one(p)
    assert e.location.line == line_of(p, "Wait") and e.key == "duration" and "missing required" in str(e)


def test_wrong_type(tmp_path):
    p = write(tmp_path, BASE.replace("- FollowCoverage", "- Wait: {duration: soon}"))
    e = one(p)
    assert e.location.line == line_of(p, "soon") and e.key == "duration" and "expected a number" in str(e)
    p = write(tmp_path, BASE.replace("{enabled: true}", "{enabled: yes please}"))
    e = one(p)
    assert e.location.line == line_of(p, "yes please") and e.key == "live.enabled"


def test_wrong_children_count(tmp_path):
    p = write(tmp_path, BASE.replace("- FollowCoverage", "- Recovery: {children: [FollowCoverage]}"))
    e = one(p)
    assert e.location.line == line_of(p, "Recovery") and "exactly 2 children" in str(e)


def test_undefined_include(tmp_path):
    p = write(tmp_path, "include: [commn.yaml, extra.yaml]\n" + BASE)
    write(tmp_path, "description: extra\n", "extra.yaml")
    write(tmp_path, "run: {time_limit: 5}\n", "common.yaml")
    e = one(p)
    assert e.location.line == 1 and e.location.column == 11 and e.key == "commn.yaml"
    assert "not found" in str(e) and "Did you mean 'common.yaml'" in str(e)


def test_undefined_subtree_and_tree_file(tmp_path):
    p = write(tmp_path, BASE.replace("- FollowCoverage", "- Subtree: {tree: Recoverys}")
              + "  subtrees:\n    Recoveries: {Wait: {duration: 1}}\n")
    e = one(p)
    assert e.location.line == line_of(p, "Recoverys") and e.key == "Recoverys"
    assert "undefined subtree" in str(e) and "Did you mean 'Recoveries'" in str(e)
    text = BASE[:BASE.index("tree:")] + "tree: trees/serch.yaml\n"
    (tmp_path / "trees").mkdir()
    write(tmp_path, "root: Stop\n", "trees/search.yaml")
    p = write(tmp_path, text)
    e = one(p)
    assert e.location.line == line_of(p, "serch") and "tree file not found" in str(e) and "search.yaml" in str(e)


def test_subtree_cycle(tmp_path):
    p = write(tmp_path, BASE.replace("- FollowCoverage", "- Subtree: {tree: A}")
              + "  subtrees:\n    A: {Subtree: {tree: B}}\n    B: {Inverter: {child: {Subtree: {tree: A}}}}\n")
    errs = errors(p)
    assert any("includes itself" in str(e) for e in errs)


def test_plugin_not_installed(tmp_path):
    p = write(tmp_path, BASE.replace("plugin: sim\n    model", "plugin: simm\n    model"))
    e = one(p)
    assert e.location.line == line_of(p, "simm") and e.key == "team[0].plugin"
    assert "not installed" in str(e) and "Did you mean 'sim'" in str(e)


def test_robot_override_checks_name_and_plugin(tmp_path):
    p = write(tmp_path, BASE)
    errs = errors(p, overrides={"hsrr": "sim", "a1": "nope"})
    text = "\n".join(map(str, errs))
    assert "no robot of that name" in text and "Did you mean 'hsr'" in text
    assert "'nope' (from --robot override) is not installed" in text


def test_robot_named_twice(tmp_path):
    p = write(tmp_path, BASE.replace("  - name: hsr", "  - name: a1"))
    e = one(p)
    assert e.location.line == line_of(p, "name: a1", 1) and "robot named twice" in str(e)
    assert f"first at {p.name}" in str(e) or "first at" in str(e)


def test_unknown_section_and_model_keys(tmp_path):
    p = write(tmp_path, BASE.replace("planner:", "planer:"))
    errs = errors(p)
    text = "\n".join(map(str, errs))
    assert "Did you mean 'planner'" in text and "missing required parameter" in text
    p = write(tmp_path, BASE.replace("{kind: a1}", "{kind: a1, lidar: {beam: 100}}"))
    e = one(p)
    assert e.key == "team[0].model.lidar.beam" and "Did you mean 'beams'" in str(e)
    assert e.location.line == line_of(p, "beam: 100")


def test_bad_choice_suggests(tmp_path):
    p = write(tmp_path, BASE.replace("lidar_cpp", "lidar"))
    e = one(p)
    assert e.key == "planner.setting" and "Did you mean 'lidar_cpp'" in str(e)


def test_perception_params_checked_before_run(tmp_path):
    p = write(tmp_path, BASE.replace("{enabled: true}", "{enabled: true, classifier: {sigma: 0.1}}"))
    e = one(p)
    assert e.key.startswith("live.classifier") and e.location.line == line_of(p, "classifier")


def test_several_errors_reported_together_in_file_order(tmp_path):
    text = (BASE.replace("- FollowCoverage", "- FollowCoverag").replace("plugin: sim\n    model", "plugin: xx\n"
            "    model").replace("{setting: lidar_cpp}", "{setting: lidar_cpp, speed: 3}"))
    p = write(tmp_path, text)
    errs = errors(p)
    assert len(errs) == 3
    assert [e.location.line for e in errs] == sorted(e.location.line for e in errs)
    assert {e.key for e in errs} == {"planner.speed", "team[0].plugin", "FollowCoverag"}


def test_duplicate_keys_and_custom_tags_refused(tmp_path):
    p = write(tmp_path, BASE + "name: again\n")
    e = one(p)
    assert e.location.line == line_of(p, "name: again") and "written twice" in str(e)
    p = write(tmp_path, BASE.replace("name: t", "name: !!python/object:os.system ls"))
    e = one(p)
    assert e.location.line == 1 and "not allowed" in str(e)
    p = write(tmp_path, BASE.replace("name: t", "name: !!python/object/apply:os.system [ls]"))
    assert "not allowed" in str(one(p))


def test_yaml_syntax_error_has_line(tmp_path):
    p = write(tmp_path, BASE.replace("  - name: hsr", "  - name: [hsr"))
    with pytest.raises(Exception) as exc:
        load_mission(p)
    assert "YAML syntax error" in str(exc.value) and f"{p.name}:" in str(exc.value)


def test_world_errors_and_missing_roles(tmp_path):
    p = write(tmp_path, BASE.replace("  - name: hsr", "  - name: spot"))
    e = one(p)
    assert e.location.line == line_of(p, "name: spot") and "no start pose" in str(e)
    p = write(tmp_path, BASE.replace(str(WORLD), str(WORLD.parent / "wrld.yaml")))
    e = one(p)
    assert e.key == "world" and "Did you mean 'world.yaml'" in str(e)


def test_cli_validate_exits_nonzero_without_traceback(tmp_path, capsys):
    p = write(tmp_path, BASE.replace("- FollowCoverage", "- FolowCoverage").replace("plugin: sim\n    model",
                                                                                    "plugin: simm\n    model"))
    assert cli_main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "2 problems found" in err
    assert "Did you mean 'FollowCoverage'" in err and "Did you mean 'sim'" in err
    assert cli_main(["validate", str(write(tmp_path, BASE, "ok.yaml"))]) == 0
    assert "OK" in capsys.readouterr().out
    assert cli_main(["validate", "liv"]) == 2
    assert "Did you mean 'live'" in capsys.readouterr().err


def test_validate_checks_simulated_robot_params(tmp_path, capsys):
    p = write(tmp_path, BASE.replace("    model: {kind: a1}", "    model: {kind: a1}\n    params: {fall_hazard: 0.1}"))
    assert cli_main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"m.yaml:{line_of(p, 'fall_hazard')}:" in err and "'params'" in err
    assert "Did you mean 'fall_hazard' -> 'fall_hazard_per_m'?" in err and "Traceback" not in err


def test_wall_clock_refused_for_simulated_robots(tmp_path):
    p = write(tmp_path, BASE + "run: {clock: wall}\n")
    e = one(p)
    assert e.key == "run.clock" and e.location.line == line_of(p, "clock: wall") and "simulated time" in str(e)


def test_validate_calls_a_plugins_own_param_check(tmp_path, capsys):
    p = write(tmp_path, BASE.replace("plugin: sim\n    model: {kind: a1}",
                                     "plugin: a1\n    model: {kind: a1}\n    params: {control_rat: 20}"))
    assert cli_main(["validate", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"m.yaml:{line_of(p, 'control_rat')}:" in err and "plugin 'a1' refused" in err
    assert "Did you mean 'control_rat' -> 'control_rate'?" in err


def test_unreadable_and_odd_files_are_input_errors(tmp_path, capsys):
    (tmp_path / "bin.yaml").write_bytes(b"\x00\xff\xfe")
    (tmp_path / "list.yaml").write_text("- a\n")
    (tmp_path / "empty.yaml").write_text("")
    for name, needle in (("bin.yaml", "not a UTF-8 text file"), ("list.yaml", "is a mapping of sections"),
                         ("empty.yaml", "'world': missing required")):
        assert cli_main(["validate", str(tmp_path / name)]) == 2
        err = capsys.readouterr().err
        assert needle in err and "Traceback" not in err, err


def test_recursive_and_exploding_aliases_refused(tmp_path):
    p = write(tmp_path, "a: &x [1, *x]\n")
    assert "alias refers to a collection containing it" in str(one(p))
    lines = ["l0: &l0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 10) + "]" for i in range(1, 7)]
    p = write(tmp_path, "\n".join(lines) + "\n", "bomb.yaml")
    with pytest.raises(Exception, match="aliases expanding too much"):
        load_mission(p)
