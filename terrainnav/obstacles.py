"""Obstacles: the groups of edges an uncertain blockage removes, from polygons or ovals.

An obstacle removes every undirected edge whose two end cells lie inside its
shape.  Shapes come from

- GeoJSON polygons (:func:`polygon_obstacles`): each Polygon / MultiPolygon
  feature of a FeatureCollection is one obstacle, holes kept, tested at the
  cell centres.  Positions are lon/lat (RFC 7946) unless the collection carries
  a top-level ``"coords"`` member: ``"xy"`` (the map's CRS) or ``"rowcol"``
  (positions ``[row, col]`` in cells, for maps without georeferencing).  A
  top-level ``"crs"`` member naming a CRS (``{"type": "name", "properties":
  {"name": "urn:ogc:def:crs:EPSG::32617"}}``, as QGIS and ogr2ogr write
  outside WGS 84) puts the positions in that CRS (:func:`document_centres`).
  A feature's ``properties.p`` overrides the default probability.
- ovals in cells (:func:`oval_edges`), placed either along the unblocked
  shortest path (:func:`path_ovals`: K ovals at ``i / (K + 1)`` of the path,
  long axis across its local direction) or at the terrain's critical places
  (:func:`terrain_ovals`: on the route, in a valley, atop a plateau, as the
  paper's natural-terrain experiment does).

Both automatic placements default to radii ``(5, 3)`` cells scaled by the grid
size / 64 (:func:`default_oval_radii`).
"""

from __future__ import annotations

import numbers

import numpy as np

from ._validation import short_repr
from .errors import InvalidParameterError, InvalidScenarioError
from .scenario import Obstacle


# -- ovals ------------------------------------------------------------------------
def default_oval_radii(shape) -> tuple:
    """Long and short radius (cells) of automatic ovals on a grid of ``shape``:
    ``(5, 3)`` scaled by ``max(H, W) / 64``, each at least 1.

    >>> default_oval_radii((64, 64)), default_oval_radii((128, 100)), default_oval_radii((8, 8))
    ((5.0, 3.0), (10.0, 6.0), (1.0, 1.0))
    """
    s = max(shape) / 64
    return max(1.0, 5.0 * s), max(1.0, 3.0 * s)


def default_separation(shape) -> int:
    """Least Chebyshev distance (cells) between the centres of :func:`terrain_ovals`
    and from them to start and goal: ``0.18 * max(H, W)`` rounded, at least 2.

    >>> default_separation((64, 64)), default_separation((8, 8))
    (12, 2)
    """
    return max(2, round(0.18 * max(shape)))


def oval_edges(graph, center_rc, radii) -> np.ndarray:
    """Undirected edge ids whose two ends lie inside the oval (sorted int64).

    The oval holds the cells with ``((r - r0) / a)^2 + ((c - c0) / b)^2 <= 1``
    for ``center_rc = (r0, c0)``, ``radii = (a, b)`` in cells.

    >>> from terrainnav.graph import grid_graph
    >>> from terrainnav.terrain import Terrain
    >>> g = grid_graph(Terrain.from_array(np.zeros((5, 5))), 4, cost="unit")
    >>> len(oval_edges(g, (2, 2), (1, 1)))      # the plus of 5 cells has 4 edges
    4
    """
    a, b = float(radii[0]), float(radii[1])
    if not (a > 0 and b > 0):
        raise InvalidParameterError(f"oval radii must be > 0, got {radii!r}")
    rc = graph.node_rc.astype(np.float64)
    inside = ((rc[:, 0] - center_rc[0]) / a) ** 2 + ((rc[:, 1] - center_rc[1]) / b) ** 2 <= 1.0 + 1e-9
    e = graph.edges
    return np.flatnonzero(inside[e[:, 0]] & inside[e[:, 1]]).astype(np.int64)


def _touches(graph, edges, nodes) -> bool:
    """Whether any of ``edges`` ends at one of ``nodes``."""
    return bool(np.isin(graph.edges[edges], nodes).any())


def oval_obstacles(graph, ovals, p, start, goal, *, skip_unusable=False, via=()) -> list:
    """One :class:`~terrainnav.scenario.Obstacle` (probability ``p``) per oval.

    ``ovals`` are dicts with ``center_rc`` and ``radii`` (and any more keys,
    kept in the obstacle's ``meta`` after ``"kind": "oval"``).  An oval that
    holds no edge, or removes an edge at the start, the goal or a waypoint
    (``via``), raises :class:`~terrainnav.errors.InvalidScenarioError`, or is
    left out with ``skip_unusable=True``.
    """
    out = []
    what = "the start, the goal or a waypoint" if len(via) else "the start or the goal"
    for i, o in enumerate(ovals, 1):
        edges = oval_edges(graph, o["center_rc"], o["radii"])
        if len(edges) == 0:
            if skip_unusable:
                continue
            raise InvalidScenarioError(f"oval {i} at {o['center_rc']} with radii {o['radii']} holds no edge")
        if _touches(graph, edges, [start, goal, *via]):
            if skip_unusable:
                continue
            raise InvalidScenarioError(f"oval {i} at {o['center_rc']} covers {what}; use fewer or smaller ovals")
        out.append(Obstacle(edges, float(p), {"kind": "oval", **o}))
    return out


def path_ovals(graph, start, goal, k, p, radii=None, via=()) -> list:
    """``k`` oval obstacles along the unblocked shortest path (module docstring).

    With waypoints ``via`` the path is the shortest tour through them in the
    order given (legs joined), and no oval may cover a waypoint.  ``radii``
    ``(a, b)`` in cells defaults to :func:`default_oval_radii`; the long one
    lies across the path's direction over five nodes around the centre.
    """
    from .tour import join_legs, shortest_tour

    if graph.node_rc is None:
        raise InvalidScenarioError("automatic obstacles need a grid map")
    stops = [start, *via, goal]
    legs, _ = shortest_tour(graph, stops)
    for i, leg in enumerate(legs):
        if leg is None:
            what = "the goal" if i == len(legs) - 1 else f"waypoint {i + 1} (node {stops[i + 1]})"
            raise InvalidScenarioError(f"{what} is not reachable from node {stops[i]} on the map")
    path = join_legs(legs)
    if radii is None:
        radii = default_oval_radii(graph.grid_shape)
    a, b = float(max(radii)), float(min(radii))
    rc = graph.node_rc
    n = len(path)

    def oval_at(j):
        lo, hi = max(0, j - 2), min(n - 1, j + 2)
        d = rc[path[hi]] - rc[path[lo]]
        # long axis across the path: a path running along columns gets a tall oval
        radii_rc = [a, b] if abs(d[1]) >= abs(d[0]) else [b, a]
        return {"center_rc": [int(rc[path[j], 0]), int(rc[path[j], 1])], "radii": radii_rc, "role": "on-path"}

    def clear(o):
        edges = oval_edges(graph, o["center_rc"], o["radii"])
        return len(edges) > 0 and not _touches(graph, edges, stops)

    ovals = []
    for i in range(1, k + 1):
        j = int(round(i * (n - 1) / (k + 1)))
        # an oval that would cover a stop moves along the path, within its share of it, to the
        # nearest place that covers none (a tour's waypoint often sits where an oval would);
        # when there is none it stays, and oval_obstacles says why it cannot be used
        reach = (n - 1) // (2 * (k + 1))
        places = [j] + [j + e for d in range(1, reach + 1) for e in (d, -d) if 0 < j + e < n - 1]
        ovals.append(next((o for o in map(oval_at, places) if clear(o)), oval_at(j)))
    return oval_obstacles(graph, ovals, p, start, goal, via=via)


def least_cost_path(graph, start, goal) -> np.ndarray:
    """Nodes of the least-cost path (scipy's Dijkstra), start first; the path
    :func:`terrain_ovals` places its on-path oval on."""
    from scipy.sparse import csr_array
    from scipy.sparse.csgraph import dijkstra

    src = np.repeat(np.arange(graph.n_nodes), np.diff(graph.indptr))
    mat = csr_array((graph.cost, (src, graph.indices)), shape=(graph.n_nodes, graph.n_nodes))
    _, pred = dijkstra(mat, indices=start, return_predecessors=True)
    if pred[goal] < 0:
        raise InvalidScenarioError(f"goal {goal} is not reachable from start {start}")
    path = [goal]
    while path[-1] != start:
        path.append(int(pred[path[-1]]))
    return np.array(path[::-1], dtype=np.int64)


def terrain_ovals(terrain, graph, start, goal, *, radii=(5, 3), separation=12, rng, n=4, r=4, m=1) -> list:
    """Three ovals at the terrain's critical places, one per role, as dicts with
    ``role``, ``center_rc``, ``radii`` and the ``utility`` of the centre.

    Node utility is the largest ``U(e)`` of a node's edges, ``U`` from one
    sampled short-diverse-path tree (``n``, ``r``, ``m``, ``rng``) from start to goal.

    ``on-path``
        the node of the unblocked shortest path (middle half) of highest utility;
    ``valley``
        the node of highest utility among the lowest 35 % of cells;
    ``plateau``
        the node of highest utility among the highest 25 % of cells whose
        surroundings are flat (a 5 x 5 height spread in the flattest half of
        those cells); if none of them has any utility, the flattest high cell
        nearest to the shortest path.

    Each centre is at least ``separation`` cells (Chebyshev) from the ones
    placed before it and more than ``max(max(radii) + 1, separation)`` from
    start and goal.  Each oval is elongated across the local direction of the
    high-utility edges, so it cuts the routes rather than lying along them.
    """
    from scipy import ndimage

    from .planning.sampling import short_diverse_paths
    from .planning.utility import edge_utility

    tree = short_diverse_paths(graph, start, goal, n=n, r=r, m=m, rng=rng)
    util = np.asarray(edge_utility(tree), dtype=np.float64)
    node_u = np.zeros(graph.n_nodes)
    np.maximum.at(node_u, graph.edges[:, 0], util)
    np.maximum.at(node_u, graph.edges[:, 1], util)
    rc = graph.node_rc
    z = terrain.heights[rc[:, 0], rc[:, 1]]
    sp = least_cost_path(graph, start, goal)
    big = max(radii)
    keep_off = np.minimum(np.abs(rc - rc[start]).max(axis=1), np.abs(rc - rc[goal]).max(axis=1)) \
        > max(big + 1, separation)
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
    filled = np.nan_to_num(hgrid, nan=np.nanmin(hgrid))
    # the 5 x 5 height spread (max - min, i.e. np.ptp of each window)
    spread = (ndimage.maximum_filter(filled, size=5, mode="nearest")
              - ndimage.minimum_filter(filled, size=5, mode="nearest"))[rc[:, 0], rc[:, 1]]
    high = z >= np.quantile(z, 0.75)
    flat = high & (spread <= np.quantile(spread[high], 0.5))
    if (node_u[far(flat)] > 0).any():
        pick(flat, node_u, "plateau")
    else:
        d_sp = chebyshev_to(graph, sp)
        pick(flat, -d_sp - spread * 1e-3, "plateau")
    return placed


def chebyshev_to(graph, nodes) -> np.ndarray:
    """Chebyshev distance (cells) from every node's cell to the nearest cell of ``nodes``
    (int64; a chessboard distance transform of the grid, so no nodes x ``nodes`` array).

    >>> from terrainnav.graph import grid_graph
    >>> from terrainnav.terrain import Terrain
    >>> g = grid_graph(Terrain.from_array(np.zeros((3, 4))), 4)
    >>> chebyshev_to(g, [0]).reshape(3, 4).tolist()
    [[0, 1, 2, 3], [1, 1, 2, 3], [2, 2, 2, 3]]
    """
    from scipy import ndimage

    rc = graph.node_rc
    shape = graph.grid_shape or (int(rc[:, 0].max()) + 1, int(rc[:, 1].max()) + 1)
    free = np.ones(shape, dtype=bool)
    pts = rc[np.asarray(nodes, dtype=np.int64)]
    free[pts[:, 0], pts[:, 1]] = False
    dist = ndimage.distance_transform_cdt(free, metric="chessboard")
    return dist[rc[:, 0], rc[:, 1]].astype(np.int64)


def _orient(graph, util, node, radii):
    """Radii (rows, cols): long axis across the local run of high-utility edges."""
    rc = graph.node_rc
    near = np.abs(rc[graph.edges[:, 0]] - rc[node]).max(axis=1) <= max(radii)
    horiz = (rc[graph.edges[:, 0], 0] == rc[graph.edges[:, 1], 0])
    uh = util[near & horiz].sum()
    uv = util[near & ~horiz].sum()
    a, b = max(radii), min(radii)
    return [float(a), float(b)] if uh >= uv else [float(b), float(a)]


# -- GeoJSON polygons -------------------------------------------------------------------
def _polygons(geom, src, i):
    t = geom.get("type") if isinstance(geom, dict) else None
    coords = geom.get("coordinates") if isinstance(geom, dict) else None
    if t == "Polygon" and isinstance(coords, list):
        return [coords]
    if t == "MultiPolygon" and isinstance(coords, list):
        return coords
    if t in ("Polygon", "MultiPolygon"):
        raise InvalidScenarioError(f"{src}: feature {i} has no list of coordinates")
    raise InvalidScenarioError(f"{src}: feature {i} is a {short_repr(t, 40)}; obstacles must be Polygon or "
                               f"MultiPolygon")


def _ring(ring, src, i):
    try:
        a = np.asarray(ring, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        a = None
    if a is None or a.ndim != 2 or a.shape[0] < 3 or a.shape[1] < 2 or not np.isfinite(a).all():
        raise InvalidScenarioError(f"{src}: feature {i} has a ring that is not >= 3 finite positions")
    return a[:, :2]


def _short(text, n=60):
    text = " ".join(str(text).split())
    return text if len(text) <= n else text[:n - 3] + "..."


def _named_crs(geojson, src, error):
    """The CRS a GeoJSON ``"crs"`` member names (``{"type": "name", "properties": {"name": ...}}``), or None."""
    crs = geojson.get("crs")
    if crs is None:
        return None
    props = crs.get("properties") if isinstance(crs, dict) and crs.get("type") == "name" else None
    name = props.get("name") if isinstance(props, dict) else None
    if not isinstance(name, str) or not name.strip() or len(name) > 10000:
        raise error(f"{src}: 'crs' must be {{\"type\": \"name\", \"properties\": "
                    f"{{\"name\": \"EPSG:N\"}}}} (or leave it out for lon/lat)")
    return name.strip()


def document_centres(terrain, rc, geojson, src, error=InvalidScenarioError):
    """The cell centres of nodes ``rc`` in the coordinates of a GeoJSON document, and what those are.

    Positions are lon/lat (GeoJSON's default), map x/y or row/col with a
    top-level ``"coords": "xy"`` / ``"rowcol"``, or in the CRS a top-level
    ``"crs"`` member names: the centres are then reprojected to it (a centre
    outside that CRS's area becomes NaN, inside no polygon).  Returns
    ``(centres, mode, where)``: ``mode`` is how :func:`geometry_nodes` reads
    the positions, ``where`` names them for messages.  Raises ``error``.
    """
    named = _named_crs(geojson, src, error)
    if named is not None and "coords" in geojson:
        raise error(f"{src}: give 'coords' or 'crs', not both")
    mode = geojson.get("coords", "lonlat" if named is None else "xy")
    if mode not in ("lonlat", "xy", "rowcol"):
        raise error(f"{src}: 'coords' must be lonlat, xy or rowcol, got {short_repr(mode, 40)}")
    if mode == "rowcol":
        return rc + 0.5, mode, mode  # positions are [row, col]; cell centres
    if (terrain is None or terrain.transform is None
            or ((mode == "lonlat" or named is not None) and terrain.crs is None)):
        raise error(f"{src}: the map has no georeferencing; use \"coords\": \"rowcol\"")
    centres = np.stack(terrain.xy(rc[:, 0], rc[:, 1]), axis=1)
    if named is None:
        return centres, mode, mode
    from .georef import reproject

    try:
        x, y = reproject(terrain.crs, named, centres[:, 0], centres[:, 1])
    except InvalidParameterError as err:
        raise error(f"{src}: 'crs' {_short(named)!r}: {_short(err, 160)}") from None
    out = np.stack([x, y], axis=1)
    return np.where(np.isfinite(out), out, np.nan), mode, _short(named)


def geometry_nodes(terrain, geom, centres, mode, src="polygons", i=0) -> np.ndarray:
    """Bool mask of the nodes whose cell centre (``centres``, in ``mode``'s
    coordinates) lies inside the polygons of the GeoJSON geometry ``geom`` (holes
    kept out).  ``mode`` is ``"lonlat"``, ``"xy"`` or ``"rowcol"``; bad rings,
    or lon/lat that cannot be reprojected, raise InvalidScenarioError naming
    ``src`` and feature ``i``.
    """
    from matplotlib.path import Path

    inside = np.zeros(len(centres), dtype=bool)
    for poly in _polygons(geom, src, i):
        if not isinstance(poly, list) or not poly:
            raise InvalidScenarioError(f"{src}: feature {i} has a polygon without rings")
        rings = [_ring(ring, src, i) for ring in poly]
        if mode == "lonlat":
            from .georef import from_lonlat

            try:
                rings = [np.stack(from_lonlat(terrain.crs, a[:, 0], a[:, 1]), axis=1) for a in rings]
            except InvalidParameterError as err:
                hint = ("; positions in the map's CRS need \"coords\": \"xy\" (or a 'crs' member naming their CRS)"
                        if "not a lon,lat point" in str(err) else "")
                raise InvalidScenarioError(f"{src}: feature {i}: {err}{hint}") from None
        hit = Path(rings[0]).contains_points(centres)
        for hole in rings[1:]:
            hit &= ~Path(hole).contains_points(centres)
        inside |= hit
    return inside


def polygon_obstacles(terrain, graph, geojson, p, src="obstacles") -> list:
    """Obstacles from a GeoJSON FeatureCollection (or one Feature) of polygons.

    Parameters
    ----------
    terrain : Terrain or None
        Georeferencing of the positions (not needed with ``"coords": "rowcol"``).
    graph : Graph
        A grid graph; a node is inside a polygon when its cell centre is
        (holes excluded).
    geojson : dict
        The parsed document (module docstring).
    p : float
        Probability of a feature without ``properties.p``.
    src : str
        What error messages call the document (its file name).

    Raises
    ------
    InvalidScenarioError
        A document that is not a collection of polygons, a ring that is not
        three or more finite positions, a feature that holds no edge of the
        map, or a ``p`` outside ``[0, 1]``.
    """
    if not isinstance(geojson, dict) or geojson.get("type") not in ("FeatureCollection", "Feature"):
        raise InvalidScenarioError(f"{src}: expected a GeoJSON FeatureCollection of polygons")
    feats = geojson.get("features") if geojson["type"] == "FeatureCollection" else [geojson]
    if not isinstance(feats, list):
        raise InvalidScenarioError(f"{src}: 'features' must be a list of GeoJSON features")
    if graph.node_rc is None:
        raise InvalidScenarioError(f"{src}: polygon obstacles need a grid map")
    centres, mode, where = document_centres(terrain, graph.node_rc, geojson, src)
    out = []
    for i, f in enumerate(feats):
        if not isinstance(f, dict):
            raise InvalidScenarioError(f"{src}: feature {i} is not an object")
        inside = geometry_nodes(terrain, f.get("geometry"), centres, mode, src, i)
        e = graph.edges
        edges = np.flatnonzero(inside[e[:, 0]] & inside[e[:, 1]])
        if len(edges) == 0:
            raise InvalidScenarioError(f"{src}: feature {i} holds no edge of the map (is it on the map, in {where}?)")
        props = f.get("properties") or {}
        if not isinstance(props, dict):
            raise InvalidScenarioError(f"{src}: feature {i} has properties that are not an object")
        pi = props.get("p", p)
        if not isinstance(pi, numbers.Real) or isinstance(pi, bool) or not 0 <= pi <= 1:
            raise InvalidScenarioError(f"{src}: feature {i} has p = {short_repr(pi, 40)}; it must be in [0, 1]")
        out.append(Obstacle(edges, float(pi), {"kind": "polygon", "feature": i,
                                               **({"name": props["name"]} if "name" in props else {})}))
    if not out:
        raise InvalidScenarioError(f"{src}: holds no features")
    return out
