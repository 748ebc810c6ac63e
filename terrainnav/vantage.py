"""What places see: reveals along a route, vantage points, visibility statistics.

Plain NumPy over a :class:`~terrainnav.visibility.Visibility` and its
:class:`~terrainnav.graph.Graph`; no plotting.  The figures of
:mod:`terrainnav.plot`, the route exports of :mod:`terrainnav.export` and the
command line all draw on these.

Two questions about a route have their own functions:

- :func:`route_vantage_points`: where on the route the *most far-off edges*
  come into view first (a count of edges; what a preview marks);
- :func:`route_gains`: where on the route the view newly adds *utility*
  from edges the node does not touch (a weighted sum; what ``plan`` lists).
"""

from __future__ import annotations

import math

import numpy as np


def route_reveals(visibility, route, observed=None):
    """Edges each node of ``route`` is the first to reveal, walking in order.

    Parameters
    ----------
    visibility : Visibility
    route : sequence of int
        Node ids in walking order.
    observed : ndarray of bool, shape (n_edges,), optional
        Edges already seen before the route starts (not modified).

    Returns
    -------
    list of ndarray of int64
        ``out[i]``: undirected edge ids in ``vis(route[i])`` not seen at an earlier node.

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> g = Graph.from_edges(3, [(0, 1), (1, 2)], [1.0, 1.0])
    >>> [r.tolist() for r in route_reveals(Visibility.incident_only(g), [0, 1, 2])]
    [[0], [1], []]
    """
    seen = np.zeros(visibility.n_edges, dtype=bool) if observed is None else np.array(observed, dtype=bool)
    out = []
    for v in route:
        row = visibility.row(int(v))
        new = row[~seen[row]]
        seen[new] = True
        out.append(new)
    return out


def route_vantage_points(graph, visibility, route, k=3, observed=None, candidates=None, min_gap=None):
    """The (at most ``k``) nodes of ``route`` that reveal the most far-off edges first.

    Edges incident to a node do not count (every node sees those).  Returns
    ``[(step, node, revealed_edges), ...]`` in walking order; nodes revealing
    nothing beyond their own edges are never vantage points.  ``candidates``
    (node ids, e.g. ``Mission.vantage_points``) restricts the choice.  Two
    vantage points are at least ``min_gap`` steps apart along the route
    (default ``max(2, len(route) // 20)``), so they mark different places.

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> g = Graph.from_edges(4, [(0, 1), (1, 2), (2, 3)], [1.0, 1.0, 1.0])
    >>> vis = Visibility.from_lists(g, [[], [2], [], []])
    >>> [(s, v, e.tolist()) for s, v, e in route_vantage_points(g, vis, [0, 1, 2, 3])]
    [(1, 1, [1, 2])]
    """
    reveals = route_reveals(visibility, route, observed)
    far = [np.setdiff1d(r, graph.incident_edges(int(v))).size for v, r in zip(route, reveals)]
    allowed = None if candidates is None else {int(v) for v in candidates}
    ranked = sorted((i for i in range(len(route)) if far[i] > 0 and (allowed is None or int(route[i]) in allowed)),
                    key=lambda i: (-far[i], i))
    gap = max(2, len(route) // 20) if min_gap is None else int(min_gap)
    chosen = []
    for i in ranked:
        if len(chosen) == k:
            break
        if all(abs(i - j) >= gap for j in chosen):
            chosen.append(i)
    return [(i, int(route[i]), reveals[i]) for i in sorted(chosen)]


def route_gains(graph, visibility, path, utility, top=10, seen=None, step0=0):
    """Nodes of ``path`` whose view newly adds utility from edges not incident to them.

    Walking ``path`` in order (its last node, the goal, excluded), each node's
    gain is the summed ``utility`` of the edges it is the first to see, less
    the ones it touches.  Returns dicts ``node``, ``row``, ``col`` (grid
    graphs only), ``step`` and ``gain`` (rounded to 6 decimals), best first
    (ties: earlier on the route), at most ``top``; nodes with no gain are left out.
    ``seen`` (bool, per edge), when given, holds the edges already seen and
    receives the ones ``path`` sees (a tour's legs, one after the other);
    ``step0`` is added to the steps.

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> g = Graph.from_edges(4, [(0, 1), (1, 2), (2, 3)], [1.0, 1.0, 1.0])
    >>> vis = Visibility.from_lists(g, [[], [2], [], []])
    >>> route_gains(g, vis, np.array([0, 1, 2, 3]), np.array([0.0, 0.0, 0.5]))
    [{'node': 1, 'step': 1, 'gain': 0.5}]
    """
    seen = np.zeros(graph.n_edges, dtype=bool) if seen is None else seen
    out = []
    nodes = np.asarray(path, dtype=np.int64)[:-1]
    # only edges of positive utility can add a gain: ask the visibility for those alone
    indptr, indices = visibility.seen(nodes, visibility.targets(np.asarray(utility) > 0))
    for j, v in enumerate(nodes.tolist()):
        row = indices[indptr[j]:indptr[j + 1]]
        new = row[~seen[row]]
        seen[new] = True
        ends = graph.edges[new]
        remote = new[(ends[:, 0] != v) & (ends[:, 1] != v)]
        gain = float(utility[remote].sum())
        if gain > 0:
            out.append((gain, j, v))
    out.sort(key=lambda t: (-t[0], t[1]))
    return [{**_where(graph, v), "step": step0 + j, "gain": round(gain, 6)} for gain, j, v in out[:top]]


def _where(graph, v):
    if graph.node_rc is None:
        return {"node": int(v)}
    return {"node": int(v), "row": int(graph.node_rc[v, 0]), "col": int(graph.node_rc[v, 1])}


def far_counts(visibility, graph):
    """Edges each node sees beyond its own incident ones (``|vis(v)|`` minus the degree)."""
    return visibility.counts() - np.diff(graph.indptr)  # each node's incident edges are always in its row


def best_vantage_points(visibility, k=5, graph=None, nodes=None):
    """Greedy vantage points: each the node revealing the most edges not yet covered.

    With ``nodes`` (a ranking made elsewhere, e.g. the greedy cover of cells
    of :func:`terrainnav.vantage_cover.ranked_nodes`) those nodes are taken
    in that order instead, and only their edge counts are computed.

    Parameters
    ----------
    visibility : Visibility
    k : int
        How many to pick (fewer when nothing new is left to see).
    graph : Graph, optional
        When given, a node's own incident edges do not count (every node sees those).

    Returns
    -------
    list of (node, n_new, n_total)
        ``n_new``: edges it reveals beyond the earlier picks; ``n_total``: edges it sees.

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> g = Graph.from_edges(4, [(0, 1), (1, 2), (2, 3)], [1.0, 1.0, 1.0])
    >>> vis = Visibility.from_lists(g, [[], [2], [], []])
    >>> best_vantage_points(vis, k=2)
    [(1, 3, 3)]
    >>> best_vantage_points(vis, k=1, graph=g)
    [(1, 1, 3)]
    >>> best_vantage_points(vis, graph=g, nodes=[0, 1])
    [(0, 0, 1), (1, 1, 3)]
    """
    if nodes is not None:
        return _given_points(visibility, graph, [int(v) for v in nodes][:int(k) if k is not None else None])
    m = visibility.matrix()  # bool CSR; ``m @ int vector`` counts without copying it to ints
    total = np.diff(m.indptr)
    uncovered = np.ones(visibility.n_edges, dtype=np.int64)
    out = []
    for _ in range(int(k)):
        gains = m @ uncovered
        if graph is not None:  # subtract each node's still-uncovered incident edges
            inc = np.bincount(graph.tails, weights=uncovered[graph.edge_id], minlength=graph.n_nodes)
            gains = gains - inc.astype(np.int64)
        v = int(np.argmax(gains))
        if gains[v] <= 0 and out:
            break
        out.append((v, int(gains[v]), int(total[v])))
        uncovered[visibility.row(v)] = 0
    return out


def _given_points(visibility, graph, nodes):
    """``(node, n_new, n_total)`` of ``nodes`` taken in order (see :func:`best_vantage_points`)."""
    uncovered = np.ones(visibility.n_edges, dtype=bool)
    out = []
    for v in nodes:
        row = visibility.row(v)
        new = row[uncovered[row]]
        n_new = len(new) if graph is None else int(np.setdiff1d(new, graph.incident_edges(v)).size)
        out.append((v, n_new, len(row)))
        uncovered[row] = False
    return out


def visibility_stats(visibility, graph, k=5, nodes=None):
    """How unevenly the places of a map see (plain dict, JSON-ready).

    ``far_*`` count the edges a node sees beyond its own incident ones.
    ``top1_over_median`` compares the best-seeing 1% of nodes with the median node;
    a large ratio means a few vantage points see much more than the rest.
    ``vantage`` lists the ``k`` greedy vantage points as ``[node, n_new, n_total]``
    (:func:`best_vantage_points`; ``nodes``: that ranking instead), and ``coverage_k``
    is the share of all edges they see.

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> from terrainnav.visibility import Visibility
    >>> g = Graph.from_edges(4, [(0, 1), (1, 2), (2, 3)], [1.0, 1.0, 1.0])
    >>> s = visibility_stats(Visibility.from_lists(g, [[], [2], [], []]), g, k=1)
    >>> s["far_max"], s["vantage"], s["coverage_k"]
    (1, [[1, 1, 3]], 1.0)
    """
    far = far_counts(visibility, graph)
    best = best_vantage_points(visibility, k, graph, nodes=nodes)
    seen = np.zeros(visibility.n_edges, dtype=bool)
    for v, _, _ in best:
        seen[visibility.row(v)] = True
    med = float(np.median(far))
    top = float(np.percentile(far, 99))
    return {
        "n_nodes": int(graph.n_nodes), "n_edges": int(graph.n_edges),
        "far_median": med, "far_p90": float(np.percentile(far, 90)), "far_p99": top, "far_max": int(far.max()),
        "top1_over_median": (top / med) if med > 0 else (math.inf if top > 0 else 1.0),
        "vantage": [[int(a), int(b), int(c)] for a, b, c in best],
        "coverage_k": float(seen.mean()) if visibility.n_edges else 0.0,
    }
