"""Numba kernels of the Bayes-optimal policy: knowledge states found forward, solved backward.

Imports only numpy, numba and math; no kernel validates its input (the
wrappers in ``terrainnav.planning.optimal_table`` do).

Vocabulary (the graph is the CSR of ``docs/conventions.md``):

- an edge *class* is a set of uncertain edges that are blocked or open
  together in every world; ``ecls[e]`` is the class of undirected edge ``e``,
  ``-1`` for an edge open in every world, ``-2`` for one blocked in every world;
- ``ncls[v]`` is the bit set of the classes node ``v`` sees;
- a *knowledge state* is ``(a, b)``: ``a`` the bit set of the classes observed,
  ``b`` (a subset of ``a``) those seen blocked.  Its key is ``a << SHIFT | b``;
- in state ``(a, b)`` an edge is walkable when it is open in every world or
  its class is in ``a`` and not in ``b``; a node is a *trigger* when it sees a
  class not in ``a`` (standing there reveals something), except the goal,
  where a mission ends;
- a world is a bit set over classes (``wstat``, its classes that are
  blocked) with a weight ``wprob``; the worlds given are those of the support
  (the prior conditioned on the start reaching the goal).

The value ``V_K(v)`` of a non-trigger node ``v`` in state ``K`` is the
least over walkable edges ``v -> u`` of ``cost + W_K(u)``, where ``W_K(u) =
V_K(u)`` for a non-trigger ``u``, 0 at the goal, and for a trigger the
expectation over what ``u`` reveals of ``V_K'(u)`` in the (strictly more
informed) successor state ``K'``.  For one state that is a shortest-path
problem: a reverse Dijkstra seeded at the goal and at the triggers
(:func:`solve_one`).  Both passes drop the triggers that cannot start an
optimal route (``optimal_search.keep_triggers``) when ``prune`` is set.

The graph comes as ``indptr, indices, cost, edge_id`` (forward CSR) and
``rptr, rtail, rcost, redge`` (the arcs entering each node: tail, cost, edge).
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.typed import Dict

from .optimal_search import INF, consistent, find, keep_triggers, outcomes, pop, push, region, walkable

#: A state's key is ``a << SHIFT | b``, so at most SHIFT classes.
SHIFT = 31


@njit(cache=True, nogil=True)
def _kept(indptr, indices, cost, edge_id, rptr, rtail, rcost, redge, ecls, goal, prune, a, b, wstat, ys,
          srcs, mark, trg, stamp, trig, nt, dsure, dopt, dfw, hk, hv, keep):
    """Reorder ``trig[:nt]``: the triggers :func:`keep_triggers` keeps first (all without ``prune``),
    then the others, each part in its order; return how many are kept."""
    if not prune or len(ys) == 0:
        return nt
    anyb = np.int64(0)
    allb = np.int64(-1)
    for i in range(len(ys)):
        anyb |= wstat[ys[i]]
        allb &= wstat[ys[i]]
    keep_triggers(indptr, indices, cost, edge_id, rptr, rtail, rcost, redge, ecls, goal, a, b, anyb, allb,
                  srcs, mark, trg, stamp, trig, nt, dsure, dopt, dfw, hk, hv, keep)
    dropped = trig[:nt][~keep[:nt]].copy()
    m = 0
    for i in range(nt):
        if keep[i]:
            trig[m] = trig[i]
            m += 1
    trig[m:nt] = dropped
    return m


@njit(cache=True, nogil=True)
def _popcount(x):
    n = 0
    while x:
        x &= x - 1
        n += 1
    return n


@njit(cache=True, nogil=True)
def _grow(a, n):
    out = np.empty(max(2 * len(a), n), dtype=a.dtype)
    out[:len(a)] = a
    return out


@njit(cache=True, nogil=True)
def _entries(ehead, enext, enode, s, mark, stamp, out):
    """Write state ``s``'s entry nodes (its linked list, each node once) to ``out``; their count."""
    k = 0
    j = ehead[s]
    while j >= 0:
        v = enode[j]
        if mark[v] != stamp:
            mark[v] = stamp
            out[k] = v
            k += 1
        j = enext[j]
    return k


@njit(cache=True)
def discover(indptr, indices, cost, edge_id, rptr, rtail, rcost, redge, ecls, ncls, goal, prune, wstat, wprob,
             root_a, root_b, root_node, max_states):
    """Every knowledge state reachable from the roots, each with its entry nodes.

    The roots are states ``(root_a[i], root_b[i])`` entered at ``root_node``.
    A state ``K`` entered at nodes ``E`` leads, at each trigger ``u`` of its
    region, to one state ``K'`` per outcome of positive weight of what ``u``
    reveals, entered at ``u``.  States are processed in order of the number of
    classes known (every successor knows more), so a state's entries are
    complete when it is processed.

    Returns ``(n_states, a, b, entry_ptr, entry_node)`` with states in the
    order found and each state's entry nodes sorted and unique; when more
    than ``max_states`` states exist, stops and returns ``n_states =
    max_states + 1`` and empty arrays.  Allocates its outputs (their sizes
    are known only at the end).
    """
    n = len(indptr) - 1
    table = Dict.empty(key_type=types.int64, value_type=types.int64)
    cap = 1024
    sa = np.empty(cap, dtype=np.int64)
    sb = np.empty(cap, dtype=np.int64)
    snext = np.empty(cap, dtype=np.int64)
    ehead = np.empty(cap, dtype=np.int64)
    ecap = 4096
    enode = np.empty(ecap, dtype=np.int64)
    enext = np.empty(ecap, dtype=np.int64)
    ne = 0
    lhead = np.full(SHIFT + 2, -1, dtype=np.int64)
    ltail = np.full(SHIFT + 2, -1, dtype=np.int64)
    ns = 0
    empty = np.empty(0, dtype=np.int64)
    for i in range(len(root_a)):
        key = (root_a[i] << SHIFT) | root_b[i]
        t = ns
        table[key] = t
        sa[t] = root_a[i]
        sb[t] = root_b[i]
        snext[t] = -1
        lev = _popcount(root_a[i])
        if ltail[lev] < 0:
            lhead[lev] = t
        else:
            snext[ltail[lev]] = t
        ltail[lev] = t
        enode[ne] = root_node
        enext[ne] = -1
        ehead[t] = ne
        ne += 1
        ns += 1
    mark = np.zeros(n, dtype=np.int64)
    trg = np.zeros(n, dtype=np.int64)
    stamp = 0
    queue = np.empty(n, dtype=np.int64)
    trig = np.empty(n, dtype=np.int64)
    srcs = np.empty(n, dtype=np.int64)
    ys = np.empty(len(wstat), dtype=np.int64)
    okey = np.empty(len(wstat), dtype=np.int64)
    omass = np.empty(len(wstat), dtype=np.float64)
    dsure = np.empty(n)
    dopt = np.empty(n)
    dfw = np.empty(n)
    keep = np.ones(n, dtype=np.bool_)
    hk = np.empty(len(indices) + n + 1)
    hv = np.empty(len(indices) + n + 1, dtype=np.int64)
    for lev in range(SHIFT + 2):
        s = lhead[lev]
        while s >= 0:
            a, b = sa[s], sb[s]
            stamp += 1
            k = _entries(ehead, enext, enode, s, mark, stamp, srcs)
            stamp += 1
            nq, nt = region(indptr, indices, edge_id, ecls, ncls, goal, a, b, srcs[:k], mark, trg, stamp,
                            queue, trig)
            if nt > 0:
                ny = consistent(wstat, a, b, ys)
                nt = _kept(indptr, indices, cost, edge_id, rptr, rtail, rcost, redge, ecls, goal, prune, a, b,
                           wstat, ys[:ny], srcs[:k], mark, trg, stamp, trig, nt, dsure, dopt, dfw, hk, hv, keep)
            if nt > 0:
                rr = np.empty(nt, dtype=np.int64)
                for i in range(nt):
                    rr[i] = ncls[trig[i]] & ~a
                idx = np.argsort(rr, kind="mergesort")
                i = 0
                while i < nt:
                    r = rr[idx[i]]
                    i2 = i
                    while i2 < nt and rr[idx[i2]] == r:
                        i2 += 1
                    no = outcomes(wstat, wprob, ys[:ny], r, okey, omass)
                    for o in range(no):
                        a2 = a | r
                        b2 = b | okey[o]
                        key = (a2 << SHIFT) | b2
                        t = np.int64(-1)
                        if key in table:
                            t = table[key]
                        if t < 0:
                            if ns >= max_states:
                                return max_states + 1, empty, empty, empty, empty
                            t = ns
                            if t >= len(sa):
                                sa = _grow(sa, t + 1)
                                sb = _grow(sb, t + 1)
                                snext = _grow(snext, t + 1)
                                ehead = _grow(ehead, t + 1)
                            table[key] = t
                            sa[t] = a2
                            sb[t] = b2
                            snext[t] = -1
                            ehead[t] = -1
                            lv = _popcount(a2)
                            if ltail[lv] < 0:
                                lhead[lv] = t
                            else:
                                snext[ltail[lv]] = t
                            ltail[lv] = t
                            ns += 1
                        for q in range(i, i2):
                            if ne >= len(enode):
                                enode = _grow(enode, ne + 1)
                                enext = _grow(enext, ne + 1)
                            enode[ne] = trig[idx[q]]
                            enext[ne] = ehead[t]
                            ehead[t] = ne
                            ne += 1
                    i = i2
            s = snext[s]
    # entries: one sorted, unique run per state
    ptr = np.zeros(ns + 1, dtype=np.int64)
    out = np.empty(ne, dtype=np.int64)
    m = 0
    buf = np.empty(n, dtype=np.int64)
    for s in range(ns):
        stamp += 1
        k = _entries(ehead, enext, enode, s, mark, stamp, buf)
        out[m:m + k] = np.sort(buf[:k])
        m += k
        ptr[s + 1] = m
    return ns, sa[:ns].copy(), sb[:ns].copy(), ptr, out[:m].copy()


@njit(cache=True, nogil=True)
def solve_one(indptr, indices, cost, edge_id, rptr, rtail, rcost, redge, ecls, ncls, goal, prune, wstat, wprob,
              keys, eptr, enode, evalue, a, b, srcs, mark, trg, stamp, queue, trig, ys, okey, omass,
              dist, nxt, hk, hv, dsure, dopt, dfw, keep):
    """``V_K`` on the region of ``srcs`` in state ``K = (a, b)``: ``dist`` and the next node ``nxt``.

    ``keys`` are the sorted state keys, ``eptr``/``enode``/``evalue`` each
    state's entry nodes (sorted) and their values, filled for every state
    more informed than ``K``.  ``dist`` must be ``inf`` and ``nxt`` -1 on
    entry; the caller resets ``queue[:nq]`` and ``trig[:nt]`` afterwards
    (``trig`` holds every trigger of the region, kept or not).
    Returns ``(nq, nt, missing)``, ``missing`` counting triggers whose
    successor state or entry is not in the table (their seed stays ``inf``).
    """
    nq, nt = region(indptr, indices, edge_id, ecls, ncls, goal, a, b, srcs, mark, trg, stamp, queue, trig)
    missing = 0
    size = 0
    ny = consistent(wstat, a, b, ys) if nt > 0 else 0
    # the kept triggers come first in trig, the dropped ones after them (seeds left at inf)
    kt = nt
    if nt > 0:
        kt = _kept(indptr, indices, cost, edge_id, rptr, rtail, rcost, redge, ecls, goal, prune, a, b, wstat,
                   ys[:ny], srcs, mark, trg, stamp, trig, nt, dsure, dopt, dfw, hk, hv, keep)
    if kt > 0:
        nt0 = nt
        nt = kt
        rr = np.empty(nt, dtype=np.int64)
        for i in range(nt):
            rr[i] = ncls[trig[i]] & ~a
        idx = np.argsort(rr, kind="mergesort")
        ot = np.empty(ny, dtype=np.int64)
        i = 0
        while i < nt:
            r = rr[idx[i]]
            i2 = i
            while i2 < nt and rr[idx[i2]] == r:
                i2 += 1
            no = outcomes(wstat, wprob, ys[:ny], r, okey, omass)
            tot = 0.0
            for o in range(no):
                tot += omass[o]
                ot[o] = find(keys, 0, len(keys), ((a | r) << SHIFT) | (b | okey[o]))
            for q in range(i, i2):
                y = trig[idx[q]]
                w = 0.0 if no > 0 else INF
                missing += 1 if no == 0 else 0
                for o in range(no):
                    t = ot[o]
                    j = -1 if t < 0 else find(enode, eptr[t], eptr[t + 1], y)
                    if j < 0:
                        missing += 1
                        w = INF
                        break
                    w += omass[o] / tot * evalue[j]
                if w < INF:
                    dist[y] = w
                    size = push(hk, hv, size, w, y)
            i = i2
        nt = nt0
    if mark[goal] == stamp:
        dist[goal] = 0.0
        size = push(hk, hv, size, 0.0, goal)
    while size > 0:
        d, x, size = pop(hk, hv, size)
        if d > dist[x]:
            continue
        for k in range(rptr[x], rptr[x + 1]):
            v = rtail[k]
            if mark[v] != stamp or trg[v] == stamp or v == goal:
                continue
            if not walkable(ecls[redge[k]], a, b):
                continue
            nd = d + rcost[k]
            if nd < dist[v]:
                dist[v] = nd
                nxt[v] = x
                size = push(hk, hv, size, nd, v)
    return nq, nt, missing


@njit(cache=True)
def solve_all(indptr, indices, cost, edge_id, rptr, rtail, rcost, redge, ecls, ncls, goal, prune, wstat, wprob,
              keys, eptr, enode, order):
    """The value of every state at each of its entry nodes, states taken in ``order``
    (most informed first).  Returns ``(evalue, missing)``."""
    n = len(indptr) - 1
    evalue = np.full(len(enode), INF)
    mark = np.zeros(n, dtype=np.int64)
    trg = np.zeros(n, dtype=np.int64)
    queue = np.empty(n, dtype=np.int64)
    trig = np.empty(n, dtype=np.int64)
    ys = np.empty(len(wstat), dtype=np.int64)
    okey = np.empty(len(wstat), dtype=np.int64)
    omass = np.empty(len(wstat), dtype=np.float64)
    dist = np.full(n, INF)
    nxt = np.full(n, -1, dtype=np.int64)
    hk = np.empty(len(indices) + n + 1, dtype=np.float64)
    hv = np.empty(len(indices) + n + 1, dtype=np.int64)
    dsure = np.empty(n)
    dopt = np.empty(n)
    dfw = np.empty(n)
    keep = np.ones(n, dtype=np.bool_)
    missing = 0
    for i in range(len(order)):
        s = order[i]
        a = keys[s] >> SHIFT
        b = keys[s] & ((np.int64(1) << SHIFT) - 1)
        srcs = enode[eptr[s]:eptr[s + 1]]
        nq, nt, miss = solve_one(indptr, indices, cost, edge_id, rptr, rtail, rcost, redge, ecls, ncls, goal,
                                 prune, wstat, wprob, keys, eptr, enode, evalue, a, b, srcs, mark, trg, i + 1,
                                 queue, trig, ys, okey, omass, dist, nxt, hk, hv, dsure, dopt, dfw, keep)
        missing += miss
        for j in range(eptr[s], eptr[s + 1]):
            evalue[j] = dist[enode[j]]
        for j in range(nq):
            dist[queue[j]] = INF
            nxt[queue[j]] = -1
        for j in range(nt):
            dist[trig[j]] = INF
    return evalue, missing
