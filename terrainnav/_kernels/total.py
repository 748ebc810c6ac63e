"""Total viewshed: how many cells every cell sees, exactly, without any viewshed grid.

``los``: the observer/target pairs are enumerated offset by offset
(:func:`los_count_offsets`).  For one offset ``(dr, dc)`` the crossings of the
sight line (docs/visibility.md) are the same for every observer, so they are
listed once and tested for a block of observers at a time (a grid row, or
several short rows joined): branch free over the whole block while at least
a third of its observers still see their target, then over the survivors
only, compacted after every crossing (the kernel of :mod:`.los_pairs`,
counting instead of writing a pair matrix).
When the observer and target heights are equal, the sight line from ``O`` to
``T`` is the one from ``T`` to ``O``: only the offsets of one half-plane are
tested and each visible pair counts for both ends.  When they differ, the
same half-plane is walked and each crossing, loaded and interpolated once, is
tested against both sight lines.

Work: one crossing test per (pair, crossing visited), so O(N R^2 c) for N
cells, range R cells and c crossings visited per pair (c is 1-3 for a hidden
pair, about 1.3 d for a visible pair at distance d); memory O(N) per task.

``gate``: one exact shadow-casting sweep per observer (:func:`.gate.gate_window`)
over its range window, O(N R^2).

Every function adds integers only, so the counts never depend on how the
work is split among threads.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .gate import gate_window
from .los_pairs import offset_crossings

#: Crossings tested for a whole row of observers before the survivors are compacted.
N_DENSE = 3
#: ... and further crossings while more than 1/DENSE_SHARE of the row's observers still see their target.
DENSE_SHARE = 3
#: Observers tested together (a block of the flat run of cells, see :func:`_count_offset`).
SPAN = 4096
#: Rows with at least this many observers are blocks of their own.
ROW_RUN = 64


@njit(cache=True, nogil=True)
def _count_offset(h, dr, dc, oh, th, tol, kcurv, d2m, symmetric, two_way, acc):
    """Add 1 to ``acc[O]`` for every visible pair ``(O, T = O + (dr, dc))``.

    With ``symmetric`` (equal heights) a visible pair also adds 1 to
    ``acc[T]``; with ``two_way`` (unequal heights) the sight line from ``T``
    to ``O`` is tested too, on the same crossings, and adds 1 to ``acc[T]``.
    """
    H, W = h.shape
    adr = abs(dr)
    adc = abs(dc)
    r_lo = max(0, -dr)
    r_hi = min(H, H - dr)
    c_lo = max(0, -dc)
    c_hi = min(W, W - dc)
    if c_hi <= c_lo or r_hi <= r_lo:
        return
    if adr <= 1 and adc <= 1:  # neighbours: always visible between data cells
        for r0 in range(r_lo, r_hi):
            r1 = r0 + dr
            for c0 in range(c_lo, c_hi):
                if h[r0, c0] == h[r0, c0] and h[r1, c0 + dc] == h[r1, c0 + dc]:
                    acc[r0 * W + c0] += 1
                    if symmetric or two_way:
                        acc[r1 * W + c0 + dc] += 1
        return
    ra, ca, rb, cb, ff, tt, thr, order = offset_crossings(dr, dc, tol, kcurv, d2m)
    n = len(order)
    # flat offsets of each crossing's two cells from the row's first observer;
    # the rows are read as slices indexed by unsigned integers, so the inner
    # loops carry no negative-index checks and vectorise
    oa = np.empty(n, np.int64)
    ob = np.empty(n, np.int64)
    for i in range(n):
        oa[i] = ra[i] * W + ca[i]
        ob[i] = rb[i] * W + cb[i]
    hf = h.ravel()
    # the observers are taken one grid row at a time when rows are long; short
    # rows are joined into one flat run of cells, from the first row's first
    # observer to the last row's last, in blocks of up to SPAN cells, the cells
    # of the run outside the observer columns masked off (every cell a masked
    # one reads lies between what the first and the last observer read, so
    # inside the grid)
    first = r_lo * W + c_lo
    last = (r_hi - 1) * W + c_hi
    if c_hi - c_lo >= ROW_RUN:
        span = c_hi - c_lo
        step = W
    else:
        span = min(SPAN, last - first)
        step = span
    dT = dr * W + dc
    if two_way:
        # the same crossings seen from the target's end: t and threshold as
        # the offset (-dr, -dc) lists them (distance order reversed; crossings
        # tied in distance share their one cell)
        _, _, _, _, _, tt_b, thr_b, _ = offset_crossings(-dr, -dc, tol, kcurv, d2m)
        tt2 = tt_b[::-1].copy()
        thr2 = thr_b[::-1].copy()
    else:
        tt2 = tt
        thr2 = thr
    act = np.empty(span, np.uint64)
    ze = np.empty(span)
    dz = np.empty(span)
    alive = np.empty(span, np.uint8)
    s2 = span if two_way else 0
    act2 = np.empty(s2, np.uint64)
    ze2 = np.empty(s2)
    dz2 = np.empty(s2)
    alive2 = np.empty(s2, np.uint8)
    n_dense = min(n, N_DENSE)
    for base in range(first, last, step):
        nc = min(span, last - base)
        # every observer of the block against the first crossings, branch free;
        # nodata ends give NaN and are never alive
        zo_row = hf[base:base + nc]
        zt_row = hf[base + dT:base + dT + nc]
        c = base % W
        for j in range(nc):
            zo = zo_row[j]
            zt = zt_row[j]
            ze[j] = zo + oh
            dz[j] = zt + th - kcurv * d2m - (zo + oh)
            alive[j] = (zo == zo) & (zt == zt) & (c >= c_lo) & (c < c_hi)
            c += 1
            if c == W:
                c = 0
        if two_way:
            for j in range(nc):
                zo = zo_row[j]
                zt = zt_row[j]
                ze2[j] = zt + oh
                dz2[j] = zo + th - kcurv * d2m - (zt + oh)
                alive2[j] = alive[j]
        # ... and against the next ones while enough of the row still sees
        # its target: a dense pass costs less per test than a compacted one
        nalive = nc * (2 if two_way else 1)
        best_p = n_dense
        best_n = 0
        p = 0
        while p < n:
            i = order[p]
            A = hf[base + oa[i]:base + oa[i] + nc]
            B = hf[base + ob[i]:base + ob[i] + nc]
            f = ff[i]
            t = tt[i]
            e = thr[i]
            s = np.int64(0)
            if two_way:
                t2 = tt2[i]
                e2 = thr2[i]
                for j in range(nc):
                    a = A[j]
                    z = a + f * (B[j] - a)
                    v = alive[j] & np.uint8(not (z > ze[j] + t * dz[j] + e))
                    v2 = alive2[j] & np.uint8(not (z > ze2[j] + t2 * dz2[j] + e2))
                    alive[j] = v
                    alive2[j] = v2
                    s += v + v2
            else:
                for j in range(nc):
                    a = A[j]
                    z = a + f * (B[j] - a)
                    v = alive[j] & np.uint8(not (z > ze[j] + t * dz[j] + e))
                    alive[j] = v
                    s += v
            if p >= n_dense and nalive - s > best_n:
                best_n = nalive - s
                best_p = p
            nalive = s
            p += 1
            if nalive == 0 or (p >= n_dense and nalive * DENSE_SHARE < nc * (2 if two_way else 1)):
                break
        nact = np.int64(0)
        nact2 = np.int64(0)
        if nalive > 0:
            for j in range(nc):
                act[nact] = j
                nact += alive[j]
            if two_way:
                for j in range(nc):
                    act2[nact2] = j
                    nact2 += alive2[j]
        # the survivors against the other crossings, compacted after each.  The
        # crossing that hid the most targets of this block is tried first among
        # them in the next block: speed only, never the answer
        nact, best_p, best_n = _compact(hf, base, nc, oa, ob, ff, tt, thr, order, p, act, nact, ze, dz,
                                        best_p, best_n)
        if two_way:
            nact2, best_p, best_n = _compact(hf, base, nc, oa, ob, ff, tt2, thr2, order, p, act2, nact2, ze2,
                                             dz2, best_p, best_n)
        if best_p > n_dense:
            i = order[best_p]
            for q in range(best_p, n_dense, -1):
                order[q] = order[q - 1]
            order[n_dense] = i
        base1 = base + dT
        for m in range(nact):
            acc[base + np.int64(act[m])] += 1
        if symmetric:
            for m in range(nact):
                acc[base1 + np.int64(act[m])] += 1
        for m in range(nact2):
            acc[base1 + np.int64(act2[m])] += 1


@njit(cache=True, nogil=True)
def _compact(hf, base, nc, oa, ob, ff, tt, thr, order, p, act, nact, ze, dz, best_p, best_n):
    """The survivors ``act[:nact]`` of a block against the crossings ``order[p:]``, compacted after each.

    Returns the survivors left and the crossing (and its count) that hid the
    most of them, if more than ``best_n``.
    """
    n = len(order)
    while p < n and nact > 0:
        i = order[p]
        A = hf[base + oa[i]:base + oa[i] + nc]
        B = hf[base + ob[i]:base + ob[i] + nc]
        f = ff[i]
        t = tt[i]
        e = thr[i]
        m2 = 0
        for m in range(nact):
            j = act[m]
            a = A[j]
            z = a + f * (B[j] - a)
            act[m2] = j
            m2 += not (z > ze[j] + t * dz[j] + e)
        if nact - m2 > best_n:
            best_n = nact - m2
            best_p = p
        nact = m2
        p += 1
    return nact, best_p, best_n


@njit(cache=True, parallel=True)
def los_count_offsets(h, offs, oh, th, tol, kcurv, csr2, csc2, symmetric, two_way, acc):
    """Visible pairs of the offsets ``offs`` (int64, (K, 2)) added into ``acc`` (int32/int64, (T, H*W)).

    Task ``t`` takes every ``T``-th offset and adds into ``acc[t]`` only; the
    caller sums the rows.  Offsets must already be within range.  With
    ``symmetric`` (equal observer and target heights) or ``two_way`` (both
    directions of each pair tested together) pass one half-plane of offsets;
    otherwise every offset is one direction only.
    """
    n_task = acc.shape[0]
    for task in prange(n_task):
        for o in range(task, offs.shape[0], n_task):
            dr = offs[o, 0]
            dc = offs[o, 1]
            _count_offset(h, dr, dc, oh, th, tol, kcurv, dr * dr * csr2 + dc * dc * csc2, symmetric, two_way,
                          acc[task])


@njit(cache=True, parallel=True)
def gate_counts(h, obs_r, obs_c, oh, tol, rsr2, rsc2, range2, half_r, half_c, n_task, out):
    """``out[b]``: cells visible from observer ``b`` under ``gate`` (its range window only).

    ``n_task`` fixed tasks each take a contiguous run of observers and reuse
    one window buffer.
    """
    H, W = h.shape
    n = len(obs_r)
    wh = min(H, 2 * half_r + 1)
    ww = min(W, 2 * half_c + 1)
    for task in prange(n_task):
        buf = np.empty((wh, ww), np.bool_)
        for b in range(task * n // n_task, (task + 1) * n // n_task):
            r0 = obs_r[b]
            c0 = obs_c[b]
            rlo = max(0, r0 - half_r)
            clo = max(0, c0 - half_c)
            win = buf[:min(H, r0 + half_r + 1) - rlo, :min(W, c0 + half_c + 1) - clo]
            gate_window(h, r0, c0, h[r0, c0] + oh + tol, rsr2, rsc2, range2, rlo, clo, win)
            s = 0
            for i in range(win.shape[0]):
                for j in range(win.shape[1]):
                    if win[i, j]:
                        s += 1
            out[b] = s
