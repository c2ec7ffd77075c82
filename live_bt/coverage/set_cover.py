"""Weighted greedy set cover (Chvatal): repeatedly take the set with the most new cells per unit cost.

Lazy evaluation keeps it fast: a set's gain only falls as cells get covered, so a stale heap entry is
re-scored and pushed back until the top entry is current. A final pass drops sets made redundant.
"""

from __future__ import annotations

import heapq

import numpy as np


def greedy_set_cover(sets: list[np.ndarray], universe: np.ndarray, costs: np.ndarray | None = None,
                     goal: float = 1.0, min_gain: int = 1) -> list[int]:
    """Indices of chosen sets covering at least ``goal`` of the coverable part of ``universe``.

    ``sets`` hold flat cell indices; ``universe`` is a flat bool mask of cells to cover. Sets adding fewer
    than ``min_gain`` new cells are never taken.
    """
    need = np.asarray(universe, dtype=bool).copy()
    costs = np.ones(len(sets)) if costs is None else np.asarray(costs, dtype=float)
    sets = [s[need[s]] for s in sets]
    coverable = np.zeros_like(need)
    for s in sets:
        coverable[s] = True
    coverable &= need
    total = int(coverable.sum())
    if total == 0:
        return []
    stop_at = total - int(np.floor((1.0 - goal) * total + 1e-9))
    heap = [(-len(s) / costs[i], i) for i, s in enumerate(sets) if len(s)]
    heapq.heapify(heap)
    chosen: list[int] = []
    covered = 0
    while heap and covered < stop_at:
        neg, i = heapq.heappop(heap)
        gain = int(need[sets[i]].sum())
        if gain < min_gain:
            continue
        score = gain / costs[i]
        if heap and score < -heap[0][0] - 1e-12:
            heapq.heappush(heap, (-score, i))
            continue
        chosen.append(i)
        need[sets[i]] = False
        covered += gain
    return _drop_redundant(sets, chosen, coverable.size)


def _drop_redundant(sets: list[np.ndarray], chosen: list[int], n: int) -> list[int]:
    """Remove chosen sets (latest first) whose every cell another chosen set also covers."""
    count = np.zeros(n, dtype=np.int64)
    for i in chosen:
        count[sets[i]] += 1  # cells within one set are distinct
    keep = []
    for i in reversed(chosen):
        if len(sets[i]) and np.all(count[sets[i]] > 1):
            count[sets[i]] -= 1
        else:
            keep.append(i)
    keep.reverse()
    return keep
