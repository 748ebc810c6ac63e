"""Where to stand: K observer nodes that together see the most cells.

:func:`greedy_cover` is greedy maximum coverage -- each pick the node whose
viewshed adds the most cells not yet seen -- which is within ``1 - 1/e`` of
the best K-set (Nemhauser, Wolsey & Fisher 1978).  It is evaluated lazily
(Minoux 1978): a node's gain only shrinks as cells get covered, so gains are
kept as upper bounds in a heap, starting from the total-viewshed counts
(:func:`terrainnav.coverage.visible_cell_counts`), and only the node on top
is recomputed, from its own viewshed window.  Ties go to the lower node id,
so the picks are those of the plain (non-lazy) greedy.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from .errors import InvalidParameterError


@dataclass
class Cover:
    """The picks of :func:`greedy_cover`.

    ``nodes`` in pick order, ``gains[i]`` the cells ``nodes[i]`` adds to the
    earlier picks, ``counts[i]`` the cells it sees; ``seen_by`` (H, W) int32
    holds how many picks see each cell; ``covered`` is the cells seen by any.
    """

    nodes: list
    gains: list
    counts: list
    seen_by: np.ndarray
    evaluations: int

    @property
    def covered(self) -> int:
        return int((self.seen_by > 0).sum())


def _window(s, r0, c0):
    """``(rlo, clo, win)``: the viewshed of cell ``(r0, c0)`` over its range window."""
    from ._kernels.gate import gate_window
    from ._kernels.los import los_window

    rlo, rhi = max(0, r0 - s.half[0]), min(s.H, r0 + s.half[0] + 1)
    clo, chi = max(0, c0 - s.half[1]), min(s.W, c0 + s.half[1] + 1)
    win = np.empty((rhi - rlo, chi - clo), dtype=bool)
    m = s.model
    if m.model == "los":
        los_window(s.h, r0, c0, m.observer_height, m.target_height, s.tol, s.kc, s.cs2[0], s.cs2[1],
                   s.rs2[0], s.rs2[1], s.range2, rlo, clo, win)
    else:
        gate_window(s.h, r0, c0, s.h[r0, c0] + m.observer_height + s.tol, s.rs2[0], s.rs2[1], s.range2,
                    rlo, clo, win)
    return rlo, clo, win


def greedy_cover(m, k, *, min_separation=None, within=None, counts=None, progress=False):
    """Greedy max-coverage of the cells of map ``m`` by ``k`` observer nodes.

    Parameters
    ----------
    m : Map
        With a visibility model (InvalidParameterError otherwise).
    k : int
        How many observers; more than the candidate nodes is refused.
    min_separation : float, optional
        No two picks closer than this, centre to centre, in the units of the
        terrain's cell size (metres on a georeferenced map).  The picks may
        then be fewer than ``k``.
    within : ndarray of bool, shape (n_nodes,), optional
        Candidate nodes (:func:`within_mask`); all nodes by default.
    counts : ndarray, optional
        :func:`~terrainnav.coverage.visible_cell_counts` of ``m``, if known.
    progress : bool
        Progress bars on stderr: the counting pass (when ``counts`` is not
        given), then the picks, with the viewsheds recomputed so far.

    Examples
    --------
    >>> from terrainnav.map import Map
    >>> from terrainnav.terrain import Terrain
    >>> from terrainnav.graph import grid_graph
    >>> from terrainnav.visibility import VisibilityModel
    >>> t = Terrain.from_array([[0., 0., 9., 0., 0.]] * 3)
    >>> m = Map(t, grid_graph(t, 8), visibility_model=VisibilityModel("gate"))
    >>> c = greedy_cover(m, 2)
    >>> c.nodes, c.gains, c.covered        # the wall's top sees all; then nothing is new
    ([2, 0], [15, 0], 15)
    """
    from .coverage import _Setup, map_model, visible_cell_counts

    model = map_model(m)
    g = m.graph
    k = int(k)
    if k < 1:
        raise InvalidParameterError(f"the number of vantage points must be >= 1, got {k}")
    cand = np.ones(g.n_nodes, dtype=bool) if within is None else np.asarray(within, dtype=bool)
    n_cand = int(cand.sum())
    if k > n_cand:
        where = " inside the --within area" if within is not None else ""
        raise InvalidParameterError(f"{k} vantage points asked for, but the map has only {n_cand} nodes{where}")
    sep = None
    if min_separation is not None:
        sep = float(min_separation)
        if not math.isfinite(sep) or sep < 0:
            raise InvalidParameterError(f"min separation must be a finite number >= 0, got {min_separation!r}")
    if counts is None:
        counts = visible_cell_counts(m, progress=progress)
    s = _Setup(m.terrain, model)
    rc = g.node_rc
    cs = m.terrain.cell_size
    seen_by = np.zeros((s.H, s.W), dtype=np.int32)
    heap = [(-int(counts[v]), int(v), 0) for v in np.flatnonzero(cand)]
    heapq.heapify(heap)
    alive = cand.copy()
    nodes, gains, seen = [], [], []
    evaluations = 0
    bar = _bar(k, progress)
    try:
        while heap and len(nodes) < k:
            neg, v, stamp = heapq.heappop(heap)
            if not alive[v]:
                continue
            r0, c0 = int(rc[v, 0]), int(rc[v, 1])
            if stamp < len(nodes):  # a stale bound: recompute against the current cover
                rlo, clo, win = _window(s, r0, c0)
                evaluations += 1
                gain = int((win & (seen_by[rlo:rlo + win.shape[0], clo:clo + win.shape[1]] == 0)).sum())
                heapq.heappush(heap, (-gain, v, len(nodes)))
                if bar is not None and evaluations % 64 == 0:
                    bar.set_postfix(viewsheds=evaluations)
                continue
            rlo, clo, win = _window(s, r0, c0)
            seen_by[rlo:rlo + win.shape[0], clo:clo + win.shape[1]] += win
            nodes.append(v)
            gains.append(-neg)
            seen.append(int(counts[v]))
            alive[v] = False
            if sep is not None and sep > 0:
                d2 = ((rc[:, 0] - r0) * cs[0]) ** 2 + ((rc[:, 1] - c0) * cs[1]) ** 2
                alive &= d2 >= sep * sep
            if bar is not None:
                bar.set_postfix(viewsheds=evaluations, refresh=False)
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return Cover(nodes, gains, seen, seen_by, evaluations)


def _bar(k, progress):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=k, desc="greedy cover", unit="point")


#: :func:`ranked_nodes` runs the greedy cover only below this many sight-line tests (a few seconds).
RANK_WORK = 1e8


def ranked_nodes(m, k, max_work=RANK_WORK):
    """The first ``k`` nodes of the greedy cover of map ``m`` that add cells (the first always):
    what ``info`` and ``preview`` list as the best vantage points.

    None when ``m`` is not a grid map with a visibility model, or when its
    counting pass would test more than ``max_work`` sight lines
    (:func:`terrainnav.coverage.pair_work`; ``terrainnav vantage`` has no such cap).
    """
    from .coverage import pair_work

    model = getattr(m, "visibility_model", None)
    if model is None or getattr(m.graph, "node_rc", None) is None or pair_work(m.terrain, model) > max_work:
        return None
    c = greedy_cover(m, min(int(k), m.graph.n_nodes))
    return [v for i, v in enumerate(c.nodes) if i == 0 or c.gains[i] > 0]  # a pick adding nothing is no vantage


def within_mask(terrain, graph, geojson, src="within"):
    """Nodes whose cell centre lies inside the polygons of a GeoJSON document.

    Positions are lon/lat (GeoJSON's default), or map x/y or row/col with a
    top-level ``"coords": "xy"`` / ``"rowcol"``, as for polygon obstacles.  A
    top-level ``"crs"`` member naming a CRS (``{"type": "name", "properties":
    {"name": "urn:ogc:def:crs:EPSG::32617"}}``, as QGIS and ogr2ogr write
    outside WGS 84) puts the positions in that CRS: the cell centres are
    reprojected to it.  Refuses (InvalidParameterError) a document that is
    not polygons, or polygons that hold no node of the map.
    """
    from .errors import InvalidScenarioError
    from .obstacles import document_centres, geometry_nodes

    if not isinstance(geojson, dict) or geojson.get("type") not in ("FeatureCollection", "Feature", "Polygon",
                                                                    "MultiPolygon"):
        raise InvalidParameterError(f"{src}: expected a GeoJSON Polygon, MultiPolygon, Feature or FeatureCollection")
    if geojson["type"] == "FeatureCollection":
        feats = geojson.get("features")
    elif geojson["type"] == "Feature":
        feats = [geojson]
    else:
        feats = [{"geometry": geojson}]
    if not isinstance(feats, list) or not feats:
        raise InvalidParameterError(f"{src}: 'features' must be a non-empty list of GeoJSON features")
    centres, mode, where = document_centres(terrain, graph.node_rc, geojson, src, InvalidParameterError)
    inside = np.zeros(graph.n_nodes, dtype=bool)
    try:
        for i, f in enumerate(feats):
            geom = f.get("geometry") if isinstance(f, dict) else None
            inside |= geometry_nodes(terrain, geom, centres, mode, src, i)
    except InvalidScenarioError as err:
        raise InvalidParameterError(str(err).replace("obstacles must be", "areas must be")) from None
    if not inside.any():
        raise InvalidParameterError(f"{src}: the polygon holds no node of the map (is it on the map, in {where}?)")
    return inside
