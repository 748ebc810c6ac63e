"""Numba kernels.  They import only numpy, numba and math, never validate,
never take Python objects, and write into preallocated outputs.

Shared by the visibility kernels (``los.py``, ``gate.py``):

:func:`collect_edges`
    Turns one observer's visible-cell window into the undirected edges whose
    two end cells are both visible.
"""

from __future__ import annotations

from numba import njit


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
