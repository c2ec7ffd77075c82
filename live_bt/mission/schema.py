"""The mission file format: every section's keys with types, defaults and docs (one source of truth).

The loader validates against these specs; ``mission_json_schema`` turns them, with the node
registry, into the JSON Schema that ``live-bt schema`` writes for yaml-language-server.

A robot's ``plugin`` names no plugin here: its help lists the installed entry points, and its default is
the plugin the registry declares (``live_bt.plugins.default_plugin``, the simulator as shipped). A default
keeps short missions and test fixtures short; taking it from the registry keeps live_bt free of robot
names, and where no plugin declares itself the default the key is required.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from typing import Any

from ..bt.registry import node_types
from ..coverage.settings import SETTINGS
from ..fields import MAX_RATE, MAX_TIME_LIMIT, REQUIRED, Param, dataclass_params
from ..perception.feature_classifier import ClassifierParams
from ..perception.region_tracker import RegionParams
from ..plugins import GROUP, default_plugin, installed_plugins, load_plugin
from ..robot import CameraModel, LidarModel, RobotModel
from ..team.object_tracks import TrackParams
from ..team.region_registry import RegistryParams
from ..team.search_map import SearchMapParams
from ..team.viewpoints import ViewpointParams
from ..world import schema as world_keys

TOP: dict[str, Param] = {
    "name": Param("str", None, "mission name (defaults to the file name; not inherited through include)"),
    "description": Param("str", "", "one line shown by `live-bt run` (not inherited through include)"),
    "include": Param("str_list", [], "mission fragments merged under this file (paths relative to it, or "
                                     "pkg:PACKAGE/path in an installed package); keys written in this file take "
                                     "precedence, mapping by mapping, team entries robot by robot (by name)"),
    "world": Param("str", doc="world file (map, targets, clutter, people, initial conditions), relative to the file"),
    "team": Param("any", doc="the robots: a list of {name, plugin, model, params}"),
    "planner": Param("mapping", doc="global coverage planner settings"),
    "live": Param("mapping", {}, "LIVE perception and priority waypoints"),
    "server": Param("mapping", {}, "central search server"),
    "run": Param("mapping", {}, "how the mission is run"),
    "objects": Param("mapping", {}, "what the team looks for; the mission ends when that many confirmed object "
                                    "tracks of the class exist"),
    "tree": Param("any", doc="the behavior tree: a tree file path, or a mapping with root / subtrees / include"),
}

PLANNER: dict[str, Param] = {
    "setting": Param("choice", doc="lidar_cpp: coverage for the lidar footprint; visual_cpp: heuristic coverage "
                                   "for the camera footprint", choices=SETTINGS),
}

# keys ClassifierParams.from_dict takes in place of a field
CLASSIFIER_ALIASES: dict[str, Param] = {
    "ltf_max_distance": Param("float", None, "m: instead of ltf_threshold, the distance it stands for "
                                             "(threshold = exp(-d^2 / sigma_s))", minimum=0.0, positive=True),
    "stf_max_distance": Param("float", None, "m: instead of stf_threshold, the distance it stands for",
                              minimum=0.0, positive=True),
}

LIVE: dict[str, Param] = {
    "enabled": Param("bool", False, "classify lidar points (LTF/STF/DF), track inspection regions, insert "
                                    "priority waypoints"),
    "min_priority_interval": Param("float", 30.0, "seconds between two priority waypoints of one robot (the "
                                                  "paper's maximum rate)", minimum=0.0, maximum=MAX_TIME_LIMIT),
    "skip_observed": Param("bool", False, "skip global waypoints whose area is already observed"),
    "observed_fraction": Param("float", 0.95, "with skip_observed: a waypoint is observed when this fraction of "
                                              "the cells around it is lidar-seen", minimum=0.0, maximum=1.0),
    "classifier": Param("mapping", {}, "FeatureClassifier parameters (EnML-like: sigma, thresholds, history)",
                        keys={**dataclass_params(ClassifierParams), **CLASSIFIER_ALIASES}),
    "regions": Param("mapping", {}, "RegionTracker parameters (pooling radius, LTF distance, expiry)",
                     keys=dataclass_params(RegionParams)),
}

SERVER: dict[str, Param] = {
    "reallocate_on_failure": Param("bool", False, "replan the survivors over a failed robot's unfinished work "
                                                  "(beyond the paper; the live_realloc setting)"),
    "heartbeat_timeout": Param("float", 5.0, "seconds without an observation before a robot counts as lost",
                               minimum=0.0, maximum=3600.0, positive=True),
    "grid_resolution": Param("float", 0.1, "search map / planning grid cell size (m)", minimum=0.01, maximum=5.0),
    "search_map": Param("mapping", {}, "SearchMap parameters (sensor model)", keys=dataclass_params(SearchMapParams)),
    "regions": Param("mapping", {}, "team region registry parameters", keys=dataclass_params(RegistryParams)),
    "viewpoint": Param("mapping", {}, "priority-waypoint viewpoint search (standoff etc.)",
                       keys=dataclass_params(ViewpointParams)),
    "tracks": Param("mapping", {}, "object tracks: association gate, confirmation evidence",
                     keys=dataclass_params(TrackParams)),
    "verify_after": Param("float", 5.0, "seconds an unconfirmed track goes unseen before it is offered for a "
                                        "second look (VerifyTrack)", minimum=0.0, maximum=MAX_TIME_LIMIT),
    "verify_claims": Param("int", 3, "claims of an unconfirmed track that end with it undecided (not reached, "
                                     "halted, or looked at without the test deciding) before it is no longer "
                                     "offered", minimum=1, maximum=100),
}

OBJECTS: dict[str, Param] = {
    "class": Param("str", "suitcase", "the detector class of the objects looked for"),
    "count": Param("int", 0, "how many objects to confirm (0: as many as the trial places; the bench's trials "
                             "give their number of targets)", minimum=0, maximum=1000),
}

RUN: dict[str, Param] = {
    "time_limit": Param("float", 900.0, "seconds of mission time before the run stops, or `auto`: "
                                        "max(900, 1.5 x the team plan's makespan + 60)", minimum=0.0,
                        maximum=MAX_TIME_LIMIT, positive=True, choices=("auto",)),
    "tick_rate": Param("float", 10.0, "behavior-tree ticks per second of mission time", minimum=0.1,
                       maximum=MAX_RATE),
    "perception_rate": Param("float", 5.0, "localization steps per second (perception, server, priority offers)",
                             minimum=0.1, maximum=MAX_RATE),
    "seed": Param("int", 0, "default seed of the run", minimum=0),
    "initial_condition": Param("int", 1, "default initial condition, numbered from 1 as in the paper (1 = IC1, "
                                         "the world's first)", minimum=1),
    "targets": Param("int", 1, "default target set, numbered from 1 as in the paper (1 = the world's first)",
                     minimum=1),
    "clock": Param("choice", "sim", "sim: simulated time as fast as possible; wall: real time (hardware)",
                   choices=("sim", "wall")),
}

_INSTALLED = ", ".join(sorted(installed_plugins())) or "none"

ROBOT: dict[str, Param] = {
    "name": Param("str", doc="robot name; also its role in the world's initial conditions"),
    "plugin": Param("str", default_plugin() or REQUIRED,
                    f"robot plugin: an entry point of group {GROUP} (installed: {_INSTALLED})"),
    "model": Param("mapping", {}, "RobotModel: footprint, speeds, lidar and camera"),
    "params": Param("mapping", {}, "the plugin's own parameters (checked by the plugin when it is created); "
                                   "through include they merge while the plugin stays, else they start afresh"),
    "remove": Param("bool", False, "true: take the robot of this name out of the included team"),
}


# (minimum, maximum, minimum excluded) of the robot model's numbers: physical ranges, so a model can neither
# be refused by a plugin at 'params' nor ask for unbounded work (beams, rates)
MODEL_RANGES: dict[str, tuple[float, float, bool]] = {
    "footprint_radius": (0.0, 5.0, True), "max_linear_speed": (0.0, 10.0, True),
    "max_angular_speed": (0.0, 20.0, True)}
LIDAR_RANGES: dict[str, tuple[float, float, bool]] = {
    "fov": (0.0, 360.0, True), "beams": (1, 100_000, False), "range_min": (0.0, 100.0, False),
    "range_max": (0.0, 1000.0, True), "noise_std": (0.0, 10.0, False), "dropout": (0.0, 1.0, False),
    "rate": (0.0, MAX_RATE, True), "costmap_half_width": (0.0, 100.0, True), "costmap_forward": (0.0, 100.0, True)}
CAMERA_RANGES: dict[str, tuple[float, float, bool]] = {
    "hfov": (0.0, 360.0, True), "max_range": (0.0, 1000.0, True), "rate": (0.0, MAX_RATE, True)}


# the robot kinds live_bt and its plugins know (default models, body dynamics)
KINDS = ("a1", "hsr")

MODEL_DOCS = {
    "kind": "hsr: omnidirectional base (Toyota HSR); a1: legged (Unitree A1)",
    "footprint_radius": "m: radius of the circle the robot's body fits in (planning inflation, collisions)",
    "max_linear_speed": "m/s: top speed the planners and the makespan estimate assume",
    "max_angular_speed": "rad/s: top turning rate",
    "fov": "field of view; values > 2*pi are degrees",
    "beams": "rays per scan across the field of view",
    "range_min": "m: returns closer than this are dropped",
    "range_max": "m: the lidar's reach (the coverage planner's footprint)",
    "noise_std": "m: standard deviation of the range noise",
    "dropout": "probability that a beam returns nothing",
    "rate": "Hz: frames (scans, images) per second",
    "costmap_half_width": "m: half-width of the lidar local costmap rectangle the search map marks as observed",
    "costmap_forward": "m: reach ahead of the robot of that rectangle",
    "hfov": "horizontal field of view; values > 2*pi are degrees",
    "max_range": "m: farthest distance at which the detector finds a target",
}


def _model_params(cls: type, ranges: dict[str, tuple[float, float, bool]]) -> dict[str, Param]:
    """The scalar fields of a robot model dataclass (nested sensors are their own sections); angles in degrees."""
    out = {}
    for name, p in dataclass_params(cls, MODEL_DOCS, ranges).items():
        if p.keys is not None:
            continue
        if name in ("fov", "hfov"):
            p = replace(p, default=round(math.degrees(p.default), 6))
        if name == "kind":
            p = replace(p, type="choice", choices=KINDS)
        out[name] = p
    return out


MODEL: dict[str, Param] = _model_params(RobotModel, MODEL_RANGES)
LIDAR: dict[str, Param] = _model_params(LidarModel, LIDAR_RANGES)
CAMERA: dict[str, Param] = _model_params(CameraModel, CAMERA_RANGES)


def plugin_params(plugin: str) -> dict[str, Param] | None:
    """The keys of ``params`` of a robot on ``plugin``, from the dataclasses it declares (``params_types``);
    None when it declares none (its params stay an open mapping)."""
    types = load_plugin(plugin).params_types
    if not types:
        return None
    out: dict[str, Param] = {}
    for dc in types:
        out.update(dataclass_params(dc))
    return out


def param_schema(param: Param) -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of one parameter."""
    t = param.type
    if t == "float":
        s: dict[str, Any] = {"type": "number"}
    elif t == "int":
        s = {"type": "integer"}
    elif t == "bool":
        s = {"type": "boolean"}
    elif t == "str":
        s = {"type": "string"}
    elif t == "choice":
        s = {"type": "string", "enum": list(param.choices)}
    elif t == "pose":
        s = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 3}
    elif t == "str_list":
        s = {"type": "array", "items": {"type": "string"}}
    elif t == "mapping" and param.keys is not None:
        s = mapping_schema(dict(param.keys))
    elif t == "mapping":
        s = {"type": "object"}
    else:
        s = {}
    if param.minimum is not None:
        s["exclusiveMinimum" if param.positive else "minimum"] = param.minimum
    if param.maximum is not None:
        s["maximum"] = param.maximum
    if t in ("float", "int") and param.choices:   # a number, or one of these words
        s = {"anyOf": [s, {"type": "string", "enum": list(param.choices)}]}
    if param.nullable and s:
        s = {"anyOf": [s, {"type": "null"}]}
    if param.doc:
        s["description"] = param.doc
    default = list(param.default) if isinstance(param.default, tuple) else param.default
    if not param.required and default is not None and not isinstance(default, dict | list) and (
            not isinstance(default, float) or math.isfinite(default)):
        s["default"] = default
    return s


def mapping_schema(spec: dict[str, Param], doc: str = "") -> dict[str, Any]:
    """JSON Schema of a mapping holding ``spec``'s keys and no others."""
    s: dict[str, Any] = {"type": "object", "additionalProperties": False,
                         "properties": {k: param_schema(p) for k, p in spec.items()}}
    req = [k for k, p in spec.items() if p.required]
    if req:
        s["required"] = req
    if doc:
        s["description"] = doc
    return s


def node_schema() -> dict[str, Any]:
    """JSON Schema definitions of a tree node, one alternative per registered node type."""
    alternatives: list[dict[str, Any]] = []
    leaf_names = []
    for spec in sorted(node_types().values(), key=lambda s: s.type):    # by name: independent of import order
        props = {k: param_schema(p) for k, p in spec.params.items()}
        props["name"] = {"type": "string", "description": "display name of this node"}
        required = [k for k, p in spec.params.items() if p.required]
        if spec.child_key == "child":
            props["child"] = {"$ref": "#/$defs/node"}
            required.append("child")
        elif spec.child_key == "children":
            arr: dict[str, Any] = {"type": "array", "items": {"$ref": "#/$defs/node"}, "minItems": 1}
            if isinstance(spec.children, int):
                arr["minItems"] = arr["maxItems"] = spec.children
            props["children"] = arr
            required.append("children")
        body: dict[str, Any] = {"type": "object", "additionalProperties": False, "properties": props}
        if required:
            body["required"] = required
        else:
            body = {"anyOf": [body, {"type": "null"}]}
            leaf_names.append(spec.type)
        alternatives.append({"type": "object", "additionalProperties": False, "required": [spec.type],
                             "properties": {spec.type: body}, "description": spec.doc})
    alternatives.insert(0, {"type": "string", "enum": leaf_names, "description": "a node without parameters"})
    return {"oneOf": alternatives}


def mission_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a mission file (and of fragments it includes)."""
    model = mapping_schema(MODEL, "RobotModel")
    model["properties"]["lidar"] = mapping_schema(LIDAR, "LidarModel")
    model["properties"]["camera"] = mapping_schema(CAMERA, "CameraModel")
    robot = mapping_schema(ROBOT, "one robot of the team")
    robot["properties"]["model"] = model
    robot["properties"]["plugin"] = {**param_schema(ROBOT["plugin"]), "enum": sorted(installed_plugins())}
    by_plugin = []
    for plugin in sorted(installed_plugins()):
        keys = plugin_params(plugin)
        if keys is None:
            continue
        params = mapping_schema(keys, f"parameters of plugin {plugin}")
        named = {"properties": {"plugin": {"const": plugin}}, "required": ["plugin"]}
        # a robot naming no plugin gets the default one
        when = {"anyOf": [named, {"not": {"required": ["plugin"]}}]} if plugin == default_plugin() else named
        by_plugin.append({"if": when, "then": {"properties": {"params": params}}})
    if by_plugin:
        robot["allOf"] = by_plugin
    tree_map = {"type": "object", "additionalProperties": False,
                "properties": {"root": {"$ref": "#/$defs/node"},
                               "subtrees": {"type": "object", "additionalProperties": {"$ref": "#/$defs/node"}},
                               "include": {"type": "array", "items": {"type": "string"}}}}
    top = mapping_schema(TOP, "A live_bt mission: world, team, planner, LIVE and the behavior tree.")
    top.pop("required", None)   # a fragment may leave out anything; the loader checks the merged mission
    props = top["properties"]
    props["team"] = {"type": "array", "items": robot, "description": TOP["team"].doc}
    props["planner"] = mapping_schema(PLANNER, TOP["planner"].doc)
    props["live"] = mapping_schema(LIVE, TOP["live"].doc)
    props["server"] = mapping_schema(SERVER, TOP["server"].doc)
    props["run"] = mapping_schema(RUN, TOP["run"].doc)
    props["objects"] = mapping_schema(OBJECTS, TOP["objects"].doc)
    props["tree"] = {"oneOf": [{"type": "string"}, tree_map], "description": TOP["tree"].doc}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://live-bt.invalid/schema/mission.json", "title": "live_bt mission", **top,
            "$defs": {"node": node_schema(), "tree_file": tree_map}}


def tree_file_json_schema() -> dict[str, Any]:
    """The JSON Schema of a tree file (``root``, ``subtrees``, ``include``)."""
    schema = mission_json_schema()
    return {"$schema": schema["$schema"], "$id": "https://live-bt.invalid/schema/tree.json",
            "title": "live_bt tree file", **schema["$defs"]["tree_file"], "$defs": {"node": schema["$defs"]["node"]}}


def schema_text(tree_file: bool = False) -> str:
    """The schema as written by ``live-bt schema`` (and committed as missions/*.schema.json)."""
    return json.dumps(tree_file_json_schema() if tree_file else mission_json_schema(), indent=2) + "\n"


def world_json_schema() -> dict[str, Any]:
    """The JSON Schema of a world file (live_bt.world.schema's keys, through the mission's generator)."""
    point = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2, "description": "[x, y] (m)"}
    pose = mapping_schema(world_keys.POSE, "a start pose")
    target = mapping_schema({k: p for k, p in world_keys.TARGET.items() if k != "name"}, "a candidate target location")
    named_target = mapping_schema(world_keys.TARGET, "a candidate target location with its name")
    named_target["required"] = ["name", *named_target["required"]]
    clutter = mapping_schema(world_keys.CLUTTER, "an unmapped object")
    clutter["properties"]["box"] = mapping_schema(world_keys.BOX, world_keys.CLUTTER["box"].doc)
    clutter["properties"]["polygon"] = {"type": "array", "items": point, "minItems": 3,
                                        "description": world_keys.CLUTTER["polygon"].doc}
    clutter["oneOf"] = [{"required": ["box"]}, {"required": ["polygon"]}]
    person = mapping_schema(world_keys.PERSON, "a person")
    person["properties"]["route"] = {"type": "array", "items": point, "minItems": 2,
                                     "description": world_keys.PERSON["route"].doc}
    ic = {"type": "object", "properties": {"name": {"type": "string", "description": "e.g. IC1"}},
          "additionalProperties": pose, "description": "one start pose per robot role"}
    number_pair = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
    top = mapping_schema(world_keys.TOP, "A live_bt world: map, candidate target locations, clutter, people, "
                                         "initial conditions and target sets.")
    props = top["properties"]
    props["map_crop"] = {"type": "object", "additionalProperties": False, "required": ["x", "y"],
                         "properties": {"x": number_pair, "y": number_pair},
                         "description": world_keys.TOP["map_crop"].doc}
    size = {"type": "number", "exclusiveMinimum": 0}
    props["target_size"] = {"oneOf": [{**number_pair, "items": size},
                                      {"type": "object", "additionalProperties": False,
                                       "required": ["length", "width"],
                                       "properties": {"length": size, "width": size}}],
                            "description": world_keys.TOP["target_size"].doc}
    props["targets"] = {"oneOf": [{"type": "object", "additionalProperties": target, "minProperties": 1},
                                  {"type": "array", "items": named_target, "minItems": 1}],
                        "description": world_keys.TOP["targets"].doc}
    props["clutter"] = {"type": ["array", "null"], "items": clutter, "description": world_keys.TOP["clutter"].doc}
    props["people"] = {"type": ["array", "null"], "items": person, "description": world_keys.TOP["people"].doc}
    props["roles"]["minItems"] = 1
    props["initial_conditions"] = {"type": "array", "items": ic, "minItems": 1,
                                   "description": world_keys.TOP["initial_conditions"].doc}
    props["target_sets"] = {"type": "array", "items": {"type": "array", "items": {"type": "string"}, "minItems": 1},
                            "description": world_keys.TOP["target_sets"].doc}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://live-bt.invalid/schema/world.json", "title": "live_bt world", **top}


def world_schema_text() -> str:
    """The world schema as written by ``live-bt schema --world`` (and committed as missions/world.schema.json)."""
    return json.dumps(world_json_schema(), indent=2) + "\n"
