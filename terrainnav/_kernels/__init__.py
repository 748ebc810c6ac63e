"""Numba kernels.  They import only numpy, numba and math, never validate,
never take Python objects, and write into preallocated outputs.

Shared by the visibility kernels (``los.py``, ``gate.py``):

:func:`collect_edges`
    Turns one observer's visible-cell window into the undirected edges whose
    two end cells are both visible.
:func:`observer_row`
    The same plus the observer's incident edges, sorted and unique: one row
    of the visibility matrix.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


def _prefer_wide_vectors():
    """Let LLVM use 512-bit vectors on CPUs with AVX-512, where numba's CPU model prefers 256.

    The float32 bound updates of the total viewshed's sweep run 16 lanes
    wide instead of 8: the 1024² benchmark takes 4-6 % less time
    (docs/performance.md).  No result changes: no kernel uses fastmath, so
    every float operation is the same IEEE one at any width, and every sum
    the kernels vectorise is of integers.  It takes effect when it runs
    before numba's first compilation in the process (any kernel's first call
    comes after this module's import); a ``NUMBA_CPU_FEATURES`` of the
    user's own is left alone.
    """
    from numba.core import config
    from numba.core.codegen import get_host_cpu_features

    if config.CPU_FEATURES is not None:
        return
    features = get_host_cpu_features()  # what numba uses by default ('' when LLVM cannot tell)
    if "+avx512f" in features.split(","):
        config.CPU_FEATURES = features + ",-prefer-256-bit"


_prefer_wide_vectors()


@njit(cache=True, nogil=True)
def collect_edges(vis, rlo, clo, node_of_cell, node_rc, indptr, indices, edge_id, out):
    """Write the ids of edges with both ends visible into ``out``; return how many.

    ``vis[i, j]`` is the visibility of cell ``(rlo + i, clo + j)``; cells
    outside the window are invisible.  Each edge is written once (from its
    end with the smaller node id).  ``out`` must hold at least the number of
    directed edges leaving the visible cells.
    """
    wh, ww = vis.shape
    n = 0
    for i in range(wh):
        for j in range(ww):
            if not vis[i, j]:
                continue
            u = node_of_cell[rlo + i, clo + j]
            if u < 0:
                continue
            for k in range(indptr[u], indptr[u + 1]):
                v = indices[k]
                if v <= u:
                    continue
                vi = node_rc[v, 0] - rlo
                vj = node_rc[v, 1] - clo
                if 0 <= vi < wh and 0 <= vj < ww and vis[vi, vj]:
                    out[n] = edge_id[k]
                    n += 1
    return n


@njit(cache=True, nogil=True)
def collect_grid_edges(vis, rlo, clo, fwd_off, fwd_eid, out):
    """:func:`collect_edges` for graphs whose edges join 8-neighbour cells.

    ``fwd_eid[r, c, k]`` is the edge from cell ``(r, c)`` (its smaller node)
    to cell ``(r, c) + fwd_off[k]``, or -1: one table lookup per offset
    instead of walking the CSR arcs.
    """
    wh, ww = vis.shape
    K = fwd_off.shape[0]
    n = 0
    # the window read 8 cells at a time: runs of invisible cells are skipped a
    # word at a time (cells are still visited in raster order)
    flat = vis.ravel()
    nw = flat.size // 8
    words = flat[:nw * 8].view(np.uint64)
    for w in range(nw + 1):
        if w < nw and words[w] == 0:
            continue
        f0 = 8 * w
        i = f0 // ww
        j = f0 - i * ww
        for f in range(f0, min(f0 + 8, flat.size)):
            if flat[f]:
                for k in range(K):
                    e = fwd_eid[rlo + i, clo + j, k]
                    if e < 0:
                        continue
                    vi = i + fwd_off[k, 0]
                    vj = j + fwd_off[k, 1]
                    if 0 <= vi < wh and 0 <= vj < ww and vis[vi, vj]:
                        out[n] = e
                        n += 1
            j += 1
            if j == ww:
                j = 0
                i += 1
    return n


@njit(cache=True, nogil=True)
def observer_window(H, W, r0, c0, half_r, half_c):
    """``(rlo, clo, vis)``: the corner of observer ``(r0, c0)``'s window of half-size
    ``(half_r, half_c)``, clipped to the ``H x W`` grid, and a zeroed bool grid of its size."""
    rlo = max(0, r0 - half_r)
    clo = max(0, c0 - half_c)
    vis = np.zeros((min(H, r0 + half_r + 1) - rlo, min(W, c0 + half_c + 1) - clo), dtype=np.bool_)
    return rlo, clo, vis


@njit(cache=True, nogil=True)
def observer_row(vis, rlo, clo, u0, node_of_cell, node_rc, indptr, indices, edge_id, fwd_off, fwd_eid,
                 trusted, out):
    """One visibility row into ``out`` (sorted, unique, incident edges of ``u0`` added).

    With a forward-edge table (``fwd_off`` non-empty) the edges are read from
    it, else from the CSR arcs.  On a grid graph numbered in raster order the
    collected ids are already sorted and hold the incident edges (the 8
    neighbours are always visible); ``trusted`` says the caller has checked
    that, and skips the checks.  Otherwise they run, and the sort only when
    needed.
    """
    if fwd_off.shape[0] > 0:
        n = collect_grid_edges(vis, rlo, clo, fwd_off, fwd_eid, out)
    else:
        n = collect_edges(vis, rlo, clo, node_of_cell, node_rc, indptr, indices, edge_id, out)
    if trusted:
        return n
    ordered = True
    for i in range(1, n):
        if out[i] <= out[i - 1]:
            ordered = False
            break
    for k in range(indptr[u0], indptr[u0 + 1]):
        e = edge_id[k]
        found = False
        if ordered:
            i = np.searchsorted(out[:n], e)
            found = i < n and out[i] == e
        else:
            for i in range(n):
                if out[i] == e:
                    found = True
                    break
        if not found:
            out[n] = e
            n += 1
            ordered = False
    if ordered or n == 0:
        return n
    row = out[:n]
    row.sort()
    m = 1
    for i in range(1, n):
        if row[i] != row[m - 1]:
            row[m] = row[i]
            m += 1
    return m


@njit(cache=True, parallel=True)
def compact_rows(buf, counts, offsets, out):
    """Copy ``buf[b, :counts[b]]`` to ``out[offsets[b]:]`` for every row ``b``."""
    for b in prange(len(counts)):
        o = offsets[b]
        for i in range(counts[b]):
            out[o + i] = buf[b, i]


@njit(cache=True, nogil=True)
def scan_heights(h):
    """One pass over ``h``: (index of the first infinite value or -1, max |finite value|).

    The pass compares the IEEE bit patterns of ``|v|`` as integers (their order
    is the order of the values; NaN patterns lie above infinity's and are
    skipped), so it vectorises; only when an infinity turns up is it located
    by a second pass.
    """
    flat = h.ravel()
    bits = flat.view(np.int64)
    inf_bits = 0x7FF0000000000000
    mask = 0x7FFFFFFFFFFFFFFF
    m = 0
    for i in range(bits.size):
        b = bits[i] & mask
        m = max(m, b if b <= inf_bits else 0)
    if m < inf_bits:
        return -1, np.array([m]).view(np.float64)[0]
    first = -1
    mf = 0.0
    for i in range(flat.size):
        v = flat[i]
        if v == np.inf or v == -np.inf:
            if first < 0:
                first = i
        elif v == v and abs(v) > mf:
            mf = abs(v)
    return first, mf
