"""A corpus of malformed missions, trees, worlds and maps: `live-bt validate` answers each with exit status 2 and
a file:line message (no traceback), in bounded time and memory.

Most cases run in-process (fast); the memory bombs also run in a subprocess under an address-space limit.
"""

from __future__ import annotations

import re
import resource
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from live_bt.cli import main as cli_main

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
LIVE = MISSIONS / "live.yaml"
APARTMENT_MAP = MISSIONS / "apartment" / "apartment.vectormap.txt"
WORLD = (MISSIONS / "apartment" / "world.yaml").read_text().replace(
    "map: apartment.vectormap.txt", f"map: {APARTMENT_MAP}")
SECONDS = 60                 # a hang guard, not a speed figure: every case takes well under a second or two
MAX_RSS_GROWTH_MB = 300      # the process's peak RSS may not grow more than this for one case
LOCATED = re.compile(r"[\w./-]+\.(yaml|txt|json|pgm):\d+")


@dataclass
class Case:
    """Files written into a fresh folder; ``m.yaml`` is validated; ``expect`` must appear in the message."""

    id: str
    files: dict[str, str | bytes]
    expect: str
    bomb: bool = False       # also run in a subprocess with an address-space limit
    extra: dict[str, str] = field(default_factory=dict)


def mission(extra: str = "", world: bool = False) -> str:
    """A mission including the shipped ``live`` with ``extra`` YAML (its own world.yaml when ``world``)."""
    return f"name: corpus\ninclude: [{LIVE}]\n" + ("world: world.yaml\n" if world else "") + extra


def team(a1_model: str = "", a1_params: str = "{}", a1_plugin: str = "sim") -> str:
    return (f"team:\n  - {{name: a1, plugin: {a1_plugin}, model: {{kind: a1{a1_model}}}, params: {a1_params}}}\n"
            "  - {name: hsr, plugin: sim}\n")


def world(replace: dict[str, str] | None = None, append: str = "") -> str:
    text = WORLD
    for old, new in (replace or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    return text + append


def with_world(text: str, expect: str, id: str, bomb: bool = False, **files: str | bytes) -> Case:
    return Case(id, {"m.yaml": mission(world=True), "world.yaml": text, **files}, expect, bomb)


def with_map(name: str, content: str | bytes, expect: str, id: str, bomb: bool = False, **files: str | bytes) -> Case:
    return with_world(world({f"map: {APARTMENT_MAP}": f"map: {name}"}), expect, id, bomb, **{name: content}, **files)


def doubling_tree(levels: int) -> str:
    subs = "".join(f"  L{i}: {{Sequence: {{children: [{{Subtree: {{tree: L{i + 1}}}}}, "
                   f"{{Subtree: {{tree: L{i + 1}}}}}]}}}}\n" for i in range(levels))
    return f"root: {{Subtree: {{tree: L0}}}}\nsubtrees:\n{subs}  L{levels}: Wait\n"


def nested_tree(depth: int) -> str:
    lines = ["root:"]
    for i in range(depth):
        pad = "  " * (2 * i + 1)
        lines += [f"{pad}Sequence:", f"{pad}  children:", f"{pad}  -"]
    lines[-1] += " Wait"
    return "\n".join(lines) + "\n"


PGM_OK = "P2\n4 4\n255\n" + " ".join(["254"] * 16) + "\n"
ROS_MAP = "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.25\n"
LONG_TEXT = "".join(f"root:x:0:0:line {i} of a system file that must not be quoted:/root:/bin/bash\n"
                    for i in range(30))

CASES = [
    # -- missions: sections, values, bounds -------------------------------------------------------------
    Case("viewpoint_typo", {"m.yaml": mission("server: {viewpoint: {standof: 1.2}}\n")}, "server.viewpoint"),
    Case("search_map_typo", {"m.yaml": mission("server: {search_map: {lidarr: {p_detect: 0.9}}}\n")},
         "search_map"),
    Case("search_map_bad_value", {"m.yaml": mission("server: {search_map: {entropy_base: 0.5}}\n")},
         "entropy_base"),
    Case("classifier_typo", {"m.yaml": mission("live: {classifier: {sigmaa: 1}}\n")}, "live.classifier"),
    Case("regions_typo", {"m.yaml": mission("live: {regions: {pool_radiuss: 1}}\n")}, "live.regions"),
    Case("registry_typo", {"m.yaml": mission("server: {regions: {max_regionz: 1}}\n")}, "server.regions"),
    Case("initial_condition_99", {"m.yaml": mission("run: {initial_condition: 99}\n")}, "run.initial_condition"),
    Case("target_set_99", {"m.yaml": mission("run: {targets: 99}\n")}, "run.targets"),
    Case("tick_rate_1e9", {"m.yaml": mission("run: {tick_rate: 1.0e+9}\n")}, "run.tick_rate"),
    Case("tick_rate_zero", {"m.yaml": mission("run: {tick_rate: 0}\n")}, "run.tick_rate"),
    Case("perception_rate_nan", {"m.yaml": mission("run: {perception_rate: .nan}\n")}, "non-finite"),
    Case("time_limit_negative", {"m.yaml": mission("run: {time_limit: -1}\n")}, "run.time_limit"),
    Case("time_limit_inf", {"m.yaml": mission("run: {time_limit: .inf}\n")}, "run.time_limit"),
    Case("time_limit_word", {"m.yaml": mission("run: {time_limit: soon}\n")}, "auto"),
    Case("seed_negative", {"m.yaml": mission("run: {seed: -3}\n")}, "run.seed"),
    Case("grid_resolution_tiny", {"m.yaml": mission("server: {grid_resolution: 0.001}\n")},
         "server.grid_resolution"),
    Case("heartbeat_nan", {"m.yaml": mission("server: {heartbeat_timeout: .nan}\n")}, "heartbeat_timeout"),
    Case("priority_interval_negative", {"m.yaml": mission("live: {min_priority_interval: -1}\n")},
         "min_priority_interval"),
    Case("planner_typo", {"m.yaml": mission("planner: {setting: lidar_cp}\n")}, "lidar_cpp"),
    Case("unknown_section", {"m.yaml": mission("servers: {}\n")}, "servers"),
    Case("wall_clock_sim", {"m.yaml": mission("run: {clock: wall}\n")}, "run.clock"),
    # -- the team: model ranges, plugins -------------------------------------------------------------
    Case("speed_negative", {"m.yaml": mission(team(", max_linear_speed: -0.5"))}, "model.max_linear_speed"),
    Case("footprint_negative", {"m.yaml": mission(team(", footprint_radius: -1"))}, "model.footprint_radius"),
    Case("beams_negative", {"m.yaml": mission(team(", lidar: {beams: -3}"))}, "model.lidar.beams"),
    Case("beams_huge", {"m.yaml": mission(team(", lidar: {beams: 200000000}"))}, "model.lidar.beams", bomb=True),
    Case("fov_nan", {"m.yaml": mission(team(", lidar: {fov: .nan}"))}, "model.lidar.fov"),
    Case("camera_range_huge", {"m.yaml": mission(team(", camera: {max_range: 1.0e+9}"))},
         "model.camera.max_range"),
    Case("plugin_params_unknown", {"m.yaml": mission(team(a1_params="{colour: red}"))}, "colour"),
    Case("plugin_params_nan", {"m.yaml": mission(team(a1_params="{drift: {xy_per_sqrt_m: .nan}}"))},
         "finite"),
    Case("plugin_unknown", {"m.yaml": mission(team(a1_plugin="simm"))}, "Did you mean 'sim'"),
    Case("robot_twice", {"m.yaml": mission("team:\n  - {name: a1}\n  - {name: a1}\n")}, "named twice"),
    Case("team_not_list", {"m.yaml": mission("team: {a1: sim}\n")}, "team"),
    # -- YAML itself ---------------------------------------------------------------------------------
    Case("syntax_error", {"m.yaml": "name: x\nrun: {tick_rate: 10\n"}, "YAML syntax error"),
    Case("duplicate_key", {"m.yaml": mission("run: {seed: 1}\nrun: {seed: 2}\n")}, "duplicate key"),
    Case("python_tag", {"m.yaml": mission("description: !!python/object/apply:os.system [ls]\n")}, "tag"),
    Case("custom_tag", {"m.yaml": mission("description: !secret x\n")}, "tag"),
    Case("merge_key", {"m.yaml": mission("base: &b {seed: 1}\nrun:\n  <<: *b\n")}, "merge keys"),
    Case("alias_bomb", {"m.yaml": "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, "
        f"*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}]\n"
        for i in range(8))}, "aliases expanding"),
    Case("alias_cycle", {"m.yaml": "a: &a [*a]\n"}, "alias"),
    Case("deep_flow", {"m.yaml": "name: x\nrun: " + "[" * 1000 + "]" * 1000 + "\n"}, "nested deeper"),
    Case("deep_block", {"m.yaml": "".join("  " * i + f"k{i}:\n" for i in range(400)) + "  " * 400 + "v\n"},
         "nested deeper"),
    Case("not_utf8", {"m.yaml": b"name: x\ndescription: \xff\xfe\n"}, "not a UTF-8"),
    Case("is_a_list", {"m.yaml": "- a\n- b\n"}, "mapping of sections"),
    Case("scalar_file", {"m.yaml": "just words\n"}, "mapping of sections"),
    Case("too_large", {"m.yaml": "name: x\n" + "# padding padding padding padding padding\n" * 120_000},
         "larger than", bomb=True),
    # -- files a mission names -----------------------------------------------------------------------
    Case("include_missing", {"m.yaml": "include: [nope.yaml]\n"}, "included file not found"),
    Case("include_etc", {"m.yaml": "include: [/etc/hostname]\n"}, "outside the folders"),
    Case("include_dotdot", {"m.yaml": "include: [../../../../../../../etc/os-release]\n"}, "outside the folders"),
    Case("include_cycle", {"m.yaml": "include: [b.yaml]\n", "b.yaml": "include: [m.yaml]\n"}, "include cycle"),
    Case("include_syntax_error", {"m.yaml": f"name: corpus\ninclude: [{LIVE}, b.yaml]\n"
                                            "server: {viewpoint: {standof: 1}}\n",
                                  "b.yaml": "run: {tick_rate: 10\n"}, "'standof' -> 'standoff'"),
    Case("world_etc_passwd", {"m.yaml": mission("world: /etc/passwd\n")}, "outside the folders"),
    Case("world_missing", {"m.yaml": mission("world: nope.yaml\n")}, "world file not found"),
    Case("tree_etc", {"m.yaml": mission("tree: /etc/hostname\n")}, "outside the folders"),
    Case("tree_include_etc", {"m.yaml": mission("tree: t.yaml\n"), "t.yaml": "include: [/etc/hostname]\nroot: Wait\n"},
         "outside the folders"),
    # -- trees ---------------------------------------------------------------------------------------
    Case("unknown_node", {"m.yaml": mission("tree: {root: FollowCoverag}\n")}, "FollowCoverage"),
    Case("undefined_subtree", {"m.yaml": mission("tree: {root: {Subtree: {tree: Nope}}}\n")}, "undefined subtree"),
    Case("subtree_cycle", {"m.yaml": mission("tree: t.yaml\n"),
                           "t.yaml": "root: {Subtree: {tree: A}}\nsubtrees:\n  A: {Subtree: {tree: A}}\n"},
         "includes itself"),
    Case("doubling_40", {"m.yaml": mission("tree: t.yaml\n"), "t.yaml": doubling_tree(40)}, "expands to more than",
         bomb=True),
    Case("doubling_18", {"m.yaml": mission("tree: t.yaml\n"), "t.yaml": doubling_tree(18)}, "expands to more than"),
    Case("deep_tree", {"m.yaml": mission("tree: t.yaml\n"), "t.yaml": nested_tree(200)}, "nested deeper"),
    Case("node_param_type", {"m.yaml": mission("tree: {root: {Wait: {duration: long}}}\n")}, "expected a number"),
    Case("node_two_keys", {"m.yaml": mission("tree: {root: {Wait: {}, Stop: {}}}\n")}, "exactly one key"),
    # -- worlds --------------------------------------------------------------------------------------
    with_world(b"name: w\nmap: \xff\n", "not a UTF-8", "world_not_utf8"),
    with_world(world({"Living Room Rug:  {x: 4.6,": "Living Room Rug:  {x: .nan,"}), "targets.Living Room Rug.x",
               "world_target_nan"),
    with_world(world({"target_size: [0.55, 0.35]": "target_size: [-0.55, 0.35]"}), "target_size",
               "world_target_size_negative"),
    with_world(world({f"map: {APARTMENT_MAP}": "map: nope.vectormap.txt"}), "not found", "world_map_missing"),
    with_world(world({f"map: {APARTMENT_MAP}": "map: m.png.gz"}), "unknown map format", "world_map_format",
               **{"m.png.gz": b"\x1f\x8b"}),
    with_world(world(append="colour: red\n"), "unknown key", "world_unknown_key"),
    with_world(world({"Living Room Rug:  {x: 4.6,": "Living Room Rug:  {x: .nan,",
                      "Hall Open Floor:  {x: 26.5, y: 9.5,": "Hall Open Floor:  {x: 26.5, y: high,"}),
               "targets.Hall Open Floor.y", "world_second_bad_target"),
    with_world(world({"Living Room Rug:  {x: 4.6,": "Living Room Rug:  {x: .nan,",
                      "a1:  {x: 5.0, y: 11.0, yaw_deg: 0}": "a1:  {x: 5.0, yaw_deg: 0}"}),
               "initial_conditions[1].a1", "world_bad_target_and_start"),
    with_world(world({"{name: moved chair, box: {x: 7.8, y: 2.2, yaw_deg: 25, length: 0.5, width: 0.5}}":
                      "{name: flat, polygon: [[0, 0], [1, 1], [2, 2]]}"}), "no area", "world_flat_polygon"),
    with_world(world(append="map_crop: {x: [5, 1], y: [0, 9]}\n"), "map_crop.x", "world_crop_inverted"),
    with_world("name: w\n" + "a:\n" + "".join("  " * i + f"k{i}:\n" for i in range(1, 300)) + "  " * 300 + "v\n",
               "nested deeper", "world_deep"),
    with_world(LONG_TEXT, "expected a mapping", "world_long_text"),
    with_world("- one\n- two\n", "expected a mapping", "world_list"),
    # -- maps ----------------------------------------------------------------------------------------
    with_map("m.vectormap.txt", "0, 0, 1, 0\n0, 0, 1.0e9, 0\n", "beyond", "map_coordinate_1e9"),
    with_map("m.vectormap.txt", "0, 0, 1, 0\n9000, 0, 9001, 0\n", "spans", "map_extent"),
    with_map("m.vectormap.txt", "0, 0, 1, zero\n", "non-numeric", "map_non_numeric"),
    with_map("m.vectormap.txt", "0, 0, 1, nan\n", "non-finite", "map_nan"),
    with_map("m.vectormap.txt", "0, 0, 1\n", "4 columns", "map_three_columns"),
    with_map("m.vectormap.txt", "# nothing\n", "no segments", "map_empty"),
    with_map("m.vectormap.txt", b"0, 0, 1, 0\n\xff\n", "not a UTF-8", "map_not_utf8"),
    with_map("m.vectormap.json", "[" * 100_000 + "]" * 100_000, "nested too deeply", "map_json_deep"),
    with_map("m.vectormap.json", '{"p0": 1}', "expected a JSON list", "map_json_not_list"),
    with_map("rosmap.yaml", ROS_MAP.replace("0.05", "100000"), "resolution", "ros_resolution_huge", True,
             **{"m.pgm": PGM_OK}),
    with_map("rosmap.yaml", ROS_MAP.replace("0.05", "-1"), "resolution", "ros_resolution_negative",
             **{"m.pgm": PGM_OK}),
    with_map("rosmap.yaml", ROS_MAP, "truncated", "ros_pgm_truncated", **{"m.pgm": "P5\n4 4\n255\n\x00\x00"}),
    with_map("rosmap.yaml", ROS_MAP, "pixels", "ros_pgm_huge_header", **{"m.pgm": "P5\n100000 100000\n255\n\x00"}),
    with_map("rosmap.yaml", ROS_MAP, "image file", "ros_image_missing"),
    with_map("rosmap.yaml", "image: m.pgm\nresolution: [0.05\n", "invalid YAML", "ros_yaml_syntax",
             **{"m.pgm": PGM_OK}),
    with_map("rosmap.yaml", ROS_MAP.replace("origin: [0, 0, 0]", "origin: [0, 0]"), "origin", "ros_origin",
             **{"m.pgm": PGM_OK}),
]


def _write(folder: Path, case: Case) -> Path:
    for name, content in case.files.items():
        path = folder / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
    return folder / "m.yaml"


def _timeout(signum, frame):
    raise TimeoutError(f"validation took more than {SECONDS} s")


def _check_message(err: str, case: Case) -> None:
    assert "Traceback" not in err, err
    assert case.expect in err, err
    assert LOCATED.search(err), f"no file:line in: {err}"
    assert "line 5 of a system file" not in err and len(err) < 4000, "quotes more than the offending line"


def test_the_corpus_is_large_and_its_ids_unique():
    assert len(CASES) >= 60 and len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_malformed_input_is_exit_2_with_file_line(case, tmp_path, capsys):
    path = _write(tmp_path, case)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    previous = signal.signal(signal.SIGALRM, _timeout)
    signal.alarm(SECONDS)
    try:
        status = cli_main(["validate", str(path)])
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    captured = capsys.readouterr()
    assert status == 2, captured.out + captured.err
    _check_message(captured.err, case)
    assert grown_mb < MAX_RSS_GROWTH_MB, f"peak memory grew {grown_mb:.0f} MB"


ADDRESS_SPACE = 1_500_000_000      # bytes: the interpreter with numpy and numba needs ~0.6 GB


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


@pytest.mark.parametrize("case", [c for c in CASES if c.bomb], ids=[c.id for c in CASES if c.bomb])
def test_memory_bombs_are_refused_under_an_address_space_limit(case, tmp_path):
    path = _write(tmp_path, case)
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "live_bt.cli", "validate", str(path)], capture_output=True,
                          text=True, timeout=SECONDS * 2, preexec_fn=_limit)
    assert proc.returncode == 2, proc.stderr[-2000:]
    _check_message(proc.stderr, case)
    assert time.monotonic() - t0 < SECONDS


def test_cli_flags_are_checked_like_file_values(capsys):
    for argv in (["run", "live", "--time-limit", "nan"], ["run", "live", "--time-limit", "-1"],
                 ["run", "live", "--time-limit", "inf"], ["run", "live", "--seed", "-1"],
                 ["run", "live", "--initial-condition", "x"]):
        with pytest.raises(SystemExit) as e:
            cli_main(argv)
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert "argument" in err and "Traceback" not in err, err
