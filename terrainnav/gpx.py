"""Routes out to GPS units: GPX 1.1 (with gpxpy).

The points are :mod:`terrainnav.export`'s own (WGS 84 lon/lat of the cell
centres, DEM elevation), so a GPX file and a GeoJSON file of the same route
agree to the last decimal; :mod:`terrainnav.export` also gives these
functions under its own name.
"""

from __future__ import annotations

import math

import numpy as np

from ._io import jsonable
from .export import _collect, _write_text, route_description


def _gpx_point(cls, lon, lat, z, **kw):
    """A gpxpy point at 7 decimals of a degree, ``ele`` at 2 decimals of a metre (none where NaN)."""
    return cls(latitude=round(float(lat), 7), longitude=round(float(lon), 7),
               elevation=round(float(z), 2) if math.isfinite(z) else None, **kw)


def gpx_route(terrain, graph, route_nodes, *, start, goal, vantage=(), name="terrainnav route",
              properties=None, waypoints=(), waypoint_steps=None) -> str:
    """The GPX 1.1 document :func:`write_gpx` writes, as text (without the XML declaration)."""
    import gpxpy.gpx as gpx

    from . import __version__

    model = (properties or {}).get("cost_model")
    route, start, goal, vps, pts, summary, steps = _collect(terrain, graph, route_nodes, start, goal, vantage, model,
                                                            waypoints, waypoint_steps)
    props = {**summary, **jsonable(dict(properties or {}))}
    desc = route_description(props)
    doc = gpx.GPX()
    doc.creator = f"terrainnav {__version__}"
    doc.name, doc.description = name, desc
    lon, lat, z = pts["route"]
    marks = (pts["start"], pts["goal"], *pts["vantage"], *pts["waypoints"])
    all_lon = np.concatenate([lon, [p[0] for p in marks]])
    all_lat = np.concatenate([lat, [p[1] for p in marks]])
    doc.bounds = gpx.GPXBounds(round(float(all_lat.min()), 7), round(float(all_lat.max()), 7),
                               round(float(all_lon.min()), 7), round(float(all_lon.max()), 7))

    def where(step):
        return "off the route" if step is None else f"step {step}"

    doc.waypoints.append(_gpx_point(gpx.GPXWaypoint, *pts["start"], name="Start", symbol="Flag, Green",
                                    description=f"node {start}, {where(steps.get(start))}", type="start"))
    for i, (node, p) in enumerate(zip(waypoints, pts["waypoints"])):
        step = pts["waypoint_steps"][i]
        doc.waypoints.append(_gpx_point(gpx.GPXWaypoint, *p, name=f"W{i + 1}", symbol="Flag, Blue", type="waypoint",
                                        description=f"waypoint {i + 1} of {len(waypoints)}: node {int(node)}, "
                                                    + ("not reached" if step is None else f"reached at step {step}")))
    doc.waypoints.append(_gpx_point(gpx.GPXWaypoint, *pts["goal"], name="Goal", symbol="Flag, Red",
                                    description=f"node {goal}, {where(steps.get(goal))}", type="goal"))
    for i, ((node, step, extra), p) in enumerate(zip(vps, pts["vantage"])):
        more = f", reveals {extra['edges_revealed']} edges first" if "edges_revealed" in extra else ""
        doc.waypoints.append(_gpx_point(gpx.GPXWaypoint, *p, name=f"V{i + 1}", symbol="Summit", type="vantage",
                                        description=f"vantage point: node {node}, {where(step)}{more}"))
    trk = gpx.GPXTrack(name=name, description=desc)
    trk.type = "route"
    for a, b in ([(leg.first_step, leg.last_step) for leg in pts["legs"]] or [(0, len(lon) - 1)]):
        seg = gpx.GPXTrackSegment()  # one per leg of a tour: consecutive segments share the waypoint
        seg.points.extend(_gpx_point(gpx.GPXTrackPoint, *p) for p in zip(lon[a:b + 1], lat[a:b + 1], z[a:b + 1]))
        trk.segments.append(seg)
    doc.tracks.append(trk)
    text = doc.to_xml(version="1.1")
    return text.split("?>", 1)[1].strip() if text.startswith("<?xml") else text


def gpx_text(terrain, graph, route_nodes, **kw) -> str:
    """The whole GPX file :func:`write_gpx` writes: XML declaration, then :func:`gpx_route`."""
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + gpx_route(terrain, graph, route_nodes, **kw) + "\n"


def write_gpx(path, terrain, graph, route_nodes, *, start, goal, vantage=(), name="terrainnav route",
              properties=None, waypoints=(), waypoint_steps=None):
    """Write a route as a GPX 1.1 track with waypoints (gpxpy), atomically.

    The track has one ``trkpt`` per route node, in order, with ``ele`` in
    metres; waypoints ``Start``, ``Goal`` and ``V1``, ``V2``... (vantage points)
    carry ``ele``, ``name``, ``desc``, a Garmin ``sym`` and a ``type``.  A tour
    (``waypoints``) adds ``wpt`` ``W1``, ``W2``... (type ``waypoint``, between
    Start and Goal; ``desc`` says the step each was reached at) and splits the
    track into one ``trkseg`` per leg (:mod:`terrainnav.legs`), consecutive
    segments sharing the waypoint's point.
    Arguments as :func:`write_geojson`; ``name`` names the track.

    Returns
    -------
    str
        The document written.
    """
    text = gpx_text(terrain, graph, route_nodes, start=start, goal=goal, vantage=vantage, name=name,
                    properties=properties, waypoints=waypoints, waypoint_steps=waypoint_steps)
    _write_text(path, text, "GPX")
    return text
