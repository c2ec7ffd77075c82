"""Analytic ray casting against line segments: predicted range and hit segment of every beam.

The expected scan of the LTF classifier (the paper's analytic ray cast on the map's lines). A beam from
p = (x, y) along d = (cos a, sin a) meets segment A + u (B - A) where p + t d = A + u e, e = B - A:

    den = d x e,   t = ((A - p) x e) / den,   u = ((A - p) x d) / den,
    hit iff 0 <= u <= 1 and range_min <= t <= range_max,

and the beam's range is its smallest such t (range_max where there is none). The kernel does not test every
beam against every segment. A uniform grid indexes the segments (about one cell per segment); a cast visits
the cells in rings around the pose, nearest first, and stops when a ring lies farther than any beam can
still hit, so its cost follows the segments near the beams, not the map. From the pose a segment covers an
angular interval (from one endpoint to the other): only the beams inside it, found by binary search on the
sorted beam angles, are tested, and not even those when the segment lies beyond the ranges those beams
already have (a bound per sector of 16 beams). Segments wholly beyond range_max or wholly inside range_min
are skipped. Same formula and tie rule (lowest segment index wins an exact tie) as the brute-force reference
``cast_rays_reference``, so the results are those of testing every pair. ``cast`` and ``cast_scans`` (many
poses in one call) run the same kernel.

Semantics at the edges: a beam parallel to a segment does not hit it; a beam through a segment's endpoint
does; a pose exactly on a segment sees it at range 0, so with range_min > 0 that segment is ignored.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_TWO_PI = 2.0 * math.pi
_ANG_EPS = 1e-9  # widening of each segment's angular interval; the exact test decides
_SECTOR = 16  # beams per sector of the occlusion bound
_REFRESH = 1.25  # the bounds are recomputed when the rings have gone this factor farther


def _as_segments(segments) -> np.ndarray:
    seg = np.asarray(getattr(segments, "segments", segments), dtype=np.float64)
    if seg.size == 0:
        return np.zeros((0, 4))
    if seg.ndim != 2 or seg.shape[1] != 4:
        raise ValueError(f"segments must be (N, 4) rows x1, y1, x2, y2, got shape {seg.shape}")
    return seg


def cast_rays_reference(segments, x: float, y: float, angles, range_min: float = 0.0,
                        range_max: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Brute force, every beam against every segment in numpy: the specification the kernel is tested against."""
    angles = np.asarray(angles, dtype=float).ravel()
    seg = _as_segments(segments)
    if not len(seg):
        return np.full(len(angles), float(range_max)), np.full(len(angles), -1, dtype=np.int64)
    dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
    ax, ay = seg[:, 0][None, :] - x, seg[:, 1][None, :] - y
    ex, ey = (seg[:, 2] - seg[:, 0])[None, :], (seg[:, 3] - seg[:, 1])[None, :]
    den = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = (ax * ey - ay * ex) / den
        u = (ax * dy - ay * dx) / den
    ok = (np.abs(den) > 1e-12) & (u >= 0) & (u <= 1) & (t >= range_min) & (t <= range_max)
    t = np.where(ok, t, np.inf)
    idx = np.argmin(t, axis=1)
    best = t[np.arange(len(angles)), idx]
    hit = np.isfinite(best)
    return np.where(hit, best, float(range_max)), np.where(hit, idx, -1).astype(np.int64)


# ------------------------------------------------------------------------------------------------
# numba kernel
# ------------------------------------------------------------------------------------------------

@njit(cache=True)
def _wrapped_order(angles, w, order):
    """Wrap ``angles`` to [-pi, pi) into ``w`` and, if that is one ascending run rotated (any scan whose beams
    increase over less than a turn), write the sorting permutation into ``order`` and return True."""
    n = angles.shape[0]
    for j in range(n):
        a = angles[j]
        w[j] = a - _TWO_PI * math.floor((a + math.pi) / _TWO_PI)
    descents = 0
    cut = 0
    for j in range(n - 1):
        if w[j + 1] < w[j]:
            descents += 1
            cut = j + 1
    if descents > 1 or (descents == 1 and w[n - 1] > w[0]):
        return False
    for j in range(n):
        order[j] = (cut + j) % n
    return True


@njit(cache=True)
def _lower_bound(a, v):
    """First index i with a[i] >= v (a ascending)."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _upper_bound(a, v):
    """First index i with a[i] > v (a ascending)."""
    lo, hi = 0, a.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] <= v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _test_range(j0, j1, k, ax, ay, ex, ey, dxs, dys, rmin, rmax, best_t, best_i):
    for j in range(j0, j1):
        dx = dxs[j]
        dy = dys[j]
        den = dx * ey - dy * ex
        if abs(den) > 1e-12:
            t = (ax * ey - ay * ex) / den
            if t >= rmin and t <= rmax and (t < best_t[j] or (t == best_t[j] and k < best_i[j])):
                u = (ax * dy - ay * dx) / den
                if u >= 0.0 and u <= 1.0:
                    best_t[j] = t
                    best_i[j] = k


@njit(cache=True, inline="always")
def _visible_range(j0, j1, near, smax, ss, k, ax, ay, ex, ey, dxs, dys, rmin, rmax, best_t, best_i):
    """Test sorted beams [j0, j1) unless the segment's nearest point (``near`` away) lies beyond every range
    those beams can still take (``smax``: per sector of ``ss`` beams, an upper bound of their best ranges)."""
    if j1 <= j0:
        return
    bound = 0.0
    for q in range(j0 // ss, (j1 - 1) // ss + 1):
        if smax[q] > bound:
            bound = smax[q]
    if near > bound * (1.0 + 1e-12):
        return
    _test_range(j0, j1, k, ax, ay, ex, ey, dxs, dys, rmin, rmax, best_t, best_i)


@njit(cache=True, inline="always")
def _cast_segment(seg, k, x, y, sa, dxs, dys, rmin, rmax, best_t, best_i, smax, ss):
    """Test segment ``k`` against the beams inside its angular interval seen from (x, y)."""
    n = sa.shape[0]
    ax = seg[k, 0] - x
    ay = seg[k, 1] - y
    ex = seg[k, 2] - seg[k, 0]
    ey = seg[k, 3] - seg[k, 1]
    bx = ax + ex
    by = ay + ey
    l2 = ex * ex + ey * ey
    u = 0.0
    if l2 > 0.0:
        u = min(1.0, max(0.0, -(ax * ex + ay * ey) / l2))
    cx = ax + u * ex
    cy = ay + u * ey
    near2 = cx * cx + cy * cy
    if near2 > rmax * rmax * (1.0 + 1e-12):
        return  # wholly beyond range_max
    if max(ax * ax + ay * ay, bx * bx + by * by) < rmin * rmin * (1.0 - 1e-12):
        return  # wholly inside range_min
    cr = ax * by - ay * bx
    dot = ax * bx + ay * by
    if dot <= 0.0 and cr * cr <= 1e-18 * (ax * ax + ay * ay) * (bx * bx + by * by):
        _test_range(0, n, k, ax, ay, ex, ey, dxs, dys, rmin, rmax, best_t, best_i)  # pose on the segment
        return
    near = math.sqrt(near2)
    a0 = math.atan2(ay, ax)
    a1 = math.atan2(by, bx)
    if cr >= 0.0:
        lo = a0
        span = a1 - a0
    else:
        lo = a1
        span = a0 - a1
    if span < 0.0:
        span += _TWO_PI
    lo -= _ANG_EPS
    hi = lo + span + 2.0 * _ANG_EPS
    if lo < -math.pi:
        lo += _TWO_PI
        hi += _TWO_PI
    if hi <= math.pi:
        _visible_range(_lower_bound(sa, lo), _upper_bound(sa, hi), near, smax, ss, k, ax, ay, ex, ey, dxs, dys,
                       rmin, rmax, best_t, best_i)
    else:  # the interval wraps through +-pi
        _visible_range(_lower_bound(sa, lo), n, near, smax, ss, k, ax, ay, ex, ey, dxs, dys, rmin, rmax,
                       best_t, best_i)
        _visible_range(0, _upper_bound(sa, hi - _TWO_PI), near, smax, ss, k, ax, ay, ex, ey, dxs, dys, rmin, rmax,
                       best_t, best_i)


@njit(cache=True)
def _sector_bounds(best_t, rmax, ss, smax):
    """Per sector of ``ss`` sorted beams, the farthest any of them can still hit (range_max without a hit);
    returns the largest."""
    reach = 0.0
    for q in range(smax.shape[0]):
        m = 0.0
        for j in range(q * ss, min(best_t.shape[0], (q + 1) * ss)):
            t = best_t[j] if best_t[j] < rmax else rmax
            if t > m:
                m = t
        smax[q] = m
        if m > reach:
            reach = m
    return reach


@njit(cache=True)
def _cast_dirs(seg, grid, cell_start, cell_items, x, y, sa, dxs, dys, order, rmin, rmax, out_r, out_i):
    """The kernel: beams with sorted wrapped angles ``sa`` and unit directions (dxs, dys) in that order;
    results go to out_r / out_i at the beams' own positions ``order``.

    Rows of ``seg`` past the indexed ones (``grid[5]``: the caster's own segments) are tested first; then
    the index's cells in rings of growing Chebyshev distance around the pose's cell, until a ring lies
    farther than any beam can still hit; after each ring, a segment is tested only on beams it may be nearer
    than (an upper bound of their ranges per sector of _SECTOR beams). A pose outside the indexed box tests
    every row."""
    n = sa.shape[0]
    best_t = np.full(n, np.inf)
    best_i = np.full(n, -1, dtype=np.int64)
    ss = _SECTOR
    smax = np.full((n + ss - 1) // ss, np.inf)
    gx, gy, cs = grid[0], grid[1], grid[2]
    nx, ny, n_indexed = int(grid[3]), int(grid[4]), int(grid[5])
    for k in range(n_indexed, seg.shape[0]):
        _cast_segment(seg, k, x, y, sa, dxs, dys, rmin, rmax, best_t, best_i, smax, ss)
    fx = (x - gx) / cs
    fy = (y - gy) / cs
    if n_indexed and not (0.0 <= fx < nx and 0.0 <= fy < ny):
        for k in range(n_indexed):
            _cast_segment(seg, k, x, y, sa, dxs, dys, rmin, rmax, best_t, best_i, smax, ss)
    elif n_indexed:
        ci = int(fx)
        cj = int(fy)
        # distance from the pose to its own cell's border: ring r lies at least (r - 1) cells beyond it
        edge = min(fx - ci, ci + 1 - fx, fy - cj, cj + 1 - fy) * cs
        done = np.zeros(n_indexed, dtype=np.bool_)
        last = max(ci, nx - 1 - ci, cj, ny - 1 - cj)
        reach, refresh = np.inf, 0.0
        for r in range(last + 1):
            d = edge + (r - 1) * cs
            if r > 0 and d >= refresh:  # the bounds only fall: refreshed at geometrically spaced distances
                reach = _sector_bounds(best_t, rmax, ss, smax)
                refresh = max(_REFRESH * d, d + cs)
            if r > 0 and d > reach * (1.0 + 1e-12):
                break
            for j in range(max(0, cj - r), min(ny, cj + r + 1)):
                step = 1 if (r == 0 or j == cj - r or j == cj + r) else 2 * r
                i = ci - r
                while i <= ci + r:
                    if 0 <= i < nx:
                        c = j * nx + i
                        for q in range(cell_start[c], cell_start[c + 1]):
                            k = cell_items[q]
                            if not done[k]:
                                done[k] = True
                                _cast_segment(seg, k, x, y, sa, dxs, dys, rmin, rmax, best_t, best_i, smax, ss)
                    i += step
    for j in range(n):
        o = order[j]
        if best_i[j] >= 0:
            out_r[o] = best_t[j]
        else:
            out_r[o] = rmax
        out_i[o] = best_i[j]


@njit(cache=True)
def _cast_run(seg, grid, cell_start, cell_items, x, y, angles, rmin, rmax, out_r, out_i, w):
    """One cast from (x, y) at world ``angles``, beams taken in ascending wrapped order (any scan is a rotated
    ascending run and needs no sort)."""
    n = angles.shape[0]
    order = np.empty(n, dtype=np.int64)
    if not _wrapped_order(angles, w, order):
        order = np.argsort(w, kind="mergesort")  # beams in no particular order
    sa = np.empty(n)
    dxs = np.empty(n)
    dys = np.empty(n)
    for j in range(n):
        o = order[j]
        sa[j] = w[o]
        dxs[j] = math.cos(angles[o])
        dys[j] = math.sin(angles[o])
    _cast_dirs(seg, grid, cell_start, cell_items, x, y, sa, dxs, dys, order, rmin, rmax, out_r, out_i)


@njit(cache=True)
def _cast_many(seg, grid, cell_start, cell_items, poses, local_angles, rmin, rmax, out_r, out_i):
    """Scans from every pose (P, 3) at beam angles relative to each yaw: out (P, B), one cast per pose."""
    n = local_angles.shape[0]
    world = np.empty(n)
    w = np.empty(n)
    for p in range(poses.shape[0]):
        for j in range(n):
            world[j] = poses[p, 2] + local_angles[j]
        _cast_run(seg, grid, cell_start, cell_items, poses[p, 0], poses[p, 1], world, rmin, rmax, out_r[p],
                  out_i[p], w)


@njit(cache=True)
def _fill_cells(seg, gx, gy, cs, nx, ny, counts, cell_start, cell_items, fill):
    """Count (``fill`` False) or list (True) each segment in every cell it crosses, column by column."""
    for k in range(seg.shape[0]):
        x0, y0, x1, y1 = seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]
        if x1 < x0:
            x0, y0, x1, y1 = x1, y1, x0, y0
        i0 = min(nx - 1, max(0, int((x0 - gx) / cs)))
        i1 = min(nx - 1, max(0, int((x1 - gx) / cs)))
        for i in range(i0, i1 + 1):
            # the segment's y extent within column i, widened by a hair: the listed cells are a superset
            xa = max(x0, gx + i * cs)
            xb = min(x1, gx + (i + 1) * cs)
            if x1 > x0:
                ya = y0 + (y1 - y0) * (xa - x0) / (x1 - x0)
                yb = y0 + (y1 - y0) * (xb - x0) / (x1 - x0)
            else:
                ya, yb = y0, y1
            lo = min(ya, yb) - 1e-6 * cs
            hi = max(ya, yb) + 1e-6 * cs
            j0 = min(ny - 1, max(0, int((lo - gy) / cs)))
            j1 = min(ny - 1, max(0, int((hi - gy) / cs)))
            for j in range(j0, j1 + 1):
                c = j * nx + i
                if fill:
                    cell_items[cell_start[c] + counts[c]] = k
                counts[c] += 1


def _segment_index(seg: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A uniform grid over the segments: (gx, gy, cell size, nx, ny, rows indexed), CSR cell starts and items.

    About one cell per segment (at least 0.25 m a side), so a cast tests only the segments near its beams."""
    if not len(seg):
        return np.array([0.0, 0.0, 1.0, 1.0, 1.0, 0.0]), np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64)
    lo = np.minimum(seg[:, :2], seg[:, 2:]).min(axis=0)
    hi = np.maximum(seg[:, :2], seg[:, 2:]).max(axis=0)
    size = np.maximum(hi - lo, 1e-6)
    cs = max(0.25, float(np.sqrt(size[0] * size[1] / len(seg))), float(size.max()) / 1024.0)
    nx, ny = int(size[0] / cs) + 1, int(size[1] / cs) + 1
    counts = np.zeros(nx * ny, dtype=np.int64)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    _fill_cells(seg, float(lo[0]), float(lo[1]), cs, nx, ny, counts, start, np.zeros(0, dtype=np.int64), False)
    start[1:] = np.cumsum(counts)
    items = np.empty(int(start[-1]), dtype=np.int64)
    counts[:] = 0
    _fill_cells(seg, float(lo[0]), float(lo[1]), cs, nx, ny, counts, start, items, True)
    return np.array([lo[0], lo[1], cs, nx, ny, len(seg)], dtype=np.float64), start, items


def _check_ranges(range_min: float, range_max: float) -> tuple[float, float]:
    rmin, rmax = float(range_min), float(range_max)
    if not (rmin >= 0.0) or not (rmax >= rmin):
        raise ValueError(f"need 0 <= range_min <= range_max, got {rmin}, {rmax}")
    return rmin, rmax


@njit(cache=True)
def _all_finite(values):
    for v in values:
        if not math.isfinite(v):
            return False
    return True


def _check_finite(what: str, values: np.ndarray) -> None:
    if not _all_finite(values.ravel()):
        raise ValueError(f"ray casting needs finite {what}, got {values[~np.isfinite(values)][:3]}")


class RayCaster:
    """Ray caster over fixed segments (N, 4) (or a VectorMap), for repeated casts from many poses.

    ``extra`` segments (M, 4) given to a cast (clutter, targets, people that move) are cast against as well;
    their hits are reported as indices N .. N + M - 1.
    """

    def __init__(self, segments):
        self.segments = np.ascontiguousarray(_as_segments(segments))
        self._grid, self._cell_start, self._cell_items = _segment_index(self.segments)

    def __len__(self) -> int:
        return len(self.segments)

    def _with(self, extra) -> np.ndarray:
        if extra is None:
            return self.segments
        extra = _as_segments(extra)
        return np.ascontiguousarray(np.vstack([self.segments, extra])) if len(extra) else self.segments

    def cast(self, x: float, y: float, angles, range_min: float = 0.0,
             range_max: float = np.inf, extra=None) -> tuple[np.ndarray, np.ndarray]:
        """Ranges (float64, ``range_max`` where nothing is hit) and hit segment index (int64, -1 none)
        of beams at world ``angles`` from (x, y)."""
        rmin, rmax = _check_ranges(range_min, range_max)
        seg = self._with(extra)
        angles = np.ascontiguousarray(np.asarray(angles, dtype=np.float64).ravel())
        x, y = float(x), float(y)
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"ray casting needs a finite pose, got ({x}, {y})")
        _check_finite("angles", angles)
        out_r = np.empty(len(angles))
        out_i = np.empty(len(angles), dtype=np.int64)
        if len(angles):
            _cast_run(seg, self._grid, self._cell_start, self._cell_items, x, y, angles, rmin, rmax,
                      out_r, out_i, np.empty(len(angles)))
        return out_r, out_i

    def cast_scans(self, poses, local_angles, range_min: float = 0.0,
                   range_max: float = np.inf, extra=None) -> tuple[np.ndarray, np.ndarray]:
        """Scans from many poses (P, 3: x, y, yaw) at beam angles relative to each yaw: (P, B) ranges, indices.

        Each pose is one ``cast`` at world angles yaw + ``local_angles`` (the same kernel, in one call)."""
        rmin, rmax = _check_ranges(range_min, range_max)
        seg = self._with(extra)
        poses = np.ascontiguousarray(np.asarray(poses, dtype=np.float64).reshape(-1, 3))
        local = np.ascontiguousarray(np.asarray(local_angles, dtype=np.float64).ravel())
        _check_finite("poses", poses)
        _check_finite("angles", local)
        out_r = np.empty((len(poses), len(local)))
        out_i = np.empty((len(poses), len(local)), dtype=np.int64)
        if out_r.size:
            _cast_many(seg, self._grid, self._cell_start, self._cell_items, poses, local, rmin, rmax, out_r, out_i)
        return out_r, out_i


def cast_rays(segments: np.ndarray, x: float, y: float, angles: np.ndarray,
              range_min: float = 0.0, range_max: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Cast beams from (x, y) at world ``angles`` against segments (N, 4).

    Returns ``ranges`` (float64; ``range_max`` where nothing is hit within it, and hits closer than
    ``range_min`` are ignored) and ``index`` (int64 segment hit, -1 for none).
    """
    return RayCaster(segments).cast(x, y, angles, range_min, range_max)
