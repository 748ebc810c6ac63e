"""Numba kernel of the short-diverse-path tree: every record's search in one call.

Built on the searches of :mod:`.search` (same conventions).  The sampler's
centres come from a splitmix64 stream seeded by the caller, so a tree is a
pure function of its arguments.

The tree grows a level at a time.  The records of one level are independent
searches (each on the known graph minus its own and its ancestors'
obstacles), so they are solved in chunks, record ``j`` in chunk ``j % K`` of
``K`` chunks with one workspace each, either one after the other or the
chunks in parallel (:func:`_solve_level_parallel`); every search is a pure
function of its record, so the tree never depends on ``K``, the thread count
or the mode.  Then, in record order, the paths are gathered, duplicates
marked and the centres of the next level drawn.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .search import (INF, block_closed, find_slot, max_degree, new_heap, path_length, reset_workspace,
                     search, write_path)
from .ties import search_ties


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
def _solve_chunk(c, K, hi, indptr, indices, cost, tails, edge_id, parent, obst_ptr, obst_slots, start, goal,
                 heur, use_heur, maxdeg, dist, pred, touched, blk, counters, cnodes, cedges, fill, resume, pcost,
                 rec_off, rec_len, need, rev, random_ties, tie_seed):
    """Solve records ``resume[c], resume[c] + K, ... < hi`` with chunk ``c``'s workspace.

    Record ``j``'s path goes to ``cnodes[c, rec_off[j]:][:rec_len[j]]`` (and
    its edges to ``cedges``); ``rec_len[j]`` is 0 when the goal is cut off.
    When a path does not fit the chunk's buffer the chunk stops there:
    ``resume[c]`` is that record and ``need[c]`` the buffer length it needs
    (its pops are not counted; it is solved again).
    A record's search closes its own and its ancestors' obstacle slots with
    the stamp ``j + 1``.
    """
    hkey, hnode = new_heap(len(indices))
    off = fill[c]
    cap = cnodes.shape[1]
    j = resume[c]
    while j < hi:
        stamp = j + 1
        a = j
        while a > 0:
            for q in range(2 * obst_ptr[a], 2 * obst_ptr[a + 1]):
                k = obst_slots[q]
                blk[k] = max(blk[k], stamp)  # never lowers a closed edge's BLOCKED
            a = parent[a]
        reset_workspace(dist, pred, touched, counters)
        pops0 = counters[1]
        if random_ties:
            d, hkey, hnode = search_ties(indptr, indices, cost, rev, blk, stamp, start, goal, heur, use_heur,
                                         dist, pred, touched, counters, hkey, hnode, maxdeg, tie_seed, j)
        else:
            d, hkey, hnode = search(indptr, indices, cost, blk, stamp, start, goal, heur, use_heur,
                                    dist, pred, touched, counters, hkey, hnode, maxdeg)
        pcost[j] = d
        if d == INF:
            rec_len[j] = 0
        else:
            ln = path_length(tails, pred, start, goal)
            if off + ln > cap:
                need[c] = off + ln
                counters[1] = pops0  # solved again once the buffer has grown
                break
            write_path(tails, edge_id, pred, start, goal, ln, cnodes[c], cedges[c], off)
            rec_off[j] = off
            rec_len[j] = ln
            off += ln
        j += K
    fill[c] = off
    resume[c] = j


@njit(cache=True, parallel=True)
def _solve_level_parallel(K, hi, indptr, indices, cost, tails, edge_id, parent, obst_ptr, obst_slots, start,
                          goal, heur, use_heur, maxdeg, dist, pred, touched, blk, counters, cnodes, cedges, fill,
                          resume, pcost, rec_off, rec_len, need, rev, random_ties, tie_seed):
    """:func:`_solve_chunk` for every chunk, the chunks in parallel."""
    for c in prange(K):
        if resume[c] < hi:
            _solve_chunk(c, K, hi, indptr, indices, cost, tails, edge_id, parent, obst_ptr, obst_slots, start,
                         goal, heur, use_heur, maxdeg, dist[c], pred[c], touched[c], blk[c], counters[c], cnodes,
                         cedges, fill, resume, pcost, rec_off, rec_len, need, rev, random_ties, tie_seed)


@njit(cache=True, nogil=True)
def _solve_level(lo, hi, K, parallel, indptr, indices, cost, tails, edge_id, parent, obst_ptr, obst_slots, start,
                 goal, heur, use_heur, maxdeg, dist, pred, touched, blk, counters, cnodes, cedges, pcost, rec_off,
                 rec_len, rev, random_ties, tie_seed):
    """Solve records ``lo..hi-1`` in ``K`` chunks; returns the chunk path buffers (grown when they overflowed)."""
    fill = np.zeros(K, dtype=np.int64)
    resume = np.empty(K, dtype=np.int64)
    need = np.zeros(K, dtype=np.int64)
    for c in range(K):
        resume[c] = lo + (c - lo) % K
    while True:
        if parallel:
            _solve_level_parallel(K, hi, indptr, indices, cost, tails, edge_id, parent, obst_ptr, obst_slots,
                                  start, goal, heur, use_heur, maxdeg, dist, pred, touched, blk, counters, cnodes,
                                  cedges, fill, resume, pcost, rec_off, rec_len, need, rev, random_ties, tie_seed)
        else:
            for c in range(K):
                if resume[c] < hi:
                    _solve_chunk(c, K, hi, indptr, indices, cost, tails, edge_id, parent, obst_ptr, obst_slots,
                                 start, goal, heur, use_heur, maxdeg, dist[c], pred[c], touched[c], blk[c], counters[c],
                                 cnodes, cedges, fill, resume, pcost, rec_off, rec_len, need, rev, random_ties,
                                 tie_seed)
        if resume.min() >= hi:
            return cnodes, cedges
        cap = cnodes.shape[1]
        while cap < need.max():
            cap *= 2
        grown = np.empty((K, cap), dtype=np.int64)
        grown[:, :cnodes.shape[1]] = cnodes
        cnodes = grown
        grown = np.empty((K, cap), dtype=np.int64)
        grown[:, :cedges.shape[1]] = cedges
        cedges = grown


@njit(cache=True, nogil=True)
def sample_tree_kernel(indptr, indices, cost, edge_id, tails, open_mask, heur, start, goal,
                       n, r, m, touching, keep_duplicates, use_heur, seed, max_nodes, parallel,
                       dist, pred, touched, blk, counters, rev, random_ties, tie_seed):
    """Build the short-diverse-path tree (breadth first) in one call.

    Record 0 is the shortest ``start -> goal`` path (plain Dijkstra, the very
    search ``shortest_path_kernel`` does, so it equals the SP agent's path).
    Each connected, non-dropped record at depth < ``r`` draws up to ``n``
    distinct centres among its path nodes more than ``m`` hops (full graph)
    from ``start`` and ``goal`` (partial Fisher-Yates driven by splitmix64 from
    ``seed``), and gets one child per centre whose virtual obstacle (nodes
    within ``m`` hops of the centre) adds to its ancestors' obstacles.
    Children are solved with A* on ``heur`` (exact distances to ``goal`` on
    the known graph) when ``use_heur``, else with Dijkstra.  ``random_ties``:
    every record's path (the root's too) is drawn uniformly among its equal-cost
    ones by :func:`.ties.search_ties`, record ``j`` from stream ``j`` of
    ``tie_seed``; ``rev`` holds the reverse arc costs it needs.

    ``dist, pred, touched, blk, counters`` hold one workspace per row
    (:func:`.search.new_workspace` stacked ``K`` times); ``parallel`` solves
    a level in ``K`` chunks in parallel, else in one chunk (row 0).  Neither
    changes the tree.

    Returns ``(depth, parent, centre, status, pcost, ptr, nodes, pedges,
    obst_ptr, obst_edges, pops)``: per record its depth, parent (-1 for the root), the
    centre of its own obstacle (-1 for the root), status (0 path, 1
    disconnected, 2 duplicate of an earlier path), path cost, and its path as
    ``nodes[ptr[i]:ptr[i+1]]`` (empty unless status != 1) with ``pedges`` the
    undirected edge entering each node (-1 at the path's first); ``obst_edges[
    obst_ptr[i]:obst_ptr[i+1]]`` are the undirected edges its own obstacle
    removes; ``pops`` counts heap pops of the tree's searches (work measure).
    """
    n_nodes = len(indptr) - 1
    K = dist.shape[0] if parallel else 1
    for c in range(K):
        block_closed(edge_id, open_mask, blk[c])
        reset_workspace(dist[c], pred[c], touched[c], counters[c])
        counters[c, 1] = 0
    state = np.empty(1, dtype=np.uint64)
    state[0] = np.uint64(seed)

    depth = np.empty(max_nodes, dtype=np.int64)
    parent = np.empty(max_nodes, dtype=np.int64)
    centre = np.empty(max_nodes, dtype=np.int64)
    status = np.empty(max_nodes, dtype=np.int64)
    pcost = np.empty(max_nodes, dtype=np.float64)
    phash = np.empty(max_nodes, dtype=np.uint64)
    ptr = np.zeros(max_nodes + 1, dtype=np.int64)
    rec_off = np.zeros(max_nodes, dtype=np.int64)
    rec_len = np.zeros(max_nodes, dtype=np.int64)
    obst_ptr = np.zeros(max_nodes + 1, dtype=np.int64)
    ocap = 256
    obst_edges = np.empty(ocap, dtype=np.int64)
    obst_slots = np.empty(2 * ocap, dtype=np.int64)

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
    one = np.empty(1, dtype=np.int64)

    # root: plain Dijkstra in chunk 0
    depth[0] = 0
    parent[0] = -1
    centre[0] = -1
    hkey, hnode = new_heap(len(indices))
    maxdeg = max_degree(indptr)
    if random_ties:
        d, hkey, hnode = search_ties(indptr, indices, cost, rev, blk[0], 1, start, goal, heur, False,
                                     dist[0], pred[0], touched[0], counters[0], hkey, hnode, maxdeg, tie_seed, 0)
    else:
        d, hkey, hnode = search(indptr, indices, cost, blk[0], 1, start, goal, heur, False,
                                dist[0], pred[0], touched[0], counters[0], hkey, hnode, maxdeg)
    if d == INF:
        status[0] = 1
        pcost[0] = INF
        return (depth[:1], parent[:1], centre[:1], status[:1], pcost[:1], ptr[:2], np.empty(0, np.int64),
                np.empty(0, np.int64), obst_ptr[:2], obst_edges[:0], counters[0, 1])
    ln = path_length(tails, pred[0], start, goal)
    cap = 1024
    while cap < 4 * ln:
        cap *= 2
    nodes = np.empty(cap, dtype=np.int64)
    pedges = np.empty(cap, dtype=np.int64)
    write_path(tails, edge_id, pred[0], start, goal, ln, nodes, pedges, 0)
    ptr[1] = ln
    status[0] = 0
    pcost[0] = d
    phash[0] = _path_hash(nodes, 0, ln)
    count = 1
    longest = ln
    cnodes = np.empty((K, 0), dtype=np.int64)
    cedges = np.empty((K, 0), dtype=np.int64)

    lo = 0
    hi = 1
    while lo < hi:
        # children of records lo..hi-1, in record order
        for i in range(lo, hi):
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
            for t in range(k_take):
                c = cand[t]
                child = count
                count += 1
                depth[child] = depth[i] + 1
                parent[child] = i
                centre[child] = c
                # own obstacle edges, and both slots of each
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
                                grown = np.empty(2 * ocap, dtype=np.int64)
                                grown[:2 * no] = obst_slots[:2 * no]
                                obst_slots = grown
                            obst_edges[no] = edge_id[kk]
                            obst_slots[2 * no] = kk
                            obst_slots[2 * no + 1] = find_slot(indptr, indices, w, u)
                            no += 1
                obst_ptr[child + 1] = no
                for q in range(reach):
                    in_obst[queue[q]] = False
                    hop[queue[q]] = -1
        lo = hi
        hi = count
        if lo == hi:
            break
        # per-chunk path buffers, sized for paths up to twice the longest so far
        want = ((hi - lo + K - 1) // K) * (2 * longest + 16)
        if cnodes.shape[1] < want:
            cnodes = np.empty((K, want), dtype=np.int64)
            cedges = np.empty((K, want), dtype=np.int64)
        cnodes, cedges = _solve_level(lo, hi, K, parallel, indptr, indices, cost, tails, edge_id, parent, obst_ptr,
                                      obst_slots, start, goal, heur, use_heur, maxdeg, dist, pred, touched, blk, counters,
                                      cnodes, cedges, pcost, rec_off, rec_len, rev, random_ties, tie_seed)
        # gather the level's paths in record order; mark duplicates of earlier paths
        for child in range(lo, hi):
            p0 = ptr[child]
            ln = rec_len[child]
            if ln == 0:
                status[child] = 1
                ptr[child + 1] = p0
                continue
            if p0 + ln > len(nodes):
                newcap = len(nodes)
                while newcap < p0 + ln:
                    newcap *= 2
                grown2 = np.empty(newcap, dtype=np.int64)
                grown2[:p0] = nodes[:p0]
                nodes = grown2
                grown3 = np.empty(newcap, dtype=np.int64)
                grown3[:p0] = pedges[:p0]
                pedges = grown3
            c = child % K
            o = rec_off[child]
            for z in range(ln):
                nodes[p0 + z] = cnodes[c, o + z]
                pedges[p0 + z] = cedges[c, o + z]
            ptr[child + 1] = p0 + ln
            longest = max(longest, ln)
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
    pops = 0
    for c in range(K):
        pops += counters[c, 1]
    return (depth[:count], parent[:count], centre[:count], status[:count], pcost[:count],
            ptr[:count + 1], nodes[:ptr[count]], pedges[:ptr[count]], obst_ptr[:count + 1],
            obst_edges[:obst_ptr[count]], pops)
