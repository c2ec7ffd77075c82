"""Compiled geometry kernels of the simulator: beams against moving circles, a footprint against segments.

Static geometry (walls, clutter, targets) is cast with live_bt.maps.raycast; people and the other robots
move every step, so they are discs intersected analytically here: a beam p + t d meets the circle
|q - c| = r at t = b - sqrt(b^2 - (|c - p|^2 - r^2)) with b = d . (c - p).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True)
def ray_circles(x, y, angles, circles, range_max, ranges, index):
    """Lower ``ranges`` (in place) where a beam from (x, y) hits a circle (M, 3: cx, cy, r) nearer.

    ``angles`` must be evenly spaced and increasing (a scan, or samples across a silhouette): only the
    beams within a circle's angular half-width are tested. ``index`` gets -2 - m for a beam stopped by
    circle m. Circles containing the origin are ignored.
    """
    n = angles.shape[0]
    if n == 0:
        return
    a0 = angles[0]
    inc = (angles[n - 1] - a0) / (n - 1) if n > 1 else 0.0
    brute = inc <= 0.0  # one beam, or all beams alike: test every beam
    two_pi = 2.0 * math.pi
    full = (not brute) and (angles[n - 1] - a0 + 1.5 * inc) >= two_pi
    for j in range(circles.shape[0]):
        cx, cy, r = circles[j, 0] - x, circles[j, 1] - y, circles[j, 2]
        c2 = cx * cx + cy * cy - r * r
        if c2 <= 0.0:
            continue
        dist = math.sqrt(cx * cx + cy * cy)
        if dist - r > range_max:
            continue
        centre = math.atan2(cy, cx)
        half = math.asin(min(1.0, r / dist))
        # the beams whose angle is within [centre - half, centre + half] (mod 2 pi), by index; a partial
        # scan may meet the circle at its start through the wrap (rel - 2 pi), hence two index windows
        if brute:
            i0, span, m, windows = 1, n, 0, 1
        else:
            rel = (centre - half - a0) % two_pi
            i0 = int(math.ceil(rel / inc))
            span = int(math.floor(2.0 * half / inc)) + 2
            m = int(round(two_pi / inc))
            windows = 1 if full else 2
        for w in range(windows):
            base = i0 - w * m
            for k in range(base - 1, base + span):
                i = k % n if full else k
                if i < 0 or i >= n:
                    continue
                b = math.cos(angles[i]) * cx + math.sin(angles[i]) * cy
                disc = b * b - c2
                if disc < 0.0 or b <= 0.0:
                    continue
                t = b - math.sqrt(disc)
                if t < ranges[i]:
                    ranges[i] = t
                    index[i] = -2 - j


@nb.njit(cache=True)
def scan_points(ranges, angle_min, angle_increment, range_min, reach):
    """Body-frame points (px, py) of the readings in (range_min, reach); NaN and inf never qualify."""
    n = 0
    for i in range(ranges.shape[0]):
        r = ranges[i]
        if r > range_min and r < reach:
            n += 1
    px, py = np.empty(n), np.empty(n)
    k = 0
    for i in range(ranges.shape[0]):
        r = ranges[i]
        if r > range_min and r < reach:
            a = angle_min + angle_increment * i
            px[k], py[k] = r * math.cos(a), r * math.sin(a)
            k += 1
    return px, py


@nb.njit(cache=True)
def nearest_segment(x, y, segments):
    """(distance, index) of the segment (N, 4) nearest to the point; (inf, -1) for no segments."""
    best, bi = np.inf, -1
    for k in range(segments.shape[0]):
        ax, ay, bx, by = segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]
        ex, ey = bx - ax, by - ay
        l2 = ex * ex + ey * ey
        t = 0.0
        if l2 > 0.0:
            t = ((x - ax) * ex + (y - ay) * ey) / l2
            t = min(1.0, max(0.0, t))
        dx, dy = ax + t * ex - x, ay + t * ey - y
        d = dx * dx + dy * dy
        if d < best:
            best, bi = d, k
    return math.sqrt(best), bi


@nb.njit(cache=True)
def finish_scan(ranges, index, normals, uniforms, noise_std, dropout, range_min, range_max_reading, out):
    """Readings of a scan (in place into float32 ``out``): noisy hits clipped to the range limits, inf
    for no return, NaN for dropouts."""
    for i in range(ranges.shape[0]):
        if uniforms[i] < dropout:
            out[i] = np.nan
        elif index[i] == -1:
            out[i] = np.inf
        else:
            r = ranges[i] + noise_std * normals[i]
            out[i] = min(max(r, range_min), range_max_reading)


@nb.njit(cache=True)
def touching(x, y, radius, segments, discs):
    """What a disc of ``radius`` at (x, y) touches: a segment row (>= 0), -2 - k for disc k, or -1."""
    d, i = nearest_segment(x, y, segments)
    if d <= radius:
        return i
    for k in range(discs.shape[0]):
        dx, dy = discs[k, 0] - x, discs[k, 1] - y
        if math.sqrt(dx * dx + dy * dy) <= radius + discs[k, 2]:
            return -2 - k
    return -1


@nb.njit(cache=True)
def sweep_free(qx, qy, dx, dy, hard, soft):
    """How far discs of radius ``hard`` and ``soft`` at the origin move along unit d before touching a point.

    Point q is met at s = q.d - sqrt(rho^2 - (q x d)^2) when |q x d| < rho and q.d > 0; a point already
    inside the disc blocks at s = 0 unless the motion leaves it (q.d <= 0). Returns (s_hard, s_soft).
    """
    s_hard, s_soft = np.inf, np.inf
    h2, o2 = hard * hard, soft * soft
    for i in range(qx.shape[0]):
        a = qx[i] * dx + qy[i] * dy
        if a <= 0.0:
            continue
        cross = qx[i] * dy - qy[i] * dx
        c2 = cross * cross
        if c2 >= o2:
            continue
        s = a - math.sqrt(o2 - c2)
        if s < s_soft:
            s_soft = max(s, 0.0)
        if c2 < h2:
            s = a - math.sqrt(h2 - c2)
            if s < s_hard:
                s_hard = max(s, 0.0)
    return s_hard, s_soft


@nb.njit(cache=True)
def moved_points(px, py, cy, sy, tx, ty):
    """Points (px, py) rotated by (cy, sy) = (cos, sin) of an angle and shifted by (tx, ty)."""
    n = px.shape[0]
    qx, qy = np.empty(n), np.empty(n)
    for i in range(n):
        qx[i] = cy * px[i] - sy * py[i] + tx
        qy[i] = sy * px[i] + cy * py[i] + ty
    return qx, qy


@nb.njit(cache=True)
def with_blind_points(px, py, qx, qy, mid, half, reach):
    """(px, py) followed by the points (qx, qy) nearer than ``reach`` whose bearing lies more than ``half``
    from ``mid`` (outside the lidar's field of view)."""
    two_pi = 2.0 * np.pi
    keep = np.zeros(qx.shape[0], dtype=np.bool_)
    m = 0
    for i in range(qx.shape[0]):
        ang = math.atan2(qy[i], qx[i])
        if abs(np.remainder(ang - mid + np.pi, two_pi) - np.pi) > half and math.hypot(qx[i], qy[i]) < reach:
            keep[i] = True
            m += 1
    n = px.shape[0]
    ox, oy = np.empty(n + m), np.empty(n + m)
    ox[:n], oy[:n] = px, py
    k = n
    for i in range(qx.shape[0]):
        if keep[i]:
            ox[k], oy[k] = qx[i], qy[i]
            k += 1
    return ox, oy


@nb.njit(cache=True)
def best_direction(qx, qy, cos_d, sin_d, ux, uy, v, hard, soft, stop_distance, look, buffer, max_vx, max_vy):
    """The local planner's choice among directions R(delta_k) u (cos_d, sin_d of each delta, straight ahead
    first): (vx, vy, blocked_ahead) of the best-scoring one, (0, 0) when every direction is closed."""
    best, bx, by = 0.0, 0.0, 0.0
    blocked = False
    for k in range(cos_d.shape[0]):
        c, s = cos_d[k], sin_d[k]
        dx, dy = c * ux - s * uy, s * ux + c * uy
        s_hard, s_soft = sweep_free(qx, qy, dx, dy, hard, soft)
        brake = min(1.0, max(0.0, (s_hard - buffer) / stop_distance))
        if k == 0 and brake < 1.0:
            blocked = brake <= 0.0
        limit = min(1.0, max_vx / max(abs(dx) * v, 1e-9), max_vy / max(abs(dy) * v, 1e-9))
        score = brake * limit * c * (0.5 + 0.5 * min(1.0, max(0.0, s_soft / look)))
        if score > best + 1e-9:
            f = brake * limit
            best, bx, by = score, dx * v * f, dy * v * f
    return bx, by, blocked


def circle_ranges(x: float, y: float, angles: np.ndarray, circles: np.ndarray, range_max: float,
                  ranges: np.ndarray, index: np.ndarray) -> None:
    """Python entry of ``ray_circles`` that skips the call when there are no circles."""
    if len(circles):
        ray_circles(float(x), float(y), angles, np.ascontiguousarray(circles, dtype=np.float64), float(range_max),
                    ranges, index)
