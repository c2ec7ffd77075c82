"""Analytic ray casting against line segments: predicted range and hit segment of every beam.

PROVISIONAL all-pairs numpy version; the foundation work replaces the kernel keeping the API.
"""

from __future__ import annotations

import numpy as np


def cast_rays(segments: np.ndarray, x: float, y: float, angles: np.ndarray,
              range_min: float = 0.0, range_max: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Cast beams from (x, y) at world ``angles`` against segments (N, 4).

    Returns ``ranges`` (float64; ``range_max`` where nothing is hit within it, and hits closer than
    ``range_min`` are ignored) and ``index`` (int64 segment hit, -1 for none).
    """
    angles = np.asarray(angles, dtype=float)
    seg = np.asarray(segments, dtype=float).reshape(-1, 4)
    dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
    ax, ay = seg[:, 0][None, :] - x, seg[:, 1][None, :] - y
    ex, ey = (seg[:, 2] - seg[:, 0])[None, :], (seg[:, 3] - seg[:, 1])[None, :]
    den = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ax * ey - ay * ex) / den
        u = (ax * dy - ay * dx) / den
    ok = (np.abs(den) > 1e-12) & (u >= 0) & (u <= 1) & (t >= range_min) & (t <= range_max)
    t = np.where(ok, t, np.inf)
    idx = np.argmin(t, axis=1) if seg.shape[0] else np.zeros(len(angles), dtype=np.int64)
    best = t[np.arange(len(angles)), idx] if seg.shape[0] else np.full(len(angles), np.inf)
    hit = np.isfinite(best)
    return np.where(hit, best, range_max), np.where(hit, idx, -1).astype(np.int64)
