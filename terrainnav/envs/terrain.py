"""The natural-terrain environment (paper §V-C, Fig. 4).

A DEM resampled to ``size`` x ``size`` cells, heights normalised to ``[0, 10]``,
a 4-connected grid with the slope cost, ``gate`` visibility within
``max_range`` cells, start at the top-right corner and goal at the bottom-left
one.  Three oval obstacles are placed at critical places, each present with
probability ``p``; an obstacle removes every edge whose two ends lie inside
its oval.

The ovals are placed by :func:`terrainnav.obstacles.terrain_ovals`, one per
role (``on-path``, ``valley``, ``plateau``), from the edge utility ``U(e)`` of
one sampled short-diverse-path tree and the terrain, each elongated across
the local direction of the high-utility edges.  Pass ``obstacles`` to place
them yourself.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._validation import check_finite_nonneg
from ..errors import InvalidParameterError
from ..graph import grid_graph
from ..obstacles import default_oval_radii, default_separation, oval_obstacles, terrain_ovals
from ..scenario import Scenario
from ..terrain import Terrain

#: The DEM shipped with terrainnav (Jacksboro fault, TN; the paper used Charleston, WV).
DEFAULT_DEM = Path(__file__).resolve().parents[2] / "data" / "jacksboro.tif"
ROLES = ("on-path", "valley", "plateau")


def natural_terrain(dem=None, *, size: int = 64, p: float = 0.5, obstacles=None, radii=None,
                    max_range: float = 30, cost: str = "slope", connectivity: int = 4,
                    height_range=(0, 10), utility_seed: int = 0, separation=None,
                    n=4, r=4, m=1, name=None) -> Scenario:
    """Build the natural-terrain scenario.

    Parameters
    ----------
    dem : path, URL or Terrain, optional
        A DEM file or URL (resampled to ``size`` x ``size``, heights normalised to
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
        radii = default_oval_radii(terrain.shape)
    if separation is None:
        separation = default_separation(terrain.shape)
    start, goal = _nearest_node(graph, (0, w - 1)), _nearest_node(graph, (h - 1, 0))
    if obstacles is None:
        ovals = terrain_ovals(terrain, graph, start, goal, radii=radii, separation=separation,
                              rng=np.random.default_rng(utility_seed), n=n, r=r, m=m)
    else:
        ovals = [_parse_oval(o, i) for i, o in enumerate(obstacles)]
    obs = oval_obstacles(graph, ovals, p, start, goal)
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

    path = DEFAULT_DEM if dem is None else dem  # a path or a URL, as load_dem reads them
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
            raise InvalidParameterError(f"obstacle {i} must be (row, col, a, b), got {o!r}")
        c, rad = vals[:2], vals[2:]
    if c is None or rad is None:
        raise InvalidParameterError(f"obstacle {i} needs a centre (row, col) and radii (a, b), got {o!r}")
    return {"role": (o.get("role") if isinstance(o, dict) else None) or "user",
            "center_rc": [int(c[0]), int(c[1])], "radii": [float(rad[0]), float(rad[1])]}
