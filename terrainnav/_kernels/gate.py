"""The paper's visibility model (``gate``), exact per target cell.

Definition (see docs/visibility.md): cell ``(i, j)`` is the open unit square
centred on ``(i, j)``.  A cell *blocks* when its height exceeds the
observer's threshold ``thr`` (ground + observer height + tolerance; NaN,
i.e. nodata, never blocks).  Target ``T`` is visible from ``O`` when the
open segment between their centres passes through the interior of no
blocking cell other than ``T`` itself -- so sight reaches every cell up to
and including the first higher one, and a segment through a corner
slips between the two cells that touch it there.

Strategy: shadow casting per octant, exact.  In the octant whose major axis
distance is ``d >= 1`` and minor offset ``0 <= m <= d``, the segment to a
target ``(D, M)`` passes through the interior of cell ``(d, m)`` (``d < D``)
exactly when the slope ``M/D`` lies in the *open* interval
``((2m-1)/(2d+1), (2m+1)/(2d-1))``; cells of row ``D`` other than the target,
and cells outside the octant's triangle, are never crossed.  So we sweep the
rows outwards keeping the union of the open slope intervals of the blocking
cells seen so far, as integer fractions (no rounding anywhere): a target of
row ``D`` is visible when its slope is outside that union, then row ``D``'s
blocking cells join it.  Work per observer is O(cells in range).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from . import observer_row, observer_window


@njit(cache=True, nogil=True)
def _merge(un, ud, hn, hd, nu, ln, ld, gn, gd, nn, mn, md, xn, xd):
    """Union of two sorted lists of disjoint open intervals, into (mn, md, xn, xd).

    List A: ``(un/ud, hn/hd)[:nu]``; list B: ``(ln/ld, gn/gd)[:nn]``.  Intervals
    that only touch (``a.hi == b.lo``) stay apart: the point between is open.
    """
    i = 0
    j = 0
    nm = 0
    while i < nu or j < nn:
        if j >= nn or (i < nu and un[i] * ld[j] <= ln[j] * ud[i]):
            a_n, a_d, b_n, b_d = un[i], ud[i], hn[i], hd[i]
            i += 1
        else:
            a_n, a_d, b_n, b_d = ln[j], ld[j], gn[j], gd[j]
            j += 1
        if nm > 0 and a_n * xd[nm - 1] < xn[nm - 1] * a_d:
            if b_n * xd[nm - 1] > xn[nm - 1] * b_d:
                xn[nm - 1] = b_n
                xd[nm - 1] = b_d
        else:
            mn[nm] = a_n
            md[nm] = a_d
            xn[nm] = b_n
            xd[nm] = b_d
            nm += 1
    return nm


@njit(cache=True, nogil=True)
def gate_window(h, r0, c0, thr, rsr2, rsc2, range2, rlo, clo, out):
    """Gate viewshed of ``(r0, c0)`` over the window ``out`` (cells ``rlo.., clo..``).

    ``thr``: blocking threshold; ``rsr2, rsc2``: squared cell size in range
    units; ``range2``: squared range (inf: none).
    """
    H, W = h.shape
    wh, ww = out.shape
    out[:, :] = False
    for di in range(-1, 2):
        for dj in range(-1, 2):
            r = r0 + di
            c = c0 + dj
            if 0 <= r < H and 0 <= c < W and h[r, c] == h[r, c]:
                i = r - rlo
                j = c - clo
                if 0 <= i < wh and 0 <= j < ww:
                    out[i, j] = True
    cap = 4 * max(H, W) + 8
    un = np.empty(cap, np.int64)
    ud = np.empty(cap, np.int64)
    hn = np.empty(cap, np.int64)
    hd = np.empty(cap, np.int64)
    ln = np.empty(cap, np.int64)
    ld = np.empty(cap, np.int64)
    gn = np.empty(cap, np.int64)
    gd = np.empty(cap, np.int64)
    mn = np.empty(cap, np.int64)
    md = np.empty(cap, np.int64)
    xn = np.empty(cap, np.int64)
    xd = np.empty(cap, np.int64)
    for major in range(2):
        for sa in (1, -1):
            for sb in (1, -1):
                if major == 0:
                    dlim = H - 1 - r0 if sa > 0 else r0
                    mlim = W - 1 - c0 if sb > 0 else c0
                    maj2 = rsr2
                    min2 = rsc2
                else:
                    dlim = W - 1 - c0 if sa > 0 else c0
                    mlim = H - 1 - r0 if sb > 0 else r0
                    maj2 = rsc2
                    min2 = rsr2
                if range2 < np.inf:
                    dlim = min(dlim, int(math.floor(math.sqrt(range2 / maj2))) + 1)
                nu = 0
                for D in range(1, dlim + 1):
                    mtop = min(D, mlim)
                    # 1. targets of row D against the union of rows < D
                    if D >= 2:
                        p = 0
                        for m in range(mtop + 1):
                            if major == 0:
                                r = r0 + sa * D
                                c = c0 + sb * m
                            else:
                                r = r0 + sb * m
                                c = c0 + sa * D
                            z = h[r, c]
                            if z != z or D * D * maj2 + m * m * min2 > range2:
                                continue
                            while p < nu and hn[p] * D <= m * hd[p]:
                                p += 1
                            if p < nu and un[p] * D < m * ud[p]:
                                continue  # in shadow
                            i = r - rlo
                            j = c - clo
                            if 0 <= i < wh and 0 <= j < ww:
                                out[i, j] = True
                    # 2. row D's blocking cells join the union (runs merged)
                    nn = 0
                    run = False
                    for m in range(mtop + 1):
                        if major == 0:
                            z = h[r0 + sa * D, c0 + sb * m]
                        else:
                            z = h[r0 + sb * m, c0 + sa * D]
                        if z > thr:
                            if run:
                                gn[nn - 1] = 2 * m + 1
                            else:
                                ln[nn] = 2 * m - 1
                                ld[nn] = 2 * D + 1
                                gn[nn] = 2 * m + 1
                                gd[nn] = 2 * D - 1
                                nn += 1
                            run = True
                        else:
                            run = False
                    if nn:
                        nu = _merge(un, ud, hn, hd, nu, ln, ld, gn, gd, nn, mn, md, xn, xd)
                        un[:nu] = mn[:nu]
                        ud[:nu] = md[:nu]
                        hn[:nu] = xn[:nu]
                        hd[:nu] = xd[:nu]
                        # the whole octant [0, 1] in shadow: nothing further is visible
                        if un[0] < 0 and hn[0] > hd[0]:
                            break


@njit(cache=True, nogil=True)
def gate_observer(b, h, obs, obs_r, obs_c, oh, tol, rsr2, rsc2, range2, half_r, half_c,
        node_of_cell, node_rc, indptr, indices, edge_id, fwd_off, fwd_eid, trusted, counts, buf):
    """Observer ``b`` of :func:`gate_block`: its window's viewshed, then its visible edges into ``buf[b]``."""
    r0 = obs_r[b]
    c0 = obs_c[b]
    rlo, clo, vis = observer_window(h.shape[0], h.shape[1], r0, c0, half_r, half_c)
    gate_window(h, r0, c0, h[r0, c0] + oh + tol, rsr2, rsc2, range2, rlo, clo, vis)
    counts[b] = observer_row(vis, rlo, clo, obs[b], node_of_cell, node_rc, indptr, indices, edge_id,
                             fwd_off, fwd_eid, trusted, buf[b])


@njit(cache=True, parallel=True)
def gate_block(h, obs, obs_r, obs_c, oh, tol, rsr2, rsc2, range2, half_r, half_c,
        node_of_cell, node_rc, indptr, indices, edge_id, fwd_off, fwd_eid, trusted, counts, buf):
    """Visible edges of many observers at once (``prange``; one row of ``buf`` each)."""
    for b in prange(len(obs_r)):
        gate_observer(b, h, obs, obs_r, obs_c, oh, tol, rsr2, rsc2, range2, half_r, half_c,
                      node_of_cell, node_rc, indptr, indices, edge_id, fwd_off, fwd_eid, trusted, counts, buf)


@njit(cache=True, nogil=True)
def gate_serial(h, obs, obs_r, obs_c, oh, tol, rsr2, rsc2, range2, half_r, half_c,
        node_of_cell, node_rc, indptr, indices, edge_id, fwd_off, fwd_eid, trusted, counts, buf):
    """Like :func:`gate_block` without threads: for single on-demand rows (no thread-pool start-up)."""
    for b in range(len(obs_r)):
        gate_observer(b, h, obs, obs_r, obs_c, oh, tol, rsr2, rsc2, range2, half_r, half_c,
                      node_of_cell, node_rc, indptr, indices, edge_id, fwd_off, fwd_eid, trusted, counts, buf)


@njit(cache=True, parallel=True)
def gate_rows(h, obs_r, obs_c, oh, tol, rsr2, rsc2, range2, out):
    """Full gate viewsheds of many observers: ``out[b]`` is observer ``b``'s (H, W) grid."""
    for b in prange(len(obs_r)):
        r0 = obs_r[b]
        c0 = obs_c[b]
        gate_window(h, r0, c0, h[r0, c0] + oh + tol, rsr2, rsc2, range2, 0, 0, out[b])
