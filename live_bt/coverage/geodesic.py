"""Geodesic distances and paths on the inflated planning grid (8-connected, no corner cutting).

Dial's bucket Dijkstra (numba, integer steps 70 / 99 for straight / diagonal) from every viewpoint gives
the distance matrix the router needs and the predecessor trees that turn a route into a path; no path
ever crosses a blocked cell. A many-source variant with start potentials (scipy.sparse.csgraph) serves
the oracle. Many sources on one graph is why this is not NavGrid.distance_field (one source at a time).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .los import shortcut_path


class GeodesicGraph:
    """The free cells of ``mask`` as graph nodes; edges to the 8 neighbours (diagonals only round free corners)."""

    def __init__(self, mask: np.ndarray, resolution: float):
        self.mask = np.asarray(mask, dtype=bool)
        self.resolution = float(resolution)
        h, w = self.mask.shape
        self.node_of = np.full((h, w), -1, dtype=np.int64)
        rows, cols = np.nonzero(self.mask)
        self.node_of[rows, cols] = np.arange(len(rows))
        self.rows, self.cols = rows, cols
        self.n = len(rows)
        self._edges = None
        self._labels = None
        self._moves: np.ndarray | None = None

    def edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(source, target, length m) of every directed edge, built on first use (the oracle's Dijkstra)."""
        if self._edges is None:
            src, dst, wt = [], [], []
            m = self.mask
            for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
                r0, c0 = np.nonzero(_shifted_pair(m, dr, dc))
                r0, c0 = r0 + max(0, -dr), c0 + max(0, -dc)
                if dr and dc:  # a diagonal step needs both orthogonal neighbours free (no corner cutting)
                    ok = m[r0 + dr, c0] & m[r0, c0 + dc]
                    r0, c0 = r0[ok], c0[ok]
                u, v = self.node_of[r0, c0], self.node_of[r0 + dr, c0 + dc]
                step = self.resolution * (math.sqrt(2.0) if dr and dc else 1.0)
                src += [u, v]
                dst += [v, u]
                wt += [np.full(2 * len(u), step)]
            self._edges = (np.concatenate(src), np.concatenate(dst), np.concatenate(wt))
        return self._edges

    def components(self) -> np.ndarray:
        """Connected-component label of every node."""
        if self._labels is None:  # 4-connected labels equal the graph's: a diagonal step needs both sides free
            lab, _ = ndimage.label(self.mask)
            self._labels = lab[self.rows, self.cols]
        return self._labels

    def nodes_at(self, rows, cols) -> np.ndarray:
        """Node ids of cells (-1 where the cell is not a node)."""
        return self.node_of[np.asarray(rows), np.asarray(cols)]

    def distances(self, sources, targets=None) -> tuple[np.ndarray, list[np.ndarray]]:
        """Distances (S, T) in metres (inf unreachable) from each source node to each target node (default
        all nodes), and each source's predecessor tree over flat cell indices (see ``tree_path``), complete
        on the shortest paths to the targets (a search stops once it has settled every target)."""
        sources = np.asarray(sources, dtype=np.int64).reshape(-1)
        targets = np.arange(self.n) if targets is None else np.asarray(targets, dtype=np.int64).reshape(-1)
        if self._moves is None:
            h, w = self.mask.shape
            padded = np.zeros((h + 2, w + 2), dtype=np.bool_)   # a blocked border: no bounds checks in the search
            padded[1:-1, 1:-1] = self.mask
            self._moves = _moves(padded.ravel(), w + 2)
        di, preds = _dial_many(self._moves, self.mask.shape[1] + 2, self._padded_flat(sources),
                               self._padded_flat(targets))
        d = np.where(di >= 0, di * (self.resolution / _UNIT), np.inf)
        return d, list(preds)

    def _padded_flat(self, nodes: np.ndarray) -> np.ndarray:
        return ((self.rows[nodes] + 1) * (self.mask.shape[1] + 2) + self.cols[nodes] + 1).astype(np.int64)

    def tree_path(self, tree: np.ndarray, target: int) -> np.ndarray:
        """Cells (K, 2) rows/cols from a tree's root to node ``target`` (a predecessor tree of ``distances``)."""
        w = self.mask.shape[1] + 2
        cur = int(self._padded_flat(np.array([target]))[0])
        out = [cur]
        while tree[cur] >= 0:
            cur = int(tree[cur])
            out.append(cur)
        out.reverse()
        return np.stack(np.divmod(np.array(out, dtype=np.int64), w), axis=1) - 1

    def distances_from_potential(self, nodes, potentials) -> tuple[np.ndarray, np.ndarray]:
        """min_u (potential_u + d(u, v)) for every node v, with the argmin u's tree as predecessors.

        Dijkstra from a virtual source joined to each ``nodes[i]`` by an edge of ``potentials[i]``;
        predecessors equal to ``self.n`` mark the virtual source.
        """
        nodes = np.asarray(nodes, dtype=np.int64)
        pot = np.asarray(potentials, dtype=float)
        ok = np.isfinite(pot)
        nodes, pot = nodes[ok], pot[ok]
        src, dst, wt = self.edges()
        vs = np.full(len(nodes), self.n, dtype=np.int64)
        aug = csr_matrix((np.concatenate([wt, pot + 1e-9]), (np.concatenate([src, vs]), np.concatenate([dst, nodes]))),
                         shape=(self.n + 1, self.n + 1))
        d, p = dijkstra(aug, directed=True, indices=self.n, return_predecessors=True)
        return d[: self.n], p[: self.n]

    def path_nodes(self, pred_row: np.ndarray, target: int) -> list[int]:
        """Nodes from the tree's root to ``target`` following a node predecessor row (the virtual source of
        ``distances_from_potential`` left out)."""
        out = [int(target)]
        cur = int(target)
        while True:
            nxt = int(pred_row[cur])
            if nxt < 0:
                break
            out.append(nxt)
            cur = nxt
            if nxt >= self.n:
                out.pop()
                break
        out.reverse()
        return out

    def node_rc(self, nodes) -> tuple[np.ndarray, np.ndarray]:
        nodes = np.asarray(nodes, dtype=np.int64)
        return self.rows[nodes], self.cols[nodes]

    def smooth(self, rc_path: np.ndarray) -> np.ndarray:
        """Shorten a cell path (K, 2 rows/cols) by line-of-sight shortcuts on the inflated mask."""
        return shortcut_path(self.mask, rc_path)


def _shifted_pair(m: np.ndarray, dr: int, dc: int) -> np.ndarray:
    """Mask of cells (r, c) (offset by the shift's negative part) with m[r, c] and m[r + dr, c + dc] both set."""
    h, w = m.shape
    r0, r1 = max(0, -dr), h - max(0, dr)
    c0, c1 = max(0, -dc), w - max(0, dc)
    return m[r0:r1, c0:c1] & m[r0 + dr:r1 + dr, c0 + dc:c1 + dc]


_UNIT = 70   # one cell step in integer distance units; a diagonal is 99 (99 / 70 = 1.41429)
_DIAG = 99
_NB = 100    # bucket ring size: more than the largest edge weight
_DR = (-1, -1, -1, 0, 0, 1, 1, 1)  # the 8 neighbours, in the order they are relaxed
_DC = (-1, 0, 1, -1, 1, -1, 0, 1)


@numba.njit(cache=True)
def _moves(mask, w):
    """Per flat cell of ``mask`` (rows of ``w`` cells, its border blocked): bit k set when the step to
    neighbour k (_DR[k], _DC[k]) is allowed (to a free cell, a diagonal only round two free sides)."""
    n = mask.shape[0]
    out = np.zeros(n, dtype=np.uint8)
    for u in range(w, n - w):
        if not mask[u]:
            continue
        b = 0
        for k in range(8):
            dr, dc = _DR[k], _DC[k]
            if not mask[u + dr * w + dc]:
                continue
            if dr != 0 and dc != 0 and not (mask[u + dr * w] and mask[u + dc]):
                continue
            b |= 1 << k
        out[u] = b
    return out


@numba.njit(cache=True)
def _dial_many(moves, w, sources, targets):
    """Dial's bucket Dijkstra on the 8-connected grid whose allowed steps are ``moves`` (``_moves``: flat,
    rows of ``w`` cells) from each flat cell ``sources[i]``.

    Returns integer distances (S, T) to the flat cells ``targets`` (-1 unreachable) and flat predecessor
    trees (S, cells; -1 at the root and where unreached). Entry buffers are shared by all sources; an entry
    in the bucket being emptied was pushed at the bucket's distance (the ring is longer than any step), so
    it is stale when its node's distance is less. A search stops when every target is settled: what it has
    not settled lies on no shortest path to a target.
    """
    n = moves.shape[0]
    s_count = sources.shape[0]
    inf = np.int32(2 ** 31 - 1)
    out = np.full((s_count, targets.shape[0]), -1, dtype=np.int64)
    preds = np.full((s_count, n), -1, dtype=np.int32)
    dist = np.empty(n, dtype=np.int32)
    cap = 8 * n + 16
    e_node = np.empty(cap, dtype=np.int32)
    e_next = np.empty(cap, dtype=np.int32)
    head = np.empty(_NB, dtype=np.int32)
    off = np.empty(8, dtype=np.int64)
    step = np.empty(8, dtype=np.int32)
    for k in range(8):
        off[k] = _DR[k] * w + _DC[k]
        step[k] = _DIAG if (_DR[k] != 0 and _DC[k] != 0) else _UNIT
    is_target = np.zeros(n, dtype=np.bool_)
    for t in range(targets.shape[0]):
        is_target[targets[t]] = True
    n_targets = 0
    for i in range(n):
        if is_target[i] and moves[i] != 0:
            n_targets += 1
    for s in range(s_count):
        pred = preds[s]
        dist[:] = inf
        head[:] = -1
        src = sources[s]
        dist[src] = 0
        e_node[0] = src
        e_next[0] = -1
        head[0] = 0
        used = 1
        cur = 0
        empty_run = 0
        left = n_targets
        while empty_run < _NB and left > 0:
            b = cur % _NB
            e = head[b]
            if e == -1:
                empty_run += 1
                cur += 1
                continue
            empty_run = 0
            head[b] = e_next[e]
            u = e_node[e]
            if dist[u] != cur:
                continue
            if is_target[u]:
                left -= 1
            m = moves[u]
            for k in range(8):
                if m & (1 << k):
                    v = u + off[k]
                    nd = cur + step[k]
                    if nd < dist[v]:
                        dist[v] = nd
                        pred[v] = u
                        if used < cap:
                            bb = nd % _NB
                            e_node[used] = v
                            e_next[used] = head[bb]
                            head[bb] = used
                            used += 1
        for t in range(targets.shape[0]):
            d = dist[targets[t]]
            if d < inf:
                out[s, t] = d
    return out, preds
