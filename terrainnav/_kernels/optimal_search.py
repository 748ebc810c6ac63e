"""Numba kernels shared by the Bayes-optimal policy's passes: regions, worlds, bounds.

Imports only numpy, numba and math.  The vocabulary (classes, knowledge
states ``(a, b)``, walkable edges, triggers, worlds) is that of
``terrainnav._kernels.optimal``.

:func:`keep_triggers` is the pruning both passes share.  From an entry ``e``
of state ``K`` a trigger ``u`` can start an optimal route only if
``d_K(e, u) + LB_K(u) <= UB_K(e)``, where ``UB_K(e)`` is the cost of the
*sure* route (edges open in every world consistent with ``K``, a policy the
agent can always follow, so ``V_K(e) <= UB_K(e)``) and ``LB_K(u)`` the
*optimistic* distance (every edge not known or bound to be blocked counted
open, a lower bound of the cost from ``u`` in every consistent world).  A
trigger that fails this for every entry is dropped: no state is created
through it and its seed stays ``inf``, which leaves every entry's value
unchanged.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

INF = math.inf


@njit(cache=True, nogil=True)
def walkable(c, a, b):
    if c == -1:
        return True
    if c < 0:
        return False
    bit = np.int64(1) << c
    return (a & bit) != 0 and (b & bit) == 0


@njit(cache=True, nogil=True)
def find(arr, lo, hi, x):
    """Index of ``x`` in the sorted slice ``arr[lo:hi]``, or -1."""
    end = hi
    while lo < hi:
        mid = (lo + hi) >> 1
        if arr[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    if lo < end and arr[lo] == x:
        return lo
    return -1


@njit(cache=True, nogil=True)
def region(indptr, indices, edge_id, ecls, ncls, goal, a, b, srcs, mark, trg, stamp, queue, trig):
    """Nodes reachable from ``srcs`` in state ``(a, b)`` without passing a trigger.

    Marks every node met with ``mark[v] = stamp`` and the triggers also with
    ``trg[v] = stamp``; writes the non-trigger nodes (sources and goal
    included) to ``queue`` and the triggers to ``trig``.  Returns their counts.
    """
    nq = 0
    nt = 0
    for i in range(len(srcs)):
        s = srcs[i]
        if mark[s] != stamp:
            mark[s] = stamp
            queue[nq] = s
            nq += 1
    h = 0
    while h < nq:
        x = queue[h]
        h += 1
        if x == goal:
            continue
        for k in range(indptr[x], indptr[x + 1]):
            if not walkable(ecls[edge_id[k]], a, b):
                continue
            y = indices[k]
            if mark[y] == stamp:
                continue
            mark[y] = stamp
            if y != goal and (ncls[y] & ~a) != 0:
                trg[y] = stamp
                trig[nt] = y
                nt += 1
            else:
                queue[nq] = y
                nq += 1
    return nq, nt


@njit(cache=True, nogil=True)
def consistent(wstat, a, b, out):
    """Write the indices of the worlds consistent with ``(a, b)`` to ``out``; return how many."""
    n = 0
    for w in range(len(wstat)):
        if (wstat[w] & a) == b:
            out[n] = w
            n += 1
    return n


@njit(cache=True, nogil=True)
def outcomes(wstat, wprob, ys, r, okey, omass):
    """The distinct ``wstat & r`` over the worlds ``ys`` (sorted) and their weights; returns how many."""
    ny = len(ys)
    tmp = np.empty(ny, dtype=np.int64)
    for i in range(ny):
        tmp[i] = wstat[ys[i]] & r
    idx = np.argsort(tmp, kind="mergesort")
    k = -1
    last = np.int64(0)
    for i in range(ny):
        key = tmp[idx[i]]
        if k < 0 or key != last:
            k += 1
            okey[k] = key
            omass[k] = 0.0
            last = key
        omass[k] += wprob[ys[idx[i]]]
    return k + 1


@njit(cache=True, nogil=True)
def push(hk, hv, size, key, val):
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if hk[p] <= key:
            break
        hk[i] = hk[p]
        hv[i] = hv[p]
        i = p
    hk[i] = key
    hv[i] = val
    return size + 1


@njit(cache=True, nogil=True)
def pop(hk, hv, size):
    key, val = hk[0], hv[0]
    size -= 1
    lk, lv = hk[size], hv[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and hk[c + 1] < hk[c]:
            c += 1
        if hk[c] >= lk:
            break
        hk[i] = hk[c]
        hv[i] = hv[c]
        i = c
    if size > 0:
        hk[i] = lk
        hv[i] = lv
    return key, val, size




@njit(cache=True, nogil=True)
def goal_dist(rptr, rtail, rcost, redge, ecls, open_bits, goal, dist, hk, hv):
    """Reverse Dijkstra from ``goal`` over the edges open in every world (``ecls == -1``)
    or whose class bit is set in ``open_bits``; ``dist`` is overwritten."""
    dist[:] = INF
    dist[goal] = 0.0
    size = push(hk, hv, 0, 0.0, goal)
    while size > 0:
        d, x, size = pop(hk, hv, size)
        if d > dist[x]:
            continue
        for k in range(rptr[x], rptr[x + 1]):
            c = ecls[redge[k]]
            if c == -2 or (c >= 0 and ((open_bits >> c) & 1) == 0):
                continue
            v = rtail[k]
            nd = d + rcost[k]
            if nd < dist[v]:
                dist[v] = nd
                size = push(hk, hv, size, nd, v)


@njit(cache=True, nogil=True)
def keep_triggers(indptr, indices, cost, edge_id, rptr, rtail, rcost, redge, ecls, goal, a, b, anyb, allb,
                  srcs, mark, trg, stamp, trig, nt, dsure, dopt, dfw, hk, hv, keep):
    """``keep[i]``: trigger ``trig[i]`` may start an optimal route from some source (module docstring).

    ``anyb`` / ``allb`` are the classes blocked in some / every consistent
    world; ``mark``/``trg`` hold the region of ``srcs`` at ``stamp``.
    """
    sure_bits = (a & ~b) | (~a & ~anyb)
    goal_dist(rptr, rtail, rcost, redge, ecls, sure_bits, goal, dsure, hk, hv)
    worst = 0.0
    for i in range(len(srcs)):
        ub = dsure[srcs[i]]
        if ub == INF:
            keep[:nt] = True
            return
        worst = max(worst, ub)
    goal_dist(rptr, rtail, rcost, redge, ecls, ~b & ~allb, goal, dopt, hk, hv)
    dfw[:] = INF
    size = 0
    for i in range(len(srcs)):
        e = srcs[i]
        dfw[e] = -dsure[e]
        size = push(hk, hv, size, dfw[e], e)
    while size > 0:
        d, x, size = pop(hk, hv, size)
        if d > dfw[x] or trg[x] == stamp or x == goal:
            continue
        for k in range(indptr[x], indptr[x + 1]):
            y = indices[k]
            if mark[y] != stamp or not walkable(ecls[edge_id[k]], a, b):
                continue
            nd = d + cost[k]
            if nd < dfw[y]:
                dfw[y] = nd
                size = push(hk, hv, size, nd, y)
    tol = 1e-9 * (1.0 + worst)
    for i in range(nt):
        u = trig[i]
        keep[i] = dfw[u] + dopt[u] <= tol


@njit(cache=True, nogil=True)
def reaches(indptr, indices, edge_id, edge_bits, closed, worlds, root, target, out):
    """``out[i]``: ``root`` reaches ``target`` in world ``worlds[i]`` (edge ``e`` is blocked there when
    ``closed[e]`` or ``edge_bits[e] & worlds[i] != 0``); a breadth-first search per world."""
    n = len(indptr) - 1
    seen = np.zeros(n, dtype=np.int64)
    queue = np.empty(n, dtype=np.int64)
    for i in range(len(worlds)):
        w = worlds[i]
        stamp = i + 1
        seen[root] = stamp
        queue[0] = root
        nq = 1
        h = 0
        found = root == target
        while h < nq and not found:
            x = queue[h]
            h += 1
            for k in range(indptr[x], indptr[x + 1]):
                e = edge_id[k]
                if closed[e] or (edge_bits[e] & w) != 0:
                    continue
                y = indices[k]
                if seen[y] != stamp:
                    if y == target:
                        found = True
                        break
                    seen[y] = stamp
                    queue[nq] = y
                    nq += 1
        out[i] = found
