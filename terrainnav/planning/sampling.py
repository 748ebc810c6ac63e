"""Shortest paths on masked CSR graphs, and short diverse path sampling (paper §IV-A).

Virtual obstacles and known blockages are boolean masks over undirected
edges (``open_mask[e]`` False switches edge ``e`` off in both directions);
the graph arrays are never copied or changed.  The searches are the numba
kernels of :mod:`terrainnav._kernels.search` and :mod:`terrainnav._kernels.tree`.

Tree sampling (:func:`short_diverse_paths`), breadth first:

- record 0 (depth 0) is the shortest ``start -> goal`` path on the known
  graph, found by exactly the search :func:`shortest_path` does, so it is the
  shortest-path agent's route;
- each record with a path at depth ``< r`` draws ``min(n, k)`` distinct
  *centres* among the ``k`` nodes of its path that are more than ``m`` hops
  from both ``start`` and ``goal`` (hops counted on the full graph, masks
  ignored);
- a centre's virtual obstacle is every node within ``m`` hops of it (full
  graph); ``obstacle="between"`` (paper) switches off the edges with both ends
  in that set, ``"touching"`` (authors' code) every edge with an end in it;
- a child's graph is its parent's (obstacles accumulate down the tree) minus
  its own obstacle; a child whose goal is cut off records no path and has no
  children; with ``keep_duplicates=False`` (authors' code) a child whose path
  equals an earlier record's is marked a duplicate and not expanded.

Ties (``ties=``): with ``"index"`` every search keeps the first
predecessor that reached a node at its least cost (the order of the CSR
rows and the heap), so among equal-cost shortest paths the one taken is a
fixed function of the node numbering; ``"random"`` draws the path of every
search (the root's and each child's) uniformly at random among its
equal-cost shortest paths, by counting paths on the shortest-path DAG
(:mod:`terrainnav._kernels.ties`, costs equal within a relative ``1e-9``).

Children are solved with A*, whose heuristic is the exact distance to the
goal on the known graph (one reverse Dijkstra per tree): removing edges only
lengthens distances, so it is admissible and consistent for every child.
Centres are drawn with a splitmix64 stream seeded from the caller's
``numpy.random.Generator`` (one 63-bit draw per tree).  The records of a
tree level are independent searches; on large graphs they are solved in
parallel (``parallel=``), which never changes the tree.  A
:class:`PathTree` records the wall time of the distance field and of the
tree searches apart (``field_ms``, ``search_ms``).
"""

from __future__ import annotations

import time
import weakref
import numpy as np

from .._kernels import search as _search
from .._kernels import ties as _ties
from .._kernels import tree as _tree
from .._validation import check_generator, check_node, check_positive_int
from ..errors import BudgetExceeded, InvalidParameterError
from .pathtree import PathTree, TreeRecord  # noqa: F401  (the tree containers live there)

OBSTACLE_MODES = ("between", "touching")
#: Tie rules among equal-cost shortest paths (module docstring).
TIE_RULES = ("index", "random")

_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()

#: ``parallel=None`` solves tree levels in parallel on graphs with at least
#: this many nodes: below it a level's searches take too little time to
#: pay for waking the threads.
PARALLEL_MIN_NODES = 100_000
#: Most chunks (one workspace each) a parallel tree level is split into.
MAX_CHUNKS = 8


def _chunks(graph, parallel):
    """Chunks for a tree's levels: 1 (serial) or one per numba thread (parallel).

    Every record's search depends on that record alone, so the tree is the
    same for every chunk count; only speed and memory change.
    """
    import numba

    threads = numba.get_num_threads()
    if parallel is None:
        parallel = graph.n_nodes >= PARALLEL_MIN_NODES and threads > 1
    return min(max(threads, 2), MAX_CHUNKS) if parallel else 1


def _graph_state(graph):
    """Per-graph reverse costs and pools of free scratch workspaces, built once and cached."""
    st = _CACHE.get(graph)
    if st is None:
        rev = _search.reverse_costs(graph.indptr, graph.indices, graph.cost)
        st = {"rev": rev, "pools": {}, "fields": {}}
        _CACHE[graph] = st
    return st


class _Workspace:
    """Borrow a scratch workspace of ``graph`` for one call (each thread gets its own).

    ``chunks=None``: one :func:`~terrainnav._kernels.search.new_workspace`;
    else that many stacked along a first axis (the tree kernel's layout).
    """

    def __init__(self, graph, chunks=None):
        self.pool = _graph_state(graph)["pools"].setdefault(chunks, [])
        self.graph, self.chunks = graph, chunks

    def __enter__(self):
        try:
            self.ws = self.pool.pop()
        except IndexError:
            g = self.graph
            if self.chunks is None:
                self.ws = _search.new_workspace(g.n_nodes, g.n_arcs)
            else:
                parts = [_search.new_workspace(g.n_nodes, g.n_arcs) for _ in range(self.chunks)]
                self.ws = tuple(np.stack(a) for a in zip(*parts))
        return self.ws

    def __exit__(self, *exc):
        self.pool.append(self.ws)


def _distance_field(graph, goal, mask):
    """Least costs from every node to ``goal`` over open edges, and the heap pops that took.

    Each graph keeps two fields for reuse, the last one with every edge open
    and the last other one: a mission's first tree and its first plan (before
    anything is seen closed) share the open one, and a later tree reuses the
    other when its goal and known graph repeat the previous tree's.
    """
    kept = _graph_state(graph)["fields"]
    slot = "open" if mask.all() else "last"
    hit = kept.get(slot)
    if hit is not None and hit[0] == goal and np.array_equal(hit[1], mask):
        return hit[2], hit[3]
    with _Workspace(graph) as ws:
        before = int(ws[-1][1])
        heur = _search.distances_kernel(graph.indptr, graph.indices, reverse_costs(graph), graph.edge_id, mask,
                                        goal, *ws)
        pops = int(ws[-1][1]) - before
    kept[slot] = (goal, mask.copy(), heur, pops)
    return heur, pops


def reverse_costs(graph) -> np.ndarray:
    """``rev[k]``: cost of the arc opposite CSR slot ``k`` (cached per graph).

    >>> from terrainnav.graph import Graph
    >>> g = Graph.from_edges(2, [[0, 1]], [1.0], [3.0])
    >>> reverse_costs(g).tolist()
    [3.0, 1.0]
    """
    return _graph_state(graph)["rev"]


def _check_mask(graph, open_mask, name="open_mask"):
    if open_mask is None:
        return np.ones(graph.n_edges, dtype=bool)
    m = np.asarray(open_mask)
    if m.dtype != bool or m.shape != (graph.n_edges,):
        raise InvalidParameterError(f"{name} must be a bool array of shape ({graph.n_edges},), "
                         f"got {m.dtype} {m.shape}")
    return np.ascontiguousarray(m)


def check_ties(ties) -> str:
    """``ties`` if it is a tie rule (:data:`TIE_RULES`), else InvalidParameterError."""
    if ties not in TIE_RULES:
        raise InvalidParameterError(f"ties must be one of {', '.join(TIE_RULES)}, got {ties!r}")
    return ties


def draw_seed(rng) -> np.uint64:
    """One 63-bit seed drawn from ``rng`` (a tree's centres, a random tie-break)."""
    return np.uint64(rng.integers(0, 2 ** 63, dtype=np.int64))


def shortest_path(graph, source, target, *, open_mask=None, ties="index", seed=None):
    """Least-cost path ``source -> target`` using only edges with ``open_mask`` True.

    Binary-heap Dijkstra with early exit at ``target`` (``ties="index"``).
    ``ties="random"``: the path is drawn uniformly among the equal-cost
    shortest paths (module docstring), from stream 0 of ``seed`` (an integer
    in ``[0, 2**64)``, required), the draw the root of a tree with
    ``tie_seed=seed`` makes.

    Parameters
    ----------
    graph : Graph
    source, target : int
        Node ids.
    open_mask : ndarray of bool, shape (n_edges,), optional
        Usable undirected edges (default: all).

    Returns
    -------
    path : ndarray of int64 or None
        Nodes from ``source`` to ``target``; None when ``target`` is unreachable.
    cost : float
        Its cost (``inf`` when unreachable).

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> g = Graph.from_edges(3, [[0, 1], [1, 2], [0, 2]], [1.0, 1.0, 5.0])
    >>> path, cost = shortest_path(g, 0, 2)
    >>> path.tolist(), cost
    ([0, 1, 2], 2.0)
    >>> shortest_path(g, 0, 2, open_mask=np.array([True, True, False]))[1]  # edge 2 is 1-2
    5.0
    """
    source = check_node(source, graph.n_nodes, "source")
    target = check_node(target, graph.n_nodes, "target")
    mask = _check_mask(graph, open_mask)
    check_ties(ties)
    if ties == "random":
        seed = _check_seed(seed)
    if source == target:
        return np.array([source], dtype=np.int64), 0.0
    with _Workspace(graph) as ws:
        if ties == "random":
            d, path = _ties.shortest_path_ties_kernel(graph.indptr, graph.indices, graph.cost, reverse_costs(graph),
                                                      graph.edge_id, graph.tails, mask, source, target, seed, *ws)
        else:
            d, path = _search.shortest_path_kernel(graph.indptr, graph.indices, graph.cost, graph.edge_id,
                                                   graph.tails, mask, source, target, *ws)
    if not np.isfinite(d):
        return None, float("inf")
    return path, float(d)


def _check_seed(seed) -> np.uint64:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2 ** 64:
        raise InvalidParameterError(f"a random tie-break needs an integer seed in [0, 2**64), got {seed!r}")
    return np.uint64(int(seed))


def shortest_distances(graph, source, *, open_mask=None, reverse=False) -> np.ndarray:
    """Least costs from ``source`` to every node (``reverse=True``: from every node *to* ``source``).

    Unreachable nodes get ``inf``.

    >>> from terrainnav.graph import Graph
    >>> g = Graph.from_edges(3, [[0, 1], [1, 2]], [1.0, 1.0], [2.0, 2.0])
    >>> shortest_distances(g, 0).tolist(), shortest_distances(g, 0, reverse=True).tolist()
    ([0.0, 1.0, 2.0], [0.0, 2.0, 4.0])
    """
    source = check_node(source, graph.n_nodes, "source")
    mask = _check_mask(graph, open_mask)
    cost = _graph_state(graph)["rev"] if reverse else graph.cost
    with _Workspace(graph) as ws:
        return _search.distances_kernel(graph.indptr, graph.indices, cost, graph.edge_id, mask, source, *ws)


def tree_size(n: int, r: int) -> int:
    """Largest number of records, ``n**0 + n**1 + ... + n**r``.

    >>> tree_size(4, 4)
    341
    """
    return sum(n ** i for i in range(r + 1))


def check_sampling_params(n, r, m, obstacle="between", max_paths=100_000):
    """Validate ``n, r >= 1``, ``m >= 0``, the obstacle mode and the tree budget."""
    n = check_positive_int(n, "n (virtual obstacles per path)")
    r = check_positive_int(r, "r (tree depth)")
    m = check_positive_int(m, "m (obstacle radius in hops)", minimum=0)
    if obstacle not in OBSTACLE_MODES:
        raise InvalidParameterError(f"obstacle must be one of {OBSTACLE_MODES}, got {obstacle!r}")
    max_paths = check_positive_int(max_paths, "max_paths")
    size = tree_size(n, r)
    if size > max_paths:
        raise BudgetExceeded(f"a tree with n={n}, r={r} holds up to {size} paths, over the limit "
                             f"max_paths={max_paths}; pass max_paths={size} (CLI --max-paths) to allow it")
    return n, r, m, size


def short_diverse_paths(graph, start, goal, *, n=4, r=4, m=1, rng, obstacle="between",
                        keep_duplicates=True, open_mask=None, max_paths=100_000, heuristic=True,
                        parallel=None, ties="index", tie_seed=None) -> PathTree:
    """Sample a tree of short, diverse ``start -> goal`` paths (paper §IV-A).

    See the module docstring for the exact procedure.

    Parameters
    ----------
    graph : Graph
    start, goal : int
        Distinct node ids.
    n : int, default 4
        Virtual obstacles (children) per tree node, >= 1.
    r : int, default 4
        Tree depth, >= 1.
    m : int, default 1
        Obstacle radius in hops, >= 0.
    rng : numpy.random.Generator
        Source of the centre draws (one number per call).
    obstacle : {"between", "touching"}, default "between"
        Edges an obstacle removes: with both ends in it (paper) or with any end (authors' code).
    keep_duplicates : bool, default True
        False (authors' code): drop repeated paths and do not expand them.
    open_mask : ndarray of bool, shape (n_edges,), optional
        The known graph (default: every edge open).
    max_paths : int, default 100_000
        Refuse trees that may hold more records (``n**0 + ... + n**r``).
    heuristic : bool, default True
        Solve children with A* (exact distances to goal); False uses plain
        Dijkstra (same costs, for measuring what A* saves).
    parallel : bool, optional
        Solve the records of each tree level in parallel (numba threads).
        Default: on graphs of at least ``PARALLEL_MIN_NODES`` nodes.  The
        tree is the same either way.
    ties : {"index", "random"}, default "index"
        How a search picks among equal-cost shortest paths (module
        docstring).  ``"random"`` draws record ``j``'s path from stream ``j``
        of ``tie_seed`` (default: a second draw from ``rng``, after the
        centres' seed), so the root is ``shortest_path(..., ties="random",
        seed=tie_seed)``.

    Returns
    -------
    PathTree
        False (``not tree``) when ``goal`` cannot be reached from ``start`` on
        the known graph: then its only record, the root, has no path.

    Examples
    --------
    >>> from terrainnav.graph import Graph
    >>> # a 2-corridor ring: 0-1-2-3 (cheap) and 0-4-5-3
    >>> g = Graph.from_edges(6, [[0, 1], [1, 2], [2, 3], [0, 4], [4, 5], [3, 5]],
    ...                      [1., 1., 1., 2., 2., 2.])
    >>> t = short_diverse_paths(g, 0, 3, n=1, r=1, m=0, obstacle="touching",
    ...                         rng=np.random.default_rng(0))
    >>> [t.path(i).tolist() for i in range(len(t))]
    [[0, 1, 2, 3], [0, 4, 5, 3]]
    >>> cut = np.array([True, False, False, True, True, True])   # edges 0-4 and 1-2 closed
    >>> t = short_diverse_paths(g, 0, 3, open_mask=cut, rng=np.random.default_rng(0))
    >>> bool(t), len(t), t.path(0)
    (False, 1, None)
    """
    start = check_node(start, graph.n_nodes, "start")
    goal = check_node(goal, graph.n_nodes, "goal")
    if start == goal:
        raise InvalidParameterError(f"start and goal are the same node ({start})")
    n, r, m, size = check_sampling_params(n, r, m, obstacle, max_paths)
    check_generator(rng)
    mask = _check_mask(graph, open_mask)
    random_ties = check_ties(ties) == "random"
    seed = draw_seed(rng)
    if random_ties:
        tie_seed = draw_seed(rng) if tie_seed is None else _check_seed(tie_seed)
    else:
        tie_seed = np.uint64(0)
    t0 = time.perf_counter()
    heur, field_pops = _distance_field(graph, goal, mask) if heuristic else (np.zeros(0), 0)
    t1 = time.perf_counter()
    chunks = _chunks(graph, parallel)
    with _Workspace(graph, chunks) as ws:
        out = _tree.sample_tree_kernel(graph.indptr, graph.indices, graph.cost, graph.edge_id, graph.tails, mask,
                                       heur, start, goal, n, r, m, obstacle == "touching", bool(keep_duplicates),
                                       bool(heuristic), seed, size, chunks > 1, *ws, reverse_costs(graph),
                                       random_ties, tie_seed)
    t2 = time.perf_counter()
    depth, parent, centre, status, cost, ptr, nodes, pedges, optr, oedges, pops = out
    return PathTree(depth, parent, centre, status, cost, ptr, nodes, pedges, optr, oedges,
                    start, goal, n, r, m, obstacle, bool(keep_duplicates), graph.n_edges, int(pops) + field_pops,
                    (t1 - t0) * 1e3, (t2 - t1) * 1e3)
