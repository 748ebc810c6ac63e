"""Numba kernel: the optimistic policy rolled out in sampled worlds (optimistic rollout, ORO).

Same conventions as :mod:`.search`.  The *optimistic* policy walks the
shortest path of its known graph (every edge not seen blocked), observes at
each node it stands on, and replans when an edge of the rest of its path is
seen blocked: the shortest-path agent's rule.
:func:`rollout_costs` plays it in each of ``K`` worlds from each of a few
start nodes and returns what each walk costs.

A world is a bool mask ``world_blocked[w]`` over undirected edges (blocked
in that world and not yet known blocked); what the walker sees at node ``v``
is ``vis_idx[vis_ptr[v]:vis_ptr[v + 1]]`` (the edges that may be blocked,
incident ones included).  Searches are A* on ``heur``, the exact distances to
the target on the current known graph, admissible on every graph the walker
comes to know (it only loses edges); among equal-cost paths they keep
:func:`.search.search`'s first (its ties, not Dijkstra's), so a rollout is a
pure function of its arguments.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .search import INF, BLOCKED, max_degree, new_heap, path_length, reset_workspace, search, write_path


@njit(cache=True, nogil=True)
def _walk(indptr, indices, cost, edge_id, tails, blk, edge_slots, blocked, vis_ptr, vis_idx, start, target,
          heur, dist, pred, touched, counters, hkey, hnode, maxdeg, onpath, known, max_steps):
    """One rollout in one world; returns ``(cost, hkey, hnode)`` (``inf`` when the walker is cut off).

    ``blk`` enters with the known graph's closed slots and leaves with them
    again; ``known`` (bool per edge, all False on entry and exit) marks the
    edges this walk has seen blocked.
    """
    total = 0.0
    x = start
    steps = 0
    n_seen = 0
    seen = np.empty(64, dtype=np.int64)
    result = INF
    # observe at the start
    for q in range(vis_ptr[x], vis_ptr[x + 1]):
        e = vis_idx[q]
        if blocked[e] and not known[e]:
            known[e] = True
            if n_seen == len(seen):
                grown = np.empty(2 * len(seen), dtype=np.int64)
                grown[:n_seen] = seen[:n_seen]
                seen = grown
            seen[n_seen] = e
            n_seen += 1
            blk[edge_slots[e, 0]] = BLOCKED
            blk[edge_slots[e, 1]] = BLOCKED
    while True:
        if x == target:
            result = total
            break
        reset_workspace(dist, pred, touched, counters)
        d, hkey, hnode = search(indptr, indices, cost, blk, 1, x, target, heur, True,
                                dist, pred, touched, counters, hkey, hnode, maxdeg)
        if d == INF:
            break
        ln = path_length(tails, pred, x, target)
        path = np.empty(ln, dtype=np.int64)
        pedge = np.empty(ln, dtype=np.int64)
        write_path(tails, edge_id, pred, x, target, ln, path, pedge, 0)
        for i in range(1, ln):
            onpath[pedge[i]] = True
        replan = False
        i = 1
        while i < ln and not replan:
            if steps >= max_steps:
                break
            e = pedge[i]
            onpath[e] = False
            k = edge_slots[e, 0] if tails[edge_slots[e, 0]] == x else edge_slots[e, 1]
            total += cost[k]
            x = path[i]
            steps += 1
            for q in range(vis_ptr[x], vis_ptr[x + 1]):
                f = vis_idx[q]
                if blocked[f] and not known[f]:
                    known[f] = True
                    if n_seen == len(seen):
                        grown = np.empty(2 * len(seen), dtype=np.int64)
                        grown[:n_seen] = seen[:n_seen]
                        seen = grown
                    seen[n_seen] = f
                    n_seen += 1
                    blk[edge_slots[f, 0]] = BLOCKED
                    blk[edge_slots[f, 1]] = BLOCKED
                    if onpath[f]:
                        replan = True
            i += 1
        for j in range(i, ln):
            onpath[pedge[j]] = False
        if steps >= max_steps and x != target:
            break
    for q in range(n_seen):
        e = seen[q]
        known[e] = False
        blk[edge_slots[e, 0]] = 0
        blk[edge_slots[e, 1]] = 0
    return result, hkey, hnode


@njit(cache=True, nogil=True)
def rollout_costs(indptr, indices, cost, edge_id, tails, open_mask, edge_slots, world_blocked, vis_ptr, vis_idx,
                  starts, target, heur, max_steps):
    """Cost of the optimistic policy from each of ``starts`` in each world: shape ``(K, len(starts))``.

    ``open_mask`` is the known graph, ``edge_slots[e]`` the two CSR slots of
    edge ``e``, ``heur`` the distances to ``target`` on the known graph.
    A walk longer than ``max_steps`` steps, or cut off, costs ``inf``.
    """
    n = len(indptr) - 1
    K = world_blocked.shape[0]
    out = np.empty((K, len(starts)))
    blk = np.empty(len(indices), dtype=np.int32)
    for k in range(len(indices)):
        blk[k] = 0 if open_mask[edge_id[k]] else BLOCKED
    dist = np.full(n, np.inf)
    pred = np.full(n, -1, dtype=np.int32)
    touched = np.empty(n, dtype=np.int32)
    counters = np.zeros(2, dtype=np.int64)
    hkey, hnode = new_heap(len(indices))
    maxdeg = max_degree(indptr)
    onpath = np.zeros(len(open_mask), dtype=np.bool_)
    known = np.zeros(len(open_mask), dtype=np.bool_)
    for w in range(K):
        for s in range(len(starts)):
            c, hkey, hnode = _walk(indptr, indices, cost, edge_id, tails, blk, edge_slots, world_blocked[w],
                                   vis_ptr, vis_idx, starts[s], target, heur, dist, pred, touched, counters,
                                   hkey, hnode, maxdeg, onpath, known, max_steps)
            out[w, s] = c
    return out
