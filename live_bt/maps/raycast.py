"""Analytic ray casting against line segments: predicted range and hit segment of every beam.

The expected scan of the LTF classifier (the paper's analytic ray cast on the map's lines). A beam from
p = (x, y) along d = (cos a, sin a) meets segment A + u (B - A) where p + t d = A + u e, e = B - A:

    den = d x e,   t = ((A - p) x e) / den,   u = ((A - p) x d) / den,
    hit iff 0 <= u <= 1 and range_min <= t <= range_max,

and the beam's range is its smallest such t (range_max where there is none). The fast kernel does not test
every beam against every segment: from the pose, a segment covers an angular interval (from one endpoint to
the other), and only the beams inside it, found by binary search on the sorted beam angles, are tested.
Segments wholly beyond range_max or wholly inside range_min are skipped. Same formula and tie rule (lowest
segment index wins an exact tie) as the brute-force reference ``cast_rays_reference``.

Semantics at the edges: a beam parallel to a segment does not hit it; a beam through a segment's endpoint
does; a pose exactly on a segment sees it at range 0, so with range_min > 0 that segment is ignored.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_TWO_PI = 2.0 * math.pi
_ANG_EPS = 1e-9  # widening of each segment's angular interval; the exact test decides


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
            if t >= rmin and t <= rmax and t < best_t[j]:
                u = (ax * dy - ay * dx) / den
                if u >= 0.0 and u <= 1.0:
                    best_t[j] = t
                    best_i[j] = k


@njit(cache=True)
def _cast_sorted(seg, x, y, angles, w, order, rmin, rmax, out_r, out_i):
    """Cast beams at world ``angles`` from (x, y), given wrapped angles ``w`` and the permutation ``order``
    sorting them; writes ranges and segment indices into out_r / out_i (in the beams' own order)."""
    n = angles.shape[0]
    sa = np.empty(n)
    dxs = np.empty(n)
    dys = np.empty(n)
    for j in range(n):
        o = order[j]
        sa[j] = w[o]
        dxs[j] = math.cos(angles[o])
        dys[j] = math.sin(angles[o])
    _cast_dirs(seg, x, y, sa, dxs, dys, order, rmin, rmax, out_r, out_i)


@njit(cache=True)
def _cast_dirs(seg, x, y, sa, dxs, dys, order, rmin, rmax, out_r, out_i):
    """The kernel: beams with sorted wrapped angles ``sa`` and unit directions (dxs, dys) in that order;
    results go to out_r / out_i at the beams' own positions ``order``."""
    n = sa.shape[0]
    best_t = np.full(n, np.inf)
    best_i = np.full(n, -1, dtype=np.int64)
    rmax2 = rmax * rmax
    rmin2 = rmin * rmin
    for k in range(seg.shape[0]):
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
        if cx * cx + cy * cy > rmax2 * (1.0 + 1e-12):
            continue  # wholly beyond range_max
        if max(ax * ax + ay * ay, bx * bx + by * by) < rmin2 * (1.0 - 1e-12):
            continue  # wholly inside range_min
        cr = ax * by - ay * bx
        dot = ax * bx + ay * by
        if dot <= 0.0 and cr * cr <= 1e-18 * (ax * ax + ay * ay) * (bx * bx + by * by):
            _test_range(0, n, k, ax, ay, ex, ey, dxs, dys, rmin, rmax, best_t, best_i)  # pose on the segment
            continue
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
            _test_range(_lower_bound(sa, lo), _upper_bound(sa, hi), k, ax, ay, ex, ey, dxs, dys, rmin, rmax,
                        best_t, best_i)
        else:  # the interval wraps through +-pi
            _test_range(_lower_bound(sa, lo), n, k, ax, ay, ex, ey, dxs, dys, rmin, rmax, best_t, best_i)
            _test_range(0, _upper_bound(sa, hi - _TWO_PI), k, ax, ay, ex, ey, dxs, dys, rmin, rmax,
                        best_t, best_i)
    for j in range(n):
        o = order[j]
        if best_i[j] >= 0:
            out_r[o] = best_t[j]
        else:
            out_r[o] = rmax
        out_i[o] = best_i[j]


@njit(cache=True)
def _cast_run(seg, x, y, angles, rmin, rmax, out_r, out_i, w):
    """One cast when the beams form a rotated ascending run; False (nothing cast) otherwise."""
    order = np.empty(angles.shape[0], dtype=np.int64)
    if not _wrapped_order(angles, w, order):
        return False
    _cast_sorted(seg, x, y, angles, w, order, rmin, rmax, out_r, out_i)
    return True


@njit(cache=True)
def _cast_many(seg, poses, local_angles, rmin, rmax, out_r, out_i, failed):
    """Scans from every pose (P, 3) at ascending ``local_angles`` (B,) spanning less than a turn: out (P, B).

    A pose whose wrapped beams are not one rotated ascending run (only by rounding) is flagged in ``failed``.
    """
    n = local_angles.shape[0]
    world = np.empty(n)
    w = np.empty(n)
    order = np.empty(n, dtype=np.int64)
    cl = np.cos(local_angles)
    sl = np.sin(local_angles)
    sa = np.empty(n)
    dxs = np.empty(n)
    dys = np.empty(n)
    for p in range(poses.shape[0]):
        for j in range(n):
            world[j] = poses[p, 2] + local_angles[j]
        if not _wrapped_order(world, w, order):
            failed[p] = True
            continue
        c = math.cos(poses[p, 2])
        s = math.sin(poses[p, 2])
        for j in range(n):  # beam directions: the local ones turned by the yaw (no trig per beam)
            o = order[j]
            sa[j] = w[o]
            dxs[j] = c * cl[o] - s * sl[o]
            dys[j] = s * cl[o] + c * sl[o]
        _cast_dirs(seg, poses[p, 0], poses[p, 1], sa, dxs, dys, order, rmin, rmax, out_r[p], out_i[p])


def _check_ranges(range_min: float, range_max: float) -> tuple[float, float]:
    rmin, rmax = float(range_min), float(range_max)
    if not (rmin >= 0.0) or not (rmax >= rmin):
        raise ValueError(f"need 0 <= range_min <= range_max, got {rmin}, {rmax}")
    return rmin, rmax


def _check_finite(what: str, values: np.ndarray) -> None:
    if not np.isfinite(values).all():
        raise ValueError(f"ray casting needs finite {what}, got {values[~np.isfinite(values)][:3]}")


class RayCaster:
    """Ray caster over fixed segments (N, 4) (or a VectorMap), for repeated casts from many poses.

    ``extra`` segments (M, 4) given to a cast (clutter, targets, people that move) are cast against as well;
    their hits are reported as indices N .. N + M - 1.
    """

    def __init__(self, segments):
        self.segments = np.ascontiguousarray(_as_segments(segments))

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
        _check_finite("pose", np.array([x, y], dtype=float))
        _check_finite("angles", angles)
        out_r = np.empty(len(angles))
        out_i = np.empty(len(angles), dtype=np.int64)
        if len(angles):
            w = np.empty(len(angles))
            if not _cast_run(seg, float(x), float(y), angles, rmin, rmax, out_r, out_i, w):
                order = np.argsort(w, kind="stable")  # beams in no particular order: sort them here
                _cast_sorted(seg, float(x), float(y), angles, w, order, rmin, rmax, out_r, out_i)
        return out_r, out_i

    def cast_scans(self, poses, local_angles, range_min: float = 0.0,
                   range_max: float = np.inf, extra=None) -> tuple[np.ndarray, np.ndarray]:
        """Scans from many poses (P, 3: x, y, yaw) at beam angles relative to each yaw: (P, B) ranges, indices.

        Ascending beams spanning less than a turn (any scan) take the batch kernel, whose beam directions are the
        local ones turned by each yaw: equal to cos/sin of the world angles up to rounding (1e-16).
        """
        rmin, rmax = _check_ranges(range_min, range_max)
        seg = self._with(extra)
        poses = np.ascontiguousarray(np.asarray(poses, dtype=np.float64).reshape(-1, 3))
        local = np.ascontiguousarray(np.asarray(local_angles, dtype=np.float64).ravel())
        _check_finite("poses", poses)
        _check_finite("angles", local)
        out_r = np.empty((len(poses), len(local)))
        out_i = np.empty((len(poses), len(local)), dtype=np.int64)
        if not out_r.size:
            return out_r, out_i
        failed = np.ones(len(poses), dtype=bool)
        if np.all(np.diff(local) >= 0) and local[-1] - local[0] < _TWO_PI:
            failed[:] = False
            _cast_many(seg, poses, local, rmin, rmax, out_r, out_i, failed)
        for p in np.nonzero(failed)[0]:  # beams in no particular order: one pose at a time
            x, y, yaw = poses[p]
            out_r[p], out_i[p] = RayCaster(seg).cast(x, y, yaw + local, rmin, rmax)
        return out_r, out_i


def cast_rays(segments: np.ndarray, x: float, y: float, angles: np.ndarray,
              range_min: float = 0.0, range_max: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Cast beams from (x, y) at world ``angles`` against segments (N, 4).

    Returns ``ranges`` (float64; ``range_max`` where nothing is hit within it, and hits closer than
    ``range_min`` are ignored) and ``index`` (int64 segment hit, -1 for none).
    """
    return RayCaster(segments).cast(x, y, angles, range_min, range_max)
