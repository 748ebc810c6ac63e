"""Routes out to GIS and GPS: GeoJSON (RFC 7946), and the points GPX 1.1 (:mod:`terrainnav.gpx`) writes.

Both formats want WGS 84 longitude/latitude, so node cells are reprojected
from the map's CRS with :mod:`terrainnav.georef`.  A route is a sequence of
node ids (``Mission.path``, ``Plan.path``); each node is exported at the
centre of its cell, with the DEM's elevation in metres.

Vantage points are given as node ids, as ``(step, node, revealed_edges)``
tuples (what :func:`terrainnav.vantage.route_vantage_points` returns), or as
dicts with a ``"node"`` key and extra properties.

Everything is validated and the whole document built before the output file
is opened; the file is written to a temporary name and renamed, so bad input
or a failed write leaves no partial file.
"""

from __future__ import annotations

import json
import math

import numpy as np

from ._io import atomic_open, jsonable
from ._validation import check_node
from .errors import InvalidParameterError, NodeNotFound

#: The GPX 1.1 namespace.
GPX_NS = "http://www.topografix.com/GPX/1/1"


# -- validation and coordinates ----------------------------------------------------
def _node_list(nodes, n_nodes, what):
    arr = np.asarray(nodes)
    if arr.ndim != 1 or arr.size == 0:
        raise InvalidParameterError(f"{what} must be a non-empty sequence of node ids, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        raise InvalidParameterError(f"{what} must hold integer node ids, got dtype {arr.dtype}")
    bad = (arr < 0) | (arr >= n_nodes)
    if bad.any():
        raise NodeNotFound(f"{what} names node {int(arr[bad][0])}, outside 0..{n_nodes - 1}")
    return arr.astype(np.int64)


def _check_map(terrain, graph):
    if terrain is None or terrain.transform is None or not terrain.crs:
        has = "none" if terrain is None else "no transform" if terrain.transform is None else "no CRS"
        raise InvalidParameterError(f"exporting to GeoJSON/GPX needs a georeferenced map (an affine transform "
                                    f"and a CRS); this terrain has {has}")
    if graph.node_rc is None:
        raise InvalidParameterError("exporting needs a grid graph (graph.node_rc is None)")
    if graph.grid_shape is not None and tuple(graph.grid_shape) != tuple(terrain.shape):
        raise InvalidParameterError(f"graph grid {graph.grid_shape} does not match terrain {terrain.shape}")


def node_lonlat(terrain, graph, nodes):
    """``(lon, lat, elevation_m)`` arrays of the cell centres of ``nodes``.

    Elevation is NaN where the DEM has none.  Needs a georeferenced terrain.

    Examples
    --------
    >>> from terrainnav.terrain import Terrain
    >>> from terrainnav.graph import grid_graph
    >>> t = Terrain.from_array([[100., 110.], [120., 130.]], transform=(0.5, 0, 10, 0, -0.5, 50),
    ...                        crs="EPSG:4326")
    >>> lon, lat, z = node_lonlat(t, grid_graph(t), [0, 3])
    >>> lon.tolist(), lat.tolist(), z.tolist()
    ([10.25, 10.75], [49.75, 49.25], [100.0, 130.0])
    """
    from .georef import cell_lonlat

    _check_map(terrain, graph)
    nodes = _node_list(nodes, graph.n_nodes, "nodes")
    r, c = graph.node_rc[nodes, 0], graph.node_rc[nodes, 1]
    lon, lat = cell_lonlat(terrain, r, c)
    return np.asarray(lon, float), np.asarray(lat, float), np.asarray(terrain.elevation[r, c], float)


def _vantage_items(vantage, route, n_nodes):
    """Normalise vantage points to ``(node, step, extra_properties)``."""
    first_step = {}
    for i, v in enumerate(route.tolist()):
        first_step.setdefault(v, i)
    out = []
    for k, item in enumerate(vantage):
        extra = {}
        if isinstance(item, dict):
            if "node" not in item:
                raise InvalidParameterError(f"vantage[{k}] is a dict without a 'node' key")
            node = check_node(item["node"], n_nodes, f"vantage[{k}] node")
            step = item.get("step", first_step.get(node))
            extra = {key: val for key, val in item.items() if key not in ("node", "step")}
        elif isinstance(item, (tuple, list)):
            if len(item) < 2:
                raise InvalidParameterError(f"vantage[{k}] must be (step, node[, revealed_edges]), "
                                            f"got {item!r}")
            node = check_node(item[1], n_nodes, f"vantage[{k}] node")
            step = item[0]
            if len(item) > 2:
                extra["edges_revealed"] = int(len(item[2]))
        else:
            node = check_node(item, n_nodes, f"vantage[{k}]")
            step = first_step.get(node)
        out.append((node, None if step is None else int(step), extra))
    return out


def _route_summary(terrain, graph, route, z, cost_model=None):
    """The route's figures (:func:`terrainnav.route_stats.route_figures`) and elevation range, JSON-ready."""
    from .route_stats import route_figures

    f = route_figures(terrain, graph, route, cost_model=cost_model)  # raises NodeNotFound on a non-edge step
    return {"cost": f.cost, "cost_model": f.cost_model, "cost_unit": f.cost_unit, "steps": f.steps,
            "length_m": round(f.length_m, 1), "length_3d_m": round(f.length_3d_m, 1),
            "ascent_m": round(f.ascent_m, 1), "descent_m": round(f.descent_m, 1),
            "max_slope_deg": round(f.max_slope_deg, 2), "time_s": round(f.time_s, 1),
            "elevation_min_m": round(float(np.nanmin(z)), 2), "elevation_max_m": round(float(np.nanmax(z)), 2)}


def _collect(terrain, graph, route_nodes, start, goal, vantage, cost_model=None, waypoints=(), waypoint_steps=None):
    """Validated points of a route export: everything both writers need.

    ``pts["waypoints"]`` holds ``(lon, lat, z)`` per waypoint and
    ``pts["legs"]`` the route's :class:`~terrainnav.legs.Leg` pieces.
    """
    from .legs import route_legs

    _check_map(terrain, graph)
    route = _node_list(route_nodes, graph.n_nodes, "route")
    start = check_node(start, graph.n_nodes, "start")
    goal = check_node(goal, graph.n_nodes, "goal")
    wps = [check_node(w, graph.n_nodes, f"waypoints[{i}]") for i, w in enumerate(waypoints)]
    vps = _vantage_items(vantage, route, graph.n_nodes)
    special = np.array([start, goal] + [v for v, _, _ in vps] + wps, dtype=np.int64)
    lon, lat, z = node_lonlat(terrain, graph, np.concatenate([route, special]))
    if not (np.isfinite(lon).all() and np.isfinite(lat).all()):
        raise InvalidParameterError("reprojection to lon/lat failed for some route points (check the map's CRS)")
    n = len(route)
    pts = {"route": (lon[:n], lat[:n], z[:n]), "start": (lon[n], lat[n], z[n]),
           "goal": (lon[n + 1], lat[n + 1], z[n + 1])}
    pts["vantage"] = [(lon[n + 2 + i], lat[n + 2 + i], z[n + 2 + i]) for i in range(len(vps))]
    w0 = n + 2 + len(vps)
    pts["waypoints"] = [(lon[w0 + i], lat[w0 + i], z[w0 + i]) for i in range(len(wps))]
    pts["legs"] = route_legs(route, wps, goal, waypoint_steps) if wps else []
    summary = _route_summary(terrain, graph, route, z[:n], cost_model)
    steps = {int(v): i for i, v in reversed(list(enumerate(route.tolist())))}
    # on a tour, a waypoint's step is where the tour reached it, the goal's where the tour ends on it
    reached = {leg.number - 1: leg.last_step for leg in pts["legs"] if leg.complete}
    pts["waypoint_steps"] = [reached.get(i) for i in range(len(wps))]
    if wps:
        steps[goal] = reached.get(len(wps))
    return route, start, goal, vps, pts, summary, steps


def _position(lon, lat, z):
    p = [round(float(lon), 7), round(float(lat), 7)]
    if math.isfinite(z):
        p.append(round(float(z), 2))
    return p


# -- GeoJSON -------------------------------------------------------------------
def geojson_route(terrain, graph, route_nodes, *, start, goal, vantage=(), properties=None, areas=(), waypoints=(),
                  waypoint_steps=None, leg_properties=()) -> dict:
    """The GeoJSON FeatureCollection :func:`write_geojson` writes, as a dict.

    Features: the route (``LineString``, positions ``[lon, lat, elevation_m]``),
    then ``Point`` features for start, goal and each vantage point.  Every
    feature has ``kind``; points carry ``node``, ``step`` (index along the
    route, or null if off it) and ``elevation_m``; the route carries ``cost``
    (recomputed from the graph unless ``properties`` gives one), ``steps``,
    ``length_m``, ``length_3d_m``, ``ascent_m``, ``descent_m``,
    ``max_slope_deg``, ``time_s`` (Tobler), ``cost_model`` and ``cost_unit``
    (:mod:`terrainnav.route_stats`; the model named by ``properties["cost_model"]``)
    and whatever ``properties`` adds (e.g. ``lambda``, ``replans``, ``agent``).
    ``bbox`` is ``[west, south, min elevation, east, north, max elevation]``
    (RFC 7946 §5: 2 x 3 numbers for 3-D positions).

    A tour (``waypoints``: node ids in visiting order; ``waypoint_steps``:
    the steps at which the route reached them, by default found on the route,
    see :mod:`terrainnav.legs`) adds a ``waypoint`` Point per waypoint between
    start and goal (``name`` ``W1``, ``W2``..., ``order``, and ``step`` null
    when not reached) and, after the points, one ``leg`` LineString per leg
    (``leg``, ``from``, ``to``, ``first_step``, ``last_step``, ``complete``,
    the leg's figures, and ``leg_properties[k]`` for leg ``k + 1``); the route
    feature then says how many ``waypoints`` and ``legs`` it has.

    ``areas`` adds ``MultiPolygon`` features after the points: dicts with
    ``kind`` (``"obstacle"``, ``"viewshed"``), ``polygons`` (lon/lat rings, as
    :mod:`terrainnav.shapes` makes them) and further properties.
    """
    model = (properties or {}).get("cost_model")
    route, start, goal, vps, pts, summary, steps = _collect(terrain, graph, route_nodes, start, goal, vantage, model,
                                                            waypoints, waypoint_steps)
    props = {"kind": "route", **summary, **jsonable(dict(properties or {}))}
    if pts["waypoints"]:
        props.update(waypoints=len(pts["waypoints"]), legs=len(pts["legs"]))
    lon, lat, z = pts["route"]

    def line_of(a, b):
        line = [_position(*p) for p in zip(lon[a:b + 1], lat[a:b + 1], z[a:b + 1])]
        return line * 2 if len(line) == 1 else line  # a LineString needs two positions; one node stands still

    feats = [{"type": "Feature", "geometry": {"type": "LineString", "coordinates": line_of(0, len(lon) - 1)},
              "properties": props}]

    def point(kind, node, where, step, extra=None):
        lo, la, el = where
        p = {"kind": kind, "node": node, "step": step, "elevation_m": jsonable(round(float(el), 2))}
        if "lambda" in props:
            p["lambda"] = props["lambda"]
        p.update(jsonable(extra or {}))
        return {"type": "Feature", "geometry": {"type": "Point", "coordinates": _position(lo, la, el)},
                "properties": p}

    feats.append(point("start", start, pts["start"], steps.get(start)))
    for i, (node, where) in enumerate(zip(waypoints, pts["waypoints"])):
        feats.append(point("waypoint", int(node), where, pts["waypoint_steps"][i],
                           {"name": f"W{i + 1}", "order": i + 1}))
    feats.append(point("goal", goal, pts["goal"], steps.get(goal)))
    for i, ((node, step, extra), where) in enumerate(zip(vps, pts["vantage"])):
        feats.append(point("vantage", node, where, step, {"name": f"V{i + 1}", **extra}))
    extra_legs = list(leg_properties)
    for leg in pts["legs"]:
        a, b = leg.first_step, leg.last_step
        lp = {"kind": "leg", "name": f"leg {leg.number}", **leg.to_dict(),
              **_route_summary(terrain, graph, route[a:b + 1], z[a:b + 1], model)}
        if leg.number <= len(extra_legs):
            lp.update(jsonable(dict(extra_legs[leg.number - 1])))
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": line_of(a, b)},
                      "properties": lp})
    marks = (pts["start"], pts["goal"], *pts["vantage"], *pts["waypoints"])
    all_lon = np.concatenate([lon, [p[0] for p in marks]])
    all_lat = np.concatenate([lat, [p[1] for p in marks]])
    all_z = np.concatenate([z, [p[2] for p in marks]])
    for area in areas:
        polys = area["polygons"]
        if not polys:
            continue
        props = jsonable({k: v for k, v in area.items() if k != "polygons"})
        feats.append({"type": "Feature", "geometry": {"type": "MultiPolygon", "coordinates": polys},
                      "properties": props})
        ring = np.array([pt for poly in polys for pt in poly[0]], dtype=float)
        all_lon, all_lat = np.concatenate([all_lon, ring[:, 0]]), np.concatenate([all_lat, ring[:, 1]])
    return {"type": "FeatureCollection", "bbox": _bbox(all_lon, all_lat, all_z), "features": feats}


def _bbox(lon, lat, z):
    """RFC 7946 bbox: 6 numbers when every position has an elevation, else 4."""
    lo = [round(float(lon.min()), 7), round(float(lat.min()), 7)]
    hi = [round(float(lon.max()), 7), round(float(lat.max()), 7)]
    z = np.asarray(z, dtype=float)
    if z.size and np.isfinite(z).all():
        return lo + [round(float(z.min()), 2)] + hi + [round(float(z.max()), 2)]
    return lo + hi


def write_geojson(path, terrain, graph, route_nodes, *, start, goal, vantage=(), properties=None, waypoints=(),
                  waypoint_steps=None):
    """Write a route as RFC 7946 GeoJSON (WGS 84 lon/lat), atomically.

    Parameters
    ----------
    path : str or Path
        Output file (``.geojson``); its folder must exist.
    terrain : Terrain
        Georeferenced (transform and CRS).
    graph : Graph
        Grid graph of ``terrain``.
    route_nodes : sequence of int
        Node ids in walking order; consecutive nodes must be joined by an edge.
    start, goal : int
        Node ids (exported as Points).
    vantage : sequence
        Node ids, ``(step, node, revealed_edges)`` tuples, or dicts with ``"node"``.
    properties : dict, optional
        Extra route properties (``lambda``, ``cost``, ``replans``...); JSON-safe values.
    waypoints, waypoint_steps : optional
        A tour's waypoints (node ids, in order) and the steps at which the route reached them.

    Returns
    -------
    dict
        The document written.  See :func:`geojson_route` for its features.
    """
    doc = geojson_route(terrain, graph, route_nodes, start=start, goal=goal, vantage=vantage,
                        properties=properties, waypoints=waypoints, waypoint_steps=waypoint_steps)
    _write_text(path, geojson_text(doc), "GeoJSON")
    return doc


def geojson_text(doc) -> str:
    """The text :func:`write_geojson` writes for the document ``doc``."""
    return json.dumps(doc, indent=1, allow_nan=False, ensure_ascii=False) + "\n"


def route_description(props) -> str:
    """One line of a route's figures for GPX ``desc`` and KML ``description``.

    >>> route_description({"cost": 4000.0, "cost_unit": "s", "cost_model": "tobler", "lambda": 3, "steps": 10,
    ...                    "length_m": 5230.0, "length_3d_m": 5301.0, "ascent_m": 320.0, "descent_m": 80.0,
    ...                    "max_slope_deg": 14.2, "time_s": 4000.0})
    '5.23 km (5.30 km along the slope), +320 m / -80 m, max slope 14.2°, 1 h 07 min walking (Tobler); cost 4000 s (tobler), lambda 3, 10 steps'
    """
    from .route_stats import format_cost, format_duration, format_length

    lam = props.get("lambda")
    model = f" ({props['cost_model']})" if props.get("cost_model") else ""
    return (f"{format_length(props['length_m'])} ({format_length(props['length_3d_m'])} along the slope), "
            f"+{props['ascent_m']:,.0f} m / -{props['descent_m']:,.0f} m, max slope {props['max_slope_deg']:.1f}°, "
            f"{format_duration(props['time_s'])} walking (Tobler); cost "
            f"{format_cost(props['cost'], props.get('cost_unit', '?'))}{model}"
            + ("" if lam is None else f", lambda {lam:g}") + f", {props['steps']} steps")


def __getattr__(name):
    if name in ("gpx_route", "gpx_text", "write_gpx"):  # the GPX writer lives in terrainnav.gpx
        from . import gpx

        return getattr(gpx, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _write_text(path, text, what):
    try:
        with atomic_open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    except (FileNotFoundError, IsADirectoryError):
        raise  # atomic_open's own messages already name the path and the problem
    except OSError as err:
        raise OSError(f"{path}: cannot write {what} ({err.strerror or err})") from err
