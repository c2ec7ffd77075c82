"""Weighted greedy set cover (Chvatal): repeatedly take the set with the most new cells per unit cost.

Lazy evaluation keeps it fast: a set's gain only falls as cells get covered, so a stale heap entry is
re-scored and pushed back until the top entry is current (numba kernel on the sets in CSR form).
A final pass drops sets made redundant by later choices.
"""

from __future__ import annotations

import numba
import numpy as np


def greedy_set_cover(sets, universe: np.ndarray, costs: np.ndarray | None = None,
                     goal: float = 1.0, min_gain: int = 1) -> list[int]:
    """Indices of chosen sets covering at least ``goal`` of the coverable part of ``universe``.

    ``sets`` hold flat cell indices: a list of arrays, or the pair (indptr, indices) of all sets in CSR form
    (what the line-of-sight kernels give, without splitting them); ``universe`` is a flat bool mask of cells
    to cover. Sets adding fewer than ``min_gain`` new cells are never taken.
    """
    need = np.asarray(universe, dtype=bool).copy()
    if isinstance(sets, tuple):
        indptr, indices = np.asarray(sets[0], dtype=np.int64), np.asarray(sets[1])
    else:
        lens = np.array([len(s) for s in sets], dtype=np.int64)
        indptr = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)
        indices = np.concatenate(sets) if indptr[-1] else np.zeros(0, np.int64)
    m = len(indptr) - 1
    costs = np.ones(m) if costs is None else np.asarray(costs, dtype=np.float64)
    if m <= 0:
        return []
    indptr, indices, total = _still_needed(indptr, indices, need)
    if total == 0:
        return []
    stop_at = total - int(np.floor((1.0 - goal) * total + 1e-9))
    chosen = _lazy_greedy(indptr, indices, costs, need, stop_at, min_gain)
    return _drop_redundant(indptr, indices, list(chosen), need.size)


@numba.njit(cache=True)
def _still_needed(indptr, indices, need):
    """The sets cut to the cells still to cover (only those matter), and how many cells some set covers."""
    m = indptr.shape[0] - 1
    out_ptr = np.zeros(m + 1, dtype=np.int64)
    out = np.empty(indptr[m] - indptr[0], dtype=np.int64)
    coverable = np.zeros(need.shape[0], dtype=np.bool_)
    k = 0
    total = 0
    for i in range(m):
        for p in range(indptr[i], indptr[i + 1]):
            c = indices[p]
            if need[c]:
                out[k] = c
                k += 1
                if not coverable[c]:
                    coverable[c] = True
                    total += 1
        out_ptr[i + 1] = k
    return out_ptr, out[:k], total


@numba.njit(cache=True)
def _lazy_greedy(indptr, indices, costs, need, stop_at, min_gain):
    m = len(indptr) - 1
    # binary max-heap of (score, set) as two arrays
    score = np.empty(m, dtype=np.float64)
    item = np.empty(m, dtype=np.int64)
    size = 0
    for i in range(m):
        g = indptr[i + 1] - indptr[i]
        if g > 0:
            score[size] = g / costs[i]
            item[size] = i
            size += 1
    for k in range(size // 2 - 1, -1, -1):
        _sift_down(score, item, k, size)
    chosen = []
    covered = 0
    while size > 0 and covered < stop_at:
        i = item[0]
        size -= 1
        score[0] = score[size]
        item[0] = item[size]
        _sift_down(score, item, 0, size)
        gain = 0
        for p in range(indptr[i], indptr[i + 1]):
            if need[indices[p]]:
                gain += 1
        if gain < min_gain:
            continue
        s = gain / costs[i]
        if size > 0 and s < score[0] - 1e-12:
            score[size] = s
            item[size] = i
            size += 1
            _sift_up(score, item, size - 1)
            continue
        chosen.append(i)
        for p in range(indptr[i], indptr[i + 1]):
            need[indices[p]] = False
        covered += gain
    return chosen


@numba.njit(cache=True)
def _sift_down(score, item, k, size):
    while True:
        a = 2 * k + 1
        if a >= size:
            return
        b = a + 1
        if b < size and score[b] > score[a]:
            a = b
        if score[a] <= score[k]:
            return
        score[a], score[k] = score[k], score[a]
        item[a], item[k] = item[k], item[a]
        k = a


@numba.njit(cache=True)
def _sift_up(score, item, k):
    while k > 0:
        p = (k - 1) // 2
        if score[p] >= score[k]:
            return
        score[p], score[k] = score[k], score[p]
        item[p], item[k] = item[k], item[p]
        k = p


def _drop_redundant(indptr, indices, chosen: list[int], n: int) -> list[int]:
    """Remove chosen sets (latest first) whose every cell another chosen set also covers."""
    count = np.zeros(n, dtype=np.int64)
    for i in chosen:
        count[indices[indptr[i]:indptr[i + 1]]] += 1  # cells within one set are distinct
    keep = []
    for i in reversed(chosen):
        cells = indices[indptr[i]:indptr[i + 1]]
        if len(cells) and np.all(count[cells] > 1):
            count[cells] -= 1
        else:
            keep.append(i)
    keep.reverse()
    return keep
