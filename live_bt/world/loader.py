"""World files: a map plus candidate target locations, clutter, people, initial conditions and target sets.

A world file is YAML naming its map relative to itself (an AMRL ``.vectormap.txt``/``.json``, or a ROS
map_server ``.yaml`` whose walls are extracted into segments). It is read with live_bt.located, as
missions are, and every problem is reported as an InputError naming ``file:line:column`` and the key.

Keys: ``name``; ``map``; ``target_size: [length, width]``; ``targets: {NAME: {x, y, yaw|yaw_deg, difficulty}}``
(or a list with ``name``); ``clutter: [{name, box: {x, y, yaw|yaw_deg, length, width}} | {name, polygon}]``;
``people: [{name, route: [[x, y], ...], speed, radius}]``; ``roles`` (optional);
``map_crop: {x: [xmin, xmax], y: [ymin, ymax]}`` (optional: only the map's part inside the box, the box's
border added as walls, so a world can be one wing of a large floor map);
``initial_conditions: [{name, ROLE: {x, y, yaw|yaw_deg}, ...}]``; ``target_sets: [[NAME, ...], ...]``.
Angles: ``yaw`` in radians or ``yaw_deg`` in degrees. See missions/apartment/world.yaml.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import InputError, SourceLocation, ValidationFailed, brief
from ..geometry import Pose2D
from ..located import YMap, parse_located, read_text
from ..maps.convert import extract_segments
from ..maps.occupancy import load_ros_map
from ..maps.vectormap import VectorMap, load_vectormap
from .checks import check_geometry, signed_area
from .crop import CropBox, clip_segments, crop_map
from .model import DIFFICULTIES, Obstacle, Person, TargetLocation, World, box_polygon
from .reader import Reader


def shipped_world(name: str = "apartment") -> Path:
    """Path of a world shipped in ``missions/NAME/world.yaml`` (found through the installed package)."""
    path = Path(str(resources.files("live_bt.missions"))) / name / "world.yaml"
    if not path.is_file():
        raise InputError(f"no shipped world named {name!r} (looked for {path})")
    return path


_TOP_KEYS = ("name", "description", "map", "map_crop", "target_size", "targets", "clutter", "people", "roles",
             "initial_conditions", "target_sets")


def load_world(path: str | Path) -> World:
    """Read and check a world file; the map path inside it is relative to the world file's folder.

    Each section is read even when another failed, so every section's first problem is reported at once
    (one InputError, or a ValidationFailed listing several); geometry is checked once all sections read."""
    path = Path(path)
    r, root = _read_root(path, required=("map", "target_size", "targets"))
    errors: list[InputError] = []

    def section(read, default):
        try:
            return read()
        except ValidationFailed as e:
            errors.extend(e.errors)
        except InputError as e:
            errors.append(e)
        return default

    map_path, vmap = section(lambda: _read_map(r, root, path), (None, None))
    name = section(lambda: r.field(root, "name", "name", "text", path.parent.name or path.stem), path.stem)
    size = section(lambda: _read_size(r, root), None)
    targets = section(lambda: _read_targets(r, root), None)
    clutter = section(lambda: _read_clutter(r, root), [])
    people = section(lambda: _read_people(r, root), [])
    ics, ic_names = section(lambda: _read_initial_conditions(r, root), ([], []))
    target_sets = section(lambda: _read_target_sets(r, root, targets), []) if targets is not None else []
    _raise(errors)
    world = World(name=name, map=vmap, map_path=map_path, target_size=size, targets=targets, path=path)
    world.clutter, world.people = clutter, people
    world.initial_conditions, world.initial_condition_names = ics, ic_names
    world.target_sets = target_sets
    check_geometry(r, root, world)
    return world


def _raise(errors: list[InputError]) -> None:
    """Raise the one problem as it is, or several as a ValidationFailed."""
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise ValidationFailed(errors)


def load_world_map(path: str | Path) -> VectorMap:
    """Only the map of a world file (cropped by its ``map_crop``): what targets are placed on, before there are any."""
    path = Path(path)
    r, root = _read_root(path, required=("map",))
    return _read_map(r, root, path)[1]


def _read_root(path: Path, required: tuple[str, ...]) -> tuple[Reader, YMap]:
    text = read_text(path, what="world file")
    try:
        root = parse_located(text, str(path))
    except ValidationFailed as e:
        _raise(e.errors)
    r = Reader()
    if root is None:
        raise r.err("empty world file", SourceLocation(str(path), 1, 1), None)
    return r, r.mapping(root, SourceLocation(str(path), 1, 1), "world", allowed=_TOP_KEYS, required=required)


def _read_map(r: Reader, root: YMap, path: Path) -> tuple[Path, VectorMap]:
    rel = r.field(root, "map", "map", "text")
    map_path = (path.parent / rel).resolve()
    if not map_path.is_file():
        raise r.err(f"map file {map_path} not found (paths are relative to the world file)", root.loc_of("map"), "map")
    if map_path.suffix in (".yaml", ".yml"):
        vmap = extract_segments(load_ros_map(map_path))  # ROS map_server map: walls become segments
    elif map_path.suffix in (".txt", ".json"):
        vmap = load_vectormap(map_path)
    else:
        raise r.err(f"unknown map format {map_path.suffix!r} (use .vectormap.txt, .vectormap.json or a ROS .yaml)",
                    root.loc_of("map"), "map")
    if len(vmap.segments) == 0:
        raise r.err(f"map {map_path.name} has no segments", root.loc_of("map"), "map")
    if "map_crop" in root:
        box = _read_crop(r, root)
        if not len(clip_segments(vmap.segments, box)):
            xmin, ymin, xmax, ymax = vmap.bounds()
            raise r.err(f"the box holds no segment of map {map_path.name} (its bounds: x [{xmin:g}, {xmax:g}], "
                        f"y [{ymin:g}, {ymax:g}])", root.loc_of("map_crop"), "map_crop")
        vmap = crop_map(vmap, box)
    return map_path, vmap


def _read_crop(r: Reader, root: YMap) -> CropBox:
    """``map_crop: {x: [xmin, xmax], y: [ymin, ymax]}``, each range increasing."""
    m = r.mapping(root["map_crop"], root.loc_of("map_crop"), "map_crop", allowed=("x", "y"), required=("x", "y"))
    ranges = []
    for axis in ("x", "y"):
        key = f"map_crop.{axis}"
        s = r.seq(m[axis], m.loc_of(axis), key)
        if len(s) != 2:
            raise r.err(f"expected [{axis}min, {axis}max], got {len(s)} value(s)", m.loc_of(axis), key)
        lo, hi = (r.number(s[j], s.loc_of(j), key) for j in (0, 1))
        if lo >= hi:
            raise r.err(f"expected {axis}min < {axis}max, got [{lo:g}, {hi:g}]", m.loc_of(axis), key)
        ranges.append((lo, hi))
    return CropBox(*ranges[0], *ranges[1])


def _read_size(r: Reader, root: YMap) -> tuple[float, float]:
    loc = root.loc_of("target_size")
    value = root["target_size"]
    if isinstance(value, dict):
        m = r.mapping(value, loc, "target_size", allowed=("length", "width"), required=("length", "width"))
        size = (r.field(m, "length", "target_size", "number", positive=True),
                r.field(m, "width", "target_size", "number", positive=True))
    else:
        s = r.seq(value, loc, "target_size")
        if len(s) != 2:
            raise r.err(f"expected [length, width], got {len(s)} value(s)", loc, "target_size")
        size = (r.number(s[0], s.loc_of(0), "target_size", positive=True),
                r.number(s[1], s.loc_of(1), "target_size", positive=True))
    return size


def _read_targets(r: Reader, root: YMap) -> dict[str, TargetLocation]:
    raw = root["targets"]
    loc = root.loc_of("targets")
    if isinstance(raw, dict):
        items = [(name, raw[name], raw.loc_of(name)) for name in raw]
    else:
        seq = r.seq(raw, loc, "targets")
        items = []
        for i, item in enumerate(seq):
            m = r.mapping(item, seq.loc_of(i), f"targets[{i}]", required=("name",))
            items.append((r.field(m, "name", f"targets[{i}]", "text"), m, seq.loc_of(i)))
    if not items:
        raise r.err("at least one target location is needed", loc, "targets")
    targets: dict[str, TargetLocation] = {}
    for name, spec, ln in items:
        key = f"targets.{name}"
        if not isinstance(name, str) or not name.strip():
            raise r.err(f"a target location name must be a non-empty string, got {brief(name)}", ln, "targets")
        if name in targets:
            raise r.err("duplicate target location name", ln, key)
        m = r.mapping(spec, ln, key, allowed=("name", "x", "y", "yaw", "yaw_deg", "difficulty"),
                      required=("x", "y", "difficulty"))
        diff = r.field(m, "difficulty", key, "text")
        if diff not in DIFFICULTIES:
            raise r.err(f"difficulty must be one of {', '.join(DIFFICULTIES)}, got {brief(diff)}",
                        m.loc_of("difficulty"), f"{key}.difficulty")
        targets[name] = TargetLocation(name, r.field(m, "x", key, "number"), r.field(m, "y", key, "number"),
                                       r.yaw(m, key), diff)
    return targets


def _read_clutter(r: Reader, root: YMap) -> list[Obstacle]:
    if "clutter" not in root or root["clutter"] is None:
        return []
    seq = r.seq(root["clutter"], root.loc_of("clutter"), "clutter")
    out = []
    for i, item in enumerate(seq):
        key = f"clutter[{i}]"
        m = r.mapping(item, seq.loc_of(i), key, allowed=("name", "box", "polygon"))
        name = r.field(m, "name", key, "text", f"clutter {i + 1}")
        if ("box" in m) == ("polygon" in m):
            raise r.err("give exactly one of 'box' or 'polygon'", seq.loc_of(i), key)
        if "box" in m:
            bkey = f"{key}.box"
            b = r.mapping(m["box"], m.loc_of("box"), bkey, allowed=("x", "y", "yaw", "yaw_deg", "length", "width"),
                          required=("x", "y", "length", "width"))
            poly = box_polygon(r.field(b, "x", bkey, "number"), r.field(b, "y", bkey, "number"), r.yaw(b, bkey),
                               r.field(b, "length", bkey, "number", positive=True),
                               r.field(b, "width", bkey, "number", positive=True))
        else:
            pkey = f"{key}.polygon"
            ps = r.seq(m["polygon"], m.loc_of("polygon"), pkey, min_len=3)
            poly = np.array([r.point(p, ps.loc_of(j), f"{pkey}[{j}]") for j, p in enumerate(ps)])
            if abs(signed_area(poly)) < 1e-6:
                raise r.err("polygon has no area", m.loc_of("polygon"), pkey)
            if signed_area(poly) < 0:
                poly = poly[::-1].copy()
        out.append(Obstacle(name, poly))
    return out


def _read_people(r: Reader, root: YMap) -> list[Person]:
    if "people" not in root or root["people"] is None:
        return []
    seq = r.seq(root["people"], root.loc_of("people"), "people")
    out = []
    for i, item in enumerate(seq):
        key = f"people[{i}]"
        m = r.mapping(item, seq.loc_of(i), key, allowed=("name", "route", "speed", "radius"), required=("route",))
        rs = r.seq(m["route"], m.loc_of("route"), f"{key}.route", min_len=2)
        route = [r.point(p, rs.loc_of(j), f"{key}.route[{j}]") for j, p in enumerate(rs)]
        out.append(Person(r.field(m, "name", key, "text", f"person {i + 1}"), route,
                          r.field(m, "speed", key, "number", 0.5, positive=True),
                          r.field(m, "radius", key, "number", 0.25, positive=True)))
    return out


def _read_initial_conditions(r: Reader, root: YMap) -> tuple[list[dict[str, Pose2D]], list[str]]:
    if "initial_conditions" not in root:
        return [], []
    seq = r.seq(root["initial_conditions"], root.loc_of("initial_conditions"), "initial_conditions", min_len=1)
    raw = []
    for i, item in enumerate(seq):
        key = f"initial_conditions[{i}]"
        m = r.mapping(item, seq.loc_of(i), key)
        name = r.field(m, "name", key, "text", f"IC{i + 1}")
        poses = {role: r.pose(m[role], m.loc_of(role), f"{key}.{role}") for role in m if role != "name"}
        if not poses:
            raise r.err("an initial condition needs a start pose for at least one robot role", seq.loc_of(i), key)
        raw.append((name, poses, m, key))
    if "roles" in root:
        rs = r.seq(root["roles"], root.loc_of("roles"), "roles", min_len=1)
        roles = [r.text(v, rs.loc_of(j), f"roles[{j}]") for j, v in enumerate(rs)]
    else:
        roles = list(dict.fromkeys(role for _, poses, _, _ in raw for role in poses))
    for name, poses, m, key in raw:
        for role in roles:
            if role not in poses:
                raise r.err(f"initial condition {name} has no start pose for role '{role}' "
                            f"(roles: {', '.join(roles)})", m.loc, f"{key}.{role}")
        for role in poses:
            if role not in roles:
                raise r.err(f"role '{role}' is not one of the world's roles ({', '.join(roles)})",
                            m.loc_of(role), f"{key}.{role}")
    return [{role: poses[role] for role in roles} for _, poses, _, _ in raw], [name for name, *_ in raw]


def _read_target_sets(r: Reader, root: YMap, targets: dict[str, TargetLocation]) -> list[list[str]]:
    if "target_sets" not in root:
        return []
    seq = r.seq(root["target_sets"], root.loc_of("target_sets"), "target_sets")
    out = []
    for i, item in enumerate(seq):
        key = f"target_sets[{i}]"
        s = r.seq(item, seq.loc_of(i), key, min_len=1)
        names = []
        for j, n in enumerate(s):
            n = r.text(n, s.loc_of(j), f"{key}[{j}]")
            if n not in targets:
                raise r.err(f"unknown target location {brief(n)} (known: {', '.join(targets)})", s.loc_of(j),
                            f"{key}[{j}]")
            if n in names:
                raise r.err(f"target location {brief(n)} appears twice in one set", s.loc_of(j), f"{key}[{j}]")
            names.append(n)
        out.append(names)
    return out
