"""The planning grid: the input occupancy map pooled to a planning resolution, with inflated free space.

Occupied or unknown cells block both motion and sight. A pooled cell is occupied when any of its fine
cells is, so thin walls survive pooling; it is free when at least half its fine cells are known free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from ..errors import InputError
from ..maps.grid_frame import GridFrame, OnGridFrame

MAX_CELLS = 160_000  # planning grids are pooled until they are at most this big (keeps plan time low)


@dataclass
class PlanningGrid(OnGridFrame):
    """Pooled map: ``free`` / ``blocked`` (H, W) bool, square cells of ``resolution`` m from ``origin``."""

    free: np.ndarray
    blocked: np.ndarray
    resolution: float
    origin: tuple[float, float]
    factor: int = 1
    fine_shape: tuple[int, int] = (0, 0)
    _inflated: dict[float, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape

    @property
    def frame(self) -> GridFrame:
        """Cell <-> world geometry of this grid."""
        return GridFrame(self.origin, self.resolution, self.shape)

    def inflated_free(self, radius: float) -> np.ndarray:
        """Cells where a robot centre may be: at least ``radius`` from the edge of every blocked cell (the
        same rule as live_bt.maps.navgrid.NavGrid, so a plan's cells are free for the robots' navigation too)."""
        key = round(float(radius), 4)
        if key not in self._inflated:
            edge = ndimage.distance_transform_edt(~self.blocked) * self.resolution - 0.5 * self.resolution
            self._inflated[key] = self.free & (edge >= radius - 1e-9)
        return self._inflated[key]

    def clearance(self) -> np.ndarray:
        """Distance (m) from each cell centre to the nearest blocked cell."""
        return ndimage.distance_transform_edt(~self.blocked) * self.resolution

    def pool_mask(self, fine: np.ndarray) -> np.ndarray:
        """Pool a boolean mask on the input grid to this grid: a cell is set when half its fine cells are."""
        fine = np.asarray(fine, dtype=bool)
        if fine.shape != self.fine_shape:
            raise InputError(f"mask shape {fine.shape} does not match the map {self.fine_shape}", "observed")
        return _pool(fine.astype(np.float32), self.factor, 0.0).mean(axis=(1, 3)) >= 0.5


def _pool(a: np.ndarray, f: int, pad_value) -> np.ndarray:
    h, w = a.shape
    hp, wp = -(-h // f) * f, -(-w // f) * f
    out = np.full((hp, wp), pad_value, dtype=a.dtype)
    out[:h, :w] = a
    return out.reshape(hp // f, f, wp // f, f)


def planning_grid(grid, resolution: float | None = None) -> PlanningGrid:
    """Pool an OccupancyGrid-like map (``data`` int8 in {-1, 0..100}, ``resolution``, ``origin`` Pose2D).

    ``resolution`` defaults to max(map resolution, 0.1 m), coarser if the map would exceed MAX_CELLS.
    """
    data = getattr(grid, "data", None)
    res = getattr(grid, "resolution", None)
    origin = getattr(grid, "origin", None)
    if data is None or res is None or origin is None:
        raise InputError("expected an OccupancyGrid (data, resolution, origin)", "grid")
    data = np.asarray(data)
    if data.ndim != 2 or data.size == 0:
        raise InputError(f"occupancy data must be a non-empty 2-D array, got shape {data.shape}", "grid", "data")
    if not (math.isfinite(res) and res > 0):
        raise InputError(f"resolution must be > 0, got {res!r}", "grid", "resolution")
    if hasattr(origin, "x"):
        ox, oy, oyaw = origin.x, origin.y, getattr(origin, "yaw", 0.0)
    else:
        o = tuple(origin)
        ox, oy, oyaw = o[0], o[1], (o[2] if len(o) > 2 else 0.0)
    if abs(math.remainder(oyaw, 2 * math.pi)) > 1e-9:
        raise InputError("maps with a rotated origin are not supported by the coverage planner", "grid", "origin")
    target = max(float(res), 0.1) if resolution is None else float(resolution)
    if resolution is None and data.size / (target / res) ** 2 > MAX_CELLS:
        target = res * math.sqrt(data.size / MAX_CELLS)
    factor = max(1, int(math.floor(target / res + 0.5 + 1e-9)))  # nearest multiple of the map resolution
    occ = _pool(data >= 50, factor, False).any(axis=(1, 3))
    known_free = _pool((data >= 0) & (data < 50), factor, False).mean(axis=(1, 3)) >= 0.5
    free = known_free & ~occ
    return PlanningGrid(free=free, blocked=~free, resolution=res * factor, origin=(float(ox), float(oy)),
                        factor=factor, fine_shape=data.shape)
