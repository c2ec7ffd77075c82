"""Line-of-sight kernels on the planning grid (numba): visible cells from sensor positions, path shortcuts.

A ray marches in half-cell steps from the sensor and stops at the first blocked cell, so a cell behind a
wall is never seen; enough rays are cast that every cell on the range circle is crossed by one.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _keep(stamp, out, s, idx, k, cap):
    """Keep cell ``idx`` for sensor ``s`` once (``stamp`` marks the cells kept, at most ``cap``): the new count."""
    if stamp[idx] != s:
        stamp[idx] = s
        if k < cap:
            out[s, k] = idx
            return k + 1
    return k


@numba.njit(cache=True)
def _visible_kernel(blocked, sensors, radius, n_rays, cap):
    h, w = blocked.shape
    n = sensors.shape[0]
    out = np.empty((n, cap), dtype=np.int32)
    counts = np.zeros(n, dtype=np.int64)
    stamp = np.full(h * w, -1, dtype=np.int64)
    steps = int(radius * 2.0) + 1
    for s in range(n):
        r0 = sensors[s, 0]
        c0 = sensors[s, 1]
        k = 0
        for a in range(n_rays):
            th = 2.0 * math.pi * a / n_rays
            dr = math.sin(th) * 0.5
            dc = math.cos(th) * 0.5
            for i in range(steps + 1):
                rr = r0 + dr * i
                cc = c0 + dc * i
                ri = int(math.floor(rr))
                ci = int(math.floor(cc))
                if ri < 0 or ri >= h or ci < 0 or ci >= w:
                    break
                if blocked[ri, ci]:
                    break
                if (rr - r0) ** 2 + (cc - c0) ** 2 > radius * radius:
                    break
                k = _keep(stamp, out, s, ri * w + ci, k, cap)
        counts[s] = k
    return out, counts


def visible_cells(blocked: np.ndarray, sensors_rc: np.ndarray, radius_cells: float) -> list[np.ndarray]:
    """Flat indices (row * W + col) of the cells in line of sight within ``radius_cells`` of each sensor.

    ``sensors_rc`` (N, 2) are continuous (row, col) positions (cell centres are at +0.5).
    """
    sensors = np.ascontiguousarray(np.asarray(sensors_rc, dtype=np.float64).reshape(-1, 2))
    radius = float(radius_cells)
    n_rays = max(16, int(math.ceil(2.0 * math.pi * (radius + 1.0) * 1.5)))
    cap = int(math.pi * (radius + 2.0) ** 2) + 8
    out, counts = _visible_kernel(np.ascontiguousarray(blocked, dtype=np.bool_), sensors, radius, n_rays, cap)
    return [out[i, : counts[i]].copy() for i in range(len(sensors))]


@numba.njit(cache=True)
def _near_integer(v):
    """True when ``v`` is within 1e-9 of an integer: where floor() may round differently once a sensor's
    coordinate is added (its last bits), so the kernel marches that step as the plain ray march does."""
    return abs(v - math.floor(v + 0.5)) < 1e-9


@numba.njit(cache=True, inline="always")
def _add_step(dr_out, dc_out, fr_out, fc_out, exact, m, first, fr, fc, ex):
    """Append a fan's step at float offset (fr, fc) from a cell centre, unless it is not ``ex`` and its cell
    repeats the ray's step before (from index ``first``): the fan's new length."""
    ri = int(math.floor(0.5 + fr))
    ci = int(math.floor(0.5 + fc))
    if not ex and m > first and not exact[m - 1] and dr_out[m - 1] == ri and dc_out[m - 1] == ci:
        return m
    dr_out[m] = ri
    dc_out[m] = ci
    fr_out[m] = fr
    fc_out[m] = fc
    exact[m] = ex
    return m + 1


@numba.njit(cache=True)
def _disc_fan(radius, n_rays):
    """The steps every ray of the range disc marches through, as offsets from a sensor at a cell centre, rays
    in order; ray ``a`` is entries ``ptr[a]`` to ``ptr[a + 1]``. A step whose cell repeats the one before is
    left out (it tests the same). A step on the range circle or on a cell border within rounding keeps its
    float offsets (fr, fc) and is marked ``exact``: the kernel tests it from the sensor's own coordinates."""
    steps = int(radius * 2.0) + 1
    size = n_rays * (steps + 1)
    dr_out = np.empty(size, dtype=np.int64)
    dc_out = np.empty(size, dtype=np.int64)
    fr_out = np.empty(size)
    fc_out = np.empty(size)
    exact = np.empty(size, dtype=np.bool_)
    ptr = np.empty(n_rays + 1, dtype=np.int64)
    r2 = radius * radius
    tol = 1e-6 * max(1.0, r2)
    m = 0
    for a in range(n_rays):
        ptr[a] = m
        th = 2.0 * math.pi * a / n_rays
        dr = math.sin(th) * 0.5
        dc = math.cos(th) * 0.5
        first = m
        for i in range(steps + 1):
            fr = dr * i
            fc = dc * i
            d2 = fr * fr + fc * fc
            if d2 > r2 + tol:
                break
            ex = d2 >= r2 - tol or _near_integer(0.5 + fr) or _near_integer(0.5 + fc)
            m = _add_step(dr_out, dc_out, fr_out, fc_out, exact, m, first, fr, fc, ex)
    ptr[n_rays] = m
    return dr_out[:m], dc_out[:m], fr_out[:m], fc_out[:m], exact[:m], ptr


@numba.njit(cache=True)
def _disc_kernel(blocked, cells, dr, dc, fr, fc, exact, ptr, radius, cap):
    """visible_cells_at_centres' kernel: the shared disc fan walked from each sensor cell."""
    h, w = blocked.shape
    n = cells.shape[0]
    n_rays = ptr.shape[0] - 1
    out = np.empty((n, cap), dtype=np.int32)
    counts = np.zeros(n, dtype=np.int64)
    stamp = np.full(h * w, -1, dtype=np.int64)
    for s in range(n):
        r0 = cells[s, 0]
        c0 = cells[s, 1]
        rs = r0 + 0.5
        cs = c0 + 0.5
        k = 0
        for a in range(n_rays):
            for e in range(ptr[a], ptr[a + 1]):
                if exact[e]:
                    rr = rs + fr[e]
                    cc = cs + fc[e]
                    ri = int(math.floor(rr))
                    ci = int(math.floor(cc))
                else:
                    ri = r0 + dr[e]
                    ci = c0 + dc[e]
                if ri < 0 or ri >= h or ci < 0 or ci >= w or blocked[ri, ci]:
                    break
                if exact[e] and (rr - rs) ** 2 + (cc - cs) ** 2 > radius * radius:
                    break
                k = _keep(stamp, out, s, ri * w + ci, k, cap)
        counts[s] = k
    return out, counts


def visible_cells_at_centres(blocked: np.ndarray, cells_rc: np.ndarray, radius_cells: float) -> list[np.ndarray]:
    """``visible_cells`` of sensors at the centres of the cells ``cells_rc`` (N, 2 integer row, col), the same
    cells in the same order, from one fan of ray steps that every sensor shares."""
    cells = np.ascontiguousarray(np.asarray(cells_rc, dtype=np.int64).reshape(-1, 2))
    radius = float(radius_cells)
    n_rays = max(16, int(math.ceil(2.0 * math.pi * (radius + 1.0) * 1.5)))
    cap = int(math.pi * (radius + 2.0) ** 2) + 8
    dr, dc, fr, fc, exact, ptr = _disc_fan(radius, n_rays)
    out, counts = _disc_kernel(np.ascontiguousarray(blocked, dtype=np.bool_), cells, dr, dc, fr, fc, exact, ptr,
                               radius, cap)
    return [out[i, : counts[i]].copy() for i in range(len(cells))]


@numba.njit(cache=True)
def _segment_free(mask, r0, c0, r1, c1):
    n = int(max(abs(r1 - r0), abs(c1 - c0)) * 3.0) + 1
    for i in range(n + 1):
        t = i / n
        ri = int(math.floor(r0 + (r1 - r0) * t + 0.5))
        ci = int(math.floor(c0 + (c1 - c0) * t + 0.5))
        if not mask[ri, ci]:
            return False
    return True


@numba.njit(cache=True)
def _shortcut_kernel(mask, rc):
    n = rc.shape[0]
    keep = np.zeros(n, dtype=np.bool_)
    keep[0] = True
    i = 0
    while i < n - 1:
        j = i + 1
        while j + 1 < n and _segment_free(mask, rc[i, 0], rc[i, 1], rc[j + 1, 0], rc[j + 1, 1]):
            j += 1
        keep[j] = True
        i = j
    return keep


def shortcut_path(mask: np.ndarray, rc_path: np.ndarray) -> np.ndarray:
    """Greedy string pulling (integer cell path): from each kept cell, jump to the farthest cell still in sight."""
    rc = np.asarray(rc_path, dtype=np.float64).reshape(-1, 2)
    if len(rc) <= 2:
        return rc
    keep = _shortcut_kernel(np.ascontiguousarray(mask, dtype=np.bool_), rc)
    return rc[keep]


@numba.njit(cache=True)
def _in_triangle(yr, xc, ch, sh, depth, tan_half):
    """Whether a cell centre (``yr``, ``xc`` cells from the sensor) lies inside the camera triangle."""
    along = xc * ch + yr * sh
    lat = -xc * sh + yr * ch
    return along <= depth and abs(lat) <= along * tan_half + 1e-9


@numba.njit(cache=True)
def _sector_fan(headings, half, depth, n_rays):
    """The steps every ray of each heading's triangle marches through, as offsets from a sensor at a cell
    centre (dr, dc, inside the triangle), rays in order; ``ptr[k, a]`` is where ray ``a`` of heading ``k``
    starts. A step whose cell repeats the one before is left out (it tests the same); a step on a cell border
    within rounding keeps its float offsets (fr, fc) and is marked ``exact`` (see _disc_fan)."""
    k_count = headings.shape[0]
    max_t = depth / math.cos(half)
    tan_half = math.tan(half)
    steps = int(max_t * 2.0) + 1
    size = k_count * n_rays * (steps + 1)
    dr_out = np.empty(size, dtype=np.int64)
    dc_out = np.empty(size, dtype=np.int64)
    fr_out = np.empty(size)
    fc_out = np.empty(size)
    inside = np.empty(size, dtype=np.bool_)
    exact = np.empty(size, dtype=np.bool_)
    ptr = np.empty((k_count, n_rays + 1), dtype=np.int64)
    m = 0
    for kk in range(k_count):
        ch = math.cos(headings[kk])
        sh = math.sin(headings[kk])
        for a in range(n_rays):
            ptr[kk, a] = m
            off = -half + 2.0 * half * a / (n_rays - 1)
            th = headings[kk] + off
            reach = depth / math.cos(off)  # the ray ends on the triangle's far edge
            dr = math.sin(th) * 0.5
            dc = math.cos(th) * 0.5
            first = m
            for i in range(steps + 1):
                if 0.5 * i > reach:
                    break
                fr = dr * i
                fc = dc * i
                ex = _near_integer(0.5 + fr) or _near_integer(0.5 + fc)
                added = _add_step(dr_out, dc_out, fr_out, fc_out, exact, m, first, fr, fc, ex)
                if added > m:   # only cells whose centre is inside count
                    inside[m] = _in_triangle(dr_out[m], dc_out[m], ch, sh, depth, tan_half)
                m = added
        ptr[kk, n_rays] = m
    return dr_out[:m], dc_out[:m], fr_out[:m], fc_out[:m], exact[:m], inside[:m], ptr


@numba.njit(cache=True)
def _sector_kernel(blocked, cells, headings, half, depth, dr, dc, fr, fc, exact, inside, ptr, cap):
    """Flat cells seen in each (sensor cell, heading) triangle, walking the shared fan from each sensor."""
    h, w = blocked.shape
    n = cells.shape[0]
    k_count = ptr.shape[0]
    n_rays = ptr.shape[1] - 1
    tan_half = math.tan(half)
    counts = np.zeros(n * k_count, dtype=np.int64)
    out = np.empty((n * k_count, cap), dtype=np.int32)
    stamp = np.full(h * w, -1, dtype=np.int64)
    for s in range(n):
        r0 = cells[s, 0]
        c0 = cells[s, 1]
        for kk in range(k_count):
            sid = s * k_count + kk
            k = 0
            for a in range(n_rays):
                for e in range(ptr[kk, a], ptr[kk, a + 1]):
                    if exact[e]:
                        ri = int(math.floor(r0 + 0.5 + fr[e]))
                        ci = int(math.floor(c0 + 0.5 + fc[e]))
                        ok = _in_triangle(ri - r0, ci - c0, math.cos(headings[kk]), math.sin(headings[kk]), depth,
                                          tan_half)
                    else:
                        ri = r0 + dr[e]
                        ci = c0 + dc[e]
                        ok = inside[e]
                    if ri < 0 or ri >= h or ci < 0 or ci >= w or blocked[ri, ci]:
                        break
                    if ok:
                        idx = ri * w + ci
                        if stamp[idx] != sid:
                            stamp[idx] = sid
                            if k < cap:
                                out[sid, k] = idx
                                k += 1
            counts[sid] = k
    return out, counts


def visible_sector_cells(blocked: np.ndarray, cells_rc: np.ndarray, headings: np.ndarray, hfov: float,
                         depth_cells: float) -> tuple[np.ndarray, np.ndarray]:
    """Cells in line of sight inside the camera triangle (apex angle ``hfov``, depth ``depth_cells`` along
    the heading) of every (sensor, heading) pair, the sensors at the centres of ``cells_rc`` (N, 2 integer
    row, col), sensor-major (set = sensor * len(headings) + k), as the CSR pair (indptr, indices). Rays march
    in half-cell steps (as ``visible_cells``'s), ``n_rays`` of them spread evenly over the apex angle."""
    cells = np.ascontiguousarray(np.asarray(cells_rc, dtype=np.int64).reshape(-1, 2))
    heads = np.ascontiguousarray(np.asarray(headings, dtype=np.float64).reshape(-1))
    half = 0.5 * float(hfov)
    depth = float(depth_cells)
    side = depth / math.cos(half)
    n_rays = max(8, int(math.ceil(2.0 * half * (side + 1.0) * 1.5)))
    cap = int(depth * depth * math.tan(half) * 1.3) + int(4 * depth) + 16
    dr, dc, fr, fc, exact, inside, ptr = _sector_fan(heads, half, depth, n_rays)
    out, counts = _sector_kernel(np.ascontiguousarray(blocked, dtype=np.bool_), cells, heads, half, depth, dr, dc,
                                 fr, fc, exact, inside, ptr, cap)
    return _csr(out, counts)


def split_sets(sets: tuple[np.ndarray, np.ndarray]) -> list[np.ndarray]:
    """The sets of a CSR pair (indptr, indices) as a list of arrays."""
    indptr, indices = sets
    return [indices[indptr[i]:indptr[i + 1]] for i in range(len(indptr) - 1)]


@numba.njit(cache=True)
def _csr(out, counts):
    """A kernel's padded rows (sets, cap) with their lengths as the pair (indptr, indices), row by row."""
    m = counts.shape[0]
    indptr = np.zeros(m + 1, dtype=np.int64)
    for i in range(m):
        indptr[i + 1] = indptr[i] + counts[i]
    indices = np.empty(indptr[m], dtype=out.dtype)
    for i in range(m):
        indices[indptr[i]:indptr[i + 1]] = out[i, : counts[i]]
    return indptr, indices


@numba.njit(cache=True)
def _polygon_kernel(blocked, sensors, polys, n_rays):
    """Cells whose centre lies in each convex polygon (CCW, in (col, row) cell units) and in sight of its sensor."""
    h, w = blocked.shape
    n = sensors.shape[0]
    k_count = polys.shape[1]
    reach = 0.0
    for s in range(n):
        for k in range(k_count):
            d = math.hypot(polys[s, k, 0] - sensors[s, 1], polys[s, k, 1] - sensors[s, 0])
            reach = max(reach, d)
    cap = int(math.pi * (reach + 2.0) ** 2) + 16
    out = np.empty((n, cap), dtype=np.int32)
    counts = np.zeros(n, dtype=np.int64)
    stamp = np.full(h * w, -1, dtype=np.int64)
    nx = np.empty(k_count)
    ny = np.empty(k_count)
    off = np.empty(k_count)
    for s in range(n):
        y0 = sensors[s, 0]
        x0 = sensors[s, 1]
        for k in range(k_count):  # inside <=> nx*x + ny*y <= off for every edge (outward normals)
            ax, ay = polys[s, k, 0], polys[s, k, 1]
            bx, by = polys[s, (k + 1) % k_count, 0], polys[s, (k + 1) % k_count, 1]
            nx[k] = by - ay
            ny[k] = -(bx - ax)
            off[k] = nx[k] * ax + ny[k] * ay
        m = 0
        for a in range(n_rays):
            th = 2.0 * math.pi * a / n_rays
            dx = math.cos(th)
            dy = math.sin(th)
            t_max = 1e18
            for k in range(k_count):
                den = nx[k] * dx + ny[k] * dy
                if den > 1e-12:
                    t_max = min(t_max, (off[k] - nx[k] * x0 - ny[k] * y0) / den)
            if t_max <= 0.0 or t_max > 1e17:
                continue
            steps = int((t_max + 1.0) * 2.0) + 1
            for i in range(steps + 1):
                xx = x0 + dx * 0.5 * i
                yy = y0 + dy * 0.5 * i
                ci = int(math.floor(xx))
                ri = int(math.floor(yy))
                if ri < 0 or ri >= h or ci < 0 or ci >= w or blocked[ri, ci]:
                    break
                idx = ri * w + ci
                if stamp[idx] == s:
                    continue
                cx = ci + 0.5
                cy = ri + 0.5
                inside = True
                for k in range(k_count):
                    if nx[k] * cx + ny[k] * cy > off[k] + 1e-9:
                        inside = False
                        break
                if inside:
                    stamp[idx] = s
                    if m < cap:
                        out[s, m] = idx
                        m += 1
        counts[s] = m
    return out, counts


def polygon_cells(blocked: np.ndarray, sensors_rc: np.ndarray, polygons_xy_cells: np.ndarray) -> list[np.ndarray]:
    """Flat indices of the cells whose centres are inside each convex CCW polygon (N, K, 2 as (col, row)
    cell coordinates) and in line of sight of its sensor (N, 2 as (row, col))."""
    sensors = np.ascontiguousarray(np.asarray(sensors_rc, dtype=np.float64).reshape(-1, 2))
    polys = np.ascontiguousarray(np.asarray(polygons_xy_cells, dtype=np.float64))
    if len(sensors) == 0:
        return []
    reach = float(np.max(np.hypot(polys[..., 0] - sensors[:, None, 1], polys[..., 1] - sensors[:, None, 0])))
    n_rays = max(16, int(math.ceil(2.0 * math.pi * (reach + 1.0) * 1.5)))
    out, counts = _polygon_kernel(np.ascontiguousarray(blocked, dtype=np.bool_), sensors, polys, n_rays)
    return [out[i, : counts[i]].copy() for i in range(len(sensors))]
