"""Numba kernels: CSR Dijkstra / A* with undirected-edge masks, and the
short-diverse-path tree sampler built on them.

Imports only numpy, numba and math.  No kernel validates its input; the
public wrappers in ``terrainnav.planning`` do.  Conventions (docs/conventions.md):
a node is a CSR row, a directed edge is a CSR slot ``k`` with head
``indices[k]`` and cost ``cost[k]``, ``edge_id[k]`` is its undirected edge.
``open_mask`` is a bool array over undirected edges; an edge is usable when
``open_mask[e]`` is True *and* ``closed[e] == 0`` (``closed`` counts virtual
obstacles currently covering ``e``; pass zeros when there are none).

Searches keep their scratch state in a :func:`new_workspace` tuple and reset
only the nodes they touched, so thousands of searches on one graph never pay
for re-initialising ``n_nodes`` entries.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

INF = math.inf


def new_workspace(n_nodes, n_arcs):
    """Scratch arrays for :func:`_search`: dist, pred, touched, heap keys, heap nodes, counters."""
    dist = np.full(n_nodes, np.inf)
    pred = np.full(n_nodes, -1, dtype=np.int64)
    touched = np.empty(n_nodes, dtype=np.int64)
    hkey = np.empty(n_arcs + 1, dtype=np.float64)
    hnode = np.empty(n_arcs + 1, dtype=np.int64)
    # counters[0] = number of touched nodes, counters[1] = total pops (work measure)
    counters = np.zeros(2, dtype=np.int64)
    return dist, pred, touched, hkey, hnode, counters


@njit(cache=True, nogil=True)
def _heap_push(hkey, hnode, size, key, node):
    i = size
    hkey[i] = key
    hnode[i] = node
    while i > 0:
        p = (i - 1) >> 1
        if hkey[p] <= hkey[i]:
            break
        hkey[p], hkey[i] = hkey[i], hkey[p]
        hnode[p], hnode[i] = hnode[i], hnode[p]
        i = p
    return size + 1


@njit(cache=True, nogil=True)
def _heap_pop(hkey, hnode, size):
    """Remove the root; return the new size (the root is read by the caller first)."""
    size -= 1
    hkey[0] = hkey[size]
    hnode[0] = hnode[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        c = left
        if left + 1 < size and hkey[left + 1] < hkey[left]:
            c = left + 1
        if hkey[i] <= hkey[c]:
            break
        hkey[c], hkey[i] = hkey[i], hkey[c]
        hnode[c], hnode[i] = hnode[i], hnode[c]
        i = c
    return size


@njit(cache=True, nogil=True)
def _reset(dist, pred, touched, counters):
    for i in range(counters[0]):
        v = touched[i]
        dist[v] = INF
        pred[v] = -1
    counters[0] = 0


@njit(cache=True, nogil=True)
def _search(indptr, indices, cost, edge_id, open_mask, closed, source, target, heur, use_heur,
            dist, pred, touched, hkey, hnode, counters):
    """Dijkstra (``use_heur=False``) or A* (``heur`` = admissible distances to ``target``).

    ``target < 0`` means "no early exit" (a full single-source search).
    ``pred[v]`` is the CSR *slot* of the arc entering ``v`` (-1 at the source).
    Returns ``dist[target]`` (inf when unreachable; 0.0 for a full search).
    The scratch state must have been reset (``_reset``) before the call.
    """
    dist[source] = 0.0
    pred[source] = -1
    touched[counters[0]] = source
    counters[0] += 1
    h0 = heur[source] if use_heur else 0.0
    size = _heap_push(hkey, hnode, 0, h0, source)
    while size > 0:
        key = hkey[0]
        u = hnode[0]
        size = _heap_pop(hkey, hnode, size)
        du = dist[u]
        fu = du + (heur[u] if use_heur else 0.0)
        if key > fu:
            continue  # stale entry
        counters[1] += 1
        if u == target:
            return du
        for k in range(indptr[u], indptr[u + 1]):
            e = edge_id[k]
            if not open_mask[e] or closed[e] != 0:
                continue
            w = indices[k]
            nd = du + cost[k]
            if nd < dist[w]:
                if dist[w] == INF:
                    touched[counters[0]] = w
                    counters[0] += 1
                dist[w] = nd
                pred[w] = k
                hw = heur[w] if use_heur else 0.0
                if use_heur and hw == INF:
                    continue  # cannot reach the target from w
                size = _heap_push(hkey, hnode, size, nd + hw, w)
    if target < 0:
        return 0.0
    return INF


@njit(cache=True, nogil=True)
def _slot_tail(indptr, k):
    """Row (tail node) holding CSR slot ``k`` (binary search over indptr)."""
    lo = 0
    hi = len(indptr) - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if indptr[mid] <= k:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True, nogil=True)
def _trace(indptr, edge_id, pred, source, target, out, out_e, start):
    """Write the path source..target into ``out[start:]``; return its length.

    ``out_e[start + j]`` (j >= 1) is the undirected edge entering the j-th
    node of the path; ``out_e[start]`` is -1.
    """
    n = 1
    v = target
    while v != source:
        v = _slot_tail(indptr, pred[v])
        n += 1
    v = target
    i = start + n - 1
    out[i] = target
    while v != source:
        out_e[i] = edge_id[pred[v]]
        v = _slot_tail(indptr, pred[v])
        i -= 1
        out[i] = v
    out_e[start] = -1
    return n


@njit(cache=True, nogil=True)
def shortest_path_kernel(indptr, indices, cost, edge_id, open_mask, source, target,
                         dist, pred, touched, hkey, hnode, counters):
    """One source->target Dijkstra with early exit; returns (cost, path)."""
    _reset(dist, pred, touched, counters)
    d = _search_open(indptr, indices, cost, edge_id, open_mask, source, target,
                     dist, pred, touched, hkey, hnode, counters)
    if d == INF:
        return d, np.empty(0, dtype=np.int64)
    out = np.empty(counters[0], dtype=np.int64)
    out_e = np.empty(counters[0], dtype=np.int64)
    n = _trace(indptr, edge_id, pred, source, target, out, out_e, 0)
    return d, out[:n].copy()


@njit(cache=True, nogil=True)
def _search_open(indptr, indices, cost, edge_id, open_mask, source, target,
                 dist, pred, touched, hkey, hnode, counters):
    closed = np.zeros(len(open_mask), dtype=np.int32)
    heur = np.zeros(0)
    return _search(indptr, indices, cost, edge_id, open_mask, closed, source, target, heur, False,
                   dist, pred, touched, hkey, hnode, counters)


@njit(cache=True, nogil=True)
def distances_kernel(indptr, indices, cost, edge_id, open_mask, source,
                     dist, pred, touched, hkey, hnode, counters):
    """Full single-source Dijkstra (no early exit); returns a copy of dist."""
    _reset(dist, pred, touched, counters)
    _search_open(indptr, indices, cost, edge_id, open_mask, source, -1,
                 dist, pred, touched, hkey, hnode, counters)
    return dist.copy()


@njit(cache=True, nogil=True)
def reverse_costs(indptr, indices, cost):
    """``rev[k]`` = cost of the arc opposite to slot ``k`` (for ``u -> w``, the cost of ``w -> u``)."""
    rev = np.empty(len(cost), dtype=np.float64)
    for u in range(len(indptr) - 1):
        for k in range(indptr[u], indptr[u + 1]):
            w = indices[k]
            # rows are sorted: binary search u in row w
            lo = indptr[w]
            hi = indptr[w + 1] - 1
            while lo < hi:
                mid = (lo + hi) >> 1
                if indices[mid] < u:
                    lo = mid + 1
                else:
                    hi = mid
            rev[k] = cost[lo]
    return rev


@njit(cache=True, nogil=True)
def _hops(indptr, indices, sources, m, hop, queue):
    """BFS on the full graph (masks ignored) to depth ``m`` from ``sources``.

    Writes hop counts into ``hop`` (entries start at -1 and untouched ones stay -1);
    returns the number of reached nodes, which are ``queue[:count]``.
    """
    head = 0
    tail = 0
    for s in sources:
        if hop[s] < 0:
            hop[s] = 0
            queue[tail] = s
            tail += 1
    while head < tail:
        u = queue[head]
        head += 1
        if hop[u] >= m:
            continue
        for k in range(indptr[u], indptr[u + 1]):
            w = indices[k]
            if hop[w] < 0:
                hop[w] = hop[u] + 1
                queue[tail] = w
                tail += 1
    return tail


@njit(cache=True, nogil=True)
def _splitmix(state):
    """splitmix64 step on a 1-element uint64 array; returns a float in [0, 1)."""
    z = state[0] + np.uint64(0x9E3779B97F4A7C15)
    state[0] = z
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, nogil=True)
def _path_hash(nodes, a, b):
    h = np.uint64(1469598103934665603)
    for i in range(a, b):
        h = (h ^ np.uint64(nodes[i])) * np.uint64(1099511628211)
    return h


@njit(cache=True, nogil=True)
def sample_tree_kernel(indptr, indices, cost, edge_id, open_mask, rev_cost, start, goal,
                       n, r, m, touching, keep_duplicates, use_heur, seed, max_nodes):
    """Build the short-diverse-path tree (breadth first) in one call.

    Record 0 is the shortest ``start -> goal`` path (plain Dijkstra, the very
    search ``shortest_path_kernel`` does, so it equals the SP agent's path).
    Each connected, non-dropped record at depth < ``r`` draws up to ``n``
    distinct centres among its path nodes more than ``m`` hops (full graph)
    from ``start`` and ``goal`` (partial Fisher-Yates driven by splitmix64 from
    ``seed``), and gets one child per centre whose virtual obstacle (nodes
    within ``m`` hops of the centre) adds to its ancestors' obstacles.

    Returns ``(depth, parent, centre, status, pcost, ptr, nodes, pedges,
    obst_ptr, obst_edges, pops)``: per record its depth, parent (-1 for the root), the
    centre of its own obstacle (-1 for the root), status (0 path, 1
    disconnected, 2 duplicate of an earlier path), path cost, and its path as
    ``nodes[ptr[i]:ptr[i+1]]`` (empty unless status != 1) with ``pedges`` the
    undirected edge entering each node (-1 at the path's first); ``obst_edges[
    obst_ptr[i]:obst_ptr[i+1]]`` are the undirected edges its own obstacle
    removes; ``pops`` counts heap pops of all searches (work measure).
    """
    n_nodes = len(indptr) - 1
    n_arcs = len(indices)
    n_edges = len(open_mask)
    dist = np.full(n_nodes, INF)
    pred = np.full(n_nodes, -1, dtype=np.int64)
    touched = np.empty(n_nodes, dtype=np.int64)
    hkey = np.empty(n_arcs + 1, dtype=np.float64)
    hnode = np.empty(n_arcs + 1, dtype=np.int64)
    counters = np.zeros(2, dtype=np.int64)
    closed = np.zeros(n_edges, dtype=np.int32)
    state = np.empty(1, dtype=np.uint64)
    state[0] = np.uint64(seed)

    depth = np.empty(max_nodes, dtype=np.int64)
    parent = np.empty(max_nodes, dtype=np.int64)
    centre = np.empty(max_nodes, dtype=np.int64)
    status = np.empty(max_nodes, dtype=np.int64)
    pcost = np.empty(max_nodes, dtype=np.float64)
    phash = np.empty(max_nodes, dtype=np.uint64)
    ptr = np.zeros(max_nodes + 1, dtype=np.int64)
    cap = 1024
    nodes = np.empty(cap, dtype=np.int64)
    pedges = np.empty(cap, dtype=np.int64)
    obst_ptr = np.zeros(max_nodes + 1, dtype=np.int64)
    ocap = 256
    obst_edges = np.empty(ocap, dtype=np.int64)

    # Heuristic: exact distances to the goal on the known graph (reverse search).
    heur = np.zeros(0)
    if use_heur:
        _reset(dist, pred, touched, counters)
        nomask = np.zeros(n_edges, dtype=np.int32)
        _search(indptr, indices, rev_cost, edge_id, open_mask, nomask, goal, -1, heur, False,
                dist, pred, touched, hkey, hnode, counters)
        heur = dist.copy()
    pops = counters[1]
    counters[1] = 0

    # Eligible centres: more than m hops from start and from goal.
    hop = np.full(n_nodes, -1, dtype=np.int64)
    queue = np.empty(n_nodes, dtype=np.int64)
    ends = np.empty(2, dtype=np.int64)
    ends[0] = start
    ends[1] = goal
    near = _hops(indptr, indices, ends, m, hop, queue)
    near_end = np.zeros(n_nodes, dtype=np.bool_)
    for i in range(near):
        near_end[queue[i]] = True
        hop[queue[i]] = -1
    in_obst = np.zeros(n_nodes, dtype=np.bool_)
    cand = np.empty(n_nodes, dtype=np.int64)
    chain = np.empty(r + 1, dtype=np.int64)
    one = np.empty(1, dtype=np.int64)

    count = 0
    head = 0
    # root
    _reset(dist, pred, touched, counters)
    d = _search(indptr, indices, cost, edge_id, open_mask, closed, start, goal, heur, False,
                dist, pred, touched, hkey, hnode, counters)
    depth[0] = 0
    parent[0] = -1
    centre[0] = -1
    obst_ptr[1] = 0
    if d == INF:
        status[0] = 1
        pcost[0] = INF
        ptr[1] = 0
        return (depth[:1], parent[:1], centre[:1], status[:1], pcost[:1], ptr[:2], nodes[:0],
                pedges[:0], obst_ptr[:2], obst_edges[:0], pops + counters[1])
    while cap < counters[0]:
        cap *= 2
    if cap > len(nodes):
        nodes = np.empty(cap, dtype=np.int64)
        pedges = np.empty(cap, dtype=np.int64)
    ln = _trace(indptr, edge_id, pred, start, goal, nodes, pedges, 0)
    ptr[1] = ln
    status[0] = 0
    pcost[0] = d
    phash[0] = _path_hash(nodes, 0, ln)
    count = 1

    while head < count:
        i = head
        head += 1
        if status[i] != 0 and not (status[i] == 2 and keep_duplicates):
            continue
        if depth[i] >= r:
            continue
        # candidate centres on this path
        nc = 0
        for j in range(ptr[i], ptr[i + 1]):
            v = nodes[j]
            if not near_end[v]:
                cand[nc] = v
                nc += 1
        k_take = min(n, nc)
        for t in range(k_take):
            j = t + int(_splitmix(state) * (nc - t))
            if j >= nc:
                j = nc - 1
            cand[t], cand[j] = cand[j], cand[t]
        # ancestors' obstacle chain (this record and its ancestors)
        nchain = 0
        a = i
        while a > 0:
            chain[nchain] = a
            nchain += 1
            a = parent[a]
        for t in range(k_take):
            c = cand[t]
            child = count
            count += 1
            depth[child] = depth[i] + 1
            parent[child] = i
            centre[child] = c
            # own obstacle edges
            one[0] = c
            reach = _hops(indptr, indices, one, m, hop, queue)
            for q in range(reach):
                in_obst[queue[q]] = True
            o0 = obst_ptr[child]
            no = o0
            for q in range(reach):
                u = queue[q]
                for kk in range(indptr[u], indptr[u + 1]):
                    w = indices[kk]
                    if touching or in_obst[w]:
                        # each undirected edge once: from its smaller end, or the
                        # only end inside the obstacle
                        if in_obst[w] and w < u:
                            continue
                        if no >= ocap:
                            ocap *= 2
                            grown = np.empty(ocap, dtype=np.int64)
                            grown[:no] = obst_edges[:no]
                            obst_edges = grown
                        obst_edges[no] = edge_id[kk]
                        no += 1
            obst_ptr[child + 1] = no
            for q in range(reach):
                in_obst[queue[q]] = False
                hop[queue[q]] = -1
            # close own + ancestors' obstacles
            for q in range(o0, no):
                closed[obst_edges[q]] += 1
            for cc in range(nchain):
                a = chain[cc]
                for q in range(obst_ptr[a], obst_ptr[a + 1]):
                    closed[obst_edges[q]] += 1
            _reset(dist, pred, touched, counters)
            d = _search(indptr, indices, cost, edge_id, open_mask, closed, start, goal, heur, use_heur,
                        dist, pred, touched, hkey, hnode, counters)
            for q in range(o0, no):
                closed[obst_edges[q]] -= 1
            for cc in range(nchain):
                a = chain[cc]
                for q in range(obst_ptr[a], obst_ptr[a + 1]):
                    closed[obst_edges[q]] -= 1
            p0 = ptr[child]
            if d == INF:
                status[child] = 1
                pcost[child] = INF
                ptr[child + 1] = p0
                continue
            need = p0 + counters[0]
            if need > len(nodes):
                newcap = len(nodes)
                while newcap < need:
                    newcap *= 2
                grown2 = np.empty(newcap, dtype=np.int64)
                grown2[:p0] = nodes[:p0]
                nodes = grown2
                grown3 = np.empty(newcap, dtype=np.int64)
                grown3[:p0] = pedges[:p0]
                pedges = grown3
            ln = _trace(indptr, edge_id, pred, start, goal, nodes, pedges, p0)
            ptr[child + 1] = p0 + ln
            pcost[child] = d
            h = _path_hash(nodes, p0, p0 + ln)
            phash[child] = h
            status[child] = 0
            for q in range(child):
                if status[q] == 0 and phash[q] == h and ptr[q + 1] - ptr[q] == ln:
                    same = True
                    for z in range(ln):
                        if nodes[ptr[q] + z] != nodes[p0 + z]:
                            same = False
                            break
                    if same:
                        status[child] = 2
                        break
    pops += counters[1]
    return (depth[:count], parent[:count], centre[:count], status[:count], pcost[:count],
            ptr[:count + 1], nodes[:ptr[count]], pedges[:ptr[count]], obst_ptr[:count + 1],
            obst_edges[:obst_ptr[count]], pops)


@njit(cache=True, nogil=True)
def observation_rewards_kernel(vis_indptr, vis_indices, node_row, ptr, nodes, utility, observed, seen, out):
    """Observation reward of each path ``nodes[ptr[i]:ptr[i+1]]``.

    ``vis_indptr/vis_indices`` is a CSR of visible edges, row ``node_row[v]``
    for node ``v``; every path node but the last adds ``utility[e]`` for each
    visible ``e`` with ``observed[e]`` False that this path has not yet seen.
    ``seen`` is int64 scratch over edges, all values < 0 on entry (left so).
    """
    for i in range(len(ptr) - 1):
        total = 0.0
        stamp = i
        for j in range(ptr[i], ptr[i + 1] - 1):
            row = node_row[nodes[j]]
            for q in range(vis_indptr[row], vis_indptr[row + 1]):
                e = vis_indices[q]
                if observed[e] or seen[e] == stamp:
                    continue
                seen[e] = stamp
                total += utility[e]
        out[i] = total
    for i in range(len(seen)):
        seen[i] = -1


@njit(cache=True, nogil=True)
def filter_csr(indptr, indices, keep):
    """Drop the columns ``e`` with ``keep[e]`` False from a CSR pattern."""
    n = len(indptr) - 1
    out_ptr = np.zeros(n + 1, dtype=np.int64)
    cnt = 0
    for i in range(n):
        for q in range(indptr[i], indptr[i + 1]):
            if keep[indices[q]]:
                cnt += 1
        out_ptr[i + 1] = cnt
    out = np.empty(cnt, dtype=np.int64)
    c = 0
    for i in range(n):
        for q in range(indptr[i], indptr[i + 1]):
            e = indices[q]
            if keep[e]:
                out[c] = e
                c += 1
    return out_ptr, out
