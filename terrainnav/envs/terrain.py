"""The natural-terrain environment (paper §V-C, Fig. 4).

A DEM resampled to ``size`` x ``size`` cells, heights normalised to ``[0, 10]``,
a 4-connected grid with the slope cost, ``gate`` visibility within
``max_range`` cells, start at the top-right corner and goal at the bottom-left
one.  Three oval obstacles are placed at critical places, each present with
probability ``p``; an obstacle removes every edge whose two ends lie inside
its oval.

The ovals are chosen automatically from edge utility ``U(e)`` (one sampled
short-diverse-path tree from start to goal) and the terrain, one per role:

``on-path``
    the node of the unblocked shortest path (middle half) of highest node
    utility -- node utility being the largest ``U(e)`` of its edges;
``valley``
    the node of highest utility among the lowest 35 % of cells, at least
    ``separation`` cells (Chebyshev) from the obstacles already placed;
``plateau``
    the node of highest utility among the highest 25 % of cells whose
    surroundings are flat (a 5 x 5 height spread in the flattest half of those
    cells), far from the others; if no such cell has any utility, the flattest
    high cell nearest to the shortest path.

Each oval is elongated across the local direction of the high-utility edges
(so it cuts the routes rather than lying along them).  Pass ``obstacles`` to
place them yourself.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_array
from scipy.sparse.csgraph import dijkstra

from .._validation import check_finite_nonneg
from ..errors import InvalidScenarioError
from ..graph import grid_graph
from ..scenario import Obstacle, Scenario
from ..terrain import Terrain

#: The DEM shipped with terrainnav (Jacksboro fault, TN; the paper used Charleston, WV).
DEFAULT_DEM = Path(__file__).resolve().parents[2] / "data" / "jacksboro.tif"
ROLES = ("on-path", "valley", "plateau")


def oval_edges(graph, center_rc, radii) -> np.ndarray:
    """Undirected edge ids whose two ends lie inside the oval (sorted int64).

    The oval holds the cells with ``((r - r0) / a)^2 + ((c - c0) / b)^2 <= 1``
    for ``center_rc = (r0, c0)``, ``radii = (a, b)`` in cells.

    >>> from terrainnav.terrain import Terrain
    >>> g = grid_graph(Terrain.from_array(np.zeros((5, 5))), 4, cost="unit")
    >>> len(oval_edges(g, (2, 2), (1, 1)))      # the plus of 5 cells has 4 edges
    4
    """
    a, b = float(radii[0]), float(radii[1])
    if not (a > 0 and b > 0):
        raise ValueError(f"oval radii must be > 0, got {radii!r}")
    rc = graph.node_rc.astype(np.float64)
    inside = ((rc[:, 0] - center_rc[0]) / a) ** 2 + ((rc[:, 1] - center_rc[1]) / b) ** 2 <= 1.0 + 1e-9
    e = graph.edges
    return np.flatnonzero(inside[e[:, 0]] & inside[e[:, 1]]).astype(np.int64)


def natural_terrain(dem=None, *, size: int = 64, p: float = 0.5, obstacles=None, radii=None,
                    max_range: float = 30, cost: str = "slope", connectivity: int = 4,
                    height_range=(0, 10), utility_seed: int = 0, separation=None,
                    n=4, r=4, m=1, name=None) -> Scenario:
    """Build the natural-terrain scenario.

    Parameters
    ----------
    dem : path or Terrain, optional
        A GeoTIFF (resampled to ``size`` x ``size``, heights normalised to
        ``height_range``) or a ready :class:`~terrainnav.terrain.Terrain`.
        Default :data:`DEFAULT_DEM`.
    p : float
        Probability of each obstacle.
    obstacles : sequence, optional
        Ovals ``(row, col, a, b)`` in cells (or dicts with ``center_rc`` and
        ``radii``); default three chosen automatically (module docstring).
    radii : (float, float), optional
        Long and short radius, in cells, of the automatic ovals; default
        ``(5, 3)`` scaled by ``size / 64`` (at least 1).
    separation : int, optional
        Least Chebyshev distance, in cells, between automatic oval centres and
        from them to start and goal; default ``0.18 * size`` rounded (12 at 64).
    max_range : float
        Reach of the ``gate`` visibility, in cells (authors' code: 30).
    cost, connectivity : passed to :func:`terrainnav.graph.grid_graph`.
    utility_seed : int
        Seed of the one tree whose ``U(e)`` places the automatic ovals.
    """
    check_finite_nonneg(p, "p")
    terrain = _terrain(dem, size, height_range)
    graph = grid_graph(terrain, connectivity, cost=cost)
    from ..visibility import build

    vis = build(terrain, graph, model="gate", max_range=max_range)
    if vis.is_lazy:  # a scenario travels to worker processes: materialise once
        from ..visibility import Visibility
        vis = Visibility(graph.n_nodes, graph.n_edges, matrix=vis.matrix(), meta=vis.meta)
    h, w = terrain.shape
    if radii is None:
        radii = (max(1.0, 5.0 * max(h, w) / 64), max(1.0, 3.0 * max(h, w) / 64))
    if separation is None:
        separation = max(2, round(0.18 * max(h, w)))
    start, goal = _nearest_node(graph, (0, w - 1)), _nearest_node(graph, (h - 1, 0))
    if obstacles is None:
        ovals = auto_obstacles(terrain, graph, start, goal, radii=radii, separation=separation,
                               rng=np.random.default_rng(utility_seed), n=n, r=r, m=m)
    else:
        ovals = [_parse_oval(o, i) for i, o in enumerate(obstacles)]
    obs = []
    for o in ovals:
        edges = oval_edges(graph, o["center_rc"], o["radii"])
        if len(edges) == 0:
            raise InvalidScenarioError(f"obstacle at {o['center_rc']} with radii {o['radii']} holds no edge")
        ends = graph.edges[edges]
        if np.isin(ends, [start, goal]).any():
            raise InvalidScenarioError(f"obstacle at {o['center_rc']} covers the start or the goal")
        obs.append(Obstacle(edges, float(p), {"kind": "oval", **o}))
    if isinstance(dem, Terrain):
        src = terrain.source or "Terrain"
    else:
        src = Path(DEFAULT_DEM if dem is None else dem).name
    meta = {"env": "terrain", "dem": src, "size": int(size), "p": float(p), "max_range": float(max_range),
            "cost": cost, "connectivity": int(connectivity), "utility_seed": int(utility_seed)}
    return Scenario(graph, vis, start, goal, tuple(obs), terrain, name or "terrain", meta)


def _terrain(dem, size, height_range):
    if isinstance(dem, Terrain):
        return dem
    from ..dem import load_dem

    path = DEFAULT_DEM if dem is None else Path(dem)
    return load_dem(path, size=size, height_range=height_range)


def _nearest_node(graph, rc):
    d = np.abs(graph.node_rc - np.asarray(rc)).max(axis=1)
    return int(np.argmin(d))


def _parse_oval(o, i):
    if isinstance(o, dict):
        c, rad = o.get("center_rc"), o.get("radii")
    else:
        vals = list(o)
        if len(vals) != 4:
            raise ValueError(f"obstacle {i} must be (row, col, a, b), got {o!r}")
        c, rad = vals[:2], vals[2:]
    if c is None or rad is None:
        raise ValueError(f"obstacle {i} needs a centre (row, col) and radii (a, b), got {o!r}")
    return {"role": (o.get("role") if isinstance(o, dict) else None) or "user",
            "center_rc": [int(c[0]), int(c[1])], "radii": [float(rad[0]), float(rad[1])]}


def shortest_path(graph, start, goal):
    """Nodes of the least-cost path (scipy's Dijkstra), start first."""
    src = np.repeat(np.arange(graph.n_nodes), np.diff(graph.indptr))
    mat = csr_array((graph.cost, (src, graph.indices)), shape=(graph.n_nodes, graph.n_nodes))
    _, pred = dijkstra(mat, indices=start, return_predecessors=True)
    if pred[goal] < 0:
        raise InvalidScenarioError(f"goal {goal} is not reachable from start {start}")
    path = [goal]
    while path[-1] != start:
        path.append(int(pred[path[-1]]))
    return np.array(path[::-1], dtype=np.int64)


def auto_obstacles(terrain, graph, start, goal, *, radii=(5, 3), separation=12, rng, n=4, r=4, m=1):
    """The three automatic ovals (module docstring), as dicts with ``role``,
    ``center_rc``, ``radii`` and the ``utility`` of the centre."""
    from ..planning.sampling import short_diverse_paths
    from ..planning.utility import edge_utility

    tree = short_diverse_paths(graph, start, goal, n=n, r=r, m=m, rng=rng)
    util = np.asarray(edge_utility(tree), dtype=np.float64)
    node_u = np.zeros(graph.n_nodes)
    np.maximum.at(node_u, graph.edges[:, 0], util)
    np.maximum.at(node_u, graph.edges[:, 1], util)
    rc = graph.node_rc
    z = terrain.heights[rc[:, 0], rc[:, 1]]
    sp = shortest_path(graph, start, goal)
    big = max(radii)
    keep_off = np.abs(rc[:, None, :] - rc[[start, goal]][None, :, :]).max(axis=2).min(axis=1) > max(big + 1, separation)
    placed = []

    def far(cands):
        ok = cands & keep_off
        for q in placed:
            ok &= np.abs(rc - q["center_rc"]).max(axis=1) >= separation
        return ok

    def pick(mask, score, role):
        cand = np.flatnonzero(far(mask))
        if len(cand) == 0:
            raise InvalidScenarioError(f"no place for the {role!r} obstacle; pass obstacles= explicitly")
        best = cand[np.lexsort((cand, -score[cand]))[0]]
        placed.append({"role": role, "center_rc": [int(rc[best, 0]), int(rc[best, 1])],
                       "radii": _orient(graph, util, best, radii), "utility": round(float(node_u[best]), 6)})

    # on the unblocked shortest path, middle half
    mid = np.zeros(graph.n_nodes, bool)
    k = len(sp)
    mid[sp[k // 4: k - k // 4]] = True
    pos = np.full(graph.n_nodes, 0.0)
    pos[sp] = -np.abs(np.arange(k) - k / 2) * 1e-9     # tie -> nearest the middle
    pick(mid, node_u + pos, "on-path")
    # valley chokepoint
    pick(z <= np.quantile(z, 0.35), node_u, "valley")
    # atop a tall plateau: high and flat
    hgrid = np.where(terrain.valid, terrain.heights, np.nan)
    spread = (ndimage.generic_filter(np.nan_to_num(hgrid, nan=np.nanmin(hgrid)), np.ptp, size=5,
                                     mode="nearest"))[rc[:, 0], rc[:, 1]]
    high = z >= np.quantile(z, 0.75)
    flat = high & (spread <= np.quantile(spread[high], 0.5))
    if (node_u[far(flat)] > 0).any():
        pick(flat, node_u, "plateau")
    else:
        d_sp = np.abs(rc[:, None, :] - rc[sp][None, :, :]).max(axis=2).min(axis=1)
        pick(flat, -d_sp - spread * 1e-3, "plateau")
    return placed


def _orient(graph, util, node, radii):
    """Radii (rows, cols): long axis across the local run of high-utility edges."""
    rc = graph.node_rc
    near = np.abs(rc[graph.edges[:, 0]] - rc[node]).max(axis=1) <= max(radii)
    horiz = (rc[graph.edges[:, 0], 0] == rc[graph.edges[:, 1], 0])
    uh = util[near & horiz].sum()
    uv = util[near & ~horiz].sum()
    a, b = max(radii), min(radii)
    return [float(a), float(b)] if uh >= uv else [float(b), float(a)]
