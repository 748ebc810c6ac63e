"""Numba kernels: a shortest path drawn uniformly at random among the equal-cost ones.

Same conventions as :mod:`.search` (CSR slots, ``blk``/``stamp`` switching
arcs off, workspaces reset through ``touched``).  :func:`search_ties` is a
drop-in for :func:`.search.search` with a target: it returns the same
distance, and leaves in ``pred`` (from the target back to the source) one
path drawn uniformly from the *tight* paths:

1. a Dijkstra (``use_heur=False``) or A* (``heur`` admissible and
   consistent) that, once the target is popped at cost ``d``, goes on popping
   while the key is at most ``d + POP_SLACK * (1 + d)``, so every node on an
   equal-cost path is settled with its exact distance ``g``;
2. an arc ``u -> w`` is *tight* when both ends are settled, ``g[u] < g[w]``
   and ``g[u] + c(u, w) <= g[w] + TIE_RTOL * (1 + g[w])``; tight arcs form a
   DAG (``g`` strictly increases along them) holding every least-cost path
   up to that relative tolerance;
3. the nodes that reach the target over tight arcs are found backwards from
   it, the number of tight source paths into each is counted in increasing
   ``g`` (as logarithms, so no count overflows), and the path is drawn
   backwards from the target, predecessor ``u`` of ``w`` with probability
   ``count[u] / count[w]``: every tight path has probability ``1 / count[target]``.

Draws come from a splitmix64 stream seeded by :func:`stream_state` of the
caller's seed and a stream number, so a path is a pure function of its
arguments.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .search import INF, block_closed, find_slot, max_degree, new_heap, path_length, reset_workspace, write_path

#: Relative tolerance under which two path costs are equal.
TIE_RTOL = 1e-9
#: Relative slack of the keys popped after the target (>> TIE_RTOL, so the ties are all settled).
POP_SLACK = 1e-7


@njit(cache=True, nogil=True)
def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, nogil=True)
def stream_state(seed, j):
    """Initial splitmix64 state of stream ``j`` of ``seed`` (stream 0: ``mix(seed)``)."""
    return _mix(np.uint64(seed) ^ (np.uint64(j) * np.uint64(0xD1B54A32D192ED03)))


@njit(cache=True, nogil=True)
def _uniform(state):
    z = state[0] + np.uint64(0x9E3779B97F4A7C15)
    state[0] = z
    return float(_mix(z) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, nogil=True)
def _tight(g, settled, u, w, c):
    return settled[u] and g[u] < g[w] and g[u] + c <= g[w] + TIE_RTOL * (1.0 + g[w])


@njit(cache=True, nogil=True)
def search_ties(indptr, indices, cost, rev, blk, stamp, source, target, heur, use_heur,
                dist, pred, touched, counters, hkey, hnode, maxdeg, seed, j):
    """Search ``source -> target`` and draw a uniform tight path into ``pred``.

    ``rev[k]`` is the cost of the arc opposite slot ``k``; ``seed, j`` name
    the draw stream (:func:`stream_state`).  Returns ``(dist[target], hkey,
    hnode)`` like :func:`.search.search` (inf when unreachable; ``pred`` then
    holds the search's own predecessors).  The workspace must have been reset.
    """
    n = len(indptr) - 1
    settled = np.zeros(n, dtype=np.bool_)
    dist[source] = 0.0
    pred[source] = -1
    touched[counters[0]] = source
    counters[0] += 1
    hkey[0] = heur[source] if use_heur else 0.0
    hnode[0] = source
    size = 1
    bound = INF
    found = False
    pops = 0
    while size > 0:
        if size + maxdeg > len(hkey):
            k2 = np.empty(2 * len(hkey), dtype=np.float64)
            n2 = np.empty(2 * len(hkey), dtype=np.int32)
            k2[:size] = hkey[:size]
            n2[:size] = hnode[:size]
            hkey, hnode = k2, n2
        key = hkey[0]
        if key > bound:
            break
        u = hnode[0]
        size -= 1
        lk = hkey[size]
        ln = hnode[size]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= size:
                break
            if c + 1 < size and hkey[c + 1] < hkey[c]:
                c += 1
            if lk <= hkey[c]:
                break
            hkey[i] = hkey[c]
            hnode[i] = hnode[c]
            i = c
        hkey[i] = lk
        hnode[i] = ln
        du = dist[u]
        if settled[u] or key > du + (heur[u] if use_heur else 0.0):
            continue
        settled[u] = True
        pops += 1
        if u == target:
            found = True
            bound = key + POP_SLACK * (1.0 + abs(key))
            continue  # a path through the target is never a least-cost path to it
        for k in range(indptr[u], indptr[u + 1]):
            if blk[k] >= stamp:
                continue
            w = indices[k]
            nd = du + cost[k]
            if nd < dist[w]:
                if dist[w] == INF:
                    touched[counters[0]] = w
                    counters[0] += 1
                dist[w] = nd
                pred[w] = k
                if use_heur:
                    hw = heur[w]
                    if hw == INF:
                        continue
                    nk = nd + hw
                else:
                    nk = nd
                i = size
                size += 1
                while i > 0:
                    p = (i - 1) >> 1
                    if hkey[p] <= nk:
                        break
                    hkey[i] = hkey[p]
                    hnode[i] = hnode[p]
                    i = p
                hkey[i] = nk
                hnode[i] = w
    counters[1] += pops
    if not found:
        return INF, hkey, hnode
    _draw_tight_path(indptr, indices, rev, blk, stamp, source, target, dist, pred, settled, seed, j)
    return dist[target], hkey, hnode


@njit(cache=True, nogil=True)
def _draw_tight_path(indptr, indices, rev, blk, stamp, source, target, g, pred, settled, seed, j):
    """Overwrite ``pred`` along a path drawn uniformly from the tight DAG (module docstring)."""
    n = len(indptr) - 1
    on = np.zeros(n, dtype=np.bool_)
    stack = np.empty(n, dtype=np.int64)
    # nodes that reach the target over tight arcs (backwards from it)
    on[target] = True
    stack[0] = target
    m = 1
    head = 0
    while head < m:
        w = stack[head]
        head += 1
        for k in range(indptr[w], indptr[w + 1]):
            u = indices[k]
            if blk[k] < stamp and not on[u] and _tight(g, settled, u, w, rev[k]):
                on[u] = True
                stack[m] = u
                m += 1
    nodes = stack[:m].copy()
    gs = np.empty(m, dtype=np.float64)
    for q in range(m):
        gs[q] = g[nodes[q]]
    order = np.argsort(gs, kind="mergesort")
    logc = np.full(n, -INF)
    logc[source] = 0.0
    for q in range(m):
        w = nodes[order[q]]
        if w == source:
            continue
        top = -INF
        for k in range(indptr[w], indptr[w + 1]):
            u = indices[k]
            if blk[k] < stamp and on[u] and _tight(g, settled, u, w, rev[k]) and logc[u] > top:
                top = logc[u]
        if top == -INF:
            continue
        s = 0.0
        for k in range(indptr[w], indptr[w + 1]):
            u = indices[k]
            if blk[k] < stamp and on[u] and _tight(g, settled, u, w, rev[k]):
                s += math.exp(logc[u] - top)
        logc[w] = top + math.log(s)
    state = np.empty(1, dtype=np.uint64)
    state[0] = stream_state(seed, j)
    w = target
    while w != source:
        x = _uniform(state)
        acc = 0.0
        pick = -1
        last = -1
        for k in range(indptr[w], indptr[w + 1]):
            u = indices[k]
            if blk[k] < stamp and on[u] and logc[u] > -INF and _tight(g, settled, u, w, rev[k]):
                last = u
                acc += math.exp(logc[u] - logc[w])
                if x < acc:
                    pick = u
                    break
        if pick < 0:
            pick = last  # rounding left the sum a hair below 1
        pred[w] = find_slot(indptr, indices, pick, w)
        w = pick


@njit(cache=True, nogil=True)
def shortest_path_ties_kernel(indptr, indices, cost, rev, edge_id, tails, open_mask, source, target, seed,
                              dist, pred, touched, blk, counters):
    """:func:`.search.shortest_path_kernel` with the path drawn uniformly among the ties (stream 0 of ``seed``)."""
    block_closed(edge_id, open_mask, blk)
    hkey, hnode = new_heap(len(indices))
    heur = np.zeros(0)
    reset_workspace(dist, pred, touched, counters)
    d, hkey, hnode = search_ties(indptr, indices, cost, rev, blk, 1, source, target, heur, False,
                                 dist, pred, touched, counters, hkey, hnode, max_degree(indptr), seed, 0)
    if d == INF:
        return d, np.empty(0, dtype=np.int64)
    ln = path_length(tails, pred, source, target)
    out = np.empty(ln, dtype=np.int64)
    out_e = np.empty(ln, dtype=np.int64)
    write_path(tails, edge_id, pred, source, target, ln, out, out_e, 0)
    return d, out
