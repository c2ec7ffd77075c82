"""Visible fraction of every target location of a world (default: the shipped apartment), and the suite's rule.

The difficulty rule of docs/worlds.md (live_bt.world.difficulty): per target, the seen area (m^2 of reachable
floor from which a 4 m camera sees 0.25 m of its outline), the class it gives and the class the world file
declares, for the given world, or, without one, for the apartment, every suite world (missions/worlds) and every
world left out of the suite (missions/worlds/excluded).

The fraction of the robots' reachable free space from which a 4 m camera has line of sight to the
target; the difficulty labels of the world file should order easy > medium > hard.
With --plans it also checks the experiment's premise on the coverage planner's plans (Lidar CPP and Visual
CPP, one per initial condition): in how many of them a camera looking along the path (A1 69 deg, HSR 58 deg,
4 m; Visual CPP also at each waypoint's heading) sees each location for at least 3 frames 0.1 m apart, and
in how many the lidar gets returns on it that LIVE could make an inspection region of (within 6 m, clear
of mapped lines: live_bt.maps.visibility.lidar_sightings) from at least 3 poses 0.5 m apart.
Usage: python benchmarks/world_difficulty.py [world.yaml] [--repeat N] [--plans]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from live_bt.errors import InputError
from live_bt.geometry import densify as _densify
from live_bt.maps.visibility import VisibilityParams, lidar_sightings, location_visibility, visible_fraction
from live_bt.world.difficulty import RULE, excluded_world_paths, grade_world, suite_world_paths
from live_bt.world.loader import load_world, shipped_world

CAMERAS = {"a1": (math.radians(69.0), 0.5, 0.3), "hsr": (math.radians(58.0), 0.3, 0.25)}  # hfov, speed, radius



def planner_check(world, params: VisibilityParams, setting: str = "lidar_cpp") -> None:
    """Per location: in how many initial conditions' plans a forward-looking camera sees it, and the lidar."""
    from live_bt.coverage.planner import plan_coverage
    from live_bt.coverage.team import RobotSpec
    from live_bt.robot import CameraModel

    grid = world.static_grid(0.05)
    seen = dict.fromkeys(world.targets, 0)
    lidar = dict.fromkeys(world.targets, 0)
    lengths = []
    for ic in world.initial_conditions:
        team = [RobotSpec(role, pose, CAMERAS.get(role, CAMERAS["hsr"])[1], CAMERAS.get(role, CAMERAS["hsr"])[2],
                          camera=CameraModel(hfov=CAMERAS.get(role, CAMERAS["hsr"])[0]))
                for role, pose in ic.items()]
        plan = plan_coverage(grid, team, setting, seed=0)
        lengths.append(plan.total_length)
        for name in world.targets:
            occ, poly = world.all_segments([name]), world.target_polygon(name)
            hit, returns = False, 0
            for robot in team:
                pts = _densify(plan.plans[robot.name].path, 0.1)
                if len(pts) < 2:
                    continue
                heading = np.arctan2(*np.diff(pts, axis=0).T[::-1])
                poses = np.column_stack([pts[1:], heading])
                if setting == "visual_cpp":
                    poses = np.vstack([poses, [(w.x, w.y, w.yaw) for w in plan.plans[robot.name].waypoints]])
                f = visible_fraction(poses, poly, occ, params, hfov=robot.camera.hfov)
                hit |= int((f >= params.min_visible).sum()) >= 3
                returns += int((lidar_sightings(world, name, pts[::5]) >= 2).sum())
            seen[name] += hit
            lidar[name] += returns >= 3
    n = len(world.initial_conditions)
    print(f"{setting} plans (seed 0): team length median {statistics.median(lengths):.1f} m")
    for name, k in seen.items():
        print(f"  {name:20s} {world.targets[name].difficulty:7s} camera sees it along {k}/{n} plans, "
              f"lidar along {lidar[name]}/{n}")


def rule_report(world) -> None:
    """The difficulty rule's seen area and class per target, beside the class the world file declares."""
    print(f"rule on {world.name}: easy >= {RULE.easy_area:g} m2, hard < {RULE.hard_area:g} m2 of reachable floor "
          f"seeing {RULE.seen_outline:g} m of outline within {RULE.camera_range:g} m")
    for name, g in grade_world(world).items():
        flag = "" if g.measured == g.declared else "  <- declared differs"
        print(f"  {name:24s} seen from {g.seen_area:6.2f} m2: {g.measured or 'unseen':7s} "
              f"(declared {g.declared}){flag}")


def suite_report() -> None:
    """rule_report for every suite world, then every world left out of it (a class missing); a world whose real
    map is absent is named and skipped."""
    for label, paths in (("suite world", suite_world_paths()), ("left out of the suite", excluded_world_paths())):
        for path in paths:
            try:
                world = load_world(path)
            except InputError as e:
                print(f"{label} {path.parent.name}: skipped ({e})")
                continue
            print(f"{label}: {path.parent.name}")
            rule_report(world)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("world", nargs="?", default=None, help="world file (default: the shipped apartment)")
    ap.add_argument("--repeat", type=int, default=3, help="timed repetitions per location (median reported)")
    ap.add_argument("--plans", action="store_true", help="also check forward-camera sightings along Lidar CPP plans")
    args = ap.parse_args()
    world = load_world(args.world or shipped_world("apartment"))
    params = VisibilityParams()
    location_visibility(world, next(iter(world.targets)), params)  # warm the compiled ray caster
    print(f"world {world.name}: {len(world.map.segments)} segments, camera range {params.camera_range} m, "
          f"robot radius {params.robot_radius} m, grid {params.resolution} m")
    times, by_difficulty = [], {}
    for name, t in world.targets.items():
        runs = []
        for _ in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            vis = location_visibility(world, name, params)
            runs.append(time.perf_counter() - t0)
        times.append(statistics.median(runs))
        by_difficulty.setdefault(t.difficulty, []).append(vis.fraction)
        area = vis.seen_cells * params.resolution ** 2
        print(f"  {name:20s} {t.difficulty:7s} visible from {100 * vis.fraction:6.2f} % of reachable floor "
              f"({area:5.1f} m2)")
    for d in ("easy", "medium", "hard"):
        if d in by_difficulty:
            v = by_difficulty[d]
            print(f"{d}: min {100 * min(v):.2f} %  max {100 * max(v):.2f} %")
    rule_report(world)
    if args.world is None:
        suite_report()
    if args.plans:
        for setting in ("lidar_cpp", "visual_cpp"):
            planner_check(world, params, setting)
    print(f"visibility_time_per_location: {statistics.median(times):.3f} s")


if __name__ == "__main__":
    main()
