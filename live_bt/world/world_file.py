"""World files: a map plus candidate target locations, clutter, people, initial conditions and target sets.

A world file is YAML naming its map relative to itself (an AMRL ``.vectormap.txt``/``.json``, or a ROS
map_server ``.yaml`` whose walls are extracted into segments). Every problem is reported as an
InputError naming ``file:line`` and the key, taken from the YAML node marks.

Keys: ``name``; ``map``; ``target_size: [length, width]``; ``targets: {NAME: {x, y, yaw|yaw_deg, difficulty}}``
(or a list with ``name``); ``clutter: [{name, box: {x, y, yaw|yaw_deg, length, width}} | {name, polygon}]``;
``people: [{name, route: [[x, y], ...], speed, radius}]``; ``roles`` (optional);
``initial_conditions: [{name, ROLE: {x, y, yaw|yaw_deg}, ...}]``; ``target_sets: [[NAME, ...], ...]``.
Angles: ``yaw`` in radians or ``yaw_deg`` in degrees. See missions/apartment/world.yaml.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import ndimage

from ..errors import InputError, SourceLocation
from ..geometry import Pose2D
from ..geometry import densify as _densify
from ..maps.convert import rasterize
from ..maps.occupancy import OccupancyGrid
from ..maps.vectormap import VectorMap, load_vectormap

DIFFICULTIES = ("easy", "medium", "hard")
# a start pose or a person's route closer than this to a map segment is "inside a wall"
MIN_POSE_CLEARANCE = 0.15
# resolution of the grid used to find poses enclosed by furniture (not connected to the open floor)
_CHECK_RESOLUTION = 0.1


@dataclass(frozen=True)
class TargetLocation:
    """A candidate place for a target object: centre (m), heading of its long side (rad), difficulty."""

    name: str
    x: float
    y: float
    yaw: float
    difficulty: str


@dataclass(frozen=True)
class Obstacle:
    """Unmapped clutter: a named polygon (K, 2) in the map frame that the vector map does not contain."""

    name: str
    polygon: np.ndarray


@dataclass(frozen=True)
class Person:
    """A person walking back and forth along ``route`` [(x, y), ...] at ``speed`` m/s, as a disc of ``radius``."""

    name: str
    route: list[tuple[float, float]]
    speed: float
    radius: float


@dataclass
class World:
    """Everything the simulator, planners and experiments need to know about one search environment."""

    name: str
    map: VectorMap
    map_path: Path
    target_size: tuple[float, float]
    targets: dict[str, TargetLocation]
    clutter: list[Obstacle] = field(default_factory=list)
    people: list[Person] = field(default_factory=list)
    initial_conditions: list[dict[str, Pose2D]] = field(default_factory=list)
    target_sets: list[list[str]] = field(default_factory=list)
    path: Path | None = None
    initial_condition_names: list[str] = field(default_factory=list)

    @property
    def roles(self) -> list[str]:
        """Robot roles every initial condition gives a start pose for (e.g. ``a1``, ``hsr``)."""
        return list(self.initial_conditions[0]) if self.initial_conditions else []

    def target_polygon(self, name: str) -> np.ndarray:
        """(4, 2) corners (counter-clockwise) of the target placed at location ``name``."""
        if name not in self.targets:
            raise KeyError(f"unknown target location {name!r}; known: {', '.join(self.targets)}")
        t = self.targets[name]
        return box_polygon(t.x, t.y, t.yaw, *self.target_size)

    def obstacle_segments(self, target_names=()) -> np.ndarray:
        """(M, 4) edges of all clutter plus the targets placed at ``target_names`` (not in the static map)."""
        polys = [o.polygon for o in self.clutter] + [self.target_polygon(n) for n in target_names]
        return polygons_to_segments(polys)

    def all_segments(self, target_names=()) -> np.ndarray:
        """(N + M, 4) static map segments followed by clutter and target edges: what a sensor sees."""
        return np.vstack([self.map.segments, self.obstacle_segments(target_names)])

    def static_grid(self, resolution: float, padding: float = 0.5) -> OccupancyGrid:
        """Occupancy grid of the static map only (walls 100, the rest 0), as planners and the search map use."""
        return rasterize(self.map, resolution, padding)


def box_polygon(x: float, y: float, yaw: float, length: float, width: float) -> np.ndarray:
    """(4, 2) counter-clockwise corners of a length x width rectangle centred at (x, y), long side along yaw."""
    hl, hw = length / 2.0, width / 2.0
    local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
    return Pose2D(x, y, yaw).transform_points(local)


def polygons_to_segments(polys) -> np.ndarray:
    """(M, 4) closed-polygon edges x1, y1, x2, y2 of a list of (K, 2) polygons."""
    rows = [np.hstack([p, np.roll(p, -1, axis=0)]) for p in polys if len(p)]
    return np.vstack(rows) if rows else np.zeros((0, 4))


def shipped_world(name: str = "apartment") -> Path:
    """Path of a world shipped in ``missions/NAME/world.yaml`` (found through the installed package)."""
    path = Path(str(resources.files("live_bt.missions"))) / name / "world.yaml"
    if not path.is_file():
        raise InputError(f"no shipped world named {name!r} (looked for {path})")
    return path


# ---------------------------------------------------------------- YAML with line numbers


class _Map(dict):
    """A YAML mapping remembering the line of the mapping and of each key's value."""

    line: int = 0
    lines: dict


class _Seq(list):
    """A YAML sequence remembering its line and each item's line."""

    line: int = 0
    lines: list


class _MarkedLoader(yaml.SafeLoader):
    pass


def _construct_map(loader: yaml.SafeLoader, node: yaml.MappingNode) -> _Map:
    loader.flatten_mapping(node)
    out = _Map()
    out.line, out.lines = node.start_mark.line + 1, {}
    for knode, vnode in node.value:
        key = loader.construct_object(knode, deep=True)
        if key in out:
            raise InputError("duplicate key", SourceLocation(loader.name, knode.start_mark.line + 1), str(key))
        out[key] = loader.construct_object(vnode, deep=True)
        out.lines[key] = vnode.start_mark.line + 1
    return out


def _construct_seq(loader: yaml.SafeLoader, node: yaml.SequenceNode) -> _Seq:
    out = _Seq(loader.construct_object(v, deep=True) for v in node.value)
    out.line, out.lines = node.start_mark.line + 1, [v.start_mark.line + 1 for v in node.value]
    return out


_MarkedLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_map)
_MarkedLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_seq)


class _Reader:
    """Typed access to the YAML tree that raises InputError with file:line and a dotted key."""

    def __init__(self, path: Path):
        self.path = path

    def err(self, message: str, line: int, key: str | None) -> InputError:
        return InputError(message, SourceLocation(str(self.path), line), key)

    def mapping(self, value: Any, line: int, key: str, allowed: tuple[str, ...] | None = None,
                required: tuple[str, ...] = ()) -> _Map:
        if not isinstance(value, dict):
            raise self.err(f"expected a mapping, got {_kind(value)}", line, key)
        for k in value:
            if allowed is not None and k not in allowed:
                raise self.err(f"unknown key (allowed: {', '.join(allowed)})", value.lines[k], f"{key}.{k}")
        for k in required:
            if k not in value:
                raise self.err(f"missing required key '{k}'", value.line, key)
        return value

    def seq(self, value: Any, line: int, key: str, min_len: int = 0) -> _Seq:
        if not isinstance(value, list):
            raise self.err(f"expected a list, got {_kind(value)}", line, key)
        if len(value) < min_len:
            raise self.err(f"expected at least {min_len} item(s), got {len(value)}", line, key)
        return value

    def number(self, value: Any, line: int, key: str, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise self.err(f"expected a number, got {value!r}", line, key)
        if positive and value <= 0:
            raise self.err(f"must be positive, got {value!r}", line, key)
        return float(value)

    def text(self, value: Any, line: int, key: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.err(f"expected a non-empty string, got {value!r}", line, key)
        return value

    def field(self, m: _Map, k: str, key: str, kind: str, default: Any = ..., **kw) -> Any:
        """m[k] converted by ``kind`` ('number' | 'text'), or ``default`` when absent."""
        if k not in m:
            if default is ...:
                raise self.err(f"missing required key '{k}'", m.line, key)
            return default
        return getattr(self, kind)(m[k], m.lines[k], f"{key}.{k}", **kw)

    def yaw(self, m: _Map, key: str) -> float:
        """Heading from ``yaw`` (radians) or ``yaw_deg`` (degrees); 0 when neither is given."""
        if "yaw" in m and "yaw_deg" in m:
            raise self.err("give either 'yaw' (radians) or 'yaw_deg' (degrees), not both", m.lines["yaw"], key)
        if "yaw_deg" in m:
            return math.radians(self.field(m, "yaw_deg", key, "number"))
        return self.field(m, "yaw", key, "number", 0.0)

    def pose(self, value: Any, line: int, key: str) -> Pose2D:
        m = self.mapping(value, line, key, allowed=("x", "y", "yaw", "yaw_deg"), required=("x", "y"))
        return Pose2D(self.field(m, "x", key, "number"), self.field(m, "y", key, "number"), self.yaw(m, key))

    def point(self, value: Any, line: int, key: str) -> tuple[float, float]:
        s = self.seq(value, line, key)
        if len(s) != 2:
            raise self.err(f"expected a point [x, y], got {len(s)} value(s)", line, key)
        return (self.number(s[0], s.lines[0], key), self.number(s[1], s.lines[1], key))


def _kind(value: Any) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return f"{type(value).__name__} {value!r}"


# ---------------------------------------------------------------- loading

_TOP_KEYS = ("name", "description", "map", "target_size", "targets", "clutter", "people", "roles",
             "initial_conditions", "target_sets")


def load_world(path: str | Path) -> World:
    """Read and check a world file; the map path inside it is relative to the world file's folder."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise InputError(f"cannot read world file: {e.strerror}", str(path)) from None
    try:
        root = yaml.load(text, Loader=_make_loader(path))
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line = mark.line + 1 if mark else 0
        raise InputError(f"invalid YAML: {e.problem or e}", SourceLocation(str(path), line)) from None
    r = _Reader(path)
    if root is None:
        raise r.err("empty world file", 1, None)
    root = r.mapping(root, 1, "world", allowed=_TOP_KEYS, required=("map", "target_size", "targets"))

    map_path, vmap = _read_map(r, root, path)
    world = World(name=r.field(root, "name", "name", "text", path.parent.name or path.stem),
                  map=vmap, map_path=map_path, target_size=_read_size(r, root), targets=_read_targets(r, root),
                  path=path)
    world.clutter = _read_clutter(r, root)
    world.people = _read_people(r, root)
    world.initial_conditions, world.initial_condition_names = _read_initial_conditions(r, root)
    world.target_sets = _read_target_sets(r, root, world.targets)
    _check_geometry(r, root, world)
    return world


def _make_loader(path: Path):
    def make(stream):
        loader = _MarkedLoader(stream)
        loader.name = str(path)
        return loader
    return make


def _read_map(r: _Reader, root: _Map, path: Path) -> tuple[Path, VectorMap]:
    rel = r.field(root, "map", "map", "text")
    map_path = (path.parent / rel).resolve()
    if not map_path.is_file():
        raise r.err(f"map file {map_path} not found (paths are relative to the world file)", root.lines["map"], "map")
    if map_path.suffix in (".yaml", ".yml"):
        from ..maps.convert import extract_segments  # ROS map_server map: walls become segments
        from ..maps.occupancy import load_ros_map
        vmap = extract_segments(load_ros_map(map_path))
    elif map_path.suffix in (".txt", ".json"):
        vmap = load_vectormap(map_path)
    else:
        raise r.err(f"unknown map format {map_path.suffix!r} (use .vectormap.txt, .vectormap.json or a ROS .yaml)",
                    root.lines["map"], "map")
    if len(vmap.segments) == 0:
        raise r.err(f"map {map_path.name} has no segments", root.lines["map"], "map")
    return map_path, vmap


def _read_size(r: _Reader, root: _Map) -> tuple[float, float]:
    line = root.lines["target_size"]
    value = root["target_size"]
    if isinstance(value, dict):
        m = r.mapping(value, line, "target_size", allowed=("length", "width"), required=("length", "width"))
        size = (r.field(m, "length", "target_size", "number", positive=True),
                r.field(m, "width", "target_size", "number", positive=True))
    else:
        s = r.seq(value, line, "target_size")
        if len(s) != 2:
            raise r.err(f"expected [length, width], got {len(s)} value(s)", line, "target_size")
        size = (r.number(s[0], s.lines[0], "target_size", positive=True),
                r.number(s[1], s.lines[1], "target_size", positive=True))
    return size


def _read_targets(r: _Reader, root: _Map) -> dict[str, TargetLocation]:
    raw = root["targets"]
    line = root.lines["targets"]
    if isinstance(raw, dict):
        items = [(name, raw[name], raw.lines[name]) for name in raw]
    else:
        seq = r.seq(raw, line, "targets")
        items = []
        for i, item in enumerate(seq):
            m = r.mapping(item, seq.lines[i], f"targets[{i}]", required=("name",))
            items.append((r.field(m, "name", f"targets[{i}]", "text"), m, seq.lines[i]))
    if not items:
        raise r.err("at least one target location is needed", line, "targets")
    targets: dict[str, TargetLocation] = {}
    for name, spec, ln in items:
        key = f"targets.{name}"
        if not isinstance(name, str) or not name.strip():
            raise r.err(f"a target location name must be a non-empty string, got {name!r}", ln, "targets")
        if name in targets:
            raise r.err("duplicate target location name", ln, key)
        m = r.mapping(spec, ln, key, allowed=("name", "x", "y", "yaw", "yaw_deg", "difficulty"),
                      required=("x", "y", "difficulty"))
        diff = r.field(m, "difficulty", key, "text")
        if diff not in DIFFICULTIES:
            raise r.err(f"difficulty must be one of {', '.join(DIFFICULTIES)}, got {diff!r}", m.lines["difficulty"],
                        f"{key}.difficulty")
        targets[name] = TargetLocation(name, r.field(m, "x", key, "number"), r.field(m, "y", key, "number"),
                                       r.yaw(m, key), diff)
    return targets


def _read_clutter(r: _Reader, root: _Map) -> list[Obstacle]:
    if "clutter" not in root or root["clutter"] is None:
        return []
    seq = r.seq(root["clutter"], root.lines["clutter"], "clutter")
    out = []
    for i, item in enumerate(seq):
        key = f"clutter[{i}]"
        m = r.mapping(item, seq.lines[i], key, allowed=("name", "box", "polygon"))
        name = r.field(m, "name", key, "text", f"clutter {i + 1}")
        if ("box" in m) == ("polygon" in m):
            raise r.err("give exactly one of 'box' or 'polygon'", seq.lines[i], key)
        if "box" in m:
            bkey = f"{key}.box"
            b = r.mapping(m["box"], m.lines["box"], bkey, allowed=("x", "y", "yaw", "yaw_deg", "length", "width"),
                          required=("x", "y", "length", "width"))
            poly = box_polygon(r.field(b, "x", bkey, "number"), r.field(b, "y", bkey, "number"), r.yaw(b, bkey),
                               r.field(b, "length", bkey, "number", positive=True),
                               r.field(b, "width", bkey, "number", positive=True))
        else:
            pkey = f"{key}.polygon"
            ps = r.seq(m["polygon"], m.lines["polygon"], pkey, min_len=3)
            poly = np.array([r.point(p, ps.lines[j], f"{pkey}[{j}]") for j, p in enumerate(ps)])
            if abs(_signed_area(poly)) < 1e-6:
                raise r.err("polygon has no area", m.lines["polygon"], pkey)
            if _signed_area(poly) < 0:
                poly = poly[::-1].copy()
        out.append(Obstacle(name, poly))
    return out


def _read_people(r: _Reader, root: _Map) -> list[Person]:
    if "people" not in root or root["people"] is None:
        return []
    seq = r.seq(root["people"], root.lines["people"], "people")
    out = []
    for i, item in enumerate(seq):
        key = f"people[{i}]"
        m = r.mapping(item, seq.lines[i], key, allowed=("name", "route", "speed", "radius"), required=("route",))
        rs = r.seq(m["route"], m.lines["route"], f"{key}.route", min_len=2)
        route = [r.point(p, rs.lines[j], f"{key}.route[{j}]") for j, p in enumerate(rs)]
        out.append(Person(r.field(m, "name", key, "text", f"person {i + 1}"), route,
                          r.field(m, "speed", key, "number", 0.5, positive=True),
                          r.field(m, "radius", key, "number", 0.25, positive=True)))
    return out


def _read_initial_conditions(r: _Reader, root: _Map) -> tuple[list[dict[str, Pose2D]], list[str]]:
    if "initial_conditions" not in root:
        return [], []
    seq = r.seq(root["initial_conditions"], root.lines["initial_conditions"], "initial_conditions", min_len=1)
    raw = []
    for i, item in enumerate(seq):
        key = f"initial_conditions[{i}]"
        m = r.mapping(item, seq.lines[i], key)
        name = r.field(m, "name", key, "text", f"IC{i + 1}")
        poses = {role: r.pose(m[role], m.lines[role], f"{key}.{role}") for role in m if role != "name"}
        if not poses:
            raise r.err("an initial condition needs a start pose for at least one robot role", seq.lines[i], key)
        raw.append((name, poses, m, key))
    if "roles" in root:
        rs = r.seq(root["roles"], root.lines["roles"], "roles", min_len=1)
        roles = [r.text(v, rs.lines[j], f"roles[{j}]") for j, v in enumerate(rs)]
    else:
        roles = list(dict.fromkeys(role for _, poses, _, _ in raw for role in poses))
    for name, poses, m, key in raw:
        for role in roles:
            if role not in poses:
                raise r.err(f"initial condition {name} has no start pose for role '{role}' "
                            f"(roles: {', '.join(roles)})", m.line, f"{key}.{role}")
        for role in poses:
            if role not in roles:
                raise r.err(f"role '{role}' is not one of the world's roles ({', '.join(roles)})",
                            m.lines[role], f"{key}.{role}")
    return [{role: poses[role] for role in roles} for _, poses, _, _ in raw], [name for name, *_ in raw]


def _read_target_sets(r: _Reader, root: _Map, targets: dict[str, TargetLocation]) -> list[list[str]]:
    if "target_sets" not in root:
        return []
    seq = r.seq(root["target_sets"], root.lines["target_sets"], "target_sets")
    out = []
    for i, item in enumerate(seq):
        key = f"target_sets[{i}]"
        s = r.seq(item, seq.lines[i], key, min_len=1)
        names = []
        for j, n in enumerate(s):
            n = r.text(n, s.lines[j], f"{key}[{j}]")
            if n not in targets:
                raise r.err(f"unknown target location {n!r} (known: {', '.join(targets)})", s.lines[j], f"{key}[{j}]")
            if n in names:
                raise r.err(f"target location {n!r} appears twice in one set", s.lines[j], f"{key}[{j}]")
            names.append(n)
        out.append(names)
    return out


# ---------------------------------------------------------------- geometric checks


def _check_geometry(r: _Reader, root: _Map, world: World) -> None:
    """Poses not inside walls or furniture, targets clear of walls and clutter, routes not through walls."""
    seg = world.map.segments
    open_floor = _open_floor_test(seg)
    targets_raw = root["targets"]
    for i, (name, t) in enumerate(world.targets.items()):
        ln = targets_raw.lines[name] if isinstance(targets_raw, dict) else targets_raw.lines[i]
        poly = world.target_polygon(name)
        if _polygon_hits_segments(poly, seg) or not open_floor(np.array([[t.x, t.y]])):
            raise r.err("target location overlaps a wall or lies inside mapped furniture", ln, f"targets.{name}")
    for i, ob in enumerate(world.clutter):
        for name in world.targets:
            if _polygons_overlap(ob.polygon, world.target_polygon(name)):
                raise r.err(f"clutter '{ob.name}' overlaps target location '{name}'",
                            root["clutter"].lines[i], f"clutter[{i}]")
    # unmapped things a robot or a person must not stand in: clutter and every candidate target location
    movables = world.obstacle_segments(list(world.targets))
    obstacles = np.vstack([seg, movables])
    ics = root.get("initial_conditions") or []
    for i, ic in enumerate(world.initial_conditions):
        for role, pose in ic.items():
            xy = np.array([[pose.x, pose.y]])
            if _clearance(xy, obstacles)[0] < MIN_POSE_CLEARANCE or not open_floor(xy):
                raise r.err(f"start pose ({pose.x:g}, {pose.y:g}) is inside or against a wall, furniture, clutter "
                            "or a target location",
                            ics[i].lines[role], f"initial_conditions[{i}].{role}")
    for i, person in enumerate(world.people):
        pts = np.array(person.route)
        route_line = root["people"][i].lines["route"]
        key = f"people[{i}].route"
        bad = np.flatnonzero((_clearance(pts, seg) < person.radius) | ~open_floor(pts))
        if len(bad):
            j = int(bad[0])
            raise r.err(f"route point {pts[j].tolist()} is inside a wall or closer than the radius to one",
                        root["people"][i]["route"].lines[j], key)
        legs = np.hstack([pts[:-1], pts[1:]])
        crossing = _segments_cross(legs, seg)
        if crossing.any():
            j = int(np.flatnonzero(crossing)[0])
            raise r.err(f"route leg {j} -> {j + 1} crosses a wall", route_line, key)
        along = _densify(pts, 0.05)
        near = _clearance(along, movables) < person.radius
        if near.any():
            xy = np.round(along[int(np.argmax(near))], 2).tolist()
            raise r.err(f"the route passes through clutter or a target location near {xy}", route_line, key)



def _open_floor_test(seg: np.ndarray):
    """Function (K, 2) -> bool: in the largest free region of the rasterized map, not enclosed by furniture."""
    grid = rasterize(seg, _CHECK_RESOLUTION, padding=0.5)
    free = grid.data == 0
    labels, n = ndimage.label(free)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    sizes[0] = 0
    cell_area = _CHECK_RESOLUTION ** 2
    # enclosed = a free pocket much smaller than the open floor (inside a bed, a fridge, a closed box)
    open_labels = np.flatnonzero((sizes >= 0.05 * sizes.max()) | (sizes * cell_area >= 25.0))

    def test(xy: np.ndarray) -> np.ndarray:
        rows, cols = grid.world_to_cell(xy)
        rows, cols = np.asarray(rows), np.asarray(cols)
        inside = (rows >= 0) & (rows < grid.height) & (cols >= 0) & (cols < grid.width)
        lab = np.zeros(len(xy), dtype=int)
        lab[inside] = labels[rows[inside], cols[inside]]
        return inside & np.isin(lab, open_labels) & (lab > 0)

    return test


def _clearance(pts: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """(K,) distance from each point to the nearest segment."""
    if not len(seg):
        return np.full(len(pts), np.inf)
    a, b = seg[None, :, :2], seg[None, :, 2:]
    p = pts[:, None, :]
    ab = b - a
    den = np.maximum((ab ** 2).sum(-1), 1e-18)
    t = np.clip(((p - a) * ab).sum(-1) / den, 0.0, 1.0)
    d = np.hypot(*(a + t[..., None] * ab - p).transpose(2, 0, 1))
    return d.min(axis=1)


def _segments_cross(s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
    """(len(s1),) whether each segment of s1 properly intersects or touches any segment of s2."""
    if not len(s1) or not len(s2):
        return np.zeros(len(s1), dtype=bool)
    p, r_ = s1[:, None, :2], (s1[:, 2:] - s1[:, :2])[:, None, :]
    q, s = s2[None, :, :2], (s2[:, 2:] - s2[:, :2])[None, :, :]
    den = r_[..., 0] * s[..., 1] - r_[..., 1] * s[..., 0]
    qp = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[..., 0] * s[..., 1] - qp[..., 1] * s[..., 0]) / den
        u = (qp[..., 0] * r_[..., 1] - qp[..., 1] * r_[..., 0]) / den
    hit = (np.abs(den) > 1e-12) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    return hit.any(axis=1)


def _polygon_hits_segments(poly: np.ndarray, seg: np.ndarray) -> bool:
    """Whether a polygon's outline crosses any segment or a segment lies inside it."""
    if _segments_cross(polygons_to_segments([poly]), seg).any():
        return True
    return bool(_points_in_polygon(seg[:, :2], poly).any()) if len(seg) else False


def _polygons_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    if _segments_cross(polygons_to_segments([a]), polygons_to_segments([b])).any():
        return True
    return bool(_points_in_polygon(a[:1], b)[0] or _points_in_polygon(b[:1], a)[0])


def _points_in_polygon(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule: (K,) bool for points strictly inside a simple polygon (K, 2)."""
    x, y = pts[:, 0][:, None], pts[:, 1][:, None]
    x0, y0 = poly[:, 0][None, :], poly[:, 1][None, :]
    x1, y1 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    straddle = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (straddle & (x < xc)).sum(axis=1) % 2 == 1


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
