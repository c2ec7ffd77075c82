"""A world's ``map_crop``: the part of a map inside an axis-aligned box, closed by the box's border as walls.

A suite world may use a part of a large floor map (one wing of GDC1); the crop keeps every segment's piece
inside the box and walls the box in, so the floor outside is not reachable and the world stays closed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..maps.vectormap import VectorMap, clean_segments


@dataclass(frozen=True)
class CropBox:
    """An axis-aligned box (m): ``xmin < xmax``, ``ymin < ymax``."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float

    def border(self) -> np.ndarray:
        """(4, 4) the box's sides as segments x1, y1, x2, y2, counter-clockwise from (xmin, ymin)."""
        c = np.array([[self.xmin, self.ymin], [self.xmax, self.ymin], [self.xmax, self.ymax], [self.xmin, self.ymax]])
        return np.hstack([c, np.roll(c, -1, axis=0)])


def clip_segments(segments: np.ndarray, box: CropBox) -> np.ndarray:
    """(M, 4) the part of each segment inside ``box`` (Liang-Barsky); segments wholly outside are dropped."""
    seg = np.asarray(segments, dtype=float).reshape(-1, 4)
    p, d = seg[:, :2], seg[:, 2:] - seg[:, :2]
    t0, t1 = np.zeros(len(seg)), np.ones(len(seg))
    keep = np.ones(len(seg), dtype=bool)
    # each side: -d_k * t <= p_k - lo_k  and  d_k * t <= hi_k - p_k
    for k, (lo, hi) in enumerate(((box.xmin, box.xmax), (box.ymin, box.ymax))):
        for q, r in ((-d[:, k], p[:, k] - lo), (d[:, k], hi - p[:, k])):
            parallel = np.abs(q) < 1e-12
            keep &= ~(parallel & (r < 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(parallel, 0.0, r / np.where(parallel, 1.0, q))
            t0 = np.where(~parallel & (q < 0), np.maximum(t0, t), t0)
            t1 = np.where(~parallel & (q > 0), np.minimum(t1, t), t1)
    keep &= t0 < t1
    a = p + t0[:, None] * d
    b = p + t1[:, None] * d
    return np.hstack([a, b])[keep]


def crop_map(vmap: VectorMap, box: CropBox) -> VectorMap:
    """``vmap`` clipped to ``box`` with the box's border added as walls, cleaned as a loaded map is."""
    seg = np.vstack([clip_segments(vmap.segments, box), box.border()])
    return VectorMap(clean_segments(seg), vmap.name)
