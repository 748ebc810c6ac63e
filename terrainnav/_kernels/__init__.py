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
def observer_row(vis, rlo, clo, u0, node_of_cell, node_rc, indptr, indices, edge_id, out):
    """One visibility row into ``out`` (sorted, unique, incident edges of ``u0`` added).

    On a grid graph numbered in raster order the collected ids are already
    sorted and hold the incident edges (the 8 neighbours are always
    visible), so the sort only runs for other graphs.
    """
    n = collect_edges(vis, rlo, clo, node_of_cell, node_rc, indptr, indices, edge_id, out)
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
