"""Camera visibility of a target: from which reachable poses a camera of limited range has line of sight to it.

Used to grade target locations (easy / medium / hard) by geometry: the fraction of the robots' reachable
free space from which at least a part of the target's outline can be seen past the static map, the
unmapped clutter and the target itself. The camera may turn, so only position and range matter here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .convert import rasterize
from .navgrid import NavGrid
from .raycast import RayCaster


@dataclass(frozen=True)
class VisibilityParams:
    """Camera range (m), the share of the target outline that must be in sight, and the evaluation grid."""

    camera_range: float = 4.0
    min_visible: float = 0.1        # fraction of outline samples in line of sight that counts as "seen"
    sample_spacing: float = 0.05    # metres between samples along the target outline
    resolution: float = 0.05        # grid of candidate camera positions (m)
    robot_radius: float = 0.3       # free space is inflated by this (the larger robot, the A1)
    beams: int = 2880               # rays per outline sample for its visibility polygon


def outline_samples(polygon: np.ndarray, spacing: float, offset: float = 0.01) -> np.ndarray:
    """(K, 2) points along a counter-clockwise polygon's edges, pushed ``offset`` outward off the outline."""
    pts = []
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
        edge = b - a
        length = float(np.hypot(*edge))
        n = max(1, int(round(length / spacing)))
        t = (np.arange(n) + 0.5) / n
        normal = np.array([edge[1], -edge[0]]) / length  # outward for a counter-clockwise polygon
        pts.append(a + t[:, None] * edge + offset * normal)
    return np.vstack(pts)


def visible_fraction(cameras: np.ndarray, polygon: np.ndarray, segments: np.ndarray,
                     params: VisibilityParams = VisibilityParams(), hfov: float | None = None) -> np.ndarray:
    """(P,) share of the target outline in line of sight and in range from each camera.

    ``cameras`` are positions (P, 2) of a camera free to turn, or poses (P, 3) x, y, yaw of a camera with
    horizontal field of view ``hfov`` (rad). ``segments`` are the occluders (static map, clutter and the
    target's own edges, so that the far side of the target is hidden by its near side). Each outline
    sample casts a fan of rays (its visibility polygon); a camera sees the sample when it lies closer
    than the ray towards it.
    """
    cameras = np.atleast_2d(np.asarray(cameras, dtype=float))
    samples = outline_samples(polygon, params.sample_spacing)
    angles = np.linspace(-np.pi, np.pi, params.beams, endpoint=False)
    poses = np.column_stack([samples, np.zeros(len(samples))])
    ranges, _ = RayCaster(segments).cast_scans(poses, angles, 0.0, params.camera_range)
    dx = cameras[:, None, 0] - samples[None, :, 0]
    dy = cameras[:, None, 1] - samples[None, :, 1]
    dist = np.hypot(dx, dy)
    beam = np.rint((np.arctan2(dy, dx) + np.pi) / (2 * np.pi) * params.beams).astype(np.int64) % params.beams
    free_range = np.take_along_axis(ranges, beam.T, axis=1).T  # (P, K) range of the ray towards each camera
    seen = (dist <= params.camera_range) & (dist <= free_range)
    if hfov is not None:
        if cameras.shape[1] != 3:
            raise ValueError("a field of view needs camera poses (P, 3) x, y, yaw")
        bearing = np.arctan2(-dy, -dx) - cameras[:, 2:3]  # direction camera -> sample, relative to the heading
        seen &= np.abs((bearing + np.pi) % (2 * np.pi) - np.pi) <= hfov / 2
    return seen.mean(axis=1)


def lidar_sightings(world, name: str, positions: np.ndarray, max_range: float = 6.0, clearance: float = 0.35,
                    beams: int = 1440) -> np.ndarray:
    """(P,) lidar returns on target ``name`` from each position that LIVE could turn into an inspection region.

    A 360-degree scan at each position (static map, clutter and this target); a return counts when it lands
    on the target within ``max_range`` and farther than ``clearance`` from every return on the map or
    clutter in the same scan: LIVE drops unmapped points that close to mapped ones (drift makes walls look
    unmapped), so a suitcase wedged against a wall gives the lidar nothing to inspect.
    """
    pts = np.atleast_2d(np.asarray(positions, dtype=float))[:, :2]
    seg = world.all_segments([name])
    first_target = len(seg) - 4
    angles = np.linspace(-np.pi, np.pi, beams, endpoint=False)
    ranges, index = RayCaster(seg).cast_scans(np.column_stack([pts, np.zeros(len(pts))]), angles, 0.0, max_range)
    out = np.zeros(len(pts), dtype=np.int64)
    for i, (r, idx) in enumerate(zip(ranges, index)):
        on_target = idx >= first_target
        if not on_target.any():
            continue
        xy = pts[i] + r[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
        mapped = xy[(idx >= 0) & ~on_target]
        hits = xy[on_target]
        if len(mapped):
            d = np.hypot(hits[:, None, 0] - mapped[None, :, 0], hits[:, None, 1] - mapped[None, :, 1]).min(axis=1)
            hits = hits[d > clearance]
        out[i] = len(hits)
    return out


def reachable_free(grid, robot_radius: float, starts=None) -> np.ndarray:
    """(H, W) cells a round robot can reach: inflated free space connected to any start (x, y).

    Without starts the largest connected free region is used.
    """
    free = NavGrid(grid, robot_radius).free
    labels, n = ndimage.label(free, structure=np.ones((3, 3), dtype=int))
    if n == 0:
        return free
    if starts is None or not len(starts):
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        return labels == int(np.argmax(sizes))
    rows, cols = grid.world_to_cell(np.asarray(starts, dtype=float).reshape(-1, 2))
    keep = {int(labels[r, c]) for r, c in zip(np.atleast_1d(rows), np.atleast_1d(cols))
            if 0 <= r < grid.height and 0 <= c < grid.width} - {0}
    return np.isin(labels, sorted(keep))


@dataclass
class LocationVisibility:
    """How visible one target location is: the reachable cells that see it, and their share of all of them."""

    name: str
    difficulty: str
    fraction: float
    seen_cells: int
    reachable_cells: int
    seen: np.ndarray            # (H, W) bool over ``grid``
    grid: object


def world_starts(world) -> np.ndarray:
    """(S, 2) every start position of every initial condition (all roles)."""
    pts = [(p.x, p.y) for ic in world.initial_conditions for p in ic.values()]
    return np.array(pts, dtype=float).reshape(-1, 2)


def location_visibility(world, name: str, params: VisibilityParams = VisibilityParams()) -> LocationVisibility:
    """Fraction of the reachable free space (target and clutter in place) from which the target can be seen."""
    occluders = world.all_segments([name])
    grid = rasterize(occluders, params.resolution, padding=0.5, bounds=world.map.bounds())
    reach = reachable_free(grid, params.robot_radius, world_starts(world))
    t = world.targets[name]
    cells = grid.cell_centers()
    near = reach & (np.hypot(cells[..., 0] - t.x, cells[..., 1] - t.y) <= params.camera_range + max(world.target_size))
    seen = np.zeros_like(reach)
    if near.any():
        frac = visible_fraction(cells[near], world.target_polygon(name), occluders, params)
        seen[near] = frac >= params.min_visible
    total = int(reach.sum())
    return LocationVisibility(name, t.difficulty, float(seen.sum()) / max(total, 1), int(seen.sum()), total, seen, grid)


def world_visibility(world, params: VisibilityParams = VisibilityParams()) -> dict[str, LocationVisibility]:
    """location_visibility for every target location of the world."""
    return {name: location_visibility(world, name, params) for name in world.targets}
