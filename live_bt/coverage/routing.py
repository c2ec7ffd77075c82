"""Split and order viewpoints among robots to minimise the makespan max_i(length_i / speed_i).

Two ways, both on OR-Tools routing:
- ``vrp``: one vehicle per robot, rooted at its start, open routes (every route ends at a free dummy node),
  arc cost = travel time on that robot's geodesic distances, and a time dimension whose global span (the
  makespan) carries a large coefficient. Nodes a robot cannot reach are removed from its vehicle.
- ``split`` (route first, cluster second; the default for one or two robots): a tour through the nodes
  every robot reaches, cut into one contiguous stretch per robot so that the slowest finishing time is
  least (exhaustive over cut points, assignments and directions); nodes only one robot reaches join its
  stretch; each robot's open route is re-optimised from its start, then single nodes move from the slower
  robot to the faster while the makespan falls. The tours are symmetric TSPs, solved by the compiled
  2-opt / Or-opt search of live_bt.coverage.tour (milliseconds; OR-Tools' greedy descent took 2.5 s CPU to
  settle a 309-node tour, to a tour no shorter); asymmetric costs, or ``guided``, go to OR-Tools.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

from .tour import closed_tour, is_symmetric, open_path

TIME_SCALE = 1000.0  # solver works in integer milliseconds
SPAN_WEIGHT = 100    # makespan weight relative to the summed travel time


@dataclass
class RoutingOptions:
    """Every search ends by a count, never by the wall clock, so a plan is the same on any machine under any
    load. Greedy descent (the default) stops at its first local optimum or after ``solution_limit`` improving
    solutions on the span model (``tour_solution_limit`` for an OR-Tools tour); ``guided`` runs guided local
    search (better plans, slower) until the same limits, tours included. Symmetric tours without ``guided``
    are live_bt.coverage.tour's, bounded by a count of perturbations."""

    guided: bool = False
    method: str = "auto"       # "auto", "split" or "vrp"
    solution_limit: int = 100  # vrp: stop after this many improving solutions
    tour_solution_limit: int = 1000  # split: likewise for each OR-Tools tour
    tour_restarts: int = 3     # split: whole splits tried, each from tours perturbed by its own seed; least makespan


def solve_min_makespan(start_costs: np.ndarray, costs: np.ndarray, speeds: np.ndarray,
                       options: RoutingOptions | None = None, objective: str = "makespan") -> list[list[int]]:
    """Routes (lists of node indices, in visiting order) for each vehicle.

    ``start_costs`` (V, N): distance (m) from vehicle v's start to node j (inf unreachable);
    ``costs`` (V, N, N): distance between nodes for vehicle v; ``speeds`` (V,) m/s.
    ``objective`` 'makespan' (default) or 'total' (sum of lengths, for the oracle).
    Nodes that no vehicle can reach must be left out by the caller.
    """
    options = options or RoutingOptions()
    v_count, n = start_costs.shape
    if n == 0:
        return [[] for _ in range(v_count)]
    if options.method == "split" or (options.method == "auto" and v_count <= 2 and objective == "makespan"):
        if v_count > 2:
            raise ValueError("the split method is for one or two robots")
        return _split_routes(start_costs, costs, speeds, options)
    return _vrp_routes(start_costs, costs, speeds, options, objective)


def solve_with_groups(start_costs, costs, speeds, groups: np.ndarray, options: RoutingOptions | None = None,
                      objective: str = "total") -> list[list[int]]:
    """Routes that visit exactly one node of each group (``groups[j]`` = group of node j), for the oracle."""
    return _vrp_routes(start_costs, costs, speeds, options or RoutingOptions(), objective, groups)


def _vrp_routes(start_costs, costs, speeds, options: RoutingOptions, objective: str,
                groups: np.ndarray | None = None) -> list[list[int]]:
    """All robots in one OR-Tools model with the makespan as the global span cost (or summed lengths)."""
    v_count, n = start_costs.shape
    big = int(1e9)
    size = n + v_count + 1  # nodes, one start per vehicle, the shared open end
    end = n + v_count
    starts = [n + v for v in range(v_count)]
    manager = pywrapcp.RoutingIndexManager(size, v_count, starts, [end] * v_count)
    routing = pywrapcp.RoutingModel(manager)
    matrices = []
    for v in range(v_count):
        m = np.full((size, size), big, dtype=np.int64)
        scale = TIME_SCALE / speeds[v] if objective == "makespan" else TIME_SCALE
        c = costs[v] * scale
        m[:n, :n] = np.where(np.isfinite(c), np.round(c), big)
        s = start_costs[v] * scale
        m[starts[v], :n] = np.where(np.isfinite(s), np.round(s), big)
        m[:, end] = 0
        m[starts[v], end] = 0
        matrices.append(m)
    callbacks = []
    for v in range(v_count):
        idx = routing.RegisterTransitMatrix(matrices[v].tolist())  # indexed by node: manager order is node order
        callbacks.append(idx)
        routing.SetArcCostEvaluatorOfVehicle(idx, v)
    if objective == "makespan":
        routing.AddDimensionWithVehicleTransits(callbacks, 0, big, True, "time")
        routing.GetDimensionOrDie("time").SetGlobalSpanCostCoefficient(SPAN_WEIGHT)
    for j in range(n):
        banned = [v for v in range(v_count) if not np.isfinite(start_costs[v, j])]
        if banned:
            routing.VehicleVar(manager.NodeToIndex(j)).RemoveValues(banned)
    if groups is not None:
        for gid in np.unique(groups):
            routing.AddDisjunction([manager.NodeToIndex(int(j)) for j in np.nonzero(groups == gid)[0]])
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PARALLEL_CHEAPEST_INSERTION
    if options.guided:
        params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    else:
        params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GREEDY_DESCENT
    params.solution_limit = max(1, int(options.solution_limit))
    solution = routing.SolveWithParameters(params)
    if solution is None:
        raise RuntimeError("the routing solver found no solution")
    routes = []
    for v in range(v_count):
        idx = routing.Start(v)
        route = []
        while not routing.IsEnd(idx):
            node = manager.IndexToNode(idx)
            if node < n:
                route.append(node)
            idx = solution.Value(routing.NextVar(idx))
        routes.append(route)
    return routes


def _params(options: RoutingOptions, strategy=None):
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = strategy or routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    meta = routing_enums_pb2.LocalSearchMetaheuristic
    params.local_search_metaheuristic = meta.GUIDED_LOCAL_SEARCH if options.guided else meta.GREEDY_DESCENT
    params.solution_limit = max(1, int(options.tour_solution_limit))
    return params


def _int_matrix(c: np.ndarray) -> np.ndarray:
    big = int(1e9)
    return np.where(np.isfinite(c), np.round(c * TIME_SCALE), big).astype(np.int64)


def _tsp(costs: np.ndarray, options: RoutingOptions, start_costs: np.ndarray | None = None,
         seed: int = 0) -> list[int]:
    """One tour: a closed tour over all nodes, or (with ``start_costs``) an open path from a start."""
    n = len(costs)
    if n <= 1:
        return list(range(n))
    if not options.guided and is_symmetric(costs):
        if start_costs is None:
            return closed_tour(costs, seed=seed)
        return open_path(costs, start_costs, seed=seed)
    if start_costs is None:
        size, start, end = n, 0, 0
        m = _int_matrix(costs)
    else:
        size, start, end = n + 2, n, n + 1
        m = np.full((size, size), int(1e9), dtype=np.int64)
        m[:n, :n] = _int_matrix(costs)
        m[n, :n] = _int_matrix(start_costs)
        m[:, end] = 0
    manager = pywrapcp.RoutingIndexManager(size, 1, [start], [end])
    routing = pywrapcp.RoutingModel(manager)
    cb = routing.RegisterTransitMatrix(m.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    solution = routing.SolveWithParameters(_params(options))
    if solution is None:
        raise RuntimeError("the routing solver found no tour")
    idx, route = routing.Start(0), []
    while not routing.IsEnd(idx):
        node = manager.IndexToNode(idx)
        if node < n:
            route.append(node)
        idx = solution.Value(routing.NextVar(idx))
    return route


def _split_routes(start_costs, costs, speeds, options: RoutingOptions) -> list[list[int]]:
    """Route first (a tour), cluster second (best cut among robots), then each robot's route re-ordered."""
    best: tuple[float, float, list[list[int]]] | None = None
    for seed in range(max(1, int(options.tour_restarts))):
        routes = _split_once(start_costs, costs, speeds, options, seed)
        times = [route_time(r, start_costs[v], costs[v], speeds[v]) for v, r in enumerate(routes)]
        total = sum(t * speeds[v] for v, t in enumerate(times))
        if best is None or (max(times), total) < best[:2]:
            best = (max(times), total, routes)
    assert best is not None
    return best[2]


def _split_once(start_costs, costs, speeds, options: RoutingOptions, seed: int) -> list[list[int]]:
    """One split (its tours perturbed from ``seed``)."""
    v_count, n = start_costs.shape
    reach = np.isfinite(start_costs)
    shared = np.nonzero(reach.all(axis=0))[0]  # nodes only one robot reaches go to it after the split
    sub = costs[:, shared][:, :, shared]
    sym = np.minimum.reduce(list(sub))
    sym = 0.5 * (sym + sym.T)
    tour = shared[np.array(_tsp(sym, options, seed=seed), dtype=np.int64)] if len(shared) else np.zeros(0, np.int64)
    if len(tour) == 0:
        pieces = [[] for _ in range(v_count)]
    elif v_count == 1:
        pieces = [_best_open_path(tour, start_costs[0], costs[0])]
    else:
        pieces = _best_two_split(tour, start_costs, costs, speeds)
    only = reach & ~reach.all(axis=0)
    routes = []
    for v, piece in enumerate(pieces):
        piece = np.concatenate([np.asarray(piece, dtype=np.int64), np.nonzero(only[v])[0]])
        if len(piece) <= 1:
            routes.append([int(x) for x in piece])
            continue
        sub = _tsp(costs[v][np.ix_(piece, piece)], options, start_costs[v][piece], seed)
        routes.append([int(piece[k]) for k in sub])
    if v_count == 2 and _rebalance(routes, start_costs, costs, speeds):
        routes = [[int(p[k]) for k in _tsp(costs[v][np.ix_(p, p)], options, start_costs[v][p], seed)]
                  if len(p) > 1 else p for v, p in enumerate(routes)]
    return routes


def route_time(route: list[int], start: np.ndarray, cost: np.ndarray, speed: float) -> float:
    """Time (s) to drive an open route from the start at ``speed``."""
    if not route:
        return 0.0
    return float(start[route[0]] + sum(cost[a, b] for a, b in zip(route, route[1:]))) / speed


def _rebalance(routes, start_costs, costs, speeds, max_moves: int = 200) -> bool:
    """Move single nodes from the slower robot's route to their cheapest place in the other's while the
    makespan falls (after a split, nodes only one robot reaches can leave the split unbalanced)."""
    moved = False
    for _ in range(max_moves):
        t = [route_time(r, start_costs[v], costs[v], speeds[v]) for v, r in enumerate(routes)]
        slow = int(np.argmax(t))
        fast = 1 - slow
        src, dst = routes[slow], routes[fast]
        if not src:
            break
        cs, cf = costs[slow], costs[fast]
        seq = np.array(src)
        prev = np.concatenate([[-1], seq[:-1]])
        d_in = np.where(prev < 0, start_costs[slow][seq], cs[np.maximum(prev, 0), seq])
        nxt = np.concatenate([seq[1:], [-1]])
        d_out = np.where(nxt < 0, 0.0, cs[seq, np.maximum(nxt, 0)])
        bridge = np.where(nxt < 0, 0.0, np.where(prev < 0, start_costs[slow][np.maximum(nxt, 0)],
                                                 cs[np.maximum(prev, 0), np.maximum(nxt, 0)]))
        saving = d_in + d_out - bridge
        dseq = np.array(dst, dtype=np.int64)
        # insertion of node x after position p in dst (p = -1: right after the start)
        dprev = np.concatenate([[-1], dseq])
        dnext = np.concatenate([dseq, [-1]])
        best = (t[slow], None)
        for k, x in enumerate(seq):
            if not np.isfinite(start_costs[fast][x]):
                continue
            a = np.where(dprev < 0, start_costs[fast][x], cf[np.maximum(dprev, 0), x])
            b = np.where(dnext < 0, 0.0, cf[x, np.maximum(dnext, 0)])
            old = np.where(dnext < 0, 0.0, np.where(dprev < 0, start_costs[fast][np.maximum(dnext, 0)],
                                                    cf[np.maximum(dprev, 0), np.maximum(dnext, 0)]))
            p = int(np.argmin(a + b - old))
            new_fast = t[fast] + (a + b - old)[p] / speeds[fast]
            new_slow = t[slow] - saving[k] / speeds[slow]
            span = max(new_fast, new_slow)
            if span < best[0] - 1e-9:
                best = (span, (k, p))
        if best[1] is None:
            break
        k, p = best[1]
        x = src.pop(k)
        dst.insert(p, x)
        moved = True
    return moved


def _best_open_path(tour, start, cost) -> list[int]:
    """The rotation and direction of a closed tour that is shortest as an open path from the start."""
    edge = cost[tour, np.roll(tour, -1)]
    total = edge.sum()
    # dropping edge (i, i+1) leaves the path from tour[i+1] forward round to tour[i], or that path reversed
    length = total - edge
    both = np.stack([start[np.roll(tour, -1)] + length, start[tour] + length], axis=1).ravel()
    k = int(np.argmin(both))   # the first least, in the order (i, forward), (i, reversed), (i + 1, forward), ...
    if not both[k] < np.inf:
        return list(tour)
    order = np.roll(tour, -(k // 2 + 1))
    return list(order if k % 2 == 0 else order[::-1])


def _best_two_split(tour, start_costs, costs, speeds) -> list[list[int]]:
    """Cut a closed tour into two stretches (one may be empty), one per robot, minimising the slower time.

    Stretch A = tour[i..j-1], B = the rest, each driven from either end by either robot; the edges
    (i-1, i) and (j-1, j) are dropped. Exhaustive over i, j with prefix sums: O(n^2).
    """
    n = len(tour)
    nxt = np.roll(tour, -1)
    pre = np.concatenate([[0.0], np.cumsum(np.minimum(costs[0][tour, nxt], costs[1][tour, nxt]))])
    total = pre[-1]
    best = (np.inf, None)
    # a single robot does everything
    for v in range(2):
        path = _best_open_path(tour, start_costs[v], costs[v])
        length = start_costs[v][path[0]] + sum(costs[v][a, b] for a, b in zip(path, path[1:]))
        if length / speeds[v] < best[0]:
            best = (length / speeds[v], (v, path))
    ii, jj = np.triu_indices(n, k=1)
    len_a = pre[jj - 1] - pre[ii]                      # edges i .. j-2 inside A
    edge = np.diff(pre)                                 # edge k joins tour[k] and tour[k+1]
    len_b = total - len_a - edge[jj - 1] - edge[(ii - 1) % n]
    a_first, a_last = tour[ii], tour[jj - 1]
    b_first, b_last = tour[jj % n], tour[(ii - 1) % n]
    for va, vb in ((0, 1), (1, 0)):
        if not len(ii):         # a one-node tour has no cut: one robot takes it
            break
        ta = (np.minimum(start_costs[va][a_first], start_costs[va][a_last]) + len_a) / speeds[va]
        tb = (np.minimum(start_costs[vb][b_first], start_costs[vb][b_last]) + len_b) / speeds[vb]
        span = np.maximum(ta, tb)
        k = int(np.argmin(span))
        if span[k] < best[0]:
            best = (float(span[k]), (va, int(ii[k]), int(jj[k])))
    if len(best[1]) == 2:
        v, path = best[1]
        return [list(path) if u == v else [] for u in range(2)]
    va, i, j = best[1]
    a = [int(x) for x in tour[i:j]]
    b = [int(x) for x in np.concatenate([tour[j:], tour[:i]])]
    out = [[], []]
    out[va], out[1 - va] = a, b
    return out
